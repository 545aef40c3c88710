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
# # Chapter 2. A2C and the no-communication baseline
#
# Chapter 1 built the world. This chapter builds the learner that every agent of the paper
# shares, and trains the simplest agent with it: two actor-critics that see only their own
# observations and never talk. The paper gives the trainer one short paragraph (Section 3.3)
# and a table of hyperparameters (Table 7, in the appendix). Reproducing it means reading
# every sentence closely, finding where it is silent or contradicts itself, and deciding.
# Each decision is named here, once, so the later chapters can rely on it.
#
# The plan of the chapter:
#
# 1. the objective and advantage actor-critic, written out next to the code: the network, the
#    Monte-Carlo return, the advantage, the loss and the optimiser; every setting of a run, and
#    where its value comes from;
# 2. the learning-rate schedule, and a contradiction between the paper's text and its Table 7;
# 3. two ways to turn experience into updates: the paper's "at the end of each episode", and the
#    modern rolling A2C with generalised advantage estimation, on an example small enough to
#    check by hand;
# 4. time limits and the learning-rate schedule: two readings of the paper that decide whether
#    the no-communication agent learns the $10 \times 10$ grid at all, measured in a $2 \times 2$
#    study read from the committed results;
# 5. the baseline trained live, at this run's budget, on the fully and the partially observable
#    $6 \times 6$ grids, under both update schemes, against the random floor and the oracle
#    ceiling of Chapter 1;
# 6. the same experiment at the paper budget, read from the committed results;
# 7. the two schemes side by side, and what it means for the later tables;
# 8. what we found, in numbers, and exercises.
#
# The trainer lives in one file, `plancomm.a2c`; every setting of a run in `plancomm.config`;
# the agents in `plancomm.agents`; the settings of every experiment of the book in
# `plancomm.experiments`. The chapter reads the
# compute budget from `PLANCOMM_BUDGET` (default `quick`): it decides how long each agent
# trains, how many seeds we run and how many episodes we evaluate.

# %%
import dataclasses
import inspect
import itertools
import math
import textwrap

import numpy as np
import pandas as pd
import seaborn as sns
import torch
from IPython.display import Markdown, display
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import PercentFormatter
from tqdm.auto import tqdm

from plancomm import paper, plots, source
from plancomm.a2c import (
    a2c_loss,
    a2c_terms,
    discounted_returns,
    gae,
    learning_rate,
    linear_lr,
    train,
)
from plancomm.agents.common import AgentLinear, Trunk
from plancomm.agents.nocomm import NoCommAgent
from plancomm.budgets import BUDGETS, get_budget
from plancomm.config import SCHEME_SETTINGS, Config, field_docs, make_agent
from plancomm.env import GridConfig
from plancomm.evaluation import evaluate
from plancomm.experiments import SETTINGS, TABLE5_SETTINGS, TIMELIMIT_CELLS, RunSpec
from plancomm.results import (
    binned_curves,
    curves_frame,
    evaluations_frame,
    load_results,
    paper_results_dir,
)
from plancomm.rollout import play_episodes
from plancomm.runio import read_config
from plancomm.scripted import OraclePolicy, RandomPolicy
from plancomm.stats import mean_ci

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")
print(
    f"{budget.seeds} seed(s) per experiment, {budget.train_env_steps(6):,} environment steps "
    f"of training per run on 6x6, {budget.agent_eval_episodes} evaluation episodes per trained "
    f"agent, {budget.eval_episodes} for the random and scripted policies"
)


# %% [markdown]
# ## 1. The objective and advantage actor-critic
#
# ### What the agents maximise
#
# Section 3.1 of the paper states the objective:
#
# > Each agent $i$ learns a policy $\pi_i(a_i | h_i)$ mapping its history $h_i$ to an action
# > $a_i$ to maximize the expected discounted team reward
# > $E[\sum_{t=0}^{T} \gamma^t R(s_t, \mathbf{a}_t)]$.
#
# Three things in this sentence shape the code. The reward $R$ is the *team's*: both agents
# maximise the same sum, so the task is fully cooperative. The history $h_i$ is approximated,
# as Section 3.2 says, by "a stack of the last four observations" (the `FrameStack` of
# `plancomm.agents.common`). And the horizon $T$ is finite: an episode ends on success or after
# 200 steps. The discount is Table 7's $\gamma = 0.99$. The two ends are not alike (success
# ends the task, the 200th step only ends the experiment's episode), and Section 4 shows that
# how the learner scores the second one decides whether it learns the large grids at all.
#
# ### The learner
#
# Section 3.3 describes the learner in three sentences:
#
# > We use an on-policy Advantage Actor-Critic (A2c) algorithm with a learned baseline ... The
# > actor and critic are separate neural networks with shared initial layers. Updates are
# > performed at the end of each episode.
#
# Advantage actor-critic keeps two functions of the agent's input: an *actor*, the policy
# $\pi_\theta(a \mid h)$, and a *critic*, a value estimate $V_\phi(h)$ of the return to come. The
# actor is pushed towards actions that turned out better than the critic expected, and the
# critic is regressed on what actually happened. We take the pieces one at a time.
#
# ### The network
#
# "Separate neural networks with shared initial layers" can be read in more than one way. We
# read it as one trunk of two hidden layers (Table 7: "Hidden Layers 2", "Hidden Dimension 64",
# ReLU) shared by the actor and the critic, with a separate linear head for each: five action
# logits and one value. Each of the two agents has its own copy of all of it: the agents share
# no weights. Here is the agent without communication, whole:

# %%
print(inspect.getsource(NoCommAgent))

# %% [markdown]
# The trunk and the heads are built from `AgentLinear`, a linear layer that stores one weight
# matrix per agent and applies agent $i$'s matrix to agent $i$'s input, so both agents run in
# one batched matrix product:

# %%
print(inspect.getsource(Trunk))
print(textwrap.dedent(inspect.getsource(AgentLinear.forward)))

# %% [markdown]
# The parameters of the fully observable $6 \times 6$ agent: every tensor has a leading axis of
# length 2, one slice per agent. The input is 4 frames of 8 numbers (Chapter 1).

# %%
agent_cfg = Config(model="nocomm", **SETTINGS["6x6 FO"])
torch.manual_seed(0)
agent = make_agent(agent_cfg)
display(
    pd.DataFrame(
        [
            {"parameter": name, "shape": tuple(p.shape), "numbers per agent": p[0].numel()}
            for name, p in agent.named_parameters()
        ]
    ).set_index("parameter")
)
per_agent = sum(p[0].numel() for p in agent.parameters())
print(
    f"input: {agent_cfg.frames} frames x {agent_cfg.env_config().obs_dim} entries = "
    f"{agent_cfg.frames * agent_cfg.env_config().obs_dim}; {per_agent:,} parameters per agent"
)

# %% [markdown]
# "Each agent has its own weights" is a property we can test. Change agent 0's input and
# nothing of agent 1's output moves; back-propagate a loss on agent 0's action logits and agent
# 1's weights receive no gradient:

# %%
stack = torch.randn(3, 2, agent_cfg.frames * agent_cfg.env_config().obs_dim)
changed = stack.clone()
changed[:, 0] += 1.0
out, out_changed = agent(stack), agent(changed)
print(
    "agent 1's logits and value unchanged:",
    torch.equal(out.action_logits[:, 1], out_changed.action_logits[:, 1])
    and torch.equal(out.value[:, 1], out_changed.value[:, 1]),
)
agent.zero_grad()
agent(stack).action_logits[:, 0].sum().backward()
print(
    "gradient reaching agent 1's weights:",
    max(float(p.grad[1].abs().max()) for p in agent.parameters() if p.grad is not None),
)

# %% [markdown]
# Note also what the critic sees: only its own agent's stack. The critic is as decentralised as
# the actor. The paper does not say whether its critic reads more (a centralised critic that
# sees both agents' observations during training is a common choice in MARL); "separate neural
# networks" per agent suggests it does not, and that is what we build.
#
# ### The return and the advantage
#
# At the end of an episode of length $T$ every step $t$ has a Monte-Carlo return, the discounted
# sum of the rewards that followed it:
#
# $$G_t = \sum_{k=0}^{T-1-t} \gamma^k r_{t+k} = r_t + \gamma\, G_{t+1}, \qquad G_T = 0.$$
#
# `discounted_returns` runs the recursion backwards over a batch of episodes of different
# lengths (`valid` marks each episode's steps):

# %%
source.show("returns")

# %% [markdown]
# The critic is the "learned baseline": it estimates $G_t$ from the agent's input, and the
# *advantage* of the action taken is how much better the return was than expected,
#
# $$A_t = G_t - V_\phi(h_t).$$
#
# Subtracting a baseline does not change the expected policy gradient, but it can reduce its
# variance a great deal: with rewards of $-0.01$ per step, almost every return in a failed
# episode is negative, and without a baseline every action of it would be discouraged alike.
#
# ### The loss
#
# One update minimises, averaged over every (step, agent) of the batch,
#
# $$L = \underbrace{-A_t \log \pi_\theta(a_t \mid h_t)}_{\text{actor}}
# + c_v \underbrace{\left(G_t - V_\phi(h_t)\right)^2}_{\text{critic}}
# - c_H \underbrace{H[\pi_\theta(\cdot \mid h_t)]}_{\text{entropy}},$$
#
# with the advantage treated as a constant in the actor term (it is `detach`ed), $c_v = 0.5$
# (Table 7's "Critic Loss Coefficient") and an entropy bonus $c_H$ that the paper does not
# mention (we come back to it). Agents that talk add one more term,
# $-\beta A_t \sum_k \log \pi_\theta(m^k_t \mid h_t)$, the policy gradient of the messages they
# sent, weighted by Table 7's "Message Loss Coefficient" $\beta = 0.1$; Chapter 3 is about it.
# `a2c_terms` computes the terms on a batch (the agent's `evaluate_actions` recomputes the
# forward pass on the stored inputs and scores the stored actions), and `a2c_loss` weights
# them. Here are both, whole:

# %%
print(inspect.getsource(a2c_terms))
print(inspect.getsource(a2c_loss))

# %% [markdown]
# ### The optimiser and one update
#
# Table 7 names the optimiser, Adam. `train` creates one Adam optimiser for all the parameters
# of the team. The two agents' gradients do not mix, because their parameters are disjoint
# slices and Adam adapts its step element by element; only the gradient-norm clip, computed
# over all parameters at once, couples them, by scaling both agents' gradients by the same
# factor. Each update sets the learning rate, collects a batch, and takes one step:

# %%
source.show("train-optimizer")
source.show("train-schedule")
source.show("train-update")

# %% [markdown]
# ### Every setting of a run, and where it comes from
#
# A run is described completely by one `Config`: the environment's fields, which it inherits
# from Chapter 1's `GridConfig`, and the learner's. Each field carries a docstring, which
# `config.field_docs` reads straight from the source, so the table below cannot drift from the
# code (the command line's help is the same text). The
# `source` column says where a value comes from: Table 7, the paper's text, or us (where the
# paper says nothing). The two "this chapter" columns are the values of the fully observable
# runs trained in Section 5, built exactly as the reproduction builds them (`RunSpec(...).config(budget)`).
# A default of None means "the scheme's setting": compare the `default` column with the two
# "this chapter" columns to see what each scheme fills in.

# %%
TABLE7_KEYS = {  # Config field -> Table 7 entry (plancomm.paper.HYPERPARAMETERS)
    "lr": "lr_initial",
    "lr_final": "lr_final",
    "gamma": "gamma",
    "critic_coef": "critic_coef",
    "max_cycles": "max_episode_length",
    "frames": "frame_stack",
    "hidden": "hidden_dim",
    "layers": "hidden_layers",
    "message_coef": "message_coef",
    "horizon": "itgm_horizon",
}
FROM_TEXT = {
    "model": "text (Sections 4-5)",
    "grid_size": "text (Section 3.2)",
    "vision_range": "text (Sections 3.2, 4.4, 6)",
    "obs_encoding": "text (appendix)",
    "shuffle_goals": "text (Section 3.2)",
    "forced_communication": "text (appendix)",
    "scheme": "text (Section 3.3): 'episode'",
    "message_range": "text (Section 4), Table 6",
    "message_count": "text (Section 4), Table 6",
    "straight_through": "text (Section 5.3)",
    "lr_schedule": "text (Section 3.3): 'linear'",
}
FIELDS = {f.name for f in dataclasses.fields(Config)}
TABLE7_KEYS = {k: v for k, v in TABLE7_KEYS.items() if k in FIELDS}

docs = field_docs(Config)
chapter_specs = {
    scheme: RunSpec("baseline", "nocomm", "6x6 FO", scheme, 0, budget.train_env_steps(6))
    for scheme in SCHEME_SETTINGS
}
chapter_cfgs = {scheme: spec.config(budget) for scheme, spec in chapter_specs.items()}
rows = []
for f in dataclasses.fields(Config):
    default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    table7 = paper.HYPERPARAMETERS.get(TABLE7_KEYS.get(f.name, ""), "")
    if f.name == "lr_final":
        origin = "text (Section 3.3), not Table 7"
    elif f.name in TABLE7_KEYS:
        origin = "Table 7"
    elif f.name in FROM_TEXT:
        origin = FROM_TEXT[f.name]
    elif "Table 7" in docs.get(f.name, ""):  # a field added after this chapter was written
        origin = "Table 7"
    else:
        origin = "ours (not in the paper)"
    rows.append(
        {
            "field": f.name,
            "default": repr(default),
            **{f"this chapter ({s})": repr(getattr(c, f.name)) for s, c in chapter_cfgs.items()},
            "source": origin,
            "Table 7": repr(table7) if table7 != "" else "",
            "description": docs.get(f.name, ""),
        }
    )
config_table = pd.DataFrame(rows).set_index("field")
with pd.option_context("display.max_colwidth", 90):
    display(config_table)

# %%
for f in TABLE7_KEYS:
    t7 = paper.HYPERPARAMETERS[TABLE7_KEYS[f]]
    for scheme, c in chapter_cfgs.items():
        if getattr(c, f) != t7:
            print(f"{f}: Table 7 says {t7!r}; the {scheme} scheme uses {getattr(c, f)!r}")
ours = config_table.index[config_table["source"] == "ours (not in the paper)"]
print("settings the paper does not state:", ", ".join(ours))

# %% [markdown]
# The printed lines are every place where the runs of this book depart from Table 7, and the
# list of settings the paper leaves open. We explain each in the next three sections. (The
# rolling scheme's `lr_final` is never reached: that scheme keeps its learning rate constant,
# Section 4.)
#
# ## 2. The learning-rate schedule
#
# Section 3.3 continues:
#
# > We use a linear learning rate decay schedule to balance exploration and exploitation. The
# > learning rate $\text{lr}_e$ for a given episode $e$ is calculated as:
# > $\text{lr}_{e} = \text{lr}_0 \left(1 - \frac{e}{E_{\text{total}}}\right)$ where
# > $\text{lr}_0$ is the initial learning rate and $E_{\text{total}}$ is the total number of
# > training episodes. This schedule, clipped at a minimum value of $1 \times 10^{-5}$, allows
# > for larger updates early in training and fine-tuning updates later, preventing catastrophic
# > forgetting.
#
# One line implements it:

# %%
print(inspect.getsource(linear_lr))

# %% [markdown]
# **A contradiction.** Table 7 lists an "Initial LR ($\text{lr}_0$)" of $10^{-3}$ and a
# "Final LR ($\text{lr}_f$)" of $10^{-4}$; the text clips at $10^{-5}$. The two cannot both
# hold: a linear decay from $10^{-3}$ clipped at $10^{-4}$ reaches its floor at 90% of
# training and stays there, one clipped at $10^{-5}$ only in the last 1%. (A third reading of
# "final LR", a straight line from $\text{lr}_0$ to $\text{lr}_f$, fits neither the formula
# nor the clip.) We follow the text, `lr_final = 1e-5`, because it gives a formula and Table 7
# only a number. The figure draws both, the schedule our episode scheme actually uses, and
# the rolling scheme's, which does not decay at all (Section 4 says why).

# %%
progress = np.linspace(0.0, 1.0, 401)
T7_LR0, T7_LRF = paper.HYPERPARAMETERS["lr_initial"], paper.HYPERPARAMETERS["lr_final"]
TEXT_FLOOR = Config().lr_final  # the text's clip, the lr_final default
schedules = {
    f"text: lr_0 = {T7_LR0:g}, clipped at {TEXT_FLOOR:g} (lr_final default)": Config(
        lr=T7_LR0, lr_final=TEXT_FLOOR
    ),
    f"Table 7: lr_0 = {T7_LR0:g}, final {T7_LRF:g}": Config(lr=T7_LR0, lr_final=T7_LRF),
    f"episode scheme: lr_0 = {SCHEME_SETTINGS['episode']['lr']:g}, clipped at {TEXT_FLOOR:g}": Config(
        scheme="episode", lr_final=TEXT_FLOOR
    ),
    f"rolling scheme: constant lr_0 = {SCHEME_SETTINGS['rolling']['lr']:g}": Config(
        scheme="rolling"
    ),
}
lr_frame = pd.concat(
    pd.DataFrame(
        {
            "progress": progress,
            "schedule": name,
            "lr": [learning_rate(c, p * c.total_env_steps) for p in progress],
        }
    )
    for name, c in schedules.items()
)
fig = plots.plot_lr_schedules(lr_frame, xlabel="training progress (share of the env-step budget)")
fig.set_size_inches(11.0, 3.6)  # room for the legend beside the panel, off the lines
fig.axes[0].xaxis.set_major_formatter(PercentFormatter(1.0))
sns.move_legend(fig.axes[0], "upper left", bbox_to_anchor=(1.01, 1), frameon=False)

# %% [markdown]
# **Figure 1.** The learning rate over training under four schedules, on a log scale: the
# paper's text (decay to a floor of $10^{-5}$, the `lr_final` default), the reading of Table 7
# as a floor of $10^{-4}$, the schedule of our `episode` scheme, which starts higher
# (Section 3), and the constant rate of our `rolling` scheme (Section 4). On a log scale a
# linear decay looks like a slow bend followed by a plunge; the floor is where the curve goes
# flat.

# %%
for name, c in schedules.items():
    if c.lr_schedule == "constant":
        print(f"{name}: stays at lr_0 = {c.lr:g} throughout")
        continue
    floor_at = 1 - c.lr_final / c.lr
    print(f"{name}: reaches its floor at {floor_at:.2%} of training")

# %% [markdown]
# **A named deviation: progress is counted in environment steps.** The paper's $e / E_\text{total}$
# counts episodes, which presumes that the number of training episodes is fixed in advance. We
# fix the training budget in *environment steps* instead (an episode of a good policy lasts a
# few steps, of a bad one 200, so a fixed number of episodes would give the better agents far
# less experience), and then $E_\text{total}$ is not known until training ends. So `train`
# asks `learning_rate` (shown in Section 4) for the rate after the steps spent so far, which,
# under the paper's schedule, is `linear_lr` of the fraction of the step budget spent:

# %%
source.show("train-schedule")

# %% [markdown]
# ## 3. Two ways to make an update
#
# ### The paper's: at the end of each episode
#
# "Updates are performed at the end of each episode" is the classic Monte-Carlo actor-critic:
# play an episode to its end, compute every $G_t$, then update. This is our `episode` scheme.
# `collect_episodes` plays $B$ episodes in lockstep, one per environment, until every one has
# ended, and marks which steps belong to a live episode:

# %%
source.show("collect-episodes")

# %% [markdown]
# With $B = 1$ this is the paper's regime exactly. With $B > 1$ one update averages the loss over
# every step of $B$ episodes: a less noisy gradient, at the price of $B$ times fewer updates
# for the same experience. Because the average is over *steps*, not episodes, a long (failed)
# episode weighs more in the update than a short (successful) one.
#
# ### The modern one: rolling A2C with GAE
#
# A2C as most libraries run it today (the synchronous form of Mnih et al.'s 2016 A3C) does not
# wait for episodes to end.
# Every $T$ steps (we use 20) it updates on what the $B$ environments did in those steps, and
# environments that finish an episode are reset at once and carry on. A step near the end of
# the window has only a few rewards after it, so its return is completed with the critic's own
# estimate of what comes after (it *bootstraps*), and the advantage is formed with generalised
# advantage estimation (GAE, Schulman et al. 2016):
#
# $$\delta_t = r_t + \gamma (1 - d_t) V(h_{t+1}) - V(h_t), \qquad
# A^{\text{GAE}(\lambda)}_t = \sum_{k \geq 0} (\gamma\lambda)^k \delta_{t+k}
# \ \text{(up to the end of the window or of the episode)},$$
#
# where $d_t$ marks the step on which an episode ended. The critic's target is
# $A_t + V(h_t)$. $\lambda$ trades bias (small $\lambda$ leans on the critic) against variance
# ($\lambda = 1$ sums real rewards as far as it can). This is our `rolling` scheme:

# %%
source.show("gae")
source.show("collect-rollout")

# %% [markdown]
# The flag $d_t$ marks the step on which an episode ended, by success or by the time-out at 200
# steps: either way $V(h_{t+1})$ there would be the first state of the *next* episode, so it is
# dropped. What takes its place after a time-out is a setting, `bootstrap_truncation`, and the
# subject of Section 4. The rolling scheme adds $\gamma V(s_T)$, the critic's value of the state
# the time-out cut off (the `bootstrap` argument of `gae` and of `discounted_returns`); the
# episode scheme keeps the paper's reading and scores a time-out like a success, with nothing
# after it.
#
# ### Both, on an episode you can check by hand
#
# Take a successful three-step episode: two ordinary steps ($-0.01$ each) and the success step
# ($+0.99$), with critic estimates of our choosing, 0.6, 0.7 and 0.9. The table puts what you
# would write on paper (explicit sums) next to what `discounted_returns` and `gae` compute.

# %%
gamma = 0.99
r = [-0.01, -0.01, 0.99]
v = [0.6, 0.7, 0.9]
T = len(r)
rewards = torch.tensor(r).view(T, 1)  # (T, B=1)
values = torch.tensor(v).view(T, 1, 1)  # (T, B=1, agents=1)
dones = torch.tensor([False, False, True]).view(T, 1)
last_value = torch.tensor([[0.5]])  # never used: the episode ends inside the window

G_code = discounted_returns(rewards, torch.ones(T, 1), gamma)[:, 0]
adv = {lam: gae(rewards, values, dones, last_value, gamma, lam)[:, 0, 0] for lam in (0.95, 1.0)}
G_hand = [sum(gamma**k * r[t + k] for k in range(T - t)) for t in range(T)]
delta = [r[t] + (gamma * v[t + 1] if t + 1 < T else 0.0) - v[t] for t in range(T)]
A_hand = [sum((gamma * 0.95) ** k * delta[t + k] for k in range(T - t)) for t in range(T)]
hand_table = pd.DataFrame(
    {
        "r_t": r,
        "V(h_t)": v,
        "G_t by hand": G_hand,
        "G_t discounted_returns": G_code.numpy(),
        "delta_t by hand": delta,
        "A_t GAE(0.95) by hand": A_hand,
        "A_t gae(λ=0.95)": adv[0.95].numpy(),
        "A_t gae(λ=1)": adv[1.0].numpy(),
        "G_t − V(h_t)": G_code.numpy() - np.array(v),
    }
).rename_axis("t")
display(hand_table.style.format("{:+.6f}"))
print(
    "the code agrees with the hand computation:",
    np.allclose(G_hand, G_code.numpy()) and np.allclose(A_hand, adv[0.95].numpy(), atol=1e-6),
)
print(
    "GAE with λ = 1 equals the Monte-Carlo advantage G_t − V(h_t):",
    np.allclose(adv[1.0].numpy(), G_code.numpy() - np.array(v), atol=1e-6),
)

# %% [markdown]
# Read the columns from the bottom up. The last step's return is its own reward; each earlier
# return is its reward plus $\gamma$ times the next return. The last two columns agree: when an
# episode ends in success inside the window, GAE with $\lambda = 1$ *is* the Monte-Carlo
# advantage (Exercise 3 asks why), so the two schemes differ in three ways only: $\lambda < 1$,
# the windows that cut episodes, where the rolling scheme bootstraps from the critic, and the
# time-outs, which the rolling scheme bootstraps too (Section 4).
#
# ### The settings of the two schemes, and why they depart from the paper
#
# Both schemes are used for every model of the book with the same settings, which live in one
# place, `config.SCHEME_SETTINGS` (a `Config` whose `num_envs`, `lr`, `bootstrap_truncation` or
# `lr_schedule` is left at None takes its scheme's value); the rolling scheme's window and GAE
# $\lambda$ are the `Config` defaults `rollout_steps` and `gae_lambda`, which only that scheme
# reads:

# %%
scheme_values = {scheme: dict(values) for scheme, values in SCHEME_SETTINGS.items()}
rolling_cfg = Config(scheme="rolling")
for name in ("rollout_steps", "gae_lambda"):  # Config defaults that only rolling reads
    scheme_values["rolling"][name] = getattr(rolling_cfg, name)
scheme_table = pd.DataFrame.from_dict(scheme_values, orient="index").rename_axis("scheme")
scheme_table["the paper"] = [
    "one episode per update, lr_0 = 1e-3 decayed linearly; time-outs: not discussed",
    "(not used by the paper)",
]
display(scheme_table.astype(object).fillna(""))
ep, ro = scheme_values["episode"], scheme_values["rolling"]
print(
    f"episode: {ep['num_envs']} episodes per update, lr_0 = {ep['lr']:g} ({ep['lr_schedule']}), "
    f"bootstrap_truncation={ep['bootstrap_truncation']}; rolling: "
    f"{ro['num_envs']} environments x {ro['rollout_steps']} steps = "
    f"{ro['num_envs'] * ro['rollout_steps']:,} steps per update, GAE λ = {ro['gae_lambda']}, "
    f"lr_0 = {ro['lr']:g} ({ro['lr_schedule']}), "
    f"bootstrap_truncation={ro['bootstrap_truncation']}"
)

# %% [markdown]
# **The episode scheme (the paper's, with two named deviations).** The paper updates after
# every single episode with $\text{lr}_0 = 10^{-3}$. We play several episodes per update and
# raise the initial learning rate (the values are printed above). Everything else follows the
# paper's reading, including the two points of Section 4: a time-out is scored as the end of
# the episode, and the learning rate decays linearly over the run. The reason for the two
# deviations is wall-clock
# time. With one episode per update every step of the environment is one Python-level forward
# pass of the network for a single environment, so the batched core of Chapter 1 cannot help,
# and the paper-budget runs would take far longer than this book can afford. We measure it on
# this machine, with short runs of both batch sizes:

# %%
speed = {}
for n_envs, steps in ((1, 2_000), (ep["num_envs"], 10_000)):
    cfg_speed = dataclasses.replace(chapter_cfgs["episode"], num_envs=n_envs, total_env_steps=steps)
    run = train(cfg_speed, progress=False)
    speed[n_envs] = run.metrics[-1]["env_steps"] / run.wall_s
paper_steps = BUDGETS["paper"].train_env_steps(6)
for n_envs, rate in speed.items():
    print(
        f"{n_envs:>2} episode(s) per update: {rate:,.0f} env steps/s, so one paper-budget run "
        f"({paper_steps:,} steps) would take about {paper_steps / rate / 60:,.0f} min"
    )

# %% [markdown]
# A batch of episodes also averages the gradient over several layouts instead of one, and the
# higher learning rate partly makes up for taking fewer update steps for the same experience.
# With $B$ episodes per update the loss is the mean over the batch's steps, so the gradient is
# on the same scale as for one episode; only its noise changes.
#
# **The rolling scheme (ours).** Its settings (printed above: dozens of environments, a window
# of a few tens of steps, GAE $\lambda$ just below 1, and Table 7's $\text{lr}_0$) are the usual
# ones of synchronous A2C; we add this scheme because it is how A2C is run today, and because a
# reproduction should know whether a result depends on the update scheme. It is also the
# corrected learner: it bootstraps a time-out from $V(s_T)$ and keeps its learning rate
# constant, the two corrections that the next section explains and measures.
#
# **Settings the paper does not state, the same for both schemes.** An entropy bonus
# $c_H = 0.01$ on the action distribution, a global gradient-norm clip at 0.5, and advantages
# used as they are (no per-batch standardisation). All three are common defaults of A2C
# implementations; the paper mentions none of them, so each is a choice of ours, listed in the
# table of Section 1 as "ours (not in the paper)".

# %% [markdown]
# ## 4. Time limits and the learning-rate schedule
#
# Two sentences of the paper read like bookkeeping and decide more than any setting so far:
# an episode "terminates upon success or after 200 timesteps", and the learning rate decays as
# $\text{lr}_e = \text{lr}_0 (1 - e / E_\text{total})$. This section reads each one closely,
# names the reading the paper's words suggest and the correction we make, and then measures
# both on the grid where it matters, the $10 \times 10$ grid of Table 5.
#
# ### A time-out is not the end of the task
#
# An episode can end in two ways. It *terminates* when the agents occupy both goals: the task
# is done and nothing follows, so the return after the last step is zero. It is *truncated*
# (a time-out) when the 200th step has passed: the experiment stops, but the task is not done,
# and had the clock allowed it the agents would have gone on paying $-0.01$ a step until they
# finished. The paper does not say how a time-out enters the returns. The reading its
# Monte-Carlo recursion suggests, and the one its objective $E[\sum_{t=0}^{T} \gamma^t R]$
# describes, is to score it like a termination: nothing after the last step.
#
# That reading has a cost for our agents. The critic estimates the return from the agent's
# input, the last four observations, and nothing in them says how many steps are left. Under
# terminal scoring the return of a state depends on exactly that. Pardo et al. (2018, "Time
# Limits in Reinforcement Learning") make the general point: a time limit that the agent
# cannot observe makes its value targets depend on something it cannot see, and when the limit
# is only there to end the experiment, the remedy is to *bootstrap* at a time-out, completing
# the return of the last step with the critic's value of the state the time-out cut off,
# $G_{T-1} = r_{T-1} + \gamma V(s_T)$, as if the episode went on, while the environment is reset
# all the same.
#
# A policy that never succeeds makes the difference concrete; early on the $10 \times 10$ grid
# almost every episode is such a failure. Its rewards are $-0.01$ at each of 200 steps. The cell
# below computes their returns with `discounted_returns`, once with the time-out scored as
# terminal and once bootstrapped from the true value of going on for ever at $-0.01$ a step,
# $V(s_T) = -0.01 / (1 - \gamma)$.

# %%
fail = torch.full((200, 1), -0.01)  # (T, B=1): a failed episode, no collisions
in_episode = torch.ones(200, 1)
v_forever = -0.01 / (1 - gamma)
v_cut_off = torch.zeros(200, 1)
v_cut_off[-1] = v_forever  # V(s_T), given at the truncated episode's last step
G_terminal = discounted_returns(fail, in_episode, gamma)[:, 0]
G_boot = discounted_returns(fail, in_episode, gamma, bootstrap=v_cut_off)[:, 0]
at = [0, 50, 100, 150, 190, 199]
display(
    pd.DataFrame(
        {
            "G_t, time-out as terminal": G_terminal[at].numpy(),
            "G_t, time-out bootstrapped": G_boot[at].numpy(),
        },
        index=pd.Index(at, name="step t"),
    ).style.format("{:+.4f}")
)
print(
    f"time-out as terminal: targets from {float(G_terminal.min()):+.3f} to "
    f"{float(G_terminal.max()):+.3f}; bootstrapped: {float(G_boot.min()):+.3f} at every step "
    f"(V(s_T) = -0.01 / (1 - gamma) = {v_forever:+.3f})"
)

# %% [markdown]
# Scored as terminal, the same failure has a target close to $-0.87$ at its first step and
# $-0.01$ at its last. A critic that cannot see the step count cannot tell these states apart
# by their step, so it regresses on a mixture and is wrong at both ends; its errors go straight
# into the advantages $G_t - V(h_t)$, and an action taken near the deadline looks better than
# the same action early, for a reason the action did not cause. Bootstrapped, every step of the
# failure has the same target, and a critic that cannot see the clock can learn it. (In
# training, $V(s_T)$ is the critic's own estimate, not the true value: the targets are then as
# good as the critic, the usual bargain of bootstrapping.)
#
# In the code, the runner computes $V(s_T)$ for every episode that a step truncated, from the
# frame stack that still holds its last state, before the environment resets it
# (`Runner.step` calls it when `cfg.bootstrap_truncation` is set). `gae` adds $\gamma V(s_T)$
# where its `bootstrap` argument gives it, and so does `discounted_returns` (Section 1) for the
# episode scheme:

# %%
source.show("truncation-values")
source.show("gae")

# %% [markdown]
# ### A schedule tied to the budget
#
# The paper's decay ends where training ends, at $E_\text{total}$. So the budget is part of the
# schedule: a run twice as long learns at a higher rate at every step, and a run stopped early
# is not the first part of a longer one. On a task with a sparse reward this matters in a
# particular way. Little is learned until successes are common enough to carry a signal, and
# on the $10 \times 10$ grid that takes a good part of the budget (the curves below show how
# much); by then a linear decay has taken away much of the step size, just when the agents
# need it. The paper's reason for decaying is "fine-tuning updates later, preventing
# catastrophic forgetting"; a constant rate gives that up in exchange for learning at full
# speed whenever the signal arrives. `learning_rate`, which `train` calls before every update,
# offers three schedules:

# %%
print(inspect.getsource(learning_rate))

# %% [markdown]
# `lr_schedule="linear"` with `lr_decay_env_steps=None` is the paper's decay over the whole run;
# an integer `lr_decay_env_steps` fixes the decay's horizon in environment steps, so that its
# shape no longer depends on the budget (a longer run holds the floor for longer);
# `lr_schedule="constant"` keeps $\text{lr}_0$ throughout. The study below compares the first
# and the last.
#
# ### The two corrections, as settings
#
# Both corrections are fields of `Config`, and both default to None, "the scheme's setting".
# The episode scheme keeps the paper's reading; the rolling scheme is the corrected learner.
# Either can be changed for one run, e.g. `Config(scheme="episode", bootstrap_truncation=True)`.

# %%
CORRECTIONS = ("bootstrap_truncation", "lr_schedule")
display(
    pd.DataFrame(
        {
            "the paper's reading": {"bootstrap_truncation": False, "lr_schedule": "linear"},
            **{
                f"{scheme} scheme": {k: getattr(Config(scheme=scheme), k) for k in CORRECTIONS}
                for scheme in SCHEME_SETTINGS
            },
        }
    ).T
)

# %% [markdown]
# ### What each correction does: a $2 \times 2$ study
#
# To see what each correction does, and whether either is enough alone, we train the
# no-communication agent on Table 5's $10 \times 10$ grid with vision 2, the setting where
# Chapter 6 finds every committed run at the random policy's level, under the rolling scheme,
# with each correction on and off: four cells (`experiments.TIMELIMIT_CELLS`), the paper
# budget's seeds in each, the paper budget's Table 5 length of training, and the paper
# budget's evaluation episodes per run with sampled and with greedy actions (the cell below
# prints all three). Everything else is the rolling scheme's. The runs are committed under
# `data/results/paper/timelimits`, written by
#
# ```bash
# python -m plancomm reproduce --budget paper --only timelimits --out data/results/paper
# ```
#
# and the cells below read the run folders it writes. The random policy, played here on the
# same grid, is the floor.

# %%
TL_SETTING = TABLE5_SETTINGS[0]
CELL_NAMES = {  # (bootstrap_truncation, lr_schedule) -> the cell's name in tables and figures
    (False, "linear"): "the paper's reading",
    (True, "linear"): "bootstrap only",
    (False, "constant"): "constant lr only",
    (True, "constant"): "both (the rolling scheme)",
}
assert set(CELL_NAMES) == {tuple(value for _, value in cell) for cell in TIMELIMIT_CELLS}


def tl_cell(result: dict) -> str:
    """The name of the cell a time-limit run belongs to, from its spec's settings."""
    settings = dict(map(tuple, result["spec"]["settings"]))
    return CELL_NAMES[tuple(settings[k] for k in CORRECTIONS)]


tl_root = paper_results_dir()
tl_runs = load_results(tl_root, "timelimits")
tl_expected = len(TIMELIMIT_CELLS) * BUDGETS["paper"].seeds
print(
    f"{len(tl_runs)} of the {tl_expected} expected runs ({len(TIMELIMIT_CELLS)} cells x "
    f"{BUDGETS['paper'].seeds} seeds, no-comm, {TL_SETTING}, rolling scheme) are present in "
    f"{tl_root.name}/timelimits/"
)
if tl_runs:
    steps_run = sorted({r["spec"]["env_steps"] for r in tl_runs})
    episodes_run = sorted({ev["episodes"] for r in tl_runs for ev in r["evaluations"].values()})
    print(f"env steps per run: {steps_run}; evaluation episodes per run and mode: {episodes_run}")
else:
    print("none yet: run the command above to produce them; the table and Figure 2 are skipped")
tl_random = play_episodes(
    RandomPolicy(0), GridConfig(**SETTINGS[TL_SETTING]), budget.eval_episodes, seed=400
).success_rate
print(
    f"random policy on {TL_SETTING}: {tl_random:.1%} success over {budget.eval_episodes} episodes"
)

# %% [markdown]
# The table gives, per cell and evaluation mode, the mean success over seeds (each seed's
# evaluation episodes averaged first), its 95% percentile-bootstrap interval over seeds
# (`stats.mean_ci`, a Student-t interval), and every seed's value.

# %%
if tl_runs:
    tl_evals = evaluations_frame(tl_runs)
    tl_evals["cell"] = tl_evals["run_id"].map({r["run_id"]: tl_cell(r) for r in tl_runs})
    tl_rows = []
    for (b, schedule), cell in CELL_NAMES.items():
        for mode in ("sampled", "greedy"):
            g = tl_evals[
                (tl_evals["cell"] == cell)
                & (tl_evals["mode"] == mode)
                & (tl_evals["ablate"] == "none")
            ].sort_values("seed")
            if g.empty:
                continue
            ci = mean_ci(g["success_rate"].to_numpy())
            tl_rows.append(
                {
                    "cell": cell,
                    "mode": mode,
                    "bootstrap_truncation": b,
                    "lr_schedule": schedule,
                    "seeds": len(g),
                    "success rate": ci.estimate,
                    "95% CI low": ci.low,
                    "95% CI high": ci.high,
                    "per seed": ", ".join(f"{x:.1%}" for x in g["success_rate"]),
                }
            )
    tl_table = pd.DataFrame(tl_rows).set_index(["cell", "mode"])
    display(tl_table)
else:
    tl_table = None

# %% [markdown]
# How much of the way from the paper's reading to both corrections does each one go? The next
# table gives each correction's gain in success over the paper's reading, alone and when it is
# added to the other, in percentage points and as a share of the gain of both together; the
# last row is what the two together add beyond the sum of their separate gains.

# %%
if tl_table is not None and set(CELL_NAMES.values()) <= set(tl_table.index.get_level_values(0)):
    m = tl_table["success rate"].unstack("mode")[["sampled", "greedy"]]
    by_key = {key: m.loc[name] for key, name in CELL_NAMES.items()}
    paper_cell, both_cell = by_key[(False, "linear")], by_key[(True, "constant")]
    boot_only, const_only = by_key[(True, "linear")], by_key[(False, "constant")]
    total_gain = both_cell - paper_cell
    gains = pd.DataFrame(
        {
            "bootstrap alone": boot_only - paper_cell,
            "constant lr alone": const_only - paper_cell,
            "bootstrap, added to constant lr": both_cell - const_only,
            "constant lr, added to bootstrap": both_cell - boot_only,
            "both": total_gain,
            "interaction (both minus the two alone)": total_gain
            - (boot_only - paper_cell)
            - (const_only - paper_cell),
        }
    ).T
    shares = gains.div(total_gain)
    display(
        pd.concat({"gain (points)": gains * 100, "share of both": shares}, axis=1)
        .style.format("{:+.1f}", subset="gain (points)")
        .format("{:.0%}", subset="share of both")
    )
else:
    gains = None
    print("not every cell is present: the shares are skipped")

# %% [markdown]
# The learning curves are the training success rate of the episodes that finished in each
# update, averaged within 40 equal bins of environment steps per run (`results.binned_curves`,
# each update weighted by the episodes it finished), then over the seeds of each cell.

# %%
LEVEL_STYLES = {  # the reference lines of this chapter's figures, named in their legends
    "random policy": {"color": "0.3", "ls": ":", "lw": 1.4},
    "oracle": {"color": "0.3", "ls": "--", "lw": 1.2},
}


def draw_levels(fig, levels: dict, extra: tuple = ((), ())) -> None:
    """Horizontal lines at ``levels[panel title]`` (a list of ``(y, name)``, the names keys of
    ``LEVEL_STYLES``) on each panel of ``fig``, named in the legend beside the last panel
    together with the ``extra`` (handles, labels), rather than written over the data."""
    drawn = set()
    for ax in fig.axes:
        for level, name in levels.get(ax.get_title(), []):
            ax.axhline(level, zorder=1, **LEVEL_STYLES[name])
            drawn.add(name)
    names = [name for name in LEVEL_STYLES if name in drawn]
    ax = fig.axes[-1]
    legend = ax.get_legend()
    ax.legend(
        [*legend.legend_handles, *(Line2D([], [], **LEVEL_STYLES[n]) for n in names), *extra[0]],
        [*(t.get_text() for t in legend.get_texts()), *names, *extra[1]],
        title=legend.get_title().get_text(),
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
        frameon=False,
    )


if tl_runs:
    tl_curves = curves_frame(tl_root, tl_runs)
    tl_curves["cell"] = tl_curves["run_id"].map({r["run_id"]: tl_cell(r) for r in tl_runs})
    tl_binned = binned_curves(tl_curves, bins=40, by=("cell",))
    order = {name: k for k, name in enumerate(CELL_NAMES.values())}
    tl_binned = tl_binned.sort_values("cell", key=lambda c: c.map(order), kind="stable")
    tl_binned["panel"] = f"no-comm, {TL_SETTING}, rolling scheme"
    fig = plots.plot_learning_curves(
        tl_binned,
        col="panel",
        hue="cell",
        panel_inches=7.0,
        xlabel="environment steps",
        ylabel="training success rate (sampled actions)",
    )
    draw_levels(fig, {tl_binned["panel"].iloc[0]: [(tl_random, "random policy")]})
    fig.suptitle(
        "Time-outs bootstrapped or not, learning rate decayed or constant", fontsize="medium"
    )
else:
    print("no committed time-limit runs: Figure 2 is skipped")

# %% [markdown]
# **Figure 2.** Training success rate (sampled actions) against environment steps of the
# no-communication agent on the $10 \times 10$ grid with vision 2, rolling scheme, in the four
# cells of the study: the mean over each cell's seeds (counted in the table above) with a 95%
# bootstrap band over seeds, up to the end of the runs' training, Table 5's length at the paper
# budget. The dotted line is the random policy's success on the same grid.
#
# When does training take off? For each run, the first bin in which its training success
# passed 50%, and the learning rate the paper's schedule would have left at that step in a run
# of this length:

# %%
if tl_runs:
    crossed = tl_binned[tl_binned["success_rate"] > 0.5].groupby("run_id")["env_steps"].min()
    paper_schedule = Config(
        scheme="rolling", lr_schedule="linear", total_env_steps=int(tl_curves["env_steps"].max())
    )
    takeoff = []
    for cell in CELL_NAMES.values():
        ids = sorted(
            {i for i, c in zip(tl_binned["run_id"], tl_binned["cell"], strict=True) if c == cell}
        )
        steps = crossed.reindex(ids).dropna()
        takeoff.append(
            {
                "cell": cell,
                "seeds": len(ids),
                "seeds above 50%": len(steps),
                "median step of crossing": steps.median() if len(steps) else math.nan,
                "linear lr there / lr_0": (
                    learning_rate(paper_schedule, steps.median()) / paper_schedule.lr
                )
                if len(steps)
                else math.nan,
            }
        )
    takeoff = pd.DataFrame(takeoff).set_index("cell")
    display(
        takeoff.style.format(
            {"median step of crossing": "{:,.0f}", "linear lr there / lr_0": "{:.0%}"},
            na_rep="never",
        )
    )

# %% [markdown]
# The committed Table 5 runs of the no-communication agent under the rolling scheme (Chapter 6)
# are this corrected learner on the same grid, trained for Table 5's longer budget. Their
# stored configs say which learner they are, and their success shows where the learner of the
# last cell goes with more steps:

# %%
t5_runs = [
    r
    for r in load_results(tl_root, "table5")
    if (r["spec"]["model"], r["spec"]["setting"], r["spec"]["scheme"])
    == ("nocomm", TL_SETTING, "rolling")
]
if t5_runs:
    learners = {
        tuple(getattr(read_config(tl_root / r["run_id"] / "config.json"), k) for k in CORRECTIONS)
        for r in t5_runs
    }
    t5_steps = int(np.median([r["env_steps"] for r in t5_runs]))
    t5_ev = evaluations_frame(t5_runs)
    t5_means = t5_ev[t5_ev["ablate"] == "none"].groupby("mode")["success_rate"].mean()
    print(
        f"committed Table 5, no-comm, {TL_SETTING}, rolling: {len(t5_runs)} runs of "
        f"{t5_steps:,} env steps trained with (bootstrap_truncation, lr_schedule) = "
        f"{', '.join(map(str, sorted(learners)))}; mean success {t5_means['sampled']:.1%} "
        f"sampled, {t5_means['greedy']:.1%} greedy"
    )
else:
    print("the committed Table 5 runs are not present: no comparison")

# %% [markdown]
# ### What the study shows
#
# The lines below state the study's result from the numbers above.


# %%
def ci_text(cell: str, mode: str) -> str:
    """A cell's mean success with its 95% CI over seeds, as text."""
    row = tl_table.loc[(cell, mode)]
    return f"{row['success rate']:.1%} [{row['95% CI low']:.1%}, {row['95% CI high']:.1%}]"


def seed_range(cell: str, mode: str) -> str:
    """The lowest and highest seed of a cell, as text."""
    g = tl_evals[
        (tl_evals["cell"] == cell) & (tl_evals["mode"] == mode) & (tl_evals["ablate"] == "none")
    ]["success_rate"]
    return f"{g.min():.1%} to {g.max():.1%}"


if gains is not None:
    paper_name, both_name = CELL_NAMES[(False, "linear")], CELL_NAMES[(True, "constant")]
    singles = [CELL_NAMES[(True, "linear")], CELL_NAMES[(False, "constant")]]
    inter = gains.loc["interaction (both minus the two alone)", "sampled"]
    lines = [
        f"* **The paper's reading** (time-outs terminal, lr decayed over the run): "
        f"{ci_text(paper_name, 'sampled')} sampled, {ci_text(paper_name, 'greedy')} greedy; "
        f"the random policy succeeds in {tl_random:.1%}.",
        *[
            f"* **{name.capitalize()}**: {ci_text(name, 'sampled')} sampled, "
            f"{ci_text(name, 'greedy')} greedy, with seeds from {seed_range(name, 'sampled')} "
            f"(sampled); alone it goes {shares.loc[gain, 'sampled']:.0%} of the way to both "
            f"corrections (sampled)."
            for name, gain in zip(singles, ("bootstrap alone", "constant lr alone"), strict=True)
        ],
        f"* **Both corrections**: {ci_text(both_name, 'sampled')} sampled, "
        f"{ci_text(both_name, 'greedy')} greedy, with seeds from "
        f"{seed_range(both_name, 'sampled')} (sampled); together they add "
        f"{abs(inter) * 100:.1f} points {'more' if inter > 0 else 'less'} than the sum of "
        f"their separate gains (sampled).",
    ]
    display(Markdown("\n".join(lines)))

    boot_name, const_name = singles
    longer = (
        f" Trained for {t5_steps:,} steps (Table 5, Chapter 6), the same learner "
        f"reaches {t5_means['sampled']:.1%} sampled and {t5_means['greedy']:.1%} greedy."
        if t5_runs
        else ""
    )
    display(
        Markdown(
            f"**Under the paper's reading the no-communication agent does not learn this grid in "
            f"{max(steps_run):,} steps.** Its seeds reach {seed_range(paper_name, 'sampled')} "
            f"sampled success, beside the random policy's {tl_random:.1%}, and "
            f"{seed_range(paper_name, 'greedy')} greedy.\n\n"
            f"**Either correction alone helps some seeds, not all.** With bootstrapped time-outs "
            f"alone the seeds reach {seed_range(boot_name, 'sampled')}, with a constant learning "
            f"rate alone {seed_range(const_name, 'sampled')} (sampled).\n\n"
            f"**With both, every seed learns.** The seeds reach {seed_range(both_name, 'sampled')} "
            f"sampled success, {inter * 100:.1f} points more than the two separate gains add up "
            f"to, and {seed_range(both_name, 'greedy')} greedy, below sampled (Section 7 says "
            f"why a deterministic policy can lose to a sampled one).{longer}"
        )
    )

# %% [markdown]
# The curves of Figure 2 suggest why the two corrections matter together: successes stay rare
# for a long stretch of the run (the take-off table above), so the critic spends that stretch
# on failures, the very returns that terminal scoring makes unpredictable, while the linear
# schedule keeps shrinking the step size. Each correction removes an obstacle that the other
# leaves in place.
#
# This is why the rolling scheme is the corrected learner, and why the book keeps the episode
# scheme at the paper's reading: the one shows what a sound A2C does with the paper's agents,
# the other what the paper's own recipe does. The committed paper-budget results of the other
# experiments (Section 6 of this chapter, Chapters 3 to 8) use the two schemes as they are
# today: their rolling runs are the corrected learner, their episode runs the paper's reading,
# and each run's `config.json` says which (Section 6 checks it). `reproduce` compares a run's
# stored config with today's and trains again any run made with other settings.

# %% [markdown]
# ## 5. The baseline without communication, trained live
#
# The paper's no-communication baseline appears in its Table 5, on the $10 \times 10$ and
# $15 \times 15$ grids (Chapter 6). On the $6 \times 6$ grid the paper reports only LDC
# (Tables 3 and 4), but the baseline is the control every LDC number must be read against, so we
# train it in both $6 \times 6$ settings: fully observable, and partially observable with
# `vision_range=3` (the setting of Table 4). On a $6 \times 6$ board a radius of 3 is a wide
# window:

# %%
cells = np.array([(i, j) for i in range(6) for j in range(6)])
cheb = np.abs(cells[:, None, :] - cells[None, :, :]).max(-1)
seen = ((cheb <= 3).sum(1) - 1) / (len(cells) - 1)  # other cells within vision 3
print(
    f"with vision_range=3 on 6x6 an agent sees on average {seen.mean():.1%} of the other cells "
    f"(from a corner {seen.min():.1%}, from the centre {seen.max():.1%})"
)

# %% [markdown]
# Every run below is built by the same line the reproduction uses,
# `RunSpec("baseline", "nocomm", setting, scheme, seed, budget.train_env_steps(6)).config(budget)`,
# so the chapter's runs and the committed runs of Section 6 differ only in their budget; under
# the rolling scheme both are the corrected learner of Section 4. After training, each agent is evaluated on `budget.agent_eval_episodes` fresh episodes
# twice: with actions *sampled* from the policy, as in training, and *greedily* (the most
# probable action). The paper does not say which it reports.

# %%
SETTINGS_HERE = ("6x6 FO", "6x6 PO vision 3")
specs = [
    RunSpec("baseline", "nocomm", setting, scheme, seed, budget.train_env_steps(6))
    for setting in SETTINGS_HERE
    for scheme in SCHEME_SETTINGS
    for seed in range(budget.seeds)
]
example = specs[0].config(budget)
print(
    f"{len(specs)} runs; what RunSpec sets in {specs[0].run_id}, beside the Config defaults:",
    {k: v for k, v in example.to_dict().items() if v != getattr(Config(), k)},
)

live_results, live_curves = [], []
for spec in tqdm(specs, desc="baseline runs", unit="run"):
    cfg = spec.config(budget)
    result = train(cfg)
    evaluations = {
        f"{mode}/none": evaluate(result.agent, cfg, cfg.eval_episodes, greedy=mode == "greedy")
        for mode in ("sampled", "greedy")
    }
    live_results.append(
        {  # the same fields as a committed result.json
            "spec": dataclasses.asdict(spec),
            "run_id": spec.run_id,
            "budget": budget.name,
            "train_wall_s": result.wall_s,
            "env_steps": result.metrics[-1]["env_steps"],
            "evaluations": evaluations,
        }
    )
    live_curves.append(
        pd.DataFrame(result.metrics).assign(
            run_id=spec.run_id, setting=spec.setting, scheme=spec.scheme, seed=spec.seed
        )
    )
live_curves = pd.concat(live_curves, ignore_index=True)
print(f"trained {len(live_results)} runs in {sum(r['train_wall_s'] for r in live_results):.0f} s")

# %% [markdown]
# ### The floor and the ceiling
#
# Chapter 1's two yardsticks, on the same two settings: the uniformly random policy, and the
# oracle that reads the true state and walks both agents to the assignment that finishes
# soonest.

# %%
yardsticks = []
for i, setting in enumerate(SETTINGS_HERE):
    env_cfg = GridConfig(**SETTINGS[setting])
    for name, policy in (("random", RandomPolicy(seed=300 + i)), ("oracle", OraclePolicy())):
        stats = play_episodes(policy, env_cfg, budget.eval_episodes, seed=300 + i)
        yardsticks.append(
            {
                "setting": setting,
                "policy": name,
                "episodes": budget.eval_episodes,
                "success rate": stats.success_rate,
                "avg steps to success": stats.avg_steps,
            }
        )
yardsticks = pd.DataFrame(yardsticks).set_index(["setting", "policy"])
display(yardsticks)
random_rate = {s: yardsticks.loc[(s, "random"), "success rate"] for s in SETTINGS_HERE}
oracle_rate = {s: yardsticks.loc[(s, "oracle"), "success rate"] for s in SETTINGS_HERE}
t3 = {(n.metric, n.condition): n.value for n in paper.TABLE_3}
t4 = {(n.metric, n.condition): n.value for n in paper.TABLE_4}
PAPER_LDC = {
    "6x6 FO": t3[("success_rate", "messages")],  # the paper reports LDC only here
    "6x6 PO vision 3": t4[("success_rate", "messages")],
}

# %% [markdown]
# ### Learning curves
#
# During training `train` logs, after every update, the success rate of the episodes that
# finished in it. Updates of the two schemes contain different numbers of steps, so we average
# each run's log within equal bins of environment steps (`results.binned_curves`, each update
# weighted by the number of episodes it finished) and then draw the mean over seeds with a 95%
# bootstrap band.

# %%
BINS = 25
live_binned = binned_curves(live_curves, bins=BINS, by=("setting", "scheme"))
refs = {s: [(random_rate[s], "random policy"), (oracle_rate[s], "oracle")] for s in SETTINGS_HERE}
fig = plots.plot_learning_curves(live_binned)
draw_levels(fig, refs)

# %% [markdown]
# **Figure 3.** Training success rate of the no-communication baseline against environment
# steps, on the fully observable $6 \times 6$ grid (left) and with `vision_range=3` (right),
# under the paper's `episode` scheme and the `rolling` scheme: the mean over this run's seeds,
# with a 95% bootstrap band over seeds (none with a single seed), at this run's budget. The
# dotted line is the random policy, the dashed line the oracle. The success rate is measured
# on the episodes the agents played while learning, with sampled actions.
#
# Why weight by episodes? All environments of the rolling scheme start together, so during the
# first 200 steps the only episodes that can end are successes (a failure needs 200 steps). An
# update's success rate is taken over the few episodes that ended in it, so a plain average of
# the updates in a bin would make the first bin read far too high; weighted by the episodes
# finished, the bin's success rate is the share of its episodes that succeeded. The two
# averages of the first bin, side by side:

# %%
unweighted = live_curves.assign(  # every update that finished an episode counts once
    episodes=live_curves["success_rate"].notna().astype(int).groupby(live_curves["run_id"]).cumsum()
)  # (both schemes, so that the bins are Figure 3's)
keys = ["run_id", "setting", "scheme", "seed", "env_steps"]
both = binned_curves(unweighted, bins=BINS, by=("setting", "scheme")).merge(
    live_binned, on=keys, suffixes=(" per update", " per episode")
)[[*keys, "success_rate per update", "success_rate per episode"]]
both = both[both["scheme"] == "rolling"]
by_bin = both.groupby("env_steps")[["success_rate per update", "success_rate per episode"]].mean()
by_bin = by_bin.dropna()  # bins in which no episode ended
if by_bin.empty:
    print("at this budget no rolling update finished an episode")
else:
    earliest, later = by_bin.iloc[0], by_bin.iloc[1:]
    gap_later = (later["success_rate per update"] - later["success_rate per episode"]).abs()
    print(
        f"rolling scheme, earliest bin: success {earliest['success_rate per update']:.1%} "
        f"averaged over updates, {earliest['success_rate per episode']:.1%} over episodes (mean "
        f"over runs; Figure 3 draws the second); in the later bins the two differ by at most "
        f"{gap_later.max() if len(later) else float('nan'):.1%}"
    )

# %% [markdown]
# After the first bin every update contains a mix of successes and failures; how far apart the
# two averages still are is the last number printed. The final evaluation below does not have
# the problem at all: it plays exactly one episode in each of a batch of environments.
#
# ### Final evaluation
#
# Each trained agent, evaluated on fresh layouts: the success rate and the average number of
# steps of the successful episodes, per seed.


# %%
def seed_table(evals: pd.DataFrame) -> pd.DataFrame:
    """Success and average steps to success per run, greedy and sampled side by side."""
    evals = evals.assign(avg_steps=pd.to_numeric(evals["avg_steps"]))
    wide = evals.pivot_table(
        index=["setting", "scheme", "seed"],
        columns="mode",
        values=["success_rate", "avg_steps"],
        sort=False,
    )
    wide.columns = [f"{mode} {metric.replace('_', ' ')}" for metric, mode in wide.columns]
    return wide[
        [
            c
            for c in (
                "greedy success rate",
                "sampled success rate",
                "greedy avg steps",
                "sampled avg steps",
            )
            if c in wide
        ]
    ]


def mean_table(evals: pd.DataFrame) -> pd.DataFrame:
    """Mean success over seeds with a 95% percentile-bootstrap CI over seeds."""
    out = []
    evals = evals.assign(avg_steps=pd.to_numeric(evals["avg_steps"]))
    for (setting, scheme, mode), g in evals.groupby(["setting", "scheme", "mode"], sort=False):
        ci = mean_ci(g["success_rate"].to_numpy())
        steps = g["avg_steps"].dropna()
        out.append(
            {
                "setting": setting,
                "scheme": scheme,
                "mode": mode,
                "seeds": len(g),
                "success rate": ci.estimate,
                "95% CI low": ci.low,
                "95% CI high": ci.high,
                "avg steps to success": steps.mean() if len(steps) else math.nan,
            }
        )
    return pd.DataFrame(out).set_index(["setting", "scheme", "mode"])


live_evals = evaluations_frame(live_results)
display(seed_table(live_evals))
live_means = mean_table(live_evals)
display(live_means)

# %% [markdown]
# With as few seeds as a classroom budget affords, the bootstrap interval over seeds is crude
# (with two seeds it can only take three values); the per-seed rows are the honest picture.
# The figure puts both on one page, with the random policy marked.

# %%
pooled_random = float(np.mean(list(random_rate.values())))
pooled_oracle = float(np.mean(list(oracle_rate.values())))
PAPER_STYLE = {"color": "black", "ls": "-", "lw": 2.0}


def mark_levels(fig) -> None:
    """The random policy's and the oracle's levels across both panels of a per-setting figure
    and, over each setting, a short line at the paper's LDC success there (Tables 3 and 4),
    all named in the legend beside the last panel."""
    for ax in fig.axes:
        for i, tick in enumerate(ax.get_xticklabels()):
            if tick.get_text() in PAPER_LDC:
                ax.hlines(PAPER_LDC[tick.get_text()], i - 0.42, i + 0.42, zorder=4, **PAPER_STYLE)
    both = [(pooled_random, "random policy"), (pooled_oracle, "oracle")]
    draw_levels(
        fig,
        {ax.get_title(): both for ax in fig.axes},
        ([Line2D([], [], **PAPER_STYLE)], ["the paper's LDC,\nwith messages"]),
    )


fig = plots.plot_seed_results(
    live_evals, col="mode", xlabel="setting (6x6 grid)", ylabel="evaluation success rate"
)
mark_levels(fig)

# %% [markdown]
# **Figure 4.** Final evaluation of the no-communication baseline at this run's budget: one
# dot per seed, and the mean over seeds with its 95% bootstrap interval (diamonds), with
# sampled actions (left) and greedy actions (right), per setting and update scheme. The
# dotted line is the random policy (the same in both settings, since it never reads its
# observations), the dashed line the oracle; the short black line over each setting is the
# paper's LDC success with messages there (Tables 3 and 4), a team that talks, for
# orientation.

# %%
for setting in SETTINGS_HERE:
    for mode in ("sampled", "greedy"):
        parts = [
            f"{scheme} {live_means.loc[(setting, scheme, mode), 'success rate']:.1%}"
            for scheme in SCHEME_SETTINGS
        ]
        print(
            f"{setting}, {mode}: "
            + ", ".join(parts)
            + f"; random {random_rate[setting]:.1%}, oracle {oracle_rate[setting]:.0%}"
        )
print(
    f"for orientation, the paper's LDC (Tables 3-4): {t3[('success_rate', 'messages')]:.1%} on "
    f"6x6 FO, {t4[('success_rate', 'messages')]:.1%} on 6x6 PO vision 3"
)

# %% [markdown]
# ## 6. The same experiment at the paper budget
#
# The `paper` budget trains the same four configurations (two settings, two schemes) longer
# and with more seeds. It takes hours on a CPU, so its results are committed to the
# repository, in `data/results/paper`, by this command:
#
# ```bash
# python -m plancomm reproduce --budget paper --only baseline --jobs 2 --out data/results/paper
# ```
#
# `reproduce` calls `sweep.run_one` for each run, which builds its `Config` with the
# same `RunSpec(...).config(budget)` as Section 5, trains it with `train`, evaluates it with
# `evaluate` and writes `config.json`, `result.json` and `metrics.csv`. The runs are written
# one by one as they finish, so the folder may hold only some of them; the cells below use
# whatever is there.

# %%
paper_budget = BUDGETS["paper"]
paper_root = paper_results_dir()
paper_runs = load_results(paper_root, "baseline")
expected = len(SETTINGS_HERE) * len(SCHEME_SETTINGS) * paper_budget.seeds
print(
    f"{len(paper_runs)} of the {expected} expected runs ({len(SETTINGS_HERE)} settings x "
    f"{len(SCHEME_SETTINGS)} schemes x {paper_budget.seeds} seeds, "
    f"{paper_budget.train_env_steps(6):,} env steps each) are present in {paper_root.name}/"
)
if paper_runs:
    present = pd.DataFrame([r["spec"] for r in paper_runs])
    display(present.groupby(["setting", "scheme"]).size().rename("runs present").to_frame())
else:
    print("none yet: run the command above to produce them; the figures below are skipped")

# %% [markdown]
# **Which learner trained them.** Each run folder keeps the `config.json` the run was trained
# with. Set beside the settings each scheme has today, the configs say which learner produced
# the committed results:

# %%
if paper_runs:
    trained_with = pd.DataFrame(
        [
            {
                "scheme": r["spec"]["scheme"],
                **{
                    f"trained with {k}": getattr(
                        read_config(paper_root / r["run_id"] / "config.json"), k
                    )
                    for k in CORRECTIONS
                },
                **{f"today's {k}": SCHEME_SETTINGS[r["spec"]["scheme"]][k] for k in CORRECTIONS},
            }
            for r in paper_runs
        ]
    )
    display(trained_with.value_counts(sort=False).rename("runs").to_frame())
    current = sum(
        all(row[f"trained with {k}"] == row[f"today's {k}"] for k in CORRECTIONS)
        for row in trained_with.to_dict("records")
    )
    display(
        Markdown(
            f"{current} of {len(trained_with)} committed runs were trained with their scheme's "
            f"settings of today: the episode runs with the paper's reading (time-outs terminal, "
            f"the learning rate decayed over the run), the rolling runs with the corrected learner "
            f"that Section 5 trains live (time-outs bootstrapped, a constant learning rate)."
        )
    )

# %%
if paper_runs:
    paper_curves = curves_frame(paper_root, paper_runs)
    paper_binned = binned_curves(paper_curves, bins=40, by=("setting", "scheme"))
    fig = plots.plot_learning_curves(paper_binned)
    live_end, extra = budget.train_env_steps(6), ((), ())
    if live_end < paper_budget.train_env_steps(6):  # where this run's budget stops
        end_style = {"color": "0.1", "ls": "-.", "lw": 1.2}
        for ax in fig.axes:
            ax.axvspan(0.9 * live_end, live_end, color="0.85", zorder=0)
            ax.axvline(live_end, zorder=1, **end_style)
        extra = (
            [Line2D([], [], **end_style), Patch(color="0.85")],
            [f"end of the {budget.name} runs", "their last tenth (Section 7)"],
        )
    draw_levels(fig, refs, extra)
else:
    print("no committed paper-budget runs: Figure 5 is skipped")

# %% [markdown]
# **Figure 5.** As Figure 3, for the committed paper-budget runs (when present): training
# success rate against environment steps, mean over the seeds present with a 95% bootstrap
# band over seeds, per setting and update scheme; the random policy dotted, the oracle dashed.
# At a budget shorter than the paper's, the dash-dotted vertical line marks where this run's
# training (Figure 3) ends, and the grey stretch before it is the last tenth of it, over which
# Section 7 compares the two budgets. The episode curves are the paper's reading of time-outs
# and of the schedule, the rolling curves the corrected learner.

# %%
if paper_runs:
    paper_evals = evaluations_frame(paper_runs)
    display(seed_table(paper_evals))
    paper_means = mean_table(paper_evals)
    display(paper_means)
    fig = plots.plot_seed_results(
        paper_evals, col="mode", xlabel="setting (6x6 grid)", ylabel="evaluation success rate"
    )
    mark_levels(fig)
else:
    paper_evals = paper_means = None
    print("no committed paper-budget runs: the tables and Figure 6 are skipped")

# %% [markdown]
# **Figure 6.** As Figure 4, for the committed paper-budget runs (when present): one dot per
# seed and the mean with its 95% bootstrap interval, sampled (left) and greedy (right); the
# random policy dotted, the oracle dashed, the paper's LDC with messages in short black lines.
#
# How long did the runs take? `result.json` records each run's training wall-clock time
# (`train_wall_s`, evaluation excluded). The committed runs were produced two at a time on a
# shared machine, so read the times as rough.

# %%
if paper_runs:
    wall = pd.DataFrame(
        [
            {
                "setting": r["spec"]["setting"],
                "scheme": r["spec"]["scheme"],
                "seed": r["spec"]["seed"],
                "train wall-clock (min)": r["train_wall_s"] / 60,
                "env steps": r["env_steps"],
                "env steps/s": r["env_steps"] / r["train_wall_s"],
            }
            for r in paper_runs
        ]
    )
    display(wall.set_index(["setting", "scheme", "seed"]))
    print(
        f"{len(wall)} runs, {wall['train wall-clock (min)'].sum() / 60:.1f} h of training in "
        f"all; mean per run: "
        + ", ".join(
            f"{s} {m:.1f} min"
            for s, m in wall.groupby("scheme")["train wall-clock (min)"].mean().items()
        )
    )
else:
    print("no committed paper-budget runs: no wall-clock times to report")

# %% [markdown]
# ## 7. The two schemes side by side
#
# The two update schemes see the same number of environment steps, the same network, the same
# loss and the same evaluation. What differs is how the steps become updates. The lines below
# put the two schemes side by side, for this run's budget and, where present, for the
# committed paper-budget runs (whose rolling runs are the corrected learner, Section 6).

# %%
updates = live_curves.groupby(["scheme", "run_id"])["update"].max().groupby("scheme").mean()
wall_live = (
    pd.Series(
        [r["train_wall_s"] for r in live_results], index=[r["spec"]["scheme"] for r in live_results]
    )
    .groupby(level=0)
    .mean()
)
print(
    f"at this run's budget ({budget.name}, {budget.train_env_steps(6):,} env steps per run): "
    + "; ".join(f"{s} {updates[s]:.0f} updates in {wall_live[s]:.0f} s" for s in SCHEME_SETTINGS)
)


def compare(means: pd.DataFrame, label: str) -> None:
    """Print, per setting and evaluation mode, the rolling minus episode success gap."""
    for setting, mode in itertools.product(
        pd.unique(means.index.get_level_values(0)), ("sampled", "greedy")
    ):
        try:
            e = means.loc[(setting, "episode", mode)]
            r = means.loc[(setting, "rolling", mode)]
        except KeyError:
            print(f"{label}, {setting}, {mode}: only one scheme present")
            continue
        gap = r["success rate"] - e["success rate"]
        separated = r["95% CI low"] > e["95% CI high"] or e["95% CI low"] > r["95% CI high"]
        lead = "level" if abs(gap) < 5e-4 else f"{'rolling' if gap > 0 else 'episode'} ahead"
        by = "" if lead == "level" else f" by {abs(gap):.1%}"
        overlap = "do not overlap" if separated else "overlap"
        intervals = (
            "one seed, no interval"
            if min(e["seeds"], r["seeds"]) < 2
            else f"the CIs over seeds {overlap}"
        )
        print(
            f"{label}, {setting}, {mode}: episode {e['success rate']:.1%}, rolling "
            f"{r['success rate']:.1%} ({lead}{by}; {intervals})"
        )


compare(live_means, f"{budget.name} budget")
if paper_means is not None:
    compare(paper_means, "paper budget")

# %% [markdown]
# Is a longer run simply the short run continued? Under the paper's schedule it is not: the
# learning rate decays over the whole budget, so at the same number of steps a paper-budget
# run still learns at a higher rate than a shorter run near its end. That holds for the
# episode scheme; the rolling scheme keeps its rate constant, so there the schedule does not
# depend on the budget. The next lines print the rates and compare the training success of the two
# budgets over the same stretch of experience, the last tenth of this run's budget.

# %%
lo, hi = 0.9 * budget.train_env_steps(6), budget.train_env_steps(6)


def window_success(curves: pd.DataFrame) -> pd.Series:
    """Mean training success over the updates in (lo, hi], per run, then over runs."""
    w = curves[(curves["env_steps"] > lo) & (curves["env_steps"] <= hi)]
    per_run = w.groupby(["setting", "scheme", "run_id"])["success_rate"].mean()
    return per_run.groupby(["setting", "scheme"]).mean()


def lr_text(lr: float) -> str:
    """A learning rate written out to two significant digits (0.00067, not 6.7e-04)."""
    return np.format_float_positional(lr, precision=2, unique=False, fractional=False, trim="-")


for scheme, cfg_now in chapter_cfgs.items():
    cfg_paper = dataclasses.replace(cfg_now, total_env_steps=paper_budget.train_env_steps(6))
    print(
        f"learning rate at {hi:,.0f} steps ({scheme} scheme, {cfg_now.lr_schedule}): "
        f"{lr_text(learning_rate(cfg_now, hi))} in a {budget.name} run, "
        f"{lr_text(learning_rate(cfg_paper, hi))} in a paper-budget run"
    )
window = {f"{budget.name} runs": window_success(live_curves)}
if paper_runs:
    window["paper-budget runs"] = window_success(paper_curves)
display(
    pd.DataFrame(window)
    .rename_axis(["setting", "scheme"])
    .rename(columns=lambda c: f"{c}: training success over steps {lo:,.0f}-{hi:,.0f}")
)


# %%
def greedy_vs_sampled(evals: pd.DataFrame) -> dict[str, int]:
    """In how many runs greedy success is below, equal to or above sampled success."""
    wide = evals.pivot_table(
        index=["setting", "scheme", "seed"], columns="mode", values="success_rate"
    )
    diff = wide["greedy"] - wide["sampled"]
    return {
        "runs": len(wide),
        "below": int((diff < 0).sum()),
        "equal": int((diff == 0).sum()),
        "above": int((diff > 0).sum()),
    }


def read_out(evals: pd.DataFrame, label: str) -> None:
    """Print how often greedy beats sampled, and full beats partial observation, per run."""
    n = greedy_vs_sampled(evals)
    print(
        f"{label}: greedy success below sampled in {n['below']} of {n['runs']} runs, "
        f"equal in {n['equal']}, above in {n['above']}"
    )
    means = evals.groupby(["scheme", "mode", "setting"])["success_rate"].mean().unstack()
    if set(SETTINGS_HERE) <= set(means.columns):
        diff = (means[SETTINGS_HERE[0]] - means[SETTINGS_HERE[1]]).dropna()
        print(
            f"{label}: full view ahead of vision 3 in {int((diff > 0).sum())} of {len(diff)} "
            f"(scheme, mode) pairs, by "
            + ", ".join(f"{d:+.1%} ({sc}, {m})" for (sc, m), d in diff.items())
        )
    for mode in ("sampled", "greedy"):
        rates = evals[evals["mode"] == mode]["success_rate"]
        print(
            f"{label}, {mode} actions: {int((rates > pooled_random).sum())} of {len(rates)} "
            f"trained agents beat the random policy ({pooled_random:.1%})"
        )


read_out(live_evals, f"{budget.name} budget")
if paper_runs:
    read_out(paper_evals, "paper budget")
    for setting, table in (("6x6 FO", t3), ("6x6 PO vision 3", t4)):
        for scheme in SCHEME_SETTINGS:
            if (setting, scheme, "sampled") in paper_means.index:
                print(
                    f"paper budget, {setting}, {scheme}: our baseline without messages "
                    f"{paper_means.loc[(setting, scheme, 'sampled'), 'success rate']:.1%} "
                    f"sampled, {paper_means.loc[(setting, scheme, 'greedy'), 'success rate']:.1%}"
                    f" greedy; the paper's LDC {table[('success_rate', 'messages')]:.1%}"
                )

# %% [markdown]
# The first cell of the chapter prints the budget its outputs were computed at; a `smoke` run
# is too short to show anything, and the paper-budget lines depend on which committed runs
# exist. What the lines measure, and why it matters:
#
# **At equal experience, the rolling scheme makes more and cheaper updates.** For the same
# number of environment steps it makes more updates (each covers a fixed window of steps,
# while a batch of mostly failed episodes covers several thousand), each update uses
# bootstrapped, lower-variance targets, and each step costs less wall-clock time, because no
# environment idles while it waits for the longest episode of its batch. The first lines give
# each scheme's updates and seconds at this budget and, per setting and evaluation mode, which
# scheme is ahead and whether the intervals over seeds separate. That is not a verdict on the
# paper's method: it says how fast each regime learns per step.
#
# **A longer budget is not the same run continued.** The paper never says how long its agents
# trained. Our paper budget is three times the `quick` one, and under the paper's schedule,
# which stretches with the budget, a paper-budget run learns at a higher rate at every step
# than a shorter run does: the printed learning rates say by how much for the episode scheme
# (the rolling scheme's rate is constant), and the table compares the two budgets' training success
# over the same stretch of experience. A reproduction that fixed a budget without saying so
# would be measuring its budget.
#
# **Greedy is not the same as best.** One might expect the most probable action to be the
# best one. The greedy policy is deterministic, and a deterministic policy that reads only four
# frames of coordinates can walk into a loop or stand still for the rest of the episode; a
# sampled one eventually wanders out. So greedy successes are fast (look at the average steps
# to success) but can be rarer, and greedy evaluation can even put a trained agent below the
# random policy, one possible answer to the question left open in Chapter 1, why the paper's
# trained baseline could score below chance. The paper does not say how it evaluates, so the
# book reports both.
#
# **Vision 3 can cost something, even on $6 \times 6$.** The window covers two thirds of the
# board on average but less than half from a corner (Section 5), and an agent that cannot see
# a goal has to find it first.
#
# **The paper's 6x6 numbers.** The paper reports no baseline on $6 \times 6$, only LDC (89.4%
# fully observable, 31.89% with vision 3, Tables 3 and 4). A baseline that cannot communicate and
# matches LDC would mean that LDC's success rate alone says nothing about the value of its
# messages; what matters is the gap between LDC and this baseline under the same trainer and
# budget, and that is what Chapter 3 measures.
#
# **What it means for the later tables.** Because the update scheme alone can move the
# baseline this much, every later table of the book (the paper's Tables 1 to 6) is reported
# under both schemes. The paper's `episode` scheme is faithful to its text, including its
# reading of time-outs and of the schedule. The `rolling` scheme, the corrected learner of
# Section 4, shows the effect of communication when the learner itself is not the bottleneck.
# The committed paper-budget results of the later chapters are trained under both schemes as
# they are today, so their rolling runs are the corrected learner. A claim that holds under only one learner is a claim about the trainer as
# much as about communication.
#
# ### The decisions this chapter fixes
#
# * A2C, as the paper describes it, is an actor and a critic per agent on a shared two-layer
#   trunk, trained on the loss $-A \log \pi + c_v (G - V)^2 - c_H H$, with Monte-Carlo returns,
#   Adam and a linear learning-rate decay over the run; `plancomm.a2c` implements it in one
#   file.
# * The paper's text and Table 7 disagree on the final learning rate; we follow the text.
#   Progress is counted in environment steps, not episodes.
# * We run two update schemes: the paper's (whole episodes, with a batch of episodes per update
#   and a higher learning rate, both named deviations) and modern rolling A2C with GAE. The
#   entropy bonus, the gradient clip and raw advantages are our choices; the paper states none.
# * A time-out is not the end of the task, and a critic that cannot see the step count cannot
#   explain returns that stop at it; the paper's schedule ties the learning rate to the
#   budget. The rolling scheme is the corrected learner (`bootstrap_truncation=True`, a
#   time-out bootstrapped from $V(s_T)$; `lr_schedule="constant"`); the episode scheme keeps
#   the paper's reading.
#
# ## What we found

# %%
if gains is not None and paper_means is not None:
    tl_sampled = tl_table["success rate"].xs("sampled", level="mode")
    live_s = live_means["success rate"].xs("sampled", level="mode")
    paper_s = paper_means["success rate"].xs("sampled", level="mode")
    fo, po = SETTINGS_HERE
    n_live, n_paper = greedy_vs_sampled(live_evals), greedy_vs_sampled(paper_evals)
    display(
        Markdown(
            f"On the $10 \\times 10$ grid with vision 2, the paper's reading of time-outs and of "
            f"the schedule leaves the no-communication agent at {tl_sampled[paper_name]:.1%} "
            f"sampled success after {max(steps_run):,} steps, beside the random policy's "
            f"{tl_random:.1%}; bootstrapping time-outs alone gives {tl_sampled[boot_name]:.1%}, a "
            f"constant learning rate alone {tl_sampled[const_name]:.1%}, and both together "
            f"{tl_sampled[both_name]:.1%}, with seeds from {seed_range(both_name, 'sampled')}. "
            f"On $6 \\times 6$ at this run's budget "
            f"({budget.name}: {budget.train_env_steps(6):,} steps, {budget.seeds} seed(s)), the "
            f"corrected rolling scheme reaches {live_s[(fo, 'rolling')]:.1%} sampled success on the "
            f"fully observable grid and {live_s[(po, 'rolling')]:.1%} with vision 3, the paper's "
            f"episode scheme {live_s[(fo, 'episode')]:.1%} and {live_s[(po, 'episode')]:.1%}, "
            f"beside {random_rate[fo]:.1%} and {random_rate[po]:.1%} for the random policy. At the "
            f"paper budget (the committed runs, {paper_budget.train_env_steps(6):,} steps) the "
            f"episode scheme reaches "
            f"{paper_s[(fo, 'episode')]:.1%} and {paper_s[(po, 'episode')]:.1%}, the rolling "
            f"scheme {paper_s[(fo, 'rolling')]:.1%} and {paper_s[(po, 'rolling')]:.1%}: without "
            f"any messages our baseline is ahead of the paper's LDC "
            f"({t3[('success_rate', 'messages')]:.1%} and {t4[('success_rate', 'messages')]:.1%}). "
            f"Greedy actions beat sampled ones in {n_live['above']} of {n_live['runs']} runs at "
            f"this budget and {n_paper['above']} of {n_paper['runs']} at the paper budget, and fall "
            f"below them in {n_live['below']} and {n_paper['below']}."
        )
    )
else:
    print("the committed time-limit or baseline runs are not all present: no findings")

# %% [markdown]
# Next, Chapter 3 gives the agents a one-bit channel and asks what, if anything, they say.
#
# ## Exercises
#
# **Exercise 1 (by hand, then in code).** An episode succeeds on its fifth step without any
# collision. Write down its five rewards, its undiscounted return and its discounted return
# $G_0$ with $\gamma = 0.99$. Then do the same for an episode that fails (truncated after 200
# steps without a collision). What range of values must the critic learn to predict? Check with
# `discounted_returns`.
#
# <details><summary>Solution</summary>
#
# The rewards are $-0.01$ four times and then $0.99$ (the success bonus plus that step's
# penalty). The undiscounted return is $0.99 - 4 \times 0.01 = 0.95$. Discounted,
# $G_0 = -0.01\,(1 + \gamma + \gamma^2 + \gamma^3) + 0.99\,\gamma^4 \approx 0.9116$. A failed
# episode pays $-0.01$ at each of 200 steps: undiscounted $-2$, discounted
# $-0.01\,(1 - \gamma^{200}) / (1 - \gamma) \approx -0.866$. So returns lie roughly between
# $-0.87$ (plus collision penalties) and $0.99$, and a critic that predicts "about $-0.87$"
# everywhere is nearly right for a policy that almost always fails, which is one reason
# learning from a sparse success signal is slow. (This counts the time-out as the end of the
# episode, the episode scheme's reading: the later steps of the same failure have returns
# closer to zero, down to $-0.01$ at the last, the trouble Section 4 describes. Bootstrapped,
# as the rolling scheme does it, every step of an endless failure has the target
# $-0.01 / (1 - \gamma) = -1$.)
#
# ```python
# r5 = torch.tensor([-0.01] * 4 + [0.99]).view(5, 1)
# print(discounted_returns(r5, torch.ones(5, 1), 0.99)[0].item(), r5.sum().item())
# r200 = torch.full((200, 1), -0.01)
# print(discounted_returns(r200, torch.ones(200, 1), 0.99)[0].item(), r200.sum().item())
# print(-0.01 * (1 - 0.99**200) / (1 - 0.99))
# ```
#
# </details>
#
# **Exercise 2 (a measurement).** Set `entropy_coef=0` and train the rolling baseline for the
# `smoke` budget's number of steps, next to the default $c_H$. Before you run the cell below,
# predict how the policy's entropy (logged per update; the maximum is $\ln 5$) and the success
# rate will differ. Then compute the gradient of the entropy bonus at the uniform policy.

# %%
smoke_steps = BUDGETS["smoke"].train_env_steps(6)
ent_rates = {}
for coef in (0.0, chapter_cfgs["rolling"].entropy_coef):
    cfg_ent = dataclasses.replace(
        chapter_cfgs["rolling"], entropy_coef=coef, total_env_steps=smoke_steps
    )
    ent_run = train(cfg_ent, progress=False)
    ent_eval = evaluate(ent_run.agent, cfg_ent, cfg_ent.eval_episodes)
    ent_rates[coef] = (ent_eval["success_rate"], ent_eval["episodes"])
    print(
        f"entropy_coef={coef}: entropy {ent_run.metrics[0]['entropy']:.4f} at the first update, "
        f"{ent_run.metrics[-1]['entropy']:.4f} at the last (ln 5 = {math.log(5):.4f}); "
        f"sampled success {ent_eval['success_rate']:.1%} over {ent_eval['episodes']} episodes"
    )
(p0, n0), (p1, n1) = ent_rates.values()
print(
    f"difference in success {p1 - p0:+.1%}; the standard error of that difference "
    f"{math.sqrt(p0 * (1 - p0) / n0 + p1 * (1 - p1) / n1):.1%}"
)

# %% [markdown]
# <details><summary>Solution</summary>
#
# At this scale the two runs are practically indistinguishable: the entropy stays within a
# hair of $\ln 5$ with or without the bonus, and the success rates differ by no more than
# evaluation noise. The reason is in the gradient. The entropy $H(p) = -\sum_a p_a \log p_a$ is
# maximal at the uniform distribution, so its gradient with respect to the logits is exactly
# zero there: $\partial H / \partial z_a = -p_a(\log p_a + H)$, and with $p_a = 1/5$,
# $\log p_a = -\ln 5 = -H$. Near the uniform policy the bonus pulls back only in proportion to
# how far the policy has moved. It starts to matter once the policy concentrates (long
# training, or states where one action is clearly best) and prevents it from becoming
# deterministic too early; with $c_H = 0$ the longer runs of Section 5 would be the place to
# look for earlier collapse.
#
# ```python
# z = torch.zeros(5, requires_grad=True)
# p = torch.softmax(z, -1)
# (-(p * p.log()).sum()).backward()
# print(z.grad)  # all zeros
# ```
#
# </details>
#
# **Exercise 3 (a derivation).** Show that GAE with $\lambda = 1$ gives the Monte-Carlo
# advantage $G_t - V(h_t)$ whenever the episode ends in success inside the window, whatever
# the critic says. What does it give when the window ends before the episode does?
#
# <details><summary>Solution</summary>
#
# With $\lambda = 1$ the sum telescopes. Writing $V_t = V(h_t)$ and letting the episode end at
# step $T - 1$ (so $d_{T-1} = 1$ and nothing is bootstrapped beyond it),
#
# $$\sum_{k=0}^{T-1-t} \gamma^k \delta_{t+k}
# = \sum_{k} \gamma^k r_{t+k} + \sum_{k=0}^{T-2-t} \gamma^{k+1} V_{t+k+1} - \sum_{k=0}^{T-1-t}
# \gamma^k V_{t+k} = G_t - V_t:$$
#
# every $V_{t+j}$ with $j \geq 1$ appears once with $+\gamma^j$ and once with $-\gamma^j$, and
# only $-V_t$ survives. That is the last two columns of the table in Section 3. If the window
# ends at step $t + n$ before the episode does, the same telescoping leaves
# $\sum_{k<n} \gamma^k r_{t+k} + \gamma^n V_{t+n} - V_t$: the $n$-step bootstrapped
# advantage, with the critic standing in for the rewards the window did not see. A time-out
# inside the window, with `bootstrap_truncation` on, is this second case: the sum ends with
# $\gamma^n V(s_T)$, the value of the state the time-out cut off, in place of $\gamma^n V_{t+n}$.
#
# ```python
# no_done = torch.zeros(3, 1, dtype=torch.bool)
# a = gae(rewards, values, no_done, last_value, gamma, 1.0)[:, 0, 0]
# target = [sum(gamma**k * r[t + k] for k in range(3 - t)) + gamma ** (3 - t) * 0.5 - v[t]
#           for t in range(3)]
# print(a.numpy(), np.array(target))
# ```
#
# </details>
