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
# and turned into rows by `plancomm.report.table_rows`, the function that writes
# `summary.json`; the compute and the scripted references come from that `summary.json`. At the
# `smoke` budget the chapter also runs the command on a tiny slice, so the code path is
# exercised every time the book is tested.

# %%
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

from plancomm import paper, plots, regression
from plancomm.ambiguities import AMBIGUITIES
from plancomm.analysis.probes import counterfactual_moves, plan_position_probes, record_ic_episodes
from plancomm.budgets import BUDGETS, get_budget
from plancomm.experiments import TABLE5_SETTINGS, registry, spec
from plancomm.flops import macs_per_model
from plancomm.names import EVAL_MODE_FLAGS, MODELS
from plancomm.report import (
    PROTOCOL_DROP,
    RELATIVE_TOLERANCE,
    TOLERANCE,
    extra_rows,
    table_rows,
    tally,
    tolerance,
)
from plancomm.reproduce import finished_runs, reproduce
from plancomm.results import evaluations_frame, load_results, paper_results_dir
from plancomm.runio import load_run
from plancomm.stats import bootstrap_ci

torch.set_num_threads(1)
plots.set_style()
pd.set_option("display.precision", 3)
pd.set_option("display.max_colwidth", 120)

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")

# %% [markdown]
# ## 0. The command, live
#
# At the `smoke` budget we run `reproduce` on one table with one seed into a temporary
# folder and read back the summary it writes. Then we delete one of its runs and summarise the
# folder again with `train=False` (the command line's `--no-train`): nothing is trained, moved
# or deleted, the missing run is named in one line and the summary holds the rest. That is how
# the committed results are summarised, because most of them were made before the learner's
# correction (below) and a plain `reproduce` would redo them. (At the other budgets the chapter
# only reads the committed results; the README's quick start runs the whole `quick`
# reproduction.)

# %%
if budget.name == "smoke":
    slice_dir = Path(tempfile.mkdtemp(prefix="plancomm-ch07-"))
    live = reproduce("smoke", only=["table4"], seeds=1, out=slice_dir, progress=False)
    on_disk = json.loads((slice_dir / "summary.json").read_text())
    print(f"{len(live['rows'])} rows; keys of summary.json: {sorted(on_disk)}")
    display(pd.DataFrame(live["rows"])[["table", "scheme", "evaluation", "metric", "condition",
                                        "paper", "mean", "verdict"]])  # fmt: skip
    gone = registry(BUDGETS["smoke"], ["table4"], seeds=1)[-1].run_id
    shutil.rmtree(slice_dir / gone)
    again = reproduce("smoke", only=["table4"], seeds=1, out=slice_dir, train=False)
    print(f"without training: {again['compute']['runs']} run summarised, "
          f"{len(again['skipped'])} left out, {len(again['rows'])} rows")  # fmt: skip
else:
    print("not at the smoke budget: the live slice is skipped")

# %% [markdown]
# ## 1. Scope: the paper's claims
#
# We test five claims, in the paper's words:

# %%
claims = pd.DataFrame([
    ("C1", "LDC learns a protocol that is used", "Tables 1-2: actions depend on the message "
     "received; Tables 3-4: ablating the message to 0 lowers success", "03"),
    ("C2", "communication helps under partial observability", "Table 4 (6 x 6, vision 3) "
     "against Table 3", "03"),
    ("C3", "more message capacity prevents LDC from converging", "Table 6: only the smallest "
     "message spaces converge to > 1% success", "04"),
    ("C4", "without communication the large grids are unsolvable; LDC collapses with size; "
     "Intention Communication scales", "Table 5: 0.0% / 30.8% / 99.9% (10 x 10), "
     "0.0% / 12.2% / 96.5% (15 x 15)", "06"),
    ("C5", "the ITGM is a world model whose plan the MGN summarises", "Section 5 (no table)",
     "05"),
], columns=["claim", "statement", "evidence in the paper", "chapter"])  # fmt: skip
display(claims.set_index("claim"))

# %% [markdown]
# ## 2. Methodology
#
# **Our budget against the paper's.** The paper gives its hyperparameters (Table 7) but not
# how long it trained, how many seeds it ran, or how it evaluated. Our `paper` budget:

# %%
root = paper_results_dir()
summary_path = root / "summary.json"
have_summary = summary_path.is_file()
summary = json.loads(summary_path.read_text()) if have_summary else {}
pb = BUDGETS["paper"]
display(pd.DataFrame({
    "ours (paper budget)": {
        "seeds per cell": pb.seeds,
        "env steps per run, 6 x 6": f"{pb.train_env_steps(6):,}",
        "env steps per run, 10 x 10 and 15 x 15": f"{pb.train_env_steps(10):,}",
        "env steps per run, Table 6 sweep": f"{pb.capacity_env_steps:,}",
        "evaluation episodes per condition": pb.agent_eval_episodes,
        "evaluation actions": "sampled for Tables 1-2; greedy for Tables 3-6, with sampled "
                              "beside them (Section 3 lists each table's)",
        "update schemes": "episode (the paper's) and rolling (modern A2C); the committed "
                          "runs predate the rolling scheme's time-limit correction (chapter 02)",
    },
    "the paper": {
        "seeds per cell": "not stated",
        "env steps per run, 6 x 6": "not stated",
        "env steps per run, 10 x 10 and 15 x 15": "not stated",
        "env steps per run, Table 6 sweep": "not stated",
        "evaluation episodes per condition": "not stated",
        "evaluation actions": "not stated",
        "update schemes": "end of each episode",
    },
}))  # fmt: skip
print("Table 7 hyperparameters, used as printed:", paper.HYPERPARAMETERS)

# %% [markdown]
# **Evaluation modes.** Every run is evaluated on fresh layouts in two modes
# (`names.EVAL_MODES`): `sampled` draws actions and messages from the policy, as training
# does; `greedy` takes the most likely action and the most likely message at every step. The
# paper does not say which it used, and the tables do not all come from the same one. Tables
# 1 and 2 are frequencies of actions given the message received, so they must count the
# sampled evaluation: under `greedy` a message is a fixed function of its sender's input and
# the receiver's action a fixed function of its own, and the table would describe two
# deterministic maps rather than a protocol. Tables 3, 4 and 5 are read in the greedy mode
# (`report.table_rows(mode="greedy")`), with the sampled success beside them in the chapters;
# Table 6's criterion, "converged to > 1% success", is greedy success, because untrained
# policies that sample actions already succeed far above 1% on the $6 \times 6$ grid
# (chapter 04). Each row below carries its mode in the column `evaluation`.

# %%
print("modes (argmax actions, argmax messages):", EVAL_MODE_FLAGS)

# %% [markdown]
# **Statistics.** Within a seed the evaluation episodes are averaged first; across seeds we
# report the mean and the interquartile mean, each with a bootstrap 95% CI over seeds
# (`plancomm.stats`, a small NumPy bootstrap).
#
# **Verdicts** compare the paper's number $p$ with our CI using tolerances fixed in code
# before the runs (`plancomm.report`). A fixed absolute tolerance does not work for every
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
tolerances = pd.DataFrame({
    "floor": TOLERANCE, "relative": RELATIVE_TOLERANCE,
    "paper's values": {m: f"{min(v):.4g} to {max(v):.4g}" for m, v in paper_values.items()},
    "tol at the smallest": {m: tolerance(m, min(v)) for m, v in paper_values.items()},
    "tol at the largest": {m: tolerance(m, max(v)) for m, v in paper_values.items()},
})  # fmt: skip
display(tolerances)
counted = [int(np.sum(r["evaluations"]["sampled/none"]["protocol_counts"][0]))
           for r in load_results(root, "table3")]  # fmt: skip
bias = (2 - 1) * (5 - 1) / (2 * np.median(counted) * np.log(2))
print(f"a protocol table of the committed Table 3 runs counts {min(counted):,} to "
      f"{max(counted):,} steps: a plug-in bias of {bias:.5f} bits, and the floor is "
      f"{TOLERANCE['mutual_information_bits'] / bias:.1f} times that")  # fmt: skip
print(f"A seed 'formed a protocol' when the shuffle ablation costs it >= {PROTOCOL_DROP:.0%} "
      f"sampled success.")  # fmt: skip

# %% [markdown]
# **Comparability.** A verdict needs the paper's number and ours to measure the same thing.
# Three kinds of row do not, and they keep their numbers but get no verdict (`comparable`
# False, the reason in `caveat`) and are left out of every tally: the cell-by-cell rows of Tables
# 1 and 2, because message labels are arbitrary (a protocol and its relabelling are equally
# good, so a seed matches the paper's cells only by chance; the labelling-free row is the
# mutual information); a row for which no seed has a value (steps to success where no
# episode succeeded); and a Table 6 cell whose untrained policies already pass the "> 1%"
# criterion in most seeds, where the criterion cannot tell training from none.
#
# **The learner the committed runs were trained with.** The committed runs of Tables 1-6 were
# trained before the learner's time-limit correction (chapter 02): a time-out scored as a
# terminal state and the learning rate decayed over the run. The `episode` scheme keeps that
# reading on purpose; the `rolling` scheme now bootstraps a time-out and keeps the learning
# rate constant, so its committed runs are no longer the runs `reproduce` would make. We ask
# the run store which committed runs are current, without training or moving anything
# (`reproduce.finished_runs`, what `--no-train` uses):

# %%
experiments = ["baseline", "table3", "table4", "table5", "table6", "long", "tuning", "timelimits"]
wanted = registry(pb, experiments)
current, left_out = finished_runs(wanted, pb, root)
state = pd.DataFrame(
    [{"run": r["run_id"], "state": "current"} for r in current]
    + [{"run": s["run_id"], "state": s["reason"].split(" (")[0]} for s in left_out]
)  # fmt: skip
state["experiment"] = state["run"].str.split("/").str[0]
state["scheme"] = np.where(state["run"].str.contains("_rolling"), "rolling", "episode")
display(state.pivot_table(index=["experiment", "scheme"], columns="state", values="run",
                          aggfunc="count", fill_value=0))  # fmt: skip
older = state[state["state"] == "made with other settings"]
now = state[state["state"] == "current"]
display(Markdown(
    f"{len(older)} of the {len(state)} runs were made with other settings than today's, all of "
    f"them {' and '.join(sorted(older['scheme'].unique()))}-scheme runs; of the {len(now)} "
    f"current ones, {int((now['scheme'] == 'episode').sum())} are the episode scheme's, which "
    f"keeps the paper's reading, and {int((now['experiment'] == 'timelimits').sum())} the "
    f"time-limit study's, which has the correction as one of its cells. So every verdict on a "
    f"rolling row of Tables 1-6 rests on the learner before its correction, and the "
    f"conclusions below say so where they rest on such rows."
))  # fmt: skip

# %% [markdown]
# ## 3. Results
#
# Every number of Tables 1-6, paper beside ours, under both update schemes (each paper number
# appears once per scheme), from the committed runs. First, which evaluation each table's
# numbers come from:

# %%
results = load_results(root)
rows = pd.DataFrame(table_rows(results))
extras = pd.DataFrame(extra_rows(results))
print(f"{len(results)} committed runs; {len(rows)} rows for the paper's numbers, "
      f"{int(rows['comparable'].sum())} of them comparable; {len(extras)} rows beyond them")  # fmt: skip
display(rows.groupby("table")["evaluation"].unique().map(", ".join).to_frame("evaluation"))

# %% [markdown]
# The verdicts of the comparable rows, by table and scheme, with the rows that are not
# comparable counted beside them:

# %%
comparable = rows[rows["comparable"]]
counts = comparable.groupby(["table", "scheme"])["verdict"].value_counts().unstack(fill_value=0)
counts["not comparable"] = (rows[~rows["comparable"]].groupby(["table", "scheme"]).size()
                            .reindex(counts.index, fill_value=0))  # fmt: skip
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
        return
    print(f"Table {table} ({', '.join(sub['evaluation'].unique())} evaluation)")
    cols = ["scheme", "evaluation", "setting", "model", "metric", "condition", "paper", "mean",
            "ci_low", "ci_high", "iqm", "n_seeds", "verdict"]  # fmt: skip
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
print(f"cell-by-cell rows of Tables 1-2: {len(cells)}, comparable: {int(cells['comparable'].sum())}")

# %% [markdown]
# Table 6 asks, for 17 message spaces, whether LDC "converged to > 1% success"; we read it as
# greedy success after training above 1%, per seed, and give the fraction of seeds (the
# paper's Yes = 1, No = 0):

# %%
t6 = rows[rows["table"] == "6"].assign(
    ours_converged=lambda d: d["mean"] >= 0.5, paper_converged=lambda d: d["paper"] >= 0.5
)
t6c = t6[t6["comparable"]]
agree = (t6c["ours_converged"] == t6c["paper_converged"]).mean()
print(f"Table 6 (greedy evaluation): {len(t6)} message spaces, {len(t6c)} comparable; ours and "
      f"the paper agree on converged / not converged (majority of seeds) for {agree:.0%} of "
      f"the comparable ones")  # fmt: skip
display(t6[["scheme", "evaluation", "condition", "paper", "mean", "per_seed", "verdict",
            "comparable"]])  # fmt: skip

# %% [markdown]
# ### The headline, Table 5, with error bars

# %%
t5 = rows[rows["table"] == "5"].assign(model=lambda d: d["model"].map(paper.MODEL_NAMES))
order = [paper.MODEL_NAMES[m] for m in MODELS]
settings = list(pd.unique(t5["setting"]))
fig, axes = plt.subplots(1, len(settings), figsize=(11, 3.8), sharey=True,
                         layout="constrained", squeeze=False)  # fmt: skip
palette = dict(zip(("episode", "rolling"), sns.color_palette("deep", 2), strict=True))
for ax, setting in zip(axes.flat, settings, strict=True):
    sub = t5[t5["setting"] == setting]
    ref = sub.drop_duplicates("model").set_index("model")["paper"].reindex(order)
    ax.bar(range(3), ref.to_numpy(), color="0.85", edgecolor="0.45", label="paper")
    for k, scheme in enumerate(("episode", "rolling")):
        s = sub[sub["scheme"] == scheme].set_index("model").reindex(order)
        x = np.arange(3) + (k - 0.5) * 0.3
        err = np.vstack([s["mean"] - s["ci_low"], s["ci_high"] - s["mean"]])
        ax.errorbar(x, s["mean"], yerr=err, fmt="D", capsize=4, color=palette[scheme],
                    label=f"ours, {scheme}")  # fmt: skip
    if summary.get("references", {}).get(setting):
        level = summary["references"][setting]["scripted_nocomm"]["success_rate"]
        ax.axhline(level, ls="--", color="0.35", lw=1, label="scripted no-comm")
    ax.set_xticks(range(3), order)
    ax.set_title(setting, fontsize="medium")
    ax.set_xlabel("model")
    ax.set_ylabel(f"{sub['evaluation'].iloc[0]} success rate")
    ax.yaxis.set_major_formatter(PercentFormatter(1.0))
axes.flat[-1].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
plots.wrap_xticklabels(fig)
plt.show()

# %% [markdown]
# **Figure 1.** Table 5: the paper's success rates (grey bars) and ours under greedy
# evaluation, mean over seeds with the bootstrap 95% CI, for each update scheme; the dashed
# line is the scripted policy that never communicates.
#
# ### Every comparable verdict that is not "reproduced"
#
# Each with the reason, computed from the rows (the explanations are the chapters').

# %%
REASONS = {
    "1": "the action depends on the message far less than the paper's table implies",
    "2": "the action depends on the message far less than the paper's table implies",
    "3": "our agents succeed more often than the paper's, but take about one step more",
    "4": "our agents succeed far more often than the paper's, under both schemes",
    "5": "at 3M steps every model stays at the random level under both schemes, as trained "
         "before the time-limit correction (Chapter 2 measures it); a scripted team without "
         "messages solves the task (Chapter 6)",
    "6": "most seeds of nearly every message space pass the > 1% criterion after training",
}  # fmt: skip
bad = comparable[comparable["verdict"] != "reproduced"]
out = bad[["table", "scheme", "evaluation", "setting", "model", "metric", "condition", "paper",
           "mean", "ci_low", "ci_high", "verdict"]].copy()  # fmt: skip
direction = np.where(bad["mean"] > bad["paper"], "ours higher", "ours lower")
out["reason"] = [f"{d}; {REASONS.get(t, '')}" for d, t in zip(direction, bad["table"],
                                                                 strict=True)]  # fmt: skip
display(out.reset_index(drop=True))

# %% [markdown]
# ### Beyond the paper's numbers

# %%
display(extras[["table", "scheme", "evaluation", "setting", "model", "metric", "condition",
                "mean", "ci_low", "ci_high", "per_seed"]])  # fmt: skip
refs = summary.get("references", {})
if refs:
    display(pd.DataFrame({(s, k): v for s, d in refs.items() for k, v in d.items()}).T)

# %% [markdown]
# ### Claim by claim
#
# A claim is more than its table cells: "the messages are used" is a statement about the
# difference that removing them makes, and "communication is necessary" about what silent
# agents can do. For each claim we gather the evidence that bears on it from the committed
# runs (and, for C1 and C5, from the forced-communication control of chapter 08 and the
# Intention Communication agent of chapter 05), and conclude: reproduced, not reproduced, or
# reproduced only under a named condition. Paired differences are per seed, with a bootstrap
# 95% CI over seeds.

# %%
def pick(frame: pd.DataFrame, **match) -> pd.DataFrame:
    """The rows of ``frame`` whose columns equal the given values."""
    for key, value in match.items():
        frame = frame[frame[key] == value]
    return frame


def ci_text(values, fmt: str = "{:.1%}") -> str:
    """Mean and bootstrap 95% CI of ``values``, formatted."""
    ci = bootstrap_ci(list(values))
    return f"{fmt.format(ci.estimate)} [{fmt.format(ci.low)}, {fmt.format(ci.high)}]"


def per_seed(table: str, scheme: str, condition: str, frame: pd.DataFrame = rows) -> list:
    """The per-seed success of one row (Tables 3-5)."""
    return pick(frame, table=table, scheme=scheme, metric="success_rate",
                condition=condition)["per_seed"].iloc[0]  # fmt: skip


schemes = sorted(rows["scheme"].unique())
# C1 and C2: the mutual information, and what setting the message to 0 changes
mi = pick(rows, metric="mutual_information_bits")
mi_text = "; ".join(f"Table {r.table}, {r.scheme}: {r.mean:.4f} bits [{r.ci_low:.4f}, "
                    f"{r.ci_high:.4f}] against {r.paper:.4f}" for r in mi.itertuples())  # fmt: skip
gap = {(t, s): np.subtract(per_seed(t, s, "messages"), per_seed(t, s, "ablated (0)"))
       for t in ("3", "4") for s in schemes}  # fmt: skip
gap_text = {t: ", ".join(f"{s} {ci_text(gap[(t, s)], '{:+.1%}')}" for s in schemes)
            for t in ("3", "4")}  # fmt: skip
ldc_runs = [r for r in results if r["spec"]["experiment"] in ("table3", "table4")]
sampled_gap = ", ".join(
    f"Table {t[-1]} {s} " + ci_text([r["evaluations"]["sampled/none"]["success_rate"]
                                     - r["evaluations"]["sampled/zero"]["success_rate"]
                                     for r in ldc_runs if r["spec"]["experiment"] == t
                                     and r["spec"]["scheme"] == s], "{:+.1%}")
    for t in ("table3", "table4") for s in schemes
)  # fmt: skip
formed = pick(extras, metric="formed_protocol", condition="messages")
formed_k, formed_n = int(sum(map(sum, formed["per_seed"]))), int(formed["n_seeds"].sum())
control = load_results(root, "control_long")
control = [r for r in control if r["spec"]["model"] == "ldc"]
arms = {"ldc": [r for r in control if not r["spec"]["settings"]],
        "dial": [r for r in control if dict(map(tuple, r["spec"]["settings"]))
                 == {"channel": "dial", "channel_noise": 0.0}]}  # fmt: skip


def arm_success(name: str, condition: str) -> str:
    """Success of a control arm's seeds under one condition, with its CI."""
    return ci_text([r["evaluations"][condition]["success_rate"] for r in arms[name]])


baseline = load_results(root, "baseline")
silent = {s: [r["evaluations"]["greedy/none"]["success_rate"] for r in baseline
              if r["spec"]["setting"] == "6x6 PO vision 3" and r["spec"]["scheme"] == s]
          for s in schemes}  # fmt: skip
t4_paper = pick(rows, table="4", metric="success_rate").drop_duplicates("condition")
paper_gap = float(t4_paper["paper"].iloc[0] - t4_paper["paper"].iloc[1])
t3_paper = pick(rows, table="3", metric="success_rate", condition="messages")["paper"].iloc[0]

display(Markdown(
    f"**C1, LDC learns a protocol that is used: not reproduced.** A receiver's action depends "
    f"on the message it hears far less than the paper's tables imply: {mi_text} (sampled "
    f"evaluation). Setting the message to 0 changes greedy success by {gap_text['3']} on the "
    f"fully observable grid (Table 3) and {gap_text['4']} with vision 3 (Table 4): the "
    f"paper's direction, at the size of its {paper_gap:.1%} gap, appears in the episode "
    f"scheme's Table 4 runs alone. Under sampled evaluation "
    f"the same ablation changes success by {sampled_gap}, and hearing another episode's "
    f"messages costs at least {PROTOCOL_DROP:.0%} of sampled success in {formed_k} of "
    f"{formed_n} seeds: no seed uses what this episode's messages say. Where talking is "
    f"necessary (the forced-communication grid of chapter 08, 12M steps), LDC's discrete "
    f"messages leave it at {arm_success('ldc', 'greedy/none')} greedy success over "
    f"{len(arms['ldc'])} seeds, while the same model with DIAL's differentiable channel "
    f"reaches {arm_success('dial', 'greedy/none')} over {len(arms['dial'])} "
    f"({arm_success('dial', 'sampled/shuffle')} sampled, with another episode's messages). "
    f"The Table 1-4 runs predate the learner's correction.\n\n"
    f"**C2, communication helps under partial observability: not reproduced.** On the 6 x 6 "
    f"grid with vision 3, LDC's greedy success is "
    + ", ".join(f"{ci_text(per_seed('4', s, 'messages'))} ({s} scheme)" for s in schemes)
    + " beside "
    + ", ".join(f"{ci_text(silent[s])} ({s})" for s in schemes)
    + f" for the no-communication baseline on the same grid, and ablating its messages changes "
    f"it by {gap_text['4']}. The paper's own evidence is a gap of {paper_gap:.1%} between its "
    f"two Table 4 numbers (with messages and with them set to 0), "
    f"{paper_gap / TOLERANCE['success_rate']:.0%} of the floor of a success-rate verdict, "
    f"beside the {t3_paper:.1%} its agents reach on the fully observable grid of Table 3. "
    f"These runs predate the learner's correction."
))  # fmt: skip

# %%
# C3: Table 6, and what the number of tokens does to greedy success
capacity = evaluations_frame(load_results(root, "table6"))
trained = pick(capacity, mode="greedy", ablate="none")
by_tokens = trained.groupby("message_count")["success_rate"].mean()
untrained = pick(capacity, mode="greedy", ablate="init")["success_rate"].mean()
ours_yes, paper_yes = int(t6c["ours_converged"].sum()), int(t6c["paper_converged"].sum())
# C4: Table 5, the corrected learner at the same length, the long runs, the scripted team
t5_max = rows.loc[rows["table"] == "5", "mean"].max()
silent5 = pick(rows, table="5", model="nocomm")
fixed = [r for r in load_results(root, "timelimits")
         if dict(map(tuple, r["spec"]["settings"])) == {"bootstrap_truncation": True,
                                                          "lr_schedule": "constant"}]  # fmt: skip
long_success = pick(extras, table="long", metric="success_rate",
                    condition="goal order shuffled").set_index("model")["mean"]  # fmt: skip
scripted = {s: refs[s]["scripted_nocomm"]["success_rate"] for s in TABLE5_SETTINGS if s in refs}

display(Markdown(
    f"**C3, more message capacity prevents LDC from converging: not reproduced.** Most seeds "
    f"pass the > 1% greedy criterion in {ours_yes} of the {len(t6c)} comparable message spaces "
    f"of Table 6, where the paper has {paper_yes}; before training the same networks succeed "
    f"in {untrained:.1%} of episodes on average (greedy), so passing is learning. More tokens "
    f"per step do lower greedy success after training, from {by_tokens.iloc[0]:.1%} with "
    f"{by_tokens.index[0]} token to {by_tokens.iloc[-1]:.1%} with {by_tokens.index[-1]} "
    f"(means over symbol ranges and seeds): capacity slows LDC, it does not stop it at the "
    f"paper's criterion. The sweep ran under the rolling scheme before the learner's "
    f"correction.\n\n"
    f"**C4, the large grids need communication, LDC collapses with size, Intention "
    f"Communication scales: not reproduced; its first part holds only for the learner before "
    f"its correction, at Table 5's 3M steps.** There every model stays at or below "
    f"{t5_max:.1%} greedy success on both grids under both schemes, so the paper's 0.0% "
    f"without communication is reproduced in {int((silent5['verdict'] == 'reproduced').sum())} "
    f"of {len(silent5)} rows, and its 30.8% and 12.2% for LDC and 99.9% and 96.5% for "
    f"Intention Communication are not. The task does not need messages: a scripted team that "
    f"never communicates succeeds in "
    + " and ".join(f"{v:.1%} ({s})" for s, v in scripted.items())
    + f"; with the corrected learner the no-communication agent reaches "
    f"{ci_text([r['evaluations']['sampled/none']['success_rate'] for r in fixed])} sampled and "
    f"{ci_text([r['evaluations']['greedy/none']['success_rate'] for r in fixed])} greedy "
    f"success on 10 x 10 at the same 3M steps ({len(fixed)} seeds); and with four times the "
    f"steps (one seed each, greedy, before the correction) no communication, LDC and "
    f"Intention Communication reach {long_success['nocomm']:.1%}, {long_success['ldc']:.1%} "
    f"and {long_success['ic']:.1%} on 10 x 10."
))  # fmt: skip

# %% [markdown]
# For C5 we open the committed Intention Communication agent of chapter 05 (the long run's
# seed 0, else Table 5's), record this budget's evaluation episodes, and ask the two questions
# of chapter 05 Section 5 with the same package functions: does a linear readout find the
# agent's future cell better in the imagined state $z_{t+H}$ than in the present $z_t$, and
# does imagining a fixed action move the decoded position as the action moves it on the grid
# (slope 1 for a world model, 0 for a transition that ignores its action)?

# %%
ic_runs = [spec("long", "ic", TABLE5_SETTINGS[0], "rolling", 0, pb.long_env_steps),
           spec("table5", "ic", TABLE5_SETTINGS[0], "rolling", 0, pb.train_env_steps(10))]  # fmt: skip
ic_run = next((s for s in ic_runs if (root / s.run_id / "checkpoint.pt").is_file()), None)
ic_agent, ic_cfg = load_run(root / ic_run.run_id)
ic_agent.eval()
trace = record_ic_episodes(ic_agent, ic_cfg, budget.agent_eval_episodes, seed=2024)
held_out = regression.episode_split(trace.episode, test_fraction=0.3, seed=0)
readout = plan_position_probes(trace, held_out).groupby(["k", "source"])["accuracy"].mean()
horizon = ic_cfg.horizon
moves = counterfactual_moves(ic_agent, trace, held_out)
slopes = [float(np.polyfit(np.r_[m["real d_row"], m["real d_col"]],
                           np.r_[m["decoded d_row"], m["decoded d_col"]], 1)[0])
          for _, m in moves.groupby("agent")]  # fmt: skip
ic_long = pick(extras, table="long", model="ic", metric="success_rate").set_index("condition")["mean"]
ic_formed = pick(extras, table="5", model="ic", metric="formed_protocol")
print(f"{ic_run.run_id}: {trace.episodes} episodes, {trace.rows:,} steps")

display(Markdown(
    f"**C5, the ITGM is a world model whose plan the MGN summarises: not reproduced.** On "
    f"the committed agent ({ic_run.run_id}, trained before the learner's correction), a "
    f"linear readout of each agent's cell {horizon} steps ahead is right "
    f"{readout.loc[(horizon, 'imagined z_(t+k)')]:.1%} of the time from the imagined state "
    f"and {readout.loc[(horizon, 'current z_t')]:.1%} from the present one, on held-out "
    f"episodes, and the decoded position follows the move of an imagined fixed action with a "
    f"slope of " + " and ".join(f"{s:+.2f}" for s in slopes)
    + f" (the two agents; a world model: 1; chapter 05 has the full analysis). The messages "
    f"that summarise the plan are not used: the long-run agent succeeds in "
    f"{ic_long['goal order shuffled']:.1%} of episodes with its messages and "
    f"{ic_long['goal order shuffled, messages shuffled']:.1%} with another episode's "
    f"(greedy), and {int(sum(map(sum, ic_formed['per_seed'])))} of "
    f"{int(ic_formed['n_seeds'].sum())} Table 5 seeds formed a protocol."
))  # fmt: skip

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
# from the text; Table 7 gives every architectural size; the paper's Tables 3 and 4 are
# reached (and passed) by both update schemes at our budget.
#
# **Difficult.** Four things the paper does not say decide its results: how long each agent
# trained, how many seeds, whether evaluation samples or takes the greedy action, and how an
# update is batched. The literal update rule (one episode, then one gradient step) is too slow
# to run at our budgets (Chapter 2 measures its cost per step; its success was not measured);
# a rolling A2C with the same losses learns far more per step (Chapters 2, 3 and 6). Two more
# readings inside the learner, how a time-out enters the returns and over what horizon the
# learning rate decays, decide whether the no-communication agent learns the $10 \times 10$
# grid at all (Chapter 2 measures both); the committed results predate that correction and
# were trained with the paper's reading under both schemes.
#
# The models also differ in what a step costs, so a comparison at a fixed step budget is not
# one at fixed compute. We count the multiply-adds of one acting forward pass per agent and
# step (`plancomm.flops`: every matrix product the pass executes, Intention Communication's
# imagined steps and attention included) for each model as Table 5 builds it on the
# $10 \times 10$ grid, and read beside them the training time per environment step of the
# committed Table 5 runs:

# %%
grid = TABLE5_SETTINGS[0]
macs = macs_per_model({m: spec("table5", m, grid, "rolling", 0, 1).config(pb) for m in MODELS})
t5_runs = load_results(root, "table5")
step_time = pd.DataFrame([{"model": r["spec"]["model"],
                           "us": 1e6 * r["train_wall_s"] / r["env_steps"]} for r in t5_runs])  # fmt: skip
cost = pd.DataFrame({
    "multiply-adds per agent-step": pd.Series(macs),
    "training time per env step (us, Table 5 runs)": step_time.groupby("model")["us"].mean(),
}).reindex(list(MODELS)).rename(index=paper.MODEL_NAMES)  # fmt: skip
display(cost)
ratio_macs = macs["ic"] / macs["ldc"]
ratio_time = cost.iloc[2, 1] / cost.iloc[1, 1]
display(Markdown(
    f"Intention Communication's forward pass costs {macs['ic']:,.0f} multiply-adds per agent "
    f"and step, {ratio_macs:.1f} times LDC's {macs['ldc']:,.0f}: its {horizon} imagined steps "
    f"and the MGN's attention over them come on top of a network of LDC's size. A training "
    f"step of the committed runs "
    f"took {ratio_time:.1f} times as long, on {len(t5_runs)} runs: the environment and the "
    f"bookkeeping cost the same for every model and dilute the gap."
))  # fmt: skip

# %% [markdown]
# ## 6. Compute

# %%
if have_summary:
    c = summary["compute"]
    display(pd.Series(c, name="compute").to_frame())
    display(
        Markdown(
            f"The committed reproduction is {c.get('runs')} runs, "
            f"**{c.get('wall_s', 0) / 3600:.1f} hours** of single-thread time, about "
            f"**{c.get('wall_s', 0) / 2 / 3600:.1f} hours** on the {c.get('cpu')} machine with two "
            f"runs in parallel."
        )
    )

# %% [markdown]
# ## What we found
#
# The report in five sentences, computed from the committed runs; Section 3 gives the
# conclusion on each claim with its evidence, chapter 06 discusses Table 5, and the ambiguity
# log names every reading we chose and the setting that switches it, so a reader who disagrees
# can rerun any table with the other reading.

# %%
t34 = {t: pick(rows, table=t, metric="success_rate", condition="messages") for t in ("3", "4")}
display(Markdown(
    f"Of the {len(rows) - totals['not comparable']} comparable paper numbers of Tables 1-6 "
    f"(each counted once per update scheme), {totals['reproduced']} are reproduced, "
    f"{totals['partly']} partly and {totals['not reproduced']} not; "
    f"{totals['not comparable']} more rows, the {len(cells)} cell-by-cell rows of Tables 1-2 "
    f"among them, are not comparable and have no verdict. On the "
    f"6 x 6 grids LDC succeeds more often than the paper's agents (greedy "
    f"{t34['3']['mean'].min():.1%} to {t34['3']['mean'].max():.1%} fully observable and "
    f"{t34['4']['mean'].min():.1%} to {t34['4']['mean'].max():.1%} with vision 3, against "
    f"{t34['3']['paper'].iloc[0]:.1%} and {t34['4']['paper'].iloc[0]:.1%}), yet its actions "
    f"and the messages it hears share at most {mi['mean'].max():.4f} bits, against the "
    f"{mi['paper'].min():.4f} to {mi['paper'].max():.4f} bits the paper's tables imply, and "
    f"{formed_k} of its {formed_n} seeds lose {PROTOCOL_DROP:.0%} of sampled success or more "
    f"when they hear another episode's messages. Most seeds pass Table 6's "
    f"convergence criterion in {ours_yes} of {len(t6c)} message spaces, where the paper has "
    f"{paper_yes}. At Table 5's 3M steps, as trained before the learner's correction, no "
    f"model exceeds {t5_max:.1%} greedy success on the large grids, while the corrected "
    f"learner without communication reaches "
    f"{np.mean([r['evaluations']['sampled/none']['success_rate'] for r in fixed]):.1%} "
    f"(sampled) on 10 x 10 at the same length and four times the steps bring all three models "
    f"to {long_success.min():.1%}-{long_success.max():.1%} greedy success. Intention "
    f"Communication's long-run agent succeeds as often with another episode's messages as "
    f"with its own ({ic_long['goal order shuffled, messages shuffled']:.1%} and "
    f"{ic_long['goal order shuffled']:.1%}), a linear readout finds its cell {horizon} steps "
    f"ahead less often in its imagined state than in its present one "
    f"({readout.loc[(horizon, 'imagined z_(t+k)')]:.1%} and "
    f"{readout.loc[(horizon, 'current z_t')]:.1%}), and each of its forward passes costs "
    f"{ratio_macs:.1f} times LDC's multiply-adds."
))  # fmt: skip
