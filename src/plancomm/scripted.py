"""Scripted reference policies that read the true state: yardsticks for the learned agents."""

from __future__ import annotations

import torch

from .agents.common import AgentOutput, TeamAgent
from .env.core import GridConfig, GridCore
from .names import NUM_ACTIONS, NUM_AGENTS
from .rollout import play_episodes


class RandomPolicy:
    """Uniformly random actions for both agents, from its own seeded generator."""

    def __init__(self, seed: int = 0) -> None:
        self.generator = torch.Generator().manual_seed(seed)

    def __call__(self, obs: torch.Tensor, core: GridCore) -> torch.Tensor:
        """Draw ``(B, 2)`` actions in 0..4."""
        return torch.randint(
            0, NUM_ACTIONS, (core.num_envs, NUM_AGENTS), generator=self.generator
        ).to(core.device)


def step_towards(pos: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """The action that moves ``pos`` one cell along a shortest path to ``target`` (rows first),
    or 0 (stay) when already there. Shapes ``(..., 2)`` -> ``(...)``."""
    d = target - pos
    dr, dc = d[..., 0], d[..., 1]
    action = torch.zeros(dr.shape, dtype=torch.long, device=pos.device)
    action = torch.where(dc > 0, 4, action)
    action = torch.where(dc < 0, 3, action)
    action = torch.where(dr > 0, 2, action)
    action = torch.where(dr < 0, 1, action)
    return action


def optimal_assignment(agents: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
    """For each copy, whether agent 0 should take goal 1 (and agent 1 goal 0).

    Picks the assignment with the smaller makespan (the later of the two arrival times, in
    Manhattan distance), ties broken by the smaller total distance. ``(B, 2, 2)`` inputs.
    """
    dist = (agents.unsqueeze(2) - goals.unsqueeze(1)).abs().sum(-1)  # (B, agent, goal)
    straight = torch.stack((dist[:, 0, 0], dist[:, 1, 1]), dim=1)
    crossed = torch.stack((dist[:, 0, 1], dist[:, 1, 0]), dim=1)
    key_s = straight.amax(1) * 1000 + straight.sum(1)
    key_c = crossed.amax(1) * 1000 + crossed.sum(1)
    return key_c < key_s


def optimal_steps(agents: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
    """The fewest steps in which two agents can occupy both goals: the smaller makespan."""
    dist = (agents.unsqueeze(2) - goals.unsqueeze(1)).abs().sum(-1)
    straight = torch.maximum(dist[:, 0, 0], dist[:, 1, 1])
    crossed = torch.maximum(dist[:, 0, 1], dist[:, 1, 0])
    return torch.minimum(straight, crossed)


class OraclePolicy:
    """Sees everything and coordinates perfectly: both agents head straight for the goals of
    the optimal assignment. Its episode length is the shortest possible, so its success rate
    and steps bound every learned policy from above."""

    def __call__(self, obs: torch.Tensor, core: GridCore) -> torch.Tensor:
        """Joint actions ``(B, 2)`` from the true state."""
        agents, goals = core.agents, core.goals
        if core.config.forced_communication:
            crossed = torch.zeros(core.num_envs, dtype=torch.bool, device=core.device)
        else:
            crossed = optimal_assignment(agents, goals)
        target0 = torch.where(crossed.unsqueeze(1), goals[:, 1], goals[:, 0])
        target1 = torch.where(crossed.unsqueeze(1), goals[:, 0], goals[:, 1])
        return step_towards(agents, torch.stack((target0, target1), dim=1))


# --------------------------------------------------------------------------- search policies


def _chebyshev(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Chebyshev distance between cells, shapes broadcast ``(..., 2)`` -> ``(...)``."""
    return (a - b).abs().amax(-1)


class _Sweep:
    """A boustrophedon (lawnmower) sweep of the grid, per agent, held in ``(B, 2)`` tensors.

    The grid's rows are cut into lanes ``2v + 1`` rows tall; walking a lane's centre row from
    column ``v`` to column ``X - 1 - v`` brings every cell of the lane into a window of radius
    ``v``, so one pass over all lanes shows every cell. An agent starts in its nearest lane,
    walks it from its nearer end, then goes lane by lane towards the nearer edge of the grid,
    jumps back and covers the lanes on the other side; then the pass repeats.
    """

    def __init__(self, grid_size: int, vision: int, device: torch.device) -> None:
        x, v = grid_size, vision
        width = 2 * v + 1
        lanes = -(-x // width)  # ceil
        self.lanes = lanes
        self.centers = torch.tensor(
            [float(min(k * width + v, x - 1)) for k in range(lanes)], device=device
        )
        left = min(v, x - 1)
        self.ends = torch.tensor([float(left), float(max(x - 1 - v, left))], device=device)
        # order[k0, d, i]: the i-th lane visited from start lane k0 going first up (d = 0) or
        # down (d = 1): k0, then towards that edge, then the lanes on the other side.
        order = []
        for k0 in range(lanes):
            up = list(range(k0, -1, -1)) + list(range(k0 + 1, lanes))
            down = list(range(k0, lanes)) + list(range(k0 - 1, -1, -1))
            order.append([up, down])
        self.order = torch.tensor(order, dtype=torch.long, device=device)  # (L, 2, L)
        shape = (0, 2)
        self.start = torch.zeros(shape, dtype=torch.long, device=device)
        self.direction = torch.zeros(shape, dtype=torch.long, device=device)
        self.index = torch.zeros(shape, dtype=torch.long, device=device)
        self.side = torch.zeros(shape, dtype=torch.long, device=device)
        self.leg = torch.zeros(shape, dtype=torch.long, device=device)

    def allocate(self, num_envs: int) -> None:
        """Make room for ``num_envs`` copies (their state is set by ``start_at``)."""
        for name in ("start", "direction", "index", "side", "leg"):
            setattr(self, name, torch.zeros(num_envs, 2, dtype=torch.long, device=self.ends.device))

    def start_at(self, agents: torch.Tensor, mask: torch.Tensor) -> None:
        """Begin a fresh sweep from the agents' positions ``(B, 2, 2)`` where ``mask`` ``(B,)``."""
        m = mask.unsqueeze(1).expand(-1, 2)
        row, col = agents[..., 0], agents[..., 1]
        lane = (row.unsqueeze(-1) - self.centers).abs().argmin(-1)  # nearest lane, ties upper
        above, below = lane, self.lanes - 1 - lane
        # Towards the edge with fewer lanes first (the jump back is shorter); on a tie, agent 0
        # goes up and agent 1 down: a convention fixed in advance, not a message.
        agent_down = torch.tensor([0, 1], device=lane.device).expand_as(lane)
        direction = torch.where(above == below, agent_down, (below < above).long())
        side = ((col - self.ends[0]).abs() > (col - self.ends[1]).abs()).long()  # nearer end
        self.start = torch.where(m, lane, self.start)
        self.direction = torch.where(m, direction, self.direction)
        self.index = torch.where(m, 0, self.index)
        self.side = torch.where(m, side, self.side)
        self.leg = torch.where(m, 0, self.leg)

    def waypoint(self) -> torch.Tensor:
        """The cell each agent's sweep is heading for, ``(B, 2, 2)``."""
        lane = self.order[self.start, self.direction, self.index]
        return torch.stack((self.centers[lane], self.ends[self.side]), dim=-1)

    def advance(self, agents: torch.Tensor) -> None:
        """Move on to the next waypoint where an agent stands on its current one."""
        for _ in range(3):  # a lane whose two ends coincide takes two moves on at once
            at = (agents == self.waypoint()).all(-1)
            entering = at & (self.leg == 0)  # reached the lane's entry end: walk the lane
            leaving = at & (self.leg == 1)  # reached its far end: on to the next lane
            self.side = torch.where(entering, 1 - self.side, self.side)
            self.leg = torch.where(entering, 1, torch.where(leaving, 0, self.leg))
            self.index = torch.where(leaving, (self.index + 1) % self.lanes, self.index)


class _SearchPolicy:
    """What the two search policies share: per-agent goal memories and the sweep."""

    def __init__(self) -> None:
        self._sweep: _Sweep | None = None
        self._key: tuple | None = None
        self._num_envs = 0

    def reset(self, num_envs: int) -> None:
        """Forget everything; the memories are rebuilt for ``num_envs`` copies on the next call.

        A copy whose step counter is 0 also starts afresh, so the policy works under the
        trainers' auto-reset too.
        """
        self._num_envs = num_envs
        self._key = None

    def _prepare(self, core: GridCore) -> torch.Tensor:
        """Allocate the state if needed and start afresh in copies at step 0; returns their mask."""
        cfg, b, dev = core.config, core.num_envs, core.device
        key = (cfg.grid_size, cfg.vision_range, b, dev)
        if key != self._key:
            self._key = key
            x = cfg.grid_size
            v = x if cfg.vision_range is None else cfg.vision_range
            self._vision = float(v)
            self._sweep = _Sweep(x, v, dev)
            self._sweep.allocate(b)
            self.memory = torch.zeros(b, 2, 2, 2, device=dev)  # (env, agent, goal, row/col)
            self.known = torch.zeros(b, 2, 2, dtype=torch.bool, device=dev)
            self._allocate_extra(b, dev)
            fresh = torch.ones(b, dtype=torch.bool, device=dev)
        else:
            fresh = core.t == 0
        if fresh.any():
            self.known &= ~fresh.view(b, 1, 1)
            self._clear_extra(fresh)
            self._sweep.start_at(core.agents, fresh)
        return fresh

    def _allocate_extra(self, num_envs: int, device: torch.device) -> None:
        pass

    def _clear_extra(self, fresh: torch.Tensor) -> None:
        pass

    def _look(self, core: GridCore) -> tuple[torch.Tensor, torch.Tensor]:
        """Update each agent's goal memory with what it sees now; returns which goals
        ``(B, agent, goal)`` and whether the teammate ``(B, agent)`` each agent sees."""
        agents, goals = core.agents, core.goals
        sees_goal = _chebyshev(agents.unsqueeze(2), goals.unsqueeze(1)) <= self._vision
        sees_mate = _chebyshev(agents, agents.flip(1)) <= self._vision
        seen = goals.unsqueeze(1).expand(-1, 2, -1, -1)
        self.memory = torch.where(sees_goal.unsqueeze(-1), seen, self.memory)
        self.known |= sees_goal
        return sees_goal, sees_mate

    def _nearest(self, agents: torch.Tensor, memory: torch.Tensor, allowed: torch.Tensor):
        """Per agent, the nearest allowed remembered goal (Manhattan; ties to the lower cell
        index, so goals are told apart by position only) and whether there is one."""
        x = float(self._key[0])
        dist = (agents.unsqueeze(2) - memory).abs().sum(-1)
        score = dist * (x * x) + memory[..., 0] * x + memory[..., 1]
        score = torch.where(allowed, score, float("inf"))
        best = score.argmin(-1, keepdim=True)  # (B, agent, 1)
        cell = memory.gather(2, best.unsqueeze(-1).expand(-1, -1, -1, 2)).squeeze(2)
        return cell, allowed.any(-1)


class ScriptedNoCommPolicy(_SearchPolicy):
    """Two agents that never talk: each sweeps the grid until it has seen a goal, then claims
    the nearest remembered goal it has not seen its teammate standing on; the floor of what
    communication can add.

    Each agent uses only its own percepts: its position, the goals and the teammate while
    within its vision window, and its memory of goals (and of the teammate on them) from
    earlier steps. The true state in ``core`` is read only through that mask. A clash (both
    on one goal) is settled by a convention fixed in advance: agent 0 stays, agent 1 leaves.
    The policy is deterministic; ``seed`` is accepted for the common constructor signature.
    """

    def __init__(self, seed: int = 0) -> None:
        super().__init__()
        self.seed = seed
        self.generator = torch.Generator().manual_seed(seed)  # unused: no random choices

    def _allocate_extra(self, num_envs: int, device: torch.device) -> None:
        # occupied[b, i, g]: agent i last saw its teammate standing on goal g
        self.occupied = torch.zeros(num_envs, 2, 2, dtype=torch.bool, device=device)

    def _clear_extra(self, fresh: torch.Tensor) -> None:
        self.occupied &= ~fresh.view(-1, 1, 1)

    def __call__(self, obs: torch.Tensor, core: GridCore) -> torch.Tensor:
        """Joint actions ``(B, 2)``, each agent from its own observations only."""
        self._prepare(core)
        sees_goal, sees_mate = self._look(core)
        agents = core.agents
        mem = self.memory
        mate_on = sees_mate.unsqueeze(2) & (agents.flip(1).unsqueeze(2) == mem).all(-1)
        self_on = (agents.unsqueeze(2) == mem).all(-1)
        agent0 = torch.tensor([True, False], device=core.device).view(1, 2, 1)
        taken = mate_on & ~(self_on & agent0)  # agent 0 keeps a shared goal, agent 1 yields
        self.occupied = torch.where(sees_goal, taken, self.occupied)
        goal, has_goal = self._nearest(agents, mem, self.known & ~self.occupied)
        self._sweep.advance(agents)
        target = torch.where(has_goal.unsqueeze(-1), goal, self._sweep.waypoint())
        return step_towards(agents, target)


class ScriptedPerfectCommPolicy(_SearchPolicy):
    """The same sweep, but the agents share every percept at no cost: as soon as the team has
    seen both goals, both head for the optimal assignment; the ceiling of what communication
    of percepts can add to the search.

    Before that, with one goal known, the agent nearer to it (fixed once chosen) heads there
    and the other keeps sweeping; with none known both sweep. Deterministic.
    """

    def _allocate_extra(self, num_envs: int, device: torch.device) -> None:
        self.assigned = torch.zeros(num_envs, dtype=torch.bool, device=device)
        self.crossed = torch.zeros(num_envs, dtype=torch.bool, device=device)
        self.claimant = torch.full((num_envs,), -1, dtype=torch.long, device=device)

    def _clear_extra(self, fresh: torch.Tensor) -> None:
        self.assigned &= ~fresh
        self.claimant = torch.where(fresh, -1, self.claimant)

    def __call__(self, obs: torch.Tensor, core: GridCore) -> torch.Tensor:
        """Joint actions ``(B, 2)`` from the team's pooled observations."""
        self._prepare(core)
        self._look(core)
        agents = core.agents
        b = core.num_envs
        # Pool the two memories: a goal either agent has seen is known to both.
        team_known = self.known.any(1)  # (B, goal)
        first = self.known[:, 0].unsqueeze(-1)
        team_mem = torch.where(first, self.memory[:, 0], self.memory[:, 1])  # (B, goal, 2)
        both = team_known.all(1)
        new = both & ~self.assigned
        if new.any():
            self.crossed = torch.where(new, optimal_assignment(agents, team_mem), self.crossed)
            self.assigned |= new
        c = self.crossed.view(b, 1, 1)
        assigned_goals = torch.stack(
            (
                torch.where(c[:, 0], team_mem[:, 1], team_mem[:, 0]),
                torch.where(c[:, 0], team_mem[:, 0], team_mem[:, 1]),
            ),
            dim=1,
        )
        # Exactly one goal known: the nearer agent (ties: agent 0) claims it, once.
        one = team_known.sum(1) == 1
        only = team_known.long().argmax(1)  # its index
        only_cell = team_mem.gather(1, only.view(b, 1, 1).expand(-1, 1, 2))  # (B, 1, 2)
        dist = (agents - only_cell).abs().sum(-1)  # (B, agent)
        nearer = (dist[:, 1] < dist[:, 0]).long()
        self.claimant = torch.where(one & (self.claimant < 0), nearer, self.claimant)
        agent_ids = torch.arange(2, device=core.device).view(1, 2)
        claims = one.unsqueeze(1) & (self.claimant.unsqueeze(1) == agent_ids)
        self._sweep.advance(agents)
        target = self._sweep.waypoint()
        target = torch.where(claims.unsqueeze(-1), only_cell.expand(-1, 2, -1), target)
        target = torch.where(both.view(b, 1, 1), assigned_goals, target)
        return step_towards(agents, target)


def scripted_references(config: GridConfig, episodes: int, seed: int = 0) -> dict[str, dict]:
    """Success rate and mean steps to success of the no-communication and perfect-communication
    search policies and the oracle, on the same ``episodes`` layouts: the floor and the ceiling
    of what communication can add, and the full-information bound above both."""
    policies = {
        "scripted_nocomm": ScriptedNoCommPolicy(seed=seed),
        "scripted_perfectcomm": ScriptedPerfectCommPolicy(),
        "oracle": OraclePolicy(),
    }
    out: dict[str, dict] = {}
    for name, policy in policies.items():
        summary = play_episodes(policy, config, episodes, seed=seed).summary()
        out[name] = {k: summary[k] for k in ("success_rate", "avg_steps", "episodes")}
    return out


def random_reference(config: GridConfig, episodes: int, seed: int = 0) -> dict[str, float]:
    """Success rate and mean steps to success of uniformly random actions on ``episodes``
    layouts: the level below which a trained policy has learned nothing (same keys as
    :func:`scripted_references`' entries)."""
    summary = play_episodes(RandomPolicy(seed), config, episodes, seed=seed).summary()
    return {k: summary[k] for k in ("success_rate", "avg_steps", "episodes")}


class GoalCellAnnouncer(TeamAgent):
    """A scripted talking team for the forced-communication variant (goal i is agent i's, and
    each agent sees only its teammate's goal), fully observable: every step each agent
    announces its teammate's goal cell as two tokens, (row, column), and walks (rows first) to
    the cell its teammate announced; before anything is heard it stays. Success then needs the
    messages, so the ablations must find them: the positive control of the measurements."""

    talks = True

    def __init__(self, config: GridConfig) -> None:
        super().__init__()
        if not config.forced_communication or config.vision_range is not None:
            raise ValueError(
                "GoalCellAnnouncer plays the fully observable forced-communication "
                f"variant, got {config}"
            )
        self.config = config
        self.message_range, self.message_count = config.grid_size, 2
        self._unused = torch.nn.Parameter(torch.zeros(()))  # so that .parameters() is not empty

    @classmethod
    def from_config(cls, cfg) -> GoalCellAnnouncer:
        """The announcer for ``cfg``'s environment."""
        return cls(cfg.env_config())

    def forward(self, obs_stack: torch.Tensor, received: torch.Tensor, **_: object) -> AgentOutput:
        """Deterministic actions and messages from the newest frame and the heard message."""
        cfg = self.config
        scale = (cfg.grid_size - 1) if cfg.normalize else 1
        frame = torch.round(obs_stack[..., -cfg.obs_dim :][..., :8] * scale)
        own, goal_a = frame[..., 0:2], frame[..., 4:6]  # goal_a: the teammate's goal
        mate_goal = own + goal_a if cfg.obs_encoding == "relative" else goal_a
        message = mate_goal.long().clamp(0, cfg.grid_size - 1)  # (N, 2, 2): (row, column)
        heard = received >= 0
        target = torch.where(heard, received, own.long())  # nothing heard yet: stay
        d = target - own.long()
        action = torch.where(d[..., 1] > 0, 4, torch.where(d[..., 1] < 0, 3, 0))
        action = torch.where(d[..., 0] > 0, 2, torch.where(d[..., 0] < 0, 1, action))
        action_logits = 50.0 * torch.nn.functional.one_hot(action, NUM_ACTIONS).float()
        message_logits = 50.0 * torch.nn.functional.one_hot(message, cfg.grid_size).float()
        return AgentOutput(action_logits, torch.zeros(action.shape), message_logits)
