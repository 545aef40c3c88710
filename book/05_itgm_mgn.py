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
# # Chapter 5. Intention Communication: imagined trajectories and attention, equation by equation
#
# Chapters 3 and 4 let a message mean whatever the reward made of it. The paper's second
# approach, *Intention Communication* (its Section 5), builds the meaning in: before it speaks,
# an agent imagines its next few steps with a learned model, and the message is a summary of
# that imagined plan. The paper credits this design with its headline result (Table 5):
#
# > LDC achieves a 30.8% success rate in the $10 \times 10$ grid [...] In contrast, Intention
# > Communication achieves near-perfect success rates in both environments
#
# and explains it with three claims about what the parts do:
#
# > The ITGM serves as a compact, learned module to generate a plan. It combines a learned
# > latent world model with the agent's own policy to generate a short-term forecast.
#
# > This process allows the network to learn which future steps in its imagined plan are most
# > important for coordination (e.g., the final destination, a potential point of conflict).
#
# > The MGN's vector message, grounded in a trajectory, encodes richer information like
# > direction and destination.
#
# This chapter builds the agent from the paper's equations, line by line, then tests the three
# claims inside a trained agent. Chapter 6 compares the models on Table 5; here we open one up.

# %% [markdown]
# **Objectives.** After this chapter you can
#
# * write down Intention Communication's forward pass (encoder, ITGM rollout, MGN attention,
#   message heads) and check every shape against the module;
# * say where the message term's gradient goes, and why the straight-through estimator decides
#   whether it reaches the policy;
# * test whether a latent rollout is a world model, with linear probes, a planted control and a
#   counterfactual;
# * measure what a message carries (entropies, probes) and whether the teammate uses it (the
#   shuffle ablation and its positive control).

# %% tags=["hide-input"]
import dataclasses

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import EngFormatter, PercentFormatter
from torch.nn import functional as F

from plancomm import book, paper, plots, regression, source
from plancomm.a2c import a2c_loss, collect_rollout
from plancomm.agents.common import sample_categorical
from plancomm.analysis import gradients, probes
from plancomm.budgets import get_budget
from plancomm.evaluation import evaluate
from plancomm.experiments import registry
from plancomm.names import ACTION_NAMES, EVAL_MODE_FLAGS
from plancomm.records import mean_success
from plancomm.records import read as read_record
from plancomm.report import PROTOCOL_DROP, table5_cells
from plancomm.results import binned_curves, load_results, paper_results_dir
from plancomm.rollout import Runner, play_episodes
from plancomm.runio import load_run
from plancomm.scripted import RandomPolicy

torch.set_num_threads(1)
plots.set_style()
budget, paper_budget = get_budget(), get_budget("paper")
print(f"budget: {budget.name} ({budget.summary})")

# %% tags=["remove-input"]
display(Markdown(book.chapter_times("05_itgm_mgn")))

# %% [markdown]
# ## 1. The architecture
#
# Section 5 describes the agent in prose and equations, in a seven-step "full forward pass"
# (observation and heard message in; encoder; action; ITGM plan; MGN logits; sampled message;
# A2C end to end), but draws no figure. The design is closest to the *intention sharing* of
# [Kim et al. 2021](references.md), where each agent also rolls out its own imagined trajectory
# with a learned model and sends an attention summary of it. The learned latent model that
# imagines is the idea of latent world models such as Dreamer ([Hafner et al.
# 2020](references.md)) and of self-predictive representations, SPR ([Schwarzer et al.
# 2021](references.md)); unlike them, as Section 4 shows, nothing in this agent's loss asks the
# rollout to predict anything.
#
# > **Key equations.** For agent $i$ at step $t$, with $F$ stacked frames $o_t$ and the
# > teammate's message $m_{t-1}^{(j)}$:
# > $$z_t = \text{ReLU}(\mathbf{W}_{enc}[o_t \oplus \text{embed}(m_{t-1}^{(j)})] +
# > \mathbf{b}_{enc}), \qquad a_t \sim \pi_{act}(\cdot \mid z_t).$$
# > The ITGM imagines $H$ steps with the same policy head:
# > $$\tilde{a}_{t+k} \sim \pi_{act}(\cdot \mid z_{t+k}), \quad
# > z_{t+k+1} = \text{ReLU}(\mathbf{W}_{trans}[z_{t+k} \oplus \text{embed}(\tilde{a}_{t+k})]
# > + \mathbf{b}_{trans}), \quad \tau = \langle z_{t+1}, \dots, z_{t+H} \rangle.$$
# > The MGN attends over the plan ($N_{heads}$ heads of scaled dot-product attention, width
# > $D_{hidden}$), pools, and emits $N_{comp}$ categorical symbols:
# > $$\mathbf{Q}, \mathbf{K}, \mathbf{V} = \tau\mathbf{W}_Q, \tau\mathbf{W}_K, \tau\mathbf{W}_V,
# > \quad v_{pooled} = \text{mean}_{rows}\,\text{softmax}(\mathbf{Q}\mathbf{K}^\top /
# > \sqrt{D_{hidden}})\,\mathbf{V}, \quad
# > m_t^{(c)} \sim \text{softmax}(\mathbf{W}_{head}^{(c)} h_2 + b_{head}^{(c)}),$$
# > with $h_2$ two ReLU layers of $v_{pooled}$. The loss is A2C's, with the message term
# > $-\beta \hat{A}_t \sum_{c=1}^{N_{comp}} \log \pi_{msg}^{(c)}(m_t^{(c)})$.
# >
# > **Pseudocode.**
# > ```
# > for each step t and agent i:
# >     z = encoder(o_t (+) embed(m_{t-1}^(j)))
# >     a_t ~ pi_act(z)                          # the real action
# >     plan = []; zk = z
# >     for k in 0 .. H-1:                       # ITGM: imagine with the same policy
# >         a~ ~ pi_act(zk);  zk = ReLU(W_trans [zk (+) embed(a~)]);  plan.append(zk)
# >     A = softmax(Q K^T / sqrt(D)) with Q, K, V = plan W_Q, plan W_K, plan W_V
# >     v = mean over rows of (A V);  h2 = MLP(v)
# >     m_t^(c) ~ softmax(W_head^(c) h2) for c = 1 .. N_comp   # heard by j at t+1
# > update with the A2C loss + beta * message term, end to end
# > ```
# >
# > **Quick facts.** On-policy, discrete actions and symbols, trained end to end with A2C.
# > Table 7: $H = 3$, $N_{heads} = 1$, $N_{comp} = N_{sym} = 8$ (24 bits a message),
# > $\beta = 0.1$, hidden width 64. The message at $t$ comes from the same $z_t$ as the action,
# > so the teammate learns the intention at $t$ only at $t+1$. No loss term trains the ITGM to
# > forecast; no entropy bonus acts on the message policy.
#
# Our drawing, with Table 7's sizes:

# %% tags=["hide-input"]
fig = plots.plot_ic_architecture(
    horizon=paper.HYPERPARAMETERS["itgm_horizon"],
    n_comp=paper.HYPERPARAMETERS["message_components"],
    n_sym=paper.HYPERPARAMETERS["symbol_vocabulary"],
)

# %% [markdown]
# **Figure 1.** Intention Communication for agent $i$ at step $t$. The stacked observation
# frames and the embedded symbols heard from teammate $j$ (sent at $t-1$) enter a linear
# encoder with a ReLU, giving $z_t$. From $z_t$ the policy head $\pi_{act}$ picks the real
# action and the critic estimates the value. The ITGM unrolls $H$ imagined steps with
# $W_{trans}$, each fed an action sampled from the *same* $\pi_{act}$ (grey dashed arrows). The
# MGN attends over the plan $\tau$, pools it, and its heads give one categorical distribution
# per component; the sampled message reaches the teammate's encoder one step later (purple).
#
# ## 2. The agent we look at
#
# The reproduction trains every model of Table 5 at the paper budget (`Budget.table5_env_steps`,
# several seeds a cell, the corrected `rolling` learner of Chapter 2) and keeps the weights of
# seed 0. We open Intention Communication's seed-0 agent of the partially observable
# $10 \times 10$ row (goal order shuffled, trained from scratch).

# %%
spec = next(
    s
    for s in registry(paper_budget, ["table5"])
    if s.model == "ic"
    and s.setting == "10x10 PO vision 2"
    and s.seed == 0
    and s.shuffle_goals
    and s.warm_start is None
    and s.scheme == "rolling"
)
run_dir = paper_results_dir() / spec.run_id
agent, cfg = load_run(run_dir)  # the committed checkpoint and its configuration
agent.eval()
curves = pd.read_csv(run_dir / "metrics.csv")
committed = read_record(run_dir / "result.json")
print(spec.run_id, f"{int(curves['env_steps'].iloc[-1]):,} env steps")
print(f"parameters per agent: {sum(p[0].numel() for p in agent.parameters()):,}")

# %% tags=["hide-input"]
binned = binned_curves(curves.assign(run_id="ic", seed=0, setting="10x10"), bins=25)
paper_ic = paper.table5()[("10x10 PO vision 2", "ic")]
paper_length = next(
    s.env_steps for s in registry(paper_budget, ["table5_3M"]) if s.setting == spec.setting
)
random_success = play_episodes(
    RandomPolicy(0), cfg.env_config(), max(budget.eval_episodes, 8192), seed=0
).success_rate
fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
ax.plot(binned["env_steps"], binned["success_rate"], color=plots.MODEL_COLORS["ic"], lw=2)
ax.lines[-1].set_label(paper.MODEL_NAMES["ic"])
ax.legend()
plots.draw_levels(ax, {"the paper's Table 5": paper_ic, "random policy": random_success})
length = "3M steps, this book's first length"
ax.axvline(paper_length, zorder=1, **plots.level_style(length, "a training length"))
plots.add_to_legend(ax, plots.level_handles([length], {length: "a training length"}), [length])
ax.set(ylim=(-0.02, 1.05), xlabel="environment steps", ylabel="training success rate")
ax.set_title(f"{cfg.grid_size}x{cfg.grid_size}, vision {cfg.vision_range}, {cfg.scheme} scheme")
ax.yaxis.set_major_formatter(PercentFormatter(1.0))
ax.xaxis.set_major_formatter(EngFormatter(sep=""))

# %% [markdown]
# **Figure 2.** Training success rate of the agent this chapter opens (episodes finished during
# training, sampled actions and messages, averaged in 25 bins) against environment steps.
# Dashed: the paper's Table 5 value for Intention Communication on the partially observable
# $10 \times 10$ grid; dotted: the random policy on the same grid; the vertical line marks the
# 3M steps of the `table5_3M` runs, this book's first training length (the paper states none).
#
# How good is it? We evaluate it on fresh layouts with actions and messages sampled (as in
# training), greedy (the most likely of each), and with greedy actions but sampled messages
# (`greedy-actions`), with its messages and with three ablations that Section 8 explains.

# %%
n_eval = budget.agent_eval_episodes
CONDITIONS = [("sampled", "none"), ("greedy", "none"), ("greedy-actions", "none")]
CONDITIONS += [("sampled", "shuffle"), ("greedy", "shuffle"), ("greedy-actions", "shuffle")]
CONDITIONS += [("sampled", "zero"), ("sampled", "random")]
evals = {}
for mode, ablate in CONDITIONS:
    greedy, greedy_messages = EVAL_MODE_FLAGS[mode]
    evals[(mode, ablate)] = evaluate(
        agent, cfg, n_eval, greedy=greedy, greedy_messages=greedy_messages, ablate=ablate
    )
success = {key: ev["success_rate"] for key, ev in evals.items()}
print(
    f"success over {n_eval} episodes: sampled {success[('sampled', 'none')]:.1%}, greedy "
    f"{success[('greedy', 'none')]:.1%}; the paper reports {paper_ic:.1%}"
)

# %% [markdown]
# The probes below describe *this* agent: if it solves the task, they say how; if not, which
# of the paper's claims already fail inside it.
#
# ## 3. One observation through the model, equation by equation
#
# We play a few steps of one episode so that something has been heard, then push that moment's
# input through the modules by hand, each line beside the paper's equation. Inside the model
# every tensor is *agent-major*, `(2, N, ...)`: both agents are evaluated together, each with
# its own weights (`AgentLinear` holds one matrix per agent). Here $N = 1$ environment.

# %%
WALK_SEED, WALK_STEPS = 5, 3
runner = Runner(agent, cfg, num_envs=1, seed=WALK_SEED)
runner.reset()
for _ in range(WALK_STEPS):
    runner.step(autoreset=False)
stack, heard = runner.stack.buffer.clone(), runner.received()  # (N, 2, F*D), (N, 2, N_comp)
state = runner.core.state()[0].tolist()
print(f"step t = {WALK_STEPS}; true state (agent 0, agent 1, goal 0, goal 1): {state}")
print("heard:", heard[0].tolist())

# %% tags=["hide-input"]
fig = plots.plot_boards(
    [state], cfg.grid_size, [cfg.vision_range], titles=[f"the state at t = {WALK_STEPS}"]
)

# %% [markdown]
# **Figure 3.** The state whose observations we follow: agents blue (0) and red (1), goals
# green, each agent's vision window (Chebyshev radius 2) tinted in its colour.
#
# **Steps 1 and 2: the encoder.** "$z_{t}^{(i)} = \text{ReLU}(\mathbf{W}_{enc}[o_t^{(i)} \oplus
# \text{embed}(m_{t-1}^{(j)})] + \mathbf{b}_{enc})$", where the message "is first embedded and
# flattened into a fixed-length vector". The paper does not say how; each agent has a table of
# 8 symbols $\times$ 8 numbers, used for all eight components.

# %%
enc, pi_act, itgm, mgn = agent.encoder, agent.policy, agent.itgm, agent.mgn
g = torch.Generator().manual_seed(0)


def show(symbol: str, x: torch.Tensor, equation: str) -> None:
    """One line of the walk-through: the tensor's name, its shape and the paper's equation."""
    print(f"{symbol:<16} {tuple(x.shape)!s:<16} {equation}")


with torch.no_grad():
    o = stack.transpose(0, 1)  # (2, N, F*D): agent-major
    m_prev = heard.transpose(0, 1)  # (2, N, N_comp)
    show("o_t", o, "4 stacked frames of 11")
    show("m_{t-1}", m_prev, "8 symbols heard from the teammate")
    e_m = enc.embed(m_prev)  # embed(m_{t-1}^{(j)}), flattened
    show("embed(m)", e_m, "embed(m_{t-1}^(j)): 8 components x 8 numbers")
    x = torch.cat((o, e_m), dim=-1)  # o_t (+) embed(m_{t-1})
    z = torch.relu(enc.linear.major(x))  # z_t = ReLU(W_enc [...] + b_enc)
    show("z_t", z, "z_t = ReLU(W_enc [o_t (+) embed(m_{t-1}^(j))] + b_enc)")

# %% [markdown]
# **Step 3: the real action.** "$\pi_{act}(a_t^{(i)} | z_t^{(i)})$. An action $a_t^{(i)}$ is
# sampled." The paper does not say what $\pi_{act}$ is beyond a "policy head"; ours is one
# hidden layer of 64 and a linear layer to the five action logits.

# %%
with torch.no_grad():
    logits_a = pi_act(z)  # pi_act(. | z_t)
    a_t = sample_categorical(logits_a, g)  # a_t ~ pi_act(. | z_t)
    show("a_t", a_t, "a_t ~ pi_act(. | z_t)")
probs = torch.softmax(logits_a, -1)
for i in (0, 1):
    chances = zip(ACTION_NAMES, probs[i, 0], strict=True)
    print(f"agent {i}: " + ", ".join(f"{n} {p:.2f}" for n, p in chances))

# %% [markdown]
# **Step 4: the ITGM's latent rollout**, the equations of the box above. The imagined action
# is sampled, a discrete choice. To let the message loss reach $\pi_{act}$, as the paper's
# step 7 says it does, the action is embedded through a *straight-through* one-hot: forwards the
# sampled one-hot, backwards the gradient of the softmax (Section 4 checks it).

# %%
with torch.no_grad():
    plan, imagined, zk = [], [], z
    for k in range(itgm.horizon):
        a_k = sample_categorical(pi_act(zk), g)  # a~_{t+k} ~ pi_act(. | z_{t+k}): the same head
        emb_a = torch.bmm(F.one_hot(a_k, 5).float(), itgm.action_embedding)  # embed(a~_{t+k})
        zk = torch.relu(itgm.trans.major(torch.cat((zk, emb_a), -1)))  # z_{t+k+1}
        show(f"z_(t+{k + 1})", zk, f"ReLU(W_trans [z_(t+{k}) (+) embed(a~_(t+{k}))] + b_trans)")
        plan.append(zk)
        imagined.append(a_k)
    tau = torch.stack(plan, dim=2)  # tau = <z_{t+1}, ..., z_{t+H}>
    imagined = torch.stack(imagined, dim=-1)
    show("tau", tau, "tau = <z_(t+1), z_(t+2), z_(t+3)>")
for i in (0, 1):
    print(f"agent {i} imagines: " + " -> ".join(ACTION_NAMES[int(a)] for a in imagined[i, 0]))

# %% [markdown]
# **Step 5: the MGN.** "The sequence $\tau^{(i)}$ serves as the query, key, and value inputs:
# $\mathbf{Q} = \tau^{(i)}\mathbf{W}_Q, \mathbf{K} = \tau^{(i)}\mathbf{W}_K, \mathbf{V} =
# \tau^{(i)}\mathbf{W}_V$", with $N_{heads} = 1$ head (Table 7) and scaled dot-product weights
# $\text{softmax}(\mathbf{Q}\mathbf{K}^\top / \sqrt{D_{hidden}})$ (Vaswani et al., which the paper cites). Attention in a
# communication architecture is older: TarMAC ([Das et al. 2019](references.md)) attends over
# the *messages received*; the MGN attends over the sender's own plan. "This attention output
# is aggregated via mean pooling to produce a single vector $v_{pooled}$", passed through two
# ReLU layers $h_1, h_2$, and "$\text{logits}^{(k)} = \mathbf{W}_{head}^{(k)} h_2 +
# b_{head}^{(k)}$" for each token (the paper's $k$ is the book's $c = 1, \dots, N_{comp}$).

# %%
with torch.no_grad():
    q, k_, v = mgn.qkv.major(tau).chunk(3, dim=-1)  # Q = tau W_Q, K = tau W_K, V = tau W_V
    weights = torch.softmax(q @ k_.transpose(-1, -2) / q.shape[-1] ** 0.5, -1)
    show("attention", weights, "softmax(Q K^T / sqrt(D)): row i attends over plan steps j")
    pooled = (weights @ v).mean(dim=2)  # mean pooling over the plan
    show("v_pooled", pooled, "v_pooled = mean_i (softmax(Q K^T / sqrt(D)) V)_i")
    h2 = torch.relu(mgn.h2.major(torch.relu(mgn.h1.major(pooled))))  # h_1, then h_2
    logits_m = mgn.heads.major(h2).view(2, 1, mgn.n_comp, mgn.n_sym)  # logits^(c)
    show("logits^(c)", logits_m, "logits^(c) = W_head^(c) h_2 + b_head^(c), c = 1..8")
    m_t = sample_categorical(logits_m, g)  # one symbol per component
    show("m_t", m_t, "m_t^(c) ~ pi_msg^(c), heard by the teammate at t+1")
print("agent 0's attention weights:\n", weights[0, 0].numpy().round(3))
print("agent 0's message:", m_t[0, 0].tolist(), "| agent 1's:", m_t[1, 0].tolist())

# %% [markdown]
# The hand-written lines are the module's: replaying the same imagined actions through
# `IntentionAgent.forward` (team layout `(N, 2, ...)`) gives the same logits and weights.

# %%
with torch.no_grad():
    out = agent(stack, heard, replay=imagined.transpose(0, 1))
same = {
    "action logits": torch.allclose(out.action_logits, logits_a.transpose(0, 1), atol=1e-6),
    "message logits": torch.allclose(out.message_logits, logits_m.transpose(0, 1), atol=1e-6),
    "attention": torch.allclose(mgn.last_attention, weights, atol=1e-6),
}
assert all(same.values()), same
print(same)

# %% [markdown]
# ## 4. The message term of the loss, and where its gradient goes
#
# The paper's step 7:
#
# > Gradients from the $L_{\text{actor}}$ term (specifically the $A_t \sum_k \log
# > \pi_{msg}^{(k)}(m_t^{(k)})$ component) flow back to update the weights of the MGN, its
# > hidden layers, the ITGM's transition model ($\mathbf{W}_{trans}$), and the initial encoder
# > ($\mathbf{W}_{enc}$). The gradients from both the action ($A_t \log \pi_{act}(a_t)$) and
# > message terms also update the shared policy head $\pi_{act}$.
#
# `a2c_terms` computes the message term and `a2c_loss` weights it by $\beta$:

# %%
source.show("message-terms")  # in a2c_terms
source.show("message-loss")  # in a2c_loss

# %% [markdown]
# On one real batch (16 environments, 20 steps), autograd answers the question directly:
# the gradient of the message term (`gradients.message_term`, the tensor `a2c_loss` uses) with
# respect to each weight the paper names, with the straight-through estimator on (our default)
# and off (a plain sampled action). For scale, the last column is the whole A2C loss's.

# %%
grad_runner = Runner(agent, cfg, num_envs=16, seed=1)
grad_runner.reset()
batch = collect_rollout(grad_runner)
loss, parts, _ = a2c_loss(agent, batch, cfg)
params = dict(agent.named_parameters())
whole = torch.autograd.grad(
    loss, [params[p] for p in gradients.GRADIENT_TARGETS.values()], allow_unused=True
)
grad_table = pd.DataFrame(
    {
        "message term, straight-through": gradients.message_gradient_norms(agent, batch, cfg, True),
        "message term, none": gradients.message_gradient_norms(agent, batch, cfg, False),
        "whole A2C loss": {
            n: 0.0 if w is None else float(w.norm())
            for n, w in zip(gradients.GRADIENT_TARGETS, whole, strict=True)
        },
    }
)
grad_table.style.format("{:.2e}")

# %% tags=["remove-input"]
st, plain = grad_table.columns[:2]
reached = [n for n in grad_table.index if grad_table.loc[n, st] > 0]
pol = "pi_act output layer"
share = cfg.message_coef * grad_table.loc[pol, st] / grad_table.loc[pol, "whole A2C loss"]
display(
    Markdown(
        f"The message term's gradient reaches {', '.join(reached)}; it does not reach "
        f"{', '.join(n for n in grad_table.index if n not in reached)}. At the policy's output "
        f"layer it is {grad_table.loc[pol, st]:.2e} with straight-through and "
        f"{grad_table.loc[pol, plain]:.2e} without; $\\beta$ times it is {100 * share:.2g}% of "
        f"the whole loss's gradient there on this batch."
    )
)

# %% [markdown]
# So the paper's sentence holds in our implementation, with a condition it does not state:
# the gradient reaches $\pi_{act}$ only because the imagined actions are embedded with the
# straight-through estimator. The critic gets nothing from the message term either way.
#
# Note also what is *not* in the loss: nothing asks $z_{t+1}$ to resemble the state the agent
# actually reaches. Dreamer and SPR train their latent transition to predict the next latent
# (or observation); here the transition layer is trained only through the message term, to
# make messages that go with high advantages. The next section measures whether it became a
# world model anyway.
#
# ## 5. Is the ITGM a world model?
#
# The paper calls the ITGM "a learned latent world model" whose rollout is "a short-term
# forecast". A latent state is not a position, so we ask with a *linear probe*: record many
# steps of play, fit a ridge regression (`regression.fit_ridge`) from a latent vector to
# something in the world, and score it on *held-out episodes* (`regression.episode_split`). A
# position probe is scored by its R$^2$ and its accuracy, the share of steps whose prediction,
# rounded, is exactly the right cell. For each agent and horizon $k = 1, \dots, H$ we predict
# the agent's **actual** position $k$ steps later from four sources:
#
# * **imagined $z_{t+k}$**: the plan's $k$-th state, where a forecast would live;
# * **current $z_t$**: the same probe from the present (a forecast must beat it);
# * **imagined actions walked**: the plan's imagined actions applied to the true position on
#   the real grid, which separates "the policy knows where it goes" from "the transition knows";
# * **has not moved**: the position at $t$.
#
# `probes.record_ic_episodes` plays the agent with forward hooks on the encoder, the ITGM and
# the MGN. It switches off the learner's extra critic pass on a timed-out episode's last state
# (used only in training), so that the hooks keep the acting pass of every step.

# %%
record_cfg = dataclasses.replace(cfg, bootstrap_truncation=False)  # the acting pass only
trace = probes.record_ic_episodes(agent, record_cfg, n_eval, seed=2024)
test = regression.episode_split(trace.episode, test_fraction=0.3, seed=0)
plan_probe = probes.plan_position_probes(trace, test)
print(f"{trace.episodes} episodes, {trace.rows:,} steps, {int(test.sum()):,} held out")

# %% tags=["hide-input"]
SOURCES = ["imagined z_(t+k)", "current z_t", "imagined actions walked", "has not moved"]
bars = plan_probe[plan_probe["k"] > 0].assign(agent=lambda d: "agent " + d["agent"].astype(str))
fig = plots.plot_probe_bars(
    bars, x="k", hue="source", col="agent", xlabel="steps ahead k (position at t + k)"
)

# %% [markdown]
# **Figure 4.** Held-out accuracy of predicting each agent's real cell $k$ steps ahead, from the
# imagined state $z_{t+k}$ (a linear probe), from the present $z_t$ (the same probe), by walking
# the imagined actions on the real grid, and by assuming the agent stays put. One panel per
# agent; probes fitted on 70% of the recorded episodes and scored on the other 30%.

# %% tags=["remove-input"]
mean = plan_probe.groupby(["k", "source"])[["accuracy", "R2"]].mean()
h = probes.plan_horizon(trace)
acc = {s: [mean.loc[(k, s), "accuracy"] for k in range(1, h + 1)] for s in SOURCES}
imagined_beats_now = sum(a > b for a, b in zip(acc[SOURCES[0]], acc[SOURCES[1]], strict=True))
display(
    mean.unstack("source").style.format("{:.3f}"),
    Markdown(
        f"Mean of the two agents: the imagined $z_{{t+k}}$ beats the present $z_t$ at "
        f"{imagined_beats_now} of {h} horizons (at $k = {h}$, {acc[SOURCES[0]][-1]:.1%} against "
        f"{acc[SOURCES[1]][-1]:.1%} of cells right)."
    ),
)

# %% [markdown]
# Can the probe see a forecast at all? A control: copy the true future positions into two of
# the 64 coordinates of every imagined state (a perfect forecast, noise otherwise) and rerun
# the same probes. They must find it, at every $k$.

# %%
planted = dataclasses.replace(trace, steps={**trace.steps, "plan": trace.plan.copy()})
for k in range(1, h + 1):
    planted.plan[:, :, k - 1, :2] = probes.future_positions(trace, k)[0]
control = probes.plan_position_probes(planted, test)
control = control[control["source"] == "imagined z_(t+k)"]
print(
    f"planted forecast: accuracy {control['accuracy'].min():.1%} to {control['accuracy'].max():.1%}"
)

# %% [markdown]
# **A counterfactual.** A world model must put "up" above "down". For each held-out step we feed
# the agent's own ITGM the present $z_t$ with one imagined action repeated $k$ times
# (`probes.imagine_each_action`), decode the resulting $z_{t+k}$ with the probe fitted on real
# plans, and compare the decoded displacement with the one the same actions make on the grid.
# A world model gives a slope near 1 between the two; a transition that ignores its action, 0.

# %%
moves = probes.counterfactual_moves(agent, trace, test)
slopes = {}
for a, sub in moves.groupby("agent"):
    real = np.r_[sub["real d_row"], sub["real d_col"]]
    decoded = np.r_[sub["decoded d_row"], sub["decoded d_col"]]
    slopes[a] = float(np.polyfit(real, decoded, 1)[0])
print("slope of decoded on real displacement:", {a: round(s, 3) for a, s in slopes.items()})

# %% [markdown]
# How to read these numbers: the probe finds a forecast where there is one (the control), so
# where the imagined $z_{t+k}$ does *worse* than $z_t$ the rollout loses information about where
# the agent will be, and where the slope is near zero the transition does not move the agent
# when told to move. "Imagined actions walked" separates the two halves of the ITGM: the
# imagined actions come from the real policy and carry what it intends; the question is whether
# $W_{trans}$ turns them into a forecast.
#
# ## 6. What the attention attends to
#
# "This process allows the network to learn which future steps in its imagined plan are most
# important for coordination." The recorder kept the MGN's weights for every step: a
# $3 \times 3$ matrix per agent and step, row $i$ the weights with which plan step $z_{t+i}$
# attends over the steps $z_{t+j}$.

# %% tags=["hide-input"]
rng = np.random.default_rng(0)
picked = rng.choice(trace.rows, size=3, replace=False)
maps = [*probes.mean_attention(trace), *(trace.attention[r, 0] for r in picked)]
titles = ["agent 0, mean over steps", "agent 1, mean over steps"]
titles += [f"agent 0, episode {trace.episode[r]}, t = {trace.step[r]}" for r in picked]
fig = plots.plot_attention_maps(maps, titles, ncols=5)

# %% [markdown]
# **Figure 5.** The MGN's attention weights over the plan $\langle z_{t+1}, z_{t+2}, z_{t+3}
# \rangle$: the mean over every recorded step for each agent (left) and three single steps of
# agent 0 drawn at random. Rows: the query (the plan step attending); columns: the key (the plan
# step attended to). Uniform attention is $1/3$ everywhere.

# %% tags=["remove-input"]
w = trace.attention  # (N, 2, H, H)
favourite = w.argmax(-1)
sample = torch.as_tensor(trace.plan[rng.choice(trace.rows, size=min(2000, trace.rows))])
with torch.no_grad():  # the pre-softmax scores Q K^T / sqrt(D) of the recorded plans
    q_s, k_s, _ = agent.mgn.qkv.major(sample.transpose(0, 1)).chunk(3, dim=-1)
    scores = (q_s @ k_s.transpose(-1, -2) / q_s.shape[-1] ** 0.5).numpy()
spread = (scores.max(-1) - scores.min(-1)).mean(axis=(1, 2))
attention = pd.DataFrame(
    [
        {
            "agent": a,
            "row entropy (bits)": -(w[:, a] * np.log2(np.clip(w[:, a], 1e-12, 1))).sum(-1).mean(),
            "largest weight of a row": w[:, a].max(-1).mean(),
            "most attended step": f"z_(t+{np.bincount(favourite[:, a].ravel()).argmax() + 1})",
            "share of rows it wins": np.bincount(favourite[:, a].ravel()).max()
            / favourite[:, a].size,
            "score spread in a row": spread[a],
        }
        for a in (0, 1)
    ]
).set_index("agent")
steps = [trace.z] + [trace.plan[:, :, j] for j in range(h)]  # z_t, z_(t+1), ..., z_(t+H)
cos = np.array(
    [
        [
            ((u * v).sum(-1) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1))).mean()
            for v in steps
        ]
        for u in steps
    ]
)
plan_cos = cos[1:, 1:][np.triu_indices(h, 1)]
display(attention.style.format(precision=3).format({"share of rows it wins": "{:.1%}"}))
display(
    Markdown(
        " ".join(
            f"Agent {a}'s largest weight averages **{attention.loc[a, 'largest weight of a row']:.3f}**"
            f" (uniform: {1 / h:.3f}) and goes to {attention.loc[a, 'most attended step']} in "
            f"{attention.loc[a, 'share of rows it wins']:.1%} of rows."
            for a in (0, 1)
        )
        + f" The plan's states are close to each other (cosine {plan_cos.min():.3f} to "
        f"{plan_cos.max():.3f}) and far from the present state (cosine {cos[0, 1:].min():.3f} "
        f"to {cos[0, 1:].max():.3f})."
    )
)

# %% [markdown]
# The largest weight of a row is $1/3$ for uniform attention, which reduces the MGN to mean
# pooling, and 1 for attention on a single step, which makes the message a function of that
# step alone. The score spread is the difference between the largest and smallest pre-softmax
# score in a row: a softmax turns a score difference $d$ into a weight ratio $e^d$. Whether a
# step the attention singles out reaches the teammate is a question for the message itself.
#
# ## 7. How the channel is used
#
# A message is eight symbols from eight, 24 bits at most. For each sender and component we
# count the symbols sent, and compute two entropies from the message policy: $H(M^{(c)})$, of
# the symbol sent over all recorded steps, and $H(M^{(c)} \mid \tau)$, the mean entropy of the
# policy at a step. Their difference, $I(M^{(c)}; \tau)$, is how much the component tells about
# the plan and, since the message depends on the world only through the plan, an upper bound on
# what any probe of Section 8 can find in it.

# %%
freq, channel = probes.message_statistics(trace)
totals = channel.groupby("sender")[["H(M) bits", "H(M | plan) bits", "I(M; plan) bits"]].sum()
fig = plots.plot_message_usage(freq, channel)

# %% [markdown]
# **Figure 6.** How often each symbol (columns) is sent in each of the eight message components
# (rows), per sender, in percent of the recorded steps (sampled messages). Where some
# component's entropy is above 0.001 bits, a last panel shows per component $H(M^{(c)})$ (light
# bars) and $H(M^{(c)} \mid \tau)$ (dark bars); a channel whose every entropy is 0 gets no such
# panel.

# %% tags=["remove-input"]
greedy_trace = probes.record_ic_episodes(agent, record_cfg, n_eval, seed=2024, greedy=True)
distinct = {
    a: (len(np.unique(trace.sent[:, a], axis=0)), len(np.unique(greedy_trace.sent[:, a], axis=0)))
    for a in (0, 1)
}
display(totals.style.format("{:.4f}"))
display(
    Markdown(
        " ".join(
            f"Sender {a}: $H(M)$ summed over components {totals.loc[a, 'H(M) bits']:.2f} of 24 "
            f"bits, $I(M; \\tau)$ {totals.loc[a, 'I(M; plan) bits']:.4f} bits; "
            f"{distinct[a][0]:,} distinct message(s) sampled and {distinct[a][1]:,} greedy in "
            f"{greedy_trace.rows:,} steps."
            for a in (0, 1)
        )
        + " A message that is the same at every step tells the teammate nothing."
    )
)

# %% [markdown]
# A high $H(M)$ with an equally high $H(M \mid \tau)$ is a channel full of noise; an $H(M)$ of
# zero is a sender that says the same thing at every step. The paper gives the message policy no
# entropy bonus, so nothing but the message term, scaled by $\beta$, moves it from where it
# starts.
#
# ## 8. What the messages say, and whether the teammate needs them
#
# "The MGN's vector message, grounded in a trajectory, encodes richer information like
# direction and destination." We probe the sent message (one-hot, 8 components $\times$ 8
# symbols) for what a teammate would want to know: each goal's position when the sender sees
# it (**destination**), the sender's own position now and at $t+3$, and its action at $t$ and
# $t+1$ (**direction**). Two references: the *best constant answer* (the most frequent training
# value, or the rounded mean cell), which any informative probe beats, and the same probe from
# the sender's own $z_t$, what a message *could* have said.

# %%
said = probes.message_probes(trace, test)
said["best constant"] = said[["majority", "mean cell"]].max(axis=1)
over_constant = said["from message"] - said["best constant"]
print(
    f"largest gain of a message probe over the best constant: {100 * over_constant.max():+.1f} points"
)

# %% tags=["hide-input"]
SHORT = {"goal_a position (when seen)": "goal_a cell", "goal_b position (when seen)": "goal_b cell"}
SHORT |= {"own position at t": "own cell t", f"own position at t+{h}": f"own cell t+{h}"}
SHORT |= {"own action at t": "action t", "own action at t+1": "action t+1"}
long = said.melt(
    id_vars=["sender", "target"],
    value_vars=["from message", "from z_t", "best constant"],
    var_name="source",
    value_name="accuracy",
)
long = long.assign(
    target=long["target"].map(SHORT), sender="sender: agent " + long["sender"].astype(str)
)
fig = plots.plot_probe_bars(
    long, x="target", hue="source", col="sender", xlabel="what is predicted", panel_inches=6.0
)

# %% [markdown]
# **Figure 7.** Held-out accuracy of linear probes from the sent message and from the sender's
# own $z_t$, against the best constant answer, for the goals the sender sees, its own cell at
# $t$ and $t+3$, and its action at $t$ and $t+1$. One panel per sender.
#
# **Does the teammate need them?** A probe says what a message *contains*; only an intervention
# says whether the receiver *uses* it. The `shuffle` ablation gives each agent the message sent
# at the same step in *another* episode: real messages about the wrong situation. The constant
# `zero` and uniformly `random` symbols are there for comparison (Chapter 3). All conditions
# are played on the same layouts.

# %% tags=["remove-input"]
abl = pd.DataFrame(
    [
        {
            "mode": mode,
            "ablation": ablate,
            "success": success[(mode, ablate)],
            "minus no ablation (points)": 100 * (success[(mode, ablate)] - success[(mode, "none")]),
        }
        for mode, ablate in CONDITIONS
    ]
).set_index(["mode", "ablation"])
display(abl.style.format({"success": "{:.1%}", "minus no ablation (points)": "{:+.1f}"}))
p = success[("sampled", "none")]
se = 100 * np.sqrt(max(p * (1 - p), 1e-12) / n_eval)
shuffle_gap = 100 * (success[("sampled", "shuffle")] - p)
committed_gap = 100 * (committed.success("sampled", "shuffle") - committed.success("sampled"))
display(
    Markdown(
        f"The shuffle changes sampled success by {shuffle_gap:+.1f} points (standard error of "
        f"one rate: {se:.2f} points); over the run's own "
        f"{committed.evaluation('sampled').episodes:,} evaluation episodes at the paper "
        f"budget, by {committed_gap:+.1f} points."
    )
)

# %% [markdown]
# A gap near zero can mean two things: the receiver ignores what it hears, or the ablation
# cannot see a dependence that is there. Table 5's forced-communication row is the control:
# there each agent sees only its teammate's goal, so a team that succeeds must use this
# episode's messages. The same model's committed runs of that row, and how many of them lose
# `report.PROTOCOL_DROP` or more of sampled success to another episode's messages:

# %% tags=["remove-input"]
forced_of = {
    m: list(c.runs)
    for (row, m), c in table5_cells(
        load_results(paper_results_dir(), "table5"), paper_budget
    ).items()
    if row.setting == "10x10 PO vision 2 forced"
}


forced = forced_of["ic"]
forced_formed = sum(
    r.success("sampled") - r.success("sampled", "shuffle") >= PROTOCOL_DROP for r in forced
)
display(
    Markdown(
        f"On the forced row the model succeeds in {mean_success(forced, 'sampled'):.1%} of "
        f"episodes with sampled actions ({len(forced)} seeds), beside "
        f"{mean_success(forced_of['nocomm'], 'sampled'):.1%} for the silent team; "
        f"{forced_formed} of its {len(forced)} seeds lose {100 * PROTOCOL_DROP:.0f} points or "
        f"more of sampled success to the shuffle. Where that count is 0 the model has not "
        f"learned to talk there either, and this control cannot show that the ablation would "
        f"register a dependence; Chapter 8 shows it does, on a scripted announcer and on senders "
        f"trained through a gradient channel."
    )
)

# %% [markdown]
# Each of the paper's three claims can fail on its own, and none is needed for the agent to
# succeed: a team can solve the task through its policy alone, which is what the
# no-communication baseline tests. Chapter 6 puts the models side by side on Table 5, with all
# seeds, the rows beyond the paper's cells, and the scripted floor and ceiling.
#
# ## What we found

# %% tags=["remove-input"]
display(
    Markdown(
        "\n".join(
            [
                f"* **How well it does.** The seed-0 agent of Table 5's $10 \\times 10$ "
                f"row succeeds in {success[('sampled', 'none')]:.1%} of episodes sampled and "
                f"{success[('greedy', 'none')]:.1%} greedy; the paper reports {paper_ic:.1%}.",
                f"* **Is the ITGM a world model?** The probe from the imagined $z_{{t+k}}$ "
                f"beats the present $z_t$ at {imagined_beats_now} of {h} horizons (a planted "
                f"forecast is found with {control['accuracy'].min():.1%} accuracy or more); the "
                f"counterfactual slopes are "
                + " and ".join(f"{v:+.2f}" for v in slopes.values())
                + ", where a world model gives about 1.",
                f"* **Does the attention select a step?** The largest weight of a row averages "
                f"{attention['largest weight of a row'].iloc[0]:.3f} and "
                f"{attention['largest weight of a row'].iloc[1]:.3f} for the two agents "
                f"(uniform: {1 / h:.3f}).",
                f"* **What does the channel carry?** $I(M; \\tau)$ summed over components "
                f"is {totals['I(M; plan) bits'].iloc[0]:.4f} and "
                f"{totals['I(M; plan) bits'].iloc[1]:.4f} bits of 24; greedy senders use "
                f"{distinct[0][1]:,} and {distinct[1][1]:,} distinct message(s).",
                f"* **Does the teammate use it?** The best message probe beats the best "
                f"constant by {100 * over_constant.max():+.1f} points; the shuffle changes "
                f"sampled success by {shuffle_gap:+.1f} points here and {committed_gap:+.1f} "
                f"at the paper budget; {forced_formed} of {len(forced)} forced-row seeds "
                f"depend on their messages.",
            ]
        )
    )
)

# %% [markdown]
# **So what.** Inside the agent that reaches the paper's number, the rollout forecasts no
# better than the present state and the message does not vary with the plan, so its success
# is the policy's: Table 5's result cannot be read as evidence that communicating plans is
# what makes it work.
#
# ## Exercises
#
# **Exercise 1 (the straight-through estimator).** Section 4 took the message term's gradient
# on one batch with the straight-through estimator on and off. Without it, which weights stop
# receiving the message term's gradient, which still receive it, and why does the critic
# receive it in neither case? If you trained with `straight_through=False`, which part of each
# update would change, and by how much on Section 4's batch?

# %% tags=["solution"]
lost = [n for n in grad_table.index if grad_table.loc[n, st] > 0 and grad_table.loc[n, plain] == 0]
kept = [n for n in grad_table.index if grad_table.loc[n, plain] > 0]
print("lose the message term's gradient without straight-through:", lost)
print("keep it:", kept)
for n in lost:
    ratio = cfg.message_coef * grad_table.loc[n, st] / grad_table.loc[n, "whole A2C loss"]
    print(f"{n}: beta x message term / whole loss = {100 * ratio:.2g}% of its gradient")

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# Only the policy head $\pi_{act}$ loses it, its hidden and its output layer (the first list
# printed). Without the estimator the imagined action enters the transition as a sampled
# one-hot, a constant with respect to $\pi_{act}$'s logits, so the path from the message back to
# $\pi_{act}$ is cut. Every other weight on the message's path keeps its gradient (the second
# list): the plan's states are differentiable functions of $z_t$ (so of $\mathbf{W}_{enc}$ and
# the received-message table) and of the embedded actions, through $\mathbf{W}_{trans}$ and the
# MGN. The critic gets nothing either way: the message's log-probability does not depend on the
# value head, and the advantage that multiplies it is detached. So training without the
# estimator changes only $\pi_{act}$'s update, by the message term's share of its gradient,
# the percentages printed: on this batch a vanishing part of the policy's update.
#
# </details>
#
# **Exercise 2 (the latent against its input).** The encoder is one linear layer and a ReLU of
# the stacked observations. Fit the position probe of Section 5 from the newest observation
# frame (`trace.obs`, 11 numbers) instead of $z_t$, for $k = 0$ and $k = 1$. Does the latent
# state know more about the present position than the observation it was computed from?

# %% tags=["solution"]
for k in (0, 1):
    target, valid = probes.future_positions(trace, k)
    for a in (0, 1):
        for name, x in (("observation", trace.obs[:, a]), ("z_t", trace.z[:, a])):
            s = regression.probe_cells(x[valid], target[valid, a], test[valid], cfg.grid_size)
            print(f"k={k} agent {a} {name:<12} accuracy {s['accuracy']:.1%}  R2 {s['R2']:.3f}")

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# No: the observation holds the agent's own position exactly (scaled by $1/(X-1)$), so the
# probe from it is exact at $k = 0$, while the probe from $z_t$ falls short; the shortfall is
# information the encoder's ReLU discarded or mixed non-linearly. At $k = 1$ neither source
# knows the action about to be taken, and both probes fall towards "has not moved".
#
# </details>
#
# **Exercise 3 (the receiver's side).** Probe the other end: from the message an agent
# *receives* (`trace.received`, one-hot) to its own action at the same step, against the
# majority answer and against the same probe from its own $z_t$. Compare with the shuffle
# ablation of Section 8.

# %% tags=["solution"]
heard_rows = trace.step > 0  # at the first step nothing has been heard yet
for a in (0, 1):
    x = regression.one_hot(trace.received[heard_rows, a], 8)
    y_a, test_a = trace.actions[heard_rows, a], test[heard_rows]
    s = regression.probe_classes(x, y_a, test_a, 5)
    z_s = regression.probe_classes(trace.z[heard_rows, a], y_a, test_a, 5)
    print(
        f"agent {a}: from what it hears {s['accuracy']:.1%}, majority {s['majority']:.1%}, "
        f"from its own z_t {z_s['accuracy']:.1%}"
    )

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# A probe from the received message that beats the majority answer shows a statistical
# dependence between what an agent hears and what it does; it can come from the situation both
# agents share, without any influence, which is why the shuffle ablation, an intervention, is
# the test of influence. Here the printed accuracies answer it: where the sender's messages do
# not vary (Section 7), the probe from what is heard can do no better than the majority answer,
# while the receiver's own $z_t$ does far better. Whatever drives the receiver's actions, it is
# not what it hears, as the shuffle's gap of about zero says too.
#
# </details>
#
# **Exercise 4 (what would make it a world model?).** Propose one extra loss term that would
# make the ITGM forecast, using only quantities the training batch already has, and say what
# the probes of Section 5 should then show.

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# Replay the *real* action $a_t$ through the transition layer, $\hat z_{t+1} =
# \text{ReLU}(\mathbf{W}_{trans}[z_t \oplus \text{embed}(a_t)] + \mathbf{b}_{trans})$, and ask
# it to match the encoder's state at the next step, with the target's gradient stopped:
# $L_{wm} = \lVert \hat z_{t+1} - \text{sg}(z_{t+1}) \rVert^2$, the latent self-prediction
# loss of SPR ([Schwarzer et al. 2021](references.md)) or the latent dynamics of Dreamer
# ([Hafner et al. 2020](references.md)), applied to one step. With it, the probe from the
# imagined $z_{t+1}$ should approach the probe from the real $z_{t+1}$, that is, beat the
# present $z_t$, and the counterfactual slope should rise towards 1. The paper's Section 5 has
# no such term.
#
# </details>
