"""PettingZoo wrappers over the batched core (``B = 1``): the ParallelEnv and its AEC twin."""

from __future__ import annotations

import operator
from typing import Any, ClassVar

import gymnasium
import numpy as np
import torch
from pettingzoo import ParallelEnv
from pettingzoo.utils import parallel_to_aec, wrappers

from ..names import NUM_ACTIONS
from .core import GridConfig, GridCore, ObsEncoding
from .render import RENDER_MODES, render_ansi, render_rgb

AGENTS = ("agent_0", "agent_1")
ENV_NAME = "plancomm_gridworld_v0"


class GridWorldParallelEnv(ParallelEnv):
    """The paper's two-agent, two-goal grid world as a PettingZoo ``ParallelEnv``.

    See :mod:`plancomm.env` for the full specification. Each instance owns a one-copy
    :class:`~plancomm.env.core.GridCore`, so the rules are exactly the trainers' rules.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": list(RENDER_MODES),
        "name": ENV_NAME,
        "is_parallelizable": True,
        "render_fps": 4,
    }

    def __init__(
        self,
        grid_size: int = 6,
        vision_range: int | None = None,
        max_cycles: int = 200,
        render_mode: str | None = None,
        obs_encoding: ObsEncoding = "relative",
        shuffle_goals: bool = True,
        forced_communication: bool = False,
        normalize: bool = True,
        goals_visible: bool = False,
    ) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be None or one of {list(RENDER_MODES)}, got {render_mode!r}"
            )
        self.config = GridConfig(
            grid_size=grid_size,
            vision_range=vision_range,
            max_cycles=max_cycles,
            obs_encoding=obs_encoding,
            shuffle_goals=shuffle_goals,
            forced_communication=forced_communication,
            normalize=normalize,
            goals_visible=goals_visible,
        )
        self.render_mode = render_mode
        self.core = GridCore(self.config, num_envs=1)
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        lo, hi = self.config.obs_bounds
        low = np.full(self.config.obs_dim, lo, dtype=np.float32)
        high = np.full(self.config.obs_dim, hi, dtype=np.float32)
        if self.config.partially_observable:  # flags live in {0, 1}
            low[-3:], high[-3:] = 0.0, 1.0
        self.observation_spaces = {
            a: gymnasium.spaces.Box(low=low, high=high, dtype=np.float32) for a in AGENTS
        }
        self.action_spaces = {a: gymnasium.spaces.Discrete(NUM_ACTIONS) for a in AGENTS}
        x = self.config.grid_size
        self.state_space = gymnasium.spaces.Box(low=0, high=x - 1, shape=(8,), dtype=np.int64)

    # PettingZoo asks for the very same space object on every call.
    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        """The observation space of ``agent`` (one frame; frame stacking belongs to agents)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        """``Discrete(5)``: 0 stay, 1 up, 2 down, 3 left, 4 right."""
        return self.action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        """Start an episode; ``options={"layout": {...}}`` places given cells."""
        layout = (options or {}).get("layout")
        obs = self.core.reset(seed=seed, layout=layout).numpy()[0]
        self.agents = list(AGENTS)
        return {"agent_0": obs[0], "agent_1": obs[1]}, {"agent_0": {}, "agent_1": {}}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Apply one joint action; both agents must act while the episode runs."""
        if not self.agents:
            raise ValueError("step() called on a finished episode: call reset() first")
        if len(actions) != 2 or "agent_0" not in actions or "agent_1" not in actions:
            raise ValueError(
                f"actions must name exactly the agents {self.agents}, got {sorted(actions)}"
            )
        joint = [0, 0]
        for i, agent in enumerate(AGENTS):
            a = actions[agent]
            try:
                if isinstance(a, bool | np.bool_):
                    raise TypeError
                a = operator.index(a)
            except TypeError:
                raise ValueError(
                    f"action of {agent} must be an int in 0..{NUM_ACTIONS - 1}, got {a!r}"
                ) from None
            if not 0 <= a < NUM_ACTIONS:
                raise ValueError(
                    f"action of {agent} must be an int in 0..{NUM_ACTIONS - 1}, got {a}"
                )
            joint[i] = a
        # No autograd context needed: the core's tensors never require grad.
        reward_t, term_t, trunc_t = self.core.step(torch.tensor([joint]))
        obs = self.core.observe().numpy()[0]
        reward = reward_t.item()
        term = term_t.item()
        trunc = trunc_t.item()
        self.agents = [] if (term or trunc) else self.agents
        info = {"success": term}
        return (
            {"agent_0": obs[0], "agent_1": obs[1]},
            {"agent_0": reward, "agent_1": reward},
            {"agent_0": term, "agent_1": term},
            {"agent_0": trunc, "agent_1": trunc},
            {"agent_0": info, "agent_1": dict(info)},
        )

    def state(self) -> np.ndarray:
        """Global state: ``[a0_row, a0_col, a1_row, a1_col, g0_row, g0_col, g1_row, g1_col]``."""
        return self.core.state().numpy()[0]

    def render(self) -> np.ndarray | str | None:
        """``rgb_array``: the board as a uint8 image; ``ansi``: as text; ``None``: nothing."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; nothing drawn")
            return None
        state = self.state()
        if self.render_mode == "rgb_array":
            return render_rgb(state, self.config.grid_size, self.config.vision_range)
        return render_ansi(state, self.config.grid_size, self.config.vision_range)

    def close(self) -> None:
        """Nothing to release: the environment holds no windows or files."""


def parallel_env(**kwargs: Any) -> GridWorldParallelEnv:
    """The ParallelEnv (PettingZoo's factory convention); kwargs as in the module docstring."""
    return GridWorldParallelEnv(**kwargs)


def raw_env(**kwargs: Any):
    """The AEC version without the order-enforcing wrappers."""
    return parallel_to_aec(parallel_env(**kwargs))


def env(**kwargs: Any):
    """The AEC version, through PettingZoo's conversion and its usual wrappers."""
    aec = raw_env(**kwargs)
    aec = wrappers.AssertOutOfBoundsWrapper(aec)
    return wrappers.OrderEnforcingWrapper(aec)
