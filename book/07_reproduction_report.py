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
# uncertainty and a verdict, each point where the paper is unclear and what we did about it,
# what was easy and what was hard, and what it cost. Everything here is read from
# `data/results/paper/summary.json`, written by one command:
#
# ```
# python -m plancomm reproduce --budget paper --jobs 2 --out data/results/paper
# ```
#
# (resumable: killed at any moment and started again with the same arguments, it skips the
# finished runs and ends with the same summary). At the `smoke` budget the chapter also runs
# that command on a tiny slice, so the code path is exercised every time the book is tested.

# %%
import json
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
import torch
from IPython.display import Markdown, display
from matplotlib.ticker import PercentFormatter

from plancomm import paper, plots
from plancomm.ambiguities import AMBIGUITIES
from plancomm.budgets import BUDGETS, get_budget
from plancomm.report import PROTOCOL_DROP, TOLERANCE
from plancomm.reproduce import reproduce
from plancomm.results import paper_results_dir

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
# folder, and read back the summary it writes. (At the other budgets the chapter only reads
# the committed results; the README's quick start runs the whole `quick` reproduction.)

# %%
if budget.name == "smoke":
    slice_dir = Path(tempfile.mkdtemp(prefix="plancomm-ch07-"))
    live = reproduce("smoke", only=["table4"], seeds=1, out=slice_dir)
    on_disk = json.loads((slice_dir / "summary.json").read_text())
    print(f"{len(live['rows'])} rows; keys of summary.json: {sorted(on_disk)}")
    display(pd.DataFrame(live["rows"])[["table", "scheme", "metric", "condition", "paper",
                                        "mean", "verdict"]])  # fmt: skip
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
summary_path = paper_results_dir() / "summary.json"
have_summary = summary_path.is_file()
summary = json.loads(summary_path.read_text()) if have_summary else None
pb = BUDGETS["paper"]
display(pd.DataFrame({
    "ours (paper budget)": {
        "seeds per cell": pb.seeds,
        "env steps per run, 6 x 6": f"{pb.train_env_steps(6):,}",
        "env steps per run, 10 x 10 and 15 x 15": f"{pb.train_env_steps(10):,}",
        "env steps per run, Table 6 sweep": f"{pb.capacity_env_steps:,}",
        "evaluation episodes per condition": pb.agent_eval_episodes,
        "evaluation actions": "greedy (sampled beside it)",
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
# **Statistics.** Within a seed the evaluation episodes are averaged first; across seeds we
# report the mean and the interquartile mean, each with a bootstrap 95% CI over seeds
# (`plancomm.stats`, a small NumPy bootstrap). **Verdicts** compare the paper's number with
# our CI using tolerances fixed in code before the runs:

# %%
display(pd.Series(TOLERANCE, name="tolerance").to_frame())
print(f"'reproduced': the paper's value lies in [ci_low - tol, ci_high + tol]; 'partly': "
      f"within twice the tolerance; otherwise 'not reproduced'. A seed 'formed a protocol' "
      f"when the shuffle ablation costs it >= {PROTOCOL_DROP:.0%} sampled success.")  # fmt: skip

# %% [markdown]
# ## 3. Results
#
# Every number of Tables 1-6, paper beside ours, under both update schemes (each paper
# number appears once per scheme).

# %%
if have_summary:
    rows = pd.DataFrame(summary["rows"])
    print(f"budget {summary['budget']}, seeds {summary['seeds']}, {len(rows)} rows, "
          f"evaluation: {summary['evaluation']}")  # fmt: skip
    counts = rows.groupby(["table", "scheme"])["verdict"].value_counts().unstack(fill_value=0)
    display(counts)
else:
    rows = pd.DataFrame()
    print(f"{summary_path} is missing: run the command at the top of the chapter")


# %%
def show(table: str, metric: str | None = None) -> None:
    """The rows of one table as a compact frame."""
    if rows.empty:
        return
    sub = rows[rows["table"] == table]
    if metric is not None:
        sub = sub[sub["metric"] == metric]
    cols = ["scheme", "setting", "model", "metric", "condition", "paper", "mean", "ci_low",
            "ci_high", "iqm", "n_seeds", "verdict"]  # fmt: skip
    display(sub[cols].reset_index(drop=True))


for t in ("3", "4", "5"):
    print(f"Table {t}")
    show(t)

# %% [markdown]
# Tables 1 and 2 give $P(\text{action} \mid \text{message})$ cell by cell. Message labels are
# arbitrary (a protocol and its relabelling are equally good), so the cells cannot match
# except by chance; the row that can be compared is the mutual information between message
# and action, which we compute from the paper's own tables assuming both messages equally
# frequent (Chapter 3).

# %%
show("1", "mutual_information_bits")
show("2", "mutual_information_bits")
if not rows.empty:
    cells = rows[rows["metric"] == "p_action_given_message"]
    print(f"cell-by-cell rows of Tables 1-2: {len(cells)}, verdicts "
          f"{cells['verdict'].value_counts().to_dict()}")  # fmt: skip

# %%
if not rows.empty:
    t6 = rows[rows["table"] == "6"].assign(
        ours_converged=lambda d: d["mean"] >= 0.5, paper_converged=lambda d: d["paper"] >= 0.5
    )
    agree = (t6["ours_converged"] == t6["paper_converged"]).mean()
    print(f"Table 6: {len(t6)} message spaces; ours and the paper agree on converged / not "
          f"converged (majority of seeds) for {agree:.0%} of them")  # fmt: skip
    display(t6[["scheme", "condition", "paper", "mean", "per_seed", "verdict"]])

# %% [markdown]
# ### The headline, Table 5, with error bars

# %%
if not rows.empty and (rows["table"] == "5").any():
    t5 = rows[rows["table"] == "5"].assign(model=lambda d: d["model"].map(paper.MODEL_NAMES))
    order = [paper.MODEL_NAMES[m] for m in ("nocomm", "ldc", "ic")]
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
        ax.set_ylabel("greedy success rate")
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
    axes.flat[-1].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    plots.wrap_xticklabels(fig)
    plt.show()

# %% [markdown]
# **Figure 1.** Table 5: the paper's success rates (grey bars) and ours, mean over seeds with
# the bootstrap 95% CI, for each update scheme; the dashed line is the scripted policy that
# never communicates.
#
# ### Every verdict that is not "reproduced"
#
# Each with the reason, computed from the rows (the explanations are the chapters').

# %%
REASONS = {
    "1": "message labels are arbitrary per seed; see the mutual-information row",
    "2": "message labels are arbitrary per seed; see the mutual-information row",
    "3": "our agents succeed more often than the paper's, but take about one step more",
    "4": "our agents (and the no-comm baseline) succeed far more often under the "
         "rolling scheme",
    "5": "at 3M steps every model stays at the random level under both schemes, as trained "
         "before the time-limit correction (Chapter 2 measures it); a scripted team without "
         "messages solves the task (Chapter 6)",
    "6": "every message space passes the > 1% criterion with our learner",
}  # fmt: skip
if not rows.empty:
    bad = rows[rows["verdict"] != "reproduced"]
    bad = bad[bad["metric"] != "p_action_given_message"]  # the ill-posed cells, counted above
    out = bad[["table", "scheme", "setting", "model", "metric", "condition", "paper", "mean",
               "ci_low", "ci_high", "verdict"]].copy()  # fmt: skip
    direction = np.where(bad["mean"] > bad["paper"], "ours higher", "ours lower")
    out["reason"] = [f"{d}; {REASONS.get(t, '')}" for d, t in zip(direction, bad["table"],
                                                                     strict=True)]  # fmt: skip
    display(out.reset_index(drop=True))

# %% [markdown]
# ### Beyond the paper's numbers

# %%
if have_summary:
    extras = pd.DataFrame(summary["extras"])
    if not extras.empty:
        display(extras[["table", "scheme", "setting", "model", "metric", "condition", "mean",
                        "ci_low", "ci_high", "per_seed"]])  # fmt: skip
    refs = summary.get("references", {})
    if refs:
        display(pd.DataFrame({(s, k): v for s, d in refs.items() for k, v in d.items()}).T)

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
# Intention Communication costs several times more compute per step than LDC (its update is
# compute-bound: about ten times the multiply-adds per step), so every comparison at a fixed
# step budget is also a comparison at very different wall-clock.
#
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
# ## Summary
#
# The verdict table above is the report's result; Chapter 6 discusses Table 5, the
# paper's headline, and Chapter 5 what the Intention Communication agent's plan and messages
# contain. The ambiguity log names every reading we had to choose and the setting that
# switches it, so a reader who disagrees can rerun any table with the other reading.
