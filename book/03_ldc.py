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
# Chapter 2 trained two agents that never talk. This chapter gives each agent a channel to its
# teammate and lets training decide what the symbols mean. Emergent communication of this kind
# has a long history, surveyed by [Lazaridou & Baroni 2020](references.md): discrete messages
# trained by the reward alone (RIAL) or by the receiver's gradient (DIAL),
# [Foerster et al. 2016](references.md), and continuous messages averaged over the team
# (CommNet, [Sukhbaatar et al. 2016](references.md)). The paper's first approach, Learned
# Direct Communication (LDC, its Section 4), is of the first kind: one binary symbol per step,
# trained by the policy gradient. We first watch a protocol emerge on a task that cannot be
# solved without one, then reproduce the paper's four LDC tables, the action probabilities
# conditioned on the message heard (Tables 1 and 2) and two ablations that set every message to
# 0 (Tables 3 and 4), and ask the question they leave open: *what* do the messages say?

# %% [markdown]
# **Objectives.** After this chapter you can
#
# * write down LDC's network, its message head, the one-step delay of its channel and the
#   message's policy-gradient term weighted by $\beta$;
# * train a team whose messages carry what its task needs, and explain why a straight-through
#   channel can learn a protocol that the policy gradient does not find;
# * test whether messages matter, with ablations (constant, shuffled and random messages) and
#   against a team that cannot talk;
# * measure what a message says with mutual information, and tell a real dependence from the
#   estimator's bias.

# %% tags=["hide-input"]
import copy
import dataclasses
import inspect

import numpy as np
import pandas as pd
import torch
from IPython.display import Markdown, display
from matplotlib.lines import Line2D
from matplotlib.ticker import PercentFormatter

from plancomm import book, emergence, experiments, paper, plots, source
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
from plancomm.records import of_training
from plancomm.report import TOLERANCE, table_rows
from plancomm.results import binned_curves, evaluations_frame, load_results, paper_results_dir
from plancomm.rollout import Runner, play_episodes
from plancomm.runio import load_run
from plancomm.scripted import RandomPolicy
from plancomm.stats import conditional_distribution, independence, mean_ci


def pts(difference: float) -> str:
    """A difference of two rates in signed points, one decimal (never "-0.0")."""
    return f"{round(100 * difference, 1) + 0.0:+.1f}"


torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)
budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")

# %% tags=["remove-input"]
display(Markdown(book.chapter_times("03_ldc")))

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
# Each agent has its own weights, like the silent team of Chapter 2, with two additions: the
# input gains the message heard, and a third head, the *speaker*, outputs the message's logit.
#
# > **Key equations.** Agent $i$'s trunk $f_{\theta_i}$ reads $h_t^{(i)}$, its last $F$
# > observations and the message $m_{t-1}^{(j)}$ it heard; with $\phi_t = f_{\theta_i}(h_t^{(i)})$,
# >
# > $$\pi_{act}(\cdot \mid h_t) = \mathrm{softmax}(\mathbf{W}_a \phi_t), \qquad
# > \pi_{msg}(m_t = 1 \mid h_t) = \sigma(\mathbf{w}_m^\top \phi_t), \qquad
# > V(h_t) = \mathbf{w}_v^\top \phi_t,$$
# >
# > and the message is a second policy, trained by the same advantage as the actions:
# >
# > $$L = -\hat{A}_t \log \pi_{act}(a_t) \;-\; \beta\, \hat{A}_t \log \pi_{msg}(m_t)
# > \;+\; c_v \left(G_t - V(h_t)\right)^2 \;-\; c_H\, \mathcal{H}[\pi_{act}],
# > \qquad \beta = 0.1 \text{ (Table 7)}.$$
# >
# > **Pseudocode.**
# > ```
# > heard = SILENCE for both agents
# > for each step t, in B environments at once:
# >     phi = trunk(last F observations + heard)         # each agent its own weights
# >     a ~ softmax(actor(phi));  m ~ Bernoulli(sigmoid(speaker(phi)))
# >     step the environments with a;  heard = m, crossed over (i hears j's message)
# > every T_roll steps:
# >     returns G and advantages A from the critic (GAE, Chapter 2)
# >     loss = actor term + beta * message term + c_v * critic term - c_H * entropy
# >     one Adam step on the loss
# > ```
# >
# > **Quick facts.** Discrete messages, sampled while training; trained by the reward alone
# > (no gradient crosses the channel); heard one step after they are sent. One bit in the paper
# > ($N_{sym} = 2$, $N_{comp} = 1$; `message_range`, `message_count` widen it). Either update
# > scheme of Chapter 2. `plancomm.agents.LDCAgent`, trained by `plancomm.a2c.train`.
#
# The forward pass:

# %%
print(inspect.getsource(LDCAgent.forward))

# %% [markdown]
# A one-bit speaker's logit $l$ is stored as the two categorical logits $(0, l)$. That is the
# paper's sigmoid, because $\mathrm{softmax}(0, l)_1 = e^l / (1 + e^l) = \sigma(l)$, and it lets
# one sampling routine serve actions, bits and the wider messages of Chapter 4:

# %%
logit = torch.linspace(-4.0, 4.0, 9)
as_categorical = torch.softmax(torch.stack((torch.zeros_like(logit), logit), -1), -1)[:, 1]
print("softmax((0, l))[1] == sigmoid(l):", torch.allclose(as_categorical, torch.sigmoid(logit)))

# %% [markdown]
# **The message input.** The received bit enters the network as the number itself, 0.0 or 1.0,
# beside the four stacked observation frames. At an episode's first step nothing has been
# received: the runner records `names.SILENCE` ($-1$), which `message_features` turns into 0,
# the same input as the bit 0 (the paper does not say what an agent hears at $t=0$; this is our
# reading). With the settings of the Table 3 runs (fully observable $6 \times 6$):

# %%
spec0 = experiments.spec("table3", "ldc", "6x6 FO", "rolling", 0, budget.train_env_steps(6))
cfg0 = spec0.config(budget)
seed_everything(cfg0.seed)  # the weights a run of seed 0 starts from
demo_agent = make_agent(cfg0)
received = torch.tensor([[[0], [1]]])  # (environments, agents, tokens)
print("message_features of 0, 1:", message_features(received, 2).tolist())
print("of SILENCE:", message_features(torch.tensor([[[SILENCE], [SILENCE]]]), 2).tolist())
print(
    f"input width: {cfg0.frames} frames x {cfg0.env_config().obs_dim} entries + "
    f"{message_input_dim(1, 2)} message input = {demo_agent.trunk.layers[0].in_features}"
)

# %% [markdown]
# **The one-step delay.** The `Runner` that plays every episode keeps the messages each agent
# sent at the last step and hands them, crossed over, to the other agent at the next. The first
# steps of an untrained team show it: what agent 1 hears at step $t$ is what agent 0 sent at
# $t-1$, and the reverse.

# %%
runner = Runner(demo_agent, cfg0, num_envs=1, seed=0)
runner.reset()
steps = []
for t in range(6):
    rec = runner.step(autoreset=False)
    steps.append(
        {"t": t}
        | {f"agent {i} hears": int(rec.received[0, i, 0]) for i in (0, 1)}
        | {f"agent {i} sends": int(rec.messages[0, i, 0]) for i in (0, 1)}
    )
    if bool(rec.done[0]):
        break
timing = pd.DataFrame(steps).set_index("t")
display(timing)
crossed = all(
    timing.loc[t, f"agent {j} hears"] == timing.loc[t - 1, f"agent {i} sends"]
    for t in timing.index[1:]
    for i, j in ((0, 1), (1, 0))
)
print(f"heard at t = sent by the teammate at t - 1, at every step after the first: {crossed}")

# %% [markdown]
# The paper's Figure 2, "The LDC architecture", is an empty `\includegraphics{ }` in its
# source. We draw it from its caption ("Each agent's policy network takes its local observation
# and the incoming message from the previous timestep to produce an action and an outgoing
# message for the next timestep. The critic network estimates the state value.") and the code.

# %% tags=["hide-input"]
fig = plots.plot_ldc_architecture()

# %% [markdown]
# **Figure 1.** Our rendering of the paper's Figure 2. Each agent ($i$ blue, $j$ red) has its
# own network: its last four observation frames and the bit it heard enter a trunk of two
# ReLU layers that feeds three heads (actions, value, outgoing bit). The bit agent $i$ sends at
# step $t$ reaches agent $j$ at step $t+1$ (purple arrows): a message can only influence the
# *next* step, and, being a sampled symbol, passes no gradient back to its sender.
#
# ## 2. A protocol you can watch emerge
#
# First, a task where talking is the only way to succeed: the *forced-communication* grid
# (Chapter 1), where each agent's goal is shown only to its teammate, so a team's success
# measures its protocol. On $3 \times 3$ it takes minutes. Three teams learn side by side
# (rolling scheme, seed 0): the **silent team** (`model="nocomm"`); **LDC with the paper's
# channel** (`channel="discrete"`), four bits per step ($N_{sym} = 2$, $N_{comp} = 4$, enough to
# name any of the nine cells) trained by the message term above; and **LDC with a
# straight-through channel**, the same bits trained by the *receiver's* loss, back through the
# bits into the sender.
#
# > **Key equations.** A bit with logit $l = \mathbf{w}_m^\top \phi_t$ and logistic noise $n$
# > (so that $P(b = 1) = \sigma(l)$, the message policy's own draw) is sent as a hard bit and
# > differentiated as a soft one:
# >
# > $$\text{forward: } b = \mathbb{1}[\,l + n > 0\,] \in \{0, 1\}, \qquad
# > \text{backward: } \frac{\partial b}{\partial l} := \frac{\partial\, \sigma(l + n)}{\partial l},$$
# >
# > in code $b = \text{hard} + (\text{soft} - \text{sg}[\text{soft}])$ with
# > $\text{soft} = \sigma(l + n)$ and $\text{sg}$ the stop-gradient. The loss has no message
# > term: $L = -\hat{A}_t \log \pi_{act}(a_t) + c_v (G_t - V(h_t))^2 - c_H \mathcal{H}[\pi_{act}]$,
# > and the receiver's terms reach the sender through $b$.
# >
# > **Pseudocode.**
# > ```
# > each training step:  l = speaker(phi);  n = logistic noise, stored with the step
# >                      send b = 1[l + n > 0]                # exactly 0 or 1
# > each update: replay the T_roll steps in order with the stored noise,
# >              each agent hearing the bits its teammate's network sends now
# >              loss = actor + c_v * critic - c_H * entropy     # no message term
# >              backpropagate, through b as if it were sigmoid(l + n)
# > evaluation:  b = 1[l > 0] (greedy) or b ~ Bernoulli(sigmoid(l)) (sampled)
# > ```
# >
# > **Quick facts.** The receiver hears discrete bits in training and evaluation alike; the
# > gradient is biased (the straight-through estimator) but tells the sender which way to move
# > a bit to help the receiver, as DIAL does. Bits only, rolling scheme only.
# > `plancomm.channels.straight_through_bits`, trained by `plancomm.a2c.dial_terms`.
#
# The three runs, with the learning rates of the committed tuning of this task
# (`emergence.arm_learning_rates`):

# %%
configs = emergence.arm_configs(budget.emergence_env_steps, seed=0)
arms_table = {
    emergence.ARMS[arm]: {
        "model": c.model,
        "channel": c.channel if c.talks else "-",
        "message": f"{c.message_count} x {c.message_range} symbols" if c.talks else "-",
        "lr": c.lr,
        "env steps": f"{c.total_env_steps:,}",
    }
    for arm, c in configs.items()
}
display(pd.DataFrame(arms_table).T)

# %% [markdown]
# `emergence.train_arms` trains them in two processes of one core each. Each team then plays
# fresh layouts, greedy and sampled, and greedy with every agent hearing *another* episode's
# messages (`ablate="shuffle"`); and we measure how many bits a speaker's messages carry about
# its teammate's goal cell, which the teammate needs and cannot see
# ([Lowe et al. 2019](references.md)'s signalling, `protocol.speaker_goal_information`), beside
# the entropy of that cell.

# %%
runs = emergence.train_arms(configs, jobs=2)
random_success = emergence.random_level(budget.eval_episodes)
measured = {
    emergence.ARMS[arm]: emergence.measure_arm(run.agent, run.config, budget.agent_eval_episodes)
    | {"training s": run.wall_s}
    for arm, run in runs.items()
}
measures = pd.DataFrame(measured).T.astype(float)
display(measures)

# %% tags=["hide-input"]
curves = pd.concat(
    [
        pd.DataFrame(run.curve).assign(run_id=arm, arm=emergence.ARMS[arm], seed=run.config.seed)
        for arm, run in runs.items()
    ],
    ignore_index=True,
)
arm_order = list(emergence.ARMS.values())
binned = binned_curves(curves, bins=30, by=("arm",))
fig = plots.plot_learning_curves(
    binned.sort_values("arm", key=lambda a: a.map(arm_order.index), kind="stable").assign(
        panel="forced communication, 3 x 3"
    ),
    col="panel",
    hue="arm",
    panel_inches=7.5,
)
plots.draw_levels(fig.axes[0], {"random policy": random_success})

# %% [markdown]
# **Figure 2.** Training success rate (sampled actions and messages) of the three teams on the
# forced-communication $3 \times 3$ grid against environment steps, seed 0, at this run's
# budget. The two LDC arms are two channels of one model, so they take colours of their own
# rather than LDC's; the dotted line is the uniformly random policy.

# %% tags=["remove-input"]
SILENT, PG, ST = (emergence.ARMS[a] for a in ("nocomm", "ldc-pg", "ldc-st"))
verdict = {
    n: emergence.arm_verdict(measures.loc[n, "greedy"], random_success) for n in measures.index
}


def emergence_line(name: str) -> str:
    """One talking arm's numbers, as a sentence."""
    r = measures.loc[name]
    drop = pts(r["greedy, shuffled messages"] - r["greedy"])
    return (
        f"greedy success {r['greedy']:.1%} ({verdict[name]}; sampled {r['sampled']:.1%}), "
        f"{r['greedy, shuffled messages']:.1%} with another episode's messages ({drop} "
        f"points), and its messages carry {r['goal bits']:.2f} bits about the teammate's goal "
        f"cell, of the {r['goal entropy bits']:.2f} the cell has"
    )


display(
    Markdown(
        f"After {budget.emergence_env_steps:,} steps per arm (training took "
        f"{measures['training s'].max():.0f} s for the slowest arm), the straight-through team "
        f"has {emergence_line(ST)}. The team whose messages learn by the policy gradient has "
        f"{emergence_line(PG)}. The silent team succeeds in {measures.loc[SILENT, 'greedy']:.1%} "
        f"of the greedy episodes ({verdict[SILENT]}), and the random policy in "
        f"{random_success:.1%}."
    )
)

# %% [markdown]
# Why is one channel so far ahead, with the same network and the same bits? With the policy
# gradient, a bit is credited by the sender's own advantage, an effect that passes through the
# receiver's next action and is buried in the noise of everything else both agents did; and a
# bit is worth sending only once the receiver reads it, while the receiver learns to read only
# bits that already mean something. The straight-through gradient cuts through both: it tells
# the sender which way to move each bit to improve the receiver's action. The rest of the
# chapter returns to the paper's channel on the paper's tasks, which each agent can solve
# without being told anything.
#
# ## 3. The message in the loss
#
# The paper's Table 7 lists, among the "Architectural Hyperparameters (all)", a
#
# > Message Loss Coefficient ($\beta$) & 0.1
#
# and the text never uses $\beta$ again. For Intention Communication the paper names the
# message's term of the actor loss ("the $A_t \sum_k \log \pi_{msg}^{(k)}(m_t^{(k)})$
# component"); we read $\beta$ as the weight of that term for LDC too, the loss of the box in
# Section 1. `a2c_terms` computes the term and `a2c_loss` weights it:

# %%
print("Table 7:", paper.HYPERPARAMETERS["message_coef"], "| Config:", cfg0.message_coef)
source.show("message-terms")  # in a2c_terms
source.show("message-loss")  # in a2c_loss

# %% [markdown]
# A check of the reading: on one batch of experience, raising $\beta$ from 0.1 to 0.2 must raise
# the loss by exactly $0.1$ times the message term, and change nothing else.

# %%
torch.manual_seed(0)
check_runner = Runner(demo_agent, cfg0, cfg0.num_envs, seed=1)
check_runner.reset()
batch = collect_rollout(check_runner)
loss_a, parts_a, _ = a2c_loss(demo_agent, batch, cfg0)
loss_b, _, _ = a2c_loss(demo_agent, batch, dataclasses.replace(cfg0, message_coef=0.2))
ratio_check = float(loss_b.detach() - loss_a.detach()) / parts_a["message_loss"]
print(f"(loss at beta=0.2 - loss at beta=0.1) / message term = {ratio_check:.4f}")

# %% [markdown]
# **What $\beta$ does under Adam.** It is tempting to read $\beta = 0.1$ as "the speaker learns
# ten times more slowly than the actor". That holds for plain gradient descent, but the trainer
# uses Adam (Table 7), which divides each parameter's step by a running root-mean-square of
# *that parameter's own* gradients, $\Delta\theta = -\text{lr}\,\hat m / (\sqrt{\hat v} +
# \epsilon)$. The speaker head is reached by the message term alone, so $\beta$ scales its
# $\hat m$ and $\sqrt{\hat v}$ alike and cancels. The trunk is reached by every term, and there
# $\beta$ sets how much the message term weighs against the others. One update from the same
# weights, with $\beta = 0.1$ and $\beta = 1$:

# %% tags=["hide-input"]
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
g_msg = torch.autograd.grad(terms["message_loss"], trunk_params, retain_graph=True)
g_msg = torch.cat([g.flatten() for g in g_msg])
g_rest = torch.cat([g.flatten() for g in torch.autograd.grad(rest, trunk_params)])
pull = {beta: float(beta * g_msg.norm() / g_rest.norm()) for beta in updates}
trunk_steps = [part(updates[beta][1], "trunk.") for beta in (0.1, 1.0)]
flipped = float((torch.sign(trunk_steps[0]) != torch.sign(trunk_steps[1])).float().mean())
ratio = adam_table["beta = 1 / beta = 0.1"]

# %% tags=["remove-input"]
display(
    Markdown(
        f"Raising $\\beta$ tenfold multiplies the speaker head's gradient by "
        f"{ratio['speaker head: mean |gradient|']:.2f} and its Adam step by "
        f"{ratio['speaker head: mean |Adam step|']:.3f}: the speaker does not learn more slowly "
        f"at $\\beta = 0.1$. The actor head's step changes by a factor "
        f"{ratio['actor head: mean |Adam step|']:.3f} and the trunk's by "
        f"{ratio['shared trunk: mean |Adam step|']:.3f} in size; in the trunk $\\beta$ moves the "
        f"direction instead: the message term's gradient there is {pull[0.1]:.3f} times the "
        f"norm of the other terms' at $\\beta = 0.1$ and {pull[1.0]:.3f} times at $\\beta = 1$, "
        f"and {flipped:.1%} of the trunk's weights step the other way."
    )
)

# %% [markdown]
# So under Adam $\beta$ weighs the message term only *where it competes*, in the layers the
# speaker shares with the actor and the critic. There is no entropy bonus on the messages
# (`message_entropy_coef` is 0), so nothing keeps the bit random or pushes it to a constant.
#
# ## 4. LDC trained live on the paper's grid
#
# The setting of Tables 1 to 3, the fully observable $6 \times 6$ grid, with the line the
# reproduction uses, under the rolling scheme. Each trained team is then evaluated on fresh
# layouts with its messages and with every received bit set to 0 (the paper's ablation), with
# sampled and with greedy actions and messages.

# %%
live = []
for seed in range(budget.seeds):
    spec = experiments.spec("table3", "ldc", "6x6 FO", "rolling", seed, budget.train_env_steps(6))
    result = train(spec.config(budget))
    live.append((spec, result))
    print(f"seed {seed}: {result.metrics[-1]['env_steps']:,} env steps in {result.wall_s:.1f} s")

# %% tags=["hide-input"]
curves = pd.concat(
    [
        pd.DataFrame(r.metrics).assign(run_id=s.run_id, seed=s.seed, setting=s.setting)
        for s, r in live
    ],
    ignore_index=True,
)
t3 = {(n.metric, n.condition): n.value for n in paper.TABLE_3}
t4 = {(n.metric, n.condition): n.value for n in paper.TABLE_4}
random_rate = play_episodes(
    RandomPolicy(0), GridConfig(**experiments.SETTINGS["6x6 FO"]), budget.eval_episodes, seed=300
).success_rate
fig = plots.plot_learning_curves(
    binned_curves(curves, bins=25, by=("setting",)).assign(
        model=paper.MODEL_NAMES["ldc"], panel="6x6 FO, rolling scheme"
    ),
    col="panel",
    hue="model",
    panel_inches=5.5,
)
plots.draw_levels(
    fig.axes[0],
    {"the paper's LDC (Table 3)": t3[("success_rate", "messages")], "random policy": random_rate},
)

# %% [markdown]
# **Figure 3.** Training success rate of LDC on the fully observable $6 \times 6$ grid (rolling
# scheme), the mean over this run's seeds with a bootstrap band over them (with two seeds,
# little more than their range), in LDC's colour. Dashed: the paper's Table 3 success with
# messages (an evaluation number, for orientation); dotted: the random policy.

# %%
live_results = []
for spec, result in live:
    cfg = spec.config(budget)
    evaluations = {
        (mode, ablate): evaluate(
            result.agent, cfg, cfg.eval_episodes, greedy=mode == "greedy", ablate=ablate
        )
        for mode in ("sampled", "greedy")
        for ablate in ("none", "zero")
    }
    live_results.append(of_training(spec, result, evaluations))  # as reproduce records it
live_evals = evaluations_frame(live_results)

# %% tags=["remove-input"]
live_evals["condition"] = live_evals["ablate"].map({"none": "messages", "zero": "ablated (0)"})
display(
    live_evals.pivot_table(
        index=["mode", "seed"], columns="condition", values="success_rate", sort=False
    )
)
live_lines = []
for mode, g in live_evals.groupby("mode", sort=False):
    wide = g.pivot(index="seed", columns="condition", values="success_rate")
    gap = (wide["messages"] - wide["ablated (0)"]).to_numpy()
    live_lines.append(
        f"{mode}, {wide['messages'].mean():.1%} with messages and "
        f"{wide['ablated (0)'].mean():.1%} ablated (per seed: "
        + ", ".join(pts(v) for v in gap)
        + " points)"
    )
display(
    Markdown(
        f"Success: {'; '.join(live_lines)}. The standard error of one success rate over "
        f"{cfg0.eval_episodes:,} episodes is up to {0.5 / np.sqrt(cfg0.eval_episodes):.1%}: "
        f"at a classroom budget a seed or two are a glimpse. The committed runs below have more "
        f"seeds, per scheme."
    )
)

# %% [markdown]
# ## 5. Tables 3 and 4 at the paper budget
#
# > To establish a causal link, we conducted an ablation study. We took a fully trained LDC
# > policy and, during evaluation, replaced all transmitted messages with a constant value
# > (`0`). As shown in Table 3, ablating communication caused a discernible drop in success rate
# > and a slight increase in average steps to completion.
#
# Table 4 is the same grid with `vision_range = 3`, where "the performance gap widens". The
# paper reports one number per cell, with no seeds and no word on whether it sampled or took
# greedy actions, so we report both. The committed runs come from this command (hours on a CPU):

# %%
print("python -m plancomm reproduce --budget paper --only table3,table4 --out data/results/paper")
paper_budget = get_budget("paper")
ROOT = paper_results_dir()
runs_paper = {exp: load_results(ROOT, exp) for exp in ("baseline", "table3", "table4")}
for exp, found in runs_paper.items():
    print(f"{exp}: {len(found)} of {len(registry(paper_budget, only=[exp]))} runs")
ldc_runs = runs_paper["table3"] + runs_paper["table4"]

# %% [markdown]
# For every number of Tables 3 and 4, `report.table_rows` gives the paper's value beside ours:
# the mean over seeds, a 95% percentile bootstrap interval over seeds, the per-seed values and a
# verdict fixed before any run (`report.TOLERANCE`): *reproduced* if the paper's value lies in
# our interval widened by the tolerance, *partly* within twice the tolerance, *not reproduced*
# otherwise.


# %% tags=["hide-input"]
def rows_frame(rows: list[dict], mode: str) -> pd.DataFrame:
    """The rows of report.table_rows as a table for the page."""
    out = []
    for r in rows:
        f = (lambda v: f"{v:.1%}") if r["metric"] != "avg_steps" else (lambda v: f"{v:.2f}")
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
                "per seed": ", ".join("-" if v is None else f(v) for v in r["per_seed"]),
                "verdict": r["verdict"],
            }
        )
    return pd.DataFrame(out).set_index(["mode", "table", "scheme", "metric", "condition"])


print("tolerances:", {k: TOLERANCE[k] for k in ("success_rate", "avg_steps")})
table34 = {}
for mode in ("greedy", "sampled"):
    table34[mode] = [r for r in table_rows(ldc_runs, mode) if r["table"] in ("3", "4")]
    display(rows_frame(table34[mode], mode))
for mode, rows in table34.items():
    tally = pd.Series([r["verdict"] for r in rows]).value_counts()
    print(f"{mode}: " + ", ".join(f"{k} {v}" for k, v in tally.items()))

# %% [markdown]
# The verdicts judge each cell alone. The paper's claim is about a *difference*, success with
# messages minus success with every message set to 0, on the same trained agents: a paired
# test, each seed's agent against itself.

# %% tags=["hide-input"]
PANEL = {"table3": "Table 3", "table4": "Table 4"}  # 6x6 FO; 6x6 PO vision 3
evals = evaluations_frame(ldc_runs)
evals["panel"] = evals["experiment"].map(PANEL) + ", " + evals["scheme"]
pair_data = evals[evals["ablate"].isin(["none", "zero"])].assign(
    condition=lambda d: d["ablate"].map({"none": "messages", "zero": "ablated (0)"})
)
PAPER_PAIR = {PANEL["table3"]: t3, PANEL["table4"]: t4}
PAPER_STYLE = plots.level_style("the paper") | {"marker": "s", "ms": 6}
fig = plots.plot_paired_seeds(
    pair_data,
    "condition",
    row="mode",
    col="panel",
    order=["messages", "ablated (0)"],
    xlabel="evaluation condition",
    ylabel="evaluation success rate",
)
for ax in fig.axes:  # the paper's pair of numbers, joined like a seed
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
legend = fig.legend(handles, labels, loc="outside right center", frameon=False)

# %% [markdown]
# **Figure 4.** Tables 3 (fully observable $6 \times 6$) and 4 ($6 \times 6$, vision 3) at the
# paper budget, per seed: each coloured line is one trained agent evaluated with its messages
# and with every received message set to 0; black diamonds are the mean over seeds. Columns:
# table and update scheme; rows: the evaluation mode. The dashed line with squares is the
# paper's pair of numbers (the paper does not say how it evaluated).

# %% tags=["hide-input"]
gap_rows = []
for (panel, mode), g in evals.groupby(["panel", "mode"]):
    wide = g.pivot(index="seed", columns="ablate", values="success_rate")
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
gaps = pd.DataFrame(gap_rows).set_index(["panel", "mode"])
display(gaps)
paper_gap = {
    PANEL[exp]: t[("success_rate", "messages")] - t[("success_rate", "ablated (0)")]
    for exp, t in (("table3", t3), ("table4", t4))
}
excl = gaps[(gaps["95% CI low"] > 0) | (gaps["95% CI high"] < 0)]
paper_rate = t3[("success_rate", "messages")]
paper_se = np.sqrt(paper_rate * (1 - paper_rate) / 1000)

# %% tags=["remove-input"]
display(
    Markdown(
        f"The paper's gaps are {pts(paper_gap['Table 3'])} points (Table 3) and "
        f"{pts(paper_gap['Table 4'])} points (Table 4); the standard error of one success "
        f"rate of {paper_rate:.1%} measured on 1,000 episodes is {100 * paper_se:.1f} points (the "
        f"paper does not say how many it used). Of our {len(gaps)} (panel, mode) gaps, "
        f"{len(excl)} have a 95% interval that excludes zero."
    )
)

# %% [markdown]
# A gap the size of one evaluation's standard error is within the noise before any
# seed-to-seed variation; with a handful of seeds, the count of seeds with a positive gap is
# worth as much as the interval.
#
# ## 6. Four ways of breaking the channel
#
# Setting every message to 0 is one intervention among several, each asking the receiver a
# different question (the interventional view of a message's influence of
# [Jaques et al. 2019](references.md)). Every committed run was also evaluated with `one` (every
# bit 1), `shuffle` (the message sent at the same step in *another* episode) and `random` (coin
# flips). A receiver that uses the message's *content* is hurt by all four; one that needs only
# its usual range is not hurt by `shuffle`. And the question the paper does not ask: is LDC
# better than not talking? The `baseline` experiment trains the silent team of Chapter 2 on the
# same settings, schemes, seeds and budget (groups of seeds, not pairs).

# %% tags=["hide-input"]
ABL_ORDER = [a for a in ABLATIONS if ("sampled", a) in EVAL_CONDITIONS]  # none first
sampled = evals[(evals["mode"] == "sampled") & evals["ablate"].isin(ABL_ORDER)]
abl_rows = []
for panel, g in sampled.groupby("panel"):
    wide = g.pivot(index="seed", columns="ablate", values="success_rate")
    for ablate in ABL_ORDER:
        row = {"panel": panel, "ablation": ablate, "success (mean)": wide[ablate].mean()}
        if ablate != "none":
            ci = mean_ci((wide[ablate] - wide["none"]).dropna().to_numpy())
            row |= {"minus none": ci.estimate, "95% CI low": ci.low, "95% CI high": ci.high}
        abl_rows.append(row)
abl = pd.DataFrame(abl_rows).set_index(["panel", "ablation"])
display(abl)

base = evaluations_frame(runs_paper["baseline"])
SETTING_OF = {"table3": "6x6 FO", "table4": "6x6 PO vision 3"}
nocomm_level, cmp_rows = {}, []
for exp, setting in SETTING_OF.items():
    for scheme in ("episode", "rolling"):
        for mode in ("sampled", "greedy"):
            groups = {
                model: frame.loc[
                    (frame["setting"] == setting)
                    & (frame["scheme"] == scheme)
                    & (frame["mode"] == mode)
                    & (frame["ablate"] == "none"),
                    "success_rate",
                ].to_numpy()
                for model, frame in (("ldc", evals), ("nocomm", base))
            }
            ldc_ci, base_ci = mean_ci(groups["ldc"]), mean_ci(groups["nocomm"])
            cmp_rows.append(
                {
                    "panel": f"{PANEL[exp]}, {scheme}",
                    "mode": mode,
                    "ldc mean": ldc_ci.estimate,
                    "ldc 95% CI": f"[{ldc_ci.low:.1%}, {ldc_ci.high:.1%}]",
                    "nocomm mean": base_ci.estimate,
                    "nocomm 95% CI": f"[{base_ci.low:.1%}, {base_ci.high:.1%}]",
                    "LDC - no-comm": ldc_ci.estimate - base_ci.estimate,
                    "CIs overlap": not (ldc_ci.low > base_ci.high or base_ci.low > ldc_ci.high),
                }
            )
            if mode == "sampled":
                nocomm_level[f"{PANEL[exp]}, {scheme}"] = base_ci.estimate
comparison = pd.DataFrame(cmp_rows).set_index(["panel", "mode"])
display(comparison)

# %% tags=["hide-input"]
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
BASE_STYLE = {"color": plots.MODEL_COLORS["nocomm"], "ls": "--", "lw": 1.3}
for ax in fig.axes:  # titles "Table 3 | episode", the panels "Table 3, episode"
    ax.axhline(nocomm_level[ax.get_title().replace(" | ", ", ")], zorder=1, **BASE_STYLE)
    ax.tick_params(axis="x", labelrotation=25)
legend = fig.legends[0]
handles = [*legend.legend_handles, Line2D([], [], **BASE_STYLE)]
labels = [*(t.get_text() for t in legend.get_texts()), "no-comm baseline (mean)"]
legend.remove()
legend = fig.legend(handles, labels, loc="outside right center", frameon=False)

# %% [markdown]
# **Figure 5.** Sampled evaluation success of each committed LDC agent (one line per seed)
# with its real messages (`none`) and with the four ablations, per table (rows) and update
# scheme (columns); black diamonds are the mean over seeds. The dashed line, in the colour of
# the no-communication model, is the mean sampled success of the silent team trained on the
# same setting with the same scheme, budget and seeds.

# %% tags=["remove-input"]
drops = abl.drop(index="none", level="ablation")
hurt_pairs = drops[drops["95% CI high"] < 0]
shuffle = drops.xs("shuffle", level="ablation")
ldc_gain = comparison["LDC - no-comm"]
display(
    Markdown(
        f"Of the {len(drops)} (panel, ablation) pairs, {len(hurt_pairs)} have a 95% interval "
        f"below zero; the mean change of success ranges from "
        f"{pts(drops['minus none'].min())} to {pts(drops['minus none'].max())} "
        f"points, and hearing another episode's messages (`shuffle`) changes it by "
        f"{pts(shuffle['minus none'].min())} to {pts(shuffle['minus none'].max())}. "
        f"LDC minus no-comm ranges from {pts(ldc_gain.min())} to "
        f"{pts(ldc_gain.max())} points over the {len(ldc_gain)} (panel, mode) cells, with "
        f"overlapping intervals in {int(comparison['CIs overlap'].sum())} of them."
    )
)

# %% [markdown]
# On the fully observable grid each agent already sees everything, so a convention needs no
# channel (Chapter 1): whether LDC's messages earn their keep is measured by LDC minus no-comm,
# not by LDC's success alone.
#
# ## 7. Tables 1 and 2: what the receiver does with what it hears
#
# > After training, we analyzed the protocol by examining the conditional probability of an
# > agent's action given a received message. As shown in Tables 1 and 2, the distributions
# > are clearly distinct. For example, Agent 1 is almost three times more likely to move `Up`
# > when receiving message `0` (13.54%) compared to message `1` (4.53%).
#
# `evaluate(..., record_protocol=True)` counts the pairs (message received, action taken) per
# agent over the sampled evaluation episodes, skipping each first step (nothing heard yet):
# the `protocol_counts` of each committed Table 3 run. The paper's agents 1 and 2 are our
# agents 0 and 1; actions are reordered by name.
#
# **Why the cells cannot be expected to match.** Which bit means what is arbitrary: relabel a
# trained team's channel ($m \to 1 - m$ for senders and receivers) and it plays exactly as
# before, but its rows of Tables 1 and 2 swap. What can be compared is how strongly the action
# depends on the message, in any labelling: the mutual information $I(M; A)$ and the
# chi-square test of independence.

# %% tags=["hide-input"]
PAPER_COLS = [ACTION_NAMES.index(a) for a in paper.ACTIONS_IN_PAPER_ORDER]
TABLES = {"Table 1": (paper.TABLE_1, 0), "Table 2": (paper.TABLE_2, 1)}  # receiver: our agent


def paper_conditional(numbers) -> np.ndarray:
    """A paper table as a (message, action in paper order) array of probabilities."""
    return np.array([n.value for n in numbers]).reshape(2, 5)


cond_rows, dep_rows, paper_mi, scheme_of = [], [], {}, {}
for name, (numbers, receiver) in TABLES.items():
    # the MI the paper's table implies if both messages were heard equally often (an assumption)
    paper_mi[name] = independence(0.5 * paper_conditional(numbers) * 1e6).mutual_information_bits
    sources = [("paper", None, paper_conditional(numbers))]
    for r in runs_paper["table3"]:
        counts = np.asarray(r.evaluation("sampled").protocol_counts[receiver])
        origin = f"{r.spec.scheme} seed {r.spec.seed}"
        sources.append((origin, r.spec.scheme, conditional_distribution(counts)[:, PAPER_COLS]))
        test = independence(counts)
        dep_rows.append(
            {
                "table": name,
                "scheme": r.spec.scheme,
                "seed": r.spec.seed,
                "steps counted": int(counts.sum()),
                "P(hears 1)": counts[1].sum() / counts.sum(),
                "p": test.p_value,
                "MI bits": test.mutual_information_bits,
                "plug-in bias bits": protocol.plugin_bias_bits(counts),
            }
        )
    for origin, scheme, cond in sources:
        for m in range(2):
            cells = dict(zip(paper.ACTIONS_IN_PAPER_ORDER, cond[m], strict=True))
            cond_rows.append({"table": name, "source": origin, "message": m, **cells})
        if scheme is not None:
            scheme_of[origin] = scheme
conditional = pd.DataFrame(cond_rows).set_index(["table", "source", "message"])
dependence = pd.DataFrame(dep_rows)
display(conditional.style.format("{:.1%}", na_rep="-"))
display(dependence.set_index(["table", "scheme", "seed"]))

# %% [markdown]
# A caution on the p-values: the test treats every counted step as an independent draw, but the
# steps of one episode are not independent, so with thousands of steps it finds "significant"
# dependence very easily. The mutual information measures size, but its plug-in estimate is
# biased upwards, by about $(2-1)(5-1) / (2 N \ln 2)$ bits for $N$ independent steps (the
# `plug-in bias bits` column): a value within a few times the bias cannot be told from zero.

# %% tags=["hide-input"]
diff_rows, paper_rows = [], []
for (name, origin), g in conditional.groupby(level=["table", "source"]):
    d = g.xs(1, level="message").iloc[0] - g.xs(0, level="message").iloc[0]
    for action, v in d.items():
        row = {"table": name, "action": action, "difference": v}
        if origin == "paper":
            paper_rows.append(row)
        else:
            diff_rows.append(row | {"scheme": scheme_of[origin]})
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

# %% [markdown]
# **Figure 6.** Tables 1 (the paper's agent 1, our agent 0, as receiver) and 2 (agent 2, our
# agent 1) as the difference between their rows: how much more likely each action is after
# hearing 1 than after hearing 0, in percentage points. Grey bars: the paper; dots: our
# committed runs (sampled evaluation), one per seed, coloured by update scheme. A seed whose
# dots mirror the paper's bars uses the other labelling; dots near zero mean the receiver ignores
# the bit.

# %% tags=["hide-input"]
PAPER_MI_STYLE = plots.level_style("the paper")
BIAS_STYLE = {"color": "0.45", "ls": ":", "lw": 1.6}


def mark_per_category(fig, levels: dict, style: dict, label: str) -> None:
    """A short horizontal line at ``levels[category]`` over each x category of ``fig``'s panels
    that has one, named ``label`` in the legend beside the last panel."""
    for ax in fig.axes:
        for i, tick in enumerate(ax.get_xticklabels()):
            if tick.get_text() in levels:
                ax.hlines(levels[tick.get_text()], i - 0.42, i + 0.42, zorder=4, **style)
    plots.add_to_legend(fig.axes[-1], [Line2D([], [], **style)], [label])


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

# %% [markdown]
# **Figure 7.** The mutual information between the message an agent hears and the action it
# takes, per committed Table 3 run (dots; sampled evaluation) and its mean with a 95% bootstrap
# interval over seeds (diamonds), per receiver and update scheme. Dashed over each receiver:
# the value the paper's table implies if both messages were heard equally often; dotted: three
# times the plug-in bias of the median run.

# %% tags=["remove-input"]
below = sum(int((g["MI bits"] < paper_mi[name]).sum()) for name, g in dependence.groupby("table"))
display(
    Markdown(
        f"The paper's own tables imply {paper_mi['Table 1']:.4f} bits (Table 1) and "
        f"{paper_mi['Table 2']:.4f} bits (Table 2), against the one bit a binary message could "
        f'carry: "clearly distinct" distributions are not an informative channel. Our '
        f"receivers' actions depend on what they hear by a median of "
        f"{dependence['MI bits'].median():.4f} bits (largest {dependence['MI bits'].max():.4f}) "
        f"over the {len(dependence)} (receiver, run) pairs, below the paper's in {below} of "
        f"them; {int((dependence['p'] < 0.01).sum())} have p < 0.01."
    )
)

# %% [markdown]
# ## 8. What the messages mean
#
# Tables 1 and 2 look at the receiver. The paper's hypothesis is about the sender:
#
# > The hypothesis is that agents can encode crucial information into the binary message. For
# > instance, '0' might emerge to mean "I am targeting the first goal," and '1' might mean
# > "I am targeting the second."
#
# This is the signalling side of [Lowe et al. 2019](references.md)'s distinction (does the
# message depend on what the speaker knows?), beside the listening side of Sections 6 and 7.
# `protocol.record_episodes` records per step the messages and actions and which goal each
# agent finally stood on; `protocol.message_information` computes the mutual information between
# the message an agent sends and its eventual goal (`goal slot`, as it sees it), where that goal
# lies seen from the teammate, its own action and its teammate's next action. First a
# calibration on scripted teams (`protocol.GoalAnnouncer`) that walk to the goals of a fixed
# convention and announce their goal slot, or flip a coin.

# %%
calib_cfg = experiments.spec("table3", "ldc", "6x6 FO", "rolling", 0, 1).config(budget)
calib = {}
for announce in (True, False):
    team = protocol.GoalAnnouncer(6, announce)
    trace = protocol.record_episodes(team, calib_cfg, budget.agent_eval_episodes, seed=7)
    info = protocol.message_information(trace).set_index(["sender", "target"])
    calib["announces its goal slot" if announce else "flips a coin"] = info["MI bits"]
display(pd.DataFrame(calib).unstack("sender").round(3))

# %% [markdown]
# The announcer's messages carry about one bit about the goal slot and, for agent 1, nothing
# about the goal's index in the state (its slots are shuffled by a bit it never sees); the coin
# flips carry nothing. Those are the two ends of the scale. Now every committed LDC run of
# Tables 3 and 4, each played for `budget.agent_eval_episodes` sampled episodes:

# %%
info_rows, first_rows = [], []
for r in ldc_runs:
    agent, cfg = load_run(ROOT / r.run_id)
    trace = protocol.record_episodes(agent, cfg, budget.agent_eval_episodes, seed=2024)
    meta = {
        "panel": PANEL[r.spec.experiment],
        "scheme": r.spec.scheme,
        "seed": r.spec.seed,
    }
    for first_only, rows in ((False, info_rows), (True, first_rows)):
        frame = protocol.message_information(trace, first_step_only=first_only)
        rows.extend({**meta, **row} for row in frame.to_dict("records"))
info_all, first_all = pd.DataFrame(info_rows), pd.DataFrame(first_rows)

# %% tags=["hide-input"]
SENDER_KEYS = ["panel", "scheme", "seed", "sender"]
mi_table = info_all.pivot_table(index=SENDER_KEYS, columns="target", values="MI bits", sort=False)
sender_h = info_all.groupby(SENDER_KEYS, sort=False)["H(message) bits"].first()
mi_table.insert(0, "H(message)", sender_h)
display(mi_table.style.format("{:.3f}"))

# %% [markdown]
# Each row is one sender: the entropy of its bits (at most 1; a constant bit has 0 and says
# nothing) and the mutual information between what it sends and each target, pooled over the
# steps. The plug-in bias, $(|M|-1)(|Y|-1) / (2 N \ln 2)$ bits for a target $Y$ and $N$ independent samples, is a
# column of `message_information`.

# %% tags=["hide-input"]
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
announcer_bits = calib["announces its goal slot"].xs("goal slot", level="target")
plots.add_to_legend(
    fig.axes[0],
    [Line2D([], [], ls="none")],  # the calibration, far off the scale
    [
        f"scripted announcer, goal slot:\n{announcer_bits.min():.2f}-"
        f"{announcer_bits.max():.2f} bits (off the scale)"
    ],
)
fig.axes[0].tick_params(axis="x", labelrotation=30)

# %% [markdown]
# **Figure 8.** How much the message an agent sends tells about its eventual goal (in its own
# view, by the state's numbering, and seen from its teammate), about its own actions and about
# its teammate's next action: one dot per sender and trained run (sampled episodes), and the
# mean with a 95% bootstrap interval, per table and update scheme. The dotted line over each
# target is three times the plug-in bias of the median sender. The scripted announcer's value
# on "goal slot" is in the legend; it lies far off the scale.

# %% tags=["remove-input"]
GOAL_TARGETS = [
    "goal slot",
    "goal side from teammate (horizontal)",
    "goal side from teammate (vertical)",
    "goal nearer to sender",
]
top = info_all[info_all["target"].isin(GOAL_TARGETS)].sort_values("MI bits").iloc[-1]
goal_mi = info_all.loc[info_all["target"] == "goal slot", "MI bits"]
own_mi = info_all.loc[info_all["target"] == "own action", "MI bits"]
strongest = info_all.loc[info_all["MI bits"].idxmax()]
clear = info_all["MI bits"] > 3 * info_all["plug-in bias bits"]
fs = first_all[first_all["target"] == "goal slot"]
display(
    Markdown(
        f"The announcer's messages carry {announcer_bits.min():.3f} to "
        f"{announcer_bits.max():.3f} bits about its goal slot. The {len(sender_h)} trained "
        f"senders send bits with a median entropy of {sender_h.median():.2f} bits (lowest "
        f"{sender_h.min():.2f}): they talk all the time. Yet their messages carry a median "
        f"{goal_mi.median():.4f} bits about the sender's goal slot (at most {goal_mi.max():.4f}), "
        f"and at most {top['MI bits']:.4f} bits about any aspect of its eventual goal we "
        f"measured; the first message of each episode (one sample per episode) tells a median "
        f"{fs['MI bits'].median():.4f} bits about the goal slot, with p < 0.01 for "
        f"{int((fs['p'] < 0.01).sum())} of {len(fs)} senders. The strongest dependence of all, "
        f"{strongest['MI bits']:.4f} bits, is on the sender's {strongest['target']} "
        f"({strongest['panel']}, {strongest['scheme']} seed {strongest['seed']}); the median "
        f"over senders about their own action is {own_mi.median():.4f} bits. "
        f"{int(clear.sum())} of the {len(info_all)} (sender, target) pairs exceed three times "
        f"their plug-in bias."
    )
)

# %% [markdown]
# A bit that names the sender's target would show as about one bit in the "goal slot" column,
# as for the announcer. A bit close to a fair coin that says nothing about the goal is babble:
# the weak dependence of Tables 1 and 2 is a message that drifts a little with what the sender
# does, picked up by a receiver that sees the same situation, not a plan put into words.
#
# ## What we found

# %% tags=["remove-input"]
plain_evals = evals[evals["ablate"] == "none"]
ldc_mean = plain_evals.groupby(["experiment", "mode"])["success_rate"].mean()
st_row, pg_row = measures.loc[ST], measures.loc[PG]
bullets = [
    f"* **Forced communication** ($3 \\times 3$, {budget.emergence_env_steps:,} steps, seed 0): "
    f"the straight-through team reaches {st_row['greedy']:.1%} greedy success ({verdict[ST]}), "
    f"{st_row['greedy, shuffled messages']:.1%} with another episode's messages; the paper's "
    f"policy-gradient channel {pg_row['greedy']:.1%} ({verdict[PG]}), the silent team "
    f"{measures.loc[SILENT, 'greedy']:.1%}, the random policy {random_success:.1%}.",
    f"* **Tables 3 and 4:** our LDC teams succeed in {ldc_mean[('table3', 'sampled')]:.1%} "
    f"(fully observable) and {ldc_mean[('table4', 'sampled')]:.1%} (vision 3) of the sampled "
    f"episodes, against the paper's {t3[('success_rate', 'messages')]:.1%} and "
    f"{t4[('success_rate', 'messages')]:.1%}; setting every message to 0 changes success by "
    f"{pts(gaps['mean gap (messages - ablated)'].min())} to "
    f"{pts(gaps['mean gap (messages - ablated)'].max())} points, {len(excl)} of "
    f"{len(gaps)} gaps with an interval that excludes zero.",
    f"* **No ablation hurts** ({len(hurt_pairs)} of {len(drops)} with an interval below zero), "
    f"and the team that talks does no better than the team that cannot: LDC minus no-comm "
    f"lies between {pts(ldc_gain.min())} and {pts(ldc_gain.max())} points.",
    f"* **The receivers barely listen:** their actions depend on what they hear by a median "
    f"{dependence['MI bits'].median():.4f} bits, below the paper's implied value in {below} of "
    f"{len(dependence)} runs.",
    f"* **The senders babble:** bits of median entropy {sender_h.median():.2f} bits carry a "
    f"median {goal_mi.median():.4f} bits about the sender's goal slot, where the announcer's "
    f"carry {announcer_bits.min():.2f}.",
    f"* **$\\beta$ is not the speaker's learning rate under Adam:** a tenfold $\\beta$ changes "
    f"the speaker head's step by a factor {ratio['speaker head: mean |Adam step|']:.3f}.",
]
display(Markdown("\n".join(bullets)))

# %% [markdown]
# **So what.** LDC's channel can carry a protocol, but the policy gradient finds one only slowly
# if at all, and on the paper's tasks, which each agent can solve alone, it does not need to:
# the paper's tables measure a message that says next to nothing.
#
# Next, Chapter 4 widens the channel (Table 6): more symbols, more tokens, and the paper's
# finding that only the narrowest channel converged.
#
# ## Exercises
#
# **Exercise 1 (relabelling).** Take the `protocol_counts` of one committed Table 3 run, swap its
# two message rows, and recompute the conditional table, the chi-square statistic and the
# mutual information. Which change, and why is this the reason Tables 1 and 2 cannot be compared
# cell by cell?

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The two rows of $P(a \mid m)$ swap; $\chi^2$, its p-value and $I(M; A)$ do not change, because
# both are sums over all cells that do not depend on the order of the rows. A team whose
# senders and receivers both flip the bit plays identically, so any seed may land on either
# labelling; only labelling-free quantities can be compared across seeds and with the paper.
#
# ```python
# counts = np.asarray(runs_paper["table3"][0].evaluation("sampled").protocol_counts[0])
# for table in (counts, counts[::-1]):
#     test = independence(table)
#     print(conditional_distribution(table)[:, PAPER_COLS].round(3),
#           round(test.chi2, 3), round(test.mutual_information_bits, 5))
# ```
#
# </details>

# %% [markdown]
# **Exercise 2 (which bits carry the goal?).** The straight-through team of Section 2 sends four
# bits per step. Record its greedy episodes (`play_episodes(..., greedy=True,
# record=("sent",))`) and compute, per speaker and per bit, the mutual information between the
# bit and the cell of the teammate's goal. Does each bit carry a share, or do a few carry it all?

# %% tags=["solution"]
st_run = runs["ldc-st"]
st_trace = play_episodes(
    st_run.agent, st_run.config, budget.agent_eval_episodes, greedy=True, record=("sent",)
)
bit_rows = []
for speaker in (0, 1):
    goal = st_trace.goals[st_trace.episode, 1 - speaker]  # the teammate's goal cell
    cell = goal[:, 0] * st_trace.grid_size + goal[:, 1]
    for bit in range(st_run.config.message_count):
        sent_bit = st_trace.sent[:, speaker, bit]
        bit_rows.append(
            {
                "speaker": speaker,
                "bit": bit,
                "H(bit)": protocol.entropy_bits(sent_bit),
                "I(bit; teammate's goal cell)": protocol.mutual_information(sent_bit, cell),
            }
        )
display(pd.DataFrame(bit_rows).set_index(["speaker", "bit"]))

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The table above answers it for this run. A bit can carry at most 1 bit about the cell, and
# the cell has about $\log_2 9 \approx 3.2$ bits, so a code that names every cell needs at least
# four bits to share the load; a bit whose entropy is near 0 is unused. Because the meaning of
# each bit is set by training, which bits carry the goal differs from seed to seed, and the four
# values need not add up to the information of the whole message (bits can be redundant, or
# informative only together).
#
# </details>

# %% [markdown]
# **Exercise 3 (what $\beta$ does).** Train LDC as in Section 4 but with `message_coef=0.0`, so
# that the speaker is never trained and keeps its random initial weights. Compare its success
# rate, with and without ablation, and the mutual information of its messages with its goal slot
# and its own action, against the agent trained with $\beta = 0.1$ in Section 4 (seed 0). What
# does the comparison say about where the messages' information comes from?

# %% tags=["solution"]
ex_spec = experiments.spec("table3", "ldc", "6x6 FO", "rolling", 0, budget.train_env_steps(6))
ex_agents = {0.1: live[0][1].agent}  # Section 4's seed 0
ex_agents[0.0] = train(
    dataclasses.replace(ex_spec.config(budget), message_coef=0.0), progress=False
).agent
ex_rows = []
for beta, ex_agent in sorted(ex_agents.items()):
    ex_cfg = dataclasses.replace(ex_spec.config(budget), message_coef=beta)
    episodes = protocol.record_episodes(ex_agent, ex_cfg, budget.agent_eval_episodes, seed=2024)
    ex_mi = protocol.message_information(episodes).groupby("target")["MI bits"].mean()
    ex_rows.append(
        {
            "beta": beta,
            **{
                f"success, {a}": evaluate(ex_agent, ex_cfg, budget.agent_eval_episodes, ablate=a)[
                    "success_rate"
                ]
                for a in ("none", "zero")
            },
            "MI goal slot": ex_mi["goal slot"],
            "MI own action": ex_mi["own action"],
        }
    )
display(pd.DataFrame(ex_rows).set_index("beta"))

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The information a message carries comes first from the trunk, not from training the speaker.
# An untrained speaker's logit is a fixed random projection of the trunk's features, which the
# actor and the critic are trained to make informative about the situation, so its bits follow
# the sender's situation and actions without any learned meaning, and Tables 1 and 2 would show
# a dependence for it too. The $\beta = 0$ row of the table above is that baseline of meaning
# without learning; what training the speaker adds is the difference between the two rows
# (at a classroom budget, one seed: a glimpse, to be read against the standard error of
# Section 4).
#
# </details>

# %% [markdown]
# **Exercise 4 (how big is "no dependence"?).** Draw $N$ independent fair bits and $N$
# independent uniform actions (5 values), and compute their plug-in mutual information for
# $N$ = 100, 1,000, 10,000 and 100,000, a few times each. Compare with
# $(2-1)(5-1)/(2N \ln 2)$. About how many independent samples would one need before the
# mutual information implied by the paper's Table 2 stands out from this floor?

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The estimate is never negative and averages close to $4 / (2 N \ln 2) \approx 2.9 / N$ bits.
# The floor equals the value Table 2 implies (printed in Section 7) at
# $N \approx 2.9 / I_{\text{Table 2}}$ samples, a few hundred, and is a third of it at three
# times that, so roughly a thousand independent samples are needed before Table 2's dependence
# stands out, and a clear separation needs several times more. Correlated steps within episodes
# count for less than independent samples, which is why the one-sample-per-episode test of
# Section 8 is the safer one.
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
