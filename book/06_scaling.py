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
# # Chapter 6. The scaling showdown (Table 5)
#
# This is the paper's headline. Section 6 puts the three agents on partially observable grids
# of $10 \times 10$ and $15 \times 15$ cells, where each agent sees only the cells within
# Chebyshev distance 2 of itself, with 200 steps per episode:
#
# > The baseline model, without communication, fails to learn a successful policy. This is
# > expected and highlights the necessity of communication for this task. LDC achieves a 30.8%
# > success rate in the $10 \times 10$ grid, showing an emergent protocol can provide some
# > benefit. However, its performance collapses to 12.2% in the larger $15 \times 15$ grid.
#
# and Intention Communication reaches 99.9% and 96.5%. Two things in that paragraph are
# claims about the *task* ("the necessity of communication") and two are claims about the
# *agents*. A reproduction has to separate them, and it has to train long enough for a number
# to mean something. So this chapter
#
# 1. measures what the task itself allows, with scripted policies that read the true state
#    but only use what they could have seen: no communication at all, perfect communication of
#    every goal seen, and an all-seeing oracle. They are the floor and the ceiling of what a
#    message can add;
# 2. trains the three agents live on the $10 \times 10$ grid at this chapter's budget, so the
#    reader sees the experiment run;
# 3. reads Table 5 at the paper's own length, 3 million environment steps, trained with the
#    paper's learner, and asks why nothing is learned there (the time-out and learning-rate
#    study of Chapter 2, and the one other learning rate we tried);
# 4. chooses a training length from learning curves instead, with a stated criterion for
#    "the curve has flattened", and reads Table 5 at that length: the paper's cells, the
#    paper's learner at the same length, a curriculum from $10 \times 10$ to $15 \times 15$, a
#    variant where only a message can tell an agent its goal, and the goal order fixed;
# 5. asks whether the messages matter, what the runs cost, and ends with what we found.
#
# Every number in the prose below is computed from the committed results when the notebook
# runs; where a cell of the table has fewer seeds than planned, it says how many it has.

# %%
import math
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
import torch
from IPython.display import Markdown, display
from matplotlib.lines import Line2D
from matplotlib.ticker import EngFormatter, PercentFormatter

from plancomm import experiments, paper, plots, report
from plancomm.budgets import BUDGETS, get_budget
from plancomm.config import SCHEME_SETTINGS
from plancomm.env import GridConfig
from plancomm.experiments import (
    SETTINGS,
    TABLE5_MODELS,
    TABLE5_ROWS,
    TABLE5_SETTINGS,
    TUNING_LRS,
    Table5Row,
    registry,
    scripted_reference_table,
    spec,
    table5_row_of,
)
from plancomm.names import talks
from plancomm.report import (
    PROTOCOL_DROP,
    TABLE_MODES,
    TOLERANCE,
    extra_rows,
    table5_cells,
    table_rows,
)
from plancomm.results import (
    PLATEAU_SPAN,
    PLATEAU_TOLERANCE,
    PLATEAU_WINDOW,
    binned_curves,
    curves_frame,
    evaluations_frame,
    load_results,
    paper_results_dir,
    plateau,
)
from plancomm.rollout import play_episodes
from plancomm.scripted import random_reference
from plancomm.sweep import run_all

torch.set_num_threads(1)
plots.set_style()

budget = get_budget()
print(f"budget: {budget.name} ({budget.summary})")
NAMES = paper.MODEL_NAMES
SHORT = {"nocomm": "no-comm", "ldc": "LDC", "ic": "Intention Communication"}  # in sentences
MODEL_ORDER = [NAMES[m] for m in plots.MODEL_ORDER]  # the book's one model order ...
PALETTE = plots.model_palette(NAMES)  # ... and its one colour per model
paper_budget = BUDGETS["paper"]
PAPER_STEPS = paper_budget.train_env_steps(10)  # the paper's training length on these grids
TABLE5_STEPS = paper_budget.table5_env_steps  # Table 5's, chosen from learning curves
SEEDS = paper_budget.seeds  # seeds per cell at the paper budget
s10, s15 = TABLE5_SETTINGS
FORCED = f"{s10} forced"  # the variant where only a message tells an agent its goal


def pct(frame: pd.DataFrame, columns, digits: int = 1) -> pd.DataFrame:
    """``frame`` with ``columns`` written as percentages, so that no rate prints as 8e-04."""
    return frame.assign(
        **{c: frame[c].map(lambda v: "-" if pd.isna(v) else f"{v:.{digits}%}") for c in columns}
    )


def in_model_order(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows sorted by the book's model order (then scheme and seed, where present)."""
    keys = ["_order"] + [c for c in ("setting", "scheme", "seed") if c in frame]
    return (
        frame.assign(_order=frame["model"].map(MODEL_ORDER.index))
        .sort_values(keys)
        .drop(columns="_order")
    )


# %% [markdown]
# ## 1. The floor and the ceiling: scripted policies
#
# Before training anything we ask what the task allows. `plancomm.scripted` holds three
# hand-written policies, all run on the same environment (goal order shuffled, vision 2,
# 200 steps):
#
# * **scripted no-comm**: each agent sweeps the grid in lanes as wide as its window, remembers
#   every goal it has seen, and claims the nearest known goal that it does not see its
#   teammate standing on. It never uses anything its own observation did not show.
# * **scripted perfect-comm**: the same sweep, but the two agents pool every goal either has
#   seen (free, perfect communication of percepts) and, once both goals are known, go to the
#   optimal assignment.
# * **oracle**: sees everything from the first step and walks the optimal assignment; its
#   episode length is the shortest possible.
#
# The random policy is the level of an untrained agent. It costs almost nothing to play, so we
# give it at least 8,192 episodes per grid whatever the budget: its success on these grids is a
# few percent or less, and the committed runs below are compared with it to a few tenths of a
# point.

# %%
RANDOM_EPISODES = max(budget.eval_episodes, experiments.RANDOM_EPISODES)
references = scripted_reference_table(budget)  # the random policy at RANDOM_EPISODES
scripted = pd.DataFrame(
    [
        {
            "setting": setting,
            "policy": name.replace("_", " "),
            "success_rate": r["success_rate"],
            "avg_steps": r["avg_steps"],
            "episodes": r["episodes"],
        }
        for setting, refs in references.items()
        for name, r in refs.items()
    ]
)
random_level = report.random_levels(references)
display(
    pct(scripted, ["success_rate"]).pivot(
        index="policy", columns="setting", values=["success_rate", "avg_steps"]
    )
)

# %%
fig, axes = plt.subplots(1, 2, figsize=(11.5, 3.6), layout="constrained")
order = ["random", "scripted nocomm", "scripted perfectcomm", "oracle"]
sns.barplot(
    data=scripted,
    x="policy",
    y="success_rate",
    hue="setting",
    order=order,
    palette="deep",
    ax=axes[0],
    legend=False,
)
axes[0].set_ylabel("success rate")
axes[0].yaxis.set_major_formatter(PercentFormatter(1.0))
sns.barplot(
    data=scripted, x="policy", y="avg_steps", hue="setting", order=order, palette="deep", ax=axes[1]
)
axes[1].set_ylabel("steps to success (successful episodes)")
sns.move_legend(axes[1], "upper left", bbox_to_anchor=(1.0, 1.0), title=None, frameon=False)
for ax in axes:
    ax.set_xlabel("policy")
plots.wrap_xticklabels(fig, width=12)
plt.show()

# %% [markdown]
# **Figure 1.** Success rate (left) and average steps of the successful episodes (right) of
# the random policy, the scripted no-communication and perfect-communication policies and the
# oracle, on the partially observable $10 \times 10$ and $15 \times 15$ grids (vision 2, 200
# steps); the episodes per policy are in the table above.


# %%
def ref(setting: str, name: str, key: str = "success_rate") -> float:
    """One number of the scripted references."""
    return references[setting][name][key]


def steps_saved(setting: str) -> float:
    """Steps per successful episode that perfect communication saves over silence."""
    return ref(setting, "scripted_nocomm", "avg_steps") - ref(
        setting, "scripted_perfectcomm", "avg_steps"
    )


display(
    Markdown(
        f"A policy without any communication succeeds in **{ref(s10, 'scripted_nocomm'):.1%}** "
        f"of the $10 \\times 10$ episodes and **{ref(s15, 'scripted_nocomm'):.1%}** of the "
        f"$15 \\times 15$ ones, in {ref(s10, 'scripted_nocomm', 'avg_steps'):.1f} and "
        f"{ref(s15, 'scripted_nocomm', 'avg_steps'):.1f} steps. Perfect communication of "
        f"percepts brings that to {ref(s10, 'scripted_perfectcomm'):.1%} / "
        f"{ref(s15, 'scripted_perfectcomm'):.1%} in "
        f"{ref(s10, 'scripted_perfectcomm', 'avg_steps'):.1f} / "
        f"{ref(s15, 'scripted_perfectcomm', 'avg_steps'):.1f} steps, "
        f"{steps_saved(s10):.1f} and {steps_saved(s15):.1f} steps fewer; the oracle needs "
        f"{ref(s10, 'oracle', 'avg_steps'):.1f} / {ref(s15, 'oracle', 'avg_steps'):.1f}. "
        f"The random policy succeeds in {random_level[s10]:.2%} and {random_level[s15]:.2%}."
    )
)

# %% [markdown]
# So the paper's sentence "highlights the necessity of communication for this task" is a
# claim the task itself can answer, and the scripted no-comm row answers it: two agents that
# never exchange a symbol solve the episodes in the share printed above. What communication
# can buy on this task is *speed*, the steps saved between the no-comm and the perfect-comm
# rows, not success. Whatever the learned agents do below, a learned no-comm agent at 0% is a
# statement about the learner, not about the task.
#
# ## 2. The experiment, live
#
# Each Table 5 run is one `RunSpec` of the registry: model x grid x update scheme x seed,
# the same settings for every model (`config.SCHEME_SETTINGS`: the paper's end-of-episode
# updates with 16 episodes per update and lr 3e-3, or rolling 20-step GAE updates over 64
# environments with lr 1e-3, as chosen in Chapter 2; the rolling scheme is Chapter 2's
# corrected learner, with time-outs bootstrapped and a constant learning rate). LDC sends one
# bit, Intention Communication 8 symbols of 8 (Table 7). Here we train the three models on the
# $10 \times 10$ grid with the rolling scheme, one seed, for Table 5's length at this chapter's
# budget (`Budget.table5_env_steps`).

# %%
live_steps = budget.table5_env_steps
live_specs = [spec("table5", model, s10, "rolling", 0, live_steps) for model in TABLE5_MODELS]
live_root = Path(tempfile.mkdtemp(prefix="plancomm-ch06-"))
live = run_all(live_specs, budget, live_root, jobs=1).results
live_eval = evaluations_frame(live)
live_eval["model"] = live_eval["model"].map(NAMES)
live_table = live_eval.pivot_table(
    index="model", columns=["mode", "ablate"], values="success_rate"
).reindex(MODEL_ORDER)
display(live_table.apply(lambda col: col.map(lambda v: "-" if pd.isna(v) else f"{v:.1%}")))
print(
    f"{live_steps:,} environment steps per run ({live_steps / TABLE5_STEPS:.0%} of Table 5's "
    f"{TABLE5_STEPS:,}); wall-clock per run (s):",
    {NAMES[r["spec"]["model"]]: round(r["train_wall_s"], 1) for r in live},
)


# %%
#: The reference lines of the figures, as (label, colour, line style, width): drawn on every
#: panel and named once in the legend.
LEVEL_LINES = {
    "random": ("random policy", "0.3", ":", 1.4),
    "scripted": ("scripted no-comm team", "0.3", "--", 1.2),
    "paper": (f"the paper's length ({PAPER_STEPS / 1e6:g}M steps)", "tab:red", "-", 1.0),
    "table5": (f"Table 5's length ({TABLE5_STEPS / 1e6:g}M steps)", "0.1", "-.", 1.2),
}


def draw_levels(ax, setting: str) -> list[str]:
    """The random policy's level on ``setting`` and the scripted no-comm team's (where the grid
    has one) as horizontal lines on ``ax``; returns the keys of ``LEVEL_LINES`` drawn."""
    levels = {"random": random_level[setting]}
    if setting in references:
        levels["scripted"] = ref(setting, "scripted_nocomm")
    for key, y in levels.items():
        _, colour, ls, lw = LEVEL_LINES[key]
        ax.axhline(y, color=colour, ls=ls, lw=lw, zorder=1)
    return list(levels)


def level_handles(keys) -> list[Line2D]:
    """Legend entries for the reference lines ``keys`` (in ``LEVEL_LINES`` order)."""
    return [
        Line2D([], [], color=c, ls=ls, lw=lw, label=label)
        for key, (label, c, ls, lw) in LEVEL_LINES.items()
        if key in set(keys)
    ]


def plot_curves(
    curves: pd.DataFrame,
    panel: str = "setting",
    setting_of: dict | None = None,
    panel_order: list | None = None,
    ncols: int = 3,
):
    """Training success against environment steps: one panel per value of ``panel`` (its grid
    ``setting_of[value]``, default the value itself), one colour per model (the book's
    palette) with the mean over seeds and a 95% bootstrap band; on every panel the random
    policy's level, the scripted no-comm team's (where the grid has one) and, where the curves
    reach them, the paper's length and Table 5's. The legend, outside the panels, names them."""
    present = list(dict.fromkeys(curves[panel]))
    panels = [p for p in (panel_order or []) if p in present] or present
    setting_of = setting_of or {p: p for p in panels}
    hue_order = [m for m in MODEL_ORDER if m in set(curves["model"])]
    ncols = min(ncols, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(4.3 * ncols + 2.6, 3.3 * nrows + 0.2),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    top = curves["env_steps"].max()
    shown: list[str] = []
    for ax, value in zip(axes.flat, panels, strict=False):
        sns.lineplot(
            data=curves[curves[panel] == value],
            x="env_steps",
            y="success_rate",
            hue="model",
            hue_order=hue_order,
            palette=PALETTE,
            errorbar=("ci", 95),
            seed=0,
            ax=ax,
            legend=False,
        )
        shown += draw_levels(ax, setting_of[value])
        for key, x in (("paper", PAPER_STEPS), ("table5", TABLE5_STEPS)):
            if top >= 0.98 * x:
                _, colour, ls, lw = LEVEL_LINES[key]
                ax.axvline(x, color=colour, ls=ls, lw=lw, zorder=1)
                shown.append(key)
        ax.set_xlim(0, 1.02 * top)
        ax.set_ylim(-0.02, 1.05)
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))
        ax.set_title(str(value), fontsize="medium")
        ax.set_xlabel("environment steps")
        ax.set_ylabel("training success rate")
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    handles = [Line2D([], [], color=PALETTE[m], lw=2, label=m) for m in hue_order]
    fig.legend(handles=handles + level_handles(shown), loc="outside right upper", frameon=False)
    return fig


live_cfg = live_specs[0].config(budget)
first_timeout = live_cfg.num_envs * live_cfg.env_config().max_cycles  # no time-out before it
live_curves = binned_curves(curves_frame(live_root, live), bins=30, by=("model",))
# Before the first time-out only successes can end an episode, so those bins would read 100%.
live_curves = live_curves[live_curves["env_steps"] > first_timeout]
live_curves = in_model_order(live_curves.assign(model=live_curves["model"].map(NAMES), setting=s10))
fig = plot_curves(live_curves)
plt.show()

# %% [markdown]
# **Figure 2.** Training success rate (episodes finished in each bin of environment steps)
# of the three models trained live at this budget on the $10 \times 10$ grid, rolling scheme,
# one seed, with the random policy's level and the scripted no-communication team's. Bins centred
# before the first time-out can happen (the rolling scheme's environments times the 200-step
# limit) are left out: there only a success can end an episode, so they would read near 100%. The paper's length and
# Table 5's lie beyond the right edge at the `smoke` and `quick` budgets;
# Figure 3 shows the committed runs that reach them.

# %%
live_sampled = live_table[("sampled", "none")]
display(
    Markdown(
        f"After {live_steps:,} steps the live runs succeed in {live_sampled.min():.1%} to "
        f"{live_sampled.max():.1%} of episodes with sampled actions, against the random policy's "
        f"{random_level[s10]:.1%}, and in at most {live_table[('greedy', 'none')].max():.1%} with "
        f"greedy ones. These runs show the machinery; the numbers that answer Table 5 come next."
    )
)

# %% [markdown]
# ## 3. Table 5 at the paper's length
#
# The paper trains on these grids for 3 million environment steps (`Budget.train_env_steps`
# at the `paper` budget). The experiment `table5_3M` trains every cell of Table 5 so, with
# the paper's literal learner: the `episode` scheme of `config.SCHEME_SETTINGS`, which
# updates at the end of each episode, scores a time-out as the end of the task and decays the
# learning rate over the run. Five seeds per cell, 2,000 evaluation episodes per condition:
#
# ```
# python -m plancomm reproduce --budget paper --only table5_3M --jobs 2 --out data/results/paper
# ```
#
# The table gives, for each number of the paper's Table 5, the mean over seeds of the greedy
# evaluation success (each seed's episodes averaged first) with its Student-t 95% CI over
# seeds, the same with sampled actions, the random policy's success on the same grid, and the
# verdict of `report.verdict`: *reproduced* when the paper's number lies within our CI widened
# by the tolerance, *partly* within twice that. Success rates are compared on the logit scale
# (`judgement.LOGIT_TOLERANCE`: 5 points at 50%, far less near 0% and 100%, where the failure
# rate is what differs). A cell whose sampled success has not covered a tenth
# (`judgement.TAKEOFF_SHARE`) of the way from the random policy's success to 100% gets no
# verdict: its runs never took off, and a run that stops before take-off answers nothing about
# the paper's number, even when the two agree.

# %%
root = paper_results_dir()
results_3m = load_results(root, "table5_3M")
results = load_results(root, "table5")
expected_3m = registry(paper_budget, ["table5_3M"])
expected = registry(paper_budget, ["table5"])
PAPER = paper.table5()  # {(setting, model): the paper's success rate}
REPRODUCE = (
    "python -m plancomm reproduce --budget paper --only table5 --jobs 2 --out data/results/paper"
)
print(
    f"table5_3M: {len(results_3m)} of {len(expected_3m)} runs present, "
    f"{PAPER_STEPS:,} environment steps each; table5: {len(results)} of {len(expected)} runs "
    f"present, {TABLE5_STEPS:,} environment steps each (in {root})"
)


def find_row(rows: list[dict], **match) -> dict | None:
    """The first report row whose fields equal ``match``, or None."""
    return next((r for r in rows if all(r[k] == v for k, v in match.items())), None)


def ci_text(row: dict | None, digits: int = 1) -> str:
    """A report row's mean [95% CI] and its number of seeds, or "not trained yet"."""
    if row is None or row["n_seeds"] == 0:
        return "not trained yet"
    return (
        f"{row['mean']:.{digits}%} [{row['ci_low']:.{digits}%}, {row['ci_high']:.{digits}%}]"
        f" ({row['n_seeds']} of {SEEDS} seeds)"
    )


def compare(
    row: dict | None,
    paper_value: float | None,
    sampled: dict | None = None,
    level: float | None = None,
) -> str:
    """``report.success_verdict`` of a row against a paper number ("-" without one): no
    verdict where the cell's sampled row has not taken off from the random
    level ``level``; ``report.verdict`` alone without them."""
    if row is None or row["n_seeds"] == 0:
        return "not trained yet"
    if paper_value is None:
        return "-"
    if sampled is None or level is None:
        return report.verdict("success_rate", paper_value, row["ci_low"], row["ci_high"])
    return report.success_verdict(
        paper_value, row["ci_low"], row["ci_high"], sampled["mean"], level
    )


extras_3m = {mode: extra_rows(results_3m, mode) for mode in TABLE_MODES}


def row_3m(setting: str, model: str, mode: str = "greedy") -> dict | None:
    """The report row of one table5_3M cell (success, evaluated in ``mode``)."""
    return find_row(
        extras_3m[mode],
        table="5 at 3M",
        setting=setting,
        model=model,
        metric="success_rate",
        condition="goal order shuffled",
        evaluation=mode,
    )


def verdict_3m(setting: str, model: str) -> str:
    """A table5_3M cell's verdict (greedy), or ``report.NO_TAKEOFF`` where its sampled success
    has not taken off from the random policy's: runs that learned nothing."""
    return compare(
        row_3m(setting, model),
        PAPER[(setting, model)],
        row_3m(setting, model, "sampled"),
        random_level[setting],
    )


t3 = pd.DataFrame(
    [
        {
            "grid": s,
            "model": NAMES[m],
            "paper": f"{PAPER[(s, m)]:.1%}",
            "ours, greedy": ci_text(row_3m(s, m), 2),
            "ours, sampled": ci_text(row_3m(s, m, "sampled"), 2),
            "random policy": f"{random_level[s]:.2%}",
            "verdict": verdict_3m(s, m),
        }
        for s in TABLE5_SETTINGS
        for m in TABLE5_MODELS
    ]
).set_index(["grid", "model"])
display(t3)
print(
    f"tolerance: {report.LOGIT_TOLERANCE:g} in logit, {100 * TOLERANCE['success_rate']:.0f} points of success at 50%"
)

# %%
cells_3m = [
    (s, m, row_3m(s, m), row_3m(s, m, "sampled"))
    for s in TABLE5_SETTINGS
    for m in TABLE5_MODELS
    if row_3m(s, m) is not None
]
gap_3m = max((abs(sm["mean"] - random_level[s]) for s, _, _, sm in cells_3m), default=np.nan)
if cells_3m:
    greedy_top = max(g["mean"] for _, _, g, _ in cells_3m)
    sampled_lo = min(sm["mean"] for _, _, _, sm in cells_3m)
    sampled_hi = max(sm["mean"] for _, _, _, sm in cells_3m)
    matched = [
        f"{SHORT[m]} on {s.split()[0]}"
        for s, m, g, _ in cells_3m
        if compare(g, PAPER[(s, m)]) == "reproduced"
    ]
    grounded = sum(verdict_3m(s, m) == report.NO_TAKEOFF for s, m, _, _ in cells_3m)
    display(
        Markdown(
            f"At the paper's {PAPER_STEPS / 1e6:g}M steps, with the paper's learner, all "
            f"{len(cells_3m)} committed cells (of {len(TABLE5_SETTINGS) * len(TABLE5_MODELS)}) are "
            f"at the random policy's level: mean sampled success lies between {sampled_lo:.2%} and "
            f"{sampled_hi:.2%}, no cell more than **{100 * gap_3m:.1f} points** from the random "
            f"policy on its grid ({random_level[s10]:.2%} and {random_level[s15]:.2%}), and mean "
            f"greedy success is at most {greedy_top:.2%}, below the random level (an argmax policy "
            f"that has learned nothing repeats itself; Exercise 2 looks at such loops). "
            f"{grounded} of the {len(cells_3m)} cells have not covered "
            f"{report.TAKEOFF_SHARE:.0%} of the way from the random policy's sampled success to "
            f"100% and get no verdict: a run that never took off answers nothing. Compared regardless, "
            f"the cells that would match the paper ({', '.join(matched) or 'none'}) are its 0.0% "
            f"for the silent baseline, matched by agents that have learned nothing; none of the "
            f"paper's LDC and Intention Communication numbers would be."
        )
    )
else:
    print("no table5_3M runs committed: run the command above")

# %% [markdown]
# ### Why nothing is learned at 3M: the learner
#
# Chapter 2 traced the flat curves to the learner rather than to the length: scoring a
# time-out as the end of the task, and decaying the learning rate over the run, are each
# enough to hold the no-communication agent near the random level on this grid. Its $2 \times
# 2$ study (`data/results/paper/timelimits`: no-comm, $10 \times 10$, rolling updates, the
# paper's 3M steps, 5 seeds per cell) is committed, so we read it here. The cell with both
# corrections is the learner of every rolling row of Table 5 in the sections that follow.

# %%
CORRECTIONS = {
    (False, "linear"): "neither (the paper's reading)",
    (True, "linear"): "time-outs bootstrapped only",
    (False, "constant"): "constant lr only",
    (True, "constant"): "both (the rolling scheme, Table 5's learner)",
}
tl_runs = load_results(root, "timelimits")
if tl_runs:
    tl = evaluations_frame(tl_runs)
    tl["learner"] = tl["run_id"].map(
        {
            r["run_id"]: CORRECTIONS[
                tuple(
                    dict(map(tuple, r["spec"]["settings"]))[k]
                    for k in ("bootstrap_truncation", "lr_schedule")
                )
            ]
            for r in tl_runs
        }
    )
    tl_table = (
        tl[tl["ablate"] == "none"]
        .pivot_table(index="learner", columns="mode", values="success_rate", aggfunc="mean")
        .reindex(list(CORRECTIONS.values()))
    )
    tl_table["seeds"] = tl[tl["mode"] == "greedy"].groupby("learner")["seed"].nunique()
    display(pct(tl_table, ["greedy", "sampled"]))
    fixed_nc = tl_table.loc[CORRECTIONS[(True, "constant")]]
    paper_reading = tl_table.loc[CORRECTIONS[(False, "linear")]]
    display(
        Markdown(
            f"With both corrections the no-communication agent succeeds in "
            f"**{fixed_nc['sampled']:.1%}** of episodes with sampled actions and "
            f"{fixed_nc['greedy']:.1%} with greedy ones after the paper's {PAPER_STEPS / 1e6:g}M "
            f"steps; with neither it stays at {paper_reading['sampled']:.1%} / "
            f"{paper_reading['greedy']:.1%}, beside the random policy's {random_level[s10]:.1%}. "
            f"So the zeros of Table 5 at the paper's length say more about how time-outs and the "
            f"learning rate were handled than about what the agents can learn."
        )
    )
else:
    print("the time-limit study is not committed: see Chapter 2")

# %% [markdown]
# ### One other learning rate, for the paper's learner
#
# The episode scheme departs from the paper's $\text{lr}_0 = 10^{-3}$ (Table 7) and starts at
# $3 \times 10^{-3}$ (Chapter 2). The registry's `tuning` experiment (`experiments.TUNING_LRS`)
# checks that choice on Table 5: each model trained once more under the episode scheme with
# the paper's $10^{-3}$, on the $10 \times 10$ grid, seed 0, for the paper's 3M steps,
# evaluated like `table5_3M` (`python -m plancomm reproduce --budget paper --only tuning --out
# data/results/paper`). Beside it stands `table5_3M`'s own seed 0 at $3 \times 10^{-3}$. That is
# the whole search: one other value, one scheme, one grid, one seed per model; one seed per
# value can show a large difference, not a small one.

# %%
tuning = load_results(root, "tuning")
base = [
    r
    for r in results_3m
    if r["spec"]["seed"] == 0 and r["spec"]["setting"] == s10 and r["spec"]["scheme"] in TUNING_LRS
]
if tuning and base:
    t = in_model_order(
        pd.DataFrame(
            [
                {
                    "scheme": r["spec"]["scheme"],
                    "model": NAMES[r["spec"]["model"]],
                    "lr_0": r["spec"].get("lr") or SCHEME_SETTINGS[r["spec"]["scheme"]]["lr"],
                    "greedy": r["evaluations"]["greedy/none"]["success_rate"],
                    "sampled": r["evaluations"]["sampled/none"]["success_rate"],
                }
                for r in tuning + base
            ]
        )
    )
    t["lr_0"] = t["lr_0"].map("{:g}".format)
    display(pct(t, ["greedy", "sampled"], digits=2).set_index(["scheme", "model", "lr_0"]))
    display(
        Markdown(
            f"Every one of the {len(t)} runs ends between {t['sampled'].min():.1%} and "
            f"{t['sampled'].max():.1%} sampled success (the random policy: "
            f"{random_level[s10]:.1%}) and at most {t['greedy'].max():.2%} greedy: at the paper's "
            f"length neither learning rate takes any model off the random level, so the search "
            f"cannot prefer one."
        )
    )
else:
    print("the tuning runs or table5_3M's seed 0 are not committed yet: run the commands above")

# %% [markdown]
# ## 4. Choosing the length by evidence
#
# A curve that is flat at the end of training says either that the training was too short
# for this learner or that the model has learned what it can; only a longer curve tells which.
# So Table 5 is trained again with the corrected learner (the rolling scheme), for a length
# `Budget.table5_env_steps` fixed in advance from its learning curves on the $10 \times 10$
# grid, and every run is checked against one criterion, fixed before the runs:
#
# > a run has **flattened** when its training success (sampled actions, over the episodes
# > finished) in the last tenth of training differs by less than 2 points from that in the
# > tenth that ends at 80% of training, that is, over the last 20% of training
# > (`results.plateau`; each run records its check as `plateau` in `result.json`). The length
# > is long enough when, in every row, the best model's seeds have all flattened. A cell where
# > some seed has not flattened is marked **not converged** in the tables below.
#
# The experiment `table5` has six rows, each with 5 seeds per model:
#
# * the paper's two cells, $10 \times 10$ and $15 \times 15$, trained from scratch with the
#   goal order shuffled, for all three models;
# * the paper's learner (the `episode` scheme) on $10 \times 10$, at the same length, to
#   separate "more steps" from "the corrected learner";
# * a curriculum: every model's $15 \times 15$ run starts from the weights of the same model
#   and seed's $10 \times 10$ run (`RunSpec.warm_start`);
# * the forced variant of $10 \times 10$ (Chapter 8): goal $i$ belongs to agent $i$ and each
#   agent sees only its teammate's goal, so without a message no agent can know where to go;
# * the goal order fixed (no-comm and Intention Communication only): agent 1 then sees the
#   goals in the same order as agent 0, and "agent $i$ takes goal $i$" solves the assignment
#   without a word.
#
# The runs are trained in that order and committed as they finish; a cell without runs says
# "not trained yet", and the sweep that fills it resumes where it stopped:
#
# ```
# python -m plancomm reproduce --budget paper --only table5 --jobs 2 --out data/results/paper
# ```


# %%
def table5_row(
    setting: str, scheme: str = "rolling", shuffle: bool = True, warm: bool = False
) -> Table5Row:
    """The registry's Table 5 row with these settings (``warm``: a curriculum row)."""
    return next(
        r
        for r in TABLE5_ROWS
        if (r.setting, r.scheme, r.shuffle, r.source is not None)
        == (setting, scheme, shuffle, warm)
    )


#: Table 5's rows in the order the tables show them (the paper's cells first), by short label.
ROW_LABELS = {
    table5_row(s10): "10 x 10, from scratch",
    table5_row(s15): "15 x 15, from scratch",
    table5_row(s10, "episode"): "10 x 10, the paper's learner",
    table5_row(s15, warm=True): "15 x 15, curriculum from 10 x 10",
    table5_row(FORCED): "10 x 10, forced communication",
    table5_row(s10, shuffle=False): "10 x 10, goal order fixed",
}
assert set(ROW_LABELS) == set(TABLE5_ROWS), "the chapter's rows must be the registry's"
ROW_ORDER = list(ROW_LABELS.values())
ROW_KEY = {label: row for row, label in ROW_LABELS.items()}
ROW_MODELS = {label: row.models for row, label in ROW_LABELS.items()}
ROW_SETTING = {label: row.setting for row, label in ROW_LABELS.items()}
#: The paper's grid a row is compared with (None: a task the paper did not report).
ROW_GRID = {label: (s if s in TABLE5_SETTINGS else None) for label, s in ROW_SETTING.items()}
SCRATCH = {s10: ROW_ORDER[0], s15: ROW_ORDER[1]}  # the paper's cells, by grid


def row_of(result: dict) -> str:
    """The label of a Table 5 run's row."""
    return ROW_LABELS[table5_row_of(result["spec"])]


cells = table5_cells(results, paper_budget)  # (row, model) -> its planned and finished runs
planned = {(ROW_LABELS[row], m): len(c.planned) for (row, m), c in cells.items()}
by_cell = {(ROW_LABELS[row], m): list(c.runs) for (row, m), c in cells.items() if c.runs}
CELLS = [(label, m) for label in ROW_ORDER for m in TABLE5_MODELS if m in ROW_MODELS[label]]
committed = pd.DataFrame(
    [
        [
            f"{len(by_cell.get((label, m), []))} of {planned[(label, m)]}"
            if m in ROW_MODELS[label]
            else "-"
            for m in TABLE5_MODELS
        ]
        for label in ROW_ORDER
    ],
    index=pd.Index(ROW_ORDER, name="row"),
    columns=[NAMES[m] for m in TABLE5_MODELS],
)
display(committed)
print(f"{sum(len(v) for v in by_cell.values())} of {sum(planned.values())} runs committed")

# %% [markdown]
# The table counts the committed seeds of each cell. The learning curves of every committed
# run follow, one panel per row: training success (sampled actions, episodes finished in each
# of 60 bins of environment steps) against environment steps, mean over seeds with a
# bootstrap 95% band.

# %%
random_level[FORCED] = random_reference(GridConfig(**SETTINGS[FORCED]), RANDOM_EPISODES)[
    "success_rate"
]
if results:
    cf = curves_frame(root, results)
    cf["row"] = cf["run_id"].map({r["run_id"]: row_of(r) for r in results})
    per_run = binned_curves(cf, bins=60, by=("model", "row"))
    per_run = in_model_order(per_run.assign(model=per_run["model"].map(NAMES)))
    fig = plot_curves(per_run, panel="row", setting_of=ROW_SETTING, panel_order=ROW_ORDER)
    plt.show()
else:
    print(f"no Table 5 run committed yet: {REPRODUCE}")

# %% [markdown]
# **Figure 3.** Training success rate against environment steps of the committed Table 5
# runs, one panel per row, one colour per model: mean over the committed seeds (the table
# above) with a bootstrap 95% band. Horizontal lines: the random policy's level on the
# panel's grid (dotted) and the scripted no-communication team's (dashed; it has no
# forced-communication counterpart); vertical lines: the paper's training length and Table 5's.


# %%
def plateau_of(result: dict) -> dict:
    """The plateau check a run recorded, or, for one recorded without it, computed from its
    curve."""
    if result.get("plateau") is not None:
        return result["plateau"]
    return plateau(curves_frame(root, [result])).iloc[0].to_dict()


if results:
    plat = pd.DataFrame(
        [
            {
                "row": row_of(r),
                "model": NAMES[r["spec"]["model"]],
                "seed": r["spec"]["seed"],
                "sampled": r["evaluations"]["sampled/none"]["success_rate"],
                **{
                    k: plateau_of(r)[k]
                    for k in ("success_before", "success_last", "change", "flattened")
                },
            }
            for r in results
        ]
    )
    plat["check"] = [
        f"{100 * c:+.2f} pts, {'flattened' if f else 'not flattened'}"
        for c, f in zip(plat["change"], plat["flattened"], strict=True)
    ]
    check = plat.pivot(index=["row", "model"], columns="seed", values="check")
    check.columns = [f"seed {s}" for s in check.columns]
    cell_flat = plat.groupby(["row", "model"])["flattened"].agg(["sum", "size"])
    # A cell flat at the random level has met the criterion without learning anything.
    flat_at_random = {
        (row, m): not report.took_off(s, random_level[ROW_SETTING[row]])
        for (row, m), s in plat.groupby(["row", "model"])["sampled"].mean().items()
    }
    check["cell"] = [
        (
            "flat at the random level"
            if flat_at_random[key] and k == n
            else "converged"
            if k == n
            else "not converged"
        )
        + f" ({k} of {n} flattened)"
        for key, (k, n) in zip(
            check.index, cell_flat.loc[check.index].itertuples(index=False), strict=True
        )
    ]
    order = [(label, NAMES[m]) for label, m in CELLS]
    check = check.reindex([i for i in order if i in check.index]).fillna("-")
    display(check)

# %% [markdown]
# Each entry is a run's change of training success over the last 20% of its training (the
# last tenth against the tenth that ends at 80%), in points, and whether it is under the
# criterion's 2 points; the last column is the cell's mark in the tables below. A cell whose
# seeds have all flattened but whose mean sampled evaluation success has not taken off (a tenth
# of the way from the random policy's to 100%) reads "flat at the random level": its curves
# are flat because nothing was learned, not because learning has finished.

# %%
if results:
    last = plat.groupby(["row", "model"])["success_last"].mean()
    best = {row: last[row].idxmax() for row in ROW_ORDER if row in last.index.get_level_values(0)}
    best_text = [
        f"{row}: {model} ({int(cell_flat.loc[(row, model), 'sum'])} of "
        f"{int(cell_flat.loc[(row, model), 'size'])} seeds flattened, training success "
        f"{last[(row, model)]:.1%} in the last tenth)"
        for row, model in best.items()
    ]
    long_enough = all(
        cell_flat.loc[(row, m), "sum"] == cell_flat.loc[(row, m), "size"] for row, m in best.items()
    )
    unconverged = [f"{m} ({row})" for (row, m), (k, n) in cell_flat.iterrows() if k < n]
    at_random = [
        f"{m} ({row})"
        for (row, m), (k, n) in cell_flat.iterrows()
        if k == n and flat_at_random[(row, m)]
    ]
    display(
        Markdown(
            f"The criterion ({100 * PLATEAU_TOLERANCE:.0f} points over the last "
            f"{PLATEAU_SPAN:.0%} of training, windows of {PLATEAU_WINDOW:.0%}) asks of the best "
            f"model of each row that all its seeds have flattened. The best model of each row "
            f"with committed runs (rows: {len(best)}): " + "; ".join(best_text) + ". "
            f"By that criterion {TABLE5_STEPS / 1e6:g}M steps are "
            f"**{'long enough' if long_enough else 'not long enough'}** for the rows committed so "
            f"far. Cells with a seed that has not flattened: {len(unconverged)} of "
            f"{len(cell_flat)}"
            + (f" ({', '.join(unconverged)})." if unconverged else ".")
            + f" Cells whose flat curves sit at the random level: {len(at_random)} of "
            f"{len(cell_flat)}" + (f" ({', '.join(at_random)})." if at_random else ".")
        )
    )

# %% [markdown]
# The curves also say how fast each model learns. The table gives, per cell, the environment
# steps at which a run's training success first reaches 50% and 90% (the bin's centre), the
# median over the seeds that reach it, and how many do.

# %%
if results:
    reach = {}
    for level in (0.5, 0.9):
        hit = per_run[per_run["success_rate"] >= level].groupby("run_id")["env_steps"].min()
        reach[level] = (
            per_run.groupby("run_id")[["row", "model"]].first().assign(steps=hit).reset_index()
        )
    speed = pd.DataFrame(
        {
            f"steps to {level:.0%}": frame.groupby(["row", "model"])["steps"].agg(
                lambda s: (
                    "never"
                    if s.isna().all()
                    else f"{s.median() / 1e6:.2f}M ({s.notna().sum()} of {len(s)})"
                )
            )
            for level, frame in reach.items()
        }
    )
    speed = speed.reindex([i for i in order if i in speed.index])
    display(speed)

# %% [markdown]
# ## 5. Table 5 at that length
#
# One table, one row per Table 5 row, one column group per model. Each entry is the mean
# over seeds of the greedy evaluation success (2,000 episodes per seed) with its bootstrap
# 95% CI over seeds and the number of seeds committed; beside it the paper's number for the
# row's grid, and the verdict of `report` (the paper's cells and the paper's learner are rows
# of `report.table_rows`; the curriculum and fixed-order rows are compared with the paper's
# number for their grid by the same rule, `report.success_verdict`; the forced variant is a task
# the paper did not report). Every cell is judged by that one rule: no verdict where its mean
# sampled success has not taken off from the random policy's on its grid (a tenth of the way
# to 100%), else `report.verdict` of its CI. A cell whose seeds have not all flattened carries "not
# converged".

# %%
report_rows = {mode: table_rows(results, mode, random_level) for mode in TABLE_MODES}
report_extras = {mode: extra_rows(results, mode) for mode in TABLE_MODES}


def condition_of(label: str) -> str:
    """The condition ``report.extra_rows`` names a row's cells by."""
    return ROW_KEY[label].condition


def cell_row(label: str, model: str, mode: str = "greedy") -> dict | None:
    """The report row of one Table 5 cell's success, evaluated in ``mode``: from
    ``table_rows`` for the rows of the paper's grids trained from scratch with the goal order
    shuffled (either scheme), else from ``extra_rows``."""
    row = ROW_KEY[label]
    setting, scheme = row.setting, row.scheme
    if row.paper_grid:
        return find_row(
            report_rows[mode],
            table="5",
            setting=setting,
            model=model,
            scheme=scheme,
            metric="success_rate",
        )
    return find_row(
        report_extras[mode],
        table="5",
        setting=setting,
        model=model,
        scheme=scheme,
        metric="success_rate",
        condition=condition_of(label),
        evaluation=mode,
    )


def paper_of(label: str, model: str) -> float | None:
    """The paper's number for a row's grid (None for the forced variant)."""
    return PAPER.get((ROW_GRID[label], model))


def verdict_of(label: str, model: str, mode: str = "greedy") -> str:
    """The cell's verdict against the paper's number, with "not converged" where due."""
    text = compare(
        cell_row(label, model, mode),
        paper_of(label, model),
        cell_row(label, model, "sampled"),
        random_level[ROW_SETTING[label]],
    )
    runs = by_cell.get((label, model), [])
    return text + (", not converged" if runs and report.not_converged(runs) else "")


def table5_frame(mode: str) -> pd.DataFrame:
    """Table 5 at Table 5's length, evaluated in ``mode``."""
    columns = pd.MultiIndex.from_product(
        [[NAMES[m] for m in TABLE5_MODELS], ["ours", "paper", "verdict"]]
    )
    rows = []
    for label in ROW_ORDER:
        line = []
        for m in TABLE5_MODELS:
            inside = m in ROW_MODELS[label]
            p = paper_of(label, m)
            line += [
                ci_text(cell_row(label, m, mode)) if inside else "-",
                "-" if p is None or not inside else f"{p:.1%}",
                verdict_of(label, m, mode) if inside else "-",
            ]
        rows.append(line)
    return pd.DataFrame(rows, index=pd.Index(ROW_ORDER, name="row"), columns=columns)


print(f"greedy evaluation, {TABLE5_STEPS:,} environment steps per run")
display(table5_frame("greedy"))
missing = [f"{NAMES[m]} ({label})" for label, m in CELLS if not by_cell.get((label, m))]
print(
    f"not trained yet: {', '.join(missing)}; {REPRODUCE}"
    if missing
    else "every cell has committed runs"
)

# %% [markdown]
# The same table with sampled actions: each action drawn from the policy, as during training.

# %%
display(table5_frame("sampled"))

# %% [markdown]
# The figure puts the per-seed greedy success of every row on the paper's grids over the
# paper's bars, with the paper-length runs of Section 3 beside them.

# %%
HUE = {
    ROW_ORDER[0]: "from scratch (the paper's cells)",
    ROW_ORDER[1]: "from scratch (the paper's cells)",
    ROW_ORDER[2]: "the paper's learner",
    ROW_ORDER[3]: "curriculum from 10 x 10",
    ROW_ORDER[5]: "goal order fixed",
}
TRAINING = "training"
dots = pd.DataFrame(
    [
        {
            "setting": ROW_GRID[row_of(r)],
            "model": NAMES[r["spec"]["model"]],
            TRAINING: f"{TABLE5_STEPS / 1e6:g}M, {HUE[row_of(r)]}",
            "success_rate": r["evaluations"]["greedy/none"]["success_rate"],
        }
        for r in results
        if row_of(r) in HUE
    ]
    + [
        {
            "setting": r["spec"]["setting"],
            "model": NAMES[r["spec"]["model"]],
            TRAINING: f"{PAPER_STEPS / 1e6:g}M, the paper's learner",
            "success_rate": r["evaluations"]["greedy/none"]["success_rate"],
        }
        for r in results_3m
    ],
    columns=["setting", "model", TRAINING, "success_rate"],
)
if not dots.empty:
    hue_rank = {
        h: i
        for i, h in enumerate(
            [f"{TABLE5_STEPS / 1e6:g}M, {h}" for h in dict.fromkeys(HUE.values())]
            + [f"{PAPER_STEPS / 1e6:g}M, the paper's learner"]
        )
    }
    dots = dots.assign(
        _grid=dots["setting"].map(TABLE5_SETTINGS.index), _hue=dots[TRAINING].map(hue_rank)
    ).sort_values(["_hue", "_grid"])
    paper_df = pd.DataFrame(
        [
            {"setting": n.setting, "model": NAMES[n.model], "success_rate": n.value}
            for n in paper.TABLE_5
        ]
    )
    fig = plots.plot_against_paper(
        dots,
        paper_df,
        x="model",
        y="success_rate",
        hue=TRAINING,
        col="setting",
        order=MODEL_ORDER,
        xlabel="model",
        ylabel="greedy success rate",
        panel_inches=5.2,
    )
    shown = []
    for ax, setting in zip(fig.axes, dict.fromkeys(dots["setting"]), strict=False):
        ax.set_ylim(-0.02, 1.05)
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        shown += draw_levels(ax, setting)
    legend = fig.legends[0]  # the library's legend, with the levels added to it
    handles, title = list(legend.legend_handles), legend.get_title().get_text()
    labels = [t.get_text() for t in legend.get_texts()]
    legend.remove()
    extra = level_handles(shown)
    fig.legend(
        handles=handles + extra,
        labels=labels + [h.get_label() for h in extra],
        loc="outside right center",
        frameon=False,
        title=title,
    )
    plots.wrap_xticklabels(fig, width=13)
    plt.show()

# %% [markdown]
# **Figure 4.** Table 5 beside the paper: the paper's success rates (grey bars) and ours, one
# dot per seed (greedy evaluation, 2,000 episodes), coloured by how the run was trained, on
# the $10 \times 10$ (left) and $15 \times 15$ (right) grids; the dotted line is the random
# policy, the dashed one the scripted no-communication team. The forced variant is left out:
# the paper reports no number for it.

# %%
scratch = [(s, m, cell_row(SCRATCH[s], m)) for s in TABLE5_SETTINGS for m in TABLE5_MODELS]
measured = [(s, m, r) for s, m, r in scratch if r is not None]
if measured:
    display(
        Markdown(
            f"From scratch, at {TABLE5_STEPS / 1e6:g}M steps with the corrected learner, the "
            f"paper's cells read: "
            + "; ".join(
                f"{SHORT[m]} on {s.split()[0]} {r['mean']:.1%} greedy ({r['n_seeds']} of "
                f"{SEEDS} seeds; the paper {PAPER[(s, m)]:.1%}, {verdict_of(SCRATCH[s], m)})"
                for s, m, r in measured
            )
            + f". The random policy succeeds in {random_level[s10]:.1%} and "
            f"{random_level[s15]:.1%} of episodes on the two grids, the scripted silent team in "
            f"{ref(s10, 'scripted_nocomm'):.1%} and {ref(s15, 'scripted_nocomm'):.1%}. "
            f"{len(missing)} of {len(CELLS)} cells of Table 5 have no committed run yet."
        )
    )
else:
    print(f"no cell of the paper's grids trained yet: {REPRODUCE}")

# %% [markdown]
# ## 6. Do the messages matter?
#
# A talking team that succeeds may succeed without its messages. Two ablations ask whether
# the receiver uses them: `shuffle` replaces every received message by the message sent, at
# the same step, in *another* episode (the channel keeps its statistics but loses everything
# about this episode), and `zero` replaces it by the all-zero message. Each is evaluated with
# sampled actions and with greedy actions and sampled messages (`greedy-actions`: a greedy
# message is constant, so a fully greedy team cannot show what its messages do). A seed
# "formed a protocol" when the shuffle costs it at least `report.PROTOCOL_DROP` of sampled
# success.
#
# Silence is a possible answer only if the measurement could have found the opposite. The
# forced row is the check: there a team whose messages carried nothing could not succeed, so
# if its talking models succeed, the ablations must find a large loss.

# %%
talk_runs = [r for r in results if talks(r["spec"]["model"])]
ABLATIONS = [
    ("greedy-actions", "none"),
    ("greedy-actions", "shuffle"),
    ("greedy-actions", "zero"),
    ("sampled", "none"),
    ("sampled", "shuffle"),
    ("sampled", "zero"),
]
COLUMN = {
    ("greedy-actions", "none"): "greedy actions",
    ("greedy-actions", "shuffle"): "greedy actions, shuffled",
    ("greedy-actions", "zero"): "greedy actions, zeroed",
    ("sampled", "none"): "sampled",
    ("sampled", "shuffle"): "sampled, shuffled",
    ("sampled", "zero"): "sampled, zeroed",
}


def formed(label: str, model: str) -> tuple[int, int]:
    """How many of a cell's seeds formed a protocol (``report.extra_rows``), of how many."""
    setting, scheme = ROW_KEY[label].setting, ROW_KEY[label].scheme
    row = find_row(
        report_extras["greedy"],
        table="5",
        setting=setting,
        model=model,
        scheme=scheme,
        metric="formed_protocol",
        condition=condition_of(label),
    )
    return (0, 0) if row is None else (int(sum(row["per_seed"])), row["n_seeds"])


talk_cells = [(label, m) for label, m in CELLS if talks(m) and (label, m) in by_cell]
forced_label = ROW_LABELS[table5_row(FORCED)]
forced_runs = [r for r in talk_runs if row_of(r) == forced_label]
n_forced = sum(planned[(forced_label, m)] for m in TABLE5_MODELS if talks(m))
k_formed = sum(formed(*c)[0] for c in talk_cells if c[0] != forced_label)
n_formed = sum(formed(*c)[1] for c in talk_cells if c[0] != forced_label)


def forced_words() -> str:
    """The forced row in a few sentences: each model's success there, against the silent
    team's; what shuffling the messages costs each talking model; and whether the shuffle found
    a message that matters (the positive control of every "messages carry nothing" reading in
    this chapter)."""

    def mean(runs, condition):
        return float(np.mean([r["evaluations"][condition]["success_rate"] for r in runs]))

    cells = {m: by_cell.get((forced_label, m), []) for m in TABLE5_MODELS}
    talking = [m for m in TABLE5_MODELS if talks(m) and cells[m]]
    if not talking:
        return (
            f"The forced row, where a message is the only way to learn the goal and which "
            f"would show that these ablations can detect a message that matters, has none "
            f"of its {n_forced} talking runs committed yet; until it has, small ablation "
            f"effects show only that the ablations found no use of the messages, not that "
            f"the messages carry nothing."
        )
    greedy_key = {m: "greedy-actions/none" if talks(m) else "greedy/none" for m in TABLE5_MODELS}
    success = [
        f"{mean(runs, 'sampled/none'):.1%} sampled and "
        f"{mean(runs, greedy_key[m]):.1%} with greedy actions ({SHORT[m]}, {len(runs)} of "
        f"{planned[(forced_label, m)]} seeds)"
        for m, runs in cells.items()
        if runs
    ]
    shuffled = {
        m: 100 * (mean(cells[m], "sampled/shuffle") - mean(cells[m], "sampled/none"))
        for m in talking
    }
    found = [m for m in talking if 2 * formed(forced_label, m)[0] > formed(forced_label, m)[1]]
    silent = mean(cells["nocomm"], "sampled/none") if cells["nocomm"] else None
    over = (
        ""
        if silent is None
        else "; against the silent team, sampled success differs by "
        + ", ".join(
            f"{round(100 * (mean(cells[m], 'sampled/none') - silent), 1) + 0.0:+.1f} points "
            f"({SHORT[m]})"
            for m in talking
        )
    )
    verdict = (
        f"So the shuffle finds a message that matters where one is used (most seeds of "
        f"{' and '.join(SHORT[m] for m in found)}), and its small effects elsewhere mean the "
        f"messages there are not used."
        if found
        else f"Within Table 5's {TABLE5_STEPS / 1e6:g}M steps no talking model learned to talk even "
        f"where it must, so this row cannot show that the ablations would detect a message that "
        f"matters; Chapter 8's positive controls (a scripted announcer, and a channel that "
        f"passes the receiver's gradient to the sender) show that they do."
    )
    return (
        "In the forced row, where a message is the only way to learn the goal, success is "
        + "; ".join(success)
        + over
        + ". Shuffling the messages changes sampled success by "
        + ", ".join(f"{round(v, 1) + 0.0:+.1f} points ({SHORT[m]})" for m, v in shuffled.items())
        + ", and "
        + ", ".join(
            f"{formed(forced_label, m)[0]} of {formed(forced_label, m)[1]} {SHORT[m]} seeds"
            for m in talking
        )
        + " formed a protocol. "
        + verdict
    )


if talk_runs:
    ev_talk = evaluations_frame(talk_runs)
    ev_talk["row"] = ev_talk["run_id"].map({r["run_id"]: row_of(r) for r in talk_runs})
    ev_talk["condition"] = list(zip(ev_talk["mode"], ev_talk["ablate"], strict=True))
    heard = ev_talk[ev_talk["condition"].isin(ABLATIONS)].pivot_table(
        index=["row", "model"], columns="condition", values="success_rate", aggfunc="mean"
    )
    heard = heard.reindex(columns=ABLATIONS).rename(columns=COLUMN)
    heard.columns = list(heard.columns)
    heard = heard.reindex(talk_cells)
    heard["seeds"] = [len(by_cell[c]) for c in talk_cells]
    heard["formed a protocol"] = [f"{formed(*c)[0]} of {formed(*c)[1]}" for c in talk_cells]
    heard.index = pd.MultiIndex.from_tuples(
        [(label, NAMES[m]) for label, m in talk_cells], names=["row", "model"]
    )
    display(pct(heard, list(COLUMN.values())))
else:
    print(f"no talking model's Table 5 run is committed yet: {REPRODUCE}")

# %% [markdown]
# Each entry is the mean over the cell's seeds (2,000 episodes per seed and condition). The
# figure shows the change each ablation makes, seed by seed.

# %%
if talk_runs:
    plain = ev_talk[ev_talk["ablate"] == "none"].set_index(["run_id", "mode"])["success_rate"]
    effect = ev_talk[ev_talk["ablate"] != "none"].copy()
    effect["change (points)"] = 100 * (
        effect["success_rate"].to_numpy()
        - plain.loc[list(zip(effect["run_id"], effect["mode"], strict=True))].to_numpy()
    )
    effect["ablation"] = effect["condition"].map(COLUMN)
    effect = effect.assign(
        model=effect["model"].map(NAMES),
        _m=effect["model"].map(plots.MODEL_ORDER.index),
        _row=effect["row"].map(ROW_ORDER.index),
        _abl=effect["condition"].map(ABLATIONS.index),
    )
    effect = effect.sort_values(["_m", "_row", "_abl", "seed"])
    ticks = dict(
        zip(
            ROW_ORDER,
            [
                "10 x 10\nfrom scratch",
                "15 x 15\nfrom scratch",
                "10 x 10\npaper's\nlearner",
                "15 x 15\ncurriculum",
                "10 x 10\nforced",
                "10 x 10\norder fixed",
            ],
            strict=True,
        )
    )
    effect["row"] = effect["row"].map(ticks)
    fig = plots.plot_seed_results(
        effect,
        x="row",
        y="change (points)",
        hue="ablation",
        col="model",
        percent=False,
        references={
            NAMES[m]: [(-100 * PROTOCOL_DROP, "formed-protocol threshold")] for m in TABLE5_MODELS
        },
        xlabel="Table 5 row",
        ylabel="change in success (points)",
        panel_inches=7.0,
        references_in_legend=True,
    )
    plt.show()

# %% [markdown]
# **Figure 5.** What the message ablations cost each talking model, per Table 5 row: the
# success rate with the received messages shuffled across episodes or zeroed, minus the
# success without ablation, in points, under greedy actions with sampled messages and under
# sampled actions; one dot per seed, diamonds the mean with a 95% CI over seeds (Student-t).
# The dashed line marks the formed-protocol threshold `report.PROTOCOL_DROP`, which applies
# to the sampled, shuffled condition.

# %%
if talk_runs:
    drops = effect.assign(row=effect["run_id"].map({r["run_id"]: row_of(r) for r in talk_runs}))
    drops = drops.groupby(["row", "model", "ablation"])["change (points)"].mean()
    forced_drops = drops[drops.index.get_level_values("row") == forced_label]
    free = drops.drop(forced_drops.index)
    control = forced_words()
    display(
        Markdown(
            f"Outside the forced row (talking-model cells: "
            f"{len(free.index.droplevel('ablation').unique())}), the mean change an ablation makes "
            f"ranges from "
            f"{free.min():+.1f} to {free.max():+.1f} points, and {k_formed} of {n_formed} seeds "
            f"formed a protocol (a loss of {100 * PROTOCOL_DROP:.0f} points or more of sampled "
            f"success when the messages are shuffled). " + control
        )
        if len(free)
        else Markdown(control)
    )

# %% [markdown]
# ## 7. Wall-clock
#
# Each run trains in one process with one torch thread on the CPU, two runs side by side
# (`--jobs 2`), so a run's time includes sharing the machine with its neighbour. The cost per
# environment step differs by model: Intention Communication evaluates the policy head
# $H + 1 = 4$ times and the attention once per agent and step.

# %%
wall_runs = [(row_of(r), r) for r in results] + [
    (f"{PAPER_STEPS / 1e6:g}M, the paper's learner, {r['spec']['setting'].split()[0]}", r)
    for r in results_3m
]
if wall_runs:
    wall = pd.DataFrame(
        [
            {
                "row": label,
                "model": NAMES[r["spec"]["model"]],
                "env_steps": r["env_steps"],
                "train_wall_s": r["train_wall_s"],
                "run_wall_s": r.get("run_wall_s", r["train_wall_s"]),
                "env_steps_per_s": r["env_steps"] / r["train_wall_s"],
            }
            for label, r in wall_runs
        ]
    )
    rows_order = ROW_ORDER + list(dict.fromkeys(w for w in wall["row"] if w not in ROW_ORDER))
    per_cell = wall.groupby(["row", "model"]).agg(
        runs=("env_steps", "size"),
        **{
            "train wall per run (min)": ("train_wall_s", "mean"),
            "env steps per second": ("env_steps_per_s", "mean"),
        },
    )
    per_cell["train wall per run (min)"] /= 60
    per_cell = per_cell.reindex(
        [(row, m) for row in rows_order for m in MODEL_ORDER if (row, m) in per_cell.index]
    )
    display(per_cell.round(1))
    at_length = wall[wall["row"].isin(ROW_ORDER)]  # Table 5's runs, all of Table 5's length
    per_model = (
        at_length.groupby("model")["env_steps_per_s"]
        .mean()
        .reindex([m for m in MODEL_ORDER if m in set(at_length["model"])])
    )
    total = wall["run_wall_s"].sum()
    nocomm_speed = per_model.get(NAMES["nocomm"], np.nan)
    speed_text = (
        (
            f"Mean environment steps per second of training over the {len(at_length)} committed "
            f"runs of Table 5's length: "
            + ", ".join(f"{m} {v:,.0f}" for m, v in per_model.items())
            + (
                " (time per step relative to no-comm: "
                + ", ".join(f"{m} {nocomm_speed / v:.1f}x" for m, v in per_model.items())
                + ")"
                if not np.isnan(nocomm_speed)
                else ""
            )
            + f". At that speed one {TABLE5_STEPS / 1e6:g}M-step run takes "
            + ", ".join(f"{TABLE5_STEPS / v / 60:.0f} min ({m})" for m, v in per_model.items())
            + ". "
        )
        if len(per_model)
        else "No run of Table 5's length is committed yet. "
    )
    display(
        Markdown(
            speed_text + f"All {len(wall)} committed runs of this chapter took "
            f"{total / 3600:.1f} h of single-thread time ({total / 2 / 3600:.1f} h on 2 cores), "
            f"evaluations included."
        )
    )

# %% [markdown]
# ## What we found


# %%
def other_verdicts(model: str, setting: str) -> list[tuple[str, str]]:
    """The verdicts of the paper's number for (setting, model) under the rows that train
    otherwise than from scratch with the corrected learner: (condition, verdict), measured
    rows only. A 12M row's condition carries its sampled success beside the random policy's,
    so that a match by agents that barely left the random level reads as one."""
    p = PAPER[(setting, model)]
    out = []
    for label in ROW_ORDER:
        if (
            ROW_GRID[label] != setting
            or label == SCRATCH[setting]
            or model not in ROW_MODELS[label]
        ):
            continue
        r, sampled = cell_row(label, model), cell_row(label, model, "sampled")
        if r is None:
            continue
        name = f"{label.split(', ', 1)[1]} at {TABLE5_STEPS / 1e6:g}M steps"
        if sampled is not None:
            name += (
                f", where its agents succeed in {sampled['mean']:.1%} of episodes with "
                f"sampled actions against the random policy's {random_level[setting]:.1%}"
            )
        out.append((name, compare(r, p, sampled, random_level[setting])))
    if row_3m(setting, model) is not None:  # no verdict where those runs never took off
        out.append(
            (f"the paper's learner at {PAPER_STEPS / 1e6:g}M steps", verdict_3m(setting, model))
        )
    return out


def status(model: str, setting: str) -> str:
    """Where the paper's number for (setting, model) stands: the verdict of the cell trained
    from scratch (with our number, seeds and convergence), and the other rows that match the
    paper where that cell does not."""
    row = cell_row(SCRATCH[setting], model)
    if row is None:
        return f"not yet measured (0 of {SEEDS} seeds)"
    under = [name for name, v in other_verdicts(model, setting) if v == "reproduced"]
    only = (
        f"; reproduced only under {' and '.join(under)}"
        if under and row["verdict"] != "reproduced"
        else ""
    )
    ours = (
        f"ours {row['mean']:.1%} [{row['ci_low']:.1%}, {row['ci_high']:.1%}] over "
        f"{row['n_seeds']} of {SEEDS} seeds"
    )
    return f"{verdict_of(SCRATCH[setting], model)} ({ours}{only})"


def to_90(model: str, setting: str) -> tuple[float, int, int]:
    """Median steps to 90% training success of a paper cell's runs, runs reaching it, runs."""
    if not results:
        return np.nan, 0, 0
    frame = reach[0.9]
    steps = frame[(frame["row"] == SCRATCH[setting]) & (frame["model"] == NAMES[model])]["steps"]
    return (
        float(steps.median()) if steps.notna().any() else np.nan,
        int(steps.notna().sum()),
        len(steps),
    )


efficiency = {s: {m: to_90(m, s) for m in TABLE5_MODELS} for s in TABLE5_SETTINGS}
compared = [s for s in TABLE5_SETTINGS if all(efficiency[s][m][2] for m in TABLE5_MODELS)]
ic_first = [
    s for s in compared if efficiency[s]["ic"][0] <= min(efficiency[s][m][0] for m in TABLE5_MODELS)
]
fewest = min((efficiency[s][m][2] for s in compared for m in TABLE5_MODELS), default=0)
efficiency_verdict = (
    f"not yet measured ({len(by_cell.get((SCRATCH[s10], 'ic'), []))} of {SEEDS} seeds of "
    f"Intention Communication on 10 x 10)"
    if not compared
    else ("reproduced" if len(ic_first) == len(compared) else "not reproduced")
    + (f" so far ({fewest} of {SEEDS} seeds in the least-trained cell)" if fewest < SEEDS else "")
)
efficiency_numbers = "; ".join(
    f"on {s.split()[0]}, "
    + ", ".join(
        f"{SHORT[m]} {v / 1e6:.2f}M ({k} of {n} runs)" if k else f"{SHORT[m]} never ({n} runs)"
        for m, (v, k, n) in efficiency[s].items()
        if n
    )
    for s in TABLE5_SETTINGS
    if any(efficiency[s][m][2] for m in TABLE5_MODELS)
)
findings = [
    f"The paper's {PAPER[(s10, 'nocomm')]:.1%} for the silent baseline is "
    f"{status('nocomm', s10)} on $10 \\times 10$ and {status('nocomm', s15)} on "
    f"$15 \\times 15$; a scripted team that never communicates solves "
    f"{ref(s10, 'scripted_nocomm'):.1%} and {ref(s15, 'scripted_nocomm'):.1%} of the episodes, "
    f"and at the paper's {PAPER_STEPS / 1e6:g}M steps every model, talking or not, is within "
    f"{100 * gap_3m:.1f} points of the random policy.",
    f"LDC's {PAPER[(s10, 'ldc')]:.1%} and {PAPER[(s15, 'ldc')]:.1%} are {status('ldc', s10)} "
    f"on $10 \\times 10$ and {status('ldc', s15)} on $15 \\times 15$.",
    f"Intention Communication's {PAPER[(s10, 'ic')]:.1%} and {PAPER[(s15, 'ic')]:.1%} are "
    f"{status('ic', s10)} on $10 \\times 10$ and {status('ic', s15)} on $15 \\times 15$.",
    f"That Intention Communication is the more sample-efficient model is {efficiency_verdict}: "
    f"the median environment steps to 90% training success from scratch are "
    f"{efficiency_numbers or 'not measured, no run committed'}.",
    f"Of the talking seeds outside the forced row, {k_formed} of {n_formed} formed a protocol.",
    forced_words(),
]
display(Markdown(" ".join(findings)))

# %% [markdown]
# ## Exercises
#
# **Exercise 1 (by hand, then in code).** Section 1 says that what a channel can buy on this
# task is speed. Put a number on it: with the reward of Chapter 1 (each step costs 0.01, each
# step on a shared goal 0.10 more, success pays 1.0), how much more return per episode does
# the perfect-comm team collect than the scripted no-comm team, on each grid? Compare it with
# what Table 5's no-communication agent (10 x 10, from scratch, seed 0) leaves on the table
# against the scripted no-comm team, with greedy and with sampled actions.

# %%
from plancomm.scripted import ScriptedNoCommPolicy, ScriptedPerfectCommPolicy

g = {}
for setting in TABLE5_SETTINGS:
    g[setting] = {
        name: play_episodes(
            policy, GridConfig(**SETTINGS[setting]), budget.eval_episodes, seed=0
        ).summary()["mean_return"]
        for name, policy in (
            ("no-comm", ScriptedNoCommPolicy(seed=0)),
            ("perfect-comm", ScriptedPerfectCommPolicy()),
        )
    }
    print(
        f"{setting}: mean return {g[setting]}; a perfect channel adds "
        f"{g[setting]['perfect-comm'] - g[setting]['no-comm']:+.3f}"
    )
learned = next(
    r for r in results if r["run_id"] == "table5/nocomm_10x10-PO-vision-2_rolling/seed0"
)["evaluations"]
for mode in ("greedy", "sampled"):
    e = learned[f"{mode}/none"]
    print(
        f"Table 5's no-comm agent, {mode}: success {e['success_rate']:.1%}, "
        f"{e['avg_steps']:.1f} steps, mean return {e['mean_return']:+.3f}, "
        f"{e['mean_return'] - g[s10]['no-comm']:+.3f} against the scripted team"
    )

# %% [markdown]
# <details><summary>Solution</summary>
#
# Both scripted teams succeed in (almost) every episode, so success pays both the same 1.0
# and the difference is in the costs: $\Delta G = 0.01\,\Delta L + 0.10\,\Delta k$, with
# $\Delta L$ the steps saved (a step or two per episode on either grid, Section 1) and
# $\Delta k$ the steps on a shared goal saved (the scripted no-comm team sometimes steps onto
# the goal its teammate already holds before it sees it there). Both together come to one or
# two hundredths of return per episode: that is the whole value of a perfect channel here.
# The learned agent leaves several times more than that on the table. With greedy actions
# each failure is an episode of 200 steps at $-0.01$, about $-2$, against about $+0.85$ for a
# quick success, so a few points of failures cost it about a tenth of return per episode;
# with sampled actions it almost never fails but takes about twice the scripted team's steps
# to finish, which costs about as much. What the learner has not learned of the search is
# worth far more than any message.
#
# </details>
#
# **Exercise 2 (greedy against sampled).** Table 5's agents succeed more often with sampled
# actions than with greedy ones (the two tables of Section 5). A greedy policy is the more
# confident one; why does it fail more? Load Table 5's no-communication agent (10 x 10, from
# scratch, seed 0), play the budget's evaluation episodes (`budget.agent_eval_episodes`) greedy
# and as many sampled, and look at how the failures
# end: how many cells each agent visits in the last 50 steps of a failed episode, and whether
# both agents stand on the same goal.

# %%
from plancomm.runio import load_run

ex_agent, ex_cfg = load_run(root / "table5/nocomm_10x10-PO-vision-2_rolling/seed0")
for greedy in (True, False):
    tr = play_episodes(
        ex_agent, ex_cfg, budget.agent_eval_episodes, seed=1, greedy=greedy, record=("positions",)
    )
    failed = ~tr.success
    last = tr.dense("positions")[failed, -50:]  # (failures, 50, agent, (row, col))
    cells = np.array([[len({tuple(p) for p in ep[:, a]}) for a in (0, 1)] for ep in last])
    on = (last[:, -1, :, None, :] == tr.goals[failed][:, None, :, :]).all(-1)
    print(
        "greedy" if greedy else "sampled",
        f"success {tr.success_rate:.1%},",
        f"failures {int(failed.sum())}",
        *(
            [
                f"failed agents in at most 2 cells {(cells <= 2).mean():.0%}, both on one goal "
                f"{(on[:, 0] & on[:, 1]).any(-1).mean():.0%}"
            ]
            if failed.any()
            else []
        ),
    )

# %% [markdown]
# <details><summary>Solution</summary>
#
# Greedy failures are mostly loops, not collisions. The agent sees only its $5 \times 5$
# window and the last four frames, and a greedy policy maps the same input to the same action
# every time. Where no goal is in view, the argmax action can walk the agent into a wall and
# keep it there, or step it back and forth between two cells; the four-frame stack then
# repeats, and so does the action, until the 200 steps run out. Sampling leaves such a loop by
# chance within a few steps, which is why the sampled agent almost always finishes. The
# measurement shows most failed greedy agents confined to one or two cells over their last 50
# steps (a few still wander), and almost no failure with both agents on one goal: the agents
# do not fight over a goal, they stop searching. The paper's 0.0% for its baseline, below the
# random policy's level (Chapter 1), is what greedy evaluation of a policy that has not
# learned the search at all looks like; Section 3's greedy scores below the random level are
# the same effect.
#
# </details>
#
# **Exercise 3 (what a verdict says).** At the paper's 3M steps (Section 3) the
# no-communication cells get no verdict, yet their greedy success matches the paper's 0.0% on
# both grids, and `report.verdict` alone would call them *reproduced*. Would such a match
# support the paper's reading, that the task needs communication? Answer from three numbers
# this chapter computes.

# %%
print(t3.xs(NAMES["nocomm"], level="model"))
print(
    "report.verdict alone:",
    {s: compare(row_3m(s, "nocomm"), PAPER[(s, "nocomm")]) for s in TABLE5_SETTINGS},
)
print("scripted no-comm:", {s: f"{ref(s, 'scripted_nocomm'):.1%}" for s in TABLE5_SETTINGS})
print(
    "Table 5, from scratch:", {s: ci_text(cell_row(SCRATCH[s], "nocomm")) for s in TABLE5_SETTINGS}
)

# %% [markdown]
# <details><summary>Solution</summary>
#
# No. The verdict compares success rates, and a success rate near zero is what any learner
# that has not left the random level scores under greedy evaluation: the LDC and Intention
# Communication runs at 3M score as little, and would be *not reproduced* only because the
# paper's numbers for them are high; that is why cells that never took off get no verdict. The three numbers: the scripted no-comm team's
# success (the task can be solved without a word), the 3M no-comm cell's sampled success
# beside the random policy's (the learner has learned nothing, so its near-zero greedy score
# says nothing about communication), and the success of Table 5's no-comm agent trained from
# scratch with the corrected learner for Table 5's length (the same agent without any channel
# learns the task). A *reproduced* verdict is a statement about two numbers agreeing, not
# about the reason the paper gives for its number.
#
# </details>
