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
# # Chapter 7. Reproduction report
#
# This chapter is the book's report in the style of the ML Reproducibility Challenge: what
# the paper claims, how we tested it, every number of Tables 1-6 beside ours with its
# uncertainty and a verdict, a conclusion on each claim, each point where the paper is unclear
# and what we did about it, and what it cost. The runs behind it were made by one command:
#
# ```
# python -m plancomm reproduce --budget paper --jobs 2 --out data/results/paper
# ```
#
# (resumable: killed and started again with the same arguments, it skips the finished runs and
# ends with the same summary). Every number below is computed here from the committed run
# folders under `data/results/paper`, turned into rows by `plancomm.report.table_rows` and
# `plancomm.report.extra_rows` (the functions that write `summary.json`), and judged by
# `plancomm.judgement` and `plancomm.claims`.

# %% [markdown]
# **Objectives.** After this chapter you can
#
# - run the reproduction command on a slice and summarise a results folder without training;
# - explain how a verdict compares the paper's number with an interval over a few seeds, and
#   why success rates are compared on the logit scale;
# - tell a comparable row from one that is not (and why Tables 1-2's cells are not);
# - test a claim of the paper part by part, with a positive control for a measure that finds
#   nothing;
# - read what the reproduction cost, per model and in all.

# %% tags=["hide-input"]
import dataclasses
import json
import shutil
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import PercentFormatter

from plancomm import book, claims, judgement, paper, plots, regression, report
from plancomm.ambiguities import AMBIGUITIES
from plancomm.analysis.probes import counterfactual_moves, plan_position_probes, record_ic_episodes
from plancomm.budgets import BUDGETS, get_budget
from plancomm.claims import Claim, Part, points_text, rate_text
from plancomm.experiments import (
    SETTINGS,
    TABLE5_ROWS,
    TABLE5_SETTINGS,
    TABLE6_SCHEMES,
    TABLE_EXPERIMENTS,
    registry,
    spec,
    table5_condition,
)
from plancomm.flops import macs_per_model
from plancomm.judgement import RELATIVE_TOLERANCE, TOLERANCE, tolerance
from plancomm.names import EVAL_MODE_FLAGS, MODELS, SCHEMES, talks
from plancomm.report import PROTOCOL_DROP, table5_cells
from plancomm.reproduce import finished_runs, reproduce
from plancomm.results import evaluations_frame, load_results, paper_results_dir
from plancomm.runio import load_run
from plancomm.stats import mean_ci

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.max_colwidth", 120)
budget = get_budget()
NAME = {"nocomm": "no communication", "ldc": "LDC", "ic": "Intention Communication"}

# %% tags=["remove-input"]
display(Markdown(book.chapter_times("07_reproduction_report")))

# %% [markdown]
# ## 0. The command, live
#
# We run `reproduce` on one table at the `smoke` budget with one seed, into a temporary
# folder, and read back the summary it writes. Then we delete one of its runs and summarise
# the folder again with `train=False` (the command line's `--no-train`): nothing is trained,
# moved or deleted, the missing run is named in one line and the summary holds the rest. That
# is how a folder a sweep is still filling is summarised.

# %%
slice_dir = Path(tempfile.mkdtemp(prefix="plancomm-ch07-"))
live = reproduce("smoke", only=["table4"], seeds=1, out=slice_dir, progress=False)
columns = ["table", "scheme", "evaluation", "metric", "condition", "paper", "mean", "verdict"]
display(pd.DataFrame(live["rows"])[columns])
gone = registry(BUDGETS["smoke"], ["table4"], seeds=1)[-1].run_id
shutil.rmtree(slice_dir / gone)
again = reproduce("smoke", only=["table4"], seeds=1, out=slice_dir, train=False)
print(
    f"without training: {again['compute']['runs']} run summarised, "
    f"{len(again['skipped'])} left out, {len(again['rows'])} rows"
)

# %% [markdown]
# ## 1. Scope: the paper's claims
#
# We test five claims, in the paper's words:

# %% tags=["remove-input"]
t5_paper = paper.table5()
display(
    pd.DataFrame(
        [
            (
                "C1",
                "LDC learns a protocol that is used",
                "Tables 1-2: actions depend on the message received; Tables 3-4: ablating the "
                "message to 0 lowers success",
                "03",
            ),
            (
                "C2",
                "communication helps under partial observability",
                "Table 4 (6 x 6, vision 3) against Table 3",
                "03",
            ),
            (
                "C3",
                "more message capacity prevents LDC from converging",
                "Table 6: only the smallest message spaces converge to > 1% success",
                "04",
            ),
            (
                "C4",
                "without communication the large grids are unsolvable; LDC collapses with "
                "size; Intention Communication scales",
                "Table 5: "
                + "; ".join(
                    " / ".join(f"{t5_paper[(s, m)]:.1%}" for m in MODELS) + f" ({s})"
                    for s in TABLE5_SETTINGS
                ),
                "06",
            ),
            (
                "C5",
                "the ITGM is a world model whose plan the MGN summarises",
                "Section 5 (no table)",
                "05",
            ),
        ],
        columns=["claim", "statement", "evidence in the paper", "chapter"],
    ).set_index("claim")
)

# %% [markdown]
# ## 2. Methodology
#
# **The runs.** We ask the run store which runs of the registry are committed and made with
# today's settings, without training or moving anything (`reproduce.finished_runs`, what
# `--no-train` uses). Every number below comes from these current runs.

# %%
root = paper_results_dir()
summary = json.loads((root / "summary.json").read_text())
pb = BUDGETS["paper"]
read = ["baseline", "table3", "table4", "table5", "table5_3M", "table6", "tuning", "timelimits"]
wanted = registry(pb, read)
current, left_out = finished_runs(wanted, pb, root)
state = pd.DataFrame(report.run_states(wanted, current, left_out))
display(
    state.pivot_table(
        index=["experiment", "scheme"],
        columns="state",
        values="run_id",
        aggfunc="count",
        fill_value=0,
    )
)

# %% [markdown]
# **Our budget against the paper's.** The paper gives its hyperparameters (Table 7) but not
# how long it trained, how many seeds it ran, or how it evaluated. Our `paper` budget:

# %% tags=["hide-input"]
short_steps = sorted({s.env_steps for s in registry(pb, ["table5_3M"])})
ours = {
    "seeds per cell": pb.seeds,
    "env steps per run, 6 x 6": f"{pb.train_env_steps(6):,}",
    "env steps per run, Table 5": f"{pb.table5_env_steps:,}, chosen for the curves to flatten",
    "env steps per run, Table 5 at the earlier length (table5_3M)": ", ".join(
        f"{n:,}" for n in short_steps
    )
    + ", the paper's learner only",
    "env steps per run, Table 6 sweep": f"{pb.capacity_env_steps:,}",
    "evaluation episodes per condition": pb.agent_eval_episodes,
    "evaluation actions": "sampled for Tables 1-2; greedy for Tables 3-6, sampled beside them",
    "update schemes": "episode (the paper's) and rolling (modern A2C, chapter 02's corrections)",
}
theirs = dict.fromkeys(ours, "not stated") | {"update schemes": "end of each episode"}
display(pd.DataFrame({"ours (paper budget)": ours, "the paper": theirs}))
print("Table 7 hyperparameters, used as printed:", paper.HYPERPARAMETERS)

# %% [markdown]
# **Evaluation modes.** Every run is evaluated on fresh layouts in two modes, and Table 5's
# runs in a third (`names.EVAL_MODES`): `sampled` draws actions and messages from the policy,
# as training does; `greedy` takes the most likely action and message at every step;
# `greedy-actions` takes the most likely action but samples the message. The paper does not
# say which it used. Tables 1 and 2 are frequencies of actions given the message received, so
# they count the sampled evaluation: under `greedy` they would describe two deterministic maps
# rather than a protocol. Tables 3, 4 and 5 are read in the greedy mode, Table 5's message
# ablations under `greedy-actions` (a greedy message is close to constant, and swapping it
# for another episode's swaps it for itself; chapter 05). Table 6's criterion, "converged to
# > 1% success", is greedy success, because untrained policies that sample actions already
# succeed far above 1% on the $6 \times 6$ grid (chapter 04). Each row carries its mode in the
# column `evaluation`.

# %% tags=["hide-input"]
print("modes (argmax actions, argmax messages):", EVAL_MODE_FLAGS)

# %% [markdown]
# **Statistics.** Within a seed the evaluation episodes are averaged first; across seeds we
# report the mean with a Student-t 95% CI (`stats.mean_ci`, which keeps its nominal coverage
# at the paper budget's few seeds, where a percentile bootstrap is too narrow) and the
# interquartile mean with a bootstrap CI, as [Agarwal et al. 2021](references.md) (rliable)
# recommend for the few seeds deep RL can afford. An interval over 2 seeds says little, and
# the book gives the range of the 2 seeds instead (`claims.interval_text`).
#
# **Verdicts** compare the paper's number $p$ with our CI using tolerances fixed in code
# before the runs (`plancomm.judgement`). Success rates are compared on the logit scale,
# $\log(p / (1 - p))$, within `judgement.LOGIT_TOLERANCE` (printed below; at 50% it is the
# success floor of the table): near 0% or 100% what differs is the failure rate, and a cell
# that fails a few times in a hundred does not reproduce one that almost never fails
# (Exercise 1). Every other metric has an absolute floor
# and a relative part, and the tolerance is
#
# $$\text{tol} = \max\left(\text{floor},\ \text{relative} \times |p|\right).$$
#
# *Reproduced*: $p$ lies in $[\text{ci\_low} - \text{tol},\ \text{ci\_high} + \text{tol}]$;
# *partly*: within twice the tolerance; otherwise *not reproduced*. The floor is the smallest
# difference the metric resolves: for the mutual information between message and action, a
# thousandth of a bit, several times the upward bias $(|M| - 1)(|A| - 1) / (2 n \ln 2)$ of a
# plug-in estimate from the $n$ steps a protocol table counts (printed below).

# %% tags=["hide-input"]
paper_values = {m: [n.value for n in paper.ALL_NUMBERS if n.metric == m] for m in TOLERANCE}
paper_values["mutual_information_bits"] = [paper.implied_mutual_information(t) for t in "12"]
display(
    pd.DataFrame(
        {
            "floor": TOLERANCE,
            "relative": RELATIVE_TOLERANCE,
            "paper's values": {m: f"{min(v):.4g} to {max(v):.4g}" for m, v in paper_values.items()},
            "tol at the smallest": {m: tolerance(m, min(v)) for m, v in paper_values.items()},
            "tol at the largest": {m: tolerance(m, max(v)) for m, v in paper_values.items()},
        }
    )
)
counted = [
    int(np.sum(r.evaluation("sampled").protocol_counts[0]))
    for r in current
    if r.spec.experiment == "table3"
]
bias = (2 - 1) * (5 - 1) / (2 * np.median(counted) * np.log(2))
print(
    f"success rates: logit tolerance {judgement.LOGIT_TOLERANCE:g}; "
    f"a protocol table of the Table 3 runs counts {min(counted):,} to {max(counted):,} steps: "
    f"a plug-in bias of {bias:.5f} bits; the floor is "
    f"{TOLERANCE['mutual_information_bits'] / bias:.1f} times that. A seed 'formed a protocol' "
    f"when the shuffle ablation costs it >= {100 * PROTOCOL_DROP:g} points of sampled success."
)

# %% [markdown]
# **Comparability.** A verdict needs the paper's number and ours to measure the same thing.
# Three kinds of row do not; they keep their numbers but get no verdict (`comparable` False,
# the reason in `caveat`) and no tally counts them: the cell-by-cell rows of Tables 1 and 2
# (message labels are arbitrary, so a seed matches the paper's cells only by chance; the
# labelling-free row is the mutual information); a row for which no seed has a value; and a
# Table 6 cell whose untrained policies already pass the "> 1%" criterion in most seeds. A
# Table 5 cell some of whose seeds had not converged by the end of training (`report.plateau_labels`:
# converged, still rising, or never taken off) keeps its verdict, and its caveat counts each.
#
# **The learner each run was trained with.** Chapter 02 corrects two readings of the learner:
# a time-out used to be scored as a terminal state, and the learning rate decayed over the run.
# The `episode` scheme keeps the paper's reading on purpose; the `rolling` scheme bootstraps a
# time-out and keeps the learning rate constant. Each run's `config.json` says which it used
# (`claims.learner_of`):

# %% tags=["hide-input"]
learner = {
    r.run_id: claims.learner_of(json.loads((root / r.run_id / "config.json").read_text()))
    for r in current
}


def learners(experiment: str, scheme: str) -> str:
    """The learners of an experiment's current runs under one scheme, in words."""
    found = sorted(
        {
            learner[r.run_id]
            for r in current
            if (r.spec.experiment, r.spec.scheme) == (experiment, scheme)
        }
    )
    return " and ".join(found)


display(
    pd.DataFrame(
        [(r.spec.experiment, r.spec.scheme, learner[r.run_id]) for r in current],
        columns=["experiment", "scheme", "learner"],
    )
    .value_counts()
    .rename("current runs")
    .to_frame()
)

# %% [markdown]
# ## 3. Results
#
# Every number of Tables 1-6, paper beside ours, under both update schemes where both were
# trained (each paper number appears once per scheme). A Table 5 cell must leave the random
# policy's level to get a verdict (the took-off rule), read from the summary's references:

# %%
results = current
refs = summary["references"]
random_level = report.random_levels(refs)
rows = pd.DataFrame(report.table_rows(results, random_level=random_level), columns=report.ROW_KEYS)
rows["comparable"] = rows["comparable"].astype(bool)
extras = pd.DataFrame(report.extra_rows(results), columns=report.ROW_KEYS)
totals = report.tally(rows.to_dict("records"))
comparable = rows[rows["comparable"]]
print(f"{len(results)} current runs; {len(rows)} rows for the paper's numbers; {totals}")

# %% [markdown]
# The verdicts of the comparable rows, by table and scheme, with the rows that are not
# comparable counted beside them, and the evaluation each table reads:

# %% tags=["hide-input"]
counts = comparable.groupby(["table", "scheme"])["verdict"].value_counts().unstack(fill_value=0)
counts["not comparable"] = (
    rows[~rows["comparable"]].groupby(["table", "scheme"]).size().reindex(counts.index).fillna(0)
)
counts["evaluation"] = rows.groupby(["table", "scheme"])["evaluation"].first()
display(counts)
SHOWN = [
    "scheme",
    "setting",
    "model",
    "metric",
    "condition",
    "paper",
    "mean",
    "ci_low",
    "ci_high",
    "iqm",
    "n_seeds",
    "verdict",
    "caveat",
]


def show(table: str, metric: str | None = None) -> None:
    """The rows of one table as a compact frame, captioned with the evaluation they use."""
    sub = rows[(rows["table"] == table) & ((rows["metric"] == metric) | (metric is None))]
    print(f"Table {table} ({', '.join(sub['evaluation'].unique())} evaluation)")
    display(sub[SHOWN].reset_index(drop=True))


for t in ("3", "4", "5"):
    show(t)

# %% [markdown]
# Tables 1 and 2 give $P(\text{action} \mid \text{message})$ cell by cell. Message labels are
# arbitrary, so the cells are not comparable; the row that can be compared is the mutual
# information between message and action, which we compute from the paper's own tables
# assuming both messages equally frequent (chapter 03).

# %% tags=["hide-input"]
show("1", "mutual_information_bits")
show("2", "mutual_information_bits")
cells = rows[rows["metric"] == "p_action_given_message"]
print(f"cell-by-cell rows of Tables 1-2: {len(cells)}, comparable: {cells['comparable'].sum()}")

# %% [markdown]
# Table 6 asks, for each message space, whether LDC "converged to > 1% success"; we read it
# as greedy success after training above 1%, per seed, and give the fraction of seeds (the
# paper's Yes = 1, No = 0):

# %% tags=["hide-input"]
t6 = rows[rows["table"] == "6"].assign(
    ours_converged=lambda d: d["mean"] >= 0.5, paper_converged=lambda d: d["paper"] >= 0.5
)
t6c = t6[t6["comparable"]]
agree = (t6c["ours_converged"] == t6c["paper_converged"]).mean()
print(
    f"Table 6: {len(t6)} message spaces, {len(t6c)} comparable; ours and the paper agree on "
    f"converged / not converged (majority of seeds) for {agree:.0%} of the comparable ones"
)
display(t6[["scheme", "condition", "paper", "mean", "per_seed", "verdict", "comparable"]])

# %% [markdown]
# ### Table 5, every row
#
# Table 5 is trained at its own length (`Budget.table5_env_steps`, chosen for the learning
# curves to flatten; chapter 06 labels each cell converged or not). Beyond the paper's cells (rolling scheme, from scratch, goal order
# shuffled, both grids), it has the *forced-communication* row, where each agent sees only
# its teammate's goal, so that a message is the only way to learn its own (the positive
# control of every claim that messages carry nothing); a curriculum ($15 \times 15$ from the
# same model and seed's $10 \times 10$ weights); the goal order fixed; and the paper's literal
# learner (the episode scheme) on $10 \times 10$. For each cell: greedy success with its CI
# over seeds, how many seeds had converged, and for the models that talk, what hearing
# another episode's messages or all-zero messages does to success under greedy actions.

# %%
t5_cells = table5_cells(results, pb)  # (row, model) -> the cell's planned and committed runs
GRID10, GRID15 = TABLE5_SETTINGS
PAPER_CELL = ("rolling", True, None)  # (scheme, goal order shuffled, warm start): the paper's
forced_row = next(r for r in TABLE5_ROWS if SETTINGS[r.setting].get("forced_communication"))


def gap(cell, ablate: str, mode: str = "greedy-actions") -> list[float]:
    """Per seed, success under an ablation minus success with the real messages."""
    return claims.paired_gaps(cell.success(mode, ablate), cell.success(mode))


# %% tags=["hide-input"]
def per_seed(table: str, scheme: str, ablate: str = "none") -> list[float]:
    """The per-seed success of one row of Tables 3-5 (``ablate``: the messages' ablation)."""
    sub = rows[(rows["table"] == table) & (rows["scheme"] == scheme)]
    sub = sub[(sub["metric"] == "success_rate") & (sub["ablate"] == ablate)]
    return [v for v in sub["per_seed"].iloc[0] if v is not None]


def seeds_text(cell) -> str:
    """How many of a cell's seeds are committed, and how many of them had converged."""
    out = f"{len(cell.runs)} of {len(cell.planned)} seeds"
    done = cell.seeds_converged(random_level.get(cell.row.setting))
    return out if done == len(cell.runs) else f"{out}, {done} converged"


def cell_text(cell, mode: str = "greedy") -> str:
    """A cell's success with its interval and seeds."""
    return f"{rate_text(cell.success(mode))} ({seeds_text(cell)})"


t5_frame = pd.DataFrame(
    [
        {
            "row": c.row.name,
            "model": paper.MODEL_NAMES[m],
            "greedy success": cell_text(c),
            "messages shuffled": points_text(gap(c, "shuffle")) if talks(m) else "–",
            "messages zeroed": points_text(gap(c, "zero")) if talks(m) else "–",
        }
        for (row, m), c in t5_cells.items()
    ]
)
with pd.option_context("display.max_colwidth", None):
    display(
        t5_frame.pivot(index="row", columns="model", values="greedy success")
        .reindex(
            index=list(dict.fromkeys(t5_frame["row"])), columns=list(paper.MODEL_NAMES.values())
        )
        .fillna("–")
    )
    display(
        t5_frame[t5_frame["messages shuffled"] != "–"].set_index(["row", "model"])[
            ["messages shuffled", "messages zeroed"]
        ]
    )

# %% [markdown]
# ### The headline, Table 5, with error bars

# %% tags=["hide-input"]
t5 = rows[rows["table"] == "5"].assign(model=lambda d: d["model"].map(paper.MODEL_NAMES))
at_3m = extras[
    (extras["table"] == "5 at 3M")
    & (extras["metric"] == "success_rate")
    & (extras["order"] == table5_condition(True, False))
    & (extras["ablate"] == "none")
    & (extras["evaluation"] == "greedy")
].assign(model=lambda d: d["model"].map(paper.MODEL_NAMES))
order = [paper.MODEL_NAMES[m] for m in MODELS]
SERIES = (  # colour: the scheme (the book's scheme colours); marker: the training length
    ("rolling", t5, "ours, rolling, Table 5's length", "D"),
    ("episode", t5, "ours, episode, Table 5's length", "D"),
    ("episode", at_3m, "ours, episode, the earlier length", "o"),
)
fig, axes = plt.subplots(1, 2, figsize=(12, 3.9), sharey=True, layout="constrained")
for ax, setting in zip(axes, TABLE5_SETTINGS, strict=True):
    ref = [t5_paper[(setting, m)] for m in MODELS]
    ax.bar(range(3), ref, color="0.85", edgecolor="0.45", label="the paper")
    for k, (scheme, frame, label, marker) in enumerate(SERIES):
        s = frame[(frame["setting"] == setting) & (frame["scheme"] == scheme)]
        s = s.set_index("model").reindex(order)
        have = s["mean"].notna().to_numpy()
        err = np.vstack([s["mean"] - s["ci_low"], s["ci_high"] - s["mean"]])[:, have]
        x = (np.arange(3) + (k - 1) * 0.25)[have]
        ax.errorbar(
            x,
            s["mean"].to_numpy()[have],
            yerr=err,
            fmt=marker,
            capsize=4,
            color=plots.SCHEME_COLORS[scheme],
            label=label,
        )
    plots.draw_levels(
        ax,
        {"scripted team, no messages": refs[setting]["scripted_nocomm"]["success_rate"]},
        legend=False,
    )
    ax.set_xticks(range(3), order)
    ax.set(title=setting, xlabel="model", ylabel="greedy success rate", ylim=(-0.03, 1.05))
    ax.yaxis.set_major_formatter(PercentFormatter(1.0))
handles = {h.get_label(): h for ax in axes for h in ax.get_legend_handles_labels()[0]}
handles |= {h.get_label(): h for h in plots.level_handles(["scripted team, no messages"])}
axes[-1].legend(
    handles.values(), handles.keys(), loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False
)
plots.wrap_xticklabels(fig, width=13)
plt.show()

# %% [markdown]
# **Figure 1.** Table 5: the paper's success rates (grey bars) and ours under greedy
# evaluation, mean over the committed seeds with the Student-t 95% CI, coloured by update
# scheme: the paper's cells at Table 5's length with the corrected learner (rolling), the
# paper's literal learner (episode, $10 \times 10$ only) at the same length (diamonds) and at
# the paper budget's earlier length (circles, the `table5_3M` runs). The dash-dotted line is
# the scripted team that never communicates.
#
# ### Every comparable verdict that is not "reproduced"
#
# Each with the direction, the learner its runs were trained with and the row's caveat.

# %% tags=["hide-input"]
bad = comparable[comparable["verdict"] != "reproduced"]


def reason(row) -> str:
    """Why a row differs, in words computed from the row and the runs behind it."""
    words = [
        "ours higher" if row["mean"] > row["paper"] else "ours lower",
        learners(TABLE_EXPERIMENTS[f"table{row['table']}"], row["scheme"]),
    ]
    if row["table"] == "5":
        scripted = refs[row["setting"]]["scripted_nocomm"]["success_rate"]
        words.append(f"a scripted team without messages succeeds in {scripted:.1%}")
    return "; ".join(words + ([row["caveat"]] if row["caveat"] else []))


out = bad[
    ["table", "evaluation", *(c for c in SHOWN if c not in ("iqm", "n_seeds", "caveat"))]
].assign(reason=[reason(r) for _, r in bad.iterrows()])
with pd.option_context("display.max_colwidth", None):
    display(out.reset_index(drop=True))

# %% [markdown]
# ### Beyond the paper's numbers

# %% tags=["hide-input"]
display(
    extras[
        [
            "table",
            "scheme",
            "evaluation",
            "setting",
            "model",
            "metric",
            "condition",
            "mean",
            "ci_low",
            "ci_high",
            "per_seed",
        ]
    ]
)
display(pd.DataFrame({(s, k): v for s, d in refs.items() for k, v in d.items()}).T)

# %% [markdown]
# ### Claim by claim
#
# A claim is more than its table cells: "the messages are used" is a statement about the
# difference that removing them makes, and "communication is necessary" about what silent
# agents can do. A `claims.Claim` has parts, each tested on the current runs under every
# update scheme that has them; a `claims.Part` *holds* when it holds under every scheme
# measured, *holds only under* a scheme when it does under some, or *does not hold*. The claim
# is *reproduced* when every part holds, *not reproduced* when none holds anywhere, *partly
# reproduced* otherwise (`claims.conclude`). Paired differences are per seed, in points, with
# a Student-t 95% CI over seeds. Where a part rests on messages carrying nothing, Table 5's
# forced-communication row is the positive control (`claims.control_note`): there a team can
# only succeed through its messages, so the same ablation must find them.
#
# C2 as an example of how a claim is built, from the rows of Table 4 and the silent baseline:


# %%
silent = {
    s: [
        r.success("greedy")
        for r in results
        if (r.spec.experiment, r.spec.scheme, r.spec.setting) == ("baseline", s, "6x6 PO vision 3")
    ]
    for s in SCHEMES
}
talk = {s: per_seed("4", s) for s in SCHEMES}
zeroed = {s: np.subtract(talk[s], per_seed("4", s, "zero")) for s in SCHEMES}
c2 = Claim(
    "C2",
    "communication helps under partial observability",
    (
        Part(
            "with messages LDC succeeds more often than the silent baseline on 6 x 6 vision 3 "
            "(its CI above the baseline's)",
            {s: bool(mean_ci(talk[s]).low > mean_ci(silent[s]).high) for s in SCHEMES},
            "LDC's greedy success: "
            + ", ".join(f"{rate_text(talk[s])} ({s})" for s in SCHEMES)
            + "; the silent baseline's: "
            + ", ".join(f"{rate_text(silent[s])} ({s})" for s in SCHEMES)
            + ".",
        ),
        Part(
            "setting the message to 0 costs success on 6 x 6 vision 3 (paired CI above 0)",
            {s: bool(mean_ci(zeroed[s]).low > 0) for s in SCHEMES},
            "Messages minus messages set to 0: "
            + ", ".join(f"{points_text(zeroed[s])} ({s})" for s in SCHEMES)
            + ".",
        ),
    ),
    " ".join(f"Table 4's {s}-scheme runs: {learners('table4', s)}." for s in SCHEMES),
)
display(Markdown(c2.markdown()))

# %% [markdown]
# The other claims are built the same way (the code is folded); each prints its parts with
# their evidence.


# %% tags=["hide-input"]
def forced_gaps(model: str) -> list[float]:
    """A model's sampled shuffle gaps on Table 5's forced row (the positive control)."""
    return gap(t5_cells[(forced_row, model)], "shuffle", mode="sampled")


def forced_control(model: str) -> str:
    """The positive control in words: a model on Table 5's forced row, with and without the
    messages, beside the silent team."""
    cell, quiet = t5_cells[(forced_row, model)], t5_cells[(forced_row, "nocomm")]
    k = sum(claims.formed(forced_gaps(model)))
    return (
        f"On Table 5's forced-communication row, the positive control, {NAME[model]} succeeds "
        f"in {rate_text(cell.success('sampled'))} of episodes with sampled actions (the "
        f"silent team: {rate_text(quiet.success('sampled'))}); hearing another episode's "
        f"messages changes greedy-action success by {points_text(gap(cell, 'shuffle'))}, and "
        f"{k} of {len(cell.runs)} seeds formed a protocol there."
    )


mi = rows[rows["metric"] == "mutual_information_bits"]
formed_rows = extras[(extras["metric"] == "formed_protocol") & extras["table"].isin(["3", "4"])]
formed_by = {
    s: [v for ps in formed_rows[formed_rows["scheme"] == s]["per_seed"] for v in ps]
    for s in SCHEMES
}
zero_t3 = {s: np.subtract(per_seed("3", s), per_seed("3", s, "zero")) for s in SCHEMES}
control = [r for r in load_results(root, "control_long") if r.spec.model == "ldc"]
channels = {
    "discrete": (),
    "continuous (DIAL without its noise, an upper bound)": (
        ("channel", "dial"),
        ("channel_noise", 0.0),
    ),
}
greedy_by = {
    name: [r.success("greedy") for r in control if r.spec.settings == pairs]
    for name, pairs in channels.items()
}
c1 = Claim(
    "C1",
    "LDC learns a protocol that is used",
    (
        Part(
            "the receiver's action depends on the message as much as the paper's Tables 1-2 imply",
            {s: bool((mi[mi["scheme"] == s]["verdict"] == "reproduced").all()) for s in SCHEMES},
            "The mutual information between the message received and the action, sampled "
            "evaluation: "
            + "; ".join(
                f"Table {r.table}, {r.scheme}: {r.mean:.4f} bits [{r.ci_low:.4f}, "
                f"{r.ci_high:.4f}] against {r.paper:.4f}"
                for r in mi.itertuples()
            )
            + ".",
        ),
        Part(
            f"hearing another episode's messages costs most seeds {100 * PROTOCOL_DROP:g} points of "
            "sampled success or more (Tables 3-4)",
            {s: 2 * sum(formed_by[s]) > len(formed_by[s]) for s in SCHEMES},
            "; ".join(
                f"{int(sum(formed_by[s]))} of {len(formed_by[s])} seeds formed a protocol "
                f"({s} scheme)"
                for s in SCHEMES
            )
            + ". Setting the message to 0 changes greedy success by "
            + ", ".join(f"{points_text(zero_t3[s])} ({s})" for s in SCHEMES)
            + " on the fully observable grid (Table 3) and by "
            + ", ".join(f"{points_text(zeroed[s])} ({s})" for s in SCHEMES)
            + " with vision 3 (Table 4). "
            + forced_control("ldc"),
            claims.control_note(forced_gaps("ldc")),
        ),
    ),
    f"On chapter 08's forced $6 \\times 6$ grid ({control[0].spec.env_steps:,} steps) "
    + "LDC reaches "
    + " and ".join(
        f"{rate_text(v)} greedy success with its {name} channel ({len(v)} seeds)"
        for name, v in greedy_by.items()
    )
    + ". "
    + " ".join(f"Tables 1-4's {s}-scheme runs: {learners('table3', s)}." for s in SCHEMES),
)

# %% tags=["hide-input"]
capacity = evaluations_frame([r for r in results if r.spec.experiment == "table6"])
trained = capacity[(capacity["mode"] == "greedy") & (capacity["ablate"] == "none")]
by_tokens = trained.groupby("message_count")["success_rate"].mean()
untrained_level = capacity[(capacity["mode"] == "greedy") & (capacity["ablate"] == "init")][
    "success_rate"
].mean()
marked = {flag: t6c[t6c["paper_converged"] == flag] for flag in (True, False)}
c3 = Claim(
    "C3",
    "more message capacity prevents LDC from converging",
    (
        Part(
            "the message spaces the paper marks converged converge (most seeds above 1% greedy "
            "success)",
            {s: bool(marked[True]["ours_converged"].all()) for s in TABLE6_SCHEMES},
            f"Most seeds pass the criterion in {int(marked[True]['ours_converged'].sum())} of "
            f"the {len(marked[True])} comparable message spaces the paper marks converged.",
        ),
        Part(
            "the message spaces the paper marks not converged do not",
            {s: not bool(marked[False]["ours_converged"].any()) for s in TABLE6_SCHEMES},
            f"Most seeds pass it in {int(marked[False]['ours_converged'].sum())} of the "
            f"{len(marked[False])} the paper marks not converged. Before training the same "
            f"networks succeed in {untrained_level:.1%} of episodes on average (greedy), so "
            f"passing is learning. Greedy success after training goes from "
            f"{by_tokens.iloc[0]:.1%} with {by_tokens.index[0]} token per step to "
            f"{by_tokens.iloc[-1]:.1%} with {by_tokens.index[-1]} (means over symbol ranges "
            f"and seeds).",
        ),
    ),
    " ".join(f"The sweep's {s}-scheme runs: {learners('table6', s)}." for s in TABLE6_SCHEMES),
)

# %% tags=["hide-input"]
t5_rows = rows[rows["table"] == "5"]
c4_schemes = [s for s in SCHEMES if any(row.paper_grid and row.scheme == s for row in TABLE5_ROWS)]
# the schemes with the paper's cells on both grids: LDC's fall with size needs both
two_grids = [
    s
    for s in c4_schemes
    if set(TABLE5_SETTINGS) <= {r.setting for r in TABLE5_ROWS if r.paper_grid and r.scheme == s}
]
ldc = t5_rows[t5_rows["model"] == "ldc"]
ldc_rows = {s: ldc[ldc["scheme"] == s].set_index("setting") for s in two_grids}


def paper_cells_text(model: str) -> str:
    """Our greedy success of one model on the paper's grids beside the paper's number; the
    paper's learner's row also with its sampled success beside the random policy's."""
    parts = []
    for row in (r for r in TABLE5_ROWS if r.paper_grid and model in r.models):
        cell = t5_cells[(row, model)]
        found = t5_rows[(t5_rows["model"] == model) & (t5_rows["scheme"] == row.scheme)]
        verdict = found[found["setting"] == row.setting]["verdict"].iloc[0]
        sampled = (
            f" and {rate_text(cell.success('sampled'))} with sampled actions, against the "
            f"random policy's {random_level[row.setting]:.1%}"
        )
        parts.append(
            f"{row.name}, {cell_text(cell)}{sampled if row.scheme == 'episode' else ''}, "
            f"*{verdict}* (the paper: {t5_paper[(row.setting, model)]:.1%})"
        )
    return "; ".join(parts)


short = [r for r in results if r.spec.experiment == "table5_3M"]
short_ev = evaluations_frame(short)
top = short_ev[short_ev["ablate"] == "none"].groupby("mode")["success_rate"].max()
other_rows = [row for row in TABLE5_ROWS if not row.paper_grid]
c4 = Claim(
    "C4",
    "without communication the large grids are unsolvable, LDC collapses with size, Intention "
    "Communication scales",
    (
        Part(
            "without communication neither grid is solved (the paper's 0.0%)",
            {s: claims.every_verdict(t5_rows, model="nocomm", scheme=s) for s in c4_schemes},
            "Greedy success without communication. " + paper_cells_text("nocomm") + ".",
        ),
        Part(
            "LDC's success falls with the grid's size (its 15 x 15 CI below its 10 x 10 CI)",
            {
                s: claims.ci_below(ldc_rows[s].loc[GRID15], ldc_rows[s].loc[GRID10])
                for s in two_grids
            },
            "LDC's greedy success. " + paper_cells_text("ldc") + ".",
        ),
        Part(
            "Intention Communication stays near the top on both grids (the paper's numbers)",
            {s: claims.every_verdict(t5_rows, model="ic", scheme=s) for s in c4_schemes},
            "Intention Communication's greedy success. " + paper_cells_text("ic") + ".",
        ),
    ),
    "A scripted team that never communicates succeeds in "
    + " and ".join(
        f"{refs[s]['scripted_nocomm']['success_rate']:.1%} ({s})" for s in TABLE5_SETTINGS
    )
    + f". With the paper's literal learner at the paper budget's earlier length "
    f"({short[0].spec.env_steps:,} steps, {len(short)} runs), no cell exceeds "
    f"{top['greedy']:.1%} greedy and {top['sampled']:.1%} sampled success. "
    + " ".join(
        f"Table 5's row {row.name}: "
        + ", ".join(f"{NAME[m]} {cell_text(t5_cells[(row, m)])}" for m in row.models)
        + "."
        for row in other_rows
    )
    + f" Every Table 5 run is {pb.table5_env_steps:,} steps long; its rolling-scheme runs: "
    f"{learners('table5', 'rolling')}; its episode-scheme runs: {learners('table5', 'episode')}.",
)
for claim in (c1, c3, c4):
    display(Markdown(claim.markdown()))

# %% [markdown]
# For C5 we open the committed Intention Communication agent of chapter 05 (seed 0 of Table
# 5's $10 \times 10$ cell, rolling scheme), record this budget's evaluation episodes, and ask
# chapter 05's two questions with the same package functions: does a linear readout find the
# agent's future cell better in the imagined state $z_{t+H}$ than in the present $z_t$, and
# does imagining a fixed action move the decoded position as the action moves it on the grid
# (slope 1 for a world model, 0 for a transition that ignores its action)?

# %%
ic_spec = next(
    s
    for s in registry(pb, ["table5"])
    if (s.model, s.seed, s.setting) == ("ic", 0, GRID10)
    and (s.scheme, s.shuffle_goals, s.warm_start) == PAPER_CELL
)
ic_agent, ic_cfg = load_run(root / ic_spec.run_id)
ic_agent.eval()
# as in chapter 05: no extra critic pass on timed-out episodes, so the hooks see every step
record_cfg = dataclasses.replace(ic_cfg, bootstrap_truncation=False)
trace = record_ic_episodes(ic_agent, record_cfg, budget.agent_eval_episodes, seed=2024)
held_out = regression.episode_split(trace.episode, test_fraction=0.3, seed=0)
readout = plan_position_probes(trace, held_out).groupby(["k", "source"])["accuracy"].mean()
horizon = ic_cfg.horizon
imagined, present = (
    readout.loc[(horizon, "imagined z_(t+k)")],
    readout.loc[(horizon, "current z_t")],
)
moves = counterfactual_moves(ic_agent, trace, held_out)
slopes = [
    float(
        np.polyfit(
            np.r_[m["real d_row"], m["real d_col"]],
            np.r_[m["decoded d_row"], m["decoded d_col"]],
            1,
        )[0]
    )
    for _, m in moves.groupby("agent")
]
print(f"{ic_spec.run_id}: {trace.episodes} episodes, {trace.rows:,} steps")

# %% tags=["remove-input"]
SLOPE_ABOVE = 0.5  # nearer a world model's 1 than an action-blind transition's 0
ic_cells = [t5_cells[(row, "ic")] for row in TABLE5_ROWS if row.is_paper_cell]
ic_gaps = [g for c in ic_cells for g in gap(c, "shuffle", mode="sampled")]
c5 = Claim(
    "C5",
    "the ITGM is a world model whose plan the MGN summarises",
    (
        Part(
            "a linear readout finds the agent's cell H steps ahead better in the imagined state "
            "than in the present one",
            {"rolling": bool(imagined > present)},
            f"On {ic_spec.run_id} (trained with {learner[ic_spec.run_id]}), held-out accuracy "
            f"{imagined:.1%} from the imagined state and {present:.1%} from the present one, "
            f"{horizon} steps ahead.",
        ),
        Part(
            f"imagining a fixed action moves the decoded position as the action does (slope "
            f"above {SLOPE_ABOVE:g} for both agents)",
            {"rolling": all(v > SLOPE_ABOVE for v in slopes)},
            "Slopes " + " and ".join(f"{v:+.2f}" for v in slopes) + " (the two agents).",
        ),
        Part(
            f"the teammate uses the messages (hearing another episode's costs most seeds "
            f"{100 * PROTOCOL_DROP:g} points of sampled success or more)",
            {"rolling": claims.most_formed(ic_gaps)},
            f"{sum(claims.formed(ic_gaps))} of {len(ic_gaps)} seeds of Table 5's paper cells "
            "formed a protocol; hearing another episode's messages changes greedy-action "
            "success by "
            + "; ".join(f"{points_text(gap(c, 'shuffle'))} ({c.row.name})" for c in ic_cells)
            + ". "
            + forced_control("ic"),
            claims.control_note(forced_gaps("ic")),
        ),
    ),
)
display(Markdown(c5.markdown()))
verdicts = {c.label: c.verdict for c in (c1, c2, c3, c4, c5)}

# %% [markdown]
# ## 4. Ambiguity log
#
# Each point where the paper is unclear or contradicts itself, the reading we chose, the
# setting that switches it (`plancomm.ambiguities`), and what we measured about the other
# reading.

# %% tags=["hide-input"]
log = pd.DataFrame([a.__dict__ for a in AMBIGUITIES])
display(log[["key", "where", "paper", "reading", "setting", "effect", "chapter"]])

# %% [markdown]
# ## 5. What was easy, what was difficult
#
# **Easy.** The environment, the reward and the LDC agent are specified well enough to build
# from the text, and Table 7 gives every architectural size.
#
# **Difficult.** Four things the paper does not say decide its results: how long each agent
# trained, how many seeds, whether evaluation samples or takes the greedy action, and how an
# update is batched. The literal update rule (one episode, then one gradient step) learns far
# less per step than a rolling A2C with the same losses (chapters 02 and 06). Two readings
# inside the learner, how a time-out enters the returns and over what horizon the learning
# rate decays, decide whether the no-communication agent learns the $10 \times 10$ grid at
# all (chapter 02 measures both).
#
# The models also differ in what a step costs, so a comparison at a fixed step budget is not
# one at fixed compute. We count the multiply-adds of one acting forward pass per agent and
# step (`plancomm.flops`, Intention Communication's imagined steps and attention included)
# for each model as Table 5 builds it on the $10 \times 10$ grid, beside the training time per
# environment step of the committed runs of Table 5's paper cells:

# %%
macs = macs_per_model({m: spec("table5", m, GRID10, "rolling", 0, 1).config(pb) for m in MODELS})
timed = [
    r
    for row in TABLE5_ROWS
    if row.is_paper_cell
    for m in row.models
    for r in t5_cells[(row, m)].runs
]
step_us = pd.DataFrame(
    [{"model": r.spec.model, "us": 1e6 * r.train_wall_s / r.env_steps} for r in timed]
).groupby("model")["us"]
cost = pd.DataFrame(
    {
        "multiply-adds per agent-step": pd.Series(macs),
        "training time per env step (us)": step_us.mean(),
        "runs timed": step_us.size(),
    }
).reindex(list(MODELS))
display(cost.rename(index=paper.MODEL_NAMES))

# %% tags=["remove-input"]
per_step = cost["training time per env step (us)"]
display(
    Markdown(
        f"Intention Communication's forward pass costs {macs['ic']:,.0f} multiply-adds per agent "
        f"and step, {macs['ic'] / macs['ldc']:.1f} times LDC's {macs['ldc']:,.0f}: its imagined "
        f"steps and the MGN's attention come on top of a network of LDC's size. A training step "
        f"of the committed runs took {per_step['ic'] / per_step['ldc']:.1f} times as long: the "
        f"environment and the bookkeeping cost the same for every model and dilute the gap."
    )
)

# %% [markdown]
# ## 6. Compute
#
# Summed from the records of the current runs, by experiment: each run's CPU time where its
# record kept it (a pause or other work on the machine does not inflate it), else its
# single-thread wall-clock:

# %% tags=["hide-input"]
wall = pd.DataFrame(
    [
        {
            "experiment": r.spec.experiment,
            "hours": r.cost_s / 3600,
        }
        for r in results
    ]
)
by_experiment = wall.groupby("experiment")["hours"].agg(["count", "sum"])
display(by_experiment.rename(columns={"count": "runs", "sum": "single-thread hours"}))
print(
    f"{len(wall)} runs, {wall['hours'].sum():.1f} hours of single-thread time, about "
    f"{wall['hours'].sum() / 2:.1f} hours with two runs in parallel"
)

# %% [markdown]
# ## What we found

# %% tags=["remove-input"]
paper_cells = {row.setting: row for row in TABLE5_ROWS if row.is_paper_cell}
n_comparable = len(rows) - totals["not comparable"]
nocomm10 = t5_cells[(paper_cells[GRID10], "nocomm")]
listening = ", ".join(
    f"{NAME[m]} {points_text(gap(t5_cells[(paper_cells[GRID10], m)], 'shuffle'))}"
    for m in MODELS
    if talks(m)
)
forced_words = ", ".join(
    f"{NAME[m]} {sum(claims.formed(forced_gaps(m)))} of {len(forced_gaps(m))}"
    for m in forced_row.models
    if talks(m)
)
bullets = [
    f"- **Verdicts.** Of the {n_comparable} comparable paper numbers of Tables 1-6 (once per "
    f"update scheme), {totals['reproduced']} reproduced, {totals['partly']} partly and "
    f"{totals['not reproduced']} not; {totals['not comparable']} more rows are not comparable "
    f"and have no verdict.",
    "- **Claims.** " + "; ".join(f"{c} {v}" for c, v in verdicts.items()) + ".",
    f"- **Table 5 with the corrected learner** ({pb.table5_env_steps:,} steps): greedy success "
    f"on {GRID10} is "
    + ", ".join(
        f"{NAME[m]} {rate_text(t5_cells[(paper_cells[GRID10], m)].success())}" for m in MODELS
    )
    + " against the paper's "
    + ", ".join(f"{t5_paper[(GRID10, m)]:.1%}" for m in MODELS)
    + f"; a scripted team that never talks succeeds in "
    f"{refs[GRID10]['scripted_nocomm']['success_rate']:.1%}.",
    f"- **Messages.** Hearing another episode's messages changes greedy-action success on "
    f"{GRID10} by {listening}; on the forced row, where only a message tells an agent its goal, "
    f"the seeds that formed a protocol: {forced_words}.",
    f"- **The plan.** Intention Communication's imagined state finds the agent's cell {horizon} "
    f"steps ahead in {imagined:.1%} of held-out steps, its present state in {present:.1%}; its "
    f"forward pass costs {macs['ic'] / macs['ldc']:.1f} times LDC's multiply-adds.",
    f"- **Cost.** {len(wall)} runs, {wall['hours'].sum():.1f} single-thread hours.",
]
display(Markdown("\n".join(bullets)))
display(
    Markdown(
        f"**So what.** With the learner corrected, the silent team solves {GRID10} in "
        f"{nocomm10.mean_success():.1%} of greedy episodes where the paper reports "
        f"{t5_paper[(GRID10, 'nocomm')]:.1%}: Table 5's gaps between models measure how each "
        f"was trained more than what its messages carry, and a claim about communication "
        f"needs the positive control of the forced row before silence counts as evidence."
    )
)

# %% [markdown]
# ## Exercises
#
# **Exercise 1.** Take Table 5's $10 \times 10$ Intention Communication cell (rolling scheme)
# from `rows`. Compute by hand, with `judgement.logit` and `judgement.LOGIT_TOLERANCE`, how
# far the paper's value lies outside our CI on the logit scale, and the verdict a fixed
# tolerance of 5 absolute points would give. Which comparison matches the failure rates?

# %% tags=["solution"]
cell = rows[(rows["table"] == "5") & (rows["model"] == "ic") & (rows["setting"] == GRID10)]
cell = cell[cell["scheme"] == "rolling"].iloc[0]
outside = judgement.logit(cell["paper"]) - judgement.logit(cell["ci_high"])
fixed = cell["ci_low"] - 0.05 <= cell["paper"] <= cell["ci_high"] + 0.05
display(
    Markdown(
        f"Ours: {cell['mean']:.1%} [{cell['ci_low']:.1%}, {cell['ci_high']:.1%}], the paper "
        f"{cell['paper']:.1%}. On the logit scale the paper's value lies {outside:.2f} above our "
        f"CI's top, {outside / judgement.LOGIT_TOLERANCE:.1f} tolerances "
        f"(verdict: *{cell['verdict']}*). A fixed 5-point tolerance would say "
        f"{'reproduced' if fixed else 'not reproduced'}. Our failure rate is "
        f"{(1 - cell['mean']) / (1 - cell['paper']):.0f} times the paper's: near 100% the "
        f"logit compares failure rates, which a fixed tolerance ignores."
    )
)

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# The code above computes both. Near 100% success two rates that differ by a few points have
# failure rates that differ by a large factor, and the logit compares those factors: the
# paper's cell fails almost never, ours fails in a few episodes of every hundred, and the
# logit verdict says so where a fixed tolerance of 5 points would call them equal.
#
# </details>

# %% [markdown]
# **Exercise 2.** Re-judge the mutual-information rows of Tables 1-2 with a fixed absolute
# tolerance of 0.05 (what a success rate gets at 50%) instead of
# $\max(\text{floor}, \text{relative} \times |p|)$. How many would be *reproduced*, and would
# an agent whose action ignores the message (0 bits) pass too?

# %% tags=["solution"]
loose = mi[(mi["ci_low"] - 0.05 <= mi["paper"]) & (mi["paper"] <= mi["ci_high"] + 0.05)]
print(f"{len(loose)} of {len(mi)} mutual-information rows reproduced with a tolerance of 0.05")
print(f"a deaf receiver (0 bits) passes every row: {bool((mi['paper'] <= 0.05).all())}")

# %% [markdown] tags=["solution"]
# <details><summary>Solution</summary>
#
# With an allowance of 0.05 bits every row passes, and so would a receiver that ignores the
# message, because the paper's values are a few hundredths of a bit: the tolerance is wider
# than the quantity. The floor is set by the smallest difference the estimate resolves (its
# plug-in bias, printed in Section 2), and the relative part scales with the paper's value.
#
# </details>
