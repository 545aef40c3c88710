# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Chapter 1. The environment: a Dec-POMDP you can draw
#
# Every result in the paper, and every experiment in this book, happens in one small world: an
# $X \times X$ grid with two agents and two goals. Before we train anything we want to know that
# world completely: what an agent is allowed to do, what it sees, what the team is rewarded
# for, and how well agents that learn *nothing* do in it. The last point matters more than it
# seems. A uniformly random policy gives us a floor that any learned agent must beat, and a
# scripted agent that sees everything gives us a ceiling that none can exceed. Every number in
# the later chapters should be read between those two.
#
# The plan of the chapter:
#
# 1. the paper's Dec-POMDP tuple, element by element, next to the code that implements it,
#    with the exact layout of the observation vector;
# 2. the reward, shown on boards we place by hand;
# 3. full versus partial observation, drawn and printed;
# 4. our rendering of the paper's (empty) Figure 1;
# 5. a whole episode, replayed as an animation;
# 6. the floor: a random policy at $6 \times 6$, $10 \times 10$ and $15 \times 15$;
# 7. the ceiling: a scripted oracle and the exact optimum;
# 8. the batched torch core that the trainers use, against the PettingZoo wrapper;
# 9. what we found, and exercises.
#
# All the environment's rules live in `plancomm.env.core` (`GridCore`); the PettingZoo classes
# in `plancomm.env.pettingzoo` are thin wrappers around it. The chapter reads the compute
# budget from `PLANCOMM_BUDGET` (default `quick`): it sets how many episodes we evaluate,
# how long the animation may be and how long the throughput measurement runs.

# %%
import inspect

import numpy as np
import pandas as pd
import seaborn as sns
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import FuncFormatter, PercentFormatter

from plancomm import paper, plots
from plancomm.bench import BATCH_SIZES, bench_batched, bench_pettingzoo
from plancomm.budgets import get_budget
from plancomm.env import (
    ACTION_NAMES,
    MOVES,
    GridConfig,
    GridCore,
    outcome_tables,
    parallel_env,
    render_ansi,
)
from plancomm.rollout import play_episodes
from plancomm.scripted import OraclePolicy, RandomPolicy, optimal_steps

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")
print(
    f"{budget.eval_episodes} evaluation episodes per setting, animations up to "
    f"{budget.animation_steps} frames, {budget.bench_seconds} s per throughput measurement"
)

# %% [markdown]
# ## 1. The Dec-POMDP, element by element
#
# Section 3.1 of the paper casts the task as a decentralised partially observable Markov
# decision process:
#
# > A Dec-POMDP is a tuple $(\mathcal{I}, \mathcal{S}, \{\mathcal{A}_i\}_{i \in \mathcal{I}},
# > T, R, \{\Omega_i\}_{i \in \mathcal{I}}, O)$
#
# We take the seven elements one at a time and find each in the code. We use the PettingZoo
# `ParallelEnv`, the interface the paper names ("We use the PettingZoo library ... for its
# flexible MARL API"), on the paper's smallest grid.

# %% [markdown]
# ### $\mathcal{I}$: the agents
#
# > $\mathcal{I} = \{1, ..., N\}$ is the set of $N$ agents. In our case, $N=2$.
#
# PettingZoo names agents with strings. The paper's agents 1 and 2 are our `agent_0` and
# `agent_1` (the paper itself switches between "Agent 1/Agent 2" and "agent $i$/agent $j$").

# %%
env = parallel_env(grid_size=6)
print("possible_agents:", env.possible_agents)

# %% [markdown]
# ### $\mathcal{S}$: the state
#
# > $\mathcal{S}$ is the set of environment states. A state $s \in \mathcal{S}$ defines the
# > coordinates of both agents and both goals.
#
# `env.state()` returns exactly that: eight integers, the (row, column) of agent 0, agent 1,
# goal 0 and goal 1. Row 0 is the top of the board.

# %%
env.reset(seed=0)
state = env.state()
print("state():", state)
print("state_space:", env.state_space)
print(render_ansi(state, 6))

# %% [markdown]
# Two more quantities influence what happens next, so strictly they belong to the Markov
# state too: the step counter `t` (an episode is cut off after 200 steps) and a per-episode bit
# `swap` that decides in which order agent 1 sees the two goals (we come back to it below).
# The core keeps both next to the positions:

# %%
print("t =", env.core.t.tolist(), " swap =", env.core.swap.tolist())

# %% [markdown]
# ### $\mathcal{A}_i$: the actions
#
# > $\mathcal{A}_i$ is the set of actions available to agent $i$. ... At each discrete
# > timestep, an agent can choose one of five actions: `stay`, `up`, `down`, `left`, or
# > `right`.
#
# Each agent has a `Discrete(5)` action space. An action is a displacement of the agent's
# (row, column); a move into a wall leaves the agent where it is. The paper does not say what a
# wall does, and this is the simplest reading.

# %%
print("action_space('agent_0'):", env.action_space("agent_0"))
pd.DataFrame(
    {"name": ACTION_NAMES, "d_row": [m[0] for m in MOVES], "d_col": [m[1] for m in MOVES]}
).rename_axis("action")

# %% [markdown]
# ### $T$: the transition
#
# > $T(s' | s, \mathbf{a})$ is the state transition function, which is deterministic in our
# > setup.
#
# The transition is `GridCore.step`. It works on a batch of `B` environments at once: add
# each agent's move, clamp to the board (the walls), then look up the team reward and the
# success flag from which goal each agent stands on. Here it is in full:

# %%
print(inspect.getsource(GridCore.step))

# %% [markdown]
# Determinism means that the same state and the same joint action always give the same next
# state. The only randomness in the environment is at reset (the layout and the goal-order
# bit). To check, we place one layout in two cores seeded differently and play the same
# twenty joint actions in both:

# %%
layout = {"agents": [(0, 0), (5, 5)], "goals": [(2, 3), (4, 1)]}
core_a = GridCore(GridConfig(grid_size=6), seed=1)
core_b = GridCore(GridConfig(grid_size=6), seed=2)
core_a.reset(layout=layout)
core_b.reset(layout=layout)
joint_actions = torch.from_numpy(np.random.default_rng(0).integers(0, 5, size=(20, 1, 2)))
same = True
for a in joint_actions:
    reward_a, _, _ = core_a.step(a)
    reward_b, _, _ = core_b.step(a)
    same &= torch.equal(core_a.state(), core_b.state()) and torch.equal(reward_a, reward_b)
print(f"same states and rewards over {len(joint_actions)} steps: {same}")

# %% [markdown]
# ### $R$: the team reward
#
# > $R(s, \mathbf{a})$ is the shared reward function for the team.
#
# > * $\mathbf{+1.0}$ for success (both agents on different goals).
# > * $\mathbf{-0.10}$ penalty for collision (both agents on the same goal).
# > * $\mathbf{-0.01}$ per-step time penalty to incentivize efficient paths.
#
# We read the three terms as additive: every step costs $0.01$, so the success step pays
# $1.0 - 0.01 = 0.99$ and a step on which both agents stand on one goal pays
# $-0.10 - 0.01 = -0.11$. The reward depends only on where the agents stand *after* the joint
# move, so it fits in a $3 \times 3$ table: which goal agent 0 stands on (none, goal 0,
# goal 1) against which goal agent 1 stands on. The core does not branch on the rules at all;
# it indexes this table, which `outcome_tables` writes out once.

# %%
ON = ["none", "goal 0", "goal 1"]


def outcome_frame(values: list) -> pd.DataFrame:
    """A 9-entry outcome table as 3 x 3: rows agent 0's goal, columns agent 1's."""
    return pd.DataFrame(
        np.reshape(values, (3, 3)),
        index=pd.Index(ON, name="agent 0 on"),
        columns=pd.Index(ON, name="agent 1 on"),
    )


rewards, successes = outcome_tables()
display(outcome_frame(rewards))
outcome_frame(successes).replace({True: "success", False: ""})

# %% [markdown]
# The two success cells are off the diagonal; the diagonal's goal cells are the "collisions".
# Note what the reward does *not* contain: nothing for one agent reaching a goal alone, and
# no extra cost for walking into a wall. The signal is sparse: an agent learns that a goal
# matters only on the step both agents finish together.
#
# ### $\Omega_i$ and $O$: observations
#
# > $\Omega_i$ is the set of observations for agent $i$.
#
# > $O(o | s, \mathbf{a})$ is the observation function, determining the probability of agent
# > $i$ receiving observation $o_i \in \Omega_i$ after joint action $\mathbf{a}$ leads to state
# > $s'$.
#
# Here the observation function is deterministic too: `GridCore.observe()` computes each
# agent's observation from the new state (and the goal-order bit). The observation space is a
# `Box` of one frame; the paper's agents stack the last four frames themselves ("the policy
# network input is a stack of the last four observations"), so frame stacking lives with the
# agents (Chapter 2), not in the environment.

# %%
for vision in (None, 2):
    space = parallel_env(grid_size=6, vision_range=vision).observation_space("agent_0")
    print(f"vision_range={vision}: {space}")
obs, _ = env.reset(seed=0)
frames = env.core.observe()
print("GridCore.observe():", tuple(frames.shape), "= (environments, agents, entries per frame)")
print(
    "the ParallelEnv hands each agent its row:",
    all(np.array_equal(frames[0, k].numpy(), obs[a]) for k, a in enumerate(env.possible_agents)),
)

# %% [markdown]
# ### The observation vector, entry by entry
#
# The paper describes two settings:
#
# > **Fully Observable:** Each agent receives the global state: its own coordinates, its
# > teammate's coordinates, and both goal coordinates. ... **Partially Observable:** Each
# > agent observes its own absolute coordinates and those of any object (teammate or goal)
# > within its `vision_range`.
#
# Our frame lists the four entities in a fixed order, from the observing agent's point of view:
# itself, its mate, then the goals in the order it is shown them, called `goal_a` and
# `goal_b`. `GridConfig.obs_fields` names every entry:

# %%
variants = {
    "full view": GridConfig(grid_size=6),
    "partial view (vision_range=2)": GridConfig(grid_size=6, vision_range=2),
    "forced communication": GridConfig(grid_size=6, forced_communication=True),
}
pd.DataFrame({name: pd.Series(cfg.obs_fields) for name, cfg in variants.items()}).fillna(
    ""
).rename_axis("entry")

# %% [markdown]
# Three decisions hide in this layout; the paper is silent or ambiguous on each.
#
# **Visibility flags.** Under partial observability an unseen entity's coordinates are set to
# 0 and a flag says whether it was seen. Without the flags an agent could not tell "the goal
# is on my cell" (offset 0) from "I cannot see the goal". The paper does not mention flags; we
# add them because the zero-masking otherwise destroys information the agent needs.
#
# **Relative or absolute.** By default the mate and the goals are given as offsets from the
# agent, and the agent's own position is absolute (as the paper says for the partial view).
# The appendix explains why relative is the default:
#
# > We experimented with giving agents absolute, rather than relative, grid coordinates, hoping
# > for a more stable frame of reference. However, LDC policies consistently failed to
# > converge.
#
# `obs_encoding="absolute"` gives the other variant. **Normalisation**: every coordinate is
# divided by $X - 1$, so positions lie in $[0, 1]$ and offsets in $[-1, 1]$ whatever the grid
# size (`normalize=False` keeps raw cells). Here is agent 0's frame on one layout in all four
# combinations:

# %%
demo_layout = {"agents": [(1, 1), (4, 2)], "goals": [(0, 5), (3, 3)]}
encodings = {}
for encoding in ("relative", "absolute"):
    for normalize in (False, True):
        cfg = GridConfig(grid_size=6, obs_encoding=encoding, normalize=normalize)
        frame = GridCore(cfg, seed=0).reset(layout=demo_layout)[0, 0]
        encodings[(encoding, "normalised" if normalize else "raw cells")] = frame.numpy()
pd.DataFrame(encodings, index=GridConfig().obs_fields).T.round(3)

# %% [markdown]
# **What is "$(4 \times F)$-dimensional"?** Section 5.1 calls the observation "a
# $(4 \times F)$-dimensional vector with $F=4$", which taken literally is 16 numbers. But
# four entities with two coordinates each already make 8 numbers per frame. We read the 4 as
# the four entities, each a (row, col) pair, so a stack of $F$ frames has $4 \times 2 \times F$
# entries in the full view, plus $3F$ flags in the partial view:

# %%
F = paper.HYPERPARAMETERS["frame_stack"]
for name, cfg in list(variants.items())[:2]:
    print(
        f"{name}: {cfg.obs_dim} entries per frame, {F * cfg.obs_dim} for a stack of F = {F} "
        f"(the literal 4 x F would be {4 * F})"
    )

# %% [markdown]
# ### The goal-order shuffle
#
# > To break symmetry and prevent static goal assignments, the order of goal coordinates in
# > the observation vector is randomized for one agent.
#
# Why is it needed? If both agents always saw the goals in the same order, the convention
# "agent 0 walks to the first goal listed, agent 1 to the second" would solve the fully
# observable task without any communication and without learning anything about the other
# agent. So in each episode, with probability one half, agent 1 is shown the two goals swapped
# (`shuffle_goals=True`, the default). The bit is drawn at reset; we count it over a batch of
# episodes:

# %%
shuffle_core = GridCore(GridConfig(grid_size=6), num_envs=budget.eval_episodes, seed=0)
shuffle_core.reset()
print(
    f"agent 1 sees the goals swapped in {shuffle_core.swap.float().mean():.1%} of "
    f"{budget.eval_episodes} episodes"
)

# %% [markdown]
# And here is one swapped episode, in absolute raw coordinates so the cells can be read off:
# agent 0's `goal_a` is goal 0, agent 1's `goal_a` is goal 1.

# %%
swap_env = parallel_env(grid_size=6, obs_encoding="absolute", normalize=False)
swap_seed = 0
while True:
    swap_obs, _ = swap_env.reset(seed=swap_seed, options={"layout": demo_layout})
    if bool(swap_env.core.swap[0]):
        break
    swap_seed += 1
print(
    f"seed {swap_seed}: swap = True; goal 0 at {demo_layout['goals'][0]}, goal 1 at "
    f"{demo_layout['goals'][1]}"
)
display(pd.DataFrame(swap_obs, index=GridConfig().obs_fields).T)

# %% [markdown]
# The shuffle removes one free convention, the one based on the order of the list. It does not
# by itself make communication *necessary* when both agents see everything: a convention based
# on geometry (for instance "take the assignment that finishes soonest", which is what the
# oracle of Section 7 does) still needs no messages. Only under partial observability, where an
# agent may not see a goal at all, does information have to travel between agents. Exercise 3
# measures the list convention with the shuffle on and off.
#
# ### The forced-communication variant
#
# The appendix describes a variant designed so that messages cannot be avoided:
#
# > To create a scenario where communication was indispensable, we designed an environment
# > where each agent could only see its teammate's goal. Success is impossible without
# > information exchange.
#
# "Its teammate's goal" only makes sense if goals belong to agents, so in
# `forced_communication=True` goal $i$ belongs to agent $i$ and success needs each agent on
# its *own* goal. This ownership is what makes the variant work. If any agent could take any
# goal, each agent could simply walk to the one goal it sees (its teammate's); the two would
# end on different goals and succeed without a single message. With ownership, the goal an
# agent sees is useless to itself and valuable only to its teammate. The reward table loses
# one of its two success cells:

# %%
forced_rewards, forced_successes = outcome_tables(forced_communication=True)
display(outcome_frame(forced_rewards))
outcome_frame(forced_successes).replace({True: "success", False: ""})

# %% [markdown]
# In the observation, slot `goal_a` holds the teammate's goal (always visible) and slot
# `goal_b`, one's own goal, is always masked:

# %%
forced_env = parallel_env(grid_size=6, forced_communication=True, normalize=False)
forced_obs, _ = forced_env.reset(seed=0, options={"layout": demo_layout})
display(pd.DataFrame(forced_obs, index=forced_env.config.obs_fields).T)

# %% [markdown]
# ## 2. The reward on boards we place
#
# `reset(options={"layout": ...})` puts the agents and goals on given cells, so we can stage
# each case of the reward and step once. Five small scenes on the $6 \times 6$ board:

# %%
A = {name: i for i, name in enumerate(ACTION_NAMES)}
scenes = {
    "success": ({"agents": [(2, 1), (4, 4)], "goals": [(2, 2), (4, 5)]}, ("right", "right")),
    "shared goal": ({"agents": [(1, 1), (1, 3)], "goals": [(1, 2), (4, 4)]}, ("right", "left")),
    "ordinary step": ({"agents": [(3, 1), (2, 4)], "goals": [(0, 5), (5, 0)]}, ("down", "up")),
    "one on a goal": ({"agents": [(3, 1), (2, 4)], "goals": [(4, 1), (5, 5)]}, ("down", "left")),
    "wall bump": ({"agents": [(0, 2), (5, 5)], "goals": [(3, 0), (3, 4)]}, ("up", "left")),
}
scene_env = parallel_env(grid_size=6)
before, after, rows = [], [], []
for name, (scene_layout, (a0, a1)) in scenes.items():
    scene_env.reset(seed=0, options={"layout": scene_layout})
    before.append(scene_env.state())
    _, rew, term, trunc, _ = scene_env.step({"agent_0": A[a0], "agent_1": A[a1]})
    after.append(scene_env.state())
    rows.append(
        {
            "scene": name,
            "agent 0": a0,
            "agent 1": a1,
            "reward": rew["agent_0"],
            "terminated": term["agent_0"],
            "truncated": trunc["agent_0"],
            "agent 0 moved": not np.array_equal(before[-1][:2], after[-1][:2]),
        }
    )
reward_scenes = pd.DataFrame(rows).set_index("scene")
display(reward_scenes)

# %%
titles = [f"{n}: before" for n in scenes] + [
    f"after {r.reward:+.2f}" for r in reward_scenes.itertuples()
]
fig = plots.plot_boards(before + after, 6, titles=titles, ncols=len(scenes), panel_inches=2.3)

# %% [markdown]
# **Figure 1.** The five staged steps on the $6 \times 6$ board: the top row before the joint
# action, the bottom row after it, titled with the team reward. Agent 0 is blue, agent 1 red,
# goals green. Only the first scene ends the episode (0.99); two agents sharing one goal
# (drawn as two half-discs) cost -0.11; a step with one agent on a goal earns nothing extra;
# in the last scene agent 0 walks into the top wall and stays on its cell, at the ordinary
# cost of -0.01.

# %%
for r in reward_scenes.itertuples():
    print(f"{r.Index:>14}: reward {r.reward:+.2f}, terminated {r.terminated}")

# %% [markdown]
# ## 3. What each agent sees
#
# The paper's scaling experiments use partial observability with `vision_range` 2 on grids of
# 10 and 15 cells. An agent then sees the teammate or a goal only inside the
# $5 \times 5$ square centred on it (Chebyshev distance at most 2). We place one layout on a
# $10 \times 10$ board in which agent 0 sees its mate and one goal, and agent 1 sees its mate
# and both goals. We draw it twice, and print both agents' observation vectors in both views
# (raw cells, `normalize=False`, so they can be checked against the picture; the agents get
# these numbers divided by $X - 1 = 9$).

# %%
view_layout = {"agents": [(2, 2), (3, 4)], "goals": [(1, 3), (5, 6)]}
views = {"full view": None, "partial, vision 2": 2}
view_obs = {}
for view, vision in views.items():
    view_env = parallel_env(grid_size=10, vision_range=vision, normalize=False)
    obs, _ = view_env.reset(seed=swap_seed, options={"layout": view_layout})
    view_state = view_env.state()
    for agent in view_env.possible_agents:
        view_obs[(view, agent)] = pd.Series(obs[agent], index=view_env.config.obs_fields)
print("agent 1 sees the goals swapped:", bool(view_env.core.swap[0]))
fig = plots.plot_boards(
    [view_state, view_state],
    10,
    list(views.values()),
    titles=list(views),
    legend=True,
    panel_inches=3.2,
)

# %% [markdown]
# **Figure 2.** One $10 \times 10$ layout in the fully observable setting (left) and with
# `vision_range=2` (right), where each agent's $5 \times 5$ window is tinted in its colour.
# Agent 0 (blue) sees its mate and the goal above it but not the goal at the lower right;
# agent 1 (red) sees both goals. The table below gives the vectors each agent receives.

# %%
pd.DataFrame(view_obs).T[list(GridConfig(vision_range=2).obs_fields)].astype(object).fillna("")

# %% [markdown]
# Read the rows against the picture. Own coordinates are absolute in both views. In the full
# view every offset is filled in; in the partial view agent 0's `goal_b` (the lower-right goal,
# goal 1) is zero with its flag off. Agent 1 sees the goals swapped in this episode, so its
# `goal_a` is goal 1 and its `goal_b` goal 0: the same physical goal sits in different slots
# for the two agents, which is what the shuffle is for.
#
# ## 4. The paper's Figure 1
#
# The paper's source has an empty `\includegraphics{ }` where Figure 1 should be, with the
# caption "A visualization of the $6 \times 6$ grid world environment with two agents (blue and
# red) and two goals (green squares)." `render_rgb` draws every board in this book with those
# colours; here is a random $6 \times 6$ layout.

# %%
fig1_env = parallel_env(grid_size=6)
fig1_env.reset(seed=3)
fig = plots.plot_boards([fig1_env.state()], 6, legend=True, panel_inches=3.4)

# %% [markdown]
# **Figure 3.** Our rendering of the paper's Figure 1: the $6 \times 6$ grid world with agent 0
# (blue), agent 1 (red) and the two goals (green squares), on a layout drawn at random with
# seed 3 (the source of the paper has no image here).
#
# ## 5. One episode, replayed
#
# A state vector is all `render_rgb` needs, so an episode is a list of `env.state()` values.
# We play the scripted `OraclePolicy` (Section 7 explains it) on the $10 \times 10$ board with
# `vision_range=2`, choosing the first seed whose layout needs at least nine steps so that the
# paths are long enough to watch. The animation below is a looping GIF embedded in the notebook
# (it plays on GitHub and in the book's site alike); it shows at most `budget.animation_steps`
# frames.

# %%
oracle = OraclePolicy()
replay_env = parallel_env(grid_size=10, vision_range=2)
seed = 0
while True:
    replay_env.reset(seed=seed)
    core = replay_env.core
    if int(optimal_steps(core.agents, core.goals)[0]) >= 9:
        break
    seed += 1
states, frame_titles, episode_return = [replay_env.state()], ["step 0"], 0.0
while replay_env.agents:
    a = oracle(None, replay_env.core)[0]
    _, rew, _, _, _ = replay_env.step({"agent_0": int(a[0]), "agent_1": int(a[1])})
    episode_return += rew["agent_0"]
    states.append(replay_env.state())
    frame_titles.append(f"step {len(states) - 1}, reward {rew['agent_0']:+.2f}")
print(
    f"seed {seed}: the oracle finished in {len(states) - 1} steps with return "
    f"{episode_return:+.2f}; showing {min(len(states), budget.animation_steps)} of "
    f"{len(states)} frames"
)
plots.episode_animation(
    states, 10, vision_range=2, titles=frame_titles, max_frames=budget.animation_steps
)

# %% [markdown]
# **Figure 4.** An oracle episode on the $10 \times 10$ board with `vision_range=2`, one frame
# per step, looping. The tinted windows show what each agent could see; the oracle ignores
# them, because it reads the true state. Both agents walk straight to the goals of the
# assignment that finishes soonest, rows first, and the episode ends on the step both stand on
# different goals.
#
# ## 6. The floor: a random policy
#
# How often does the task succeed by accident? `RandomPolicy` draws both agents' actions
# uniformly, and `play_episodes` plays exactly one episode in each of `budget.eval_episodes`
# copies of the environment (so short episodes are not over-represented). We measure it on the
# paper's three grid sizes, fully and partially observable (vision 2), with a different seed for
# every setting.

# %%
GRIDS = (6, 10, 15)
VIEWS = {"full": None, "partial (vision 2)": 2}
T_MAX = GridConfig().max_cycles
random_rows, random_lengths = [], []
for i, x in enumerate(GRIDS):
    for j, (view, vision) in enumerate(VIEWS.items()):
        setting_seed = 100 + 10 * i + j
        stats = play_episodes(
            RandomPolicy(seed=setting_seed),
            GridConfig(grid_size=x, vision_range=vision),
            budget.eval_episodes,
            seed=setting_seed,
        )
        p = stats.success_rate
        random_rows.append(
            {
                "grid": f"{x}x{x}",
                "view": view,
                "episodes": len(stats.success),
                "success rate": p,
                "std. error": np.sqrt(p * (1 - p) / len(stats.success)),
                "truncated": float((stats.length >= T_MAX).mean()),
                "mean length": float(stats.length.mean()),
                "mean steps to success": stats.avg_steps,
                "stationary estimate": 1 - (1 - 2 / x**4) ** T_MAX,
            }
        )
        random_lengths.append(
            pd.DataFrame({"grid": f"{x}x{x}", "view": view, "length": stats.length})
        )
random_table = pd.DataFrame(random_rows).set_index(["grid", "view"])
display(random_table)

# %%
fig = plots.plot_histograms(
    pd.concat(random_lengths, ignore_index=True),
    "length",
    "grid",
    "view",
    binwidth=5,
    log_y=True,
    references={f"{x}x{x}": [(T_MAX, f"truncated at {T_MAX}")] for x in GRIDS},
    xlabel="episode length (steps)",
    ylabel="share of episodes (log scale)",
)
for ax in fig.axes:  # shares as percentages, on the log scale too
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{100 * v:g}%"))
for ax in fig.axes[:-1]:  # one legend, beside the panels rather than over the bars
    ax.get_legend().remove()
sns.move_legend(fig.axes[-1], "upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)

# %% [markdown]
# **Figure 5.** Episode lengths of the uniformly random policy, one panel per grid size, full
# and partial view overlaid, as the share of each setting's episodes on a log scale. The
# spike at the right edge, at the dashed line, is the episodes truncated at the time limit
# without success; everything left of it is an accidental success. The two views give the
# same distribution up to sampling noise, and the spike grows with the grid.

# %%
for x in GRIDS:
    full = random_table.loc[(f"{x}x{x}", "full")]
    part = random_table.loc[(f"{x}x{x}", "partial (vision 2)")]
    se = np.hypot(full["std. error"], part["std. error"])
    z = abs(full["success rate"] - part["success rate"]) / se if se > 0 else 0.0
    print(
        f"{x}x{x}: random success {full['success rate']:.2%} (full) and "
        f"{part['success rate']:.2%} (partial), {z:.1f} standard errors apart; "
        f"{full['truncated']:.1%} of full-view episodes truncated; "
        f"stationary estimate {full['stationary estimate']:.2%}"
    )
baseline_10 = paper.table5()[("10x10 PO vision 2", "nocomm")]
random_10 = random_table.loc[("10x10", "partial (vision 2)"), "success rate"]
print(
    f"The paper's trained no-communication baseline at 10x10, vision 2: {baseline_10:.1%}; "
    f"a uniformly random policy here: {random_10:.2%}"
)

# %% [markdown]
# Why does the random success rate fall so fast with the grid? A uniform random walk on the
# board (a move into a wall is a stay) has a symmetric transition matrix, so in the long run
# each agent is equally likely to be on any of the $X^2$ cells, independently of the other.
# Success needs both agents on the two goals in one of two ways, so a step succeeds with
# probability about $2 / X^4$, and in 200 steps with probability about
# $1 - (1 - 2/X^4)^{200}$: the "stationary estimate" column. It is only a back-of-the-envelope
# figure (the walkers start away from the goals and their positions on consecutive steps are
# correlated), but it captures the fourth power: the number of joint positions grows as $X^4$
# while the episode stays 200 steps long. Going from 6 to 15 cells per side multiplies the
# joint positions by $(15/6)^4 \approx 39$.
#
# Observability cannot matter here, because the random policy never reads its observations.
# The comparison in the last printed line is worth remembering for Chapters 2 and 6: the
# paper's trained baseline scores below what random actions achieve. A trained policy can be
# worse than chance at this task, for instance if it learns to stand still, or if it is
# evaluated greedily and a deterministic policy gets stuck; the paper does not say which
# happened, and Chapter 2 looks at our own baseline.
#
# ## 7. The ceiling: an agent that sees everything
#
# `OraclePolicy` cheats: it reads the true state from the core, picks the assignment of agents
# to goals with the smaller *makespan* (the later of the two arrival times, in Manhattan
# distance), and walks both agents straight there. Nothing can succeed sooner, so its episode
# length is the optimum
#
# $$\text{steps}^*(s_0) = \min_{\sigma \in \{\text{straight}, \text{crossed}\}}
# \max_i \; d_1(\text{agent}_i, \text{goal}_{\sigma(i)}),$$
#
# which `scripted.optimal_steps` computes directly from a layout. We run the oracle and compute
# the optimum on the very same random layouts (same seed), so we can also check that the two
# agree episode by episode.

# %%
oracle_rows, optimum = [], []
for x in GRIDS:
    cfg = GridConfig(grid_size=x)
    stats = play_episodes(OraclePolicy(), cfg, budget.eval_episodes, seed=200 + x)
    layouts = GridCore(cfg, num_envs=budget.eval_episodes, seed=200 + x)
    layouts.reset()
    best = optimal_steps(layouts.agents, layouts.goals).numpy()
    optimum.append(pd.DataFrame({"grid": f"{x}x{x}", "optimal steps": best}))
    oracle_rows.append(
        {
            "grid": f"{x}x{x}",
            "oracle success rate": stats.success_rate,
            "oracle mean steps": float(stats.length.mean()),
            "E[optimal steps]": float(best.mean()),
            "oracle = optimum in every episode": bool(np.array_equal(stats.length, best)),
            "random: mean steps to success": random_table.loc[
                (f"{x}x{x}", "full"), "mean steps to success"
            ],
        }
    )
oracle_table = pd.DataFrame(oracle_rows).set_index("grid")
display(oracle_table)

# %% [markdown]
# Section 5's Table 3 reports LDC's average number of steps on the fully observable
# $6 \times 6$ grid. We take the number from `plancomm.paper` and mark it on the distribution
# of the optimum.

# %%
ldc = {(n.metric, n.condition): n.value for n in paper.TABLE_3}
ldc_steps, ldc_success = ldc[("avg_steps", "messages")], ldc[("success_rate", "messages")]
best_6 = optimum[0]["optimal steps"].to_numpy()
fig = plots.plot_histograms(
    pd.concat(optimum, ignore_index=True),
    "optimal steps",
    "grid",
    references={
        "6x6": [
            (best_6.mean(), f"optimum, mean {best_6.mean():.2f}"),
            (ldc_steps, f"paper's LDC, {ldc_steps}"),
        ],
        **{
            f"{x}x{x}": [(o["optimal steps"].mean(), f"mean {o['optimal steps'].mean():.2f}")]
            for x, o in zip(GRIDS[1:], optimum[1:], strict=True)
        },
    },
    discrete=True,
    xlabel="fewest steps to success",
    ylabel="share of layouts",
)
for ax in fig.axes:
    ax.yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))

# %% [markdown]
# **Figure 6.** The distribution of the fewest possible steps to success from a random layout,
# per grid size (the oracle achieves exactly these), as the share of the layouts played above;
# the dashed line marks its mean, and on the $6 \times 6$ panel a second dashed line marks the
# paper's LDC average steps to success from Table 3. The optimum grows roughly in proportion
# to the side of the grid.
#
# How close is LDC to optimal? Two facts from the paper's own numbers help. First, the average
# must be over *successful* episodes: the failed ones run the full 200 steps, and they alone
# would push an average over all episodes far above the reported value. Second, an average over
# successes favours easy layouts. So the right yardstick is the optimum on the layouts LDC
# solved, which we do not know; but it lies between the mean optimum of the easiest and of the
# hardest layouts making up the same fraction.

# %%
n_solved = int(np.ceil(ldc_success * len(best_6)))
easiest, hardest = np.sort(best_6)[:n_solved].mean(), np.sort(best_6)[-n_solved:].mean()
print(
    f"paper, LDC on 6x6 (Table 3): success {ldc_success:.1%}, average steps {ldc_steps}; "
    f"failures alone would add at least {(1 - ldc_success) * T_MAX:.1f} steps to an average "
    f"over all episodes"
)
print(
    f"our optimum on 6x6: mean {best_6.mean():.2f} over all layouts; "
    f"{easiest:.2f} over the easiest {ldc_success:.1%}, {hardest:.2f} over the hardest "
    f"{ldc_success:.1%}"
)
print(
    f"so LDC's successful episodes took between {max(ldc_steps - hardest, 0):.2f} and "
    f"{ldc_steps - easiest:.2f} steps more than the optimum, on average"
)

# %% [markdown]
# The oracle succeeds in every episode, and its mean length equals the exact optimum in every
# single episode. The paper's trained LDC agents, which see everything on $6 \times 6$ but must
# learn who goes where, end their successful episodes within a fraction of a step of that
# optimum (the printed range, assuming the paper counts steps as we do). That says two things
# for the rest of the book: in the fully
# observable setting there is little room left to gain in speed, only in the success rate; and
# no agent in any later chapter can beat the oracle's rows above. They are the ceiling for
# Tables 3 to 5.
#
# ## 8. The batched core and the PettingZoo wrapper
#
# The PettingZoo `ParallelEnv` is the standard interface, and the right one for inspecting a
# single episode. Training needs millions of steps, though, and one Python call per step per
# environment is slow. So the rules are written once, in `GridCore`, as tensor operations on a
# batch of `B` environments, and the `ParallelEnv` is that same core with `B = 1`. First we
# check that the two give identical trajectories for the same seed and the same actions:

# %%
check_cfg = GridConfig(grid_size=10, vision_range=2)
pz_env = parallel_env(grid_size=10, vision_range=2)
pz_obs, _ = pz_env.reset(seed=7)
batched = GridCore(check_cfg, num_envs=1, seed=7)
core_obs = batched.reset()
rng = np.random.default_rng(7)
identical, n_steps = np.array_equal(pz_obs["agent_0"], core_obs[0, 0].numpy()), 0
while pz_env.agents and n_steps < 100:
    a = rng.integers(0, 5, size=2)
    pz_obs, pz_rew, pz_term, _, _ = pz_env.step({"agent_0": int(a[0]), "agent_1": int(a[1])})
    reward, term, _ = batched.step(torch.as_tensor(a).view(1, 2))
    core_obs = batched.observe()
    n_steps += 1
    identical &= (
        np.array_equal(pz_env.state(), batched.state()[0].numpy())
        and all(
            np.array_equal(pz_obs[ag], core_obs[0, k].numpy())
            for k, ag in enumerate(pz_env.possible_agents)
        )
        and pz_rew["agent_0"] == float(reward[0])
        and pz_term["agent_0"] == bool(term[0])
    )
print(f"identical states, observations, rewards and flags over {n_steps} steps: {identical}")
assert identical, "the batched core and the PettingZoo wrapper disagree"

# %% [markdown]
# Now the throughput, measured with the functions behind `python -m plancomm bench`: random
# actions with resets, on the $10 \times 10$ board with vision 2, each measurement running
# `budget.bench_seconds` seconds on one torch thread.

# %%
pz_rate = bench_pettingzoo(check_cfg, budget.bench_seconds)
rates = {"PettingZoo ParallelEnv, one env at a time": pz_rate}
for b in BATCH_SIZES:
    rates[f"batched core, B = {b}"] = bench_batched(check_cfg, b, budget.bench_seconds)
bench_table = pd.DataFrame({"env-steps/s": rates}).rename_axis("what")
bench_table["speed-up"] = bench_table["env-steps/s"] / pz_rate
bench_table.style.format({"env-steps/s": "{:,.0f}", "speed-up": "{:,.1f}x"})

# %%
speed_up = bench_table["speed-up"]
print(
    f"on this machine the batched core steps {speed_up.iloc[1]:.1f} times as many "
    f"environments per second as the ParallelEnv at B = {BATCH_SIZES[0]}, and "
    f"{speed_up.iloc[-1]:,.0f} times as many at B = {BATCH_SIZES[-1]}"
)

# %% [markdown]
# The cost of a step in the wrapper is almost all Python: building dictionaries, checking the
# actions, converting tensors to NumPy. The batched core pays a similar fixed cost per call but
# shares it among `B` environments, so its throughput grows almost linearly with `B` until the
# tensor arithmetic itself dominates; with `B = 1` it gains little or nothing. This is
# why the trainers of the following chapters step `GridCore` directly with thousands of
# environments and auto-reset (`step_autoreset`), while the book uses the `ParallelEnv`
# whenever it looks at a single episode. The check above is what makes this safe: both
# paths run the same rules.
#
# ## What we found

# %%
swap_share = float(shuffle_core.swap.float().mean())
full_random = random_table.xs("full", level="view")["success rate"]
views_apart = max(  # how far the full and partial view's random success lie apart, in SEs
    abs(
        random_table.loc[(g, "full"), "success rate"]
        - random_table.loc[(g, "partial (vision 2)"), "success rate"]
    )
    / np.hypot(
        random_table.loc[(g, "full"), "std. error"],
        random_table.loc[(g, "partial (vision 2)"), "std. error"],
    )
    for g in (f"{x}x{x}" for x in GRIDS)
)
display(
    Markdown(
        f"The paper's Dec-POMDP maps one to one onto the code, and one observation frame is "
        f"{variants['full view'].obs_dim} numbers in the full view and "
        f"{variants['partial view (vision_range=2)'].obs_dim} with a vision range (three visibility "
        f"flags added), {F * variants['full view'].obs_dim} and "
        f"{F * variants['partial view (vision_range=2)'].obs_dim} for Table 7's stack of {F} "
        f"frames, where the paper's literal $4 \\times F$ would be {4 * F}. Agent 1 sees the goals "
        f'in swapped order in {swap_share:.1%} of {budget.eval_episodes:,} episodes, so "agent $i$ '
        f'takes goal $i$" is not a convention the agents get for free. A uniformly random policy '
        f"succeeds in "
        + ", ".join(
            f"{full_random[f'{x}x{x}']:.2%} of the ${x} \\times {x}$ episodes" for x in GRIDS
        )
        + f" (full view; the partial view's rates lie within {views_apart:.1f} standard errors of "
        f"these), so the paper's "
        f"trained no-communication baseline, {baseline_10:.1%} on $10 \\times 10$ with vision 2, "
        f"is below the {random_10:.2%} of random actions there. The oracle succeeds in "
        f"{oracle_table['oracle success rate'].min():.1%} of episodes, its length equal to the "
        f"exact optimum episode by episode on {oracle_table['oracle = optimum in every episode'].sum()}"
        f" of the {len(oracle_table)} grids, on average "
        + ", ".join(f"{v:.2f}" for v in oracle_table["E[optimal steps]"])
        + f" steps. The batched core that the trainers use gives the PettingZoo wrapper's states, "
        f"observations and rewards over {n_steps} checked steps and steps "
        f"{speed_up.iloc[-1]:,.0f} times as many environments per second at B = "
        f"{BATCH_SIZES[-1]:,}."
    )
)

# %% [markdown]
# Every learned agent in this book lives between the random and the oracle rows. Next,
# Chapter 2 builds the A2C trainer on the batched core and trains the paper's
# no-communication baseline.
#
# ## Exercises
#
# **Exercise 1 (by hand, then in code).** An episode ends in success after $L$ steps, and on
# $k$ of those steps both agents stood on the same goal. What is its undiscounted return? Stage
# such an episode with a placed layout and check your formula for a few values of $k$.
#
# <details><summary>Solution</summary>
#
# Every step costs 0.01, the $k$ shared-goal steps cost 0.10 more each, and the last step adds
# 1.0, so $G = 1.0 - 0.01\,L - 0.10\,k$. In the scene below both agents step onto goal 0, stay
# there for $k - 1$ more steps, and then agent 1 steps down onto goal 1, so $L = k + 1$.
#
# ```python
# for k in (1, 2, 5):
#     env = parallel_env(grid_size=6)
#     env.reset(options={"layout": {"agents": [(0, 0), (0, 2)], "goals": [(0, 1), (1, 1)]}})
#     moves = [(4, 3)] + [(0, 0)] * (k - 1) + [(0, 2)]  # right/left, stays, then agent 1 down
#     total = sum(env.step({"agent_0": a0, "agent_1": a1})[1]["agent_0"] for a0, a1 in moves)
#     L = len(moves)
#     print(k, L, round(total, 2), round(1.0 - 0.01 * L - 0.10 * k, 2))
# ```
#
# </details>
#
# **Exercise 2.** Measure the random policy's success rate on the $10 \times 10$ grid for
# `vision_range` in None, 0, 1, 2, 3 and 5. How does it depend on the vision range, and why?
# What changes if you give every setting a different seed?
#
# <details><summary>Solution</summary>
#
# It does not depend on it at all. With the same seed the numbers are identical to the last
# digit, because the random policy never reads its observations: the layouts come from the
# core's generator, the actions from the policy's own generator, and the vision range changes
# only what `observe()` returns, never the dynamics. With different seeds the rates differ only
# by sampling noise (compare the difference with the standard error). Vision matters only for a
# policy that uses what it sees, which is the point of Chapters 2 to 6.
#
# ```python
# for vision in (None, 0, 1, 2, 3, 5):
#     stats = play_episodes(RandomPolicy(seed=0), GridConfig(grid_size=10, vision_range=vision),
#                           budget.eval_episodes, seed=0)
#     print(vision, stats.success_rate)
# ```
#
# </details>
#
# **Exercise 3.** Write the policy "agent 0 walks to the goal it is shown first (`goal_a`),
# agent 1 to the one it is shown second (`goal_b`)" from the observations alone (full view,
# relative encoding), and measure its success rate on $6 \times 6$ with `shuffle_goals` on and
# off. Explain both numbers.
#
# <details><summary>Solution</summary>
#
# With the shuffle off both agents see goal 0 first, so the convention sends them to different
# goals and succeeds in every episode, with no communication and nothing learned about the
# teammate. With the shuffle on, in about half the episodes agent 1's `goal_b` is goal 0: both
# agents walk to goal 0 and stand there, paying -0.11 per step, until the episode is truncated.
# The success rate drops to about one half, and the convention is no longer free.
#
# ```python
# class ListOrderPolicy:
#     """Agent 0 heads for its goal_a slot, agent 1 for its goal_b slot (relative offsets)."""
#
#     def __call__(self, obs, core):
#         offset = torch.stack((obs[:, 0, 4:6], obs[:, 1, 6:8]), dim=1)  # (B, agent, (dr, dc))
#         dr, dc = offset[..., 0], offset[..., 1]
#         action = torch.zeros(dr.shape, dtype=torch.long)
#         action = torch.where(dc > 0, 4, torch.where(dc < 0, 3, action))
#         return torch.where(dr > 0, 2, torch.where(dr < 0, 1, action))
#
#
# for shuffle in (False, True):
#     stats = play_episodes(ListOrderPolicy(), GridConfig(grid_size=6, shuffle_goals=shuffle),
#                           budget.eval_episodes, seed=0)
#     print(f"shuffle_goals={shuffle}: success {stats.success_rate:.1%}")
# ```
#
# </details>
