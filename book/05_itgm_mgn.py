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
# that imagined plan. The paper credits this design with its headline result (Table 5, the
# partially observable grids):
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
# This chapter builds the agent from the paper's equations, line by line, and then tests those
# three claims on a trained agent. Chapter 6 compares the models on Table 5; here we open one
# agent up. The plan:
#
# 1. the architecture in one picture (the paper draws none);
# 2. the agent we look at: the committed paper-budget checkpoint, or one trained live;
# 3. one real observation through the model, equation by equation, with every shape;
# 4. the message term of the loss, and where its gradient goes;
# 5. is the ITGM a world model? Linear probes of the imagined states;
# 6. what the attention attends to;
# 7. how the channel is used: symbol frequencies and entropies;
# 8. what the messages say, and whether the teammate needs them;
# 9. what it means for Table 5; what we found; exercises.
#
# The model is `plancomm.agents.IntentionAgent` (`plancomm/agents/intention.py`); the analysis
# tools of Sections 5 to 8 live in `plancomm.analysis.probes`, the generic ridge probes they use
# in `plancomm.regression`. The chapter reads the compute budget from
# `PLANCOMM_BUDGET` (default `quick`).

# %%
import dataclasses
import json

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import EngFormatter, PercentFormatter
from torch.nn import functional as F

from plancomm import paper, plots, regression, source
from plancomm.a2c import a2c_loss, collect_rollout, train
from plancomm.agents.common import sample_categorical
from plancomm.analysis import probes
from plancomm.budgets import get_budget
from plancomm.evaluation import evaluate
from plancomm.experiments import keeps_checkpoint, registry
from plancomm.names import ACTION_NAMES, EVAL_MODE_FLAGS
from plancomm.report import PROTOCOL_DROP, table5_cells
from plancomm.results import binned_curves, load_results, paper_results_dir
from plancomm.rollout import Runner, play_episodes
from plancomm.runio import load_run
from plancomm.scripted import RandomPolicy

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")
print(
    f"live training if needed: {budget.table5_env_steps:,} env steps (Table 5's length at "
    f"this budget); "
    f"{budget.agent_eval_episodes} episodes per evaluation and per recording"
)

# %% [markdown]
# ## 1. The architecture in one picture
#
# Section 5 describes the agent in prose and equations but has no figure (the paper's one
# architecture figure, Figure 2, is LDC's, and its `\includegraphics` is empty). We draw it in
# the style of Chapter 3's LDC figure, from the paper's seven-step "full forward pass":
#
# > 1. The agent receives its observation $o_t^{(i)}$ and the previous message from its
# >    teammate, $m_{t-1}^{(j)}$.
# > 2. These inputs are encoded to produce the initial latent state $z_t^{(i)}$.
# > 3. (Action Branch) The agent's policy head computes the real action distribution using
# >    this initial state: $\pi_{act}(a_t^{(i)} | z_t^{(i)})$. An action $a_t^{(i)}$ is sampled.
# > 4. (Plan/Message Branch) In parallel, the ITGM uses $z_t^{(i)}$ as its starting point to
# >    generate the plan $\tau^{(i)} = \langle z_{t+1}^{(i)}, \dots, z_{t+H}^{(i)} \rangle$. This
# >    rollout process re-uses the same policy head $\pi_{act}$ to sample hypothetical future
# >    actions $\tilde{a}_{t+k}$ at each step of the simulation.
# > 5. The MGN processes the resulting plan $\tau^{(i)}$ to output the $N_{comp} \times
# >    N_{sym}$ logits for the $N_{comp}$ message distributions $\pi_{msg}^{(k)}$.
# > 6. A message $m_t^{(i)} = \langle m_t^{(1)}, \dots, m_t^{(N_{comp})} \rangle$ is sampled by
# >    taking one symbol from each of the $N_{comp}$ categorical distributions. This composite
# >    message vector is broadcast to its teammate for use at step $t+1$.
# > 7. The entire model is trained end-to-end using the A2C loss function. [...]

# %%
fig = plots.plot_ic_architecture(
    horizon=paper.HYPERPARAMETERS["itgm_horizon"],
    n_comp=paper.HYPERPARAMETERS["message_components"],
    n_sym=paper.HYPERPARAMETERS["symbol_vocabulary"],
)

# %% [markdown]
# **Figure 1.** Our drawing of Intention Communication for agent $i$ at step $t$ (Section 5 of
# the paper; it has no figure of its own). The last four observation frames and the embedded
# symbols heard from teammate $j$ (sent at $t-1$) enter a linear encoder with a ReLU, giving
# $z_t$. From $z_t$ the policy head $\pi_{act}$ picks the real action and the critic estimates
# the value. The ITGM unrolls $H = 3$ imagined steps with its transition layer $W_{trans}$,
# each fed an action sampled from the *same* $\pi_{act}$ (grey dashed arrows). The MGN attends
# over the plan $\tau$, pools it, and its eight heads give eight categorical distributions over
# eight symbols; the sampled message reaches the teammate's encoder one step later (purple).
#
# The drawing makes one thing plain that the prose does not: the message at step $t$ comes from
# the same $z_t$ as the action, so the teammate learns what agent $i$ *intended* at $t$ only
# at $t+1$, after the move was made. What the message can add is what $i$ will do *next*,
# which is exactly what the plan is supposed to be.
#
# Table 7's architectural settings, as the package stores them:

# %%
print(
    {
        k: paper.HYPERPARAMETERS[k]
        for k in (
            "hidden_dim",
            "frame_stack",
            "itgm_horizon",
            "attention_heads",
            "message_components",
            "symbol_vocabulary",
            "message_coef",
        )
    }
)

# %% [markdown]
# ## 2. The agent we look at
#
# The reproduction trains every model for Table 5 at the paper budget for a length chosen
# from learning curves (`Budget.table5_env_steps`, where the curves have flattened), several
# seeds per cell, with the corrected learner of Chapter 2 (the `rolling` scheme: a time-out
# bootstrapped from the critic, a constant learning rate), and keeps the weights of seed 0.
# This chapter opens Intention Communication's seed-0 agent of Table 5's $10 \times 10$ row
# (goal order shuffled, trained from scratch) if its checkpoint is committed; otherwise it
# trains the same configuration live, at Table 5's length of this run's budget. Either way the
# configuration is the registry's (`experiments.registry(budget, ["table5"])`), printed below
# with the numbers that describe it.

# %%
paper_budget = get_budget("paper")


def table5_ic_spec(b, seeds=None):
    """Intention Communication's seed-0 run of Table 5's 10 x 10 row at budget ``b``."""
    return next(
        s
        for s in registry(b, ["table5"], seeds=seeds)
        if s.model == "ic"
        and s.setting == "10x10 PO vision 2"
        and s.seed == 0
        and s.scheme == "rolling"
        and s.shuffle_goals
        and s.warm_start is None
    )


paper_spec = table5_ic_spec(paper_budget)
assert keeps_checkpoint(paper_spec), f"{paper_spec.run_id} does not keep its weights"
run_dir = paper_results_dir() / paper_spec.run_id
committed = (run_dir / "checkpoint.pt").is_file()
if committed:
    agent, cfg = load_run(run_dir)
    curves = pd.read_csv(run_dir / "metrics.csv")
    result_json = run_dir / "result.json"
    committed_evals = (
        json.loads(result_json.read_text())["evaluations"] if (result_json.is_file()) else {}
    )
    SOURCE = (
        f"the committed paper-budget checkpoint {paper_spec.run_id} "
        f"({int(curves['env_steps'].iloc[-1]):,} env steps)"
    )
else:
    live_spec = table5_ic_spec(budget, seeds=1)
    trained = train(live_spec.config(budget))
    agent, cfg = trained.agent, trained.config
    curves = pd.DataFrame(trained.metrics)
    committed_evals = {}
    SOURCE = (
        f"an agent trained live at the {budget.name} budget "
        f"({cfg.total_env_steps:,} env steps, {trained.wall_s:.0f} s), because "
        f"{paper_spec.run_id} has no committed checkpoint yet (it is made by `python -m "
        f"plancomm reproduce --budget paper --only table5 --jobs 2 --out data/results/"
        f"paper`)"
    )
agent.eval()
print("this chapter looks at", SOURCE)
cell = [
    r
    for r in load_results(paper_results_dir(), "table5")
    if r["run_id"].rsplit("/", 1)[0] == paper_spec.run_id.rsplit("/", 1)[0]
]
learner = (
    "the corrected learner (time-outs bootstrapped, constant learning rate)"
    if cfg.bootstrap_truncation and cfg.lr_schedule == "constant"
    else f"time-outs bootstrapped: {cfg.bootstrap_truncation}, learning-rate schedule "
    f"{cfg.lr_schedule!r}"
)
display(
    Markdown(
        f"At the paper budget Table 5 trains each run for {paper_budget.table5_env_steps:,} "
        f"environment steps, {paper_budget.seeds} seeds per cell; {len(cell)} of the "
        f"{paper_budget.seeds} seeds of this cell {'is' if len(cell) == 1 else 'are'} committed. "
        f"The agent opened here was trained "
        f"with {learner}, scheme `{cfg.scheme}`, for {cfg.total_env_steps:,} steps."
    )
)
print(
    f"grid {cfg.grid_size}x{cfg.grid_size}, vision {cfg.vision_range}, scheme {cfg.scheme}, "
    f"{cfg.num_envs} environments, lr {cfg.lr:g}, straight-through {cfg.straight_through}"
)
per_agent = sum(p[0].numel() for p in agent.parameters())
print(f"parameters per agent: {per_agent:,}")

# %%
curves = curves.assign(
    run_id="ic",
    seed=0,
    setting=f"{cfg.grid_size}x{cfg.grid_size} PO vision {cfg.vision_range}",
    scheme=cfg.scheme,
)
binned = binned_curves(curves, bins=25, by=("setting", "scheme"))
paper_ic = paper.table5()[("10x10 PO vision 2", "ic")]
table5_steps = paper_budget.table5_env_steps  # where Table 5's training ends
paper_length = next(
    s.env_steps for s in registry(paper_budget, ["table5_3M"]) if s.setting == paper_spec.setting
)  # the paper-length runs (table5_3M)
random_success = play_episodes(
    RandomPolicy(0), cfg.env_config(), max(budget.eval_episodes, 8192), seed=0
).success_rate
fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
ax.plot(
    binned["env_steps"],
    binned["success_rate"],
    color=plots.MODEL_COLORS["ic"],
    lw=2,
    label=paper.MODEL_NAMES["ic"],
)
for y, label, ls in (
    (paper_ic, "the paper's Table 5", "--"),
    (random_success, "random policy", ":"),
):
    ax.axhline(y, color="0.3", ls=ls, lw=1.2, label=label)  # named in the legend, off the data
for x, label, ls in (
    (paper_length, "end of the paper-length runs", (0, (1, 3))),
    (table5_steps, "end of Table 5's training", "-."),
):
    if binned["env_steps"].max() >= 0.98 * x:
        ax.axvline(x, color="0.15", ls=ls, lw=1.2, label=label)
ax.set(
    ylim=(-0.02, 1.05),
    xlabel="environment steps",
    ylabel="training success rate",
    title=f"{binned['setting'].iloc[0]}, {cfg.scheme} scheme",
)
ax.yaxis.set_major_formatter(PercentFormatter(1.0))
ax.xaxis.set_major_formatter(EngFormatter(sep=""))
ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
plt.show()

# %% [markdown]
# **Figure 2.** Training success rate of the agent this chapter looks at, against environment
# steps (episodes finished during training, with sampled actions and messages, averaged in 25
# bins). Dashed: the paper's Table 5 success rate for Intention Communication on the partially
# observable $10 \times 10$ grid; dotted: the random policy on the same grid. Vertical lines,
# where the run reaches them: dash-dotted, where Table 5's training ends
# (`Budget.table5_env_steps`); finely dotted, where the paper-length runs of the `table5_3M`
# experiment end (the paper budget's step count for its grids, with the paper's learner).
#
# Before looking inside, how good is it? We evaluate it on fresh layouts, with actions and
# messages sampled (as in training), greedy (the most likely of each) and with greedy actions
# but sampled messages (`greedy-actions`, the mode in which Table 5 reads its ablations), with
# its messages and with three ablations that Section 8 explains.

# %%
n_eval = budget.agent_eval_episodes
CONDITIONS = [
    ("sampled", "none"),
    ("greedy", "none"),
    ("greedy-actions", "none"),
    ("sampled", "shuffle"),
    ("greedy", "shuffle"),
    ("greedy-actions", "shuffle"),
    ("sampled", "zero"),
    ("sampled", "random"),
]
evals = {
    (mode, ablate): evaluate(
        agent,
        cfg,
        n_eval,
        greedy=EVAL_MODE_FLAGS[mode][0],
        greedy_messages=EVAL_MODE_FLAGS[mode][1],
        ablate=ablate,
    )
    for mode, ablate in CONDITIONS
}
success = {key: ev["success_rate"] for key, ev in evals.items()}
print(
    f"success over {n_eval} episodes: sampled {success[('sampled', 'none')]:.1%}, greedy "
    f"{success[('greedy', 'none')]:.1%}; the paper reports {paper_ic:.1%}"
)
if committed_evals:
    print(
        "the run's own evaluations at the paper budget:",
        {k: f"{v['success_rate']:.1%} of {v['episodes']}" for k, v in committed_evals.items()},
    )

# %% [markdown]
# Keep this number in mind through the rest of the chapter: the probes below describe *this*
# agent. If it solves the task, they say how; if it does not, they say which of the paper's
# three claims already fail inside it.
#
# ## 3. One observation through the model, equation by equation
#
# We play a few steps of one episode so that something has been heard, and then push that
# moment's input through the modules by hand, each line beside the paper's equation, printing
# the shapes. Inside the model every tensor is *agent-major*, `(2, N, ...)`: both agents are
# evaluated together, agent first, each with its own weights (`AgentLinear` holds one matrix
# per agent). Here $N = 1$ environment.

# %%
WALK_SEED, WALK_STEPS = 5, 3
runner = Runner(agent, cfg, num_envs=1, seed=WALK_SEED)
runner.reset()
for _ in range(WALK_STEPS):
    runner.step(autoreset=False)
stack, heard = runner.stack.buffer.clone(), runner.received()  # (N, 2, F*D), (N, 2, N_comp)
state = runner.core.state()[0].tolist()
env_cfg = cfg.env_config()
newest = stack[0, :, -env_cfg.obs_dim :] * torch.tensor([cfg.grid_size - 1.0] * 8 + [1.0] * 3)
frame = pd.DataFrame(newest.numpy().T, index=env_cfg.obs_fields, columns=["agent 0", "agent 1"])
print(f"step t = {WALK_STEPS}; true state (agent 0, agent 1, goal 0, goal 1): {state}")
print("heard:", heard[0].tolist())
display(frame.round(2).T)

# %%
fig = plots.plot_boards(
    [state],
    cfg.grid_size,
    [cfg.vision_range],
    titles=[f"the walk-through's state at t = {WALK_STEPS}"],
)

# %% [markdown]
# **Figure 3.** The state whose observations we follow: agents blue (0) and red (1), goals
# green, each agent's vision window (Chebyshev radius 2) tinted in its colour. The table above
# is the newest of the four stacked frames, unscaled: the agent's own position (absolute), the
# teammate and the two goals as offsets from it (zero when unseen), and the three visibility
# flags.
#
# **Step 1 and 2: the encoder.** "$z_{t}^{(i)} = \text{ReLU}(\mathbf{W}_{enc}[o_t^{(i)} \oplus
# \text{embed}(m_{t-1}^{(j)})] + \mathbf{b}_{enc})$", where "this message $m_{t-1}^{(j)}$ is
# first embedded and flattened into a fixed-length vector". The paper does not say how; each
# agent has a table of 8 symbols $\times$ 8 numbers, used for all eight components.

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
    show("o (+) embed(m)", x, "[o_t (+) embed(m_{t-1}^(j))]")
    z = torch.relu(enc.linear.major(x))  # z_t = ReLU(W_enc [...] + b_enc)
    show("z_t", z, "z_t = ReLU(W_enc [o_t (+) embed(m_{t-1}^(j))] + b_enc)")
print(
    f"W_enc per agent: {tuple(enc.linear.weight.shape[1:])}; z_t has "
    f"{int((z == 0).sum())} of {z.numel()} units at zero (the ReLU)"
)

# %% [markdown]
# **Step 3: the real action.** "$\pi_{act}(a_t^{(i)} | z_t^{(i)})$. An action $a_t^{(i)}$ is
# sampled." The paper does not say what $\pi_{act}$ is beyond a "policy head"; ours is one
# hidden layer of 64 and a linear layer to the five action logits (so the action path has
# Table 7's two hidden layers: the encoder and this one).

# %%
with torch.no_grad():
    logits_a = pi_act(z)  # pi_act(. | z_t)
    show("pi_act logits", logits_a, "pi_act(a_t | z_t), 5 actions")
    a_t = sample_categorical(logits_a, g)  # a_t ~ pi_act(. | z_t)
    show("a_t", a_t, "a_t ~ pi_act(. | z_t)")
probs = torch.softmax(logits_a, -1)
for i in (0, 1):
    print(
        f"agent {i}: "
        + ", ".join(f"{n} {p:.2f}" for n, p in zip(ACTION_NAMES, probs[i, 0], strict=True))
        + f"  -> sampled {ACTION_NAMES[int(a_t[i, 0])]}"
    )

# %% [markdown]
# **Step 4: the ITGM's latent rollout.** For $k = 0, \dots, H-1$:
#
# $$\tilde{a}_{t+k} \sim \pi_{act}(\cdot | z_{t+k}^{(i)}), \qquad
# z_{t+k+1}^{(i)} = \text{ReLU}(\mathbf{W}_{trans}[z_{t+k}^{(i)} \oplus
# \text{embed}(\tilde{a}_{t+k})] + \mathbf{b}_{trans}),$$
#
# and the plan is $\tau^{(i)} = \langle z_{t+1}^{(i)}, \dots, z_{t+H}^{(i)} \rangle$. The
# imagined action is sampled, a discrete choice. To let the message loss reach $\pi_{act}$, as
# the paper's step 7 says it does, the action is embedded through a *straight-through* one-hot:
# forwards the sampled one-hot, backwards the gradient of the softmax (Section 4 checks it).

# %%
with torch.no_grad():
    plan, imagined, zk = [], [], z
    for k in range(itgm.horizon):
        logits_k = pi_act(zk)  # pi_act(. | z_{t+k}): the same head as the real action's
        a_k = sample_categorical(logits_k, g)  # a~_{t+k} ~ pi_act(. | z_{t+k})
        choice = F.one_hot(a_k, 5).float()  # (straight-through only matters for gradients)
        emb_a = torch.bmm(choice, itgm.action_embedding)  # embed(a~_{t+k})
        zk = torch.relu(itgm.trans.major(torch.cat((zk, emb_a), -1)))  # z_{t+k+1}
        show(f"a~_(t+{k})", a_k, f"a~_(t+{k}) ~ pi_act(. | z_(t+{k}))")
        show(f"embed(a~_(t+{k}))", emb_a, "an 8-number row of the action table")
        show(
            f"z_(t+{k + 1})",
            zk,
            f"z_(t+{k + 1}) = ReLU(W_trans [z_(t+{k}) (+) embed(a~_(t+{k}))] + b_trans)",
        )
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
# \tau^{(i)}\mathbf{W}_V$", with one head (Table 7) and scaled dot-product weights
# $\text{softmax}(QK^\top / \sqrt{D})$ (Vaswani et al., which the paper cites). "This
# attention output is aggregated via mean pooling to produce a single vector $v_{pooled}$.
# This vector is then passed through two hidden layers, $h_1 = \text{ReLU}(\mathbf{W}_1
# v_{pooled} + b_1)$ and $h_2 = \text{ReLU}(\mathbf{W}_2 h_1 + b_2)$", and "$\text{logits}^{(k)}
# = \mathbf{W}_{head}^{(k)} h_2 + b_{head}^{(k)}$" for $k = 1, \dots, N_{comp}$.

# %%
with torch.no_grad():
    q, k_, v = mgn.qkv.major(tau).chunk(3, dim=-1)  # Q = tau W_Q, K = tau W_K, V = tau W_V
    show("Q, K, V", q, "Q = tau W_Q (K, V alike)")
    weights = torch.softmax(q @ k_.transpose(-1, -2) / q.shape[-1] ** 0.5, -1)
    show("attention", weights, "softmax(Q K^T / sqrt(D)): row i attends over plan steps j")
    pooled = (weights @ v).mean(dim=2)  # mean pooling over the plan
    show("v_pooled", pooled, "v_pooled = mean_i (softmax(Q K^T / sqrt(D)) V)_i")
    h1 = torch.relu(mgn.h1.major(pooled))  # h_1 = ReLU(W_1 v_pooled + b_1)
    h2 = torch.relu(mgn.h2.major(h1))  # h_2 = ReLU(W_2 h_1 + b_2)
    show("h_1, h_2", h2, "h_1 = ReLU(W_1 v_pooled + b_1), h_2 = ReLU(W_2 h_1 + b_2)")
    logits_m = mgn.heads.major(h2).view(2, 1, mgn.n_comp, mgn.n_sym)  # logits^(k)
    show("logits^(k)", logits_m, "logits^(k) = W_head^(k) h_2 + b_head^(k), k = 1..8")
    pi_msg = torch.softmax(logits_m, dim=-1)  # pi_msg^(k) = Softmax(logits^(k))
    m_t = sample_categorical(logits_m, g)  # one symbol per component
    show("m_t", m_t, "m_t^(k) ~ pi_msg^(k), heard by the teammate at t+1")
print("agent 0's attention weights:\n", weights[0, 0].numpy().round(3))
print("agent 0's message:", m_t[0, 0].tolist(), "| agent 1's:", m_t[1, 0].tolist())

# %% [markdown]
# The hand-written lines are the module's. Replaying the same imagined actions through
# `IntentionAgent.forward` (which takes and returns the team layout `(N, 2, ...)`) must give the
# same action logits, message logits and attention weights:

# %%
with torch.no_grad():
    out = agent(stack, heard, replay=imagined.transpose(0, 1))
same = {
    "action logits": torch.allclose(out.action_logits, logits_a.transpose(0, 1), atol=1e-6),
    "message logits": torch.allclose(out.message_logits, logits_m.transpose(0, 1), atol=1e-6),
    "attention": torch.allclose(mgn.last_attention, weights, atol=1e-6),
}
print(same)
assert all(same.values())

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
# `a2c_terms` computes the message term and `a2c_loss` weights it by Table 7's message loss
# coefficient $\beta = 0.1$, as for LDC (Chapter 3):

# %%
source.show("message-terms")  # in a2c_terms
source.show("message-loss")  # in a2c_loss

# %% [markdown]
# One real batch of experience (16 environments, 20 steps, the agent playing) lets autograd
# answer the question directly. `probes.message_term` takes
# $-\overline{A_t \sum_k \log \pi_{msg}^{(k)}(m_t^{(k)})}$ from `a2c_terms`, the same tensor
# `a2c_loss` uses (a test keeps the two equal), and we take its gradient with respect to each weight the paper names,
# with the straight-through estimator on (our default) and off (a plain sampled action, which
# passes no gradient). For scale, the last column is the gradient of the whole A2C loss.

# %%
grad_runner = Runner(agent, cfg, num_envs=16, seed=1)
grad_runner.reset()
batch = collect_rollout(grad_runner)
loss, parts, _ = a2c_loss(agent, batch, cfg)
term = probes.message_term(agent, batch, cfg)
print(
    f"message term: a2c_loss {parts['message_loss']:+.6f}, probes.message_term "
    f"{float(term.detach()):+.6f}"
)
params = dict(agent.named_parameters())
whole = torch.autograd.grad(
    loss, [params[p] for p in probes.GRADIENT_TARGETS.values()], allow_unused=True
)
grad_table = pd.DataFrame(
    {
        "message term, straight-through": probes.message_gradient_norms(agent, batch, cfg, True),
        "message term, no straight-through": probes.message_gradient_norms(
            agent, batch, cfg, False
        ),
        "whole A2C loss": {
            n: 0.0 if w is None else float(w.norm())
            for n, w in zip(probes.GRADIENT_TARGETS, whole, strict=True)
        },
    }
)
grad_table.index.name = "gradient norm of"
display(grad_table.style.format("{:.2e}"))

# %%
st, plain = grad_table.columns[:2]
reached = [n for n in grad_table.index if grad_table.loc[n, st] > 0]
print("the message term's gradient reaches: " + ", ".join(reached))
print("it does not reach: " + ", ".join(n for n in grad_table.index if n not in reached))
pol = "pi_act output layer"
share = cfg.message_coef * grad_table.loc[pol, st] / grad_table.loc[pol, "whole A2C loss"]
print(
    f"pi_act output layer: {grad_table.loc[pol, st]:.2e} with straight-through, "
    f"{grad_table.loc[pol, plain]:.2e} without; beta x the message term's gradient is "
    f"{100 * share:.2g}% of the whole loss's on this batch"
)
only_message = ["W_trans (ITGM)", "W_Q, W_K, W_V (MGN)", "W_head (MGN)"]
ratios = grad_table.loc[only_message, "whole A2C loss"] / grad_table.loc[only_message, st]
others = float(np.max(np.abs(ratios / cfg.message_coef - 1)))
print(
    "whole loss / message term, for "
    + ", ".join(f"{n}: {r:.4f}" for n, r in ratios.items())
    + f" (beta = {cfg.message_coef}): beta x the message term is these weights' gradient, up "
    f"to {100 * others:.2f}% from the other terms"
)

# %% [markdown]
# So the paper's sentence holds in our implementation, with one condition it does not state:
# the gradient reaches $\pi_{act}$ only because the imagined actions are embedded with the
# straight-through estimator. With a plain sampled action (`straight_through=False`) the message
# term still trains the encoder, the transition layer and the MGN, but the shared policy head
# learns only from the action term. The critic gets nothing from the message term either way.
#
# Note also what is *not* in the loss: nothing asks $z_{t+1}$ to resemble the state the agent
# actually reaches. The transition layer is trained only through the message term, that is, to
# make messages that go with high advantages. Nothing forces it to become a world model; the
# next section measures whether it became one anyway.
#
# ## 5. Is the ITGM a world model?
#
# The paper calls the ITGM "a learned latent world model" whose rollout is "a short-term
# forecast", and its discussion says that "the ITGM learns a simple forward-dynamics model". A
# latent state is not a position, so we ask the question with a *linear probe*: record many
# steps of play, fit a ridge regression (closed form, `regression.fit_ridge`) from a latent vector to
# something in the world, and score it on *held-out episodes* (`regression.episode_split`: no probe
# is scored on an episode it was fitted on). A position probe is scored two ways: its R$^2$, and
# its accuracy, the share of steps whose prediction, rounded to the nearest cell, is exactly the
# right cell.
#
# For each agent and each horizon $k = 1, \dots, H$ we predict the agent's **actual** position
# $k$ steps later from four sources:
#
# * **imagined $z_{t+k}$**: the plan's $k$-th state. If the ITGM forecasts, this is where the
#   forecast lives;
# * **current $z_t$**: the same probe from the present state (a forecast must beat it: the
#   present already says a lot about where one will be soon);
# * **imagined actions walked**: the plan's imagined actions $\tilde a_t, \dots,
#   \tilde a_{t+k-1}$ applied to the true position on the real grid. This uses the plan's
#   *actions*, not its latent states: it separates "the policy knows where it goes" from "the
#   transition model knows";
# * **has not moved**: the position at $t$.
#
# The recording plays the agent with the training code's `Runner`; forward hooks on the encoder,
# the ITGM and the MGN keep their outputs (`probes.record_ic_episodes`), and the core gives the
# true positions. It plays under the agent's configuration with one change: the learner's
# extra critic pass on the last state of a timed-out episode (which only training uses, to
# bootstrap its return) is switched off, so that the hooks keep the acting pass of every
# step; actions, messages and episodes are the same.

# %%
record_cfg = dataclasses.replace(cfg, bootstrap_truncation=False)  # the acting pass only
trace = probes.record_ic_episodes(agent, record_cfg, n_eval, seed=2024)
test = regression.episode_split(trace.episode, test_fraction=0.3, seed=0)
print(
    f"{trace.episodes} episodes ({trace.success.mean():.1%} successful), {trace.rows:,} steps; "
    f"{len(np.unique(trace.episode[test]))} episodes ({int(test.sum()):,} steps) held out"
)
plan_probe = probes.plan_position_probes(trace, test)
plan_wide = plan_probe.pivot_table(
    index=["k", "source"], columns="agent", values=["accuracy", "R2"], sort=False
)
display(plan_wide.style.format("{:.3f}"))

# %%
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

# %%
mean = plan_probe.groupby(["k", "source"])[["accuracy", "R2"]].mean()
plan_steps = probes.plan_horizon(trace)  # H
horizons = range(1, plan_steps + 1)
acc = {s: [mean.loc[(k, s), "accuracy"] for k in horizons] for s in SOURCES}
r2 = {s: [mean.loc[(k, s), "R2"] for k in horizons] for s in SOURCES}
imagined_beats_now = sum(a > b for a, b in zip(acc[SOURCES[0]], acc[SOURCES[1]], strict=True))
best = [max(SOURCES, key=lambda s, i=i: acc[s][i]) for i in range(plan_steps)]
print(
    f"present position from z_t (k = 0): accuracy {mean.loc[(0, 'current z_t'), 'accuracy']:.1%},"
    f" R2 {mean.loc[(0, 'current z_t'), 'R2']:.3f} (mean of the two agents)"
)
for i, k in enumerate(horizons):
    print(
        f"k = {k}: "
        + "; ".join(f"{s} {acc[s][i]:.1%} (R2 {r2[s][i]:.2f})" for s in SOURCES)
        + f"  -> best: {best[i]}"
    )
print(
    f"the imagined z_(t+k) beats the present z_t at {imagined_beats_now} of {plan_steps} horizons"
)

# %% [markdown]
# Is the probe able to see a forecast at all? A control: copy the true future positions into
# two of the 64 coordinates of every imagined state (a "plan" that is a perfect forecast, and
# noise otherwise) and rerun the same probes. They must find it, at every $k$.

# %%
planted = dataclasses.replace(trace, steps={**trace.steps, "plan": trace.plan.copy()})
for k in horizons:
    future, _ = probes.future_positions(trace, k)
    planted.plan[:, :, k - 1, :2] = future
control = probes.plan_position_probes(planted, test)
control = control[control["source"] == "imagined z_(t+k)"]
print(
    f"planted forecast: held-out accuracy {control['accuracy'].min():.1%} to "
    f"{control['accuracy'].max():.1%} over agents and k"
)

# %% [markdown]
# **A counterfactual test.** The probes above compare forecasts on the plans the agent made.
# A sharper question is whether the transition layer responds to the action at all: a world
# model must put "up" above "down". For each held-out step we feed the agent's own ITGM the
# present $z_t$ with a fixed imagined action repeated $k$ times (`probes.imagine_each_action`),
# decode the resulting $z_{t+k}$ with the probe fitted on real plans, and compare the decoded
# displacement with the one the same actions make on the grid. A world model gives a slope
# near 1 between the two; a transition that ignores its action gives 0.

# %%
moves = probes.counterfactual_moves(agent, trace, test)
display(moves[moves["k"] == 1].set_index(["agent", "action"]).drop(columns="k").round(2))
slopes = {}
for a, sub in moves.groupby("agent"):
    real = np.r_[sub["real d_row"], sub["real d_col"]]
    decoded = np.r_[sub["decoded d_row"], sub["decoded d_col"]]
    slopes[a] = float(np.polyfit(real, decoded, 1)[0])
print(
    "slope of decoded on real displacement (all k and actions): "
    + ", ".join(f"agent {a} {s:+.3f}" for a, s in slopes.items())
)
display(
    Markdown(
        f"On this agent, the probe from the imagined $z_{{t+k}}$ beats the same probe from the "
        f"present $z_t$ at {imagined_beats_now} of {plan_steps} horizons, and the decoded "
        f"displacement follows the real one with slope "
        + " and ".join(f"{v:+.2f} (agent {a})" for a, v in slopes.items())
        + ", where a world model would give 1 and a transition that ignores its action 0."
    )
)

# %% [markdown]
# "Has not moved" uses the true present position, so it is not limited by how well a linear
# probe reads a position out of a latent vector; the like-for-like comparison for the imagined
# states is the probe from the present $z_t$.
#
# How to read these numbers: the probe can find a
# forecast where there is one (the planted control), so where the probe from the imagined
# $z_{t+k}$ does *worse* than the same probe from $z_t$, the rollout loses information about
# where the agent will be instead of adding it, and where the counterfactual slope is near zero
# the transition layer does not move the agent when told to move. A plan that is "a
# policy-conditioned simulation" would show the opposite: imagined states ahead of the present
# one, and a slope near 1. The comparison with "imagined actions walked" separates the two
# halves of the ITGM: the imagined actions come from the real policy and carry what the policy
# intends; the question is whether $W_{trans}$ turns them into a forecast.
#
# ## 6. What the attention attends to
#
# "This process allows the network to learn which future steps in its imagined plan are most
# important for coordination (e.g., the final destination, a potential point of conflict)." The
# MGN stores the weights of its last call (`MGN.last_attention`), and the recorder kept them
# for every step: a $3 \times 3$ matrix per agent and step, row $i$ the weights with which plan
# step $z_{t+i}$ attends over the steps $z_{t+j}$.

# %%
att_mean = probes.mean_attention(trace)
rng = np.random.default_rng(0)
picked = rng.choice(trace.rows, size=3, replace=False)
maps = [*att_mean, *(trace.attention[r, 0] for r in picked)]
titles = [
    "agent 0, mean over steps",
    "agent 1, mean over steps",
    *(f"agent 0, episode {trace.episode[r]}, t = {trace.step[r]}" for r in picked),
]
fig = plots.plot_attention_maps(maps, titles, ncols=5)

# %% [markdown]
# **Figure 5.** The MGN's attention weights over the plan $\langle z_{t+1}, z_{t+2}, z_{t+3}
# \rangle$: the mean over every recorded step for each agent (left) and three single steps of
# agent 0 drawn at random. Rows: the query (the plan step doing the attending); columns: the
# key (the plan step attended to). Uniform attention is $1/3$ everywhere.

# %%
h = plan_steps
w = trace.attention  # (N, 2, H, H)
row_entropy = -(w * np.log2(np.clip(w, 1e-12, 1))).sum(-1)  # (N, 2, H)
row_max = w.max(-1)  # (N, 2, H): the largest weight of each attention row
favourite = w.argmax(-1)  # (N, 2, H): the plan step that gets it
sample = torch.as_tensor(trace.plan[rng.choice(trace.rows, size=min(2000, trace.rows))])
with torch.no_grad():  # the pre-softmax scores Q K^T / sqrt(D) of the recorded plans
    q_s, k_s, _ = agent.mgn.qkv.major(sample.transpose(0, 1)).chunk(3, dim=-1)
    scores = (q_s @ k_s.transpose(-1, -2) / q_s.shape[-1] ** 0.5).numpy()  # (2, n, H, H)
spread = (scores.max(-1) - scores.min(-1)).mean(axis=(1, 2))  # per agent
attention = pd.DataFrame(
    [
        {
            "agent": a,
            "row entropy (bits)": row_entropy[:, a].mean(),
            "largest weight of a row": row_max[:, a].mean(),
            "most attended step": f"z_(t+{np.bincount(favourite[:, a].ravel(), minlength=h).argmax() + 1})",
            "share of rows it wins": np.bincount(favourite[:, a].ravel(), minlength=h).max()
            / favourite[:, a].size,
            "score spread in a row": spread[a],
            "weight ratio it allows": np.exp(spread[a]),
        }
        for a in (0, 1)
    ]
).set_index("agent")
display(
    attention.style.format(
        {
            "row entropy (bits)": "{:.3f}",
            "largest weight of a row": "{:.3f}",
            "share of rows it wins": "{:.1%}",
            "score spread in a row": "{:.2f}",
            "weight ratio it allows": "{:,.3g}",
        }
    )
)
print(
    f"uniform attention: every weight 1/{h} = {1 / h:.3f}, row entropy log2({h}) = "
    f"{np.log2(h):.3f} bits; attention on one step alone: largest weight 1, entropy 0"
)


def cosine(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Cosine similarity of matching rows."""
    return (u * v).sum(-1) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1) + 1e-12)


steps = [trace.z] + [trace.plan[:, :, j] for j in range(h)]  # z_t, z_(t+1), ..., z_(t+H)
names = ["z_t"] + [f"z_(t+{j + 1})" for j in range(h)]
sim = pd.DataFrame(
    [[cosine(a_, b_).mean() for b_ in steps] for a_ in steps], index=names, columns=names
)
print("mean cosine similarity between the present state and the plan's states (both agents):")
display(sim.round(3))

# %% [markdown]
# Attention can only single out a plan step that differs from the others, and only if
# $\mathbf{W}_Q$ and $\mathbf{W}_K$ have learnt to score it higher. The table reads both ways.
# The largest weight of a row is $1/3$ for uniform attention, which then reduces the MGN to mean
# pooling of the values, and 1 for attention on a single step, which makes the message a
# function of that step alone. The score spread is the difference between the largest and
# smallest pre-softmax score $QK^\top / \sqrt{D}$ within a row: a softmax turns a score
# difference $d$ into a weight ratio $e^d$, so a spread of a few hundredths leaves the weights
# within a few percent of each other, however different the states are. The cosine
# similarities say whether the states are different at all.

# %%
plan_cos = sim.iloc[1:, 1:].to_numpy()[np.triu_indices(h, 1)]
display(
    Markdown(
        " ".join(
            f"Agent {a}'s largest attention weight averages "
            f"**{attention.loc[a, 'largest weight of a row']:.3f}** (row entropy "
            f"{attention.loc[a, 'row entropy (bits)']:.3f} of {np.log2(h):.3f} bits); it goes to "
            f"{attention.loc[a, 'most attended step']} in {attention.loc[a, 'share of rows it wins']:.1%}"
            f" of rows, and the scores of a row differ by {attention.loc[a, 'score spread in a row']:.2f}"
            f" on average."
            for a in (0, 1)
        )
        + f" The plan's three states are close to each other (cosine {plan_cos.min():.3f} to "
        f"{plan_cos.max():.3f}) and far from the present state (cosine "
        f"{sim.iloc[0, 1:].min():.3f} to {sim.iloc[0, 1:].max():.3f}). Whether a step the "
        f"attention singles out reaches the teammate is a question for the message itself, in "
        f"the next two sections."
    )
)

# %% [markdown]
# ## 7. How the channel is used
#
# A message is eight symbols from eight, 24 bits at most. How much of that is used? For each
# sender and component we count the symbols sent, and compute two entropies from the message
# policy: $H(M^{(k)})$, the entropy of the symbol sent over all recorded steps, and
# $H(M^{(k)} \mid \tau)$, the mean entropy of the policy at a step. Their difference,
# $I(M^{(k)}; \tau)$, is how much the component tells about the plan it summarises, and, since
# the message depends on the world only through the plan, an upper bound on what any probe of
# Section 8 can find in that component.

# %%
freq, channel = probes.message_statistics(trace)
fig = plots.plot_message_usage(freq, channel)

# %% [markdown]
# **Figure 6.** Left: how often each symbol (columns) is sent in each of the eight message
# components (rows), per sender, in percent of the recorded steps. Right: per component, the
# entropy of the sent symbol $H(M^{(k)})$ (light bars) and the mean entropy of the message
# policy at a step $H(M^{(k)} \mid \tau)$ (dark bars), for each sender; the dashed line is
# the maximum, $\log_2 8 = 3$ bits. The gap between a light bar and its dark bar is the
# information the component carries about the plan.

# %%
totals = channel.groupby("sender")[["H(M) bits", "H(M | plan) bits", "I(M; plan) bits"]].sum()
channel_wide = channel.pivot(
    index="component", columns="sender", values=["H(M) bits", "H(M | plan) bits", "I(M; plan) bits"]
)
display(channel_wide.style.format("{:.4f}"))
for a, row in totals.iterrows():
    top = channel[channel["sender"] == a].sort_values("I(M; plan) bits").iloc[-1]
    print(
        f"sender {a}: H(M) summed over components {row['H(M) bits']:.2f} of 24 bits; "
        f"I(M; plan) summed {row['I(M; plan) bits']:.4f} bits; the most informative component"
        f" ({int(top['component'])}) carries {top['I(M; plan) bits']:.4f} bits; its most "
        f"frequent symbol takes {top['most frequent symbol share']:.1%} of steps"
    )

# %% [markdown]
# (The sum over components counts each component's information separately; the components of
# one message may repeat each other, so the message as a whole carries at most the sum.) A high
# $H(M)$ with an equally high $H(M \mid \tau)$ is a channel full of noise: symbols that vary
# a lot but are drawn afresh, almost independently of the plan, at every step. A $H(M)$ of zero
# is a sender that says the same thing at every step. The paper gives the message policy no
# entropy bonus, so nothing but the reward moves it from its uniform start, and the message
# term, scaled by $\beta = 0.1$, is the only part of the loss that shapes it.
#
# The recording above samples the messages, as in training. Greedy evaluation, where Table 5's
# headline numbers come from, takes the most likely symbol of each component instead, so a
# message is then a function of the sender's plan. We record the same episodes greedily and
# count the distinct messages each sender uses.


# %%
def count(n: int, noun: str) -> str:
    """``n`` and ``noun``, plural unless ``n`` is 1."""
    return f"{n:,} {noun}" + ("" if n == 1 else "s")


greedy_trace = probes.record_ic_episodes(agent, record_cfg, n_eval, seed=2024, greedy=True)
usage = []
for a in (0, 1):
    messages, counts = np.unique(greedy_trace.sent[:, a], axis=0, return_counts=True)
    sampled_messages = np.unique(trace.sent[:, a], axis=0)
    usage.append(
        {
            "sender": a,
            "distinct messages, sampled": len(sampled_messages),
            "distinct messages, greedy": len(messages),
            "most frequent greedy message": messages[counts.argmax()].tolist(),
            "its share of greedy steps": counts.max() / counts.sum(),
            "greedy steps": int(counts.sum()),
        }
    )
usage = pd.DataFrame(usage).set_index("sender")
display(
    usage.style.format(
        {
            "its share of greedy steps": "{:.1%}",
            "distinct messages, sampled": "{:,}",
            "distinct messages, greedy": "{:,}",
            "greedy steps": "{:,}",
        }
    )
)
display(
    Markdown(
        " ".join(
            f"Under greedy evaluation sender {a} sends "
            f"**{count(int(usage.loc[a, 'distinct messages, greedy']), 'distinct message')}** in "
            f"{usage.loc[a, 'greedy steps']:,} steps; its most frequent one, "
            f"{usage.loc[a, 'most frequent greedy message']}, fills "
            f"{usage.loc[a, 'its share of greedy steps']:.1%} of them (with sampled symbols: "
            f"{count(int(usage.loc[a, 'distinct messages, sampled']), 'distinct message')}, "
            f"H(M) = {totals.loc[a, 'H(M) bits']:.2f} bits)."
            for a in (0, 1)
        )
        + " A message that is the same at every step tells the teammate nothing, and the shuffle "
        "ablation of the next section, which swaps it for another episode's, swaps it for itself."
    )
)
#
# ## 8. What the messages say, and whether the teammate needs them
#
# "The MGN's vector message, grounded in a trajectory, encodes richer information like
# direction and destination." We probe the sent message (one-hot, 8 components $\times$ 8
# symbols = 64 inputs) for what a teammate would want to know, per sender:
#
# * the position of each goal, on the steps where the sender sees it (**destination**);
# * the sender's own position now and at the end of the plan ($t+3$);
# * the sender's action at $t$ (chosen with the message) and at $t+1$ (**direction**).
#
# Two references for each. The *best constant answer*, which any probe should beat if the
# message says something: the most frequent cell or action of the training rows ("majority")
# or, for cells, the training rows' mean cell rounded ("mean cell", what a regression probe from
# uninformative inputs predicts), whichever scores higher. And the same probe from the sender's
# own $z_t$: what a message *could* have said. Position probes are regressions whose rounded
# output can fall below a constant answer even with some signal (least squares predicts the
# conditional mean, which rounds towards central cells), so their R$^2$ is printed too: above
# 0 means the probe explains something on held-out episodes, at or below 0 that it explains
# nothing.

# %%
said = probes.message_probes(trace, test)
said["best constant"] = said[["majority", "mean cell"]].max(axis=1)
display(
    said.set_index(["sender", "target"])
    .drop(columns="kind")
    .style.format(
        {c: "{:.3f}" for c in said.columns if c not in ("sender", "target", "kind", "n_test")}
        | {"n_test": "{:,}"},
        na_rep="-",
    )
)

# %%
SHORT = {
    "goal_a position (when seen)": "goal_a cell",
    "goal_b position (when seen)": "goal_b cell",
    "own position at t": "own cell t",
    f"own position at t+{h}": f"own cell t+{h}",
    "own action at t": "action t",
    "own action at t+1": "action t+1",
}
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
# **Figure 7.** Held-out accuracy of linear probes from the sent message (one-hot of its eight
# components) and from the sender's own $z_t$, against the best constant answer (the most
# frequent training value or the rounded mean cell), for the goals the sender sees, its own cell
# at $t$ and $t+3$, and its action at $t$ and $t+1$. One panel per sender.

# %%
over_constant = said["from message"] - said["best constant"]
z_over_message = said["from z_t"] - said["from message"]
cells = said[said["kind"] == "cell"]
print(
    f"probes from the message: largest gain over the best constant answer "
    f"{over_constant.max():+.1%} ({said.loc[over_constant.idxmax(), 'target']}, sender "
    f"{said.loc[over_constant.idxmax(), 'sender']}); median {over_constant.median():+.1%}"
)
print(
    f"R2 of the position probes from the message: {cells['R2 from message'].min():.3f} to "
    f"{cells['R2 from message'].max():.3f}; from z_t: {cells['R2 from z_t'].min():.3f} to "
    f"{cells['R2 from z_t'].max():.3f}"
)
print(
    f"the sender's z_t beats its message on {int((z_over_message > 0).sum())} of "
    f"{len(said)} targets"
)
print(
    f"uniform chance, for reference: 1 cell in {cfg.grid_size**2} = {1 / cfg.grid_size**2:.0%}, "
    f"1 action in {len(ACTION_NAMES)} = {1 / len(ACTION_NAMES):.0%}"
)

# %% [markdown]
# **Does the teammate need them?** A probe says what a message *contains*; only an
# intervention says whether the receiver *uses* it. The `shuffle` ablation (`evaluate(...,
# ablate="shuffle")`) gives each agent the message sent at the same step in *another* episode:
# real messages, with their real statistics, about the wrong situation. If the receiver relied
# on what the message says about this episode, success would fall. The constant `zero` and the
# uniformly `random` symbols are there for comparison (Chapter 3 explains all four). Under
# `greedy` evaluation a sender's message is a function of its plan, and Section 7 counts how
# few distinct ones it sends; `greedy-actions` keeps the greedy actions but samples the
# messages, so the shuffle still has something to swap. All conditions are played on the same
# layouts.

# %%
abl = pd.DataFrame(
    [
        {
            "mode": mode,
            "ablation": ablate,
            "success": success[(mode, ablate)],
            "minus no ablation": success[(mode, ablate)] - success[(mode, "none")],
            "avg steps (successes)": evals[(mode, ablate)]["avg_steps"],
        }
        for mode, ablate in CONDITIONS
    ]
).set_index(["mode", "ablation"])
display(
    abl.style.format(
        {"success": "{:.1%}", "minus no ablation": "{:+.1%}", "avg steps (successes)": "{:.1f}"},
        na_rep="-",
    )
)
p = success[("sampled", "none")]
se = np.sqrt(max(p * (1 - p), 1e-12) / n_eval)
shuffle_gap = success[("sampled", "shuffle")] - success[("sampled", "none")]
greedy_gap = success[("greedy-actions", "shuffle")] - success[("greedy-actions", "none")]
print(
    f"shuffle changes sampled success by {shuffle_gap:+.1%} (standard error of one rate "
    f"here: {se:.1%}); greedy by "
    f"{success[('greedy', 'shuffle')] - success[('greedy', 'none')]:+.1%}; greedy actions "
    f"with sampled messages by {greedy_gap:+.1%}"
)
for mode in ("sampled", "greedy-actions"):
    if committed_evals and f"{mode}/shuffle" in committed_evals:
        c_gap = (
            committed_evals[f"{mode}/shuffle"]["success_rate"]
            - committed_evals[f"{mode}/none"]["success_rate"]
        )
        print(
            f"at the paper budget's {committed_evals[f'{mode}/none']['episodes']} evaluation "
            f"episodes ({mode}), the committed run's shuffle gap is {c_gap:+.1%}"
        )

# %% [markdown]
# A gap near zero can mean two things: the receiver ignores what it hears, or the ablation
# cannot see a dependence that is there. Table 5's forced-communication row is the control:
# there each agent sees only its teammate's goal, so a team that succeeds must use this
# episode's messages, and if the model solves that variant the shuffle must cost it success
# there. The same model's committed runs of that row, under the same ablation, and how many of
# them lose `report.PROTOCOL_DROP` or more of sampled success to another episode's messages
# (the book's test of a protocol):

# %%
forced_of = {
    m: list(c.runs)
    for (row, m), c in table5_cells(
        load_results(paper_results_dir(), "table5"), paper_budget
    ).items()
    if row.setting == "10x10 PO vision 2 forced"
}  # the forced row's runs, by model
forced = forced_of["ic"]
forced_gaps = [
    r["evaluations"]["greedy-actions/shuffle"]["success_rate"]
    - r["evaluations"]["greedy-actions/none"]["success_rate"]
    for r in forced
]
forced_formed = sum(
    r["evaluations"]["sampled/none"]["success_rate"]
    - r["evaluations"]["sampled/shuffle"]["success_rate"]
    >= PROTOCOL_DROP
    for r in forced
)


def mean_success(runs: list[dict], condition: str) -> float:
    """Mean success of ``runs`` under one evaluation condition."""
    return float(np.mean([r["evaluations"][condition]["success_rate"] for r in runs]))


if forced:
    silent = (
        f", beside {mean_success(forced_of['nocomm'], 'sampled/none'):.1%} for the silent team"
        if forced_of["nocomm"]
        else ""
    )
    forced_text = (
        f"on Table 5's forced-communication row, where a message is the only way to learn the "
        f"goal, the same model succeeds in {mean_success(forced, 'sampled/none'):.1%} of "
        f"episodes with sampled actions ({mean_success(forced, 'greedy-actions/none'):.1%} with "
        f"greedy actions; {len(forced)} of {paper_budget.seeds} seeds){silent}; hearing another "
        f"episode's messages changes greedy-action success by {100 * np.mean(forced_gaps):+.1f} "
        f"points, and {forced_formed} of its {len(forced)} seeds there lose "
        f"{PROTOCOL_DROP:.0%} or more of sampled success to them"
        + (
            ": the ablation registers a dependence where there is one"
            if 2 * forced_formed > len(forced)
            else ": there too it has not learned to talk, so this control cannot show that the "
            "ablation would register a dependence (Chapter 8 shows it does, on a scripted "
            "announcer and on senders trained through a gradient channel)"
        )
    )
else:
    forced_text = (
        "Table 5's forced-communication row, the positive control of this "
        "ablation, is not trained yet (Chapter 6 names the command that trains it)"
    )
print(forced_text)

# %% [markdown]
# A gap within a couple of standard errors of zero says the receiver does as well with another
# episode's messages as with its teammate's: whatever the messages carry, the team's success
# does not depend on it, provided the forced row shows that the ablation registers a
# dependence where there must be one.
#
# ## 9. What it means for Table 5
#
# Section 5 of the paper describes a mechanism, and Intention Communication's near-perfect
# success in Table 5 is offered as its consequence; the paper shows no measurement of the mechanism itself. The sections above are
# such a measurement, one per claim:
#
# * **"a learned latent world model"**: nothing in the loss asks the imagined states to
#   forecast (Section 4); the probes and the counterfactual test of Section 5 say whether they
#   do anyway;
# * **"which future steps ... are most important"**: Section 6's weights say whether the
#   attention singles out a step, and which;
# * **"encodes richer information like direction and destination"**: the bits of Section 7
#   bound what a message can say, the probes of Section 8 say what it does say, and the shuffle
#   ablation whether the teammate listens.
#
# Each claim can fail on its own, and none of them is needed for the agent to succeed: a team
# can solve the task through its policy alone, which is what the no-communication baseline
# tests. Chapter 6 puts the three models side by side on both grids of Table 5, with all seeds,
# the rows beyond the paper's cells (forced communication, goal order fixed, a curriculum, the
# paper's literal learner) and the scripted no-communication and perfect-communication teams
# as floor and ceiling: that is where the paper's number is tested.
#
# ## What we found


# %%
def bits(v: float) -> str:
    """An amount of information for a sentence: four decimals, or 'under 0.0001'."""
    return f"{v:.4f}" if v >= 5e-5 else "under 0.0001"


def distinct(a: int) -> str:
    """What sender ``a`` sent under greedy evaluation, in words."""
    n = int(usage.loc[a, "distinct messages, greedy"])
    return "one constant message" if n == 1 else f"{n:,} distinct messages"


display(
    Markdown(
        f"The agent we opened, {SOURCE}, succeeds in {success[('sampled', 'none')]:.1%} of "
        f"episodes with sampled actions and messages and {success[('greedy', 'none')]:.1%} with "
        f"greedy ones; the paper reports {paper_ic:.1%}. "
        f"A linear probe from the imagined $z_{{t+k}}$ beats the same probe from the present $z_t$ at "
        f"{imagined_beats_now} of {h} horizons (at $k = {h}$, {acc[SOURCES[0]][-1]:.1%} against "
        f"{acc[SOURCES[1]][-1]:.1%} of cells right), and the displacement decoded from a plan of "
        f"repeated actions follows the real one with slopes "
        + " and ".join(f"{v:+.2f}" for v in slopes.values())
        + ", where a world model would give about 1. "
        f"Agent 0's attention gives its largest weight {attention.loc[0, 'largest weight of a row']:.3f}"
        f" on average (uniform: {1 / h:.3f}); agent 1's gives "
        f"{attention.loc[1, 'largest weight of a row']:.3f}, to "
        f"{attention.loc[1, 'most attended step']} in {attention.loc[1, 'share of rows it wins']:.1%} "
        f"of rows. "
        f"The messages carry "
        + " and ".join(bits(v) for v in totals["I(M; plan) bits"])
        + f" bits about the plan for the two senders, of at most 24, and under greedy evaluation, "
        f"where Table 5's numbers come from, sender 0 sends **{distinct(0)}** and sender 1 sends "
        f"**{distinct(1)}** over {usage.loc[0, 'greedy steps']:,} steps (their most frequent "
        f"messages fill {usage.loc[0, 'its share of greedy steps']:.1%} and "
        f"{usage.loc[1, 'its share of greedy steps']:.1%} of them). "
        f"The best probe from a message beats the best constant answer by "
        f"{100 * over_constant.max():.1f} points, and hearing another episode's messages changes "
        f"success by {100 * shuffle_gap:+.1f} points with sampled actions (standard error "
        f"{100 * se:.2f} points) and by "
        f"{100 * (success[('greedy', 'shuffle')] - success[('greedy', 'none')]):+.1f} with greedy "
        f"ones ({100 * greedy_gap:+.1f} with greedy actions and sampled messages); "
        f"{forced_text}."
    )
)

# %% [markdown]
# ## Exercises
#
# **Exercise 1 (the straight-through estimator).** Section 4 took the message term's
# gradient on one batch with the straight-through estimator on and off. Without it, which
# weights stop receiving the message term's gradient, which still receive it, and why does the
# critic receive it in neither case? If you trained with `straight_through=False`, which part
# of each update would change, and by how much on Section 4's batch?
#
# <details><summary>Solution</summary>
#
# Only the policy head $\pi_{act}$ loses it, both its hidden and its output layer. Without
# the estimator the imagined action enters the transition as a sampled one-hot, a constant
# with respect to $\pi_{act}$'s logits, so the path from the message back to $\pi_{act}$ is
# cut. Every other weight on the message's path keeps its gradient: the plan's states are
# differentiable functions of $z_t$ (so of $\mathbf{W}_{enc}$ and the received-message table)
# and of the embedded actions (so of the action table), through $\mathbf{W}_{trans}$ and the
# MGN. The critic gets nothing either way: the message's log-probability does not depend on
# the value head, and the advantage that multiplies it is detached. So training without the
# estimator changes only $\pi_{act}$'s update, by the message term's share of its gradient,
# which Section 4 printed for the output layer: $\beta$ times the message term's gradient
# against the whole loss's, a vanishing share on that batch (the printed percentage). The code
# reads it off the table.
#
# ```python
# st_col, plain_col = grad_table.columns[:2]
# lost = [n for n in grad_table.index
#         if grad_table.loc[n, st_col] > 0 and grad_table.loc[n, plain_col] == 0]
# kept = [n for n in grad_table.index if grad_table.loc[n, plain_col] > 0]
# print("lose the message term's gradient without straight-through:", lost)
# print("keep it:", kept)
# for n in lost:
#     print(f"{n}: beta x message term / whole loss = "
#           f"{cfg.message_coef * grad_table.loc[n, st_col] / grad_table.loc[n, 'whole A2C loss']:.1%}")
# ```
#
# </details>
#
# **Exercise 2 (the latent against its input).** The encoder is one linear layer and a ReLU of
# the stacked observations. Fit the position probe of Section 5 from the newest observation
# frame (`trace.obs`, 11 numbers) instead of $z_t$, for $k = 0$ and $k = 1$. Does the latent
# state know more about the present position than the observation it was computed from? What
# does the ReLU cost?
#
# <details><summary>Solution</summary>
#
# The observation holds the agent's own position exactly (scaled by $1/(X-1)$), so the probe
# from it is exact at $k = 0$; any shortfall of the probe from $z_t$ is information the
# encoder's ReLU discarded or mixed non-linearly. At $k = 1$ neither source knows the action
# about to be taken, and both probes fall towards "has not moved".
#
# ```python
# for k in (0, 1):
#     target, valid = probes.future_positions(trace, k)
#     for a in (0, 1):
#         for name, x in (("observation", trace.obs[:, a]), ("z_t", trace.z[:, a])):
#             s = regression.probe_cells(x[valid], target[valid, a], test[valid], cfg.grid_size)
#             print(k, a, name, round(s["accuracy"], 3), round(s["R2"], 3))
# ```
#
# </details>
#
# **Exercise 3 (the receiver's side).** Section 8 probed what the sender puts into a message.
# Now probe the other end: from the message an agent *receives* (`trace.received`, one-hot) to
# its own action at the same step, against the majority answer and against the same probe from
# its own $z_t$. If the receiver's action can be read from what it hears, the message
# influences behaviour (the question of the paper's Tables 1 and 2 for LDC); compare with the
# shuffle ablation of Section 8.
#
# <details><summary>Solution</summary>
#
# A probe from the received message that beats the majority answer shows a statistical
# dependence between what an agent hears and what it does; it can come from the situation both
# agents share (both see the same goal, so the sender's message and the receiver's action
# correlate without any influence), which is why the shuffle ablation, an intervention, is the
# test of influence. Skip each episode's first step, where nothing has been heard yet. For
# this agent the probe from the received message can do no better than the majority answer
# wherever its sender's messages hardly vary (Section 7 counts them), while the receiver's own
# $z_t$ does far better: whatever drives the receiver's actions, it is not what it hears.
#
# ```python
# heard_rows = trace.step > 0
# for a in (0, 1):
#     x = regression.one_hot(trace.received[heard_rows, a], 8)
#     s = regression.probe_classes(x, trace.actions[heard_rows, a], test[heard_rows], 5)
#     z = regression.probe_classes(trace.z[heard_rows, a], trace.actions[heard_rows, a],
#                                  test[heard_rows], 5)
#     print(a, round(s["accuracy"], 3), round(s["majority"], 3), round(z["accuracy"], 3))
# ```
#
# </details>
#
# **Exercise 4 (what would make it a world model?).** Propose one extra loss term that would
# make the ITGM forecast, using only quantities the training batch already has, and say what
# the probes of Section 5 should then show.
#
# <details><summary>Solution</summary>
#
# Replay the *real* action $a_t$ through the transition layer, $\hat z_{t+1} =
# \text{ReLU}(\mathbf{W}_{trans}[z_t \oplus \text{embed}(a_t)] + \mathbf{b}_{trans})$, and ask
# it to match the encoder's state at the next step, with the target's gradient stopped:
# $L_{wm} = \lVert \hat z_{t+1} - \text{sg}(z_{t+1}) \rVert^2$ (the latent self-prediction
# losses of SPR or of Dreamer's representation learning, applied to one step). With it, the
# probe from the imagined $z_{t+1}$ should approach the probe from the real $z_{t+1}$, that is,
# beat the present $z_t$, and the counterfactual slope should rise towards 1. The paper's
# Section 5 has no such term; its Section 6.2 says the ITGM "learns a simple forward-dynamics
# model" without one.
#
# </details>
