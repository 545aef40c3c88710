"""The paper's cooperative grid world (Section 3 of Hill, Koh & Jishnuanandh, 2025).

Two agents must occupy two distinct goals on an X x X grid.

| Property            | Value                                                                   |
|---------------------|-------------------------------------------------------------------------|
| Import              | ``from plancomm.env import parallel_env, env``                          |
| Version             | ``plancomm_gridworld_v0``                                               |
| Agents              | ``agents = ["agent_0", "agent_1"]``                                     |
| Actions             | ``Discrete(5)``: 0 stay, 1 up (row-1), 2 down (row+1), 3 left (col-1),  |
|                     | 4 right (col+1); a move into a wall leaves the agent in place           |
| Observations        | ``Box(float32)``, one frame (agents stack frames themselves):           |
|                     | full view: 8 = own (row, col), mate, goal_a, goal_b;                    |
|                     | partial view: 11 = the same 8 (0 where unseen) + 3 visibility flags     |
| Observation values  | ``relative`` (default): own position absolute, others as offsets from   |
|                     | it; ``absolute``: all as grid coordinates; divided by X-1 unless        |
|                     | ``normalize=False``                                                     |
| Goal order          | agent_1 sees goal_a/goal_b swapped in a random half of the episodes     |
|                     | (``shuffle_goals=True``, the paper's symmetry breaking)                 |
| Reward (shared)     | ``-0.01 + 1.0 [both on goals, different goals] - 0.1 [both on one goal]``|
|                     | i.e. 0.99 on success, -0.11 per shared-goal step, -0.01 otherwise       |
| Termination         | success (both agents, at once)                                          |
| Truncation          | ``max_cycles`` steps (default 200) without success                      |
| State               | ``state()``: int64 ``[a0_row, a0_col, a1_row, a1_col, g0_row, g0_col,   |
|                     | g1_row, g1_col]``                                                       |
| Render modes        | ``rgb_array`` (uint8 image), ``ansi`` (text)                            |

Arguments of ``parallel_env`` / ``env``:

* ``grid_size`` (int >= 2, default 6): X.
* ``vision_range`` (None or int >= 0, default None): None is fully observable; an int is the
  Chebyshev radius within which the teammate and goals are seen.
* ``max_cycles`` (int >= 1, default 200).
* ``render_mode`` (None, ``"rgb_array"``, ``"ansi"``).
* ``obs_encoding`` (``"relative"`` or ``"absolute"``, default ``"relative"``).
* ``shuffle_goals`` (bool, default True).
* ``forced_communication`` (bool, default False): the appendix's variant in which goal i belongs
  to agent i, success needs each agent on its own goal, and each agent sees only its teammate's
  goal (slot goal_a, at any distance; slot goal_b, its own goal, is always masked).
* ``normalize`` (bool, default True).
* ``goals_visible`` (bool, default False; needs a ``vision_range``): the intention variant, in
  which both goals are seen at any distance and the teammate only within ``vision_range``, so
  the agents must agree who takes which goal.

``reset(seed=None, options={"layout": {"agents": [(r, c), (r, c)], "goals": [(r, c), (r, c)]}})``
places a given layout. The rules are implemented once, in :mod:`plancomm.env.core`
(``GridCore``, B environments stepped at once on torch tensors); the classes here wrap it.
"""

from ..names import ACTION_NAMES, NUM_ACTIONS
from .core import (
    MOVES,
    REWARD_COLLISION,
    REWARD_SUCCESS,
    STEP_PENALTY,
    GridConfig,
    GridCore,
    outcome_tables,
)
from .pettingzoo import ENV_NAME, GridWorldParallelEnv, env, parallel_env, raw_env
from .render import render_ansi, render_rgb

__all__ = [
    "ACTION_NAMES",
    "ENV_NAME",
    "MOVES",
    "NUM_ACTIONS",
    "REWARD_COLLISION",
    "REWARD_SUCCESS",
    "STEP_PENALTY",
    "GridConfig",
    "GridCore",
    "GridWorldParallelEnv",
    "env",
    "outcome_tables",
    "parallel_env",
    "raw_env",
    "render_ansi",
    "render_rgb",
]
