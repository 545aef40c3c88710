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
# and what we did about it, what was easy and what was hard, and what it cost. The runs behind
# it were made by one command:
#
# ```
# python -m plancomm reproduce --budget paper --jobs 2 --out data/results/paper
# ```
#
# (resumable: killed at any moment and started again with the same arguments, it skips the
# finished runs and ends with the same summary). Every number below is computed here from the
# committed run folders under `data/results/paper`, read with `plancomm.results.load_results`
# and turned into rows by `plancomm.report.table_rows` and `plancomm.report.extra_rows`, the
# functions that write `summary.json`; the compute is summed from the runs' own records, and
# only the scripted references are read from `summary.json` (computed here when it has none).
# A cell whose runs are not all committed says how many seeds it rests on; one with none says
# that it is not measured yet. At the `smoke` budget the chapter also runs the command on a
# tiny slice, so the code path is exercised every time the book is tested.

# %%
import dataclasses
import json
import shutil
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import PercentFormatter

from plancomm import paper, plots, regression, report
from plancomm.ambiguities import AMBIGUITIES
from plancomm.analysis.probes import counterfactual_moves, plan_position_probes, record_ic_episodes
from plancomm.budgets import BUDGETS, get_budget
from plancomm.experiments import (
    TABLE5_ROWS,
    TABLE5_SETTINGS,
    TABLE6_SCHEMES,
    TABLE_EXPERIMENTS,
    keeps_checkpoint,
    registry,
    scripted_reference_table,
    spec,
    table5_row_name,
)
from plancomm.flops import macs_per_model
from plancomm.names import EVAL_MODE_FLAGS, MODELS, SCHEMES, talks
from plancomm.report import (
    PROTOCOL_DROP,
    RELATIVE_TOLERANCE,
    TOLERANCE,
    extra_rows,
    table5_cells,
    table_rows,
    tally,
    tolerance,
)
from plancomm.reproduce import finished_runs, reproduce
from plancomm.results import evaluations_frame, load_results, paper_results_dir
from plancomm.runio import load_run
from plancomm.stats import mean_ci

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)
pd.set_option("display.max_colwidth", 120)

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")
T5_COMMAND = (
    "python -m plancomm reproduce --budget paper --only table5 --jobs 2 --out data/results/paper"
)
NAME = {"nocomm": "no communication", "ldc": "LDC", "ic": "Intention Communication"}  # in prose

# %% [markdown]
# ## 0. The command, live
#
# At the `smoke` budget we run `reproduce` on one table with one seed into a temporary
# folder and read back the summary it writes. Then we delete one of its runs and summarise the
# folder again with `train=False` (the command line's `--no-train`): nothing is trained, moved
# or deleted, the missing run is named in one line and the summary holds the rest. That is how
# a folder that a sweep is still filling is summarised: every run that is missing, damaged or
# made with other settings than today's is named, and the rest is reported (Section 2 counts
# them for the committed results). (At the other budgets the chapter only reads the committed
# results; the README's quick start runs the whole `quick` reproduction.)

# %%
if budget.name == "smoke":
    slice_dir = Path(tempfile.mkdtemp(prefix="plancomm-ch07-"))
    live = reproduce("smoke", only=["table4"], seeds=1, out=slice_dir, progress=False)
    on_disk = json.loads((slice_dir / "summary.json").read_text())
    print(f"{len(live['rows'])} rows; keys of summary.json: {sorted(on_disk)}")
    display(
        pd.DataFrame(live["rows"])[
            ["table", "scheme", "evaluation", "metric", "condition", "paper", "mean", "verdict"]
        ]
    )
    gone = registry(BUDGETS["smoke"], ["table4"], seeds=1)[-1].run_id
    shutil.rmtree(slice_dir / gone)
    again = reproduce("smoke", only=["table4"], seeds=1, out=slice_dir, train=False)
    print(
        f"without training: {again['compute']['runs']} run summarised, "
        f"{len(again['skipped'])} left out, {len(again['rows'])} rows"
    )
else:
    print("not at the smoke budget: the live slice is skipped")

# %% [markdown]
# ## 1. Scope: the paper's claims
#
# We test five claims, in the paper's words:

# %%
t5_paper = paper.table5()
claims = pd.DataFrame(
    [
        (
            "C1",
            "LDC learns a protocol that is used",
            "Tables 1-2: actions depend on the message "
            "received; Tables 3-4: ablating the message to 0 lowers success",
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
            "without communication the large grids are unsolvable; LDC collapses with size; "
            "Intention Communication scales",
            "Table 5: "
            + "; ".join(
                " / ".join(f"{t5_paper[(s, m)]:.1%}" for m in MODELS) + f" ({s.split(' ')[0]})"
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
)
display(claims.set_index("claim"))

# %% [markdown]
# ## 2. Methodology
#
# **Our budget against the paper's.** The paper gives its hyperparameters (Table 7) but not
# how long it trained, how many seeds it ran, or how it evaluated. Our `paper` budget:

# %%
root = paper_results_dir()
summary_path = root / "summary.json"
summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
pb = BUDGETS["paper"]
short_steps = sorted({s.env_steps for s in registry(pb, ["table5_3M"])})
display(
    pd.DataFrame(
        {
            "ours (paper budget)": {
                "seeds per cell": pb.seeds,
                "env steps per run, 6 x 6": f"{pb.train_env_steps(6):,}",
                "env steps per run, Table 5 (10 x 10 and 15 x 15)": f"{pb.table5_env_steps:,}, where the learning curves flatten (checked per run)",
                "env steps per run, Table 5 at the earlier length (table5_3M)": ", ".join(
                    f"{n:,}" for n in short_steps
                )
                + ", the paper's learner only",
                "env steps per run, Table 6 sweep": f"{pb.capacity_env_steps:,}",
                "evaluation episodes per condition": pb.agent_eval_episodes,
                "evaluation actions": "sampled for Tables 1-2; greedy for Tables 3-6, with sampled "
                "beside them; Table 5's ablations also with greedy actions and "
                "sampled messages (Section 3 lists each table's)",
                "update schemes": "episode (the paper's) and rolling (modern A2C, with chapter 02's "
                "time-limit correction); below: which runs used which learner",
            },
            "the paper": {
                "seeds per cell": "not stated",
                "env steps per run, 6 x 6": "not stated",
                "env steps per run, Table 5 (10 x 10 and 15 x 15)": "not stated",
                "env steps per run, Table 5 at the earlier length (table5_3M)": "not stated",
                "env steps per run, Table 6 sweep": "not stated",
                "evaluation episodes per condition": "not stated",
                "evaluation actions": "not stated",
                "update schemes": "end of each episode",
            },
        }
    )
)
print("Table 7 hyperparameters, used as printed:", paper.HYPERPARAMETERS)

# %% [markdown]
# **Evaluation modes.** Every run is evaluated on fresh layouts in two modes, and Table 5's
# runs in a third (`names.EVAL_MODES`): `sampled` draws actions and messages from the policy,
# as training does; `greedy` takes the most likely action and the most likely message at every
# step; `greedy-actions` takes the most likely action but samples the message. The paper does
# not say which it used, and the tables do not all come from the same one. Tables 1 and 2 are
# frequencies of actions given the message received, so they must count the sampled
# evaluation: under `greedy` a message is a fixed function of its sender's input and the
# receiver's action a fixed function of its own, and the table would describe two
# deterministic maps rather than a protocol. Tables 3, 4 and 5 are read in the greedy mode
# (`report.table_rows(mode="greedy")`), with the sampled success beside them in the chapters;
# Table 5's message ablations are read under `greedy-actions`, because a greedy message is
# close to constant and swapping it for another episode's swaps it for itself (chapter 05).
# Table 6's criterion, "converged to > 1% success", is greedy success, because untrained
# policies that sample actions already succeed far above 1% on the $6 \times 6$ grid
# (chapter 04). Each row below carries its mode in the column `evaluation`.

# %%
print("modes (argmax actions, argmax messages):", EVAL_MODE_FLAGS)

# %% [markdown]
# **Statistics.** Within a seed the evaluation episodes are averaged first; across seeds we
# report the mean with a Student-t 95% CI (`stats.mean_ci`, which keeps its nominal coverage
# at 5 seeds, where a percentile bootstrap covers the mean about 83% of the time) and the
# interquartile mean with a bootstrap CI (`plancomm.stats`).
#
# **Verdicts** compare the paper's number $p$ with our CI using tolerances fixed in code
# before the runs (`plancomm.judgement`). Success rates are compared on the logit scale,
# $\log(p / (1 - p))$, within 0.2 (5 points at 50%): near 0% or 100% what differs is the
# failure rate, and 95% does not reproduce 99.9%. A fixed absolute tolerance does not work for every
# metric: 5 points of success are a fair allowance on a rate, but the mutual information
# between a message and an action is a hundredth of a bit or less, and an allowance of a few
# hundredths would call any two such numbers equal. So each metric has an absolute floor and
# a relative part, and the tolerance is
#
# $$\text{tol} = \max\left(\text{floor},\ \text{relative} \times |p|\right).$$
#
# *Reproduced*: $p$ lies in $[\text{ci\_low} - \text{tol},\ \text{ci\_high} + \text{tol}]$;
# *partly*: within twice the tolerance; otherwise *not reproduced*. The floor is the smallest
# difference the metric resolves: for the mutual information, a thousandth of a bit, several
# times the upward bias $(|M| - 1)(|A| - 1) / (2 n \ln 2)$ of a plug-in estimate from the $n$
# steps a protocol table counts (printed below). The relative part takes over where the
# quantity is large against its floor. The table gives both and the tolerance they make at the
# smallest and the largest of the paper's values of each metric:

# %%
paper_values = {m: [n.value for n in paper.ALL_NUMBERS if n.metric == m] for m in TOLERANCE}
paper_values["mutual_information_bits"] = [paper.implied_mutual_information(t) for t in "12"]
tolerances = pd.DataFrame(
    {
        "floor": TOLERANCE,
        "relative": RELATIVE_TOLERANCE,
        "paper's values": {m: f"{min(v):.4g} to {max(v):.4g}" for m, v in paper_values.items()},
        "tol at the smallest": {m: tolerance(m, min(v)) for m, v in paper_values.items()},
        "tol at the largest": {m: tolerance(m, max(v)) for m, v in paper_values.items()},
    }
)
display(tolerances)
counted = [
    int(np.sum(r["evaluations"]["sampled/none"]["protocol_counts"][0]))
    for r in load_results(root, "table3")
]
if counted:
    bias = (2 - 1) * (5 - 1) / (2 * np.median(counted) * np.log(2))
    print(
        f"a protocol table of the committed Table 3 runs counts {min(counted):,} to "
        f"{max(counted):,} steps: a plug-in bias of {bias:.5f} bits, and the floor is "
        f"{TOLERANCE['mutual_information_bits'] / bias:.1f} times that"
    )
else:
    print("no Table 3 run is committed: the plug-in bias is not computed")
print(
    f"A seed 'formed a protocol' when the shuffle ablation costs it >= {PROTOCOL_DROP:.0%} "
    f"sampled success."
)

# %% [markdown]
# **Comparability.** A verdict needs the paper's number and ours to measure the same thing.
# Three kinds of row do not, and they keep their numbers but get no verdict (`comparable`
# False, the reason in `caveat`) and are left out of every tally: the cell-by-cell rows of Tables
# 1 and 2, because message labels are arbitrary (a protocol and its relabelling are equally
# good, so a seed matches the paper's cells only by chance; the labelling-free row is the
# mutual information); a row for which no seed has a value (steps to success where no
# episode succeeded); and a Table 6 cell whose untrained policies already pass the "> 1%"
# criterion in most seeds, where the criterion cannot tell training from none. A Table 5 cell
# some of whose seeds had not flattened by the end of training (`results.plateau`, recorded
# with each run) keeps its verdict, and its caveat names how many had.
#
# **The learner the committed runs were trained with.** Chapter 02 corrects two readings of
# the learner: a time-out used to be scored as a terminal state and the learning rate decayed
# over the run. The `episode` scheme keeps the paper's reading on purpose; the `rolling`
# scheme bootstraps a time-out and keeps the learning rate constant, and a rolling run made
# before that correction is not the run `reproduce` would make today. We ask the run store
# which runs of the registry are committed and current, without training or moving anything
# (`reproduce.finished_runs`, what `--no-train` uses), and read from each committed run's
# `config.json` the learner it was trained with:

# %%
experiments = [
    "baseline",
    "table3",
    "table4",
    "table5",
    "table5_3M",
    "table6",
    "tuning",
    "timelimits",
]
wanted = registry(pb, experiments)
current, left_out = finished_runs(wanted, pb, root)
state = pd.DataFrame(
    [{"run": r["run_id"], "state": "current"} for r in current]
    + [{"run": s["run_id"], "state": s["reason"].split(" (")[0]} for s in left_out]
)
state["experiment"] = state["run"].str.split("/").str[0]
state["scheme"] = np.where(state["run"].str.contains("_rolling"), "rolling", "episode")
display(
    state.pivot_table(
        index=["experiment", "scheme"], columns="state", values="run", aggfunc="count", fill_value=0
    )
)

LEARNERS = {
    (True, "constant"): "the corrected learner",
    (False, "linear"): "the paper's reading of the learner",
}


def learner_of(run_id: str) -> str:
    """The learner a committed run was trained with, from its config.json."""
    cfg = json.loads((root / run_id / "config.json").read_text())
    key = (cfg.get("bootstrap_truncation"), cfg.get("lr_schedule"))
    return LEARNERS.get(key, f"time-outs bootstrapped {key[0]}, lr schedule {key[1]}")


def learners(experiment: str, scheme: str) -> str:
    """The learners of an experiment's current runs under one scheme, in words."""
    found = sorted(
        {
            learner_of(r["run_id"])
            for r in current
            if r["spec"]["experiment"] == experiment and r["spec"]["scheme"] == scheme
        }
    )
    return " and ".join(found) if found else "no current run yet"


learner_table = (
    pd.DataFrame(
        [
            {
                "experiment": r["spec"]["experiment"],
                "scheme": r["spec"]["scheme"],
                "learner": learner_of(r["run_id"]),
            }
            for r in current
        ]
        or [{"experiment": "", "scheme": "", "learner": ""}]
    )
    .value_counts()
    .rename("current runs")
    .to_frame()
)
display(learner_table)
counts_by_state = state["state"].value_counts()
display(
    Markdown(
        f"Of the {len(state)} runs the registry lists for these experiments, "
        + ", ".join(f"{n} are {name}" for name, n in counts_by_state.items())
        + ". Every number below comes from the current runs (a run made with other settings "
        "is left out, as `--no-train` leaves it out of the summary); each conclusion names the "
        "learner its evidence was trained with, and a cell without a current run says so."
    )
)

# %% [markdown]
# ## 3. Results
#
# Every number of Tables 1-6, paper beside ours, under both update schemes where both were
# trained (each paper number appears once per scheme), from the current runs. First, which
# evaluation each table's numbers come from:

# %%
results = current
# The random policy's level on each large grid, which a Table 5 cell must leave to get a
# verdict (the took-off rule): from the summary, or played here where it has none.
refs = summary.get("references", {})
if not all("random" in refs.get(s, {}) for s in TABLE5_SETTINGS):
    refs = scripted_reference_table(budget)
random_level = report.random_levels(refs)
rows = pd.DataFrame(
    table_rows(results, random_level=random_level),
    columns=[
        "table",
        "setting",
        "model",
        "metric",
        "condition",
        "scheme",
        "evaluation",
        "paper",
        "mean",
        "ci_low",
        "ci_high",
        "iqm",
        "iqm_ci_low",
        "iqm_ci_high",
        "n_seeds",
        "per_seed",
        "verdict",
        "comparable",
        "caveat",
    ],
)
rows["comparable"] = rows["comparable"].astype(bool)
extras = pd.DataFrame(extra_rows(results), columns=rows.columns)
print(
    f"{len(results)} current runs; {len(rows)} rows for the paper's numbers, "
    f"{int(rows['comparable'].sum())} of them comparable; {len(extras)} rows beyond them"
)
display(rows.groupby("table")["evaluation"].unique().map(", ".join).to_frame("evaluation"))

# %% [markdown]
# The verdicts of the comparable rows, by table and scheme, with the rows that are not
# comparable counted beside them:

# %%
comparable = rows[rows["comparable"]]
counts = comparable.groupby(["table", "scheme"])["verdict"].value_counts().unstack(fill_value=0)
counts["not comparable"] = (
    rows[~rows["comparable"]]
    .groupby(["table", "scheme"])
    .size()
    .reindex(counts.index, fill_value=0)
)
display(counts)
totals = tally(rows.to_dict("records"))
print(", ".join(f"{k}: {v}" for k, v in totals.items()))


# %%
def show(table: str, metric: str | None = None) -> None:
    """The rows of one table as a compact frame, captioned with the evaluation they use."""
    sub = rows[rows["table"] == table]
    if metric is not None:
        sub = sub[sub["metric"] == metric]
    if sub.empty:
        print(f"Table {table}: no current run")
        return
    print(f"Table {table} ({', '.join(sub['evaluation'].unique())} evaluation)")
    cols = [
        "scheme",
        "evaluation",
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
    display(sub[cols].reset_index(drop=True))


for t in ("3", "4", "5"):
    show(t)

# %% [markdown]
# Tables 1 and 2 give $P(\text{action} \mid \text{message})$ cell by cell, counted over the
# sampled evaluation. Message labels are arbitrary (a protocol and its relabelling are equally
# good), so the cells cannot match except by chance and are not comparable; the row that can
# be compared is the mutual information between message and action, which we compute from the
# paper's own tables assuming both messages equally frequent (Chapter 3).

# %%
show("1", "mutual_information_bits")
show("2", "mutual_information_bits")
cells = rows[rows["metric"] == "p_action_given_message"]
print(
    f"cell-by-cell rows of Tables 1-2: {len(cells)}, comparable: {int(cells['comparable'].sum())}"
)

# %% [markdown]
# Table 6 asks, for each of its message spaces, whether LDC "converged to > 1% success"; we
# read it as greedy success after training above 1%, per seed, and give the fraction of seeds
# (the paper's Yes = 1, No = 0):

# %%
t6 = rows[rows["table"] == "6"].assign(
    ours_converged=lambda d: d["mean"] >= 0.5, paper_converged=lambda d: d["paper"] >= 0.5
)
t6c = t6[t6["comparable"]]
if len(t6c):
    agree = (t6c["ours_converged"] == t6c["paper_converged"]).mean()
    print(
        f"Table 6 (greedy evaluation): {len(t6)} message spaces, {len(t6c)} comparable; ours "
        f"and the paper agree on converged / not converged (majority of seeds) for "
        f"{agree:.0%} of the comparable ones"
    )
else:
    print("Table 6: no comparable message space has a current run")
display(
    t6[["scheme", "evaluation", "condition", "paper", "mean", "per_seed", "verdict", "comparable"]]
)

# %% [markdown]
# ### Table 5, every row
#
# Table 5 is trained at its own length (`Budget.table5_env_steps`, chosen where the learning
# curves flatten) with several seeds per cell. Beyond the paper's cells (rolling scheme, from
# scratch, goal order shuffled, both grids), it has the variant where each agent sees only its
# teammate's goal, so that a message is the only way to learn its own (*forced
# communication*, the positive control of every claim that messages carry nothing); a
# curriculum (the $15 \times 15$ runs start from the same model and seed's $10 \times 10$
# weights); the goal order fixed (agent $i$ may then take goal $i$ by convention); and the
# paper's literal learner (the episode scheme) on $10 \times 10$. For each cell: greedy success
# with its bootstrap CI over the committed seeds, how many of the budget's seeds are
# committed, how many had flattened, and for the models that talk, what hearing another
# episode's messages or all-zero messages does to success under greedy actions.

# %%
GRID10, GRID15 = TABLE5_SETTINGS
PAPER_CELL = ("rolling", True, None)  # (scheme, goal order shuffled, warm start): the paper's
t5_cells = table5_cells(results, pb)  # (row, model) -> the cell's planned and committed runs


def success_of(runs: list[dict], condition: str) -> list[float]:
    """Per-seed success of ``runs`` under one evaluation condition."""
    return [r["evaluations"][condition]["success_rate"] for r in runs]


def ci_text(values, fmt: str = "{:.1%}") -> str:
    """Mean and Student-t 95% CI of ``values``, formatted ('not measured' when empty)."""
    values = list(values)
    if not values:
        return "not measured"
    ci = mean_ci(values)
    return f"{fmt.format(ci.estimate)} [{fmt.format(ci.low)}, {fmt.format(ci.high)}]"


def points(values) -> str:
    """Mean and CI of per-seed differences of two rates, in signed percentage points."""
    return ci_text([100 * v + 0.0 for v in values], "{:+.1f}") + " points"


def seeds_text(cell: dict) -> str:
    """How many of a cell's seeds are committed, and how many of them had flattened."""
    out = f"{len(cell.runs)} of {len(cell.planned)} seeds"
    flat = cell.seeds_flattened
    return out if flat == len(cell.runs) else f"{out}, {flat} flattened"


def cell_text(cell: dict, condition: str = "greedy/none") -> str:
    """A cell's success with its CI and seeds, or 'not trained yet'."""
    if not cell.runs:
        return "not trained yet"
    return f"{ci_text(success_of(cell.runs, condition))} ({seeds_text(cell)})"


def gap(cell: dict, ablate: str, mode: str = "greedy-actions") -> list[float]:
    """Per seed, success under an ablation minus success with the real messages."""
    return [
        a - b
        for a, b in zip(
            success_of(cell.runs, f"{mode}/{ablate}"),
            success_of(cell.runs, f"{mode}/none"),
            strict=True,
        )
    ]


t5_frame = pd.DataFrame(
    [
        {
            "row": c.row.name,
            "model": paper.MODEL_NAMES[m],
            "greedy success": cell_text(c),
            "messages shuffled": points(gap(c, "shuffle")) if c.runs and talks(m) else "–",
            "messages zeroed": points(gap(c, "zero")) if c.runs and talks(m) else "–",
        }
        for (row, m), c in t5_cells.items()
    ]
)
with pd.option_context("display.max_colwidth", None):
    display(
        t5_frame.pivot(index="row", columns="model", values="greedy success")
        .reindex(
            index=list(dict.fromkeys(t5_frame["row"])),
            columns=[paper.MODEL_NAMES[m] for m in MODELS],
        )
        .fillna("–")
    )
    display(
        t5_frame[t5_frame["messages shuffled"] != "–"].set_index(["row", "model"])[
            ["messages shuffled", "messages zeroed"]
        ]
    )
untrained = [
    c.row.name + ", " + paper.MODEL_NAMES[c.model] for c in t5_cells.values() if not c.runs
]
print(
    f"Table 5 at {pb.table5_env_steps:,} env steps per run; {len(untrained)} of "
    f"{len(t5_cells)} cells not trained yet"
    + (f" (`{T5_COMMAND}` trains them)" if untrained else "")
)

# %% [markdown]
# ### The headline, Table 5, with error bars

# %%
t5 = rows[rows["table"] == "5"].assign(model=lambda d: d["model"].map(paper.MODEL_NAMES))
at_3m = extras[
    (extras["table"] == "5 at 3M")
    & (extras["metric"] == "success_rate")
    & (extras["condition"] == "goal order shuffled")
    & (extras["evaluation"] == "greedy")
].assign(model=lambda d: d["model"].map(paper.MODEL_NAMES))
order = [paper.MODEL_NAMES[m] for m in MODELS]
SERIES = (
    ("rolling", t5, "ours, rolling, Table 5's length"),
    ("episode", t5, "ours, episode, Table 5's length"),
    ("episode", at_3m, "ours, episode, the earlier length"),
)
fig, axes = plt.subplots(
    1, len(TABLE5_SETTINGS), figsize=(12, 3.9), sharey=True, layout="constrained", squeeze=False
)
palette = dict(
    zip([label for *_, label in SERIES], sns.color_palette("deep", len(SERIES)), strict=True)
)
for ax, setting in zip(axes.flat, TABLE5_SETTINGS, strict=True):
    ref = pd.Series({paper.MODEL_NAMES[m]: t5_paper[(setting, m)] for m in MODELS}).reindex(order)
    ax.bar(range(3), ref.to_numpy(), color="0.85", edgecolor="0.45", label="paper")
    for k, (scheme, frame, label) in enumerate(SERIES):
        s = frame[(frame["setting"] == setting) & (frame["scheme"] == scheme)]
        s = s.set_index("model").reindex(order)
        have = s["mean"].notna().to_numpy()
        if not have.any():
            continue
        x = np.arange(3) + (k - 1) * 0.25
        err = np.vstack([s["mean"] - s["ci_low"], s["ci_high"] - s["mean"]])
        ax.errorbar(
            x[have],
            s["mean"].to_numpy()[have],
            yerr=err[:, have],
            fmt="D",
            capsize=4,
            color=palette[label],
            label=label,
        )
    if refs.get(setting):
        level = refs[setting]["scripted_nocomm"]["success_rate"]
        ax.axhline(level, ls="--", color="0.35", lw=1, label="scripted no-comm")
    ax.set_xticks(range(3), order)
    ax.set_title(setting, fontsize="medium")
    ax.set_xlabel("model")
    ax.set_ylabel("greedy success rate")
    ax.set_ylim(-0.03, 1.05)
    ax.yaxis.set_major_formatter(PercentFormatter(1.0))
handles = {h.get_label(): h for ax in axes.flat for h in ax.get_legend_handles_labels()[0]}
axes.flat[-1].legend(
    handles.values(), handles.keys(), loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False
)
plots.wrap_xticklabels(fig, width=13)
plt.show()

# %% [markdown]
# **Figure 1.** Table 5: the paper's success rates (grey bars) and ours under greedy
# evaluation, mean over the committed seeds with the Student-t 95% CI: the paper's cells at
# Table 5's length with the corrected learner (rolling scheme), the paper's literal learner
# (episode scheme, $10 \times 10$ only) at the same length, and the paper's literal learner at
# the paper budget's earlier length (the `table5_3M` runs). The dashed line is the scripted
# policy that never communicates. A marker that is missing is a cell not trained yet.
#
# ### Every comparable verdict that is not "reproduced"
#
# Each with the direction, the learner its runs were trained with and the row's caveat,
# computed from the rows (the explanations are the chapters').

# %%
bad = comparable[comparable["verdict"] != "reproduced"]
out = bad[
    [
        "table",
        "scheme",
        "evaluation",
        "setting",
        "model",
        "metric",
        "condition",
        "paper",
        "mean",
        "ci_low",
        "ci_high",
        "verdict",
    ]
].copy()


def reason(row) -> str:
    """Why a row differs, in words computed from the row and the runs behind it."""
    words = [
        "ours higher" if row["mean"] > row["paper"] else "ours lower",
        learners(TABLE_EXPERIMENTS[f"table{row['table']}"], row["scheme"]),
    ]
    if row["table"] == "5" and refs.get(row["setting"]):
        words.append(
            f"a scripted team without messages succeeds in "
            f"{refs[row['setting']]['scripted_nocomm']['success_rate']:.1%}"
        )
    if row["caveat"]:
        words.append(row["caveat"])
    return "; ".join(words)


out["reason"] = [reason(r) for _, r in bad.iterrows()]
with pd.option_context("display.max_colwidth", None):
    display(out.reset_index(drop=True))

# %% [markdown]
# ### Beyond the paper's numbers

# %%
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
if refs:
    display(pd.DataFrame({(s, k): v for s, d in refs.items() for k, v in d.items()}).T)

# %% [markdown]
# ### Claim by claim
#
# A claim is more than its table cells: "the messages are used" is a statement about the
# difference that removing them makes, and "communication is necessary" about what silent
# agents can do. For each claim we name its parts, test each on the current runs under every
# update scheme that has them, and conclude. A part *holds* when it holds under every scheme
# measured, *holds only under* a scheme when it does under some, *does not hold*, or is *not
# yet measured* when no current run bears on it. The claim is *reproduced* when every part
# holds, *not reproduced* when none holds anywhere, *partly reproduced* otherwise, and *not
# yet measured* when no part is. Each part's test is written beside it. Paired differences
# are per seed, with a 95% CI over seeds (Student-t). Where a claim rests on messages carrying
# nothing, Table 5's forced-communication row is the positive control: there a team can only
# succeed through its messages, so the same ablation must find them.


# %%
def pick(frame: pd.DataFrame, **match) -> pd.DataFrame:
    """The rows of ``frame`` whose columns equal the given values."""
    for key, value in match.items():
        frame = frame[frame[key] == value]
    return frame


def per_seed(table: str, scheme: str, condition: str, frame: pd.DataFrame = rows) -> list:
    """The per-seed success of one row (Tables 3-5); empty when the row has no run."""
    sub = pick(frame, table=table, scheme=scheme, metric="success_rate", condition=condition)
    return [] if sub.empty else [v for v in sub["per_seed"].iloc[0] if v is not None]


def status(by_scheme: dict[str, bool | None]) -> str:
    """A part's status from its test under each scheme that should have it (None: not
    measured there yet)."""
    measured = {s: v for s, v in by_scheme.items() if v is not None}
    held = [s for s, v in measured.items() if v]
    missing = [s for s, v in by_scheme.items() if v is None]
    if not measured:
        return "not yet measured"
    where = f" under the {' and '.join(measured)} scheme" if missing else ""
    later = f" (the {' and '.join(missing)} scheme not yet measured)" if missing else ""
    if len(held) == len(measured):
        return f"holds{where}{later}"
    if not held:
        return f"does not hold{where}{later}"
    return f"holds only under the {' and '.join(held)} scheme{later}"


def conclude(parts: dict[str, str]) -> str:
    """A claim's verdict from the statuses of its parts ('so far' while a part, or a scheme
    of one, is not yet measured)."""
    found = [s for s in parts.values() if s != "not yet measured"]
    if not found:
        return "not yet measured"
    so_far = " so far" if any("not yet measured" in s for s in parts.values()) else ""
    if all(s.startswith("holds") and not s.startswith("holds only") for s in found):
        return "reproduced" + so_far
    if not any(s.startswith("holds") for s in found):
        return "not reproduced" + so_far
    return "partly reproduced" + so_far


def claim_text(
    label: str, statement: str, parts: dict[str, str], evidence: dict[str, str], after: str = ""
) -> str:
    """A claim's conclusion: the verdict, then each part with its status and evidence."""
    lines = [f"**{label}, {statement}: {conclude(parts)}.**", ""]
    lines += [f"- *{part}*: {s}. {evidence[part]}" for part, s in parts.items()]
    return "\n".join(lines) + (f"\n\n{after}" if after else "")


verdicts: dict[str, str] = {}
schemes = sorted(rows["scheme"].unique())
forced_row = next(row for row in TABLE5_ROWS if row.setting.endswith("forced"))


def forced_control(model: str) -> str:
    """The positive control: a model on Table 5's forced row, with and without the messages."""
    cell = t5_cells[(forced_row, model)]
    if not cell.runs:
        return (
            f"On Table 5's forced-communication row, the positive control, "
            f"{NAME[model]} is not trained yet (`{T5_COMMAND}`)."
        )
    found = sum(-g >= PROTOCOL_DROP for g in gap(cell, "shuffle", mode="sampled"))
    verdict = (
        f"there {found} of {len(cell.runs)} seeds formed a protocol (the shuffle "
        f"costs them {PROTOCOL_DROP:.0%} of sampled success or more), so the ablation "
        "finds a protocol where one is used"
        if 2 * found > len(cell.runs)
        else f"{found} of {len(cell.runs)} seeds formed a protocol there: "
        "even where talking is necessary this model has not learned a protocol the "
        "ablation could find, so on the other rows its silence does not tell an unused "
        "protocol from none"
    )
    silent = t5_cells[(forced_row, "nocomm")]
    floor = f" (the silent team: {ci_text(silent.success('sampled/none'))})" if silent.runs else ""
    return (
        f"On Table 5's forced-communication row, the positive control, "
        f"{NAME[model]} succeeds in {ci_text(cell.success('sampled/none'))} of episodes "
        f"with sampled actions{floor} and {cell_text(cell, 'greedy-actions/none')} under "
        f"greedy actions, and "
        f"hearing another episode's messages changes that by {points(gap(cell, 'shuffle'))}"
        f" (all-zero messages: {points(gap(cell, 'zero'))}): {verdict}."
    )


def controlled(part_status: str, model: str) -> str:
    """A status that rests on an ablation finding nothing, noting when its positive control
    (the model on Table 5's forced row) is not measured yet, or measured without the model
    learning to talk there (then the measure's own controls are Chapter 8's)."""
    cell = t5_cells[(forced_row, model)]
    if part_status == "not yet measured":
        return part_status
    if not cell.runs:
        note = "its positive control, Table 5's forced row, not yet measured"
    elif 2 * sum(-g >= PROTOCOL_DROP for g in gap(cell, "shuffle", mode="sampled")) > len(
        cell.runs
    ):
        return part_status
    else:
        note = (
            "on Table 5's forced row the model did not learn to talk either, so the "
            "measure's positive controls are Chapter 8's scripted and gradient-trained "
            "senders"
        )
    if part_status.endswith(")"):
        return f"{part_status[:-1]}; {note})"
    return f"{part_status} ({note})"


# C1: the mutual information (Tables 1-2) and whether the seeds use this episode's messages
mi = pick(rows, metric="mutual_information_bits")
formed = pick(extras, metric="formed_protocol", condition="messages")
c1_schemes = list(SCHEMES)  # Tables 1-4 are trained under both


def formed_share(scheme: str) -> tuple[int, int]:
    """Seeds of Tables 3-4 under one scheme that formed a protocol, and all of them."""
    sub = pick(formed, scheme=scheme)
    return int(sum(map(sum, sub["per_seed"]))), int(sub["n_seeds"].sum())


mi_text = "; ".join(
    f"Table {r.table}, {r.scheme}: {r.mean:.4f} bits [{r.ci_low:.4f}, "
    f"{r.ci_high:.4f}] against {r.paper:.4f}"
    for r in mi.itertuples()
)
gaps = {
    (t, s): np.subtract(per_seed(t, s, "messages"), per_seed(t, s, "ablated (0)"))
    for t in ("3", "4")
    for s in schemes
    if per_seed(t, s, "messages")
}
gap_text = {
    t: ", ".join(f"{points(gaps[(t, s)])} ({s} scheme)" for s in schemes if (t, s) in gaps)
    or "not measured"
    for t in ("3", "4")
}
c1_parts = {
    "the receiver's action depends on the message as much as the paper's Tables 1-2 imply": status(
        {
            s: (
                bool((pick(mi, scheme=s)["verdict"] == "reproduced").all())
                if len(pick(mi, scheme=s))
                else None
            )
            for s in c1_schemes
        }
    ),
    f"hearing another episode's messages costs most seeds {PROTOCOL_DROP:.0%} of sampled "
    "success or more (Tables 3-4)": controlled(
        status(
            {
                s: (2 * formed_share(s)[0] > formed_share(s)[1] if formed_share(s)[1] else None)
                for s in c1_schemes
            }
        ),
        "ldc",
    ),
}
c1_evidence = dict(
    zip(
        c1_parts,
        (
            f"The mutual information between the message received and the action, sampled "
            f"evaluation: {mi_text or 'not measured'}.",
            "; ".join(
                f"{k} of {n} seeds formed a protocol ({s} scheme)"
                for s in c1_schemes
                for k, n in [formed_share(s)]
                if n
            )
            + ". Setting the message to 0 changes "
            f"greedy success by {gap_text['3']} on the fully observable grid (Table 3) and by "
            f"{gap_text['4']} with vision 3 (Table 4). " + forced_control("ldc"),
        ),
        strict=True,
    )
)
control = [r for r in load_results(root, "control_long") if r["spec"]["model"] == "ldc"]
arms = {
    "discrete": [r for r in control if not r["spec"]["settings"]],
    "continuous (DIAL without its noise, an upper bound)": [
        r
        for r in control
        if dict(map(tuple, r["spec"]["settings"])) == {"channel": "dial", "channel_noise": 0.0}
    ],
}
trained_arms = [a for a in arms if arms[a]]
c1_after = (
    f"On chapter 08's forced-communication $6 \\times 6$ grid "
    f"({arms[trained_arms[0]][0]['spec']['env_steps']:,} steps), LDC reaches "
    + " and ".join(
        f"{ci_text(success_of(arms[a], 'greedy/none'))} greedy success with its {a} "
        f"channel ({len(arms[a])} seeds)"
        for a in trained_arms
    )
    + ". "
    if trained_arms
    else ""
) + " ".join(
    f"Tables 1-4's {s}-scheme runs were trained with {learners('table3', s)}." for s in c1_schemes
)
verdicts["C1"] = conclude(c1_parts)

# C2: LDC beside the silent baseline on 6 x 6 vision 3, and the ablation there
silent = {
    s: [
        r["evaluations"]["greedy/none"]["success_rate"]
        for r in results
        if r["spec"]["experiment"] == "baseline"
        and r["spec"]["scheme"] == s
        and r["spec"]["setting"] == "6x6 PO vision 3"
    ]
    for s in schemes
}


def beats_silence(s: str) -> bool | None:
    """Whether LDC's CI on Table 4 lies above the silent baseline's, under scheme ``s``."""
    talk, quiet = per_seed("4", s, "messages"), silent.get(s, [])
    if not talk or not quiet:
        return None
    return mean_ci(talk).low > mean_ci(quiet).high


t4_paper = pick(rows, table="4", metric="success_rate").drop_duplicates("condition")
paper_gap = (
    float(t4_paper["paper"].iloc[0] - t4_paper["paper"].iloc[1])
    if len(t4_paper) > 1
    else paper.TABLE_4[0].value - paper.TABLE_4[1].value
)
c2_parts = {
    "with messages LDC succeeds more often than the silent baseline on 6 x 6 vision 3 (its "
    "CI above the baseline's)": status({s: beats_silence(s) for s in SCHEMES}),
    "setting the message to 0 costs success on 6 x 6 vision 3 (paired CI above 0)": status(
        {s: (bool(mean_ci(gaps[("4", s)]).low > 0) if ("4", s) in gaps else None) for s in SCHEMES}
    ),
}
c2_evidence = dict(
    zip(
        c2_parts,
        (
            "LDC's greedy success: "
            + (
                ", ".join(
                    f"{ci_text(per_seed('4', s, 'messages'))} ({s}, {len(per_seed('4', s, 'messages'))} "
                    "seeds)"
                    for s in schemes
                    if per_seed("4", s, "messages")
                )
                or "not measured"
            )
            + "; the no-communication baseline's: "
            + (
                ", ".join(
                    f"{ci_text(silent[s])} ({s}, {len(silent[s])} seeds)"
                    for s in schemes
                    if silent.get(s)
                )
                or "not measured"
            )
            + ".",
            f"Messages minus messages set to 0: {gap_text['4']}. The paper's own evidence is a gap of "
            f"{paper_gap:.1%} between its two Table 4 numbers, "
            f"{paper_gap / TOLERANCE['success_rate']:.0%} of the floor of a success-rate verdict.",
        ),
        strict=True,
    )
)
c2_after = " ".join(
    f"Table 4's {s}-scheme runs were trained with {learners('table4', s)}."
    for s in schemes
    if per_seed("4", s, "messages")
)
verdicts["C2"] = conclude(c2_parts)
display(
    Markdown(
        claim_text("C1", "LDC learns a protocol that is used", c1_parts, c1_evidence, c1_after)
    )
)
display(
    Markdown(
        claim_text(
            "C2", "communication helps under partial observability", c2_parts, c2_evidence, c2_after
        )
    )
)

# %%
# C3: Table 6, and what the number of tokens does to greedy success
capacity = evaluations_frame([r for r in results if r["spec"]["experiment"] == "table6"])
t6_schemes = list(TABLE6_SCHEMES)
c3_parts = {
    "the message spaces the paper marks converged converge (most seeds above 1% greedy "
    "success)": status(
        {
            s: (
                bool(pick(t6c, scheme=s, paper_converged=True)["ours_converged"].all())
                if len(pick(t6c, scheme=s, paper_converged=True))
                else None
            )
            for s in t6_schemes
        }
    ),
    "the message spaces the paper marks not converged do not": status(
        {
            s: (
                not bool(pick(t6c, scheme=s, paper_converged=False)["ours_converged"].any())
                if len(pick(t6c, scheme=s, paper_converged=False))
                else None
            )
            for s in t6_schemes
        }
    ),
}
if len(capacity):
    trained = pick(capacity, mode="greedy", ablate="none")
    by_tokens = trained.groupby("message_count")["success_rate"].mean()
    untrained_level = pick(capacity, mode="greedy", ablate="init")["success_rate"].mean()
    tokens_text = (
        f"Before training the same networks succeed in {untrained_level:.1%} of episodes on "
        f"average (greedy), so passing is learning. Greedy success after training goes from "
        f"{by_tokens.iloc[0]:.1%} with {by_tokens.index[0]} token per step to "
        f"{by_tokens.iloc[-1]:.1%} with {by_tokens.index[-1]} (means over symbol ranges and "
        f"seeds)."
    )
else:
    tokens_text = "No Table 6 run is current."
ours_yes, paper_yes = int(t6c["ours_converged"].sum()), int(t6c["paper_converged"].sum())
marked = {flag: t6c[t6c["paper_converged"] == flag] for flag in (True, False)}
c3_evidence = dict(
    zip(
        c3_parts,
        (
            f"Most seeds pass the criterion in {int(marked[True]['ours_converged'].sum())} of the "
            f"{len(marked[True])} comparable message spaces the paper marks converged.",
            f"Most seeds pass it in {int(marked[False]['ours_converged'].sum())} of the "
            f"{len(marked[False])} the paper marks not converged ({ours_yes} of {len(t6c)} comparable "
            f"spaces in all, where the paper has {paper_yes}). {tokens_text}",
        ),
        strict=True,
    )
)
c3_after = " ".join(
    f"The sweep's {s}-scheme runs were trained with {learners('table6', s)}." for s in t6_schemes
)
verdicts["C3"] = conclude(c3_parts)
display(
    Markdown(
        claim_text(
            "C3",
            "more message capacity prevents LDC from converging",
            c3_parts,
            c3_evidence,
            c3_after,
        )
    )
)

# %%
# C4: Table 5's paper cells at Table 5's length, under each scheme that has them
t5_rows = pick(rows, table="5")
expected_grids = {
    s: [row.setting for row in TABLE5_ROWS if row.paper_grid and row.scheme == s] for s in SCHEMES
}


def cells_hold(model: str, scheme: str) -> bool | None:
    """Whether every paper cell of ``model`` under ``scheme`` got the verdict 'reproduced':
    False as soon as one measured cell did not, None while none failed but a grid of the
    scheme has no run."""
    grids = expected_grids.get(scheme, [])
    sub = pick(t5_rows, model=model, scheme=scheme)
    if (sub["verdict"] != "reproduced").any():
        return False
    if not grids or set(sub["setting"]) != set(grids):
        return None
    return True


def falls_with_size(scheme: str) -> bool | None:
    """Whether LDC's CI on 15 x 15 lies below its CI on 10 x 10 (both grids needed)."""
    cells = {g: pick(t5_rows, model="ldc", scheme=scheme, setting=g) for g in TABLE5_SETTINGS}
    if any(c.empty for c in cells.values()):
        return None
    return bool(cells[GRID15]["ci_high"].iloc[0] < cells[GRID10]["ci_low"].iloc[0])


def paper_cells_text(model: str) -> str:
    """Our greedy success of one model on the paper's cells, beside the paper's number; the
    paper's learner's row also with its sampled success beside the random policy's."""
    parts = []
    for row in TABLE5_ROWS:
        if row.paper_grid and model in row.models:
            cell = t5_cells[(row, model)]
            verdict = pick(t5_rows, model=model, scheme=row.scheme, setting=row.setting)["verdict"]
            sampled = (
                f" and {ci_text(cell.success('sampled/none'))} with sampled actions, "
                f"against the random policy's {random_level[row.setting]:.1%}"
                if row.scheme == "episode" and cell.runs
                else ""
            )
            parts.append(
                f"{row.name}, {cell_text(cell)}{sampled}"
                + (f", *{verdict.iloc[0]}*" if len(verdict) else "")
                + f" (the paper: {t5_paper[(row.setting, model)]:.1%})"
            )
    return "; ".join(parts)


c4_schemes = [s for s in SCHEMES if expected_grids[s]]
c4_parts = {
    "without communication neither grid is solved (the paper's 0.0%)": status(
        {s: cells_hold("nocomm", s) for s in c4_schemes}
    ),
    "LDC's success falls with the grid's size (its 15 x 15 CI below its 10 x 10 CI)": status(
        {
            s: falls_with_size(s)
            for s in c4_schemes
            if set(TABLE5_SETTINGS) <= set(expected_grids[s])
        }
    ),
    "Intention Communication stays near the top on both grids (the paper's numbers)": status(
        {s: cells_hold("ic", s) for s in c4_schemes}
    ),
}
c4_evidence = dict(
    zip(
        c4_parts,
        (
            "Greedy success without communication. " + paper_cells_text("nocomm") + ".",
            "LDC's greedy success. " + paper_cells_text("ldc") + ".",
            "Intention Communication's greedy success. " + paper_cells_text("ic") + ".",
        ),
        strict=True,
    )
)
short = [r for r in results if r["spec"]["experiment"] == "table5_3M"]
more = []
if refs:
    more.append(
        "A scripted team that never communicates succeeds in "
        + " and ".join(
            f"{refs[s]['scripted_nocomm']['success_rate']:.1%} ({s.split(' ')[0]})"
            for s in TABLE5_SETTINGS
            if s in refs
        )
        + "."
    )
if short:
    ev = evaluations_frame(short)
    top = pick(ev, ablate="none").groupby("mode")["success_rate"].max()
    more.append(
        f"With the paper's literal learner at the paper budget's earlier length "
        f"({short[0]['spec']['env_steps']:,} steps, {len(short)} runs), no cell exceeds "
        f"{top['greedy']:.1%} greedy and {top['sampled']:.1%} sampled success."
    )
for row in TABLE5_ROWS:
    if row.paper_grid:
        continue  # the paper's cells, above
    if not any(t5_cells[(row, m)].runs for m in row.models):
        more.append(f"Table 5's row {row.name}: not trained yet.")
        continue
    more.append(
        f"Table 5's row {row.name}: "
        + ", ".join(f"{NAME[m]} {cell_text(t5_cells[(row, m)])}" for m in row.models)
        + "."
    )
more.append(
    f"Every Table 5 run is {pb.table5_env_steps:,} steps long; the learner of its "
    f"rolling-scheme runs: {learners('table5', 'rolling')}; of its episode-scheme "
    f"runs: {learners('table5', 'episode')}."
)
verdicts["C4"] = conclude(c4_parts)
display(
    Markdown(
        claim_text(
            "C4",
            "without communication the large grids are unsolvable, LDC "
            "collapses with size, Intention Communication scales",
            c4_parts,
            c4_evidence,
            " ".join(more),
        )
    )
)

# %% [markdown]
# For C5 we open the committed Intention Communication agent of chapter 05 (seed 0 of Table
# 5's $10 \times 10$ cell, rolling scheme, from scratch), record this budget's evaluation
# episodes, and ask the two questions of chapter 05 Section 5 with the same package functions:
# does a linear readout find the agent's future cell better in the imagined state $z_{t+H}$
# than in the present $z_t$, and does imagining a fixed action move the decoded position as
# the action moves it on the grid (slope 1 for a world model, 0 for a transition that ignores
# its action)? The third part asks whether the teammate uses the messages that summarise the
# plan, on every committed seed of Table 5's paper cells, with the forced row as the control.

# %%
ic_spec = next(
    s
    for s in registry(pb, ["table5"])
    if s.model == "ic"
    and s.seed == 0
    and s.setting == GRID10
    and (s.scheme, s.shuffle_goals, s.warm_start) == PAPER_CELL
)
assert keeps_checkpoint(ic_spec), f"{ic_spec.run_id} keeps no weights"
has_agent = (root / ic_spec.run_id / "checkpoint.pt").is_file()
if has_agent:
    ic_agent, ic_cfg = load_run(root / ic_spec.run_id)
    ic_agent.eval()
    # as in chapter 05: without the critic's extra pass on timed-out episodes (training's
    # bootstrap), so that the recording hooks keep the acting pass of every step
    record_cfg = dataclasses.replace(ic_cfg, bootstrap_truncation=False)
    trace = record_ic_episodes(ic_agent, record_cfg, budget.agent_eval_episodes, seed=2024)
    held_out = regression.episode_split(trace.episode, test_fraction=0.3, seed=0)
    readout = plan_position_probes(trace, held_out).groupby(["k", "source"])["accuracy"].mean()
    horizon = ic_cfg.horizon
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
    imagined = readout.loc[(horizon, "imagined z_(t+k)")]
    present = readout.loc[(horizon, "current z_t")]
    print(f"{ic_spec.run_id}: {trace.episodes} episodes, {trace.rows:,} steps")
else:
    print(f"{ic_spec.run_id} has no committed checkpoint yet: `{T5_COMMAND}` makes it")
SLOPE_ABOVE = 0.5  # nearer a world model's 1 than an action-blind transition's 0
ic_paper_cells = [t5_cells[(row, "ic")] for row in TABLE5_ROWS if row.is_paper_cell]
ic_seeds = [r for c in ic_paper_cells for r in c.runs]
ic_formed = [
    r["evaluations"]["sampled/none"]["success_rate"]
    - r["evaluations"]["sampled/shuffle"]["success_rate"]
    >= PROTOCOL_DROP
    for r in ic_seeds
]
c5_parts = {
    "a linear readout finds the agent's cell H steps ahead better in the imagined state than "
    "in the present one": status({"rolling": bool(imagined > present) if has_agent else None}),
    f"imagining a fixed action moves the decoded position as the action does (slope above "
    f"{SLOPE_ABOVE:g} for both agents)": status(
        {"rolling": all(v > SLOPE_ABOVE for v in slopes) if has_agent else None}
    ),
    f"the teammate uses the messages (hearing another episode's costs most seeds "
    f"{PROTOCOL_DROP:.0%} of sampled success or more)": controlled(
        status({"rolling": 2 * sum(ic_formed) > len(ic_formed) if ic_formed else None}), "ic"
    ),
}
agent_words = (
    f"On {ic_spec.run_id} (trained with {learner_of(ic_spec.run_id)}), " if has_agent else ""
)
c5_evidence = dict(
    zip(
        c5_parts,
        (
            (
                f"{agent_words}held-out accuracy {imagined:.1%} from the imagined state and "
                f"{present:.1%} from the present one, {horizon} steps ahead."
                if has_agent
                else f"The agent is not trained yet (`{T5_COMMAND}`)."
            ),
            (
                "Slopes "
                + " and ".join(f"{v:+.2f}" for v in slopes)
                + " (the two agents; chapter 05 "
                "has the full analysis)."
                if has_agent
                else "Not measured without the agent."
            ),
            (
                f"{sum(ic_formed)} of {len(ic_formed)} seeds of Table 5's paper cells formed a protocol; "
                "hearing another episode's messages changes greedy-action success by "
                + "; ".join(
                    f"{points(gap(c, 'shuffle'))} ({c.row.name}, {seeds_text(c)})"
                    for c in ic_paper_cells
                    if c.runs
                )
                + ". "
                if ic_formed
                else "No seed of Table 5's paper cells is trained yet. "
            )
            + forced_control("ic"),
        ),
        strict=True,
    )
)
verdicts["C5"] = conclude(c5_parts)
display(
    Markdown(
        claim_text(
            "C5", "the ITGM is a world model whose plan the MGN summarises", c5_parts, c5_evidence
        )
    )
)

# %% [markdown]
# ## 4. Ambiguity log
#
# Each point where the paper is unclear or contradicts itself, the reading we chose, the
# setting that switches it (`plancomm.ambiguities`), and what we measured about the other
# reading.

# %%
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
# less per step than a rolling A2C with the same losses (Chapters 2 and 6). Two more readings
# inside the learner, how a time-out enters the returns and over what horizon the learning
# rate decays, decide whether the no-communication agent learns the $10 \times 10$ grid at all
# (Chapter 2 measures both); Section 2 lists which committed runs were trained with which
# reading. And the length of Table 5's training had to be chosen from the learning curves
# themselves, with the plateau of every run recorded beside it.
#
# The models also differ in what a step costs, so a comparison at a fixed step budget is not
# one at fixed compute. We count the multiply-adds of one acting forward pass per agent and
# step (`plancomm.flops`: every matrix product the pass executes, Intention Communication's
# imagined steps and attention included) for each model as Table 5 builds it on the
# $10 \times 10$ grid, and read beside them the training time per environment step of the
# committed runs of Table 5's paper cells (rolling scheme):

# %%
macs = macs_per_model({m: spec("table5", m, GRID10, "rolling", 0, 1).config(pb) for m in MODELS})
timed = [
    r
    for row in TABLE5_ROWS
    if row.is_paper_cell
    for m in row.models
    for r in t5_cells[(row, m)].runs
]
step_time = pd.DataFrame(
    [{"model": r["spec"]["model"], "us": 1e6 * r["train_wall_s"] / r["env_steps"]} for r in timed],
    columns=["model", "us"],
)
cost = (
    pd.DataFrame(
        {
            "multiply-adds per agent-step": pd.Series(macs),
            "training time per env step (us, Table 5 runs)": step_time.groupby("model")[
                "us"
            ].mean(),
            "runs timed": step_time.groupby("model").size(),
        }
    )
    .reindex(list(MODELS))
    .fillna({"runs timed": 0})
)
display(cost.rename(index=paper.MODEL_NAMES))
ratio_macs = macs["ic"] / macs["ldc"]
per_step = cost["training time per env step (us, Table 5 runs)"]
timing = (
    f"A training step of the committed runs took {per_step['ic'] / per_step['ldc']:.1f} "
    f"times as long ({int(cost.loc['ic', 'runs timed'])} and "
    f"{int(cost.loc['ldc', 'runs timed'])} runs): the environment and the bookkeeping cost "
    f"the same for every model and dilute the gap."
    if per_step[["ic", "ldc"]].notna().all()
    else "The training time per step of the two is not measured yet: Table 5's runs of both "
    "are not all committed."
)
display(
    Markdown(
        f"Intention Communication's forward pass costs {macs['ic']:,.0f} multiply-adds per agent "
        f"and step, {ratio_macs:.1f} times LDC's {macs['ldc']:,.0f}: its imagined steps "
        f"and the MGN's attention over them come on top of a network of LDC's size. {timing}"
    )
)

# %% [markdown]
# ## 6. Compute
#
# Summed from the records of the current runs (each records its own single-thread run time),
# by experiment:

# %%
wall = pd.DataFrame(
    [
        {
            "experiment": r["spec"]["experiment"],
            "hours": r.get("run_wall_s", r["train_wall_s"]) / 3600,
        }
        for r in results
    ],
    columns=["experiment", "hours"],
)
by_experiment = (
    wall.groupby("experiment")["hours"]
    .agg(["count", "sum"])
    .rename(columns={"count": "runs", "sum": "single-thread hours"})
)
display(by_experiment)
display(
    Markdown(
        f"The current runs are {len(wall)} runs, **{wall['hours'].sum():.1f} hours** of "
        f"single-thread time, about **{wall['hours'].sum() / 2:.1f} hours** with two runs in "
        f"parallel."
    )
)

# %% [markdown]
# ## What we found
#
# The report in a few sentences, computed from the current runs; Section 3 gives the
# conclusion on each claim with its evidence, chapter 06 discusses Table 5, and the ambiguity
# log names every reading we chose and the setting that switches it, so a reader who disagrees
# can rerun any table with the other reading.

# %%
paper_cells = {row.setting: row for row in TABLE5_ROWS if row.is_paper_cell}
t5_words = "; ".join(
    f"on {row.name.split(':')[0]} "
    + (
        ", ".join(f"{NAME[m]} {cell_text(t5_cells[(row, m)])}" for m in row.models)
        if any(t5_cells[(row, m)].runs for m in row.models)
        else "not trained yet for any model"
    )
    for grid, row in paper_cells.items()
)
listening = [
    f"{NAME[m]} {points(gap(t5_cells[(paper_cells[GRID10], m)], 'shuffle'))}"
    for m in MODELS
    if talks(m) and t5_cells[(paper_cells[GRID10], m)].runs
]
forced_words = [
    f"{NAME[m]} {points(gap(t5_cells[(forced_row, m)], 'shuffle'))}"
    for m in forced_row.models
    if talks(m) and t5_cells[(forced_row, m)].runs
]
display(
    Markdown(
        f"Of the {len(rows) - totals['not comparable']} comparable paper numbers of Tables 1-6 "
        f"(each counted once per update scheme), {totals['reproduced']} "
        f"{'is' if totals['reproduced'] == 1 else 'are'} reproduced, "
        f"{totals['partly']} partly and {totals['not reproduced']} not; "
        f"{totals['not comparable']} more rows, the {len(cells)} cell-by-cell rows of Tables 1-2 "
        f"among them, are not comparable and have no verdict. By claim: "
        + "; ".join(f"{c} {v}" for c, v in verdicts.items())
        + ". "
        f"Trained for Table 5's {pb.table5_env_steps:,} steps with the corrected learner, greedy "
        f"success on the paper's cells is {t5_words}, where the paper reports "
        + "; ".join(
            f"{table5_row_name(s, *PAPER_CELL).split(':')[0]} "
            + ", ".join(f"{NAME[m]} {t5_paper[(s, m)]:.1%}" for m in MODELS)
            for s in TABLE5_SETTINGS
        )
        + (
            "; a scripted team that never communicates succeeds in "
            + " and ".join(
                f"{refs[s]['scripted_nocomm']['success_rate']:.1%} "
                f"({table5_row_name(s, *PAPER_CELL).split(':')[0]})"
                for s in TABLE5_SETTINGS
                if s in refs
            )
            if refs
            else ""
        )
        + ". "
        + (
            "Hearing another episode's messages changes greedy-action success on 10 x 10 by "
            + ", ".join(listening)
            + ". "
            if listening
            else ""
        )
        + (
            "On the forced-communication row, where only the messages tell an agent its goal, it "
            "changes it by " + ", ".join(forced_words) + ". "
            if forced_words
            else "The forced-communication row, the positive control, is not trained yet. "
        )
        + (
            f"Intention Communication's imagined state finds the agent's cell {horizon} steps ahead "
            f"in {imagined:.1%} of held-out steps, its present state in {present:.1%}, and "
            if has_agent
            else "In Intention Communication, "
        )
        + f"each forward pass costs {ratio_macs:.1f} times LDC's multiply-adds."
    )
)
