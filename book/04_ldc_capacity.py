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
# per agent per step. The obvious objection is that this is simply too little to say anything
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
# This chapter reproduces that table and then asks the question the paper leaves open: *if*
# performance falls with capacity, which part of the agent is to blame? The plan:
#
# 1. how the LDC agent generalises from one bit to $M$ tokens of $K$ symbols, and what that
#    does to the network's input and to its loss;
# 2. Table 6 as printed, its two inconsistencies, and the criterion "converged to >1%", which
#    we must make precise before we can test it;
# 3. a small sweep trained live, at the chapter's budget, and the measurement behind the
#    choice of the update scheme for the sweep;
# 4. the full sweep at the paper budget (20 message spaces, several seeds each), read from
#    the committed results: heat maps beside the paper's Yes/No grid, the Table 6 rows with
#    verdicts, learning curves and success against the size of the message space;
# 5. why: the input, the output, or nothing at all;
# 6. what we found, in numbers, and exercises.

# %%
import contextlib
import dataclasses
import math
from collections import Counter
from unittest import mock

import numpy as np
import pandas as pd
import seaborn as sns
import torch
from IPython.display import Markdown, display
from matplotlib.lines import Line2D
from matplotlib.ticker import PercentFormatter

import plancomm.a2c as a2c_module
from plancomm import paper, plots
from plancomm.a2c import collect_rollout, train
from plancomm.agents.common import Trunk, log_prob_entropy
from plancomm.agents.ldc import LDCAgent, message_features, message_input_dim
from plancomm.budgets import get_budget
from plancomm.config import make_agent, seed_everything
from plancomm.env import GridConfig
from plancomm.evaluation import evaluate
from plancomm.experiments import (
    CAPACITY_COUNTS,
    CAPACITY_RANGES,
    TABLE6_SCHEMES,
    RunSpec,
    registry,
)
from plancomm.paths import repo_root
from plancomm.report import table_rows
from plancomm.results import (
    binned_curves,
    curves_frame,
    evaluations_frame,
    load_results,
    paper_results_dir,
)
from plancomm.rollout import Runner, play_episodes
from plancomm.scripted import RandomPolicy
from plancomm.stats import mean_ci
from plancomm.sweep import load_result

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")
print(
    f"live runs: {budget.seeds} seed(s) x {budget.capacity_env_steps:,} environment steps "
    f"each, evaluated on {budget.agent_eval_episodes} episodes"
)

# %% [markdown]
# ## 1. From one bit to $M$ tokens of $K$ symbols
#
# Section 4 of the paper defines the message as "a single binary value, $m_t^{(i)} \in
# \{0, 1\}$", produced by a logit "passed through sigmoid". The appendix varies two things:
# the *range* of a token (0-1, 0-2, 0-4, 0-9, 0-99, that is $K = 2, 3, 5, 10, 100$ symbols) and
# the *count* of tokens per step ($M = 1, 2, 4, 10$). It does not say how the wider message
# is produced or read, so we take the simplest generalisation (`plancomm.agents.ldc`):
#
# * **output**: $M$ independent categorical heads of $K$ logits each. With $K=2, M=1$ the head
#   is the paper's single sigmoid logit $l$, stored as the categorical logits $(0, l)$, which is
#   exactly the Bernoulli with $P(m=1) = \sigma(l)$;
# * **input**: the teammate's last message, one-hot per token and concatenated, $M \cdot K$
#   numbers; the single bit enters as the bit itself (one number);
# * **loss**: one log-probability per token, summed, in the message policy-gradient term
#   $-\beta A_t \sum_{k=1}^{M} \log \pi_\text{msg}(m_t^k)$ (Chapter 3).
#
# Here is the input encoding, on two received messages of $M = 2$ tokens with $K = 3$:

# %%
received = torch.tensor([[[0, 2], [1, 1]]])  # (environments, agents, M tokens)
print("received tokens:", received.tolist())
print("network input:  ", message_features(received, 3).tolist())
print("a single bit:   ", message_features(torch.tensor([[[1], [0]]]), 2).tolist())

# %% [markdown]
# The message space has $K^M$ elements, $M \log_2 K$ bits. The sweep covers all $5 \times 4 =
# 20$ combinations; the paper's table has only 17 of them (it has no 10-token rows for the
# ranges 0-4, 0-9 and 0-99). For each one we print what changes in the network: the width of
# the input (the 4 stacked observation frames plus the message), the number of message logits
# the speaker head outputs, the number of log-probability terms in the message loss, and the
# parameters of one agent (actor, critic and speaker share the two hidden layers of 64).

# %%
OBS_WIDTH = GridConfig(grid_size=6).obs_dim * paper.HYPERPARAMETERS["frame_stack"]


def space_label(k: int, m: int) -> str:
    """A message space as the paper writes it: the token range and the tokens per step."""
    return f"0-{k - 1}, {m}"


def size_text(n: int) -> str:
    return f"{n:,}" if n < 10**7 else f"{n:.1e}"


rows = []
for k in CAPACITY_RANGES:
    for m in CAPACITY_COUNTS:
        agent = LDCAgent(GridConfig(grid_size=6).obs_dim, message_range=k, message_count=m)
        rows.append(
            {
                "message range": f"0-{k - 1}",
                "K": k,
                "M": m,
                "|space| = K^M": size_text(k**m),
                "bits = M log2 K": m * math.log2(k),
                "input width": OBS_WIDTH + message_input_dim(m, k),
                "speaker outputs": 1 if agent.binary else m * k,
                "log-prob terms": m,
                "parameters per agent": sum(p.numel() for p in agent.parameters()) // 2,
                "in the paper's Table 6": (k, m) in paper.TABLE_6_CONVERGED,
            }
        )
spaces = pd.DataFrame(rows)
spaces.style.format({"bits = M log2 K": "{:.2f}", "parameters per agent": "{:,}"}).hide()

# %%
widest = spaces.iloc[-1]
print(
    f"the observation stack is {OBS_WIDTH} numbers; the widest message space adds "
    f"{widest['input width'] - OBS_WIDTH}, so its input is {widest['input width']} wide and its "
    f"agent has {widest['parameters per agent'] / spaces.iloc[0]['parameters per agent']:.1f} "
    f"times the parameters of the 1-bit agent"
)

# %% [markdown]
# Two things grow with capacity, and they grow differently. The **input** grows with $M \cdot
# K$: a message of ten tokens from a hundred symbols is a thousand numbers, thirty times the
# observation itself. The **output** grows with $M$ in the number of terms of the message loss
# (and with $\log K$ in the entropy of each term). Section 5 uses that difference to ask which
# of the two, if either, hurts.
#
# ## 2. Table 6 as printed, and what we must decide
#
# `plancomm.paper.TABLE_6_CONVERGED` holds the table as data. We print it in the paper's row
# order with the paper's labels:

# %%
printed = pd.DataFrame(
    [
        {
            "Message Range": "0-1" if (k, m) == (3, 10) else f"0-{k - 1}",
            "Message Count Per Step": m,
            "Converged to >1% Success Rate": "Yes" if v else "No",
            "our reading (K, M)": f"({k}, {m})",
        }
        for (k, m), v in paper.TABLE_6_CONVERGED.items()
    ]
)
display(printed.style.hide())
print(paper.TABLE_6_NOTES)

# %% [markdown]
# Three things in this table need a decision before it can be tested.
#
# **A duplicated row.** "0-1, 10" appears twice, the second time as the last row of the 0-2
# block, where every other block lists its own range. We read the second one as "0-2, 10"
# (the value is "No" either way, so the reading changes no verdict).
#
# **Text against table.** The text says that "a single token with a range of 0-1 or 0-2
# reliably converged", but the table's row "0-2, 1" says No. We test the table (0-2, 1: No)
# and report the text's version beside it: if our 0-2 single-token runs converge, the text is
# right and the table wrong.
#
# **What is "converged to >1% success"?** The paper does not say in which environment, with
# which evaluation, or how many seeds "reliably" needs. We take the setting of Section 4, the
# fully observable $6 \times 6$ grid (the only one in which the paper's LDC reaches a high
# success rate), and *greedy* evaluation (the most likely action and the most likely message at
# every step). The choice of evaluation is not a detail. A policy that has learnt nothing still
# *samples* close-to-uniform random actions, and on $6 \times 6$ random actions reach the goals
# by accident in a large fraction of episodes (Chapter 1), far above 1%: under sampled
# evaluation every configuration would "converge" before training starts. An untrained *greedy*
# policy is deterministic and mostly fails, but it too can succeed now and then, on the layouts
# where its fixed habits happen to bring both agents onto different goals at once. So
# every run of our sweep is also evaluated *before* training ("greedy/init"), and we report
# the fraction of seeds above 1% ("converged", the paper's Yes = 1, No = 0) next to the
# continuous success rates, greedy and sampled.
#
# How weak is the criterion? We measure the untrained policies of all 20 message spaces
# now, with the seeds and episodes of the chapter's budget, and the random policy for
# comparison:

# %%
random_rate = play_episodes(
    RandomPolicy(seed=0), GridConfig(grid_size=6), budget.eval_episodes, seed=0
).success_rate
init_rows = []
for k in CAPACITY_RANGES:
    for m in CAPACITY_COUNTS:
        for seed in range(budget.seeds):
            cfg = RunSpec(
                "table6", "ldc", "6x6 FO", "rolling", seed, budget.capacity_env_steps, k, m
            ).config(budget)
            seed_everything(cfg.seed)  # the weights a run of this seed starts from
            untrained = make_agent(cfg)
            greedy = evaluate(untrained, cfg, cfg.eval_episodes, greedy=True)["success_rate"]
            sampled = (  # one seed is enough to make the point, and saves minutes
                evaluate(untrained, cfg, cfg.eval_episodes)["success_rate"] if seed == 0 else np.nan
            )
            init_rows.append({"K": k, "M": m, "seed": seed, "greedy": greedy, "sampled": sampled})
init = pd.DataFrame(init_rows)
init_summary = init.groupby(["K", "M"])[["greedy", "sampled"]].mean()
init_summary = init_summary.rename(columns={"sampled": "sampled (seed 0)"})
init_summary["greedy > 1% (fraction of seeds)"] = init.groupby(["K", "M"])["greedy"].apply(
    lambda s: (s > 0.01).mean()
)
init_summary.unstack("M").style.format("{:.1%}")

# %%
n_eval = budget.agent_eval_episodes
se_at_1 = math.sqrt(0.01 * 0.99 / n_eval)
print(f"a uniformly random policy on 6x6 succeeds in {random_rate:.1%} of episodes")
print(
    f"untrained LDC policies ({len(init)} = 20 message spaces x {budget.seeds} seed(s), "
    f"{n_eval} episodes each): sampled success (seed 0) {init['sampled'].min():.1%} to "
    f"{init['sampled'].max():.1%}; greedy success {init['greedy'].min():.1%} to "
    f"{init['greedy'].max():.1%}, above 1% in {(init['greedy'] > 0.01).mean():.0%} of them"
)
print(
    f"with {n_eval} evaluation episodes a success rate of exactly 1% is measured with a "
    f"standard error of {se_at_1:.2%}"
)

# %% [markdown]
# The sampled column confirms that the criterion cannot mean sampled evaluation: untrained
# policies sample nearly uniform actions, so they succeed at a rate comparable to the random
# policy's. Under greedy evaluation they succeed far less often, but the printed fraction of
# untrained policies above 1% is the criterion's false-positive rate before any learning: a
# "Yes" from one seed is weak evidence. We therefore report the greedy success rate itself,
# averaged over seeds, and its untrained level beside every Yes/No.
#
# ## 3. A small sweep, live
#
# The full sweep (Section 4) is 20 message spaces times several seeds, each run as long as the
# paper budget's `capacity_env_steps` (printed there): far too long for a notebook. Here we train four cells of it, $K \in
# \{2, 10\}$ by $M \in \{1, 4\}$, with exactly the runs' configuration
# (`RunSpec(...).config(budget)`, the rolling A2C scheme of Chapter 2, fully observable
# $6 \times 6$) but the chapter's budget. Each run is evaluated as the sweep's runs are: greedy
# and sampled after training, greedy before.

# %%
LIVE = [(2, 1), (2, 4), (10, 1), (10, 4)]


def run_live(k, m, seed, scheme="rolling", label=None, plain=True, run_budget=None, overrides=None):
    """Train one run of the capacity sweep at ``run_budget`` (default: the chapter's budget);
    returns (row, curve). ``plain=False`` for a modified agent, whose untrained level is
    measured afresh; ``overrides`` are Config fields to change (e.g. a loss coefficient)."""
    run_budget = run_budget or budget
    spec = RunSpec("table6", "ldc", "6x6 FO", scheme, seed, run_budget.capacity_env_steps, k, m)
    cfg = dataclasses.replace(spec.config(run_budget), **(overrides or {}))
    if plain and scheme == "rolling" and run_budget == budget:  # the weights of Section 2's table
        before = init.set_index(["K", "M", "seed"]).loc[(k, m, seed), "greedy"]
    else:
        seed_everything(cfg.seed)
        untrained = a2c_module.make_agent(cfg)  # (what `train` builds, patched or not)
        before = evaluate(untrained, cfg, cfg.eval_episodes, greedy=True)["success_rate"]
    result = train(cfg, progress=False)
    label = label or f"K={k}, M={m}" + ("" if scheme == "rolling" else f", {scheme} scheme")
    row = {
        "run": label,
        "K": k,
        "M": m,
        "scheme": scheme,
        "seed": seed,
        "greedy": evaluate(result.agent, cfg, cfg.eval_episodes, greedy=True)["success_rate"],
        "sampled": evaluate(result.agent, cfg, cfg.eval_episodes)["success_rate"],
        "greedy/init": before,
        "train s": result.wall_s,
        "agent": type(result.agent).__name__,
    }
    curve = pd.DataFrame(result.metrics).assign(run_id=f"{label}/seed{seed}", seed=seed, run=label)
    return row, curve


live_rows, live_curves = [], []
for k, m in LIVE:
    for seed in range(budget.seeds):
        row, curve = run_live(k, m, seed)
        live_rows.append(row)
        live_curves.append(curve)
live = pd.DataFrame(live_rows)
live["converged"] = live["greedy"] > 0.01
live.set_index(["run", "seed"]).drop(columns=["K", "M", "scheme", "agent"])

# %% [markdown]
# ### Why the full sweep uses the rolling scheme only
#
# The paper updates "at the end of each episode" (our `episode` scheme); the book's sweep
# runs only the `rolling` scheme (`plancomm.experiments.TABLE6_SCHEMES`). The reason recorded
# there is that the episode scheme did not train even the 1-bit agent within the sweep's
# budget. Here is that measurement repeated at this chapter's budget: the 1-bit agent trained
# with the episode scheme, with the same seeds and steps as above.

# %%
print("the sweep's schemes:", TABLE6_SCHEMES)
episode_rows = []
for seed in range(budget.seeds):
    row, curve = run_live(2, 1, seed, scheme="episode")
    episode_rows.append(row)
    live_curves.append(curve)
episode = pd.DataFrame(episode_rows)
scheme_table = pd.concat([live[(live["K"] == 2) & (live["M"] == 1)], episode])
display(scheme_table.groupby("scheme")[["greedy", "sampled", "greedy/init", "train s"]].mean())
for scheme, sub in scheme_table.groupby("scheme"):
    print(f"{scheme}: greedy success per seed {', '.join(f'{v:.1%}' for v in sub['greedy'])}")

# %%
rates = scheme_table.groupby("scheme")["greedy"].mean()
if rates["rolling"] == rates["episode"]:
    print(f"at {budget.capacity_env_steps:,} steps both schemes give {rates['rolling']:.1%}")
else:
    better = "rolling" if rates["rolling"] > rates["episode"] else "episode"
    print(
        f"at {budget.capacity_env_steps:,} steps the {better} scheme gives the higher mean "
        f"greedy success ({rates[better]:.1%} against {rates.drop(better).iloc[0]:.1%}), from "
        f"{budget.seeds} seed(s) each"
    )

# %% [markdown]
# A sweep whose reference cell, the 1-bit agent, does not learn would print "No" everywhere
# and test nothing; that is the reason for the choice. With few seeds and short runs the
# comparison above is itself noisy (at the smoke budget it is pure noise), so read it with the
# per-seed values printed above it.
#
# The learning curves of the live runs: the training success rate of the *sampled* policy,
# averaged in bins of environment steps (`results.binned_curves`, each update weighted by the
# episodes it finished), with the random policy's level for reference. Each curve starts at its
# second bin: until every environment has run for 200 steps only successful episodes can end,
# so a first bin that closes before the first time-outs would read close to 100%.


# %%
def after_first_bin(binned: pd.DataFrame) -> pd.DataFrame:
    """Binned curves without their first bin (which can hold only early successes)."""
    return binned[binned["env_steps"] > binned["env_steps"].min()]


LEVEL_STYLES = {  # the reference lines of this chapter's figures, named in their legends
    "uniformly random policy": {"color": "0.3", "ls": ":", "lw": 1.4},
    "the paper's 1% criterion": {"color": "tab:red", "ls": "--", "lw": 1.2},
    "mean greedy success before training": {"color": "0.3", "ls": "-.", "lw": 1.2},
}


def level_handles(levels: dict) -> list[Line2D]:
    """Legend entries, nothing drawn, for the reference lines ``levels`` (name -> y)."""
    return [Line2D([], [], label=name, **LEVEL_STYLES[name]) for name in levels]


def draw_levels(ax, levels: dict, legend: bool = True) -> None:
    """Horizontal lines at ``levels`` (name -> y) on ``ax`` and, with ``legend``, their names
    appended to the legend beside it (rather than written over the data)."""
    for name, y in levels.items():
        ax.axhline(y, zorder=1, **LEVEL_STYLES[name])
    if legend:
        old = ax.get_legend()
        ax.legend(
            [*old.legend_handles, *level_handles(levels)],
            [*(t.get_text() for t in old.get_texts()), *levels],
            title=old.get_title().get_text(),
            loc="upper left",
            bbox_to_anchor=(1.0, 1.0),
            frameon=False,
        )


rolling_cfg = RunSpec(
    "table6", "ldc", "6x6 FO", "rolling", 0, budget.capacity_env_steps, 2, 1
).config(budget)
print(
    f"the first time-outs of a rolling run come after {rolling_cfg.num_envs} environments x "
    f"{rolling_cfg.max_cycles} steps = {rolling_cfg.num_envs * rolling_cfg.max_cycles:,} env "
    f"steps; a bin of the live curves is {budget.capacity_env_steps / 20:,.0f} steps wide, one "
    f"of the paper-budget curves (Section 4) {get_budget('paper').capacity_env_steps / 40:,.0f}"
)
live_binned = binned_curves(pd.concat(live_curves, ignore_index=True), bins=20, by=("run",))
live_binned = after_first_bin(live_binned)
run_order = list(dict.fromkeys(c["run"].iloc[0] for c in live_curves))  # order of training
live_binned = live_binned.sort_values(
    ["run", "env_steps"],
    key=lambda col: (
        col.map({name: i for i, name in enumerate(run_order)}) if col.name == "run" else col
    ),
)
fig = plots.plot_learning_curves(
    live_binned.assign(panel=f"6x6 fully observable, {budget.name} budget"),
    col="panel",
    hue="run",
    panel_inches=6.5,
    ylabel="training success rate (sampled)",
)
draw_levels(fig.axes[0], {"uniformly random policy": random_rate})

# %% [markdown]
# **Figure 1.** Training success rate (sampled actions and messages) of the live runs against
# environment steps, mean over seeds with a 95% bootstrap band (with a single seed, no band);
# the dotted line is a uniformly random policy. An untrained network samples nearly uniform
# actions, so learning shows as a rise above that line. The first bin is left out (see above).

# %%
live_summary = live.groupby("run", sort=False)[["greedy", "sampled", "greedy/init"]].mean()
live_summary["converged seeds"] = live.groupby("run", sort=False)["converged"].sum()
display(live_summary)
print(
    f"live sweep: {len(live)} runs of {budget.capacity_env_steps:,} steps in "
    f"{live['train s'].sum():.0f} s of training; greedy success ranges from "
    f"{live_summary['greedy'].min():.1%} to {live_summary['greedy'].max():.1%} across the "
    f"four message spaces"
)

# %% [markdown]
# With a handful of seeds and a fraction of the paper's steps, these four cells cannot decide
# anything; they show what one run of the sweep is. The decision is for the full sweep.
#
# ## 4. The full sweep at the paper budget
#
# The sweep of `plancomm.experiments.registry(budget, only=["table6"])` at the paper budget
# is committed in `data/results/paper/table6`. It is regenerated (resumably, skipping
# finished runs) by
#
# ```
# python -m plancomm reproduce --budget paper --only table6 --jobs 2 --out data/results/paper
# ```
#
# The cell below reads whatever is there; while the sweep is still running it shows the
# finished runs, and without any it skips the figures.

# %%
paper_budget = get_budget("paper")
expected = registry(paper_budget, only=["table6"])
root = paper_results_dir()
on_disk = load_results(root, "table6")
# a run counts only if it has exactly the expected settings (the same test as `reproduce`)
found = [r for spec in expected if (r := load_result(root, spec)) is not None]
shown = root.relative_to(repo_root()) if root.is_relative_to(repo_root()) else root
print(f"{len(found)} of {len(expected)} expected runs present in {shown}")
if len(on_disk) > len(found):
    print(f"({len(on_disk) - len(found)} finished runs with other settings ignored)")
print(
    f"expected: {len(CAPACITY_RANGES) * len(CAPACITY_COUNTS)} message spaces x "
    f"{paper_budget.seeds} seeds, {paper_budget.capacity_env_steps:,} environment steps each, "
    f"scheme {', '.join(TABLE6_SCHEMES)}, {paper_budget.agent_eval_episodes} evaluation episodes"
)
if found:
    print("budgets of the runs found:", dict(Counter(r["budget"] for r in found)))
    print("environment steps trained:", sorted({r["env_steps"] for r in found}))
have_runs = bool(found)

# %%
if have_runs:
    ev = evaluations_frame(found)
    ev = ev[ev["ablate"].isin(["none", "init"])]
    ev["condition"] = ev["mode"] + "/" + ev["ablate"]
    runs = ev.pivot_table(
        index=["run_id", "message_range", "message_count", "seed"],
        columns="condition",
        values="success_rate",
    ).reset_index()
    runs = runs.rename(columns={"greedy/none": "greedy", "sampled/none": "sampled"})
    runs["converged"] = (runs["greedy"] > 0.01).astype(float)
    runs["message_bits"] = runs["message_count"] * np.log2(runs["message_range"])
    runs["input_width"] = [
        OBS_WIDTH + message_input_dim(m, k)
        for k, m in zip(runs["message_range"], runs["message_count"], strict=True)
    ]
    cells = runs.groupby(["message_range", "message_count"])
    per_cell = cells[["greedy", "sampled", "greedy/init", "converged"]].mean()
    per_cell["seeds"] = cells.size()
    per_cell["paper"] = [
        {True: "Yes", False: "No"}.get(paper.TABLE_6_CONVERGED.get(key), "not in paper")
        for key in per_cell.index
    ]
    display(
        per_cell.style.format(
            {c: "{:.1%}" for c in ("greedy", "sampled", "greedy/init")} | {"converged": "{:.2f}"}
        )
    )
else:
    print("no table6 runs yet: the figures and tables of Sections 4 and 5 are skipped")

# %%
if have_runs:
    fig = plots.plot_capacity_grid(
        runs,
        paper.TABLE_6_CONVERGED,
        value="greedy",
        notes={(3, 1): " *", (3, 10): " †"},
        count_label="seeds",
    )

# %% [markdown]
# **Figure 2.** Left: our paper-budget sweep, one cell per message space (rows: the token's
# range, $K$ symbols; columns: tokens per step $M$), coloured by the mean greedy success rate
# over seeds and annotated with it and with the number of seeds whose greedy success exceeds
# 1% out of the seeds present ("no runs" where none has finished). Right: the paper's Table 6
# on the same grid; \* marks "0-2, 1", which the paper's text calls converged; † marks the row
# printed as "0-1, 10", read as "0-2, 10".
#
# `plancomm.report.table_rows` turns the same runs into one row per number of the paper: the
# fraction of converged seeds (the paper's Yes = 1, No = 0) with a bootstrap CI over seeds
# and a verdict ("reproduced" when the paper's 0 or 1 lies within our CI widened by 0.2,
# "partly" within twice that). The three message spaces the paper does not list have no row.

# %%
if have_runs:
    t6 = pd.DataFrame([r for r in table_rows(found) if r["table"] == "6"])
    shown_cols = ["condition", "paper", "mean", "ci_low", "ci_high", "n_seeds", "verdict"]
    display(t6[shown_cols].style.format(precision=2).hide())
    counts = t6["verdict"].value_counts()
    print(", ".join(f"{v}: {n}" for v, n in counts.items()), f"(of {len(t6)} rows)")
    k3m1 = per_cell.loc[(3, 1)] if (3, 1) in per_cell.index else None
    if k3m1 is not None:
        side = "the text's (converged)" if k3m1["converged"] >= 0.5 else "the table's (No)"
        print(
            f"0-2, 1 token: {k3m1['converged']:.0%} of {int(k3m1['seeds'])} seeds converged, "
            f"mean greedy success {k3m1['greedy']:.1%}: on our runs {side} version holds"
        )

# %% [markdown]
# ### Learning curves by the size of the message space
#
# To see *when* capacity matters, if it does, we group the 20 message spaces by their size in
# bits, $\log_2 K^M = M \log_2 K$, into five groups, and average the training curves of every
# run in a group (so a group's band covers both seeds and message spaces).

# %%
SIZE_GROUPS = [
    (0.0, 1.0, "1 bit"),
    (1.0, 4.0, "1.6-4 bits"),
    (4.0, 10.0, "4.6-10 bits"),
    (10.0, 30.0, "13-27 bits"),
    (30.0, 70.0, "33-66 bits"),
]


def size_group(bits: float) -> str:
    """The label of the size group a message space of ``bits`` bits falls in."""
    return next(label for lo, hi, label in SIZE_GROUPS if lo < bits <= hi + 1e-9)


if have_runs:
    curves = curves_frame(root, found)
    curves["size"] = [
        size_group(m * math.log2(k))
        for k, m in zip(curves["message_range"], curves["message_count"], strict=True)
    ]
    binned = after_first_bin(binned_curves(curves, bins=40, by=("size",)))
    order = [label for *_, label in SIZE_GROUPS if label in set(binned["size"])]
    binned["size"] = pd.Categorical(binned["size"], order, ordered=True)
    binned = binned.sort_values(["size", "env_steps"])
    panel = "6x6 fully observable, paper budget"
    fig = plots.plot_learning_curves(
        binned.assign(panel=panel, size=binned["size"].astype(str)),
        col="panel",
        hue="size",
        panel_inches=6.5,
        ylabel="training success rate (sampled)",
    )
    draw_levels(fig.axes[0], {"uniformly random policy": random_rate})

# %% [markdown]
# **Figure 3.** Training success rate (sampled policy) of the paper-budget sweep, grouped by
# the size of the message space in bits: the mean over every run in the group with a 95%
# bootstrap band; the dotted line is a uniformly random policy. The "1 bit" group is the
# paper's LDC alone. The first bin is left out, as in Figure 1: it closes before the first
# time-outs (the numbers printed above Figure 1), so it holds only early successes.

# %%
if have_runs:
    init_level = runs["greedy/init"].mean()
    capacity_levels = {
        "uniformly random policy": random_rate,
        "the paper's 1% criterion": 0.01,
        "mean greedy success before training": init_level,
    }
    fig = plots.plot_capacity_scatter(runs, x="message_bits", y="greedy")
    draw_levels(fig.axes[0], capacity_levels)
    fig.axes[0].yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))

# %% [markdown]
# **Figure 4.** Greedy success rate after training against the size of the message space
# ($M \log_2 K$ bits): one dot per seed, one diamond per message space at its mean, coloured by
# the number of symbols $K$. The red dashed line is the paper's 1% threshold, the dash-dotted
# line the mean greedy success of the same networks before training, and the dotted line the
# uniformly random policy (whose actions are sampled, so it is a yardstick, not a greedy
# level).
#
# ## 5. Why? The input, the output, or nothing at all
#
# The paper's explanation, "a larger message space dramatically increases the dimensionality of
# the joint action-observation space", can mean two different mechanisms in our agent:
#
# * **the input**: the receiver's first layer gets $M \cdot K$ more inputs. At the start of
#   training messages carry no information, so this is pure noise added to the observation,
#   and it is the same noise in the critic, which shares the hidden layers;
# * **the output**: the message loss has $M$ score-function terms $A_t \nabla \log
#   \pi(m^k_t)$, each a sampled, advantage-weighted term like the action's, so the message
#   term's share of the gradient that reaches the shared hidden layers grows with $M$.
#
# Both can be measured on the untrained networks, without training anything: the fraction of the
# first layer's pre-activation variance that comes from (uniformly random) received messages,
# and the ratio of the gradient norms, at the shared layers, of the message term
# ($\beta = 0.1$ included) and of the action term, on one rollout of each network.

# %%
structure_rows = []
for k in CAPACITY_RANGES:
    for m in CAPACITY_COUNTS:
        for seed in range(budget.seeds):
            cfg = RunSpec("table6", "ldc", "6x6 FO", "rolling", seed, 1, k, m).config(budget)
            seed_everything(cfg.seed)
            agent = make_agent(cfg)
            runner = Runner(agent, cfg, cfg.num_envs, seed=cfg.seed)
            runner.reset()
            batch = collect_rollout(runner)
            flat = {
                key: getattr(batch.steps, key).flatten(0, 1)
                for key in ("stack", "received", "actions", "messages")
            }
            flat["returns"] = batch.returns.flatten(0, 1)
            out = agent(flat["stack"], flat["received"])
            advantage = (flat["returns"] - out.value).detach()
            logp, _ = log_prob_entropy(out.action_logits, flat["actions"])
            m_logp, _ = log_prob_entropy(out.message_logits, flat["messages"])
            shared = list(agent.trunk.parameters())
            norms = []
            for term in (
                -(advantage * logp).mean(),
                -cfg.message_coef * (advantage * m_logp.sum(-1)).mean(),
            ):
                grads = torch.autograd.grad(term, shared, retain_graph=True)
                norms.append(float(torch.sqrt(sum((g**2).sum() for g in grads))))
            with torch.no_grad():  # first layer: observation part and message part
                weight = agent.trunk.layers[0].weight  # (agents, inputs, units)
                from_obs = torch.einsum("nai,aio->nao", flat["stack"], weight[:, :OBS_WIDTH])
                noise = torch.randint(0, k, flat["received"].shape)
                from_msg = torch.einsum(
                    "nai,aio->nao", message_features(noise, k), weight[:, OBS_WIDTH:]
                )
                var_obs, var_msg = from_obs.var(0).mean(), from_msg.var(0).mean()
            structure_rows.append(
                {
                    "K": k,
                    "M": m,
                    "seed": seed,
                    "message share of first-layer variance": float(var_msg / (var_obs + var_msg)),
                    "message / action gradient norm": norms[1] / norms[0],
                }
            )
structure = pd.DataFrame(structure_rows).groupby(["K", "M"]).mean().drop(columns="seed")
structure.unstack("M").style.format("{:.2f}")

# %%
by_m = structure.groupby("M").mean()
by_k = structure.groupby("K").mean()
for name in structure.columns:
    print(
        f"{name}: from {by_m[name].iloc[0]:.2f} (M=1) to {by_m[name].iloc[-1]:.2f} (M=10) "
        f"averaged over K; from {by_k[name].iloc[0]:.2f} (K=2) to {by_k[name].iloc[-1]:.2f} "
        f"(K=100) averaged over M"
    )
growth = {
    name: (by_m[name].iloc[-1] / by_m[name].iloc[0], by_k[name].iloc[-1] / by_k[name].iloc[0])
    for name in structure.columns
}
display(
    Markdown(
        "From one token to ten, "
        + " and ".join(f"the {name} grows {g_m:.1f}-fold" for name, (g_m, _) in growth.items())
        + "; from 2 symbols to 100 they grow "
        + " and ".join(f"{g_k:.1f}-fold" for _, g_k in growth.values())
        + "."
    )
)

# %% [markdown]
# Both structural quantities grow more with the number of tokens $M$ than with the number of
# symbols $K$, by the factors just printed. The reason for the input is that a one-hot token
# has exactly one non-zero entry whatever $K$ is, so $M$ tokens add $M$ random weights to each
# unit's input (the layer's initialisation scales all its weights, observation and message
# alike, by the same $1/\sqrt{\text{width}}$, so the width cancels in the share). For the
# output, each token
# adds one score-function term, whose size barely depends on $K$. So if capacity hurts through
# either mechanism, success should fall with $M$ at fixed $K$ much more than with $K$ at fixed
# $M$. A fall with $K$ at fixed $M$ would point to neither mechanism, but to the width of the
# input or the vocabulary of each token; the $M$ direction tells those two apart, since the
# width grows with $M$ as much as with $K$.
#
# ### What the sweep shows

# %%
if have_runs:
    fig = plots.plot_capacity_effects(runs, y="greedy")
    for ax in fig.axes:  # the legends beside the panels, off the bands
        sns.move_legend(ax, "upper left", bbox_to_anchor=(1.01, 1), frameon=False)
        draw_levels(ax, capacity_levels, legend=False)
        ax.yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))
    fig.legend(
        handles=level_handles(capacity_levels), loc="outside lower center", ncols=3, frameon=False
    )

# %% [markdown]
# **Figure 5.** Greedy success rate of the paper-budget sweep. Left: against the tokens per
# step $M$, one line per number of symbols $K$; right: against $K$, one line per $M$. Lines are
# means over seeds with 95% bootstrap bands, dots single seeds; both x axes are logarithmic.
# The horizontal lines are those of Figure 4: the random policy, the paper's 1% criterion and
# the mean greedy success before training, named below the panels.
#
# To put numbers on the two directions we fit, to the per-seed greedy success rates,
#
# $$\text{success} \approx a + b_K \log_2 K + b_M \log_2 M,$$
#
# and resample the seeds within each message space (a stratified bootstrap) to get 95%
# intervals for the slopes. The finished sweep is a full factorial ($5 \times 4$ cells), so
# the two slopes are estimated independently of each other. A straight line in $\log_2$ is a
# summary, not a model: Figure 5 shows whether it is a fair one. The same fit is made to the
# converged indicator.


# %%
def capacity_slopes(data: pd.DataFrame, y: str, resamples: int = 2000, seed: int = 0):
    """OLS slopes of ``y`` on log2 K and log2 M with a stratified bootstrap over seeds (the
    seeds of each message space are resampled within it)."""
    X = np.column_stack(
        [np.ones(len(data)), np.log2(data["message_range"]), np.log2(data["message_count"])]
    )
    values = data[y].to_numpy(dtype=float)
    groups = [
        np.asarray(ix) for ix in data.groupby(["message_range", "message_count"]).indices.values()
    ]
    rng = np.random.default_rng(seed)

    def fit(rows: np.ndarray) -> np.ndarray:
        return np.linalg.lstsq(X[rows], values[rows], rcond=None)[0][1:]

    draws = np.array(
        [
            fit(np.concatenate([g[rng.integers(0, g.size, g.size)] for g in groups]))
            for _ in range(resamples)
        ]
    )
    estimate = fit(np.arange(len(data)))
    low, high = np.quantile(draws, [0.025, 0.975], axis=0)
    return {name: (estimate[i], low[i], high[i]) for i, name in enumerate(("b_K", "b_M"))}


def describe(name: str, est: float, low: float, high: float, unit: str) -> str:
    sign = "negative" if high < 0 else "positive" if low > 0 else "indistinguishable from 0"
    return f"{name} = {est:+.3f} {unit} [95% CI {low:+.3f}, {high:+.3f}]: {sign}"


seeds_per_cell = (
    runs.groupby(["message_range", "message_count"]).size() if have_runs else pd.Series()
)
enough = (
    have_runs
    and runs["message_range"].nunique() > 1
    and runs["message_count"].nunique() > 1
    and seeds_per_cell.min() >= 2
)
slopes = {}
if enough:
    print(
        f"{len(runs)} runs in {len(seeds_per_cell)} message spaces, "
        f"{seeds_per_cell.min()} to {seeds_per_cell.max()} seeds each"
    )
    for y, unit in (("greedy", "success per doubling"), ("converged", "P(converged) per doubling")):
        slopes[y] = capacity_slopes(runs, y)
        for name, (est, low, high) in slopes[y].items():
            print(f"{y}: " + describe(name, est, low, high, unit))
elif have_runs:
    print(
        "not enough runs for the slopes: they need two or more values of K and of M and at "
        f"least 2 seeds in every message space present (now {seeds_per_cell.min()} to "
        f"{seeds_per_cell.max()})"
    )
else:
    print("no runs: no slopes")

# %% [markdown]
# A second, model-free look at the input: some message spaces have the *same* input width but
# different numbers of tokens. Their messages enter the network through equally many numbers,
# so any difference among them is not the width of the input:

# %%
if have_runs:
    same_width = runs[runs["input_width"].isin([OBS_WIDTH + 10, OBS_WIDTH + 20, OBS_WIDTH + 100])]
    rows = []
    for (width, k, m), g in same_width.groupby(["input_width", "message_range", "message_count"]):
        ci = mean_ci(g["greedy"].to_numpy())
        rows.append(
            {
                "message width": width - OBS_WIDTH,
                "K": k,
                "M": m,
                "seeds": len(g),
                "greedy": ci.estimate,
                "ci low": ci.low,
                "ci high": ci.high,
                "converged": g["converged"].mean(),
            }
        )
    if rows:
        display(
            pd.DataFrame(rows)
            .style.format(
                {"greedy": "{:.1%}", "ci low": "{:.1%}", "ci high": "{:.1%}", "converged": "{:.2f}"}
            )
            .hide()
        )

# %% [markdown]
# ### Separating input from output: a live intervention
#
# The structural measurements showed that the input noise and the loss terms both grow with
# $M$, so the sweep alone cannot tell them apart. An intervention can. Take $K = 10, M = 4$ and
# build two half-way agents:
#
# * **hears all, learns one**: the receiver hears all four tokens, but only the first is
#   produced by the network; the other three are drawn uniformly at random at every step
#   (constant logits, so they add no term to the gradient). The input is the full model's; the
#   loss is the one-token model's.
# * **learns all, hears one**: the speaker produces and is trained on all four tokens, but the
#   receiver hears only the first. The loss is the full model's; the input is the one-token
#   model's.
#
# `train` builds its agent with `make_agent(cfg)` (the name `plancomm.a2c` imports from
# `plancomm.config`); for these runs we swap that function for one that builds the variant
# (with `unittest.mock.patch`, only for the call).


# %%
class HearsAllLearnsOne(LDCAgent):
    """Tokens 2..M are uniform noise drawn at every step: heard, but never learnt."""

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
    """All M tokens are produced and trained; the receiver's input is the first token only."""

    def __init__(self, obs_dim, frames, hidden, layers, message_range, message_count):
        super().__init__(obs_dim, frames, hidden, layers, message_range, message_count)
        self.trunk = Trunk(obs_dim * frames + message_input_dim(1, message_range), hidden, layers)

    def forward(self, obs_stack, received, **_):
        return super().forward(obs_stack, received[..., :1])


@contextlib.contextmanager
def agent_class(cls):
    """Make ``train`` build ``cls`` instead of the standard agent."""

    with mock.patch.object(a2c_module, "make_agent", cls.from_config):
        yield


intervention_rows = []
for cls in (HearsAllLearnsOne, LearnsAllHearsOne):
    for seed in range(budget.seeds):
        with agent_class(cls):
            row, _ = run_live(10, 4, seed, label=f"K=10, M=4, {cls.__name__}", plain=False)
        intervention_rows.append(row)
intervention = pd.concat([live[live["K"] == 10], pd.DataFrame(intervention_rows)])
order = ["K=10, M=1", "K=10, M=4", "K=10, M=4, HearsAllLearnsOne", "K=10, M=4, LearnsAllHearsOne"]
summary = intervention.groupby("run")[["greedy", "sampled"]].agg(["mean", "min", "max"]).loc[order]
summary

# %%
spreads = {
    mode: live.groupby("run")[mode].agg(lambda s: s.max() - s.min()).mean()
    for mode in ("greedy", "sampled")
}
means = intervention.groupby("run")[["greedy", "sampled"]].mean().loc[order]
trained = intervention.groupby("run")["agent"].first().loc[order]
print("classes trained:", "; ".join(f"{run}: {cls}" for run, cls in trained.items()))
for mode in ("sampled", "greedy"):
    print(
        f"{mode} success, mean over {budget.seeds} seed(s) at {budget.capacity_env_steps:,} "
        f"steps: " + "; ".join(f"{name}: {value:.1%}" for name, value in means[mode].items())
    )
    print(
        f"  the mean seed-to-seed spread (max - min) of {mode} success within a live message "
        f"space is {spreads[mode]:.1%}; the interventions differ from the full model by "
        f"{means[mode].iloc[2] - means[mode].iloc[1]:+.1%} (hears all, learns one) and "
        f"{means[mode].iloc[3] - means[mode].iloc[1]:+.1%} (learns all, hears one)"
    )

# %% [markdown]
# If the input noise were the culprit, "hears all, learns one" would do as badly as the full
# model and "learns all, hears one" as well as the one-token model; if the loss were, the
# other way round. One asymmetry of the design matters for reading it. "Hears all, learns one"
# draws its three extra tokens at random at every step, in greedy evaluation too, so its
# greedy receivers hear noise and act partly at random, and a policy that acts partly at random
# escapes the loops a deterministic one gets stuck in (Chapter 2). Its greedy rate measures
# that noise as well as the mechanism; the sampled rates, drawn at random in every variant
# alike, are the fair comparison. At this chapter's budget the runs are short and the seeds
# few, so compare the differences with the printed seed-to-seed spread before reading anything
# into them; Exercise 2 sizes the intervention at the paper budget.
#
# ## What we found


# %%
def ci_text(triple: tuple[float, float, float]) -> str:
    est, low, high = triple
    return f"{est:+.3f} per doubling [95% CI {low:+.3f}, {high:+.3f}]"


if enough and {(2, 1), (3, 1), (max(CAPACITY_RANGES), max(CAPACITY_COUNTS))} <= set(per_cell.index):
    majority = per_cell[per_cell["converged"] > 0.5]
    not_reproduced = int((t6["verdict"] == "not reproduced").sum())
    b_k, b_m = slopes["greedy"]["b_K"], slopes["greedy"]["b_M"]
    widest_cell = per_cell.loc[(max(CAPACITY_RANGES), max(CAPACITY_COUNTS))]
    (share_m, share_k), (grad_m, grad_k) = growth.values()
    display(
        Markdown(
            f"On our paper-budget sweep the paper's Table 6 is not reproduced: {len(majority)} of "
            f"the {len(per_cell)} message spaces converge (greedy success above 1%) in a majority "
            f"of their seeds, the 1-bit agent in {per_cell.loc[(2, 1), 'converged']:.0%} of its "
            f"{int(per_cell.loc[(2, 1), 'seeds'])}, and {not_reproduced} of the table's {len(t6)} "
            f'rows are not reproduced; "0-2, 1", No in the table and converged in the text, '
            f"converges in {per_cell.loc[(3, 1), 'converged']:.0%} of its seeds. The criterion "
            f"hardly tests learning: {(init['greedy'] > 0.01).mean():.0%} of the untrained greedy "
            f"policies of Section 2 already pass it, and untrained sampled policies succeed in "
            f"{init['sampled'].min():.1%} to {init['sampled'].max():.1%} of the episodes, beside "
            f"the random policy's {random_rate:.1%}. Capacity does cost success: mean greedy "
            f"success is {per_cell.loc[(2, 1), 'greedy']:.1%} for the single bit and "
            f"{widest_cell['greedy']:.1%} for {max(CAPACITY_COUNTS)} tokens of "
            f"{max(CAPACITY_RANGES)} symbols, and it changes by {ci_text(b_m)} of the tokens per "
            f"step $M$ and by {ci_text(b_k)} of the symbols per token $K$, so a doubling of $M$ "
            f"costs {b_m[0] / b_k[0]:.1f} times as much as a doubling of $K$, where the input "
            f"width $M \\cdot K$ alone would make the two equal. At initialisation the message's "
            f"share of the first layer's variance and its term's share of the gradient grow "
            f"{share_m:.1f}- and {grad_m:.1f}-fold from one token to ten, and {share_k:.1f}- and "
            f"{grad_k:.1f}-fold from 2 symbols to 100. In the live intervention at this budget "
            f"({budget.seeds} seed(s) of {budget.capacity_env_steps:,} steps, with $K = 10$), "
            f"sampled success is {means.loc[order[0], 'sampled']:.1%} with one token, "
            f"{means.loc[order[1], 'sampled']:.1%} with four, "
            f"{means.loc[order[2], 'sampled']:.1%} when all four are heard but one is learnt and "
            f"{means.loc[order[3], 'sampled']:.1%} when all four are learnt but one is heard, "
            f"against a mean seed-to-seed spread of {spreads['sampled']:.1%}."
        )
    )
    if len(found) < len(expected):
        print(f"(from {len(found)} of {len(expected)} runs: the sweep is not finished)")
else:
    print("the paper-budget sweep is not (sufficiently) present: no findings from it")

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Make the criterion honest: call a run converged only if its greedy success
# after training exceeds both 1% and its own untrained level by more than two binomial standard
# errors. Recompute the converged fraction per message space from `runs` and compare with the
# paper's criterion. Which cells change? The cell below does it for the committed sweep.

# %%
if have_runs:
    n_ex1 = paper_budget.agent_eval_episodes
    p1, p0 = runs["greedy"], runs["greedy/init"]
    se_ex1 = np.sqrt(p1 * (1 - p1) / n_ex1 + p0 * (1 - p0) / n_ex1)
    honest = runs.assign(honest=((p1 > 0.01) & (p1 - p0 > 2 * se_ex1)).astype(float))
    ex1 = honest.groupby(["message_range", "message_count"])[["converged", "honest"]].mean()
    changed = ex1[ex1["converged"] != ex1["honest"]]
    if len(changed):
        display(changed)
    display(
        Markdown(
            f"Under the honest criterion {int(honest['honest'].sum())} of {len(honest)} runs "
            f"converge, against {int(honest['converged'].sum())} under the paper's; "
            f"{len(changed)} of the {len(ex1)} message spaces change"
            + (
                ": " + ", ".join(space_label(k, m) for k, m in changed.index)
                if len(changed)
                else ""
            )
            + "."
        )
    )

# %% [markdown]
# <details><summary>Solution</summary>
#
# The standard error of a rate $p$ from $n$ episodes is $\sqrt{p(1-p)/n}$; the difference of
# two independent rates has the square root of the sum of the two variances. A cell changes
# when one of its seeds passes 1% only just, or when its untrained policy was already near its
# trained level. The sentence above counts the cells that change on the committed sweep; where
# it counts none, every seed the paper's criterion accepts is also beyond the noise of its own
# evaluation, and the two criteria agree on this sweep. A cell that keeps all its seeds learnt
# something its untrained network could not do.
#
# </details>
#
# **Exercise 2.** Write the code that runs the intervention of Section 5 at the paper budget,
# with its number of seeds, without rebinding the global `budget` that the chapter's cells
# read. How long will it take on your machine, and which outcome would decide for the input,
# which for the output? The cell below estimates the time from this chapter's runs.

# %%
ex2_budget = get_budget("paper")
ex2_runs = 4 * ex2_budget.seeds  # M = 1, M = 4 and the two half-way agents
ex2_seconds = (
    intervention["train s"].mean() * ex2_budget.capacity_env_steps / budget.capacity_env_steps
)
print(
    f"{ex2_runs} runs of {ex2_budget.capacity_env_steps:,} steps; training alone about "
    f"{ex2_seconds:.0f} s per run on this machine, {ex2_runs * ex2_seconds / 60:.0f} min in "
    f"all (extrapolated from this budget's mean of {intervention['train s'].mean():.1f} s per "
    f"run), plus {ex2_budget.agent_eval_episodes:,} evaluation episodes per run and mode"
)

# %% [markdown]
# <details><summary>Solution</summary>
#
# `run_live` takes the budget as an argument (`run_budget`), so nothing global changes, and the
# standard agent goes through `agent_class` too, which builds it exactly as `make_agent` does:
#
# ```python
# paper_runs_ex2 = []
# for seed in range(ex2_budget.seeds):
#     for m, cls in [(1, LDCAgent), (4, LDCAgent), (4, HearsAllLearnsOne),
#                    (4, LearnsAllHearsOne)]:
#         with agent_class(cls):
#             row, _ = run_live(10, m, seed, label=f"M={m}, {cls.__name__}", plain=False,
#                               run_budget=ex2_budget)
#         paper_runs_ex2.append(row)
# paper_runs_ex2 = pd.DataFrame(paper_runs_ex2)
# for run, g in paper_runs_ex2.groupby("run"):
#     ci = mean_ci(g["sampled"].to_numpy())
#     print(f"{run}: {ci.estimate:.1%} [{ci.low:.1%}, {ci.high:.1%}], {g['train s'].sum():.0f} s")
# ```
#
# The time is the printed estimate: training scales with the steps, and the evaluation of each
# run adds a fixed cost on top. The decision needs the full model to be worse than
# $K = 10, M = 1$ first; without that there is nothing to explain. The input is the culprit if
# "hears all, learns one" does as badly as the full model and "learns all, hears one" as well
# as $M = 1$; the output (the loss) if it is the other way round; both, if each half-way agent
# recovers part of the gap. Judge "as badly" and "as well" by the bootstrap intervals of the
# *sampled* success rates: the greedy rate of "hears all, learns one" is lifted by the noise it
# hears (Section 5).
#
# </details>
#
# **Exercise 3.** The message entropy bonus `message_entropy_coef` is 0 in all runs (the paper
# mentions none). Predict how a positive bonus would change the structural measurement of
# Section 5 and the 1-bit agent's greedy success, then train `K=2, M=1` and `K=10, M=4` with
# `message_entropy_coef=0.01` at the chapter's budget and check. The cell below trains them,
# with the seeds of Section 3.

# %%
ex3_rows = []
for ex3_k, ex3_m in [(2, 1), (10, 4)]:
    for ex3_seed in range(budget.seeds):
        ex3_row, ex3_curve = run_live(
            ex3_k,
            ex3_m,
            ex3_seed,
            label=f"K={ex3_k}, M={ex3_m}",
            overrides={"message_entropy_coef": 0.01},
        )
        ex3_rows.append(
            {**ex3_row, "message entropy (last update)": ex3_curve["message_entropy"].iloc[-1]}
        )
ex3 = (
    pd.DataFrame(ex3_rows)
    .groupby("run")[["greedy", "sampled", "message entropy (last update)"]]
    .mean()
)
ex3_base = live.groupby("run")[["greedy", "sampled"]].mean().loc[ex3.index]
ex3_change = ex3[["greedy", "sampled"]] - ex3_base
display(
    pd.concat(
        {"with the bonus": ex3, "without (Section 3)": ex3_base, "change": ex3_change}, axis=1
    )
)
display(
    Markdown(
        "With `message_entropy_coef=0.01` greedy success changes by "
        + " and ".join(f"{ex3_change.loc[run, 'greedy']:+.1%} ({run})" for run in ex3.index)
        + ", sampled success by "
        + " and ".join(f"{ex3_change.loc[run, 'sampled']:+.1%} ({run})" for run in ex3.index)
        + f", against a mean seed-to-seed spread of {spreads['greedy']:.1%} (greedy) and "
        f"{spreads['sampled']:.1%} (sampled) among the runs of Section 3: "
        f"{int((ex3_change.abs() > pd.Series(spreads)).to_numpy().sum())} of the "
        f"{ex3_change.size} changes are larger than that spread."
    )
)

# %% [markdown]
# <details><summary>Solution</summary>
#
# At initialisation nothing changes: the messages are already close to uniform, and the
# structural measurement does not involve the bonus. During training the bonus keeps the
# messages random (the entropy of the last update, above, is what it holds them at), which for
# the receiver is noise; with more tokens there is more of it. The greedy evaluation takes the
# most likely symbol, so a higher-entropy speaker can still send a consistent greedy message.
# The printed changes, set against the seed-to-seed spread, are the answer for this many seeds
# and steps: the last sentence above counts the changes that the seeds can tell from noise.
#
# </details>
