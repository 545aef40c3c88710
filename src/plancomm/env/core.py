"""The grid world's dynamics, once, as a batched core on torch tensors.

``GridCore`` steps ``B`` independent copies of the paper's environment (Section 3.2) at once on
any torch device. The PettingZoo classes in :mod:`plancomm.env.pettingzoo` wrap it with
``B = 1``; the trainers use it directly. Every rule of the environment lives here and nowhere
else: moves and walls, the team reward, termination and truncation, random layouts and the
observation encodings.

State of environment ``b``:

* ``pos[b]``: an integer tensor of shape ``(4, 2)``, the ``(row, col)`` of agent 0, agent 1,
  goal 0 and goal 1, in that order (``state()`` flattens it to the paper's 8 integers);
* ``t[b]``: the number of steps taken in the current episode;
* ``swap[b]``: whether agent 1 sees the two goals in the opposite order this episode (the
  paper's symmetry-breaking shuffle; always ``False`` when ``shuffle_goals`` is off).
"""

from __future__ import annotations

import operator
import os
from dataclasses import dataclass
from typing import Literal

import torch

from ..names import OBS_ENCODINGS

ObsEncoding = Literal["relative", "absolute"]

#: Action index -> (d_row, d_col): 0 stay, 1 up (row-1), 2 down (row+1), 3 left (col-1), 4 right.
MOVES = ((0, 0), (-1, 0), (1, 0), (0, -1), (0, 1))

#: The team reward's three terms (Section 3.2 of the paper).
STEP_PENALTY = -0.01
SUCCESS_BONUS = 1.0
COLLISION_PENALTY = -0.10
REWARD_SUCCESS = STEP_PENALTY + SUCCESS_BONUS  # 0.99 on the step both agents reach distinct goals
REWARD_COLLISION = STEP_PENALTY + COLLISION_PENALTY  # -0.11 on a step both stand on one goal

#: Names of the observation vector's entries, per frame (see ``GridConfig.obs_dim``).
COORD_FIELDS = (
    "self_row",
    "self_col",
    "mate_row",
    "mate_col",
    "goal_a_row",
    "goal_a_col",
    "goal_b_row",
    "goal_b_col",
)
FLAG_FIELDS = ("mate_visible", "goal_a_visible", "goal_b_visible")


@dataclass(frozen=True)
class GridConfig:
    """The environment's arguments, validated once; shared by the core and the wrappers."""

    grid_size: int = 6
    """X of the X x X grid (the paper uses 6, 10 and 15); at least 2, so four cells exist."""
    vision_range: int | None = None
    """``None``: fully observable. An int >= 0: an agent sees the teammate and a goal only within
    this Chebyshev distance (a square window of side ``2 * vision_range + 1``)."""
    max_cycles: int = 200
    """Steps after which an unfinished episode is truncated (the paper's 200)."""
    obs_encoding: ObsEncoding = "relative"
    """``"relative"``: the teammate and goals as offsets from the agent; ``"absolute"``: as grid
    coordinates. The agent's own position is absolute in both."""
    shuffle_goals: bool = True
    """Randomise, per episode, the order in which agent 1 sees the two goals (the paper's
    symmetry breaking); off, both agents see goal 0 first and "agent i takes goal i" works."""
    forced_communication: bool = False
    """The appendix's variant: goal i belongs to agent i, success needs each agent on its own
    goal, and each agent sees only its teammate's goal (at any distance, whatever
    ``vision_range`` says), so success needs communication."""
    normalize: bool = True
    """Divide coordinates and offsets by ``grid_size - 1`` so observations lie in [-1, 1]."""
    goals_visible: bool = False
    """The intention variant: both goals are seen at any distance, the teammate only within
    ``vision_range``, so the agents know where the goals are but not who is nearer to which:
    they must agree who takes which goal. Needs a ``vision_range``."""

    def __post_init__(self) -> None:
        if isinstance(self.grid_size, bool) or not isinstance(self.grid_size, int):
            raise ValueError(f"grid_size must be an int >= 2, got {self.grid_size!r}")
        if self.grid_size < 2:
            raise ValueError(
                f"grid_size must be >= 2 so that two agents and two goals fit on four distinct "
                f"cells, got {self.grid_size}"
            )
        if self.vision_range is not None and (
            isinstance(self.vision_range, bool)
            or not isinstance(self.vision_range, int)
            or self.vision_range < 0
        ):
            raise ValueError(
                f"vision_range must be None (fully observable) or an int >= 0, "
                f"got {self.vision_range!r}"
            )
        if (
            isinstance(self.max_cycles, bool)
            or not isinstance(self.max_cycles, int)
            or self.max_cycles < 1
        ):
            raise ValueError(f"max_cycles must be an int >= 1, got {self.max_cycles!r}")
        if self.obs_encoding not in OBS_ENCODINGS:
            raise ValueError(
                f"obs_encoding must be one of {', '.join(OBS_ENCODINGS)}, got {self.obs_encoding!r}"
            )
        if self.goals_visible and (self.vision_range is None or self.forced_communication):
            raise ValueError(
                f"goals_visible=True shows both goals while the teammate stays hidden beyond "
                f"vision_range: it needs an int vision_range and forced_communication=False, "
                f"got vision_range={self.vision_range!r}, "
                f"forced_communication={self.forced_communication!r}"
            )

    @property
    def partially_observable(self) -> bool:
        """Whether observations carry visibility flags (partial observability or the forced
        communication variant, where one goal is always hidden)."""
        return self.vision_range is not None or self.forced_communication

    @property
    def obs_dim(self) -> int:
        """Length of one observation frame: 8 coordinates, plus 3 visibility flags if masked."""
        return len(COORD_FIELDS) + (len(FLAG_FIELDS) if self.partially_observable else 0)

    @property
    def obs_fields(self) -> tuple[str, ...]:
        """Names of the entries of one observation frame, in order."""
        return COORD_FIELDS + (FLAG_FIELDS if self.partially_observable else ())

    @property
    def obs_bounds(self) -> tuple[float, float]:
        """Lowest and highest value any observation entry can take."""
        hi = 1.0 if self.normalize else float(self.grid_size - 1)
        lo = -hi if self.obs_encoding == "relative" else 0.0
        return lo, hi


# For each swap bit, the entity order [self, mate, goal_a, goal_b] seen by agent 0 and agent 1
# (indices into the 4 entities agent0, agent1, goal0, goal1).
_VIEW_ORDER = (((0, 1, 2, 3), (1, 0, 2, 3)), ((0, 1, 2, 3), (1, 0, 3, 2)))
# Forced communication: agent i sees [self, mate, teammate's goal, own goal (always hidden)].
_FORCED_ORDER = ((0, 1, 3, 2), (1, 0, 2, 3))


def outcome_tables(forced_communication: bool = False) -> tuple[list[float], list[bool]]:
    """The team reward and success for every outcome of a step, as two 9-entry tables.

    An outcome is ``3 * g0 + g1`` where ``g_i`` is the goal agent ``i`` stands on after the
    joint move (0: none, 1: goal 0, 2: goal 1). This is the reward rule of the paper written
    out once; the core looks rewards up in these tables instead of branching.
    """
    rewards, successes = [], []
    for g0 in range(3):
        for g1 in range(3):
            both_on_goals = g0 > 0 and g1 > 0
            collision = both_on_goals and g0 == g1  # both agents on the same goal
            if forced_communication:  # goal i belongs to agent i
                success = g0 == 1 and g1 == 2
            else:
                success = both_on_goals and g0 != g1
            rewards.append(STEP_PENALTY + SUCCESS_BONUS * success + COLLISION_PENALTY * collision)
            successes.append(success)
    return rewards, successes


def fresh_seed() -> int:
    """A seed from the operating system, for resets that are not given one."""
    return int.from_bytes(os.urandom(8), "little") & ((1 << 63) - 1)


def parse_layout(layout: dict, grid_size: int) -> list[tuple[int, int]]:
    """Validate a layout ``{"agents": [(r, c), (r, c)], "goals": [(r, c), (r, c)]}`` and return
    its four cells in the order agent 0, agent 1, goal 0, goal 1."""
    if not isinstance(layout, dict) or set(layout) != {"agents", "goals"}:
        raise ValueError(
            f"a layout must be a dict with exactly the keys 'agents' and 'goals', got {layout!r}"
        )
    cells: list[tuple[int, int]] = []
    for key in ("agents", "goals"):
        group = layout[key]
        if not hasattr(group, "__len__") or isinstance(group, str | dict) or len(group) != 2:
            raise ValueError(f"layout[{key!r}] must hold two (row, col) cells, got {group!r}")
        for cell in group:
            try:
                if isinstance(cell, str | bytes) or len(cell) != 2:
                    raise TypeError
                if any(isinstance(v, bool) for v in cell):
                    raise TypeError
                r, c = (operator.index(v) for v in cell)
            except TypeError:
                raise ValueError(
                    f"a layout cell must be a (row, col) pair of ints, got {cell!r}"
                ) from None
            if not (0 <= r < grid_size and 0 <= c < grid_size):
                raise ValueError(
                    f"layout cell {(r, c)} is outside the {grid_size}x{grid_size} grid "
                    f"(rows and columns run 0..{grid_size - 1})"
                )
            cells.append((r, c))
    if len(set(cells)) != 4:
        raise ValueError(f"the layout's four cells must be distinct, got {cells}")
    return cells


class GridCore:
    """``num_envs`` copies of the grid world, stepped together on one torch device.

    ``reset()`` starts every copy; ``step(actions)`` applies a joint action to each copy and
    returns its reward and episode flags; ``observe()`` encodes what each agent sees;
    ``reset_envs(mask)`` starts new episodes where ``mask`` is true (the trainers' auto-reset).
    """

    def __init__(
        self,
        config: GridConfig | None = None,
        num_envs: int = 1,
        device: str | torch.device = "cpu",
        seed: int | None = None,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        self.config = config if config is not None else GridConfig()
        self.num_envs = num_envs
        self.device = torch.device(device)
        cfg = self.config
        x = cfg.grid_size
        self.generator = torch.Generator(device=self.device)
        self.generator.manual_seed(fresh_seed() if seed is None else seed)
        dev = self.device
        # Positions are small integers held as float32: exact, and no casts in the hot path.
        self.pos = torch.zeros(num_envs, 4, 2, device=dev)
        self.t = torch.zeros(num_envs, dtype=torch.long, device=dev)
        self.swap = torch.zeros(num_envs, dtype=torch.bool, device=dev)
        self._moves = torch.tensor(MOVES, dtype=torch.float32, device=dev)
        self._cell_weights = torch.tensor([float(x), 1.0], device=dev)
        # outcome code = 3 * (agent 0's goal) + (agent 1's goal), goals numbered 1 and 2, as a
        # dot product with the flattened (agent, goal) match matrix a0g0, a0g1, a1g0, a1g1.
        self._code_weights = torch.tensor([3.0, 6.0, 1.0, 2.0], device=dev)
        self._agents = self.pos[:, :2]  # a view: in-place moves update the state
        rewards, successes = outcome_tables(cfg.forced_communication)
        self._reward_table = torch.tensor(rewards, dtype=torch.float32, device=dev)
        self._success_table = torch.tensor(successes, dtype=torch.bool, device=dev)
        order = _FORCED_ORDER if cfg.forced_communication else None
        table = [order, order] if order is not None else _VIEW_ORDER
        # (2 swap values, 2 observers * 4 entities, 2 coords) gather indices
        self._order_table = (
            torch.tensor(table, dtype=torch.long, device=dev).view(2, 8, 1).expand(2, 8, 2)
        )
        self._gather_index = self._order_table[self.swap.long()].contiguous()
        self._refresh_caches()
        self._scale = 1.0 / (x - 1) if cfg.normalize else 1.0
        self._po_scale = torch.tensor([self._scale] * 8 + [1.0] * 3, device=dev)
        if cfg.forced_communication:
            # goal_a (the teammate's goal) always visible, goal_b (one's own) never.
            self._forced_goal_flags = torch.tensor([True, False], device=dev)

    # ------------------------------------------------------------------ state
    def state(self) -> torch.Tensor:
        """Global state, shape ``(B, 8)``: a0_row, a0_col, a1_row, a1_col, g0_row, ... g1_col."""
        return self.pos.view(self.num_envs, 8).long()

    @property
    def agents(self) -> torch.Tensor:
        """Agent positions, shape ``(B, 2, 2)`` (a view of the state)."""
        return self.pos[:, :2]

    @property
    def goals(self) -> torch.Tensor:
        """Goal positions, shape ``(B, 2, 2)`` (a view of the state)."""
        return self.pos[:, 2:]

    # ------------------------------------------------------------------ resets
    def seed(self, seed: int) -> None:
        """Re-seed the generator behind layouts and goal-order shuffles."""
        self.generator.manual_seed(seed)

    def reset(self, seed: int | None = None, layout: dict | None = None) -> torch.Tensor:
        """Start a new episode in every copy and return the observations ``(B, 2, obs_dim)``.

        ``layout`` places the same given cells in every copy (the goal-order shuffle is still
        drawn at random); without it, four distinct cells are drawn per copy.
        """
        if seed is not None:
            self.seed(seed)
        everything = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        if layout is not None:
            cells = parse_layout(layout, self.config.grid_size)
            self.pos[:] = torch.tensor(cells, dtype=torch.float32, device=self.device)
            self.t.zero_()
            self._draw_swap(everything)
            self._refresh_caches()
        else:
            self.reset_envs(everything)
        return self.observe()

    def reset_envs(self, mask: torch.Tensor) -> None:
        """Start new random episodes in the copies where ``mask`` (shape ``(B,)``) is true."""
        idx = mask.nonzero().squeeze(1)
        n = idx.numel()
        if n == 0:
            return
        x = self.config.grid_size
        noise = torch.rand(n, x * x, generator=self.generator, device=self.device)
        cells = noise.topk(4, dim=1).indices  # 4 distinct cells, in random order
        self.pos[idx] = torch.stack((cells // x, cells % x), dim=-1).float()
        self.t[idx] = 0
        self._draw_swap(mask, idx)
        self._refresh_caches(idx)

    def _draw_swap(self, mask: torch.Tensor, idx: torch.Tensor | None = None) -> None:
        if idx is None:
            idx = mask.nonzero().squeeze(1)
        if self.config.shuffle_goals and not self.config.forced_communication:
            bits = torch.randint(0, 2, (idx.numel(),), generator=self.generator, device=self.device)
            self.swap[idx] = bits.bool()
        else:
            self.swap[idx] = False

    def _refresh_caches(self, idx: torch.Tensor | None = None) -> None:
        x = self.config.grid_size
        g = self.pos[:, 2:]
        self._goal_cells = (g[..., 0] * x + g[..., 1]).unsqueeze(1)  # (B, 1, goal)
        if idx is None:
            self._gather_index = self._order_table[self.swap.long()].contiguous()
        else:
            self._gather_index[idx] = self._order_table[self.swap[idx].long()]

    # ------------------------------------------------------------------ dynamics
    def step(self, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Apply the joint actions ``(B, 2)`` (ints in 0..4) to every copy.

        Returns ``(reward, terminated, truncated)``, each of shape ``(B,)``: the team reward
        ``-0.01 + 1.0 [both on goals, different goals] - 0.1 [both on the same goal]``,
        success, and ``t >= max_cycles`` without success. Does not reset finished copies.
        """
        b = self.num_envs
        moves = self._moves.index_select(0, actions.reshape(-1)).view(b, 2, 2)
        agents = self._agents.add_(moves).clamp_(0, self.config.grid_size - 1)  # walls
        # Which goal each agent stands on: 0 none, 1 goal 0, 2 goal 1; then one outcome code
        # 3 * (agent 0's goal) + (agent 1's goal) indexes the reward and success tables.
        cells = agents @ self._cell_weights  # (B, 2) cell index row * X + col
        on = cells.unsqueeze(2) == self._goal_cells  # (B, agent, goal): agent on goal?
        code = (on.view(b, 4).float() @ self._code_weights).long()
        reward = self._reward_table.index_select(0, code)
        success = self._success_table.index_select(0, code)
        self.t += 1
        truncated = (self.t >= self.config.max_cycles) & ~success
        return reward, success, truncated

    def step_autoreset(
        self, actions: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """``step``, then reset the copies that finished; returns ``(obs, reward, terminated,
        truncated)`` with the observations of the new episodes where one ended."""
        reward, terminated, truncated = self.step(actions)
        self.reset_envs(terminated | truncated)
        return self.observe(), reward, terminated, truncated

    # ------------------------------------------------------------------ observations
    def observe(self) -> torch.Tensor:
        """Each agent's observation frame, shape ``(B, 2, obs_dim)``, float32.

        Per agent, the entities are ordered [self, mate, goal_a, goal_b] (goal_a/goal_b is goal
        0/1, swapped for agent 1 where ``swap``; in the forced variant goal_a is the teammate's
        goal and goal_b one's own). Coordinates come first, ``(row, col)`` per entity; with
        partial observability three flags follow (mate, goal_a, goal_b visible) and an unseen
        entity's coordinates are 0.
        """
        cfg = self.config
        b = self.num_envs
        view = self.pos.gather(1, self._gather_index).view(b, 2, 4, 2)
        own = view[:, :, :1]
        others = view[:, :, 1:]
        offsets = others - own
        coords = offsets if cfg.obs_encoding == "relative" else others
        if cfg.partially_observable:
            if cfg.vision_range is None:
                visible = torch.ones(b, 2, 3, dtype=torch.bool, device=self.device)
            else:
                visible = offsets.abs().amax(-1) <= cfg.vision_range  # Chebyshev window
            if cfg.forced_communication:  # at any distance, whatever vision_range says
                visible = visible.clone()
                visible[:, :, 1:] = self._forced_goal_flags
            elif cfg.goals_visible:  # both goals at any distance, the teammate within range
                visible = visible.clone()
                visible[:, :, 1:] = True
            coords = torch.where(visible.unsqueeze(-1), coords, 0.0)  # hide unseen entities
            frame = torch.cat(
                (own.reshape(b, 2, 2), coords.reshape(b, 2, 6), visible.float()), dim=-1
            )
            return frame * self._po_scale  # coordinates scaled, flags left as 0/1
        frame = torch.cat((own, coords), dim=2).view(b, 2, 8)
        return frame * self._scale
