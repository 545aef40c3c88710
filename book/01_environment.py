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
# world completely: what an agent may do, what it sees, what the team is rewarded for, and how
# well agents that learn *nothing* do in it. A uniformly random policy gives a floor that any
# learned agent must beat, and a scripted agent that sees everything gives a ceiling that none
# can exceed. Every number in the later chapters should be read between those two.

# %% [markdown]
# **Objectives.** After this chapter you can
#
# - name the seven elements of the paper's Dec-POMDP and find each one in `plancomm.env`;
# - create the environment through PettingZoo's two interfaces, `env()` and `parallel_env()`,
#   read an observation vector entry by entry and take a step;
# - explain the goal-order shuffle and the forced-communication variant, and why each exists;
# - measure the floor (a random policy) and the ceiling (an oracle) of the task;
# - check the batched core the trainers use against the PettingZoo wrapper and measure its
#   throughput.

# %% tags=["remove-input"]
from IPython.display import Markdown, display

from plancomm import book

display(Markdown(book.chapter_times("01_environment")))

# %% tags=["hide-input"]
import inspect
import warnings

import numpy as np
import pandas as pd
import seaborn as sns
import torch
from matplotlib.ticker import FuncFormatter, PercentFormatter
from pettingzoo.test import api_test, parallel_api_test

from plancomm import paper, plots
from plancomm.bench import BATCH_SIZES, bench_batched, bench_pettingzoo
from plancomm.budgets import get_budget
from plancomm.env import (
    ACTION_NAMES,
    MOVES,
    GridConfig,
    GridCore,
    env,
    outcome_tables,
    parallel_env,
    render_ansi,
)
from plancomm.rollout import play_episodes
from plancomm.scripted import OraclePolicy, RandomPolicy, optimal_steps

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)
# an agent in a corner that sees nothing has an all-zero observation, legitimately
warnings.filterwarnings("ignore", message="Observation numpy array is all zeros")

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")

# %% [markdown]
# ## 1. The Dec-POMDP, element by element
#
# Section 3.1 of the paper casts the task as a decentralised partially observable Markov
# decision process ([Oliehoek and Amato 2016](references.md)):
#
# > A Dec-POMDP is a tuple $(\mathcal{I}, \mathcal{S}, \{\mathcal{A}_i\}_{i \in \mathcal{I}},
# > T, R, \{\Omega_i\}_{i \in \mathcal{I}}, O)$
#
# We take the seven elements one at a time and find each in the code, through the PettingZoo
# interface the paper names ("We use the PettingZoo library ... for its flexible MARL API";
# [Terry et al. 2021](references.md)). The symbols are those of the [notation](notation.md).
#
# ### $\mathcal{I}$: the agents
#
# > $\mathcal{I} = \{1, ..., N\}$ is the set of $N$ agents. In our case, $N=2$.
#
# PettingZoo offers two interfaces to one game. `parallel_env()` is a `ParallelEnv`: all agents
# act at once, which is how the paper's agents move. `env()` is the turn-based AEC form, in which
# agents act one after the other; PettingZoo builds it from the parallel one. The paper's agents
# 1 and 2 are our `agent_0` and `agent_1`.

# %%
penv = parallel_env(grid_size=6)
print("parallel_env() agents:", penv.possible_agents)
aec = env(grid_size=6)
aec.reset(seed=0)
print("env() acts in turns; first to act:", aec.agent_selection)

# %% [markdown]
# ### $\mathcal{S}$: the state
#
# > $\mathcal{S}$ is the set of environment states. A state $s \in \mathcal{S}$ defines the
# > coordinates of both agents and both goals.
#
# `state()` returns exactly that: eight integers, the (row, column) of agent 0, agent 1, goal 0
# and goal 1. Row 0 is the top of the board.

# %%
penv.reset(seed=0)
state = penv.state()
print("state():", state)
print(render_ansi(state, 6))

# %% [markdown]
# Two more quantities influence what happens next, so strictly they belong to the Markov state
# too: the step counter `t` (an episode is cut off after $T_{max} = 200$ steps) and a
# per-episode bit `swap` that decides in which order agent 1 sees the two goals (below). The
# core keeps both next to the positions:

# %%
print("t =", penv.core.t.tolist(), " swap =", penv.core.swap.tolist())

# %% [markdown]
# ### $\mathcal{A}_i$: the actions
#
# > At each discrete timestep, an agent can choose one of five actions: `stay`, `up`, `down`,
# > `left`, or `right`.
#
# Each agent has a `Discrete(5)` action space. An action is a displacement of the agent's
# (row, column); a move into a wall leaves the agent where it is. The paper does not say what a
# wall does, and this is the simplest reading.

# %%
print("action_space('agent_0'):", penv.action_space("agent_0"))
pd.DataFrame(
    {"name": ACTION_NAMES, "d_row": [m[0] for m in MOVES], "d_col": [m[1] for m in MOVES]}
).rename_axis("action")

# %% [markdown]
# ### $T$: the transition
#
# > $T(s' | s, \mathbf{a})$ is the state transition function, which is deterministic in our
# > setup.
#
# The transition is `GridCore.step`. It works on a batch of $B$ environments at once: add each
# agent's move, clamp to the board (the walls), then look up the team reward and the success
# flag from which goal each agent stands on. Here it is in full:

# %%
print(inspect.getsource(GridCore.step))

# %% [markdown]
# Determinism means that the same state and joint action always give the same next state; the
# only randomness is at reset (the layout and the goal-order bit). To check, we place one layout
# in two cores seeded differently and play the same twenty joint actions in both:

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
# > * $\mathbf{+1.0}$ for success (both agents on different goals).
# > * $\mathbf{-0.10}$ penalty for collision (both agents on the same goal).
# > * $\mathbf{-0.01}$ per-step time penalty to incentivize efficient paths.
#
# We read the three terms as additive: the success step pays $1.0 - 0.01 = 0.99$ and a step on
# which both agents stand on one goal pays $-0.10 - 0.01 = -0.11$. The reward depends only on
# where the agents stand *after* the joint move, so it fits in a $3 \times 3$ table: which goal
# agent 0 stands on (none, goal 0, goal 1) against which goal agent 1 stands on. The core does
# not branch on the rules; it indexes this table, which `outcome_tables` writes out once.

# %% tags=["hide-input"]
ON = ["none", "goal 0", "goal 1"]


def outcome_frame(values: list) -> pd.DataFrame:
    """A 9-entry outcome table as 3 x 3: rows agent 0's goal, columns agent 1's."""
    return pd.DataFrame(
        np.reshape(values, (3, 3)),
        index=pd.Index(ON, name="agent 0 on"),
        columns=pd.Index(ON, name="agent 1 on"),
    )


# %%
rewards, successes = outcome_tables()
display(outcome_frame(rewards))
outcome_frame(successes).replace({True: "success", False: ""})

# %% [markdown]
# The two success cells are off the diagonal; the diagonal's goal cells are the "collisions".
# Nothing rewards one agent reaching a goal alone, and walking into a wall costs nothing extra.
# The signal is sparse: an agent learns that a goal matters only on the step both agents finish
# together.
#
# ### $\Omega_i$ and $O$: observations
#
# > $O(o | s, \mathbf{a})$ is the observation function, determining the probability of agent
# > $i$ receiving observation $o_i \in \Omega_i$ after joint action $\mathbf{a}$ leads to state
# > $s'$.
#
# The observation function is deterministic too: `GridCore.observe()` computes each agent's
# observation from the new state (and the goal-order bit). The observation space is a `Box` of
# one frame; the paper's agents stack the last $F = 4$ frames themselves, so frame stacking lives
# with the agents (Chapter 2), not in the environment.

# %%
for vision in (None, 2):
    space = parallel_env(grid_size=6, vision_range=vision).observation_space("agent_0")
    print(f"vision_range={vision}: {space}")
obs, _ = penv.reset(seed=0)
frames = penv.core.observe()
print("GridCore.observe():", tuple(frames.shape), "= (environments, agents, entries per frame)")
print(
    "the ParallelEnv hands each agent its row:",
    all(np.array_equal(frames[0, k].numpy(), obs[a]) for k, a in enumerate(penv.possible_agents)),
)

# %% [markdown]
# ### The observation vector, entry by entry
#
# > **Fully Observable:** Each agent receives the global state: its own coordinates, its
# > teammate's coordinates, and both goal coordinates. ... **Partially Observable:** Each
# > agent observes its own absolute coordinates and those of any object (teammate or goal)
# > within its `vision_range`.
#
# Our frame lists the four entities from the observing agent's point of view: itself, its mate,
# then the goals in the order it is shown them, `goal_a` and `goal_b`. `GridConfig.obs_fields`
# names every entry:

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
# 0 and a flag says whether it was seen. Without the flags an agent could not tell "the goal is
# on my cell" (offset 0) from "I cannot see the goal".
#
# **Relative or absolute.** By default the mate and the goals are offsets from the agent, and
# the agent's own position is absolute. The appendix says why:
#
# > We experimented with giving agents absolute, rather than relative, grid coordinates, hoping
# > for a more stable frame of reference. However, LDC policies consistently failed to
# > converge.
#
# **Normalisation.** Every coordinate is divided by $X - 1$, so positions lie in $[0, 1]$ and
# offsets in $[-1, 1]$ whatever the grid size. Agent 0's frame on one layout, all four ways:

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
# $(4 \times F)$-dimensional vector with $F=4$", literally 16 numbers. But four entities with
# two coordinates each already make 8 numbers per frame. We read the 4 as the four entities, so
# a stack of $F$ frames has $4 \times 2 \times F$ entries in the full view, plus $3F$ flags in
# the partial view:

# %%
F = paper.HYPERPARAMETERS["frame_stack"]
for name, cfg in list(variants.items())[:2]:
    print(f"{name}: {cfg.obs_dim} per frame, {F * cfg.obs_dim} for F = {F} (literal: {4 * F})")

# %% [markdown]
# ### The goal-order shuffle
#
# > To break symmetry and prevent static goal assignments, the order of goal coordinates in
# > the observation vector is randomized for one agent.
#
# If both agents always saw the goals in the same order, the convention "agent 0 takes the first
# goal listed, agent 1 the second" would solve the fully observable task without communication.
# So in each episode, with probability one half, agent 1 is shown the goals swapped. The bit is
# drawn at reset; we count it over a batch of episodes:

# %%
shuffle_core = GridCore(GridConfig(grid_size=6), num_envs=budget.eval_episodes, seed=0)
shuffle_core.reset()
swap_share = float(shuffle_core.swap.float().mean())
print(f"agent 1 sees the goals swapped in {swap_share:.1%} of {budget.eval_episodes} episodes")

# %% [markdown]
# The shuffle removes the convention based on the order of the list. It does not make
# communication *necessary* when both agents see everything: a convention based on geometry
# ("take the assignment that finishes soonest", the oracle of Section 4) still needs no
# messages. Only when an agent may not see a goal at all does information have to travel.
#
# ### The forced-communication variant
#
# > To create a scenario where communication was indispensable, we designed an environment
# > where each agent could only see its teammate's goal. Success is impossible without
# > information exchange.
#
# "Its teammate's goal" only makes sense if goals belong to agents, so with
# `forced_communication=True` goal $i$ belongs to agent $i$ and success needs each agent on its
# *own* goal. Without ownership each agent could walk to the one goal it sees (its teammate's)
# and the two would succeed without a message. The reward table loses one success cell, and the
# observation's `goal_b` (one's own goal) is always masked:

# %%
forced_rewards, forced_successes = outcome_tables(forced_communication=True)
display(outcome_frame(forced_successes).replace({True: "success", False: ""}))
forced_env = parallel_env(grid_size=6, forced_communication=True, normalize=False)
forced_obs, _ = forced_env.reset(seed=0, options={"layout": demo_layout})
pd.DataFrame(forced_obs, index=forced_env.config.obs_fields).T

# %% [markdown]
# ## 2. A step, on boards we place
#
# `reset(options={"layout": ...})` puts the agents and goals on given cells, so we can stage
# each case of the reward and take one step with `parallel_env().step`, which takes a dict of
# actions and returns dicts of observations, rewards, terminations, truncations and infos. Five
# scenes on the $6 \times 6$ board:

# %%
A = {name: i for i, name in enumerate(ACTION_NAMES)}
scenes = {
    "success": ({"agents": [(2, 1), (4, 4)], "goals": [(2, 2), (4, 5)]}, ("right", "right")),
    "shared goal": ({"agents": [(1, 1), (1, 3)], "goals": [(1, 2), (4, 4)]}, ("right", "left")),
    "ordinary step": ({"agents": [(3, 1), (2, 4)], "goals": [(0, 5), (5, 0)]}, ("down", "up")),
    "one on a goal": ({"agents": [(3, 1), (2, 4)], "goals": [(4, 1), (5, 5)]}, ("down", "left")),
    "wall bump": ({"agents": [(0, 2), (5, 5)], "goals": [(3, 0), (3, 4)]}, ("up", "left")),
}
before, after, rows = [], [], []
for name, (scene_layout, (a0, a1)) in scenes.items():
    penv.reset(seed=0, options={"layout": scene_layout})
    before.append(penv.state())
    obs, rew, term, trunc, info = penv.step({"agent_0": A[a0], "agent_1": A[a1]})
    after.append(penv.state())
    rows.append(
        {
            "scene": name,
            "actions": f"{a0}, {a1}",
            "reward": rew["agent_0"],
            "terminated": term["agent_0"],
            "truncated": trunc["agent_0"],
            "agent 0 moved": not np.array_equal(before[-1][:2], after[-1][:2]),
        }
    )
reward_scenes = pd.DataFrame(rows).set_index("scene")
reward_scenes

# %% tags=["hide-input"]
titles = [f"{n}: before" for n in scenes] + [
    f"after {r.reward:+.2f}" for r in reward_scenes.itertuples()
]
fig = plots.plot_boards(before + after, 6, titles=titles, ncols=len(scenes), panel_inches=2.3)

# %% [markdown]
# **Figure 1.** The five staged steps on the $6 \times 6$ board: the top row before the joint
# action, the bottom row after it, titled with the team reward. Agent 0 is blue, agent 1 red,
# goals green; two agents on one goal are drawn as two half-discs. In the last scene agent 0
# walks into the top wall and stays on its cell.
#
# ## 3. What each agent sees
#
# The paper's scaling experiments use `vision_range` 2 on grids of 10 and 15 cells: an agent
# sees the teammate or a goal only inside the $5 \times 5$ square centred on it (Chebyshev
# distance at most 2). One $10 \times 10$ layout, drawn in both views, with both agents'
# observation vectors in raw cells (`normalize=False`, so they can be checked against the
# picture; the agents get these numbers divided by $X - 1 = 9$):

# %% tags=["hide-input"]
view_layout = {"agents": [(2, 2), (3, 4)], "goals": [(1, 3), (5, 6)]}
views = {"full view": None, "partial, vision 2": 2}
view_obs = {}
for view, vision in views.items():
    view_env = parallel_env(grid_size=10, vision_range=vision, normalize=False)
    seed = 0
    while True:  # an episode in which agent 1 sees the goals swapped
        obs, _ = view_env.reset(seed=seed, options={"layout": view_layout})
        if bool(view_env.core.swap[0]):
            break
        seed += 1
    view_state = view_env.state()
    for agent in view_env.possible_agents:
        view_obs[(view, agent)] = pd.Series(obs[agent], index=view_env.config.obs_fields)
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
# agent 1 (red) sees both goals. The table gives the vectors each agent receives.

# %% tags=["remove-input"]
pd.DataFrame(view_obs).T[list(GridConfig(vision_range=2).obs_fields)].astype(object).fillna("")

# %% [markdown]
# Own coordinates are absolute in both views. In the partial view agent 0's `goal_b` (goal 1,
# lower right) is zero with its flag off. Agent 1 sees the goals swapped in this episode, so the
# same physical goal sits in different slots for the two agents, which is what the shuffle is
# for.
#
# The paper's source has an empty `\includegraphics{ }` where its Figure 1 should be, captioned
# "A visualization of the $6 \times 6$ grid world environment with two agents (blue and red) and
# two goals (green squares)". Every board in this book is drawn with those colours. A state
# vector is all a drawing needs, so an episode is a list of `state()` values: here the scripted
# `OraclePolicy` (Section 4) plays one on the $10 \times 10$ board with vision 2.

# %% tags=["hide-input"]
oracle = OraclePolicy()
replay_env = parallel_env(grid_size=10, vision_range=2)
seed = 0
while True:  # the first layout that needs at least nine steps, long enough to watch
    replay_env.reset(seed=seed)
    if int(optimal_steps(replay_env.core.agents, replay_env.core.goals)[0]) >= 9:
        break
    seed += 1
states, frame_titles = [replay_env.state()], ["step 0"]
while replay_env.agents:
    a = oracle(None, replay_env.core)[0]
    _, rew, _, _, _ = replay_env.step({"agent_0": int(a[0]), "agent_1": int(a[1])})
    states.append(replay_env.state())
    frame_titles.append(f"step {len(states) - 1}, reward {rew['agent_0']:+.2f}")
plots.episode_animation(
    states, 10, vision_range=2, titles=frame_titles, max_frames=budget.animation_steps
)

# %% [markdown]
# **Figure 3.** An oracle episode on the $10 \times 10$ board with `vision_range=2`, one frame
# per step, looping (at most `budget.animation_steps` frames). The tinted windows show what each
# agent could see; the oracle ignores them, because it reads the true state.
#
# ## 4. The floor and the ceiling
#
# How often does the task succeed by accident? `RandomPolicy` draws both agents' actions
# uniformly, and `play_episodes` plays exactly one episode in each of `budget.eval_episodes`
# copies of the environment (so short episodes are not over-represented). We measure it on the
# paper's three grid sizes, fully and partially observable (vision 2).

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
                "success rate": p,
                "std. error": np.sqrt(p * (1 - p) / len(stats.success)),
                "truncated": float((stats.length >= T_MAX).mean()),
                "mean steps to success": stats.avg_steps,
                "stationary estimate": 1 - (1 - 2 / x**4) ** T_MAX,
            }
        )
        random_lengths.append(
            pd.DataFrame({"grid": f"{x}x{x}", "view": view, "length": stats.length})
        )
random_table = pd.DataFrame(random_rows).set_index(["grid", "view"])
percent = ["success rate", "std. error", "truncated", "stationary estimate"]
random_table.style.format(dict.fromkeys(percent, "{:.2%}") | {"mean steps to success": "{:.1f}"})

# %% tags=["hide-input"]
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
# **Figure 4.** Episode lengths of the uniformly random policy, one panel per grid size, full
# and partial view overlaid, as the share of each setting's episodes on a log scale. The spike
# at the dashed line is the episodes truncated at the time limit without success; everything
# left of it is an accidental success.
#
# Why does the random success rate fall so fast with the grid? A uniform random walk on the
# board (a move into a wall is a stay) has a symmetric transition matrix, so in the long run
# each agent is equally likely to be on any of the $X^2$ cells. Success needs both agents on the
# two goals in one of two ways, so a step succeeds with probability about $2 / X^4$, and an
# episode with about $1 - (1 - 2/X^4)^{T_{max}}$: the "stationary estimate" column. It is a
# back-of-the-envelope figure (the walkers start away from the goals), but it captures the
# fourth power: the joint positions grow as $X^4$ while the episode stays 200 steps long.
# Observability cannot matter, because the random policy never reads its observations.
#
# `OraclePolicy` cheats: it reads the true state, picks the assignment $g$ of agents to goals
# with the smaller *makespan* (the later of the two arrival times, in Manhattan distance
# $d_1$), and walks both agents straight there. Nothing can succeed sooner, so its episode
# length is the optimum
#
# $$\text{steps}^*(s_0) = \min_{g \in \{\text{straight}, \text{crossed}\}}
# \max_i \; d_1(\text{agent}_i, \text{goal}_{g(i)}),$$
#
# which `scripted.optimal_steps` computes from a layout. We run the oracle and compute the
# optimum on the very same random layouts (same seed), so we can check that the two agree
# episode by episode.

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
        }
    )
oracle_table = pd.DataFrame(oracle_rows).set_index("grid")
oracle_table.style.format({"oracle success rate": "{:.1%}"}, precision=2)

# %% tags=["hide-input"]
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
n_solved = int(np.ceil(ldc_success * len(best_6)))
easiest, hardest = np.sort(best_6)[:n_solved].mean(), np.sort(best_6)[-n_solved:].mean()

# %% [markdown]
# **Figure 5.** The fewest possible steps to success from a random layout, per grid size (the
# oracle achieves exactly these), as the share of the layouts played above; the dashed line
# marks the mean, and on the $6 \times 6$ panel a second line marks the paper's LDC average
# steps to success (its Table 3).
#
# The paper's LDC average must be over *successful* episodes: the failed ones run the full 200
# steps and alone would push an average over all episodes far higher. An average over successes
# favours easy layouts, so the right yardstick is the optimum on the layouts LDC solved, which
# lies between the mean optimum of the easiest and of the hardest layouts making up the same
# fraction:

# %% tags=["remove-input"]
display(
    Markdown(
        f"The paper's LDC on $6 \\times 6$ succeeds in {ldc_success:.1%} of episodes in "
        f"{ldc_steps} steps on average; the optimum is {easiest:.2f} steps over the easiest "
        f"{ldc_success:.1%} of our layouts and {hardest:.2f} over the hardest, so LDC's "
        f"successful episodes took between {max(ldc_steps - hardest, 0):.2f} and "
        f"{ldc_steps - easiest:.2f} steps more than the optimum (counting steps as we do)."
    )
)

# %% [markdown]
# ## 5. The batched core, PettingZoo's test, and the throughput
#
# The `ParallelEnv` is the standard interface, and the right one for inspecting a single
# episode. Training needs millions of steps, though, and one Python call per step per
# environment is slow. So the rules are written once, in `GridCore`, as tensor operations on a
# batch of $B$ environments, and the `ParallelEnv` is that same core with $B = 1$. First we check
# that the two give identical trajectories for the same seed and the same actions:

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
# PettingZoo ships its own test of the API contract (spaces, seeding, the dicts a step returns,
# the turn order of the AEC form). Both of our interfaces pass it; a failure raises:

# %%
parallel_api_test(parallel_env(grid_size=10, vision_range=2), num_cycles=200)
api_test(env(grid_size=10, vision_range=2), num_cycles=200)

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

# %% [markdown]
# The cost of a step in the wrapper is almost all Python: building dictionaries, checking the
# actions, converting tensors to NumPy. The batched core pays a similar fixed cost per call but
# shares it among $B$ environments, so its throughput grows almost linearly with $B$ until the
# tensor arithmetic dominates. This is why the trainers of the following chapters step
# `GridCore` directly with many environments and auto-reset, while the book uses the
# `ParallelEnv` whenever it looks at a single episode. The check above is what makes this safe.
#
# ## What we found

# %% tags=["remove-input"]
speed_up = bench_table["speed-up"]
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
baseline_10 = paper.table5()[("10x10 PO vision 2", "nocomm")]
random_10 = random_table.loc[("10x10", "partial (vision 2)"), "success rate"]
full, part = variants["full view"].obs_dim, variants["partial view (vision_range=2)"].obs_dim
bullets = [
    f"- **The observation.** One frame is {full} numbers in the full view and {part} with a "
    f"vision range (three visibility flags); Table 7's stack of {F} frames makes {F * full} and "
    f"{F * part}, where the paper's literal $4 \\times F$ would be {4 * F}.",
    f"- **The shuffle.** Agent 1 sees the goals in swapped order in {swap_share:.1%} of "
    f"{budget.eval_episodes:,} episodes, so the list order is no free convention.",
    "- **The floor.** Random actions succeed in "
    + ", ".join(f"{full_random[f'{x}x{x}']:.2%} on ${x} \\times {x}$" for x in GRIDS)
    + f" (full view; the partial view within {views_apart:.1f} standard errors). On "
    f"$10 \\times 10$ with vision 2 the paper's trained no-communication baseline reports "
    f"{baseline_10:.1%}, {100 * (baseline_10 - random_10):+.1f} points from random's "
    f"{random_10:.2%}.",
    f"- **The ceiling.** The oracle succeeds in {oracle_table['oracle success rate'].min():.1%} "
    f"of episodes, its length equal to the exact optimum episode by episode on "
    f"{oracle_table['oracle = optimum in every episode'].sum()} of {len(oracle_table)} grids: "
    + ", ".join(f"{v:.2f}" for v in oracle_table["E[optimal steps]"])
    + " steps on average.",
    f"- **The core.** The batched core reproduces the wrapper's states, observations and rewards "
    f"over {n_steps} checked steps, both interfaces pass PettingZoo's API tests, and "
    f"the core steps {speed_up.iloc[-1]:,.0f} times as many "
    f"environments per second at B = {BATCH_SIZES[-1]:,}.",
    "",
    "**So what.** Every learned agent in this book lives between the random row and the oracle "
    "row; a success rate means something only against those two.",
]
display(Markdown("\n".join(bullets)))

# %% [markdown]
# Next, Chapter 2 builds the A2C trainer on the batched core and trains the paper's
# no-communication baseline.
#
# ## Exercises
#
# **Exercise 1 (by hand, then in code).** An episode ends in success after $L$ steps, and on
# $k$ of those steps both agents stood on the same goal. What is its undiscounted return? Stage
# such an episode with a placed layout and check your formula for a few values of $k$.

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# Every step costs 0.01, the $k$ shared-goal steps cost 0.10 more each, and the last step adds
# 1.0, so $G = 1.0 - 0.01\,L - 0.10\,k$. In the scene below both agents step onto goal 0, stay
# there for $k - 1$ more steps, and then agent 1 steps down onto goal 1, so $L = k + 1$. The two
# last columns agree.
#
# </details>

# %% tags=["solution"]
for k in (1, 2, 5):
    ex_env = parallel_env(grid_size=6)
    ex_env.reset(options={"layout": {"agents": [(0, 0), (0, 2)], "goals": [(0, 1), (1, 1)]}})
    moves = [(4, 3)] + [(0, 0)] * (k - 1) + [(0, 2)]  # right/left, stays, then agent 1 down
    total = sum(ex_env.step({"agent_0": a0, "agent_1": a1})[1]["agent_0"] for a0, a1 in moves)
    print(
        f"k={k} L={len(moves)} return {total:.2f} formula {1.0 - 0.01 * len(moves) - 0.1 * k:.2f}"
    )

# %% [markdown]
# **Exercise 2.** Measure the random policy's success rate on the $10 \times 10$ grid for
# `vision_range` in None, 0, 1, 2, 3 and 5. How does it depend on the vision range, and why?
# What changes if you give every setting a different seed?

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# It does not depend on it at all. With the same seed the numbers are identical to the last
# digit (the code below prints them), because the random policy never reads its observations:
# the layouts come from the core's generator, the actions from the policy's own generator, and
# the vision range changes only what `observe()` returns, never the dynamics. With different
# seeds the rates differ only by sampling noise, within a few standard errors. Vision matters
# only for a policy that uses what it sees.
#
# </details>

# %% tags=["solution"]
for vision in (None, 0, 1, 2, 3, 5):
    cfg = GridConfig(grid_size=10, vision_range=vision)
    ex_stats = play_episodes(RandomPolicy(seed=0), cfg, budget.eval_episodes, seed=0)
    print(f"vision_range={vision}: success {ex_stats.success_rate:.4f}")

# %% [markdown]
# **Exercise 3.** Write the policy "agent 0 walks to the goal it is shown first (`goal_a`),
# agent 1 to the one it is shown second (`goal_b`)" from the observations alone (full view,
# relative encoding), and measure its success rate on $6 \times 6$ with `shuffle_goals` on and
# off. Explain both numbers.

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# With the shuffle off both agents see goal 0 first, so the convention sends them to different
# goals and succeeds in every episode, with no communication and nothing learned about the
# teammate. With the shuffle on, in about half the episodes agent 1's `goal_b` is goal 0: both
# agents walk to goal 0 and stand there, paying -0.11 per step, until the episode is truncated.
# The success rate drops to about one half (the code prints both), and the convention is no
# longer free.
#
# </details>


# %% tags=["solution"]
class ListOrderPolicy:
    """Agent 0 heads for its goal_a slot, agent 1 for its goal_b slot (relative offsets)."""

    def __call__(self, obs, core):
        offset = torch.stack((obs[:, 0, 4:6], obs[:, 1, 6:8]), dim=1)  # (B, agent, (dr, dc))
        dr, dc = offset[..., 0], offset[..., 1]
        action = torch.zeros(dr.shape, dtype=torch.long)
        action = torch.where(dc > 0, 4, torch.where(dc < 0, 3, action))
        return torch.where(dr > 0, 2, torch.where(dr < 0, 1, action))


for shuffle in (False, True):
    ex_stats = play_episodes(
        ListOrderPolicy(), GridConfig(grid_size=6, shuffle_goals=shuffle), budget.eval_episodes
    )
    print(f"shuffle_goals={shuffle}: success {ex_stats.success_rate:.1%}")
