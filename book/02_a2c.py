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
# shares, advantage actor-critic (A2C), and trains the simplest team with it: two agents that
# see only their own observations and never talk. The paper gives the trainer one paragraph
# (Section 3.3) and a table of hyperparameters (Table 7). Reproducing it means reading each
# sentence closely, naming where the paper is silent or contradicts itself, and deciding. Two
# readings turn out to matter more than any hyperparameter: how a time-out enters the returns,
# and how the learning rate decays.

# %% [markdown]
# **Objectives.** After this chapter you can
#
# * write down the A2C loss (returns or GAE, advantage, policy, value and entropy terms) and
#   find each term in `plancomm.a2c`;
# * compute Monte-Carlo returns and GAE advantages by hand and check them against the code;
# * tell the paper's update scheme ("at the end of each episode") from rolling A2C, and say
#   what each costs;
# * explain why a time-out is not a terminal state and why a learning-rate schedule tied to
#   the budget matters, and read both off a $2 \times 2$ study;
# * train and evaluate the no-communication baseline against the random policy and the oracle.

# %% tags=["hide-input"]
import dataclasses
import inspect
import math
import textwrap

import numpy as np
import pandas as pd
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import PercentFormatter
from tqdm import tqdm

from plancomm import book, paper, plots, source
from plancomm import course_a2c as course
from plancomm.a2c import (
    a2c_loss,
    a2c_terms,
    collect_rollout,
    discounted_returns,
    gae,
    learning_rate,
    linear_lr,
    train,
    update,
)
from plancomm.agents.common import AgentLinear, Trunk
from plancomm.agents.nocomm import NoCommAgent
from plancomm.budgets import BUDGETS, get_budget
from plancomm.config import SCHEME_SETTINGS, Config, make_agent
from plancomm.env import GridConfig
from plancomm.evaluation import evaluate
from plancomm.experiments import SETTINGS, TABLE5_SETTINGS, TIMELIMIT_CELLS, RunSpec
from plancomm.judgement import took_off
from plancomm.records import of_training
from plancomm.results import binned_curves, curves_frame, evaluations_frame, paper_results_dir
from plancomm.rollout import Runner, play_episodes
from plancomm.runio import read_config
from plancomm.scripted import OraclePolicy, RandomPolicy

torch.set_num_threads(1)
plots.set_style()
pct = course.pct
budget, paper_budget = get_budget(), BUDGETS["paper"]
paper_root = paper_results_dir()
print(
    f"budget: {budget.name}: {budget.seeds} seed(s) per experiment, "
    f"{budget.train_env_steps(6):,} environment steps per run on 6x6, "
    f"{budget.agent_eval_episodes} evaluation episodes per trained agent"
)

# %% tags=["remove-input"]
display(Markdown(book.chapter_times("02_a2c")))

# %% [markdown]
# ## 1. Advantage actor-critic
#
# Section 3.1 of the paper states the objective:
#
# > Each agent $i$ learns a policy $\pi_i(a_i | h_i)$ mapping its history $h_i$ to an action
# > $a_i$ to maximize the expected discounted team reward
# > $E[\sum_{t=0}^{T} \gamma^t R(s_t, \mathbf{a}_t)]$.
#
# The reward is the *team's*, so the task is fully cooperative; the history $h_t$ is "a stack
# of the last four observations" (Section 3.2); an episode ends on success or at the time limit
# $T_{max}$. Section 3.3 names the learner:
#
# > We use an on-policy Advantage Actor-Critic (A2c) algorithm with a learned baseline ... The
# > actor and critic are separate neural networks with shared initial layers. Updates are
# > performed at the end of each episode.
#
# The *actor* $\pi_{act}(a \mid h)$ is pushed towards actions that turned out better than the
# *critic* $V(h)$, an estimate of the return to come, expected; the critic is regressed on what
# actually happened.
#
# > **Key equations.** The return of step $t$ of an episode of length $T_{ep}$ (episode
# > scheme), or GAE over a window of $T_{roll}$ steps (rolling scheme), and the advantage:
# >
# > $$G_t = r_t + \gamma\, G_{t+1},\ G_{T_{ep}} = 0, \qquad \hat{A}_t = G_t - V(h_t);$$
# >
# > $$\delta_t = r_t + \gamma (1 - d_t) V(h_{t+1}) - V(h_t), \qquad
# > \hat{A}_t = \sum_{k \geq 0} (\gamma\lambda)^k \delta_{t+k}, \qquad G_t = \hat{A}_t + V(h_t).$$
# >
# > The loss of one update, averaged over every (step, agent) of the batch, with $\hat{A}_t$
# > held constant in the policy term:
# >
# > $$L = \underbrace{-\hat{A}_t \log \pi_{act}(a_t \mid h_t)}_{\text{policy}}
# > + c_v \underbrace{\big(G_t - V(h_t)\big)^2}_{\text{value}}
# > - c_H \underbrace{\mathcal{H}[\pi_{act}(\cdot \mid h_t)]}_{\text{entropy bonus}}.$$
# >
# > The learning rate at episode $e$ (the paper's), with progress counted in environment steps:
# > $\text{lr}_e = \max\big(\text{lr}_0 (1 - e / E_{total}),\ \text{lr}_f\big)$.
# >
# > **Pseudocode.**
# >
# > ```text
# > until the budget of environment steps is spent:
# >     lr  <- lr_e for the steps spent so far (or a constant lr_0)
# >     play B episodes to their end (episode scheme), or T_roll steps in B environments (rolling)
# >     G_t <- discounted returns (episode) or GAE + V(h_t) (rolling);
# >            a time-out adds gamma V(h_Tmax) where it is bootstrapped
# >     A_t <- G_t - V(h_t)
# >     L   <- mean of [ -A_t log pi(a_t | h_t) + c_v (G_t - V(h_t))^2 - c_H H[pi(. | h_t)] ]
# >     one Adam step on L at rate lr, the gradient's norm clipped
# > ```
# >
# > **Quick facts.** On-policy; five discrete actions; an actor and a critic per agent on a
# > shared trunk, no weights shared between agents. From Table 7: Adam, $\gamma$, $c_v$,
# > $\text{lr}_0$, $N_{hidden}$ layers of $D_{hidden}$ units, $F$ frames. Ours (not in the
# > paper): $c_H$, the gradient clip, $B$, $T_{roll}$, $\lambda$. Agents that talk add
# > $-\beta \hat{A}_t \sum_c \log \pi_{msg}^{(c)}(m_t^{(c)} \mid h_t)$ (Chapter 3).
#
# ### The network
#
# We read "separate neural networks with shared initial layers" as one trunk of two hidden
# layers (Table 7: "Hidden Layers 2", "Hidden Dimension 64", ReLU) shared by an actor head (five
# action logits) and a critic head (one value). Each agent has its own copy of all of it:

# %%
print(inspect.getsource(NoCommAgent))
print(inspect.getsource(Trunk))
print(textwrap.dedent(inspect.getsource(AgentLinear.forward)))

# %% [markdown]
# `AgentLinear` stores one weight matrix per agent and applies agent $i$'s to agent $i$'s input,
# so both agents run in one batched product. Every parameter has a leading axis of length 2:

# %%
chapter_cfgs = {  # the fully observable 6x6 runs of Section 5, built as the reproduction does
    scheme: RunSpec("baseline", "nocomm", "6x6 FO", scheme, 0, budget.train_env_steps(6)).config(
        budget
    )
    for scheme in SCHEME_SETTINGS
}
cfg = chapter_cfgs["rolling"]
torch.manual_seed(0)
agent = make_agent(cfg)
display(
    pd.DataFrame(
        [(name, tuple(p.shape), p[0].numel()) for name, p in agent.named_parameters()],
        columns=["parameter", "shape", "numbers per agent"],
    ).set_index("parameter")
)

# %% [markdown]
# "Each agent has its own weights" can be tested: change agent 0's input and agent 1's output
# does not move; back-propagate from agent 0's logits and agent 1's weights get no gradient.

# %%
stack = torch.randn(3, 2, cfg.frames * cfg.env_config().obs_dim)
changed = stack.clone()
changed[:, 0] += 1.0
print(
    "agent 1's logits unchanged:",
    torch.equal(agent(stack).action_logits[:, 1], agent(changed).action_logits[:, 1]),
)
agent.zero_grad()
agent(stack).action_logits[:, 0].sum().backward()
print(
    "largest gradient on agent 1's weights:",
    max(float(p.grad[1].abs().max()) for p in agent.parameters() if p.grad is not None),
)

# %% [markdown]
# The critic is as decentralised as the actor: it reads only its own agent's stack ("separate
# neural networks" per agent suggests the paper's does too).
#
# ### The environment call and one update
#
# A `Runner` plays the team in $B$ environments of Chapter 1's batched core at once: it keeps
# each agent's frame stack, samples actions from the policy, steps the core and records a
# `Transition`. One joint step in every environment:

# %%
runner = Runner(agent, cfg, cfg.num_envs, seed=0, training=True)
runner.reset()
step = runner.step(autoreset=True)  # agents act, the core steps, finished episodes restart
print(
    f"B = {cfg.num_envs} environments: stacks {tuple(step.stack.shape)}, "
    f"actions {tuple(step.actions.shape)}, values {tuple(step.value.shape)}"
)
print("rewards of the first 8:", step.reward[:8].numpy(), "ended:", step.done[:8].numpy())

# %% [markdown]
# A rolling batch is $T_{roll}$ such steps with their GAE targets (Section 3 shows the code).
# The loss of the batch and one update of the weights:

# %%
batch = collect_rollout(runner)
print("rewards", tuple(batch.steps.reward.shape), "targets G_t", tuple(batch.returns.shape))
loss, parts, used = a2c_loss(agent, batch, cfg)
print({k: round(v, 4) for k, v in parts.items()}, f"over {used:,} (step, agent) entries")
optimizer = torch.optim.Adam(agent.parameters(), lr=cfg.lr)
parts, _ = update(agent, optimizer, batch, cfg, learning_rate(cfg, 0))
print(
    "after one Adam step, the loss of the same batch:",
    round(a2c_loss(agent, batch, cfg)[1]["loss"], 4),
)

# %% [markdown]
# `a2c_terms` recomputes the forward pass on the stored inputs and scores the stored actions;
# `a2c_loss` weights the terms; `update` takes the step:

# %%
print(inspect.getsource(a2c_terms))
print(inspect.getsource(a2c_loss))
source.show("train-update")

# %% [markdown]
# `train` creates one Adam optimiser (Table 7) for the whole team. The agents' gradients do not
# mix: their parameters are disjoint slices and Adam adapts element by element; only the global
# gradient-norm clip couples them. The loop sets the rate, collects a batch and updates:

# %%
source.show("train-optimizer")
source.show("train-schedule")

# %% [markdown]
# ### The returns and the advantage
#
# At the end of an episode every step has a Monte-Carlo return, computed backwards over a
# batch of episodes of different lengths (`valid` marks each episode's steps):

# %%
source.show("returns")

# %% [markdown]
# Subtracting the baseline $V(h_t)$ leaves the expected policy gradient unchanged and can cut
# its variance a great deal: almost every return of a failed episode is negative, and without a
# baseline every action of it would be discouraged alike.
#
# ### Every setting of a run, and where it comes from
#
# One `Config` describes a run completely. Its docstrings are read from the source, so the
# table cannot drift from the code; `source` says where a value comes from (Table 7, the text,
# or us); the "this chapter" columns are the runs of Section 5; None means "the scheme's".

# %% tags=["remove-input"]
settings = course.settings_table({f"this chapter ({s})": c for s, c in chapter_cfgs.items()})
with pd.option_context("display.max_colwidth", 90, "display.max_rows", 100):
    display(settings)
print("\n".join(course.table7_departures({f"the {s} scheme": c for s, c in chapter_cfgs.items()})))
ours = settings.index[settings["source"] == course.OURS]
print("settings the paper does not state:", ", ".join(ours))

# %% [markdown]
# The printed lines are where our runs depart from Table 7, and what the paper leaves open.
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

# %%
print(inspect.getsource(linear_lr))

# %% [markdown]
# **A contradiction.** Table 7 lists an initial rate $\text{lr}_0 = 10^{-3}$ and a "Final LR"
# $\text{lr}_f = 10^{-4}$; the text clips at $10^{-5}$. Both cannot hold: a linear decay clipped
# at $10^{-4}$ reaches its floor well before the end of training, one clipped at $10^{-5}$ only
# at the very end (the lines under Figure 1 say where). We follow the text, `lr_final = 1e-5`,
# because it gives a formula and Table 7 only a number.
#
# **A named deviation: progress is counted in environment steps.** The paper's
# $e / E_{total}$ counts episodes, which presumes their number is fixed in advance. We fix the
# budget in environment steps instead (a good policy's episode lasts a few steps, a bad one's
# $T_{max}$, so a fixed number of episodes would give the better agents far less experience);
# `train` asks `learning_rate` for the rate after the steps spent so far:

# %%
print(inspect.getsource(learning_rate))

# %% tags=["hide-input"]
progress = np.linspace(0.0, 1.0, 401)
T7_LR0, T7_LRF = paper.HYPERPARAMETERS["lr_initial"], paper.HYPERPARAMETERS["lr_final"]
TEXT_FLOOR = Config().lr_final
schedules = {
    f"text: lr_0 = {T7_LR0:g}, clipped at {TEXT_FLOOR:g}": Config(lr=T7_LR0, lr_final=TEXT_FLOOR),
    f"Table 7: lr_0 = {T7_LR0:g}, final {T7_LRF:g}": Config(lr=T7_LR0, lr_final=T7_LRF),
    f"episode scheme: lr_0 = {SCHEME_SETTINGS['episode']['lr']:g}, clipped at {TEXT_FLOOR:g}": (
        Config(scheme="episode")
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
fig.set_size_inches(11.0, 3.6)
fig.axes[0].xaxis.set_major_formatter(PercentFormatter(1.0))
for name, c in schedules.items():
    floor = f"reaches its floor at {1 - c.lr_final / c.lr:.2%} of training"
    print(f"{name}: {'no decay' if c.lr_schedule == 'constant' else floor}")

# %% [markdown]
# **Figure 1.** The learning rate over training, on a log scale, under the paper's text
# (decay to the floor of $10^{-5}$), the reading of Table 7 as a floor of $10^{-4}$, our
# `episode` scheme, which starts higher (Section 3), and our `rolling` scheme, which keeps
# $\text{lr}_0$ (Section 4). On a log scale a linear decay is a slow bend followed by a plunge;
# the floor is where the curve goes flat.
#
# ## 3. Two ways to make an update
#
# **The paper's: at the end of each episode.** Play an episode to its end, compute every $G_t$,
# then update: our `episode` scheme. `collect_episodes` plays $B$ episodes in lockstep until
# every one has ended, and marks which steps belong to a live episode:

# %%
source.show("collect-episodes")

# %% [markdown]
# With $B = 1$ this is the paper's regime exactly; with $B > 1$ an update averages over every
# step of $B$ episodes (so a long, failed episode weighs more than a short, successful one).
#
# **The modern one: rolling A2C with GAE.** A2C as libraries run it today (the synchronous form
# of A3C, [Mnih et al. 2016](references.md)) does not wait for episodes to end. Every $T_{roll}$ steps it updates on what the $B$ environments did, and
# finished episodes restart at once. A step near the end of the window has its return completed
# by the critic (it *bootstraps*), with generalised advantage estimation (GAE,
# [Schulman et al. 2016](references.md), the Key equations' second line); $\lambda$ trades bias (small $\lambda$ leans on the critic) against
# variance. This is our `rolling` scheme:

# %%
source.show("gae")
source.show("collect-rollout")

# %% [markdown]
# ### Both, on an episode you can check by hand
#
# A successful three-step episode: two ordinary steps and the success step, with critic values
# of our choosing. The table puts the explicit sums next to what `discounted_returns` and `gae`
# compute.

# %%
gamma = 0.99
r = [-0.01, -0.01, 0.99]
v = [0.6, 0.7, 0.9]
T = len(r)
rewards, values = torch.tensor(r).view(T, 1), torch.tensor(v).view(T, 1, 1)  # (T, B=1, agents=1)
dones = torch.tensor([False, False, True]).view(T, 1)
last_value = torch.tensor([[0.5]])  # never used: the episode ends inside the window
G_code = discounted_returns(rewards, torch.ones(T, 1), gamma)[:, 0]
A_code = {lam: gae(rewards, values, dones, last_value, gamma, lam)[:, 0, 0] for lam in (0.95, 1.0)}
G_hand = [sum(gamma**k * r[t + k] for k in range(T - t)) for t in range(T)]
delta = [r[t] + (gamma * v[t + 1] if t + 1 < T else 0.0) - v[t] for t in range(T)]
A_hand = [sum((gamma * 0.95) ** k * delta[t + k] for k in range(T - t)) for t in range(T)]
hand = pd.DataFrame(
    {
        "r_t": r,
        "V(h_t)": v,
        "G_t by hand": G_hand,
        "G_t, discounted_returns": G_code.numpy(),
        "A_t GAE(0.95) by hand": A_hand,
        "A_t, gae(λ=0.95)": A_code[0.95].numpy(),
        "A_t, gae(λ=1)": A_code[1.0].numpy(),
        "G_t − V(h_t)": G_code.numpy() - np.array(v),
    }
).rename_axis("t")
display(hand.style.format("{:+.4f}"))
print("code = hand:", np.allclose(G_hand, G_code) and np.allclose(A_hand, A_code[0.95], atol=1e-6))

# %% [markdown]
# The last two columns agree: when an episode ends in success inside the window, GAE with
# $\lambda = 1$ *is* the Monte-Carlo advantage (Exercise 3). So the schemes differ in three ways
# only: $\lambda < 1$, windows that cut episodes (bootstrapped), and time-outs (Section 4).
#
# ### The settings of the two schemes
#
# Both schemes are used for every model of the book with the same settings, kept in one place,
# `config.SCHEME_SETTINGS` (a `Config` field left at None takes its scheme's value):

# %% tags=["remove-input"]
scheme_values = {s: dict(vals) for s, vals in SCHEME_SETTINGS.items()}
for name in ("rollout_steps", "gae_lambda"):  # Config defaults that only rolling reads
    scheme_values["rolling"][name] = getattr(Config(scheme="rolling"), name)
display(
    pd.DataFrame.from_dict(scheme_values, orient="index")
    .rename_axis("scheme")
    .astype(object)
    .fillna("")
)

# %% [markdown]
# **The episode scheme: the paper's, with two named deviations.** The paper updates after every
# episode at Table 7's $\text{lr}_0$; we play $B$ episodes per update and start higher, for
# wall-clock time: with one episode per update each step is a forward pass for one environment,
# and the batched core cannot help. Measured here, with short runs of both sizes:

# %%
speed = {}
for n_envs, steps in ((1, 2_000), (SCHEME_SETTINGS["episode"]["num_envs"], 10_000)):
    run = train(
        dataclasses.replace(chapter_cfgs["episode"], num_envs=n_envs, total_env_steps=steps),
        progress=False,
    )
    speed[n_envs] = run.metrics[-1]["env_steps"] / run.wall_s
paper_steps = paper_budget.train_env_steps(6)
for n_envs, rate in speed.items():
    print(
        f"{n_envs:>2} episode(s) per update: {rate:,.0f} env steps/s; one paper-budget run "
        f"({paper_steps:,} steps) would take about {paper_steps / rate / 60:,.0f} min"
    )

# %% [markdown]
# **The rolling scheme: ours**, with the usual settings of synchronous A2C: how A2C is run today,
# and the way to learn whether a result depends on the update scheme. It is also the corrected
# learner of Section 4. **For both, not in the paper:** the entropy bonus $c_H$, a global
# gradient-norm clip, and raw advantages (no per-batch standardisation).
#
# ## 4. Time limits and the learning-rate schedule
#
# Two sentences of the paper read like bookkeeping and decide more than any setting: an episode
# "terminates upon success or after 200 timesteps", and the rate decays as
# $\text{lr}_e = \text{lr}_0 (1 - e / E_{total})$.
#
# ### A time-out is not the end of the task
#
# An episode *terminates* when the agents occupy both goals: nothing follows. It is *truncated*
# at $T_{max}$: the experiment stops, but the task is not done. The paper does not say how a
# time-out enters the returns; its Monte-Carlo recursion suggests scoring it like a termination.
# But nothing in the critic's four frames says how many steps are left, and under terminal
# scoring the return depends on exactly that. [Pardo et al. 2018](references.md) give the remedy
# when a time limit only ends the experiment: *bootstrap* at a time-out,
# $G_{T_{max}-1} = r_{T_{max}-1} + \gamma V(h_{T_{max}})$. A failed episode, scored both ways (with
# the true value of failing for ever as $V(h_{T_{max}})$):

# %%
fail = torch.full((200, 1), -0.01)  # (T, B=1): -0.01 at each of T_max = 200 steps
in_episode = torch.ones(200, 1)
v_forever = -0.01 / (1 - gamma)  # the value of paying -0.01 a step for ever
cut_off = torch.zeros(200, 1)
cut_off[-1] = v_forever  # V(s_T), at the truncated episode's last step
G_terminal = discounted_returns(fail, in_episode, gamma)[:, 0]
G_boot = discounted_returns(fail, in_episode, gamma, bootstrap=cut_off)[:, 0]
at = [0, 50, 100, 150, 199]
display(
    pd.DataFrame(
        {"G_t, time-out as terminal": G_terminal[at], "G_t, bootstrapped": G_boot[at]},
        index=pd.Index(at, name="step t"),
    ).style.format("{:+.3f}")
)

# %% [markdown]
# Scored as terminal, the failure's target is strongly negative at its first step and almost
# zero at its last. A critic that cannot see the clock regresses on the mixture and is wrong at
# both ends, and an action near the deadline looks better than the same action early, for a
# reason the action did not cause. Bootstrapped, every step has the same target. The runner
# computes $V(h_{T_{max}})$ from the last state before the reset; `gae` and `discounted_returns`
# add $\gamma V(h_{T_{max}})$ where their `bootstrap` argument gives it:

# %%
source.show("truncation-values")

# %% [markdown]
# ### A schedule tied to the budget
#
# The paper's decay ends where training ends, so the budget is part of the schedule: a run
# stopped early is not the first part of a longer one. On a sparse task little is learned until
# successes carry a signal, and by then a linear decay has taken much of the step size away. A
# constant rate gives up "fine-tuning updates later" to learn at full speed when the signal
# arrives. Both corrections are `Config` fields; the rolling scheme is the corrected learner:

# %% tags=["remove-input"]
display(
    pd.DataFrame(
        {
            "the paper's reading": {"bootstrap_truncation": False, "lr_schedule": "linear"},
            **{
                f"{s} scheme": {k: getattr(Config(scheme=s), k) for k in course.CORRECTIONS}
                for s in SCHEME_SETTINGS
            },
        }
    ).T
)

# %% [markdown]
# ### What each correction does: a $2 \times 2$ study
#
# We train the no-communication agent on Table 5's $10 \times 10$ grid with vision 2 (where
# Chapter 6 meets the paper's baseline) under the rolling scheme, with each correction on and
# off: four cells (`experiments.TIMELIMIT_CELLS`), the paper budget's seeds and length. The runs
# are committed under `data/results/paper/timelimits`, written by
# `python -m plancomm reproduce --budget paper --only timelimits --out data/results/paper`. The
# random policy on the same grid is the floor.

# %%
TL_SETTING = TABLE5_SETTINGS[0]
tl_runs = course.committed_runs(paper_root, "timelimits", len(TIMELIMIT_CELLS) * paper_budget.seeds)
tl_evals = evaluations_frame(tl_runs)
tl_evals["cell"] = tl_evals["run_id"].map({r.run_id: course.timelimit_cell(r) for r in tl_runs})
tl_table = course.seed_summary(tl_evals, ["cell", "mode"]).reindex(
    list(course.TIMELIMIT_NAMES.values()), level="cell"
)
tl_random = play_episodes(
    RandomPolicy(0), GridConfig(**SETTINGS[TL_SETTING]), budget.eval_episodes, seed=400
).success_rate
display(tl_table)
print(f"random policy on {TL_SETTING}: {pct(tl_random)} over {budget.eval_episodes} episodes")

# %% [markdown]
# How far does each correction go alone? The gain of each over the paper's reading, alone and
# added to the other, in points and as a share of the gain of both; the interaction is what the
# two together add beyond the sum of their separate gains.

# %% tags=["remove-input"]
tl_success = tl_table["success rate"].unstack("mode")[["sampled", "greedy"]]
gains = course.correction_gains(tl_success)
display(
    gains.style.format(course.points, subset="gain (points)").format(
        "{:.0%}", subset="share of both"
    )
)

# %% tags=["hide-input"]
tl_curves = curves_frame(paper_root, tl_runs)
tl_curves["cell"] = tl_curves["run_id"].map({r.run_id: course.timelimit_cell(r) for r in tl_runs})
tl_binned = binned_curves(tl_curves, bins=40, by=("cell",))
order = {name: k for k, name in enumerate(course.TIMELIMIT_NAMES.values())}
tl_binned = tl_binned.sort_values("cell", key=lambda c: c.map(order), kind="stable")
tl_binned["panel"] = f"no-comm, {TL_SETTING}, rolling scheme"
fig = plots.plot_learning_curves(
    tl_binned,
    col="panel",
    hue="cell",
    panel_inches=7.0,
    xlabel="environment steps",
    ylabel="training success (sampled actions)",
)
plots.draw_levels(fig.axes[0], {"random policy": tl_random})

# %% [markdown]
# **Figure 2.** Training success (sampled actions) against environment steps of the
# no-communication agent on the $10 \times 10$ grid with vision 2, rolling scheme, in the four
# cells of the study: the mean over each cell's seeds with a bootstrap band over them. The
# dotted line is the random policy on the same grid.
#
# When does training take off? Per cell, how many seeds' training success passed 50%, the median
# step where it first did, and the learning rate the paper's schedule would have left there:

# %% tags=["remove-input"]
crossed = course.first_crossing(tl_binned, 0.5)
linear_run = Config(
    scheme="rolling", lr_schedule="linear", total_env_steps=int(tl_curves["env_steps"].max())
)
takeoff = []
for name in course.TIMELIMIT_NAMES.values():
    ids = sorted(tl_binned.loc[tl_binned["cell"] == name, "run_id"].unique())
    steps = crossed.reindex(ids).dropna()
    median = steps.median() if len(steps) else math.nan
    takeoff.append(
        {
            "cell": name,
            "seeds above 50%": f"{len(steps)} of {len(ids)}",
            "median step of crossing": median,
            "linear lr there / lr_0": learning_rate(linear_run, median) / linear_run.lr
            if len(steps)
            else math.nan,
        }
    )
display(
    pd.DataFrame(takeoff)
    .set_index("cell")
    .style.format(
        {"median step of crossing": "{:,.0f}", "linear lr there / lr_0": "{:.0%}"}, na_rep="never"
    )
)

# %% tags=["remove-input"]
t5_runs = [
    r
    for r in course.committed_runs(paper_root, "table5", 1)
    if (r.spec.model, r.spec.setting, r.spec.scheme) == ("nocomm", TL_SETTING, "rolling")
]
t5_learners = {
    tuple(
        getattr(read_config(paper_root / r.run_id / "config.json"), k) for k in course.CORRECTIONS
    )
    for r in t5_runs
}
t5_summary = course.seed_summary(evaluations_frame(t5_runs), ["mode"])
t5_steps = int(np.median([r.env_steps for r in t5_runs]))
row = {name: tl_table.loc[(name, "sampled")] for name in course.TIMELIMIT_NAMES.values()}
paper_name, boot_name, const_name, both_name = course.TIMELIMIT_NAMES.values()
inter = gains.loc["interaction", ("gain (points)", "sampled")]
display(
    Markdown(
        "\n".join(
            [
                f"* **Under the paper's reading the no-communication agent does not learn this grid** in "
                f"{max(r.spec.env_steps for r in tl_runs):,} steps: "
                f"{course.seed_range_text(row[paper_name])} sampled success, beside the random "
                f"policy's {pct(tl_random)}.",
                f"* **Either correction alone helps some seeds, not all:** bootstrapped time-outs reach "
                f"{course.seed_range_text(row[boot_name])}, a constant learning rate "
                f"{course.seed_range_text(row[const_name])}.",
                f"* **With both, every seed learns:** {course.seed_range_text(row[both_name])}, "
                f"{course.points(inter)} points beyond the sum of the two separate gains; greedy "
                f"{course.seed_range_text(tl_table.loc[(both_name, 'greedy')])}.",
                f"* **Trained longer**, for Table 5's {t5_steps:,} steps (Chapter 6), the same learner "
                f"(stored configs: {', '.join(map(str, sorted(t5_learners)))}) reaches "
                f"{pct(t5_summary.loc['sampled', 'success rate'])} sampled and "
                f"{pct(t5_summary.loc['greedy', 'success rate'])} greedy over {len(t5_runs)} runs.",
            ]
        )
    )
)

# %% [markdown]
# Figure 2 suggests why the corrections matter together: successes stay rare for a long stretch,
# so the critic spends it on failures, the returns terminal scoring makes unpredictable, while
# the linear schedule keeps shrinking the step. Each correction removes an obstacle the other
# leaves. The rolling scheme shows what a sound A2C does with the paper's agents, the episode
# scheme what the paper's own recipe does.
#
# ## 5. The baseline without communication, trained live
#
# On $6 \times 6$ the paper reports only LDC (Tables 3 and 4), but the baseline is the control
# every LDC number must be read against, so we train it in both settings: fully observable, and
# with `vision_range=3` (Table 4's).

# %% tags=["remove-input"]
cells = np.array([(i, j) for i in range(6) for j in range(6)])
seen = ((np.abs(cells[:, None] - cells[None]).max(-1) <= 3).sum(1) - 1) / (len(cells) - 1)
print(
    f"with vision_range=3 on 6x6 an agent sees on average {pct(seen.mean())} of the other cells "
    f"(from a corner {pct(seen.min())}, from the centre {pct(seen.max())})"
)

# %% [markdown]
# Each run is built as the reproduction builds it, `RunSpec(...).config(budget)`, and evaluated
# on fresh episodes twice: actions *sampled* from the policy, and *greedy* (the most probable).
# The paper does not say which it reports.

# %%
SETTINGS_HERE = ("6x6 FO", "6x6 PO vision 3")
specs = [
    RunSpec("baseline", "nocomm", setting, scheme, seed, budget.train_env_steps(6))
    for setting in SETTINGS_HERE
    for scheme in SCHEME_SETTINGS
    for seed in range(budget.seeds)
]
live_results, live_curves = [], []
for spec in tqdm(specs, desc="baseline runs", unit="run", mininterval=10):
    cfg = spec.config(budget)
    result = train(cfg, progress=False)  # one bar for the loop, none per run
    evaluations = {
        (mode, "none"): evaluate(result.agent, cfg, cfg.eval_episodes, greedy=mode == "greedy")
        for mode in ("sampled", "greedy")
    }
    live_results.append(of_training(spec, result, evaluations))  # as reproduce records it
    live_curves.append(pd.DataFrame(result.metrics).assign(**course.spec_columns(spec)))
live_curves = pd.concat(live_curves, ignore_index=True)
live_evals = evaluations_frame(live_results)

# %% [markdown]
# ### The floor and the ceiling
#
# Chapter 1's two yardsticks on the same settings: the uniformly random policy, and the oracle
# that reads the true state and walks both agents to the assignment that finishes soonest.

# %%
yardsticks = []
for i, setting in enumerate(SETTINGS_HERE):
    for name, policy in (("random policy", RandomPolicy(seed=300 + i)), ("oracle", OraclePolicy())):
        stats = play_episodes(
            policy, GridConfig(**SETTINGS[setting]), budget.eval_episodes, seed=300 + i
        )
        yardsticks.append((setting, name, stats.success_rate, stats.avg_steps))
yardsticks = pd.DataFrame(
    yardsticks, columns=["setting", "policy", "success rate", "avg steps to success"]
).set_index(["setting", "policy"])
display(yardsticks)
levels = {s: yardsticks.loc[s, "success rate"].to_dict() for s in SETTINGS_HERE}
paper_ldc = course.paper_ldc_success(SETTINGS_HERE)  # Tables 3 and 4: LDC, with messages

# %% [markdown]
# ### Learning curves
#
# `train` logs the success of the episodes each update finished. Each run's log is averaged in
# equal bins of environment steps (`results.binned_curves`), weighted by episodes finished: early
# in a rolling run only quick successes can end, and an unweighted mean would read too high.

# %% tags=["hide-input"]
live_binned = binned_curves(live_curves, bins=25, by=("setting", "scheme"))
fig = plots.plot_learning_curves(live_binned)
for k, ax in enumerate(fig.axes):
    plots.draw_levels(ax, levels[ax.get_title()], legend=k == len(fig.axes) - 1)

# %% [markdown]
# **Figure 3.** Training success of the no-communication baseline against environment steps,
# fully observable (left) and with `vision_range=3` (right), under the `episode` and the
# `rolling` scheme, at this run's budget: the mean over its seeds with a bootstrap band over them
# (with two seeds, about their range; none with one). Dotted: the random policy; dashed: the
# oracle.
#
# ### Final evaluation
#
# Each trained agent on fresh layouts: success and the average steps of the successful
# episodes, per seed, then the mean with the lowest and highest seed.

# %% tags=["remove-input"]
display(course.per_seed_table(live_evals))
live_summary = course.seed_summary(live_evals, ["setting", "scheme", "mode"])
display(live_summary)

# %% tags=["hide-input"]
fig = plots.plot_seed_results(
    live_evals, col="mode", xlabel="setting (6x6 grid)", ylabel="evaluation success rate"
)
course.mark_levels(
    fig,
    {k: np.mean([levels[s][k] for s in SETTINGS_HERE]) for k in levels[SETTINGS_HERE[0]]},
    paper_ldc,
)

# %% [markdown]
# **Figure 4.** Final evaluation at this run's budget: one dot per seed and the mean over seeds
# (diamonds; the bar is a bootstrap interval over seeds, with two seeds their range), sampled
# (left) and greedy (right). Dotted: the random policy (the same in both settings: it never
# reads its observations); dashed grey: the oracle; the short dashed black line over each
# setting is the paper's LDC *with* messages (Tables 3 and 4), for orientation.
#
# ## 6. The same experiment at the paper budget
#
# The `paper` budget trains the same four configurations longer and with more seeds, hours on a
# CPU; its runs are committed in `data/results/paper`, written by
# `python -m plancomm reproduce --budget paper --only baseline --out data/results/paper` with
# the same `RunSpec`, `train` and `evaluate`.

# %%
n_baseline = len(SETTINGS_HERE) * len(SCHEME_SETTINGS) * paper_budget.seeds
paper_runs = course.committed_runs(paper_root, "baseline", n_baseline)
paper_evals = evaluations_frame(paper_runs)
paper_curves = curves_frame(paper_root, paper_runs)
paper_summary = course.seed_summary(paper_evals, ["setting", "scheme", "mode"])

# %% tags=["remove-input"]
today = sum(
    all(
        getattr(read_config(paper_root / r.run_id / "config.json"), k)
        == SCHEME_SETTINGS[r.spec.scheme][k]
        for k in course.CORRECTIONS
    )
    for r in paper_runs
)
wall = pd.Series({r.run_id: r.train_wall_s / 60 for r in paper_runs})
display(
    Markdown(
        f"{len(paper_runs)} runs of {paper_steps:,} steps, {wall.sum() / 60:.1f} h of training in "
        f"all (two at a time on a shared machine: rough). {today} of {len(paper_runs)} were trained "
        f"with their scheme's settings of today: the episode runs with the paper's reading, the "
        f"rolling runs with the corrected learner."
    )
)

# %% tags=["hide-input"]
fig = plots.plot_learning_curves(binned_curves(paper_curves, bins=40, by=("setting", "scheme")))
for ax in fig.axes:
    ax.axvline(budget.train_env_steps(6), zorder=1, **plots.level_style("a training length"))
    plots.draw_levels(ax, levels[ax.get_title()], legend=False)
names = ["random policy", "oracle", f"end of the {budget.name} runs"]
plots.add_to_legend(
    fig.axes[-1], plots.level_handles(names, {names[2]: "a training length"}), names
)

# %% [markdown]
# **Figure 5.** As Figure 3, for the committed paper-budget runs: the mean over their seeds with
# a bootstrap band; the random policy dotted, the oracle dashed. The dash-dotted vertical line
# marks where this run's training (Figure 3) ends. The episode curves are the paper's reading of
# time-outs and of the schedule, the rolling curves the corrected learner.

# %% tags=["remove-input"]
display(paper_summary)

# %% tags=["hide-input"]
fig = plots.plot_seed_results(
    paper_evals, col="mode", xlabel="setting (6x6 grid)", ylabel="evaluation success rate"
)
course.mark_levels(
    fig,
    {k: np.mean([levels[s][k] for s in SETTINGS_HERE]) for k in levels[SETTINGS_HERE[0]]},
    paper_ldc,
)

# %% [markdown]
# **Figure 6.** As Figure 4, for the committed paper-budget runs: one dot per seed and the mean
# with a bootstrap interval over the seeds; sampled (left) and greedy (right).
#
# ## 7. The two schemes side by side
#
# The two schemes see the same environment steps, network, loss and evaluation; only how steps
# become updates differs. The rolling-minus-episode gap in points, per setting and mode, at both
# budgets, and whether the two ranges of seeds separate:

# %% tags=["remove-input"]
updates = live_curves.groupby(["scheme", "run_id"])["update"].max().groupby("scheme").mean()
live_wall = (
    live_evals.groupby(["scheme", "run_id"])["train_wall_s"].first().groupby("scheme").mean()
)
print(
    f"at this run's budget ({budget.name}, {budget.train_env_steps(6):,} steps per run): "
    + "; ".join(f"{s} {updates[s]:,.0f} updates in {live_wall[s]:.0f} s" for s in SCHEME_SETTINGS)
)
gaps = pd.concat(
    {
        f"{budget.name} budget": course.scheme_gaps(live_summary),
        "paper budget": course.scheme_gaps(paper_summary),
    },
    names=["budget"],
)
display(
    gaps.style.format(
        {"episode": pct, "rolling": pct, "rolling - episode (points)": course.points},
        na_rep="(one seed)",
    )
)

# %% [markdown]
# **At equal experience the rolling scheme makes more, cheaper updates**, with bootstrapped,
# lower-variance targets, and no environment idles waiting for the longest episode of a batch:
# a statement about speed per step, not a verdict on the paper's method.
#
# **A longer budget is not the same run continued.** Under the paper's schedule a paper-budget
# run learns at a higher rate at the same step. The rates at the end of this run's budget, and
# both budgets' training success over its last tenth:

# %% tags=["remove-input"]
lo, hi = 0.9 * budget.train_env_steps(6), budget.train_env_steps(6)
for scheme, cfg_now in chapter_cfgs.items():
    cfg_long = dataclasses.replace(cfg_now, total_env_steps=paper_steps)
    print(
        f"learning rate at {hi:,.0f} steps ({scheme} scheme, {cfg_now.lr_schedule}): "
        f"{course.lr_text(learning_rate(cfg_now, hi))} in a {budget.name} run, "
        f"{course.lr_text(learning_rate(cfg_long, hi))} in a paper-budget run"
    )
window = pd.DataFrame(
    {
        f"{budget.name} runs": course.window_success(live_curves, lo, hi),
        "paper-budget runs": course.window_success(paper_curves, lo, hi),
    }
)
display(window.rename(columns=lambda c: f"{c}: training success, steps {lo:,.0f}-{hi:,.0f}"))

# %% [markdown]
# **Greedy is not the same as best.** A deterministic policy that reads four frames of
# coordinates can walk into a loop or stand still for the rest of the episode, where a sampled
# one wanders out. So greedy successes are fast but can be rarer, and can put a trained agent
# below the random policy: one possible answer to Chapter 1's question why the paper's baseline
# could score below chance. The book reports both modes, and every later table under both
# schemes: a claim that holds under one learner only is a claim about the trainer.
#
# ## What we found

# %% tags=["remove-input"]
fo, po = SETTINGS_HERE
n_live, n_paper = course.greedy_vs_sampled(live_evals), course.greedy_vs_sampled(paper_evals)
ps = paper_summary["success rate"]
live_gap = gaps.loc[f"{budget.name} budget"]
bullets = [
    f"* **Time-outs and the schedule decide the large grid.** On $10 \\times 10$ with vision 2 "
    f"the paper's reading leaves the no-communication agent at "
    f"{pct(row[paper_name]['success rate'])} sampled success (random policy {pct(tl_random)}); "
    f"both corrections reach {course.seed_range_text(row[both_name])}, each alone "
    f"{pct(row[boot_name]['success rate'])} and {pct(row[const_name]['success rate'])}.",
    f"* **Without messages, the baseline is level with or above the paper's LDC on "
    f"$6 \\times 6$.** At the paper "
    f"budget it reaches {pct(ps[(fo, 'rolling', 'sampled')])} (rolling) and "
    f"{pct(ps[(fo, 'episode', 'sampled')])} (episode) sampled success fully observable, "
    f"{pct(ps[(po, 'rolling', 'sampled')])} and {pct(ps[(po, 'episode', 'sampled')])} with "
    f"vision 3, beside the paper's LDC with messages, {pct(paper_ldc[fo])} and {pct(paper_ldc[po])}.",
    f"* **At this run's budget ({budget.name}, {budget.train_env_steps(6):,} steps, "
    f"{budget.seeds} seed(s)), rolling minus episode:** "
    + ", ".join(
        f"{course.points(g)} points ({s}, {m})"
        for (s, m), g in live_gap["rolling - episode (points)"].items()
    )
    + f"; the ranges of seeds separate in {int((live_gap['seed ranges separate'] == True).sum())} "  # noqa: E712
    f"of {int(live_gap['seed ranges separate'].notna().sum())} comparisons with two or more seeds.",
    f"* **Greedy against sampled actions:** greedy is below sampled in {n_live['below']} "
    f"of {n_live['runs']} runs at this budget and {n_paper['below']} of {n_paper['runs']} at the "
    f"paper budget, above in {n_live['above']} and {n_paper['above']}.",
]
display(Markdown("\n".join(bullets)))

# %% [markdown]
# **So what.** The learner is part of every result: two readings of the paper that it never
# states decide whether the baseline learns the large grid at all, and on $6 \times 6$ a
# baseline without messages already matches the paper's LDC, so the value of messages
# (Chapter 3) must be read as a gap to this baseline under the same trainer and budget.
#
# Next, Chapter 3 gives the agents a one-bit channel and asks what, if anything, they say.
#
# ## Exercises
#
# **Exercise 1 (by hand, then in code).** An episode succeeds on its fifth step without any
# collision. Write down its five rewards, its undiscounted return and its discounted return
# $G_0$ with $\gamma = 0.99$. Then do the same for an episode that fails (truncated after 200
# steps without a collision). What range of values must the critic learn to predict? Check
# with `discounted_returns`.

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The rewards are $-0.01$ four times and then $0.99$ (the success bonus plus that step's
# penalty). The undiscounted return is $0.99 - 4 \times 0.01 = 0.95$; discounted,
# $G_0 = -0.01\,(1 + \gamma + \gamma^2 + \gamma^3) + 0.99\,\gamma^4 \approx 0.912$. A failed
# episode pays $-0.01$ at each of 200 steps: undiscounted $-2$, discounted
# $-0.01\,(1 - \gamma^{200}) / (1 - \gamma) \approx -0.866$. So returns lie roughly between
# $-0.87$ (less with collisions) and $0.99$, and a critic that predicts "about $-0.87$"
# everywhere is nearly right for a policy that almost always fails: one reason learning from a
# sparse success is slow. (This scores the time-out as an end, the episode scheme's reading;
# the later steps of the same failure have returns closer to zero, the trouble of Section 4.
# Bootstrapped, every step of an endless failure has the target $-0.01 / (1 - \gamma) = -1$.)
#
# </details>

# %% tags=["solution"]
r5 = torch.tensor([-0.01] * 4 + [0.99]).view(5, 1)
r200 = torch.full((200, 1), -0.01)
for name, rw in (("success on step 5", r5), ("failure, 200 steps", r200)):
    g0 = discounted_returns(rw, torch.ones(len(rw), 1), 0.99)[0].item()
    print(f"{name}: undiscounted {rw.sum().item():+.3f}, G_0 {g0:+.4f}")

# %% [markdown]
# **Exercise 2 (a measurement).** Train the rolling baseline for the `smoke` budget's number of
# steps twice, with `entropy_coef=0` and with the default $c_H$, and evaluate both. Before you
# run it, predict how the policy's entropy (logged per update; the maximum is $\ln 5$) and the
# success rate will differ. Then compute the gradient of the entropy with respect to the logits
# at the uniform policy. What can this experiment tell you about the entropy bonus?

# %% tags=["solution"]
smoke_steps, ent_rows = BUDGETS["smoke"].train_env_steps(6), []
for coef in (0.0, chapter_cfgs["rolling"].entropy_coef):
    cfg_ent = dataclasses.replace(
        chapter_cfgs["rolling"], entropy_coef=coef, total_env_steps=smoke_steps
    )
    run = train(cfg_ent, progress=False)
    ev = evaluate(run.agent, cfg_ent, cfg_ent.eval_episodes)
    ent_rows.append(
        {
            "entropy_coef": coef,
            "updates": len(run.metrics),
            "entropy, first update": run.metrics[0]["entropy"],
            "entropy, last update": run.metrics[-1]["entropy"],
            "sampled success": ev["success_rate"],
            "took off": took_off(ev["success_rate"], levels["6x6 FO"]["random policy"]),
        }
    )
ent = pd.DataFrame(ent_rows).set_index("entropy_coef")
display(ent)
(p0, p1), n = ent["sampled success"], cfg_ent.eval_episodes
se = math.sqrt(p0 * (1 - p0) / n + p1 * (1 - p1) / n)
print(f"ln 5 = {math.log(5):.4f}; random policy {pct(levels['6x6 FO']['random policy'])}")
print(
    f"difference in success {course.points(100 * (p1 - p0))} points, its standard error {100 * se:.1f} points"
)
z = torch.zeros(5, requires_grad=True)
p = torch.softmax(z, -1)
(-(p * p.log()).sum()).backward()
print("gradient of the entropy at the uniform policy:", z.grad.numpy())

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# At this length **neither run learns anything**, so the experiment says nothing about the
# entropy bonus. The `smoke` budget's steps are a handful of rolling updates (the `updates`
# column); in both runs the entropy at the last update is still within a hair of $\ln 5$, the
# sampled success sits at the random policy's level, `took_off` says neither left it, and the
# two success rates differ by about their standard error. A policy that has not moved away from
# uniform cannot collapse, with or without a bonus that would stop it.
#
# The gradient adds why the bonus cannot act this early even in principle: the entropy is
# maximal at the uniform distribution, so its gradient there is exactly zero,
# $\partial \mathcal{H} / \partial z_a = -p_a(\log p_a + \mathcal{H})$ with
# $\log p_a = -\ln 5 = -\mathcal{H}$. The bonus pushes back only in proportion to how far the
# policy has moved, which it does once the policy concentrates. To measure its effect, repeat the
# comparison with a run that learns (the chapter's length, `budget.train_env_steps(6)`, under
# `quick` or longer) and compare the entropy curves, `pd.DataFrame(run.metrics)["entropy"]`, and
# the final success against the range of a few seeds.
#
# </details>

# %% [markdown]
# **Exercise 3 (a derivation).** Show that GAE with $\lambda = 1$ gives the Monte-Carlo
# advantage $G_t - V(h_t)$ whenever the episode ends in success inside the window, whatever the
# critic says. What does it give when the window ends before the episode does?

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# With $\lambda = 1$ the sum telescopes. Write $V_t = V(h_t)$ and let the episode end at step
# $T_{ep} - 1$ (so $d_{T_{ep}-1} = 1$ and nothing is bootstrapped beyond it):
#
# $$\sum_{k=0}^{T_{ep}-1-t} \gamma^k \delta_{t+k}
# = \sum_{k} \gamma^k r_{t+k} + \sum_{k=0}^{T_{ep}-2-t} \gamma^{k+1} V_{t+k+1}
# - \sum_{k=0}^{T_{ep}-1-t} \gamma^k V_{t+k} = G_t - V_t:$$
#
# every $V_{t+j}$ with $j \geq 1$ appears once with $+\gamma^j$ and once with $-\gamma^j$, and
# only $-V_t$ survives: the last two columns of the table in Section 3. If the window ends at
# step $t + n$ before the episode does, the same telescoping leaves
# $\sum_{k<n} \gamma^k r_{t+k} + \gamma^n V_{t+n} - V_t$, the $n$-step bootstrapped advantage,
# with the critic standing in for the rewards the window did not see. A bootstrapped time-out
# inside the window is the second case, with $\gamma^n V(h_{T_{max}})$ in place of $\gamma^n V_{t+n}$.
# The code below checks the second case on the three-step example, with the episode's end
# removed so that the window's `last_value` is used.
#
# </details>

# %% tags=["solution"]
no_done = torch.zeros(3, 1, dtype=torch.bool)
a = gae(rewards, values, no_done, last_value, gamma, 1.0)[:, 0, 0]
target = [
    sum(gamma**k * r[t + k] for k in range(3 - t)) + gamma ** (3 - t) * last_value.item() - v[t]
    for t in range(3)
]
print("gae(λ=1):", a.numpy().round(4), " n-step by hand:", np.round(target, 4))
