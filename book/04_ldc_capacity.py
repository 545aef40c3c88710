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
# # Chapter 4. Is one bit too little? The message-capacity study (Table 6)
#
# The LDC agent of Chapter 3 talks through the narrowest channel there is: one binary symbol
# per agent per step. The obvious objection is that this is too little to say anything
# useful, and the paper's appendix tests it:
#
# > We hypothesized that the limited bandwidth of a single binary message might be the
# > bottleneck for LDC. We expanded the message capacity by increasing the range of a single
# > token and by allowing multiple tokens per timestep. Surprisingly, as shown in Table 6, only
# > configurations with a very low-dimensional message space (a single token with a range of
# > 0-1 or 0-2) reliably converged to a success rate >1%.
#
# and offers an explanation:
#
# > We theorize that a larger message space dramatically increases the dimensionality of the
# > joint action-observation space. This adds noise to the learning signal and exacerbates the
# > credit assignment problem, making convergence on a coherent protocol from a sparse reward
# > nearly impossible.
#
# This chapter reproduces the table from the committed paper-budget sweep, and then asks which
# part of the agent, if any, pays for the extra capacity.

# %% [markdown]
# **Objectives.** After this chapter you can
#
# * generalise LDC's one-bit message to $N_{comp}$ tokens of $N_{sym}$ symbols, and say what that does to
#   the network's input and to its loss;
# * make the paper's criterion "converged to >1% success" precise, and measure how weak it is;
# * read the committed sweep against Table 6, row by row, and tell a run that has not yet
#   converged from a capacity limit;
# * separate the two mechanisms the paper's explanation can mean (noise in the input, terms in
#   the loss) by measurement and by intervention.

# %% tags=["hide-input"]
import numpy as np
import pandas as pd
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import PercentFormatter

from plancomm import book, judgement, paper, plots
from plancomm.a2c import train
from plancomm.agents.common import Trunk
from plancomm.agents.ldc import LDCAgent, message_features, message_input_dim
from plancomm.analysis import capacity
from plancomm.budgets import get_budget
from plancomm.env import GridConfig
from plancomm.evaluation import evaluate
from plancomm.experiments import CAPACITY_COUNTS, CAPACITY_RANGES
from plancomm.report import table_rows
from plancomm.results import binned_curves, curves_frame, load_results, paper_results_dir
from plancomm.rollout import play_episodes
from plancomm.scripted import RandomPolicy
from plancomm.stats import mean_ci

torch.set_num_threads(1)
plots.set_style()
budget, paper_budget = get_budget(), get_budget("paper")
print(f"budget: {budget.name} ({budget.summary})")

# %% tags=["remove-input"]
display(Markdown(book.chapter_times("04_ldc_capacity")))

# %% [markdown]
# ## 1. From one bit to $N_{comp}$ tokens of $N_{sym}$ symbols
#
# Section 4 of the paper defines the message as "a single binary value, $m_t^{(i)} \in
# \{0, 1\}$", produced by a logit "passed through sigmoid". The appendix varies the *range* of
# a token (0-1 up to 0-99, $N_{sym}$ symbols) and the *count* of tokens per step ($N_{comp}$), without
# saying how the wider message is produced or read. We take the simplest generalisation
# (`plancomm.agents.ldc`):
#
# > **Key equations.** Each of the $N_{comp}$ tokens has its own categorical head of $N_{sym}$
# > logits over the shared hidden layers $h_t^{(i)}$:
# > $$m_t^{(i,c)} \sim \pi_{msg}^{(c)}(\cdot \mid h_t^{(i)}), \quad c = 1, \dots, N_{comp},
# > \qquad h_t^{(i)} = \text{MLP}\big(o_{t-F+1:t}^{(i)} \oplus
# > \text{onehot}(m_{t-1}^{(j,1)}) \oplus \dots \oplus
# > \text{onehot}(m_{t-1}^{(j,N_{comp})})\big).$$
# > With $N_{sym} = 2, N_{comp} = 1$ the head is the paper's single logit $l$, stored as the logits
# > $(0, l)$: the Bernoulli with $P(m = 1) = \sigma(l)$, and the bit enters the receiver as
# > itself (one number). The message term of the actor loss has one log-probability per token:
# > $$L_{msg} = -\beta\, \hat{A}_t \sum_{c=1}^{N_{comp}} \log \pi_{msg}^{(c)}(m_t^{(i,c)}).$$
# >
# > **Pseudocode.**
# > ```
# > for each update (B environments, T_roll steps):
# >     for each step t and agent i:
# >         x = stack of F observations  (+)  one-hot of the N_comp tokens heard at t-1
# >         h = MLP(x);  a_t ~ pi_act(h);  m_t^c ~ pi_msg^c(h) for c = 1..N_comp
# >     play (a_t^(1), a_t^(2)); the teammate hears m_t at t+1
# >     A_t = GAE(returns, V)
# >     L = actor(a) + beta * sum_c actor(m^c) + c_v * critic - entropy bonus
# >     one Adam step on L
# > ```
# >
# > **Quick facts.** The message space has $N_{sym}^{N_{comp}}$ elements, $N_{comp} \log_2
# > N_{sym}$ bits. $N_{sym} = 2, N_{comp} = 1$ is Chapter 3's LDC. The receiver's input grows by
# > $N_{comp} \cdot N_{sym}$ numbers, the loss by $N_{comp}$ terms. The message policy has no entropy bonus (the paper mentions none). The sweep: the
# > fully observable $6 \times 6$ grid, the `rolling` scheme of Chapter 2.
#
# The input encoding, on two received messages of $N_{comp} = 2$ tokens with $N_{sym} = 3$:

# %%
received = torch.tensor([[[0, 2], [1, 1]]])  # (environments, agents, N_comp tokens)
print("received tokens:", received.tolist())
print("network input:  ", message_features(received, 3).tolist())
print("a single bit:   ", message_features(torch.tensor([[[1], [0]]]), 2).tolist())

# %% [markdown]
# What changes in the network across the sweep's message spaces: the width of the input (the
# stacked observation frames plus the message), the speaker's outputs, the log-probability
# terms of the message loss, and the parameters of one agent.

# %%
spaces = capacity.message_spaces()
spaces.style.format({"bits = N_comp log2 N_sym": "{:.2f}", "parameters per agent": "{:,}"}).hide()

# %% tags=["remove-input"]
widest = spaces.iloc[-1]
display(
    Markdown(
        f"The sweep has {len(spaces)} message spaces, {int(spaces['in Table 6'].sum())} of them "
        f"in the paper's table. The observation stack is {capacity.OBS_WIDTH} numbers; the "
        f"widest message adds {widest['input width'] - capacity.OBS_WIDTH}, and its agent has "
        f"{widest['parameters per agent'] / spaces.iloc[0]['parameters per agent']:.1f} times "
        f"the parameters of the 1-bit agent. The input grows with $N_{{comp}} \\cdot N_{{sym}}$; "
        f"the loss with $N_{{comp}}$ (and the entropy of each term with $\\log N_{{sym}}$). "
        "Section 5 uses that difference."
    )
)

# %% [markdown]
# ## 2. Table 6 as printed, and what "converged" must mean
#
# `plancomm.paper.TABLE_6_CONVERGED` holds the table as data, in the paper's row order:

# %% tags=["remove-input"]
printed = pd.DataFrame(
    [
        {
            "Message Range": "0-1" if (k, m) == (3, 10) else f"0-{k - 1}",
            "Message Count Per Step": m,
            "Converged to >1% Success Rate": "Yes" if v else "No",
            "our reading (N_sym, N_comp)": f"({k}, {m})",
        }
        for (k, m), v in paper.TABLE_6_CONVERGED.items()
    ]
)
display(printed.style.hide())

# %% [markdown]
# Three things need a decision before the table can be tested.
#
# * **A duplicated row.** "0-1, 10" appears twice, the second time as the last row of the 0-2
#   block. We read it as "0-2, 10" (its value is No either way).
# * **Text against table.** The text says a single token "with a range of 0-1 or 0-2 reliably
#   converged", the table's row "0-2, 1" says No. We test the table and report the text's
#   version beside it.
# * **What is "converged to >1% success"?** The paper does not say in which environment, with
#   which evaluation, or over how many seeds. We take Section 4's setting, the fully observable
#   $6 \times 6$ grid, and *greedy* evaluation (the most likely action and message at every
#   step). Sampled evaluation cannot be meant: a network that has learnt nothing samples
#   near-uniform actions, and random actions reach the goals on $6 \times 6$ far more often
#   than 1% (Chapter 1). An untrained greedy policy mostly fails, but not always, so every
#   run is also evaluated before training ("greedy/init").
#
# How weak is the criterion? The untrained networks of every message space, with the seeds and
# episodes of this budget, beside the random policy:

# %%
random_rate = play_episodes(
    RandomPolicy(seed=0), GridConfig(grid_size=6), budget.eval_episodes, seed=0
).success_rate
init = capacity.untrained_success(budget)
init.groupby(["N_sym", "N_comp"])[["greedy", "sampled"]].mean().unstack("N_comp").style.format(
    "{:.1%}"
)

# %% tags=["remove-input"]
n_eval = budget.agent_eval_episodes
display(
    Markdown(
        f"A uniformly random policy succeeds in {random_rate:.1%} of episodes. The untrained "
        f"networks ({len(init)} = {len(spaces)} message spaces $\\times$ {budget.seeds} "
        f"seed(s), {n_eval} episodes each) succeed in {init['sampled'].min():.1%} to "
        f"{init['sampled'].max():.1%} of episodes when sampled (seed 0), and in "
        f"{init['greedy'].min():.1%} to {init['greedy'].max():.1%} when greedy; "
        f"{(init['greedy'] > 0.01).mean():.0%} of them pass the 1% criterion before any "
        f"learning. With {n_eval} episodes a rate of exactly 1% is measured with a standard "
        f"error of {np.sqrt(0.01 * 0.99 / n_eval):.2%}. A Yes from one seed is weak evidence, so "
        f"we report the greedy success rate itself, and its untrained level, beside every "
        f"Yes/No."
    )
)

# %% [markdown]
# ## 3. Four runs of the sweep, live
#
# The full sweep is every message space times several seeds at the paper budget's length,
# too long for a class. Here four of its cells, $N_{sym} \in \{2, 10\}$ by $N_{comp} \in \{1, 4\}$,
# are trained with exactly the sweep's configuration (`capacity.capacity_config`) at the
# chapter's budget, and evaluated as the sweep's runs are. This shows what one run *is*; it decides nothing.

# %%
LIVE = [(2, 1), (2, 4), (10, 1), (10, 4)]
live_rows, live_curves = [], []
for k, m in LIVE:
    for seed in range(budget.seeds):
        cfg = capacity.capacity_config(k, m, seed, budget)  # the sweep's configuration
        result = train(cfg, progress=False)
        run = f"N_sym={k}, N_comp={m}"  # the label of capacity.train_capacity_run
        live_rows.append(
            {
                "run": run,
                "seed": seed,
                "greedy": evaluate(result.agent, cfg, cfg.eval_episodes, greedy=True)[
                    "success_rate"
                ],
                "sampled": evaluate(result.agent, cfg, cfg.eval_episodes)["success_rate"],
                "train s": result.wall_s,
            }
        )
        curve = pd.DataFrame(result.metrics)
        live_curves.append(curve.assign(run=run, seed=seed, run_id=f"{run}/seed{seed}"))
live = pd.DataFrame(live_rows)
live["curve"] = capacity.curve_labels(pd.concat(live_curves), random_rate).to_numpy()
live.set_index(["run", "seed"]).style.format({"greedy": "{:.1%}", "sampled": "{:.1%}"})

# %% tags=["hide-input"]
curves_live = binned_curves(pd.concat(live_curves, ignore_index=True), bins=20, by=("run",))
curves_live = curves_live[curves_live["env_steps"] > curves_live["env_steps"].min()]
curves_live = curves_live.groupby(["run", "env_steps"], sort=False, as_index=False).mean(
    numeric_only=True
)  # the mean of the seeds: too few for an interval
run_order = [f"N_sym={k}, N_comp={m}" for k, m in LIVE]
curves_live = curves_live.sort_values("run", key=lambda r: r.map(run_order.index), kind="stable")
fig = plots.plot_learning_curves(
    curves_live.assign(panel=f"6x6 fully observable, {budget.name} budget"),
    col="panel",
    hue="run",
    panel_inches=6.5,
    ylabel="training success rate (sampled)",
)
plots.draw_levels(fig.axes[0], {"random policy": random_rate})

# %% [markdown]
# **Figure 1.** Training success rate (sampled actions and messages) of the live runs against
# environment steps, the mean of the seeds (too few for an interval, so no band); the dotted
# line is the random policy. The first bin is left out: it closes before the
# first time-outs, so it holds only early successes.

# %% tags=["remove-input"]
labels = live["curve"].value_counts()
display(
    Markdown(
        f"At {budget.capacity_env_steps:,} steps the live runs' learning curves read: "
        + ", ".join(f"{n} of {len(live)} {label}" for label, n in labels.items())
        + f" (`judgement.curve_label`: taken off from the random policy's {random_rate:.1%}, "
        f"then flat over the last fifth of the run). Their greedy success, "
        f"{live['greedy'].min():.1%} to {live['greedy'].max():.1%}, is where training stopped, "
        f"not what the message space allows: the capacity question is read from the committed "
        f"paper-budget runs only."
    )
)

# %% [markdown]
# ## 4. The full sweep at the paper budget
#
# The sweep of `experiments.registry(budget, only=["table6"])` at the paper budget is committed
# in `data/results/paper/table6`, and regenerated (resumably) by
#
# ```
# python -m plancomm reproduce --budget paper --only table6 --jobs 2 --out data/results/paper
# ```

# %%
root = paper_results_dir()
found = capacity.load_sweep(root, paper_budget)  # every expected run, or a clear error
runs = capacity.sweep_runs(found)  # one row per run: greedy, sampled, greedy/init, ...
cells = capacity.cell_summary(runs)
cells.style.format({c: "{:.1%}" for c in ("greedy", "sampled", "greedy/init")})

# %% tags=["hide-input"]
fig = plots.plot_capacity_grid(
    runs,
    paper.TABLE_6_CONVERGED,
    value="greedy",
    notes={(3, 1): " *", (3, 10): " †"},
    count_label="seeds",
)

# %% [markdown]
# **Figure 2.** Left: the paper-budget sweep, one cell per message space (rows: the token's
# range, $N_{sym}$ symbols; columns: tokens per step $N_{comp}$), coloured by the mean greedy success over
# seeds and annotated with it and with the seeds whose greedy success exceeds 1%. Right: the
# paper's Table 6 on the same grid; \* marks "0-2, 1", which the paper's text calls converged;
# † marks the row printed as "0-1, 10", read as "0-2, 10".
#
# `report.table_rows` turns the runs into one row per number of the paper: the fraction of
# converged seeds (the paper's Yes = 1, No = 0) with its interval over seeds and a verdict
# (`judgement.verdict`). The three message spaces the paper does not list have no row.

# %% tags=["remove-input"]
t6 = pd.DataFrame([r for r in table_rows(found) if r["table"] == "6"])
display(
    t6[["condition", "paper", "mean", "ci_low", "ci_high", "n_seeds", "verdict"]]
    .style.format(precision=2)
    .hide()
)
k3m1 = cells.loc[(3, 1)]
display(
    Markdown(
        ", ".join(f"{v}: {n}" for v, n in t6["verdict"].value_counts().items())
        + f' (of {len(t6)} rows). The row "0-2, 1", No in the table and converged in the '
        f"text: {k3m1['converged']:.0%} of its {int(k3m1['seeds'])} seeds converge, with mean "
        f"greedy success {k3m1['greedy']:.1%}."
    )
)

# %% [markdown]
# ### Have the sweep's runs converged?
#
# "Converged to >1%" is a threshold, not convergence. Whether a run has stopped learning is a
# question for its learning curve (`judgement.curve_label`). The 1-bit agent was also trained
# for longer, for Chapter 3's Table 3, with the same configuration otherwise; its runs are the
# yardstick for what the single bit can reach.

# %%
sweep_curves = curves_frame(root, found)
sweep_labels = capacity.curve_labels(sweep_curves, random_rate)
long_runs = [r for r in load_results(root, "table3") if r.spec.scheme == "rolling"]
long_greedy = [r.success("greedy") for r in long_runs]
long_labels = capacity.curve_labels(curves_frame(root, long_runs), random_rate)

# %% tags=["remove-input"]
one_bit = runs[(runs["message_range"] == 2) & (runs["message_count"] == 1)]
display(
    Markdown(
        f"Of the sweep's {len(sweep_labels)} runs of {paper_budget.capacity_env_steps:,} steps, "
        + ", ".join(f"{n} are {label}" for label, n in sweep_labels.value_counts().items())
        + f". The 1-bit agent reaches {one_bit['greedy'].mean():.1%} greedy success there "
        f"(mean of {len(one_bit)} seeds); trained for {long_runs[0].env_steps:,} steps, "
        f"its {len(long_runs)} seeds reach {min(long_greedy):.1%} to {max(long_greedy):.1%} "
        f"(curves: "
        + ", ".join(f"{n} {label}" for label, n in long_labels.value_counts().items())
        + "). So the sweep measures how far each message space gets in its steps, a speed, "
        "not a ceiling: every difference below is a difference in learning speed."
    )
)

# %% [markdown]
# ### Learning curves by the size of the message space
#
# We group the message spaces by their size, $N_{comp} \log_2 N_{sym}$ bits, and average the training
# curves of every run in a group (so a band covers seeds and message spaces).

# %% tags=["hide-input"]
SIZE_GROUPS = [(1.0, "1 bit"), (4.0, "1.6-4 bits"), (10.0, "4.6-10 bits"), (30.0, "13-27 bits")]
sweep_curves["size"] = [
    next((label for top, label in SIZE_GROUPS if bits <= top + 1e-9), "33-66 bits")
    for bits in sweep_curves["message_count"] * np.log2(sweep_curves["message_range"])
]
binned = binned_curves(sweep_curves, bins=40, by=("size",))
binned = binned[binned["env_steps"] > binned["env_steps"].min()]
order = [label for _, label in SIZE_GROUPS] + ["33-66 bits"]
binned = binned.sort_values("size", key=lambda s: s.map(order.index), kind="stable")
fig = plots.plot_learning_curves(
    binned.assign(panel="6x6 fully observable, paper budget"),
    col="panel",
    hue="size",
    panel_inches=6.5,
    ylabel="training success rate (sampled)",
)
plots.draw_levels(fig.axes[0], {"random policy": random_rate})

# %% [markdown]
# **Figure 3.** Training success rate (sampled) of the paper-budget sweep, grouped by the size
# of the message space in bits: the mean over every run in the group with a 95% bootstrap band;
# the dotted line is the random policy. The "1 bit" group is the paper's LDC alone. Every group
# is still rising when the runs end.

# %% tags=["hide-input"]
LEVELS = {
    "random policy": random_rate,
    "the paper's 1% criterion": 0.01,
    "untrained greedy success (mean)": runs["greedy/init"].mean(),
}
KINDS = {"untrained greedy success (mean)": "scripted team"}  # drawn dash-dotted
fig = plots.plot_capacity_scatter(runs, x="message_bits", y="greedy")
plots.draw_levels(fig.axes[0], LEVELS, kinds=KINDS)
fig.axes[0].yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))

# %% [markdown]
# **Figure 4.** Greedy success after training against the size of the message space
# ($N_{comp} \log_2 N_{sym}$ bits): one dot per seed, one diamond per message space at its mean,
# coloured by $N_{sym}$. Dashed: the paper's 1% threshold; dash-dotted: the mean greedy success of the same
# networks before training; dotted: the random policy (sampled, so a yardstick, not a greedy
# level).
#
# ## 5. Why? The input, the output, or nothing at all
#
# "A larger message space dramatically increases the dimensionality of the joint
# action-observation space" can mean two mechanisms in our agent:
#
# * **the input**: the receiver's first layer gets $N_{comp} \cdot N_{sym}$ more inputs, pure noise at the
#   start of training (messages carry nothing yet), and the same noise reaches the critic,
#   which shares the hidden layers;
# * **the output**: the message loss has $N_{comp}$ score-function terms $\hat{A}_t \nabla \log
#   \pi_{msg}^{(c)}(m_t^{(i,c)})$, each as noisy as the action's, so the message's share of the
#   gradient reaching the shared layers grows with $N_{comp}$.
#
# Both can be measured on the untrained networks (`capacity.init_structure`): the share of the
# first layer's pre-activation variance that comes from uniformly random received messages,
# and the ratio of the gradient norms, at the shared layers, of the message term ($\beta$
# included) and of the action term, on one rollout of each network.

# %%
structure = capacity.init_structure(budget)
structure.unstack("N_comp").style.format("{:.2f}")

# %% tags=["remove-input"]
by_m, by_k = structure.groupby("N_comp").mean(), structure.groupby("N_sym").mean()
growth = {
    name: (by_m[name].iloc[-1] / by_m[name].iloc[0], by_k[name].iloc[-1] / by_k[name].iloc[0])
    for name in structure.columns
}
(share_m, share_k), (grad_m, grad_k) = growth.values()
display(
    Markdown(
        f"From {by_m.index[0]} token to {by_m.index[-1]} the variance share grows "
        f"{share_m:.1f}-fold and the gradient ratio {grad_m:.1f}-fold (averaged over $N_{{sym}}$); from "
        f"{by_k.index[0]} symbols to {by_k.index[-1]} they grow {share_k:.1f}- and "
        f"{grad_k:.1f}-fold (averaged over $N_{{comp}}$)."
    )
)

# %% [markdown]
# Both quantities grow more with $N_{comp}$ than with $N_{sym}$. A one-hot token has one non-zero
# entry whatever $N_{sym}$ is, so $N_{comp}$ tokens add $N_{comp}$ random weights to each unit's
# input (the initialisation scales observation and message weights alike, so the width cancels
# in the share); and each token adds one score-function term, whose size barely depends on
# $N_{sym}$. If capacity slows learning through either mechanism, success should fall with
# $N_{comp}$ at fixed $N_{sym}$ much more than with $N_{sym}$ at fixed $N_{comp}$; a fall with
# $N_{sym}$ would point to neither.

# %% tags=["hide-input"]
fig = plots.plot_capacity_effects(runs, y="greedy")
for ax in fig.axes:
    plots.draw_levels(ax, LEVELS, legend=False, kinds=KINDS)
    ax.yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))
fig.legend(
    handles=plots.level_handles(list(LEVELS), KINDS),
    loc="outside lower center",
    ncols=3,
    frameon=False,
)

# %% [markdown]
# **Figure 5.** Greedy success of the paper-budget sweep. Left: against the tokens per message
# $N_{comp}$, one line per $N_{sym}$; right: against the symbols per token $N_{sym}$, one line per
# $N_{comp}$. Lines are means over seeds
# with 95% bootstrap bands, dots single seeds; both x axes are logarithmic. The horizontal
# lines are those of Figure 4, named below the panels.
#
# To put numbers on the two directions we fit, to the per-seed greedy success rates,
# $\text{success} \approx a + b_{sym} \log_2 N_{sym} + b_{comp} \log_2 N_{comp}$, with 95% intervals from a
# bootstrap that resamples the seeds within each message space. The sweep is a full factorial,
# so the two slopes are estimated independently; Figure 5 shows whether a straight line in
# $\log_2$ is a fair summary.

# %%
slopes = capacity.capacity_slopes(runs, "greedy")
for name, effect in slopes.items():
    print(judgement.effect_sentence(name, effect, "success per doubling"))

# %% tags=["remove-input"]
signs = {n: judgement.effect_sign(*e[1:]) for n, e in slopes.items()}
display(
    Markdown(
        judgement.compare_effects("$b_{comp}$", slopes["b_comp"], "$b_{sym}$", slopes["b_sym"])
        + f" The converged indicator is 1 in {int(runs['converged'].sum())} of {len(runs)} runs, "
        "so the paper's criterion has no slope to fit. Message spaces with the same input "
        "width but different numbers of tokens separate the width from the token count:"
    )
)
same_width = runs[runs["input_width"] - capacity.OBS_WIDTH <= 20]
rows = []
for (width, k, m), g in same_width.groupby(["input_width", "message_range", "message_count"]):
    ci = mean_ci(g["greedy"].to_numpy())
    rows.append(
        {"message width": width - capacity.OBS_WIDTH, "N_sym": k, "N_comp": m, "seeds": len(g)}
        | {"greedy": ci.estimate, "95% CI low": ci.low, "95% CI high": ci.high}
    )
widths = pd.DataFrame(rows)
widths = widths[widths.groupby("message width")["N_sym"].transform("size") > 1]
display(widths.style.format({c: "{:.1%}" for c in widths.columns[-3:]}).hide())

# %% [markdown]
# ### Separating input from output: an intervention
#
# The input noise and the loss terms both grow with $N_{comp}$, so the sweep alone cannot tell
# them apart. An intervention can. Take $N_{sym} = 10, N_{comp} = 4$ and build two half-way
# agents:
#
# * **hears all, learns one**: the receiver hears all four tokens, but only the first is
#   produced by the network; the other three are uniform noise at every step (constant logits,
#   so no term in the gradient). The full model's input, the one-token model's loss.
# * **learns all, hears one**: all four tokens are produced and trained, but the receiver
#   hears only the first. The full model's loss, the one-token model's input.
#
# `train(cfg, agent_factory=...)` builds the variant in place of the standard agent, after the
# same seeding.


# %%
class HearsAllLearnsOne(LDCAgent):
    """Tokens 2..N_comp are uniform noise drawn at every step: heard, but never learnt."""

    def forward(self, obs_stack, received, generator=None, **_):
        out = super().forward(obs_stack, received)
        logits = out.message_logits.clone()
        if torch.is_grad_enabled():  # the update: constant logits, no gradient
            logits[..., 1:, :] = 0.0
        else:  # acting (sampled or greedy): a random symbol, certain under either rule
            shape = logits[..., 1:, :].shape
            pick = torch.randint(0, self.message_range, shape[:-1], generator=generator)
            logits[..., 1:, :] = 30.0 * torch.nn.functional.one_hot(pick, self.message_range)
        out.message_logits = logits
        return out


class LearnsAllHearsOne(LDCAgent):
    """All N_comp tokens are produced and trained; the receiver's input is the first token only."""

    def __init__(self, obs_dim, frames, hidden, layers, message_range, message_count):
        super().__init__(obs_dim, frames, hidden, layers, message_range, message_count)
        self.trunk = Trunk(obs_dim * frames + message_input_dim(1, message_range), hidden, layers)

    def forward(self, obs_stack, received, **_):
        return super().forward(obs_stack, received[..., :1])


# %%
variants = {"full model": LDCAgent, "hears all, learns one": HearsAllLearnsOne}
variants["learns all, hears one"] = LearnsAllHearsOne
rows, variant_curves = [], []
for name, cls in variants.items():
    for seed in range(budget.seeds):
        row, curve = capacity.train_capacity_run(
            10, 4, seed, budget, agent_factory=cls.from_config, label=name
        )
        rows.append(row)
        variant_curves.append(curve)
intervention = pd.DataFrame(rows)
intervention["curve"] = capacity.curve_labels(pd.concat(variant_curves), random_rate).to_numpy()
intervention.groupby("run", sort=False)[["greedy", "sampled", "greedy/init"]].mean().style.format(
    "{:.1%}"
)

# %% tags=["remove-input"]
means = intervention.groupby("run", sort=False)[["greedy", "sampled"]].mean()
spread = live.groupby("run")["sampled"].agg(lambda s: s.max() - s.min()).mean()
display(
    Markdown(
        f"Classes trained: {', '.join(intervention['agent'].unique())}. At "
        f"{budget.capacity_env_steps:,} steps and {budget.seeds} seed(s), sampled success is "
        + "; ".join(f"{run} {v:.1%}" for run, v in means["sampled"].items())
        + f" (the range of seeds within a live message space of Section 3 is "
        f"{100 * spread:.1f} points on average); the curves read "
        + ", ".join(f"{n} {label}" for label, n in intervention["curve"].value_counts().items())
        + ". Runs this short have not converged, so these numbers show that the machinery "
        "works, not which mechanism slows learning: Exercise 2 sizes the experiment at the paper "
        "budget."
    )
)

# %% [markdown]
# How to read it at a budget where the runs converge: if the input noise were the culprit,
# "hears all, learns one" would do as badly as the full model and "learns all, hears one" as
# well as $N_{comp} = 1$; if the loss were, the other way round. Compare *sampled* success:
# "hears all, learns one" draws its extra tokens at random in greedy evaluation too, so its
# greedy receivers act partly at random, which lifts a greedy policy out of the loops a
# deterministic one gets stuck in (Chapter 2).
#
# ## What we found

# %% tags=["remove-input"]
majority = cells[cells["converged"] > 0.5]
widest_cell = cells.loc[(max(CAPACITY_RANGES), max(CAPACITY_COUNTS))]
b_m, b_k = slopes["b_comp"], slopes["b_sym"]
display(
    Markdown(
        "\n".join(
            [
                f"* **Table 6 is not reproduced.** {len(majority)} of the {len(cells)} message "
                f"spaces pass the paper's criterion in a majority of their seeds at the paper "
                f"budget; {int((t6['verdict'] != 'reproduced').sum())} of the table's {len(t6)} "
                f"rows are not reproduced.",
                f"* **The criterion hardly tests learning.** "
                f"{(init['greedy'] > 0.01).mean():.0%} of the untrained greedy networks already "
                f"pass it, and untrained sampled ones succeed in {init['sampled'].min():.1%} to "
                f"{init['sampled'].max():.1%} of episodes (random policy: {random_rate:.1%}).",
                f"* **The sweep's runs have not converged.** "
                f"{int((sweep_labels == judgement.CONVERGED).sum())} of {len(sweep_labels)} "
                f"curves have taken off and flattened at {paper_budget.capacity_env_steps:,} steps; the 1-bit agent "
                f"reaches {one_bit['greedy'].mean():.1%} greedy there and "
                f"{np.mean(long_greedy):.1%} at {long_runs[0].env_steps:,} steps.",
                f"* **More tokens slow learning, more symbols do not measurably.** Mean greedy "
                f"success is {cells.loc[(2, 1), 'greedy']:.1%} for one bit and "
                f"{widest_cell['greedy']:.1%} for {max(CAPACITY_COUNTS)} tokens of "
                f"{max(CAPACITY_RANGES)} symbols; per doubling, $b_{{comp}}$ = {b_m[0]:+.3f} "
                f"({signs['b_comp']}) and $b_{{sym}}$ = {b_k[0]:+.3f} ({signs['b_sym']}).",
                f"* **At initialisation the message's weight grows with $N_{{comp}}$**: its share of the "
                f"first layer's variance grows {share_m:.1f}-fold from 1 to 10 tokens against "
                f"{share_k:.1f}-fold from 2 to 100 symbols, its gradient ratio {grad_m:.1f}- "
                f"against {grad_k:.1f}-fold.",
            ]
        )
    )
)

# %% [markdown]
# **So what.** One bit is not the bottleneck the paper feared: every message space learns
# past the paper's threshold, and what capacity costs at this length is speed, paid per token
# rather than per symbol, as both of the mechanisms measured at initialisation predict; which
# of the two it is needs the intervention at a length where the runs converge.
#
# ## Exercises
#
# **Exercise 1.** Make the criterion honest: call a run converged only if its greedy success
# after training exceeds both 1% and its own untrained level by more than two binomial standard
# errors. Recompute the converged fraction per message space from `runs` and compare with the
# paper's criterion. Which cells change?

# %% tags=["solution"]
n_ex1 = paper_budget.agent_eval_episodes
p1, p0 = runs["greedy"], runs["greedy/init"]
se_ex1 = np.sqrt(p1 * (1 - p1) / n_ex1 + p0 * (1 - p0) / n_ex1)
honest = runs.assign(honest=((p1 > 0.01) & (p1 - p0 > 2 * se_ex1)).astype(float))
ex1 = honest.groupby(["message_range", "message_count"])[["converged", "honest"]].mean()
changed = ex1[ex1["converged"] != ex1["honest"]]
margin = ((p1 - p0) / se_ex1).min()
print(
    f"honest criterion: {int(honest['honest'].sum())} of {len(honest)} runs converge (paper's: "
    f"{int(honest['converged'].sum())}); cells that change: "
    f"{', '.join(capacity.space_label(k, m) for k, m in changed.index) or 'none'}; the "
    f"smallest gain over the untrained level is {margin:.0f} standard errors"
)

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The standard error of a rate $p$ from $n$ episodes is $\sqrt{p(1-p)/n}$; the difference of
# two independent rates has the square root of the sum of the two variances. The code counts
# the runs that pass and names the cells that change. On the committed sweep the smallest gain
# of a run over its own untrained network is the number of standard errors printed: every
# trained greedy policy is far above both 1% and its starting point, so the two criteria agree
# wherever that number is above 2. The honest criterion changes a cell only where a seed passes
# 1% by little, or where the untrained network was already close to the trained one, and
# neither happens at this length.
#
# </details>
#
# **Exercise 2.** Write the code that runs the intervention of Section 5 at the paper budget,
# with its seeds, without rebinding the global `budget`. How long will it take on your machine,
# and which outcome would decide for the input, which for the output?

# %% tags=["solution"]
ex2_runs = (len(variants) + 1) * paper_budget.seeds  # N_comp = 1 and the variants of 4
ex2_seconds = (
    intervention["train s"].mean() * paper_budget.capacity_env_steps / budget.capacity_env_steps
)
print(
    f"{ex2_runs} runs of {paper_budget.capacity_env_steps:,} steps: about {ex2_seconds:.0f} s of "
    f"training per run here, {ex2_runs * ex2_seconds / 60:.0f} min in all, plus "
    f"{paper_budget.agent_eval_episodes:,} evaluation episodes per run and mode"
)

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# `capacity.train_capacity_run` takes the budget as an argument, so nothing global changes:
#
# ```python
# ex2 = []
# for seed in range(paper_budget.seeds):
#     for m, cls in [(1, LDCAgent), *((4, c) for c in variants.values())]:
#         row, _ = capacity.train_capacity_run(10, m, seed, paper_budget,
#                                              agent_factory=cls.from_config,
#                                              label=f"N_comp={m}, {cls.__name__}")
#         ex2.append(row)
# ex2 = pd.DataFrame(ex2)
# for run, g in ex2.groupby("run"):
#     ci = mean_ci(g["sampled"].to_numpy())
#     print(f"{run}: {ci.estimate:.1%} [{ci.low:.1%}, {ci.high:.1%}]")
# ```
#
# The time is the printed estimate, extrapolated linearly in steps from this chapter's runs;
# evaluation adds a fixed cost per run. Even the paper budget's length leaves the runs
# unconverged (Section 4), so check `capacity.curve_labels` on their curves first. Then the
# decision needs the full model to be worse than $N_{comp} = 1$; the input is the culprit if "hears
# all, learns one" does as badly as the full model and "learns all, hears one" as well as
# $N_{comp} = 1$, the loss if it is the other way round, both if each recovers part of the gap. Judge
# by the intervals of *sampled* success.
#
# </details>
#
# **Exercise 3.** The message entropy bonus `message_entropy_coef` is 0 in all runs. Predict
# how a positive bonus would change the structural measurement of Section 5 and the messages
# of the 1-bit agent, then train $N_{sym} = 2, N_{comp} = 1$ and $N_{sym} = 10, N_{comp} = 4$ with
# `message_entropy_coef=0.01` at the chapter's budget and check.

# %% tags=["solution"]
ex3_rows = []
for ex3_k, ex3_m in [(2, 1), (10, 4)]:
    for ex3_seed in range(budget.seeds):
        ex3_row, ex3_curve = capacity.train_capacity_run(
            ex3_k, ex3_m, ex3_seed, budget, message_entropy_coef=0.01
        )
        ex3_row["token entropy, last update (nats)"] = ex3_curve["message_entropy"].iloc[-1]
        ex3_row["its maximum, ln N_sym"] = np.log(ex3_k)
        ex3_rows.append(ex3_row)
ex3 = pd.DataFrame(ex3_rows).groupby("run").mean(numeric_only=True)
ex3_change = 100 * (ex3[["greedy", "sampled"]] - live.groupby("run")[["greedy", "sampled"]].mean())
ex3 = ex3[["greedy", "sampled", "token entropy, last update (nats)", "its maximum, ln N_sym"]]
display(ex3.style.format({"greedy": "{:.1%}", "sampled": "{:.1%}"}, precision=3))
print("change in points against Section 3 (no bonus):")
print(ex3_change.dropna().round(1))

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The structural measurement does not change at all: it is taken on untrained networks, whose
# messages are already close to uniform, and it does not involve the bonus. During training
# the bonus pulls each token's entropy towards its maximum $\ln N_{sym}$: compare the entropy of
# the last update with $\ln N_{sym}$ in the printed table. A speaker held near uniform sends noise, so
# the bonus should slow any protocol from forming, more so with more tokens. The greedy message
# is the most likely symbol, so it can stay consistent even when the sampled one is noisy.
# The printed changes in points answer for this budget; with short runs that have not
# converged (Section 3) and few seeds, a change smaller than the range of seeds of Section 3
# is no evidence either way.
#
# </details>
