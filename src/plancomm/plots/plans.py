"""Chapter 09's figures, one panel per task and one colour per model: environment steps each
seed took to solve against the grid's side, with the seeds that never solved drawn at their
step cap (open markers) so that a missing point is never mistaken for a fast one; and what a
held-out decoder reads from each seed's messages, beside guessing."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import EngFormatter, LogLocator, NullFormatter, PercentFormatter

from .style import MODEL_COLORS

#: How far apart the arms' points sit around their grid (in grid units).
_SPREAD = 0.2


def plot_steps_to_solve(
    runs: pd.DataFrame, arms: Sequence[str], names: Mapping[str, str], title: str | None = None
) -> Figure:
    """Per seed of each arm in ``arms`` (each also a model of :data:`MODEL_COLORS`), the steps
    to solve (``solve_steps``) against the grid (``grid``), one panel per ``task``; a seed that
    never solved sits at its ``cap`` as an open marker; the median of the solved seeds is joined
    across grids, and each group says how many of its seeds solved ("2/5"). ``runs`` is :func:`plancomm.plans.runs_frame`'s table; ``names`` the legend's
    name of each arm."""
    missing = [a for a in arms if a not in MODEL_COLORS]
    if missing:
        raise ValueError(f"arms {missing} have no model colour: choose from {list(MODEL_COLORS)}")
    runs = runs[runs["arm"].isin(arms)]
    if runs.empty:
        raise ValueError(f"no runs of the arms {list(arms)} to draw")
    tasks = sorted(runs["task"].unique())
    fig, axes = plt.subplots(
        1, len(tasks), figsize=(4.2 * len(tasks) + 2.2, 3.4), squeeze=False, layout="constrained"
    )
    for ax, task in zip(axes[0], tasks, strict=True):
        sub = runs[runs["task"] == task]
        for k, arm in enumerate(arms):
            mine = sub[sub["arm"] == arm]
            if mine.empty:
                continue
            shift = _SPREAD * (k - (len(arms) - 1) / 2)
            x = mine["grid"].to_numpy(dtype=float) + shift
            solved = mine["solve_steps"].notna().to_numpy()
            colour = MODEL_COLORS[arm]
            ax.scatter(x[solved], mine["solve_steps"][solved], color=colour, s=22, zorder=3)
            ax.scatter(x[~solved], mine["cap"][~solved], facecolors="none", edgecolors=colour, s=26)
            medians = mine[solved].groupby("grid")["solve_steps"].median()
            ax.plot(medians.index + shift, medians.to_numpy(), color=colour, lw=1.2)
            for grid, g in mine.groupby("grid"):  # seeds overlap: say how many solved
                unsolved = g["solve_steps"].isna().any()
                top = g["cap"].max() if unsolved else g["solve_steps"].max()
                ax.annotate(
                    f"{int(g['solve_steps'].notna().sum())}/{len(g)}",
                    (grid + shift, top),
                    xytext=(0, 6),
                    textcoords="offset points",
                    ha="center",
                    fontsize="x-small",
                    color=colour,
                )
        grids = sorted(sub["grid"].unique())
        ax.set_xticks(grids, [f"{g} x {g}" for g in grids])
        ax.set_xlim(min(grids) - 0.5, max(grids) + 0.5)
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(EngFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.margins(y=0.15)
        ax.set_xlabel("grid")
        ax.set_title(task, fontsize="medium")
    axes[0][0].set_ylabel("environment steps to 90% greedy success")
    handles = [Line2D([], [], color=MODEL_COLORS[a], marker="o", lw=1.2) for a in arms]
    handles.append(Line2D([], [], color="0.3", marker="o", mfc="none", lw=0))
    axes[0][-1].legend(
        handles,
        [names[a] for a in arms] + ["never solved: drawn at its step cap"],
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
        frameon=False,
    )
    if title:
        fig.suptitle(title)
    return fig


def plot_decoding(
    runs: pd.DataFrame, arms: Sequence[str], names: Mapping[str, str], title: str | None = None
) -> Figure:
    """What the messages say, per seed of each arm in ``arms`` (each a model of
    :data:`MODEL_COLORS`): the held-out decoder's accuracy (``decoded``) against the grid, one
    panel per ``task``, the arm's mean joined across grids, and beside each group a grey bar at
    guessing the commonest answer (``decoded_majority``), the level a message that says nothing
    reaches. ``runs`` is :func:`plancomm.plans.runs_frame`'s table (runs without a decoder's
    score are left out); ``names`` the legend's name of each arm."""
    missing = [a for a in arms if a not in MODEL_COLORS]
    if missing:
        raise ValueError(f"arms {missing} have no model colour: choose from {list(MODEL_COLORS)}")
    runs = runs[runs["arm"].isin(arms) & runs["decoded"].notna()]
    if runs.empty:
        raise ValueError(f"no decoded runs of the arms {list(arms)} to draw")
    tasks = sorted(runs["task"].unique())
    fig, axes = plt.subplots(
        1,
        len(tasks),
        figsize=(4.2 * len(tasks) + 2.2, 3.4),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    for ax, task in zip(axes[0], tasks, strict=True):
        sub = runs[runs["task"] == task]
        for k, arm in enumerate(arms):
            mine = sub[sub["arm"] == arm]
            if mine.empty:
                continue
            shift = _SPREAD * (k - (len(arms) - 1) / 2)
            colour = MODEL_COLORS[arm]
            ax.scatter(mine["grid"] + shift, mine["decoded"], color=colour, s=22, zorder=3)
            means = mine.groupby("grid")[["decoded", "decoded_majority"]].mean()
            ax.plot(means.index + shift, means["decoded"], color=colour, lw=1.2)
            ax.hlines(
                means["decoded_majority"],
                means.index + shift - _SPREAD / 2,
                means.index + shift + _SPREAD / 2,
                color="0.45",
                lw=2.5,
            )
        grids = sorted(sub["grid"].unique())
        ax.set_xticks(grids, [f"{g} x {g}" for g in grids])
        ax.set_xlim(min(grids) - 0.5, max(grids) + 0.5)
        ax.set_ylim(0, 1.02)
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        ax.set_xlabel("grid")
        ax.set_title(task, fontsize="medium")
    axes[0][0].set_ylabel("held-out decoding accuracy")
    handles = [Line2D([], [], color=MODEL_COLORS[a], marker="o", lw=1.2) for a in arms]
    handles.append(Line2D([], [], color="0.45", lw=2.5))
    axes[0][-1].legend(
        handles,
        [names[a] for a in arms] + ["guessing the commonest answer"],
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
        frameon=False,
    )
    if title:
        fig.suptitle(title)
    return fig
