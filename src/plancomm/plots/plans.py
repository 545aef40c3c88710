"""Chapter 09's figures, one colour per model: greedy success while each seed trained, one panel
per task and grid; environment steps each seed took to solve against the grid's side, with the
seeds that never solved drawn at their step cap (open markers) so that a missing point is never
mistaken for a fast one; and what a held-out decoder reads from each seed's messages, beside
guessing."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import EngFormatter, LogLocator, NullFormatter, PercentFormatter

from ..stats import mean_ci
from .levels import add_to_legend, draw_levels, level_handles
from .style import MODEL_COLORS

#: How far apart the arms' points sit around their grid (in grid units).
_SPREAD = 0.2


def _arms_runs(runs: pd.DataFrame, arms: Sequence[str], what: str) -> pd.DataFrame:
    """The rows of ``arms`` (each a model of :data:`MODEL_COLORS`), ValueError naming an arm
    without a colour or, when none is left, ``what`` was missing."""
    missing = [a for a in arms if a not in MODEL_COLORS]
    if missing:
        raise ValueError(f"arms {missing} have no model colour: choose from {list(MODEL_COLORS)}")
    runs = runs[runs["arm"].isin(arms)]
    if runs.empty:
        raise ValueError(f"no {what} of the arms {list(arms)} to draw")
    return runs


def _panels(n: int, width: float, height: float = 3.4, sharey: bool = False) -> list[Axes]:
    """One row of ``n`` panels, ``width`` inches each, room on the right for the legend."""
    _, axes = plt.subplots(
        1,
        n,
        figsize=(width * n + 2.3, height),
        squeeze=False,
        sharey=sharey,
        layout="constrained",
    )
    return list(axes[0])


def _arm_groups(runs: pd.DataFrame, arms: Sequence[str]):
    """Each arm's rows of ``runs`` that has some, with how far its points sit from their grid
    (so that the arms stand side by side)."""
    for k, arm in enumerate(arms):
        mine = runs[runs["arm"] == arm]
        if not mine.empty:
            yield arm, mine, _SPREAD * (k - (len(arms) - 1) / 2)


def _grid_axis(ax: Axes, grids: Sequence[int], task: str) -> None:
    """The grid's side as the x axis of a task's panel."""
    grids = sorted(grids)
    ax.set_xticks(grids, [f"{g} x {g}" for g in grids])
    ax.set_xlim(min(grids) - 0.5, max(grids) + 0.5)
    ax.set_xlabel("grid")
    ax.set_title(task, fontsize="medium")


def _arm_legend(ax: Axes, arms: Sequence[str], names: Mapping[str, str], extra, label: str):
    """The arms' colours (with a marker) and one more entry, beside ``ax``."""
    handles = [Line2D([], [], color=MODEL_COLORS[a], marker="o", lw=1.2) for a in arms]
    add_to_legend(ax, [*handles, extra], [*(names[a] for a in arms), label])


def plot_solve_curves(
    curves: pd.DataFrame,
    arms: Sequence[str],
    names: Mapping[str, str],
    random_level: Mapping[str, float],
) -> Figure:
    """Greedy success checked while each seed of ``arms`` trained (``curves``:
    :func:`plancomm.plans.solve_curves`), one panel per setting (a task and grid), one line per
    seed, and the random policy's level there (``random_level`` by setting:
    :func:`plancomm.plans.random_levels`)."""
    curves = _arms_runs(curves, arms, "curves")
    panels = list(curves[["task", "grid", "setting"]].drop_duplicates().itertuples(index=False))
    axes = _panels(len(panels), 3.6, 3.2, sharey=True)
    for ax, (task, grid, setting) in zip(axes, panels, strict=True):
        sub = curves[curves["setting"] == setting]
        for (arm, _), run in sub.groupby(["arm", "seed"]):
            ax.plot(run["env_steps"], run["greedy"], color=MODEL_COLORS[arm], lw=0.9)
        ax.set_title(f"{task} {grid} x {grid}", fontsize="medium")
        ax.set_xlabel("environment steps")
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        draw_levels(ax, {"random policy": random_level[setting]}, legend=False)
    axes[0].set_ylabel("greedy success (500 episodes)")
    handles = [Line2D([], [], color=MODEL_COLORS[a], lw=1.5) for a in arms]
    add_to_legend(
        axes[-1],
        handles + level_handles(["random policy"]),
        [names[a] for a in arms] + ["random policy"],
    )
    return axes[0].figure


def plot_steps_to_solve(
    runs: pd.DataFrame, arms: Sequence[str], names: Mapping[str, str], title: str | None = None
) -> Figure:
    """Per seed of each arm in ``arms`` (each also a model of :data:`MODEL_COLORS`), the steps
    to solve (``solve_steps``) against the grid (``grid``), one panel per ``task``; a seed that
    never solved sits at its ``cap`` as an open marker; the median of the solved seeds is joined
    across grids, and each group says how many of its seeds solved ("2/5"). ``runs`` is
    :func:`plancomm.plans.runs_frame`'s table; ``names`` the legend's name of each arm."""
    runs = _arms_runs(runs, arms, "runs")
    tasks = sorted(runs["task"].unique())
    axes = _panels(len(tasks), 4.2)
    for ax, task in zip(axes, tasks, strict=True):
        sub = runs[runs["task"] == task]
        for arm, mine, shift in _arm_groups(sub, arms):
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
        _grid_axis(ax, sub["grid"].unique(), task)
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(EngFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.margins(y=0.15)
    axes[0].set_ylabel("environment steps to 90% greedy success")
    never = Line2D([], [], color="0.3", marker="o", mfc="none", lw=0)
    _arm_legend(axes[-1], arms, names, never, "never solved: drawn at its step cap")
    if title:
        axes[0].figure.suptitle(title)
    return axes[0].figure


def plot_decoding(
    runs: pd.DataFrame, arms: Sequence[str], names: Mapping[str, str], title: str | None = None
) -> Figure:
    """What the messages say, per seed of each arm in ``arms`` (each a model of
    :data:`MODEL_COLORS`): the held-out decoder's accuracy (``decoded``) against the grid, one
    panel per ``task``, the arm's mean joined across grids, and beside each group a grey bar at
    guessing the commonest answer (``decoded_majority``), the level a message that says nothing
    reaches. ``runs`` is :func:`plancomm.plans.runs_frame`'s table (runs without a decoder's
    score are left out); ``names`` the legend's name of each arm."""
    runs = _arms_runs(runs[runs["decoded"].notna()], arms, "decoded runs")
    tasks = sorted(runs["task"].unique())
    axes = _panels(len(tasks), 4.2, sharey=True)
    for ax, task in zip(axes, tasks, strict=True):
        sub = runs[runs["task"] == task]
        for arm, mine, shift in _arm_groups(sub, arms):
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
        _grid_axis(ax, sub["grid"].unique(), task)
        ax.set_ylim(0, 1.02)
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
    axes[0].set_ylabel("held-out decoding accuracy")
    guess = Line2D([], [], color="0.45", lw=2.5)
    _arm_legend(axes[-1], arms, names, guess, "guessing the commonest answer")
    if title:
        axes[0].figure.suptitle(title)
    return axes[0].figure


def plot_deadline_scores(
    runs: pd.DataFrame,
    arms: Sequence[str],
    names: Mapping[str, str],
    references: Mapping[int, Mapping[str, float]],
) -> Figure:
    """The intention task's deciding score (greedy success at the deadline,
    ``deadline_greedy``) of each seed of ``arms`` (models of :data:`MODEL_COLORS`), with each
    arm's mean and 95% t-interval, one panel per grid, beside the scripted teams of
    ``references`` (grid -> {"convention": y, "announcer": y}): the team that never talks and
    the one that announces its goal."""
    runs = _arms_runs(runs[runs["task"] == "intention"], arms, "intention runs")
    grids = sorted(runs["grid"].unique())
    axes = _panels(len(grids), 3.4, sharey=True)
    kinds = {"convention (never talks)": "scripted team", "announcer": "talking scripted team"}
    for ax, grid in zip(axes, grids, strict=True):
        sub = runs[runs["grid"] == grid]
        for k, arm in enumerate(arms):
            y = sub.loc[sub["arm"] == arm, "deadline_greedy"].to_numpy(dtype=float)
            if not y.size:
                continue
            colour = MODEL_COLORS[arm]
            ax.scatter([k - 0.12] * y.size, y, color=colour, s=20, alpha=0.6)
            ci = mean_ci(y)
            err = [[ci.estimate - ci.low], [ci.high - ci.estimate]] if y.size > 1 else None
            ax.errorbar(k + 0.12, ci.estimate, yerr=err, color=colour, marker="D", capsize=3)
        levels = references[grid]
        draw_levels(
            ax,
            {"convention (never talks)": levels["convention"], "announcer": levels["announcer"]},
            legend=False,
            kinds=kinds,
        )
        ax.set_xticks(range(len(arms)), list(arms))
        ax.set_xlim(-0.6, len(arms) - 0.4)
        ax.yaxis.set_major_formatter(PercentFormatter(1.0, decimals=0))
        ax.set_xlabel("arm")
        ax.set_title(f"intention {grid} x {grid}", fontsize="medium")
    axes[0].set_ylabel("greedy success at the deadline")
    handles = [Line2D([], [], color=MODEL_COLORS[a], marker="D", lw=0) for a in arms]
    add_to_legend(
        axes[-1],
        handles + level_handles(list(kinds), kinds),
        [names[a] for a in arms] + list(kinds),
    )
    return axes[0].figure
