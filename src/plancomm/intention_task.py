"""The intention task's yardsticks: a team that never talks and follows a convention, and a team
that announces the goal it intends to take.

On the intention variant (``GridConfig(goals_visible=True)``) both agents see both goals at any
distance and their teammate only within ``vision_range``. Who should take which goal depends on
where both agents stand, and each knows only where it stands itself. A fixed convention ("agent
0 takes the goal that comes first in reading order") always works, but often sends both agents
the long way; announcing one's intended goal and how strongly one prefers it lets the team pick
the shorter assignment, one step late (a message is heard the step after it is sent). The
episode's time limit (``max_cycles``) is what turns the shorter assignment into success:
:func:`intention_references` measures both teams under it, beside the random policy and the
all-seeing oracle.
"""

from __future__ import annotations

import torch

from .agents.common import AgentOutput, TeamAgent
from .env.core import GridConfig, GridCore
from .names import NUM_ACTIONS
from .rollout import play_episodes
from .scripted import OraclePolicy, RandomPolicy, step_towards

#: Logit of a scripted choice: large enough that sampling it is the argmax.
_SURE = 50.0


def _labelled_goals(goals: torch.Tensor, grid_size: int) -> torch.Tensor:
    """The two goals ``(..., 2, 2)`` in reading order (the lower cell index first): a labelling
    both agents compute alike from what they both see, whatever order each is shown."""
    cells = goals[..., 0] * grid_size + goals[..., 1]
    later = (cells[..., 0] > cells[..., 1]).unsqueeze(-1).unsqueeze(-1)
    return torch.where(later, goals.flip(-2), goals)


class ConventionPolicy:
    """Two agents that never talk: agent 0 walks (rows first) to the goal that comes first in
    reading order, agent 1 to the other. Reads only what each agent sees on the intention
    variant (its own cell and both goals)."""

    def __call__(self, obs: torch.Tensor, core: GridCore) -> torch.Tensor:
        """Joint actions ``(B, 2)``."""
        goals = _labelled_goals(core.goals, core.config.grid_size)  # (B, 2, 2): goal 0, goal 1
        return step_towards(core.agents, goals)  # agent i to labelled goal i


def _first_move(own: torch.Tensor, target: torch.Tensor, other: torch.Tensor) -> torch.Tensor:
    """Towards ``target``, by a move that also approaches ``other`` where one exists (rows
    first): before anything is heard, a step that keeps both goals as near as it can."""
    d_t, d_o = target - own, other - own
    action = step_towards(own, target)
    share_col = (torch.sign(d_t[..., 1]) == torch.sign(d_o[..., 1])) & (d_t[..., 1] != 0)
    share_row = (torch.sign(d_t[..., 0]) == torch.sign(d_o[..., 0])) & (d_t[..., 0] != 0)
    col_move = torch.where(d_t[..., 1] > 0, 4, 3)
    row_move = torch.where(d_t[..., 0] > 0, 2, 1)
    action = torch.where(share_col, col_move, action)
    return torch.where(share_row, row_move, action)


class IntentAnnouncer(TeamAgent):
    """A scripted talking team for the intention variant. On an episode's first step each agent
    announces the goal it prefers (the nearer one, goals labelled in reading order) and by how
    many steps (two tokens: label, margin), and heads for it by a move that approaches both
    goals where it can. On hearing its teammate's announcement it decides once: on a clash (the
    same goal preferred) the agent with the larger margin keeps it (agent 0 on a tie) and the
    other takes the other goal; both decide on the same two announcements, so they always
    agree. Then it walks to its goal and repeats its announcement. The positive control of the
    intention task: its messages are an intention, and the team needs them to beat the
    convention. It remembers its decision per environment (reset when it hears silence, an
    episode's first step), so it plays :func:`~plancomm.rollout.play_episodes`' one episode
    per environment."""

    talks = True

    def __init__(self, config: GridConfig) -> None:
        super().__init__()
        if not config.goals_visible:
            raise ValueError(
                f"IntentAnnouncer plays the intention variant (goals_visible=True), got {config}"
            )
        self.config = config
        self.message_range, self.message_count = max(2, 2 * config.grid_size - 1), 2
        self._unused = torch.nn.Parameter(torch.zeros(()))  # so that .parameters() is not empty
        self._state: tuple[torch.Tensor, torch.Tensor, torch.Tensor] | None = None

    @classmethod
    def from_config(cls, cfg) -> IntentAnnouncer:
        """The announcer for ``cfg``'s environment."""
        return cls(cfg.env_config())

    def _preference(self, frame: torch.Tensor):
        """From one observation frame ``(N, 2, obs_dim)``: own cell, the labelled goals, the
        preferred goal's label and its margin in steps."""
        cfg = self.config
        scale = (cfg.grid_size - 1) if cfg.normalize else 1
        coords = torch.round(frame[..., :8] * scale)
        own = coords[..., 0:2]
        goals = coords[..., 4:8].reshape(*coords.shape[:-1], 2, 2)
        if cfg.obs_encoding == "relative":
            goals = goals + own.unsqueeze(-2)
        goals = _labelled_goals(goals, cfg.grid_size)
        dist = (goals - own.unsqueeze(-2)).abs().sum(-1)  # (N, 2, goal)
        near = (dist[..., 1] < dist[..., 0]).long()  # ties: goal 0
        margin = (dist[..., 0] - dist[..., 1]).abs().long().clamp(max=self.message_range - 1)
        return own, goals, near, margin

    def forward(self, obs_stack: torch.Tensor, received: torch.Tensor, **_: object) -> AgentOutput:
        """Deterministic actions and messages from the newest frame, the heard message and the
        decision remembered for each environment."""
        own, goals, near, margin = self._preference(obs_stack[..., -self.config.obs_dim :])
        heard = received[..., 0] >= 0
        if self._state is None or self._state[0].shape != near.shape:
            self._state = (near.clone(), torch.stack((near, margin), -1), torch.zeros_like(heard))
        target, said, decided = self._state
        fresh = ~heard  # an episode's first step: announce the preference, decide nothing yet
        target = torch.where(fresh, near, target)
        said = torch.where(fresh.unsqueeze(-1), torch.stack((near, margin), -1), said)
        decided = decided & ~fresh
        deciding = heard & ~decided
        agent0 = torch.tensor([True, False], device=near.device).expand_as(near)
        keeps = (said[..., 1] > received[..., 1]) | ((said[..., 1] == received[..., 1]) & agent0)
        clash = received[..., 0] == said[..., 0]
        choice = torch.where(clash & ~keeps, 1 - said[..., 0], said[..., 0])
        target = torch.where(deciding, choice, target)
        decided = decided | deciding
        self._state = (target, said, decided)
        pick = lambda k: goals.gather(-2, k.view(*k.shape, 1, 1).expand(-1, -1, 1, 2)).squeeze(-2)  # noqa: E731
        target_cell, other_cell = pick(target), pick(1 - target)
        action = torch.where(
            decided, step_towards(own, target_cell), _first_move(own, target_cell, other_cell)
        )
        action_logits = _SURE * torch.nn.functional.one_hot(action, NUM_ACTIONS).float()
        message_logits = _SURE * torch.nn.functional.one_hot(said, self.message_range).float()
        return AgentOutput(action_logits, torch.zeros(action.shape), message_logits)


def intention_references(config, episodes: int, seed: int = 0) -> dict[str, dict]:
    """Success rate and mean steps to success of the random policy, the convention team, the
    announcing team (real messages, and another episode's: ``announcer_shuffled``) and the
    oracle on the same ``episodes`` layouts of the intention variant ``config`` (a
    :class:`~plancomm.config.Config`, whose frame stack the announcer uses)."""
    from .config import Config

    if not isinstance(config, Config) or not config.goals_visible:
        raise ValueError(
            f"intention_references needs a Config of the intention variant "
            f"(goals_visible=True), got {config!r}"
        )
    env = config.env_config()
    announcer = IntentAnnouncer.from_config(config)
    traces = {
        "random": play_episodes(RandomPolicy(seed), env, episodes, seed=seed),
        "convention": play_episodes(ConventionPolicy(), env, episodes, seed=seed),
        "announcer": play_episodes(announcer, config, episodes, seed=seed),
        "announcer_shuffled": play_episodes(
            announcer, config, episodes, seed=seed, ablate="shuffle"
        ),
        "oracle": play_episodes(OraclePolicy(), env, episodes, seed=seed),
    }
    return {
        name: {k: t.summary()[k] for k in ("success_rate", "avg_steps", "episodes")}
        for name, t in traces.items()
    }
