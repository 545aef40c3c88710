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
# # Chapter 3. Learned Direct Communication: one emergent bit
#
# Chapter 2 trained two agents that never talk. This chapter gives them the narrowest channel
# there is, one binary symbol per step, and lets them decide what it means. That is the paper's
# first approach, Learned Direct Communication (LDC), and the subject of its Section 4 and of
# four of its tables: two tables of action probabilities conditioned on the message received
# (Tables 1 and 2), and two ablations that replace every message by 0 (Tables 3 and 4). The
# paper reads them as evidence that "the messages convey information that systematically
# influences the recipient's behavior" and that they "are actively used for more effective
# coordination". We reproduce the four tables and then ask the question they leave open:
# *what* do the messages say?
#
# The plan of the chapter:
#
# 1. LDC in the paper's words, next to the code: the network, the sigmoid message head, the
#    message input and its one-step delay, shown live; our drawing of the paper's (empty)
#    Figure 2;
# 2. the message's share of the loss, Table 7's $\beta = 0.1$;
# 3. LDC trained live at this run's budget on the fully observable $6 \times 6$ grid;
# 4. Tables 3 and 4 from the committed paper-budget runs, under both update schemes and both
#    evaluation modes;
# 5. four ways of breaking the channel, and LDC against not talking at all;
# 6. Tables 1 and 2, and why only the *strength* of the dependence can be compared;
# 7. what the messages mean: how much a message tells about the sender's goal and actions;
# 8. what we found, in numbers, and exercises.
#
# The agent is `plancomm.agents.LDCAgent`, trained by the A2C of Chapter 2 (`plancomm.a2c`);
# the protocol analysis of Section 7 lives in `plancomm.analysis.protocol`. The chapter reads the compute
# budget from `PLANCOMM_BUDGET` (default `quick`).

# %%
import copy
import dataclasses
import inspect

import numpy as np
import pandas as pd
import torch
from IPython.display import Markdown, display
from matplotlib.lines import Line2D
from matplotlib.ticker import PercentFormatter

from plancomm import experiments, paper, plots, source
from plancomm.a2c import a2c_loss, a2c_terms, collect_rollout, train
from plancomm.agents import LDCAgent
from plancomm.agents.ldc import message_features, message_input_dim
from plancomm.analysis import protocol
from plancomm.budgets import get_budget
from plancomm.config import make_agent, seed_everything
from plancomm.env import GridConfig
from plancomm.evaluation import evaluate
from plancomm.experiments import EVAL_CONDITIONS, registry
from plancomm.names import ABLATIONS, ACTION_NAMES, SILENCE
from plancomm.report import TOLERANCE, table_rows
from plancomm.results import binned_curves, evaluations_frame, load_results, paper_results_dir
from plancomm.rollout import Runner, play_episodes
from plancomm.runio import load_run
from plancomm.scripted import RandomPolicy
from plancomm.stats import conditional_distribution, independence, mean_ci

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")
print(
    f"live training: {budget.seeds} seed(s) x {budget.train_env_steps(6):,} env steps; "
    f"{budget.agent_eval_episodes} evaluation episodes per trained agent and condition"
)

# %% [markdown]
# ## 1. LDC in the paper's words, next to the code
#
# Section 4.1 describes the whole architecture in one paragraph:
#
# > In LDC, each agent's policy network $\pi_{\theta_i}$ outputs both an action and a message:
# > $\pi_{\theta_i}(a_t^{(i)}, m_t^{(i)} | o_t^{(i)}, m_{t-1}^{(j)})$, where $j \neq i$. We keep
# > the message space minimal to facilitate learning: a single binary value,
# > $m_t^{(i)} \in \{0, 1\}$. The network outputs logits for the action (passed through
# > softmax) and message (passed through sigmoid). During training, both are sampled. The
# > message $m_t^{(i)}$ is broadcast to agent $j$ for use at timestep $t+1$.
#
# Each agent has its own weights, like the baseline of Chapter 2: the same two hidden layers of
# 64 units, the same actor and critic heads, and two additions. The input gains the bit received
# from the teammate, and a third head, the *speaker*, outputs one logit $l$, so that
# $P(m_t = 1) = \sigma(l)$. Here is the forward pass:

# %%
print(inspect.getsource(LDCAgent.forward))

# %% [markdown]
# The speaker's single logit is stored as the two categorical logits $(0, l)$. That is exactly
# the paper's sigmoid, because $\mathrm{softmax}(0, l)_1 = e^l / (1 + e^l) = \sigma(l)$, and it
# lets one sampling and log-probability routine serve the actions, LDC's messages and the
# multi-token messages of Chapter 4. A check on a few logits:

# %%
logit = torch.linspace(-4.0, 4.0, 9)
as_categorical = torch.softmax(torch.stack((torch.zeros_like(logit), logit), -1), -1)[:, 1]
print(
    "softmax((0, l))[1] == sigmoid(l) for l in -4..4:",
    torch.allclose(as_categorical, torch.sigmoid(logit)),
)

# %% [markdown]
# **The message input.** The received bit enters the network as the number itself, 0.0 or 1.0,
# concatenated to the four stacked observation frames. At an episode's first step nothing has
# been received yet: the runner records the symbol `names.SILENCE` ($-1$), and
# `message_features` turns it into the input 0, the same number as the bit 0 (the paper does
# not say what an agent hears at $t=0$; this is our reading). On the fully observable
# $6 \times 6$ grid, with the settings of the Table 3 runs:

# %%
spec0 = experiments.spec("table3", "ldc", "6x6 FO", "rolling", 0, budget.train_env_steps(6))
cfg0 = spec0.config(budget)
seed_everything(cfg0.seed)  # the weights a run of seed 0 starts from, the same every time
demo_agent = make_agent(cfg0)
obs_dim = cfg0.env_config().obs_dim
received = torch.tensor(
    [[[0], [1]]]
)  # (environments, agents, tokens): agent 0 hears 0, agent 1 hears 1
print("message_features:", message_features(received, 2).tolist())
print(
    "message_features of SILENCE (nothing heard yet):",
    message_features(torch.tensor([[[SILENCE], [SILENCE]]]), 2).tolist(),
)
print(
    f"input width: {cfg0.frames} frames x {obs_dim} entries + "
    f"{message_input_dim(1, 2)} message input = {demo_agent.trunk.layers[0].in_features}"
)
per_agent = sum(p[0].numel() for p in demo_agent.parameters())
print(
    f"parameters per agent: {per_agent:,} (speaker head: "
    f"{demo_agent.speaker.weight[0].numel() + demo_agent.speaker.bias[0].numel()})"
)

# %% [markdown]
# **The one-step delay.** "Broadcast to agent $j$ for use at timestep $t+1$": the `Runner` that
# plays every training and evaluation episode keeps the messages each agent sent at the last
# step and hands them, crossed over, to the other agent at the next one. On a tiny run with an
# untrained team (its messages are coin flips near 50/50), the records of the first steps show
# it: what agent 1 hears at step $t$ is what agent 0 sent at step $t-1$, and the reverse. The
# $-1$ heard at $t = 0$ is `SILENCE`.

# %%
runner = Runner(demo_agent, cfg0, num_envs=1, seed=0)
runner.reset()
steps = []
for t in range(8):
    rec = runner.step(autoreset=False)
    row = {"t": t}
    for i in (0, 1):
        row |= {
            f"agent {i} hears": int(rec.received[0, i, 0]),
            f"agent {i} sends": int(rec.messages[0, i, 0]),
            f"agent {i} acts": ACTION_NAMES[int(rec.actions[0, i])],
        }
    steps.append(row)
    if bool(rec.done[0]):
        break
timing = pd.DataFrame(steps).set_index("t")
display(timing)
crossed = all(
    timing.loc[t, f"agent {j} hears"] == timing.loc[t - 1, f"agent {i} sends"]
    for t in timing.index[1:]
    for i, j in ((0, 1), (1, 0))
)
silent_start = bool((timing.loc[0, ["agent 0 hears", "agent 1 hears"]] == SILENCE).all())
print(
    f"nothing heard (SILENCE) at t = 0: {silent_start}; heard at t = sent by the teammate at "
    f"t - 1 for every later step: {crossed}"
)

# %% [markdown]
# The paper's Figure 2, "The LDC architecture", is an empty `\includegraphics{ }` in its source.
# Its caption says: "Each agent's policy network takes its local observation and the incoming
# message from the previous timestep to produce an action and an outgoing message for the next
# timestep. The critic network estimates the state value." We draw it from that caption and
# the code above, with the two agents at two consecutive steps so that the delay is visible.

# %%
fig = plots.plot_ldc_architecture()

# %% [markdown]
# **Figure 1.** Our rendering of the paper's Figure 2, the LDC architecture. Each agent ($i$
# blue, $j$ red) has its own network: its last four observation frames and the bit it heard
# enter a trunk of two 64-unit ReLU layers, which feeds three heads (a softmax over the five
# actions, the critic's value and a sigmoid for the outgoing bit). The bit agent $i$ sends at
# step $t$ crosses to agent $j$, which hears it at step $t+1$ (purple arrows), and the reverse.
#
# Two things the drawing makes plain. The message is sampled, a discrete choice: no gradient
# flows from the receiver's loss back into the sender's speaker, as it would in DIAL (Foerster
# et al., 2016, which the paper cites); the speaker learns only from the reward, like the
# actor. And a message can only influence the *next* step: by the time agent $j$ reads
# $m_t^{(i)}$, agent $i$ has already chosen $a_t^{(i)}$ from the same hidden state.
#
# ## 2. The message in the loss
#
# The paper's Table 7 lists, among the "Architectural Hyperparameters (all)", a
#
# > Message Loss Coefficient ($\beta$) & 0.1
#
# and the text never uses $\beta$ again. For Intention Communication the paper names the
# message's term of the actor loss: "Gradients from the $L_{\text{actor}}$ term (specifically
# the $A_t \sum_k \log \pi_{msg}^{(k)}(m_t^{(k)})$ component) flow back ...". We read $\beta$ as
# the weight of that term for LDC too: the speaker is a second policy, trained by the same
# advantage as the actor, with
#
# $$L = -A_t \log \pi(a_t) \;-\; \beta\, A_t \log \pi_\text{msg}(m_t) \;+\; c_v (G_t - V)^2
# \;-\; c_H H[\pi].$$
#
# `a2c_terms` computes the term and `a2c_loss` weights it; these are the lines:

# %%
print(
    "Table 7:",
    paper.HYPERPARAMETERS["message_coef"],
    "| Config().message_coef:",
    cfg0.message_coef,
    "| Config().message_entropy_coef:",
    cfg0.message_entropy_coef,
)
source.show("message-terms")  # in a2c_terms
source.show("message-loss")  # in a2c_loss

# %% [markdown]
# A numerical check of the reading: on one batch of experience, raising $\beta$ from 0.1 to 0.2
# must raise the loss by exactly $0.1$ times the message term, and change nothing else.

# %%
torch.manual_seed(0)
check_runner = Runner(demo_agent, cfg0, cfg0.num_envs, seed=1)
check_runner.reset()
batch = collect_rollout(check_runner)
loss_a, parts_a, _ = a2c_loss(demo_agent, batch, cfg0)
loss_b, parts_b, _ = a2c_loss(demo_agent, batch, dataclasses.replace(cfg0, message_coef=0.2))
loss_a, loss_b = float(loss_a.detach()), float(loss_b.detach())
print(
    f"message term {parts_a['message_loss']:+.6f}; loss at beta=0.1 {loss_a:+.6f}, at "
    f"beta=0.2 {loss_b:+.6f}; difference / message term = "
    f"{(loss_b - loss_a) / parts_a['message_loss']:.4f}"
)

# %% [markdown]
# **What $\beta$ does, and does not do, under Adam.** It is tempting to read $\beta = 0.1$ as
# "the speaker learns ten times more slowly than the actor". That is true of plain gradient
# descent, whose step is the learning rate times the gradient, but the trainer uses Adam
# (Table 7, Chapter 2). Adam divides each parameter's step by a running root-mean-square of
# *that parameter's own* gradients,
#
# $$\Delta\theta = -\text{lr}\,\frac{\hat m}{\sqrt{\hat v} + \epsilon},$$
#
# with $\hat m$ and $\hat v$ running averages of $g$ and $g^2$ (at the first step
# $\Delta\theta = -\text{lr}\,g / (|g| + \epsilon)$, a step of size lr whatever the gradient's
# scale). The speaker head's weights are reached by the message term alone, so $\beta$
# multiplies their gradient, $\hat m$ and $\sqrt{\hat v}$ alike, and cancels, up to
# $\epsilon = 10^{-8}$. The trunk's weights are reached by every term, and there $\beta$ does
# matter: it sets how much the message term weighs against the actor and critic terms in the
# one gradient whose scale Adam divides out. We check it on the batch above: one update of
# `train` (gradient, clip at `max_grad_norm`, Adam step) from the same weights, with
# $\beta = 0.1$ and with $\beta = 1$. The gradient columns are also what plain gradient
# descent would step by, times the learning rate.

# %%
PARTS = {"speaker head": "speaker.", "shared trunk": "trunk.", "actor head": "actor."}


def one_update(beta: float) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
    """One update of `train` on `batch` from demo_agent's weights with message_coef=beta:
    the clipped gradient and the Adam step of every parameter."""
    agent = copy.deepcopy(demo_agent)
    cfg = dataclasses.replace(cfg0, message_coef=beta)
    optimizer = torch.optim.Adam(agent.parameters(), lr=cfg.lr)
    before = {n: p.detach().clone() for n, p in agent.named_parameters()}
    loss, _, _ = a2c_loss(agent, batch, cfg)
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(agent.parameters(), cfg.max_grad_norm)
    grads = {n: p.grad.detach().clone() for n, p in agent.named_parameters()}
    optimizer.step()
    return grads, {n: p.detach() - before[n] for n, p in agent.named_parameters()}


def part(values: dict[str, torch.Tensor], prefix: str) -> torch.Tensor:
    """The entries of every parameter whose name starts with ``prefix``, as one vector."""
    return torch.cat([v.flatten() for n, v in values.items() if n.startswith(prefix)])


updates = {beta: one_update(beta) for beta in (0.1, 1.0)}
adam_rows = []
for beta, (grads, steps_taken) in updates.items():
    row = {"beta": beta}
    for name, prefix in PARTS.items():
        row[f"{name}: mean |gradient|"] = float(part(grads, prefix).abs().mean())
        row[f"{name}: mean |Adam step|"] = float(part(steps_taken, prefix).abs().mean())
    adam_rows.append(row)
adam_table = pd.DataFrame(adam_rows).set_index("beta").T
adam_table["beta = 1 / beta = 0.1"] = adam_table[1.0] / adam_table[0.1]
display(adam_table)

# the trunk: the message term's pull against the other terms, and what it does to the step
terms, _ = a2c_terms(demo_agent, batch, cfg0)
rest = (
    terms["actor_loss"]
    + cfg0.critic_coef * terms["critic_loss"]
    - cfg0.entropy_coef * terms["entropy"]
)
trunk_params = list(demo_agent.trunk.parameters())
g_msg = torch.cat(
    [
        g.flatten()
        for g in torch.autograd.grad(terms["message_loss"], trunk_params, retain_graph=True)
    ]
)
g_rest = torch.cat([g.flatten() for g in torch.autograd.grad(rest, trunk_params)])
pull = {beta: float(beta * g_msg.norm() / g_rest.norm()) for beta in updates}
trunk_steps = [part(updates[beta][1], "trunk.") for beta in (0.1, 1.0)]
flipped = float((torch.sign(trunk_steps[0]) != torch.sign(trunk_steps[1])).float().mean())
ratio = adam_table["beta = 1 / beta = 0.1"]
display(
    Markdown(
        f"Raising $\\beta$ tenfold multiplies the speaker head's gradient by "
        f"{ratio['speaker head: mean |gradient|']:.2f} and its Adam step by "
        f"{ratio['speaker head: mean |Adam step|']:.3f}: under Adam the speaker does not learn "
        f"ten times more slowly at $\\beta = 0.1$ than at $\\beta = 1$. The actor head's step "
        f"changes by a factor {ratio['actor head: mean |Adam step|']:.3f}, and the trunk's by "
        f"{ratio['shared trunk: mean |Adam step|']:.3f} in size. In the trunk $\\beta$ moves the "
        f"direction instead: the message term's gradient there is {pull[0.1]:.3f} times the norm "
        f"of the other terms' at $\\beta = 0.1$ and {pull[1.0]:.3f} times at $\\beta = 1$, and "
        f"{flipped:.1%} of the trunk's weights step the other way."
    )
)

# %% [markdown]
# So Table 7's $\beta$ is not a learning rate for the speaker. Under Adam it is the weight of
# the message term *where it competes*, in the layers the speaker shares with the actor and
# the critic: how much the features that choose actions are also shaped to choose messages.
# (Later steps cancel $\beta$ the same way: the running averages $\hat m$ and $\sqrt{\hat v}$ of
# a gradient multiplied by $\beta$ are multiplied by $\beta$, so the speaker's step depends on
# how consistent its gradients are from update to update, not on their scale.) The paper gives
# no entropy bonus for the messages (ours is 0, `message_entropy_coef`), so nothing in the loss
# keeps the speaker's bit random or pushes it to a constant: a channel that says nothing is a
# perfectly good optimum when the task can be solved without it. Section 7 measures what the
# trained speakers do.
#
# ## 3. LDC trained live
#
# We train LDC on the fully observable $6 \times 6$ grid, the setting of Tables 1 to 3, with
# the same line the reproduction uses,
# `experiments.spec("table3", "ldc", "6x6 FO", "rolling", seed, budget.train_env_steps(6)).config(budget)`,
# under the `rolling` scheme only (Chapter 2 explains the two schemes; the committed runs of
# Section 4 have both). Then each agent is evaluated on fresh layouts with and without its
# messages ("ablated": every received bit replaced by 0, the paper's ablation), and in both
# evaluation modes, *sampled* (actions and messages drawn from the policies, as in training) and
# *greedy* (the most probable action and message).

# %%
live = []
for seed in range(budget.seeds):
    spec = experiments.spec("table3", "ldc", "6x6 FO", "rolling", seed, budget.train_env_steps(6))
    result = train(spec.config(budget))
    live.append((spec, result))
    print(f"seed {seed}: {result.metrics[-1]['env_steps']:,} env steps in {result.wall_s:.1f} s")

# %%
curves = pd.concat(
    [
        pd.DataFrame(r.metrics).assign(
            run_id=s.run_id, seed=s.seed, setting=s.setting, scheme=s.scheme
        )
        for s, r in live
    ],
    ignore_index=True,
)
binned = binned_curves(curves, bins=25, by=("setting", "scheme"))
t3 = {(n.metric, n.condition): n.value for n in paper.TABLE_3}
t4 = {(n.metric, n.condition): n.value for n in paper.TABLE_4}
random_rate = play_episodes(
    RandomPolicy(0), GridConfig(**experiments.SETTINGS["6x6 FO"]), budget.eval_episodes, seed=300
).success_rate


def add_to_legend(ax, handles: list, labels: list[str]) -> None:
    """Append entries to the legend beside ``ax`` (kept in its place and with its title)."""
    legend = ax.get_legend()
    ax.legend(
        [*legend.legend_handles, *handles],
        [*(t.get_text() for t in legend.get_texts()), *labels],
        title=legend.get_title().get_text(),
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
        frameon=False,
    )


LEVEL_STYLES = {  # reference lines, named in the legend rather than over the curves
    "the paper's LDC (Table 3)": {"color": "black", "ls": "--", "lw": 1.3},
    "random policy": {"color": "0.3", "ls": ":", "lw": 1.4},
}
LIVE_PANEL = "6x6 FO, rolling scheme"
fig = plots.plot_learning_curves(
    binned.assign(model=paper.MODEL_NAMES["ldc"], panel=LIVE_PANEL),
    col="panel",
    hue="model",
    panel_inches=5.5,
)
for y, name in (
    (t3[("success_rate", "messages")], "the paper's LDC (Table 3)"),
    (random_rate, "random policy"),
):
    fig.axes[0].axhline(y, zorder=1, **LEVEL_STYLES[name])
add_to_legend(
    fig.axes[0], [Line2D([], [], **st) for st in LEVEL_STYLES.values()], list(LEVEL_STYLES)
)
print(f"random policy on 6x6 FO: {random_rate:.1%} success over {budget.eval_episodes:,} episodes")

# %% [markdown]
# **Figure 2.** Training success rate of LDC on the fully observable $6 \times 6$ grid under the
# rolling scheme, against environment steps: the mean over this run's seeds with a 95% bootstrap
# band over seeds (none with a single seed), at this run's budget, in LDC's colour of the whole
# book. The dashed line is the paper's Table 3 success rate with messages (an evaluation
# number, for orientation), the dotted line the uniformly random policy. The training
# success rate is measured on the episodes played while learning, with sampled actions and
# messages (`results.binned_curves` weights each update by the episodes it finished).

# %%
live_results = []
for spec, result in live:
    cfg = spec.config(budget)
    evaluations = {
        f"{mode}/{ablate}": evaluate(
            result.agent, cfg, cfg.eval_episodes, greedy=mode == "greedy", ablate=ablate
        )
        for mode in ("sampled", "greedy")
        for ablate in ("none", "zero")
    }
    live_results.append(
        {
            "spec": dataclasses.asdict(spec),
            "run_id": spec.run_id,
            "train_wall_s": result.wall_s,
            "evaluations": evaluations,
        }
    )
live_evals = evaluations_frame(live_results)
live_evals["condition"] = live_evals["ablate"].map({"none": "messages", "zero": "ablated (0)"})
live_table = live_evals.pivot_table(
    index=["mode", "seed"], columns="condition", values=["success_rate", "avg_steps"], sort=False
)
display(live_table)
for mode, g in live_evals.groupby("mode", sort=False):
    wide = g.pivot(index="seed", columns="condition", values="success_rate")
    gap = (wide["messages"] - wide["ablated (0)"]).to_numpy()
    print(
        f"{mode}: success {wide['messages'].mean():.1%} with messages, "
        f"{wide['ablated (0)'].mean():.1%} ablated; the paired gap per seed: "
        + ", ".join(f"{v:+.1%}" for v in gap)
    )
n_eval = budget.agent_eval_episodes
print(
    f"the standard error of one success rate over {n_eval} episodes is at most "
    f"{0.5 / np.sqrt(n_eval):.1%} (at a rate of 50%)"
)

# %% [markdown]
# At a classroom budget a seed or two are a glimpse, not a measurement: compare the gaps with
# the standard error printed last. Both conditions of one agent are evaluated on the same
# layouts (`evaluate` seeds the environments identically), which makes the paired gap less
# noisy than two independent rates, but it remains one agent. The committed paper-budget runs
# below have five seeds per scheme and more evaluation episodes.
#
# ## 4. Tables 3 and 4 at the paper budget
#
# > To establish a causal link, we conducted an ablation study. We took a fully trained LDC
# > policy and, during evaluation, replaced all transmitted messages with a constant value
# > (`0`). As shown in Table 3, ablating communication caused a discernible drop in success rate
# > and a slight increase in average steps to completion.
#
# Table 3 is the fully observable $6 \times 6$ grid; Table 4 the same grid with
# `vision_range = 3`, where, the paper says, "the performance gap widens". The paper reports
# one number per cell, with no seeds, no interval and no word on how it evaluates: with actions
# (and messages) sampled from the policies or taken greedily. The two can differ by a lot
# (Chapter 2 found it for the baseline), so we report both and let the reader see whether the
# conclusion depends on the choice.
#
# The runs are committed in `data/results/paper`, written by this command (it takes hours on a
# CPU, and writes the runs one by one as they finish, so the folder may hold only some of them):

# %%
REPRODUCE = (
    "python -m plancomm reproduce --budget paper --only table3,table4 --jobs 2 "
    "--out data/results/paper"
)
print(REPRODUCE)
paper_budget = get_budget("paper")
ROOT = paper_results_dir()
runs = {exp: load_results(ROOT, exp) for exp in ("baseline", "table3", "table4")}
expected = {exp: len(registry(paper_budget, only=[exp])) for exp in runs}
for exp in ("table3", "table4", "baseline"):
    print(f"{exp}: {len(runs[exp])} of {expected[exp]} expected runs present")
ldc_runs = runs["table3"] + runs["table4"]
if ldc_runs:
    print(
        "evaluation episodes per run and condition:",
        sorted({r["evaluations"]["sampled/none"]["episodes"] for r in ldc_runs}),
        "| env steps per run:",
        sorted({r["spec"]["env_steps"] for r in ldc_runs}),
    )


# %% [markdown]
# For every number of Tables 3 and 4, `report.table_rows` gives the paper's value beside ours:
# the mean over seeds (each seed's value is its own evaluation average), a 95% percentile
# bootstrap interval over seeds, the per-seed values, and a verdict fixed before any run
# (`report.TOLERANCE`): *reproduced* if the paper's value lies inside our interval widened by the
# tolerance, *partly* within twice the tolerance, *not reproduced* otherwise.


# %%
def fmt_seeds(values, percent: bool) -> str:
    """Per-seed values, in seed order."""
    return ", ".join("-" if v is None else (f"{v:.1%}" if percent else f"{v:.2f}") for v in values)


def rows_frame(rows: list[dict], mode: str) -> pd.DataFrame:
    """The rows of report.table_rows as a table for the page."""
    out = []
    for r in rows:
        pct = r["metric"] != "avg_steps"
        f = (lambda v: f"{v:.1%}") if pct else (lambda v: f"{v:.2f}")
        out.append(
            {
                "mode": mode,
                "table": r["table"],
                "scheme": r["scheme"],
                "metric": r["metric"],
                "condition": r["condition"],
                "paper": f(r["paper"]),
                "ours (mean)": f(r["mean"]),
                "95% CI": f"[{f(r['ci_low'])}, {f(r['ci_high'])}]",
                "seeds": r["n_seeds"],
                "per seed": fmt_seeds(r["per_seed"], pct),
                "verdict": r["verdict"],
            }
        )
    return pd.DataFrame(out)


print("tolerances:", {k: TOLERANCE[k] for k in ("success_rate", "avg_steps")})
table34 = {}
for mode in ("greedy", "sampled"):
    rows = [r for r in table_rows(ldc_runs, mode) if r["table"] in ("3", "4")]
    table34[mode] = rows
    if rows:
        display(
            rows_frame(rows, mode).set_index(["mode", "table", "scheme", "metric", "condition"])
        )
if not ldc_runs:
    print("no Table 3 or Table 4 runs yet: run the command above; this section is skipped")

# %%
for mode, rows in table34.items():
    tally = pd.Series([r["verdict"] for r in rows]).value_counts()
    print(
        f"{mode}: " + ", ".join(f"{k} {v}" for k, v in tally.items())
        if rows
        else f"{mode}: no rows"
    )

# %% [markdown]
# The verdicts judge each cell alone. The paper's claim is about a *difference*: success with
# messages minus success with messages set to 0, on the same trained agents. With seeds, the
# honest test of that claim is paired: each seed's agent against itself. The figure shows each
# seed as a line from "messages" to "ablated (0)".

# %%
PANEL = {"table3": "Table 3", "table4": "Table 4"}  # 6x6 FO; 6x6 PO vision 3
evals = evaluations_frame(ldc_runs)
if not evals.empty:
    evals["panel"] = evals["experiment"].map(PANEL) + ", " + evals["scheme"]
    pair_data = evals[evals["ablate"].isin(["none", "zero"])].assign(
        condition=lambda d: d["ablate"].map({"none": "messages", "zero": "ablated (0)"})
    )
    PAPER_PAIR = {PANEL["table3"]: t3, PANEL["table4"]: t4}  # the paper's two conditions
    PAPER_STYLE = {"color": "0.45", "ls": "--", "lw": 1.6, "marker": "s", "ms": 6}
    fig = plots.plot_paired_seeds(
        pair_data,
        "condition",
        row="mode",
        col="panel",
        order=["messages", "ablated (0)"],
        xlabel="evaluation condition",
        ylabel="evaluation success rate",
    )
    for ax in fig.axes:  # the paper's number in each condition, joined like a seed
        table = next(name for name in PAPER_PAIR if name in ax.get_title())
        ax.plot(
            [0, 1],
            [PAPER_PAIR[table][("success_rate", c)] for c in ("messages", "ablated (0)")],
            zorder=2,
            **PAPER_STYLE,
        )
    legend = fig.legends[0]
    handles = [*legend.legend_handles, Line2D([], [], **PAPER_STYLE)]
    labels = [*(t.get_text() for t in legend.get_texts()), "the paper (Tables 3 and 4)"]
    legend.remove()
    fig.legend(handles, labels, loc="outside right center", frameon=False)
else:
    print("no runs: Figure 3 is skipped")

# %% [markdown]
# **Figure 3.** Tables 3 (fully observable $6 \times 6$) and 4 ($6 \times 6$, vision 3) at the
# paper budget, per seed: each coloured line is one trained agent evaluated with its messages
# and with every received message set to 0; black diamonds are the mean over seeds. Columns:
# table and update scheme; rows: the evaluation mode (sampled or greedy, named in each panel's
# title). The grey dashed line with squares is the paper's pair of numbers, its success with
# messages and with every message set to 0 (the paper does not say how it evaluated). (Panels
# appear as their runs are committed.)

# %%
gap_rows = []
for (panel, mode), g in evals.groupby(["panel", "mode"]) if not evals.empty else []:
    wide = g.pivot(index="seed", columns="ablate", values="success_rate")
    if not {"none", "zero"} <= set(wide.columns):
        continue
    gap = (wide["none"] - wide["zero"]).dropna().to_numpy()
    ci = mean_ci(gap)
    gap_rows.append(
        {
            "panel": panel,
            "mode": mode,
            "seeds": len(gap),
            "mean gap (messages - ablated)": ci.estimate,
            "95% CI low": ci.low,
            "95% CI high": ci.high,
            "seeds with gap > 0": int((gap > 0).sum()),
        }
    )
paper_gap = {
    PANEL["table3"]: t3[("success_rate", "messages")] - t3[("success_rate", "ablated (0)")],
    PANEL["table4"]: paper.TABLE_4[0].value - paper.TABLE_4[1].value,
}
if gap_rows:
    gaps = pd.DataFrame(gap_rows).set_index(["panel", "mode"])
    display(gaps)
    print("the paper's gaps: " + ", ".join(f"{k}: {v:+.1%}" for k, v in paper_gap.items()))
    excl = gaps[(gaps["95% CI low"] > 0) | (gaps["95% CI high"] < 0)]
    print(
        f"{len(excl)} of {len(gaps)} (panel, mode) gaps have a 95% CI that excludes zero"
        + (": " + "; ".join(f"{p} {m}" for p, m in excl.index) if len(excl) else "")
    )

# %%
for exp, numbers in (("Table 3", paper.TABLE_3), ("Table 4", paper.TABLE_4)):
    rate = next(n.value for n in numbers if n.metric == "success_rate")
    ses = ", ".join(
        f"{n:,} episodes: {np.sqrt(rate * (1 - rate) / n):.1%}"
        for n in (1000, paper_budget.agent_eval_episodes)
    )
    print(f"{exp}: standard error of one success rate at the paper's {rate:.1%}, with {ses}")

# %% [markdown]
# How to read these numbers. The paper's own gaps (printed above) are about one or two
# percentage points, the size of the standard error of a single success rate measured on a
# thousand episodes (the paper does not say on how many it evaluated). So a gap of that size
# from one trained agent is within the noise of the evaluation alone, before any seed-to-seed
# variation. A paired comparison over several seeds can resolve it only if the seeds agree on
# its sign; the table says whether ours do. With five seeds the percentile bootstrap interval
# is itself crude (it cannot be wider than the spread of the seeds), so the count of seeds with
# a positive gap is worth as much as the interval. And the verdicts on individual cells and the
# verdict on the gap are different questions: our agents can match the paper's success rates
# and still show no gap, or the reverse.
#
# ## 5. Four ways of breaking the channel
#
# Setting every message to 0 is one intervention among several, and each asks a different
# question of the receiver. Besides `zero`, every committed run was evaluated (sampled) with:
#
# * `one`: every received bit is 1, the other constant;
# * `shuffle`: each agent hears the message sent at the same step in *another* episode: real
#   messages with their real statistics, but about the wrong situation;
# * `random`: each received bit is a fair coin flip.
#
# If a receiver relied on the *content* of the message (what it says about this episode), all
# four would hurt. If it relied only on the input being in its usual range, `shuffle` would do no
# harm, and a constant could hurt only if it is a value the receiver rarely hears. And if the
# constant the paper chose happens to be the bit the sender nearly always sends anyway, the
# zero ablation changes almost nothing by construction.

# %%
ABL_ORDER = [a for a in ABLATIONS if ("sampled", a) in EVAL_CONDITIONS]  # none first
sampled = evals
if not evals.empty:
    sampled = evals[(evals["mode"] == "sampled") & evals["ablate"].isin(ABL_ORDER)]
abl_rows = []
for panel, g in sampled.groupby("panel") if not sampled.empty else []:
    wide = g.pivot(index="seed", columns="ablate", values="success_rate")
    for ablate in ABL_ORDER:
        if ablate not in wide:
            continue
        row = {
            "panel": panel,
            "ablation": ablate,
            "seeds": int(wide[ablate].notna().sum()),
            "success (mean)": wide[ablate].mean(),
        }
        if ablate != "none":
            diff = (wide[ablate] - wide["none"]).dropna().to_numpy()
            ci = mean_ci(diff)
            row |= {"minus none": ci.estimate, "95% CI low": ci.low, "95% CI high": ci.high}
        abl_rows.append(row)
if abl_rows:
    abl = pd.DataFrame(abl_rows).set_index(["panel", "ablation"])
    display(abl)
else:
    print("no runs: the ablation table is skipped")

# %% [markdown]
# And the question the paper does not ask: is LDC better than not talking at all? The
# `baseline` experiment trains the no-communication agent of Chapter 2 on the same two settings,
# with the same schemes, seeds and budget. Its runs are different networks, so the comparison
# is between groups of seeds, not paired.

# %%
base = evaluations_frame(runs["baseline"])
nocomm_ref: dict[str, list[tuple[float, str]]] = {}
cmp_rows = []
for exp in ("table3", "table4"):
    setting = "6x6 FO" if exp == "table3" else "6x6 PO vision 3"
    for scheme in ("episode", "rolling"):
        panel = f"{PANEL[exp]}, {scheme}"
        for mode in ("sampled", "greedy"):
            groups = {}
            for model, frame in (("ldc", evals), ("nocomm", base)):
                if frame.empty:
                    continue
                sel = frame[
                    (frame["setting"] == setting)
                    & (frame["scheme"] == scheme)
                    & (frame["mode"] == mode)
                    & (frame["ablate"] == "none")
                ]
                if len(sel):
                    groups[model] = sel["success_rate"].to_numpy()
            row = {"panel": panel, "mode": mode}
            for model, values in groups.items():
                ci = mean_ci(values)
                row |= {
                    f"{model} seeds": len(values),
                    f"{model} mean": ci.estimate,
                    f"{model} 95% CI": f"[{ci.low:.1%}, {ci.high:.1%}]",
                }
            if len(groups) == 2:
                ldc_ci, base_ci = mean_ci(groups["ldc"]), mean_ci(groups["nocomm"])
                row["LDC - no-comm"] = groups["ldc"].mean() - groups["nocomm"].mean()
                row["CIs overlap"] = not (ldc_ci.low > base_ci.high or base_ci.low > ldc_ci.high)
            if "nocomm" in groups and mode == "sampled":
                nocomm_ref[panel] = [(groups["nocomm"].mean(), "no-comm baseline (mean)")]
            if len(row) > 2:
                cmp_rows.append(row)
if cmp_rows:
    comparison = pd.DataFrame(cmp_rows).set_index(["panel", "mode"])
    display(comparison)
else:
    print("no LDC or baseline runs yet: the comparison is skipped")

# %%
if not sampled.empty:
    fig = plots.plot_paired_seeds(
        sampled.assign(table=sampled["experiment"].map(PANEL)),
        "ablate",
        row="table",
        col="scheme",
        order=ABL_ORDER,
        xlabel="what the receiver hears",
        ylabel="sampled success rate",
        panel_inches=4.0,
    )
    BASE_STYLE = {"color": "0.35", "ls": "--", "lw": 1.3}
    for ax in fig.axes:  # titles "Table 3 | episode", the panels "Table 3, episode"
        for level, _ in nocomm_ref.get(ax.get_title().replace(" | ", ", "), []):
            ax.axhline(level, zorder=1, **BASE_STYLE)
        ax.tick_params(axis="x", labelrotation=25)  # "shuffle" and "random" apart
    legend = fig.legends[0]
    handles = [*legend.legend_handles, Line2D([], [], **BASE_STYLE)]
    labels = [*(t.get_text() for t in legend.get_texts()), "no-comm baseline (mean)"]
    legend.remove()
    fig.legend(handles, labels, loc="outside right center", frameon=False)
else:
    print("no runs: Figure 4 is skipped")

# %% [markdown]
# **Figure 4.** Sampled evaluation success of each committed LDC agent (one line per seed)
# with its real messages (`none`) and with the four ablations, per table (rows) and update
# scheme (columns); black diamonds are the mean over seeds. The dashed line is the mean
# sampled success of the no-communication baseline trained on the same setting with the same
# scheme, budget and seeds.

# %%
if abl_rows:
    for panel, g in abl.groupby(level="panel"):
        g = g.droplevel("panel").drop(index="none", errors="ignore")
        hurt = [a for a, r in g.iterrows() if r["95% CI high"] < 0]
        helped = [a for a, r in g.iterrows() if r["95% CI low"] > 0]
        print(
            f"{panel}: ablations with a 95% CI below zero: {hurt or 'none'}; above zero: "
            f"{helped or 'none'}"
        )
if cmp_rows:
    for (panel, mode), r in comparison.iterrows():
        if "LDC - no-comm" in r and pd.notna(r["LDC - no-comm"]):
            print(
                f"{panel}, {mode}: LDC minus no-comm {r['LDC - no-comm']:+.1%} "
                f"(CIs overlap: {r['CIs overlap']})"
            )

# %% [markdown]
# How to read the lines. An ablation that does not hurt says the receivers do not use what it
# removes. A drop under `zero` or `one` but not under `shuffle` says the receivers rely on the
# input's usual *statistics*, not on its content; only a drop under `shuffle` says that the
# message carries information about the current episode that the receiver acts on. And the
# comparison with the baseline bears on the paper's framing: on the fully observable grid each
# agent already sees everything, so a convention needs no channel (Chapter 1), and whether
# LDC's messages earn their keep is measured by LDC minus no-comm, not by LDC's success alone.

# %%
if abl_rows and cmp_rows:
    drops = abl.drop(index="none", level="ablation")
    hurt_pairs = drops[drops["95% CI high"] < 0]
    shuffle = drops.xs("shuffle", level="ablation")
    ldc_gain = comparison["LDC - no-comm"].dropna()
    display(
        Markdown(
            f"No ablation hurts the sampled policies: of the {len(drops)} (panel, ablation) pairs, "
            f"{len(hurt_pairs)} have a 95% interval below zero, the mean change of success ranges "
            f"from {drops['minus none'].min():+.2%} to {drops['minus none'].max():+.2%}, and hearing "
            f"another episode's messages (`shuffle`) changes it by "
            f"{shuffle['minus none'].min():+.2%} to {shuffle['minus none'].max():+.2%}. LDC minus "
            f"no-comm ranges from {ldc_gain.min():+.1%} to {ldc_gain.max():+.1%} over the "
            f"{len(ldc_gain)} (panel, mode) cells, with overlapping intervals in "
            f"{int(comparison['CIs overlap'].sum())} of them: "
            f"the team that talks does no better than the team that cannot."
        )
    )

# %% [markdown]
# ## 6. Tables 1 and 2: what the receiver does with what it hears
#
# > After training, we analyzed the protocol by examining the conditional probability of an
# > agent's action given a received message. As shown in Tables 1 and 2, the distributions
# > are clearly distinct. For example, Agent 1 is almost three times more likely to move `Up`
# > when receiving message `0` (13.54%) compared to message `1` (4.53%).
#
# `evaluate(..., record_protocol=True)` counts, for every step but the first of every (sampled)
# evaluation episode, the pair (message received, action taken), per agent: the `protocol_counts` of
# each committed Table 3 run. The paper's agents 1 and 2 are our agents 0 and 1. Its tables list
# the actions in the order stay, left, right, up, down; our action indices are stay, up,
# down, left, right, so the columns are reordered by name.

# %%
PAPER_COLS = [ACTION_NAMES.index(a) for a in paper.ACTIONS_IN_PAPER_ORDER]
TABLES = {"Table 1": (paper.TABLE_1, 0), "Table 2": (paper.TABLE_2, 1)}  # receiver: our agent


def paper_conditional(numbers) -> np.ndarray:
    """A paper table as a (message, action in paper order) array of probabilities."""
    return np.array([n.value for n in numbers]).reshape(2, 5)


cond_rows, dep_rows = [], []
for name, (numbers, receiver) in TABLES.items():
    sources = [("paper", paper_conditional(numbers))]
    for r in runs["table3"]:
        counts = np.asarray(r["evaluations"]["sampled/none"]["protocol_counts"][receiver])
        sources.append(
            (
                f"{r['spec']['scheme']} seed {r['spec']['seed']}",
                conditional_distribution(counts)[:, PAPER_COLS],
            )
        )
    for origin, cond in sources:
        for m in range(2):
            cells = dict(zip(paper.ACTIONS_IN_PAPER_ORDER, cond[m], strict=True))
            cond_rows.append({"table": name, "source": origin, "message": m, **cells})
    for r in runs["table3"]:
        counts = np.asarray(r["evaluations"]["sampled/none"]["protocol_counts"][receiver])
        test = independence(counts)
        dep_rows.append(
            {
                "table": name,
                "scheme": r["spec"]["scheme"],
                "seed": r["spec"]["seed"],
                "steps counted": int(counts.sum()),
                "P(hears 1)": counts[1].sum() / counts.sum(),
                "chi2": test.chi2,
                "dof": test.dof,
                "p": test.p_value,
                "MI bits": test.mutual_information_bits,
                "plug-in bias bits": protocol.plugin_bias_bits(counts),
            }
        )
conditional = pd.DataFrame(cond_rows).set_index(["table", "source", "message"])
display(conditional.style.format("{:.1%}", na_rep="-"))

# %% [markdown]
# **Why the cells cannot be expected to match.** Which bit means what is arbitrary. Take any
# trained team and relabel its channel, so that every sender sends $1 - m$ and every receiver
# reads $1 - m$: the team plays exactly as before and is exactly as good, but its rows of Tables
# 1 and 2 swap. Every seed draws its own convention (and possibly its own meaning), so a cell of
# the paper's table, "$P(\text{up} \mid 0) = 13.54\%$", is a fact about the paper's one
# trained team, not about LDC. What *can* be compared across seeds and with the paper is how
# strongly the action depends on the message, in any labelling. Pearson's chi-square test of
# independence asks whether there is any dependence; the mutual information $I(M; A)$ says how
# much, in bits, and is unchanged by relabelling either variable.
#
# The paper's tables give only $P(a \mid m)$, not how often each message was heard. Assuming
# the two messages were heard equally often (an assumption: the paper does not say, and our
# agents' `P(hears 1)` column shows it need not hold), the mutual information its tables imply
# is:

# %%
paper_mi = {}
for name, (numbers, _) in TABLES.items():
    joint = 0.5 * paper_conditional(numbers)  # P(m) = 1/2, an assumption
    paper_mi[name] = independence(joint * 1e6).mutual_information_bits  # MI of the proportions
    print(
        f"{name}: I(message; action) implied by the paper = {paper_mi[name]:.4f} bits "
        f"(if both messages were equally frequent)"
    )

# %%
dependence = pd.DataFrame(dep_rows)
if not dependence.empty:
    display(dependence.set_index(["table", "scheme", "seed"]))
    summary = dependence.groupby(["table", "scheme"])["MI bits"].agg(
        ["count", "median", "min", "max"]
    )
    display(summary)
else:
    print("no Table 3 runs yet: the per-seed tests are skipped")

# %% [markdown]
# A caution on the p-values. The test treats every counted step as an independent draw, but the
# steps of one episode are not independent (the same agents, the same layout, a message that
# often repeats), so with thousands of steps the test finds "significant" dependence very
# easily, and a tiny p-value is weak evidence on its own. The mutual information does not have
# this problem as a measure of size, but its plug-in estimate is biased upwards, by about
# $(2-1)(5-1) / (2 N \ln 2)$ bits for $N$ independent counted steps (the `plug-in bias bits`
# column): a measured value within a few times the bias is indistinguishable from zero.
#
# Two figures: the dependence, cell by cell, as the difference $P(a \mid 1) - P(a \mid 0)$ per
# action (relabelling flips its sign, not its size), and its size per seed in bits.

# %%
if runs["table3"]:
    diff_rows, paper_rows = [], []
    for (name, origin), g in conditional.groupby(level=["table", "source"]):
        d = g.xs(1, level="message").iloc[0] - g.xs(0, level="message").iloc[0]
        for action, v in d.items():
            if origin == "paper":
                paper_rows.append({"table": name, "action": action, "difference": v})
            else:
                diff_rows.append(
                    {
                        "table": name,
                        "action": action,
                        "difference": v,
                        "scheme": origin.split(" ")[0],
                    }
                )
    fig = plots.plot_against_paper(
        pd.DataFrame(diff_rows),
        pd.DataFrame(paper_rows),
        "action",
        "difference",
        "scheme",
        "table",
        order=list(paper.ACTIONS_IN_PAPER_ORDER),
        xlabel="receiver's action",
        ylabel="P(action | heard 1) - P(action | heard 0)",
    )
    for ax in fig.axes:  # differences of probabilities, in percentage points
        ax.yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))
else:
    print("no Table 3 runs yet: Figure 5 is skipped")

# %% [markdown]
# **Figure 5.** Tables 1 (the paper's agent 1, our agent 0, as receiver) and 2 (agent 2, our
# agent 1), as differences between the two rows: how much more likely each action is after
# hearing 1 than after hearing 0, in percentage points. Grey bars: the paper; dots: our
# committed runs (sampled evaluation), one per seed, coloured by update scheme. A seed whose
# dots mirror the paper's bars around zero uses the other labelling; dots near zero everywhere
# mean the receiver ignores the bit.

# %%
PAPER_MI_STYLE = {"color": "black", "ls": "--", "lw": 1.6}
BIAS_STYLE = {"color": "0.45", "ls": ":", "lw": 1.6}


def mark_per_category(fig, levels: dict, style: dict, label: str) -> None:
    """A short horizontal line at ``levels[category]`` over each x category of ``fig``'s panels
    that has one, named ``label`` in the legend beside the last panel."""
    for ax in fig.axes:
        for i, tick in enumerate(ax.get_xticklabels()):
            if tick.get_text() in levels:
                ax.hlines(levels[tick.get_text()], i - 0.42, i + 0.42, zorder=4, **style)
    add_to_legend(fig.axes[-1], [Line2D([], [], **style)], [label])


if not dependence.empty:
    fig = plots.plot_seed_results(
        dependence,
        x="table",
        y="MI bits",
        hue="scheme",
        xlabel="receiver",
        ylabel="I(message heard; action) in bits",
        percent=False,
        panel_inches=5.0,
    )
    mark_per_category(
        fig, paper_mi, PAPER_MI_STYLE, "the paper's table, if both\nmessages were equally frequent"
    )
    bias_floor = 3 * dependence.groupby("table")["plug-in bias bits"].median()
    mark_per_category(fig, bias_floor.to_dict(), BIAS_STYLE, "3 x plug-in bias (median run)")
else:
    print("no Table 3 runs yet: Figure 6 is skipped")

# %% [markdown]
# **Figure 6.** The mutual information between the message an agent hears and the action it
# takes, per committed Table 3 run (dots; sampled evaluation) and its mean with a 95%
# bootstrap interval over seeds (diamonds), per receiver and update scheme. Dashed line over
# each receiver: the mutual information implied by the paper's table for it if both messages
# were heard equally often; dotted: three times the plug-in bias of the median run, below
# which a value is indistinguishable from no dependence at all.

# %%
if not dependence.empty:
    for (name, scheme), g in dependence.groupby(["table", "scheme"]):
        above, small_p = int((g["MI bits"] > paper_mi[name]).sum()), int((g["p"] < 0.01).sum())
        clear = int((g["MI bits"] > 3 * g["plug-in bias bits"]).sum())
        print(
            f"{name}, {scheme}: MI per seed "
            + ", ".join(f"{v:.4f}" for v in g["MI bits"])
            + f" bits; {above} of {len(g)} seeds above the paper's implied "
            f"{paper_mi[name]:.4f}; {clear} above three times their plug-in bias; "
            f"p < 0.01 in {small_p} of {len(g)}"
        )

# %% [markdown]
# Even the paper's own numbers imply a weak dependence (printed above: hundredths of a bit or
# less), against the one bit a binary message could carry. "Clearly distinct" distributions are
# not the same as an informative channel, and with thousands of counted steps a small dependence
# is both statistically certain and practically small. Our receivers, beside them:

# %%
if not dependence.empty:
    below = sum(
        int((g["MI bits"] < paper_mi[name]).sum()) for name, g in dependence.groupby("table")
    )
    display(
        Markdown(
            f"Our receivers' actions depend on what they hear by a median of "
            f"{dependence['MI bits'].median():.4f} bits (largest {dependence['MI bits'].max():.4f}) "
            f"over the {len(dependence)} (receiver, run) pairs, below the value the paper's table "
            f"implies in {below} of them; {int((dependence['p'] < 0.01).sum())} of them have "
            f"p < 0.01."
        )
    )

# %% [markdown]
# ## 7. What the messages mean
#
# Tables 1 and 2 look at the receiver. The paper's hypothesis is about the sender:
#
# > The hypothesis is that agents can encode crucial information into the binary message. For
# > instance, '0' might emerge to mean "I am targeting the first goal," and '1' might mean
# > "I am targeting the second."
#
# That can be measured directly. `protocol.record_episodes` plays evaluation episodes and
# records, per step and per agent, the message sent, the message received and the action
# taken, and, in successful episodes, which goal each agent finally stood on.
# `protocol.message_information` then computes the mutual information between the message an
# agent sends at step $t$ and:
#
# * **its eventual goal**, as the *sender* sees it (`goal slot`: its `goal_a` or `goal_b`;
#   agent 1 sees the goals in a shuffled order, Chapter 1), and as the state numbers it
#   (`goal index`);
# * **where that goal lies seen from the teammate** at that step (left / same column / right,
#   above / same row / below), the only kind of "which goal" a receiver could decode, since it
#   does not know the sender's goal order; and whether it is the goal nearer to the sender;
# * **its own action** at the same step and at the next, and **its teammate's next action** (the
#   step at which the teammate hears the message).
#
# First, a calibration on a scripted team whose meaning we know (`protocol.GoalAnnouncer`): both
# agents walk to the goals of a fixed geometric convention, and each announces its goal slot,
# or flips a coin.

# %%
calib_cfg = experiments.spec("table3", "ldc", "6x6 FO", "rolling", 0, 1).config(budget)
calib = {}
for announce in (True, False):
    trace = protocol.record_episodes(
        protocol.GoalAnnouncer(6, announce), calib_cfg, budget.agent_eval_episodes, seed=7
    )
    info = protocol.message_information(trace).set_index(["sender", "target"])
    calib["announces its goal slot" if announce else "flips a coin"] = info["MI bits"]
    print(f"announce={announce}: success {trace.success.mean():.1%}")
display(pd.DataFrame(calib).unstack("sender").round(3))

# %% [markdown]
# The announcer's messages carry about one bit about the goal slot (as much as the slot's
# entropy) and, for agent 1, nothing about the goal's index in the state: its slots are
# shuffled by a bit it never sees. The coin flips carry nothing about anything. Those are the
# two ends of the scale.
#
# Now the trained agents: every committed LDC run of Tables 3 and 4 with a checkpoint (or, if
# there are none yet, the agents trained live in Section 3), each played for
# `budget.agent_eval_episodes` sampled episodes.

# %%
agents_to_read = []
for r in ldc_runs:
    run_dir = ROOT / r["run_id"]
    if (run_dir / "checkpoint.pt").is_file():
        agent, cfg = load_run(run_dir)
        agents_to_read.append(
            (PANEL[r["spec"]["experiment"]], r["spec"]["scheme"], r["spec"]["seed"], agent, cfg)
        )
source_note = f"{len(agents_to_read)} committed runs with checkpoints"
if not agents_to_read:
    source_note = "no committed checkpoints yet: the live-trained agents of Section 3"
    agents_to_read = [
        (PANEL["table3"] + " (live)", s.scheme, s.seed, r.agent, s.config(budget)) for s, r in live
    ]
print(source_note)

info_rows, first_rows, traces = [], [], {}
for panel, scheme, seed, agent, cfg in agents_to_read:
    trace = protocol.record_episodes(agent, cfg, budget.agent_eval_episodes, seed=2024)
    traces[(panel, scheme, seed)] = trace
    meta = {"panel": panel, "scheme": scheme, "seed": seed, "success": trace.success.mean()}
    for frame, rows in (
        (protocol.message_information(trace), info_rows),
        (protocol.message_information(trace, first_step_only=True), first_rows),
    ):
        rows.extend({**meta, **row} for row in frame.to_dict("records"))
info_all = pd.DataFrame(info_rows)
first_all = pd.DataFrame(first_rows)
SENDER_KEYS = ["panel", "scheme", "seed", "sender"]
mi_table = info_all.pivot_table(index=SENDER_KEYS, columns="target", values="MI bits", sort=False)
sender_entropy = info_all.groupby(SENDER_KEYS, sort=False)["H(message) bits"].first()
mi_table.insert(0, "H(message)", sender_entropy)
display(mi_table.style.format("{:.3f}"))

# %% [markdown]
# Each row is one sender of one trained team: the entropy of the bits it sends (at most 1 bit:
# a sender that always sends the same bit has 0 and can say nothing) and the mutual
# information, in bits, between what it sends and each target, pooled over all steps of the
# episodes. The figure gives the same numbers per target, one dot per sender and seed.
#
# A yardstick for small values: even for a message independent of the target, the plug-in
# estimate is positive, by about $(|M|-1)(|T|-1) / (2 N \ln 2)$ bits for $N$ independent
# samples (`protocol.plugin_bias_bits`, a column of `message_information`). The steps of one
# episode are not independent, so the real noise level is higher than that; a value within a
# few times the bias is indistinguishable from zero.

# %%
SHORT = {
    "goal side from teammate (horizontal)": "goal L/R of mate",
    "goal side from teammate (vertical)": "goal U/D of mate",
    "goal nearer to sender": "goal nearer me",
    "teammate's next action": "mate's next action",
}
plot_info = info_all.assign(
    target=info_all["target"].replace(SHORT), runs=info_all["panel"] + ", " + info_all["scheme"]
)
fig = plots.plot_seed_results(
    plot_info,
    x="target",
    y="MI bits",
    hue="runs",
    xlabel="what the sent message is compared with",
    ylabel="mutual information (bits)",
    percent=False,
    panel_inches=9.0,
)
fig.axes[0].get_legend().set_title("table, scheme")
mark_per_category(
    fig,
    (3 * plot_info.groupby("target")["plug-in bias bits"].median()).to_dict(),
    BIAS_STYLE,
    "3 x plug-in bias (median sender)",
)
slot_bits = calib["announces its goal slot"].xs("goal slot", level="target")
add_to_legend(
    fig.axes[0],
    [Line2D([], [], ls="none")],  # the calibration, far off the scale
    [
        f"scripted announcer, goal slot:\n{slot_bits.min():.2f}-{slot_bits.max():.2f} "
        f"bits (off the scale)"
    ],
)
fig.axes[0].tick_params(axis="x", labelrotation=30)

# %% [markdown]
# **Figure 7.** How much the message an agent sends tells about its eventual goal (in its own
# view, by the state's numbering, and seen from its teammate), about its own actions and about
# its teammate's next action: one dot per sender and trained run (sampled episodes), and the
# mean with a 95% bootstrap interval, per table and update scheme. The dotted line over each
# target is three times the plug-in bias of the median sender, the level below which a value
# cannot be told from zero. One bit is the most a binary message can carry; the scripted
# announcer, whose message names its goal slot, scores about 1 bit on "goal slot" (its value
# is given in the legend; it lies far off the scale).

# %%
GOAL_TARGETS = [
    "goal slot",
    "goal side from teammate (horizontal)",
    "goal side from teammate (vertical)",
    "goal nearer to sender",
]
best = info_all[info_all["target"].isin(GOAL_TARGETS)].sort_values("MI bits", ascending=False)
top = best.iloc[0]
print(
    f"largest MI between a sent message and anything about the sender's eventual goal: "
    f"{top['MI bits']:.4f} bits ({top['panel']}, {top['scheme']} seed {top['seed']}, "
    f"{top['sender']}, {top['target']})"
)
for target in ("goal slot", "own action", "teammate's next action"):
    v = info_all.loc[info_all["target"] == target, "MI bits"]
    print(f"{target}: median {v.median():.4f} bits, max {v.max():.4f} over {len(v)} senders")
silent = info_all.groupby(["panel", "scheme", "seed", "sender"])["H(message) bits"].first()
print(
    f"senders whose messages have entropy below 0.1 bit (nearly constant): "
    f"{int((silent < 0.1).sum())} of {len(silent)}"
)
clear = info_all["MI bits"] > 3 * info_all["plug-in bias bits"]
print(
    f"(sender, target) pairs whose MI exceeds three times its plug-in bias: {int(clear.sum())} "
    f"of {len(info_all)}; their largest MI: "
    f"{info_all.loc[clear, 'MI bits'].max() if clear.any() else float('nan'):.4f} bits"
)
fs = first_all[first_all["target"] == "goal slot"]
print(
    f"first message of each episode vs the goal slot (one sample per episode): median MI "
    f"{fs['MI bits'].median():.4f} bits; p < 0.01 for {int((fs['p'] < 0.01).sum())} of "
    f"{len(fs)} senders"
)

# %% [markdown]
# **The first step.** At each episode's first step nothing has been received and the input is
# 0 by construction. On the $6 \times 6$ grid episodes are short, so such steps would be a
# sizeable share of the "heard 0" row, and an agent's first move differs from its later ones (at
# step 0 it has not yet reached a goal): that alone can make the action depend on the "message"
# with no communication at all. The `protocol_counts` behind our Tables 1 and 2 therefore skip
# the first step (the paper does not say what it counted). The traces show how much it matters:

# %%
first_step_rows = []
for (panel, scheme, seed), trace in traces.items():
    for name, (_, receiver) in TABLES.items():
        with_first = independence(protocol.action_given_received(trace, receiver))
        without = independence(protocol.action_given_received(trace, receiver, skip_first=True))
        first_step_rows.append(
            {
                "panel": panel,
                "scheme": scheme,
                "seed": seed,
                "table": name,
                "share of steps that are t = 0": trace.episodes / trace.alive.sum(),
                "MI bits, all steps": with_first.mutual_information_bits,
                "MI bits, without t = 0": without.mutual_information_bits,
            }
        )
first_step = pd.DataFrame(first_step_rows).set_index(["panel", "scheme", "seed", "table"])
display(first_step)
print(
    "median over runs: MI {:.4f} bits with the first step, {:.4f} without; first steps are "
    "{:.1%} of the counted steps".format(
        *first_step[
            ["MI bits, all steps", "MI bits, without t = 0", "share of steps that are t = 0"]
        ].median()
    )
)

# %% [markdown]
# What to take from this section. The paper's hypothesis, a bit that names the sender's target,
# would show as about one bit in the "goal slot" column, as it does for the calibrated
# announcer, or, if the agents found a convention their teammate can decode, in one of the
# geometric columns. A bit that is nearly constant could say nothing at all; a bit close to a
# fair coin that still says nothing about the goal is noise. The numbers say which our trained
# senders send:

# %%
announcer_bits = calib["announces its goal slot"].xs("goal slot", level="target")
sender_h = info_all.groupby(SENDER_KEYS, sort=False)["H(message) bits"].first()
goal_mi = info_all.loc[info_all["target"] == "goal slot", "MI bits"]
own_mi = info_all.loc[info_all["target"] == "own action", "MI bits"]
strongest = info_all.loc[info_all["MI bits"].idxmax()]
display(
    Markdown(
        f"The announcer's messages carry {announcer_bits.min():.3f} to {announcer_bits.max():.3f} "
        f"bits about its goal slot. The {len(sender_h)} trained senders send bits with a median "
        f"entropy of {sender_h.median():.2f} bits (lowest {sender_h.min():.2f}, of at most 1): "
        f"they talk all the time. Yet their messages carry a median {goal_mi.median():.4f} bits "
        f"about the sender's goal slot (at most {goal_mi.max():.4f}), and at most "
        f"{top['MI bits']:.4f} bits about any aspect of its eventual goal we measured: the senders "
        f"babble. The strongest dependence of all, {strongest['MI bits']:.4f} bits, is on "
        f"the sender's {strongest['target']} ({strongest['panel']}, {strongest['scheme']} seed "
        f"{strongest['seed']}, {strongest['sender']}); over all senders the message tells a median "
        f"{own_mi.median():.4f} bits about the sender's own action. So the weak dependence of "
        f"Tables 1 and 2 is a message that drifts a little with what the sender is doing, picked up "
        f"by a receiver that sees the same situation, not a plan put into words."
    )
)

# %% [markdown]
# ## What we found

# %%
if ldc_runs and gap_rows and abl_rows and cmp_rows and not dependence.empty:
    plain_evals = evals[evals["ablate"] == "none"]
    ldc_mean = plain_evals.groupby(["experiment", "mode"])["success_rate"].mean()
    display(
        Markdown(
            f"At the paper budget our LDC agents succeed in {ldc_mean[('table3', 'sampled')]:.1%} "
            f"of the episodes on the fully observable $6 \\times 6$ grid and "
            f"{ldc_mean[('table4', 'sampled')]:.1%} with vision 3 (sampled actions, mean over both "
            f"update schemes and their seeds; {ldc_mean[('table3', 'greedy')]:.1%} and "
            f"{ldc_mean[('table4', 'greedy')]:.1%} greedy), against the paper's "
            f"{t3[('success_rate', 'messages')]:.1%} and {t4[('success_rate', 'messages')]:.1%}. "
            f"Setting every received message to 0 changes success by "
            f"{gaps['mean gap (messages - ablated)'].min():+.1%} to "
            f"{gaps['mean gap (messages - ablated)'].max():+.1%} (per table, scheme and mode, paired "
            f"over seeds, {len(excl)} of {len(gaps)} with a 95% interval that excludes zero), where "
            f"the paper reports drops of {paper_gap[PANEL['table3']]:.1%} and "
            f"{paper_gap[PANEL['table4']]:.1%}, and {len(hurt_pairs)} of the {len(drops)} sampled "
            f"ablations of Section 5 have a 95% interval below zero. The agents without a channel "
            f"do as well: LDC minus no-comm lies between {ldc_gain.min():+.1%} and "
            f"{ldc_gain.max():+.1%}, with overlapping intervals in "
            f"{int(comparison['CIs overlap'].sum())} of {len(comparison)} cells. The senders "
            f"babble, with bits of a "
            f"median entropy of {sender_h.median():.2f} bits that carry a median "
            f"{goal_mi.median():.4f} bits about the goal the sender ends on, where the announcer's "
            f"carry {announcer_bits.min():.2f}; and what the receivers do depends on what they hear "
            f"by a median {dependence['MI bits'].median():.4f} bits, below the value the paper's "
            f"Tables 1 and 2 imply in {below} of {len(dependence)} runs. Table 7's "
            f"$\\beta = 0.1$ does not slow the speaker down under Adam: a tenfold $\\beta$ changes "
            f"the speaker head's step by a factor {ratio['speaker head: mean |Adam step|']:.3f}."
        )
    )
else:
    print("the committed Table 3, Table 4 and baseline runs are not all present: no findings")

# %% [markdown]
# Next, Chapter 4 widens the channel (Table 6): more symbols, more tokens, and the paper's
# finding that only the narrowest channel converged.
#
# ## Exercises
#
# **Exercise 1 (relabelling).** Take the `protocol_counts` of one committed Table 3 run (or
# count your own with `evaluate(..., record_protocol=True)`), swap its two message rows, and
# recompute the conditional table, the chi-square statistic and the mutual information. Which
# change, and why is this the reason Tables 1 and 2 cannot be compared cell by cell?
#
# <details><summary>Solution</summary>
#
# The two rows of $P(a \mid m)$ swap; $\chi^2$, its p-value and $I(M; A)$ do not change, because
# both are sums over all cells that do not depend on the order of the rows. A team whose
# senders and receivers both flip the bit plays identically, so any seed may land on either
# labelling; only labelling-free quantities can be compared across seeds and with the paper.
#
# ```python
# cfg = live[0][0].config(budget)
# evaluation = evaluate(live[0][1].agent, cfg, 500, record_protocol=True)
# counts = np.asarray(evaluation["protocol_counts"][0])  # receiver: our agent 0
# for table in (counts, counts[::-1]):
#     test = independence(table)
#     print(conditional_distribution(table)[:, PAPER_COLS].round(3),
#           round(test.chi2, 3), round(test.mutual_information_bits, 5))
# ```
#
# </details>
#
# **Exercise 2 (what $\beta$ does).** Train LDC as in Section 3 but with `message_coef=0.0`, so
# that the speaker is never trained and keeps its random initial weights. Compare its success
# rate, with and without ablation, and the mutual information of its messages with its goal slot
# and its own action, against the agent trained with $\beta = 0.1$ in Section 3 (seed 0). What
# does the comparison say about where the messages' information comes from? The cell below
# runs it at this chapter's budget.

# %%
ex2_spec = experiments.spec("table3", "ldc", "6x6 FO", "rolling", 0, budget.train_env_steps(6))
ex2_agents = {0.1: live[0][1].agent}  # Section 3's seed 0
ex2_agents[0.0] = train(
    dataclasses.replace(ex2_spec.config(budget), message_coef=0.0), progress=False
).agent
ex2_rows = []
for beta, ex2_agent in sorted(ex2_agents.items()):
    ex2_cfg = dataclasses.replace(ex2_spec.config(budget), message_coef=beta)
    ex2_info = protocol.message_information(
        protocol.record_episodes(ex2_agent, ex2_cfg, budget.agent_eval_episodes, seed=2024)
    )
    ex2_mi = ex2_info.groupby("target")["MI bits"].mean()
    ex2_rows.append(
        {
            "beta": beta,
            **{
                f"success, {a}": evaluate(ex2_agent, ex2_cfg, budget.agent_eval_episodes, ablate=a)[
                    "success_rate"
                ]
                for a in ("none", "zero")
            },
            "H(message) bits": ex2_info.groupby("sender")["H(message) bits"].first().mean(),
            "MI goal slot": ex2_mi["goal slot"],
            "MI own action": ex2_mi["own action"],
        }
    )
ex2 = pd.DataFrame(ex2_rows).set_index("beta")
display(ex2)


def ex2_added(column: str) -> float:
    """What training the speaker added to ``column``, rounded to 4 decimals (no "-0.0000")."""
    return round(ex2.loc[0.1, column] - ex2.loc[0.0, column], 4) + 0.0


display(
    Markdown(
        f"With a speaker that never learnt ($\\beta = 0$), the team succeeds in "
        f"{ex2.loc[0.0, 'success, none']:.1%} of the episodes ({ex2.loc[0.0, 'success, zero']:.1%} "
        f"with every message set to 0) and its messages tell {ex2.loc[0.0, 'MI own action']:.4f} "
        f"bits about the sender's own action and {ex2.loc[0.0, 'MI goal slot']:.4f} about its goal "
        f"slot (mean over the two senders); with $\\beta = 0.1$, {ex2.loc[0.1, 'success, none']:.1%} "
        f"({ex2.loc[0.1, 'success, zero']:.1%}), {ex2.loc[0.1, 'MI own action']:.4f} and "
        f"{ex2.loc[0.1, 'MI goal slot']:.4f} bits. Training the speaker added "
        f"{ex2_added('MI own action'):+.4f} bits about the own action and "
        f"{ex2_added('MI goal slot'):+.4f} about the goal slot, and "
        f"{ex2.loc[0.1, 'success, none'] - ex2.loc[0.0, 'success, none']:+.1%} of success."
    )
)

# %% [markdown]
# <details><summary>Solution</summary>
#
# The information a message carries comes first from the trunk, not from training the speaker.
# An untrained speaker's logit is a fixed random projection of the trunk's features, the
# features the actor and the critic are trained to make informative about the situation, so its
# bits follow the sender's situation and actions without any learned meaning, and Tables 1 and 2
# would show a dependence for it too. The $\beta = 0$ row above is that baseline of meaning
# without learning; what training the speaker on the reward adds is the difference between the
# two rows, printed in the last sentence above the solution.
#
# </details>
#
# **Exercise 3 (how big is "no dependence"?).** Draw $N$ independent fair bits and $N$
# independent uniform actions (5 values), and compute their plug-in mutual information for
# $N$ = 100, 1,000, 10,000 and 100,000, a few times each. Compare with
# $(2-1)(5-1)/(2N \ln 2)$. About how many independent samples would one need before the
# mutual information implied by the paper's Table 2 stands out from this floor?
#
# <details><summary>Solution</summary>
#
# The estimate is never negative and averages close to $4 / (2 N \ln 2) \approx 2.9 / N$
# bits. The paper's Table 2 implies 0.0085 bits (printed in Section 6, if both messages were
# heard equally often); the floor equals that at about $2.9 / 0.0085 \approx 340$ independent
# samples and is a third of it at about 1,000, so roughly a thousand independent samples are
# needed before Table 2's dependence stands out, and a clear separation needs several times
# more. Correlated steps within episodes count for less than independent
# samples, which is why the one-sample-per-episode test of Section 7 is the safer one.
#
# ```python
# rng = np.random.default_rng(0)
# for n in (100, 1_000, 10_000, 100_000):
#     mi = [protocol.mutual_information(rng.integers(0, 2, n), rng.integers(0, 5, n))
#           for _ in range(20)]
#     print(n, np.mean(mi), 4 / (2 * n * np.log(2)))
# ```
#
# </details>
