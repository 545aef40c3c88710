"""The figures the book shows. Each function takes data (states, a DataFrame, a table of the
paper's numbers) and returns a matplotlib Figure, or HTML for an animation; none of them trains
or simulates anything.

Figures are made with pyplot, so a notebook shows them when the cell ends (do not also end the
cell with the figure, or it is drawn twice); the animation's figure is kept out of pyplot so
that only the player is shown.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns
from matplotlib import animation
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import EngFormatter, PercentFormatter

from .env.render import AGENT_COLORS, GOAL_COLOR, render_rgb

VisionRange = int | None


def set_style() -> None:
    """The book's look: seaborn's whitegrid theme at notebook scale."""
    sns.set_theme(context="notebook", style="whitegrid")


def _rgb(color: Sequence[int]) -> tuple[float, ...]:
    return tuple(c / 255 for c in color)


def _cell_ticks(grid_size: int) -> list[int]:
    step = 1 if grid_size <= 10 else 2
    return list(range(0, grid_size, step))


def draw_board(
    ax: Axes,
    state: Sequence[int],
    grid_size: int,
    vision_range: VisionRange = None,
    title: str | None = None,
    cell_px: int = 24,
) -> None:
    """Draw ``render_rgb(state, ...)`` on ``ax`` with cells at integer (column, row) positions,
    row 0 at the top as in the environment."""
    image = render_rgb(state, grid_size, vision_range, cell_px=cell_px)
    ax.imshow(image, extent=(-0.5, grid_size - 0.5, grid_size - 0.5, -0.5), interpolation="none")
    ticks = _cell_ticks(grid_size)
    ax.set_xticks(ticks)
    ax.set_yticks(ticks)
    ax.tick_params(labelsize="small", length=0)
    ax.grid(False)
    ax.set_xlabel("column")
    ax.set_ylabel("row")
    if title is not None:
        ax.set_title(title, fontsize="medium")


def board_legend_handles(vision: bool = False) -> list[Any]:
    """Legend entries for boards: the two agents, the goals and (if ``vision``) the windows."""
    handles: list[Any] = [
        Line2D([], [], marker="o", ls="", ms=9, color=_rgb(AGENT_COLORS[0]), label="agent 0"),
        Line2D([], [], marker="o", ls="", ms=9, color=_rgb(AGENT_COLORS[1]), label="agent 1"),
        Patch(color=_rgb(GOAL_COLOR), label="goal"),
    ]
    if vision:
        handles.append(Patch(facecolor="0.85", edgecolor="0.6", label="vision window (tinted)"))
    return handles


def plot_boards(
    states: Sequence[Sequence[int]],
    grid_size: int,
    vision_range: VisionRange | Sequence[VisionRange] = None,
    titles: Sequence[str] | None = None,
    ncols: int | None = None,
    panel_inches: float = 2.4,
    legend: bool = False,
    suptitle: str | None = None,
) -> Figure:
    """Boards side by side, one panel per state (``ncols`` per row, default all in one row).

    ``vision_range`` is one value for every panel or one per panel; ``titles`` one per panel.
    """
    n = len(states)
    if n == 0:
        raise ValueError("plot_boards needs at least one state")
    if isinstance(vision_range, Sequence):
        visions = list(vision_range)
        if len(visions) != n:
            raise ValueError(f"got {len(visions)} vision ranges for {n} states")
    else:
        visions = [vision_range] * n
    if titles is not None and len(titles) != n:
        raise ValueError(f"got {len(titles)} titles for {n} states")
    ncols = n if ncols is None else max(1, min(ncols, n))
    nrows = -(-n // ncols)
    extra = 2.0 if legend else 0.0
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(panel_inches * ncols + extra, panel_inches * nrows + 0.35),
        squeeze=False, layout="constrained",
    )  # fmt: skip
    for i, ax in enumerate(axes.flat):
        if i >= n:
            ax.set_axis_off()
            continue
        title = titles[i] if titles is not None else None
        draw_board(ax, states[i], grid_size, visions[i], title)
    if legend:
        handles = board_legend_handles(vision=any(v is not None for v in visions))
        fig.legend(handles=handles, loc="outside right center", frameon=False)
    if suptitle is not None:
        fig.suptitle(suptitle)
    return fig


def episode_animation_html(
    states: Sequence[Sequence[int]],
    grid_size: int,
    vision_range: VisionRange = None,
    titles: Sequence[str] | None = None,
    max_frames: int | None = None,
    fps: float = 3.0,
    panel_inches: float = 3.4,
) -> str:
    """An episode replayed from its state vectors, as a self-contained JavaScript player
    (``FuncAnimation.to_jshtml``); at most ``max_frames`` frames, one per state."""
    if len(states) == 0:
        raise ValueError("an animation needs at least one state")
    if titles is not None and len(titles) != len(states):
        raise ValueError(f"got {len(titles)} titles for {len(states)} states")
    n = len(states) if max_frames is None else max(1, min(max_frames, len(states)))
    fig = Figure(figsize=(panel_inches, panel_inches + 0.3), layout="constrained")
    ax = fig.subplots()
    draw_board(ax, states[0], grid_size, vision_range, titles[0] if titles else None)
    image = ax.images[0]
    fig.draw_without_rendering()  # lay the figure out once, then freeze it: frames must not
    fig.set_layout_engine("none")  # shift when the title's text changes

    def show(i: int) -> list[Any]:
        image.set_data(render_rgb(states[i], grid_size, vision_range))
        if titles is not None:
            ax.set_title(titles[i], fontsize="medium")
        return [image]

    anim = animation.FuncAnimation(fig, show, frames=n, interval=1000 / fps, blit=False)
    return anim.to_jshtml(fps=fps, default_mode="once")


def plot_success_bars(
    data: pd.DataFrame,
    x: str = "setting",
    hue: str = "model",
    y: str = "success_rate",
    xlabel: str = "environment",
    ylabel: str = "success rate",
    title: str | None = None,
) -> Figure:
    """Grouped bars of success rates (fractions in [0, 1]), each bar labelled with its value."""
    if data.empty:
        raise ValueError("plot_success_bars needs at least one row")
    fig, ax = plt.subplots(figsize=(7.0, 3.8), layout="constrained")
    sns.barplot(data=data, x=x, y=y, hue=hue, ax=ax, errorbar=None, palette="deep")
    for container in ax.containers:
        ax.bar_label(container, fmt=lambda v: f"{100 * v:.1f}%", fontsize="small", padding=2)
    ax.set_ylim(0, 1.12)
    ax.yaxis.set_major_formatter(PercentFormatter(1.0))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    sns.move_legend(ax, "upper left", bbox_to_anchor=(1.0, 1.0), title=None, frameon=False)
    if title is not None:
        ax.set_title(title)
    return fig


def plot_histograms(
    data: pd.DataFrame,
    x: str,
    col: str,
    hue: str | None = None,
    binwidth: float = 1.0,
    discrete: bool = False,
    log_y: bool = False,
    references: Mapping[Any, Sequence[tuple[float, str]]] | None = None,
    xlabel: str | None = None,
    ylabel: str = "fraction of episodes",
    panel_inches: float = 3.6,
) -> Figure:
    """One histogram panel per value of ``col`` (in order of appearance), split by ``hue``;
    ``references[value]`` lists ``(x, label)`` vertical lines to mark on that panel.
    ``discrete`` centres one bar on each integer (for counts such as steps)."""
    if data.empty:
        raise ValueError("plot_histograms needs at least one row")
    panels = list(pd.unique(data[col]))
    hue_order = list(pd.unique(data[hue])) if hue is not None else None
    fig, axes = plt.subplots(
        1, len(panels), figsize=(panel_inches * len(panels), 3.4), squeeze=False,
        layout="constrained",
    )  # fmt: skip
    for ax, value in zip(axes.flat, panels, strict=True):
        sub = data[data[col] == value]
        sns.histplot(
            data=sub, x=x, hue=hue, hue_order=hue_order, stat="probability", common_norm=False,
            binwidth=None if discrete else binwidth, discrete=discrete, element="step",
            alpha=0.25, ax=ax, palette="deep" if hue is not None else None,
        )  # fmt: skip
        if log_y:
            ax.set_yscale("log")
        refs = (references or {}).get(value, ())
        if refs:  # head room above the bars for the labels
            bottom, top = ax.get_ylim()
            ax.set_ylim(bottom, top * (6.0 if log_y else 1.25))
        x_lo, x_hi = ax.get_xlim()
        for k, (ref_x, label) in enumerate(refs):
            ax.axvline(ref_x, color="0.2", ls="--", lw=1.2)
            right_half = ref_x > (x_lo + x_hi) / 2  # label on the side with more room
            ax.annotate(  # labels stacked downwards so that close lines stay readable
                label, (ref_x, 0.97 - 0.09 * k), xycoords=("data", "axes fraction"),
                ha="right" if right_half else "left", va="top", fontsize="small",
                xytext=(-4 if right_half else 4, 0), textcoords="offset points",
                bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8},
            )  # fmt: skip
        ax.set_title(str(value), fontsize="medium")
        ax.set_xlabel(xlabel or x)
        ax.set_ylabel(ylabel)
    return fig


def _reference_lines(ax: Axes, refs: Sequence[tuple[float, str]]) -> None:
    """Dashed horizontal lines at ``y`` with their labels at the right end of the panel,
    above the line or, near the top of the panel, below it."""
    bottom, top = ax.get_ylim()
    for ref_y, label in refs:
        ax.axhline(ref_y, color="0.35", ls="--", lw=1.1, zorder=1)
        below = ref_y > bottom + 0.9 * (top - bottom)
        ax.annotate(
            label, (0.99, ref_y), xycoords=("axes fraction", "data"), ha="right",
            va="top" if below else "bottom", fontsize="small", color="0.25",
            xytext=(0, -2 if below else 2), textcoords="offset points",
        )  # fmt: skip


def plot_lr_schedules(
    data: pd.DataFrame,
    x: str = "progress",
    y: str = "lr",
    hue: str = "schedule",
    log_y: bool = True,
    xlabel: str = "training progress (fraction of the env-step budget)",
    ylabel: str = "learning rate",
) -> Figure:
    """Learning rate against training progress, one line per value of ``hue`` (in order of
    appearance), on a log scale by default so that the floors can be read."""
    if data.empty:
        raise ValueError("plot_lr_schedules needs at least one row")
    fig, ax = plt.subplots(figsize=(7.0, 3.6), layout="constrained")
    order = list(pd.unique(data[hue]))
    sns.lineplot(data=data, x=x, y=y, hue=hue, hue_order=order, style=hue, style_order=order,
                 ax=ax, palette="deep", errorbar=None, lw=2)  # fmt: skip
    if log_y:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    sns.move_legend(ax, "lower left", title=None, frameon=True)
    return fig


def plot_learning_curves(
    data: pd.DataFrame,
    x: str = "env_steps",
    y: str = "success_rate",
    col: str = "setting",
    hue: str = "scheme",
    references: Mapping[Any, Sequence[tuple[float, str]]] | None = None,
    xlabel: str = "environment steps",
    ylabel: str = "training success rate",
    percent: bool = True,
    panel_inches: float = 4.2,
) -> Figure:
    """Learning curves, one panel per value of ``col`` and one line per value of ``hue``: the
    mean over the rows at each ``x`` (e.g. one per seed) with a 95% bootstrap CI band.
    ``references[value]`` lists ``(y, label)`` horizontal lines for that panel."""
    if data.empty:
        raise ValueError("plot_learning_curves needs at least one row")
    panels = list(pd.unique(data[col]))
    hue_order = list(pd.unique(data[hue]))
    fig, axes = plt.subplots(
        1, len(panels), figsize=(panel_inches * len(panels) + 1.2, 3.6), squeeze=False,
        sharey=True, layout="constrained",
    )  # fmt: skip
    for k, (ax, value) in enumerate(zip(axes.flat, panels, strict=True)):
        sub = data[data[col] == value]
        sns.lineplot(
            data=sub, x=x, y=y, hue=hue, hue_order=hue_order, errorbar=("ci", 95), seed=0,
            ax=ax, palette="deep", legend=k == len(panels) - 1,
        )  # fmt: skip
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))
        if percent:
            ax.set_ylim(-0.02, 1.05)
            ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        _reference_lines(ax, (references or {}).get(value, ()))
        ax.set_title(str(value), fontsize="medium")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
    legend_ax = axes.flat[len(panels) - 1]
    sns.move_legend(legend_ax, "upper left", bbox_to_anchor=(1.0, 1.0), title=hue,
                    frameon=False)  # fmt: skip
    return fig


def plot_seed_results(
    data: pd.DataFrame,
    x: str = "setting",
    y: str = "success_rate",
    hue: str = "scheme",
    col: str | None = None,
    references: Mapping[Any, Sequence[tuple[float, str]]] | None = None,
    xlabel: str = "setting",
    ylabel: str = "success rate",
    percent: bool = True,
    panel_inches: float = 4.0,
) -> Figure:
    """One dot per row (e.g. per seed) and, beside the dots, the mean with its 95% bootstrap
    CI, grouped by ``x`` and coloured by ``hue``; one panel per value of ``col`` (if given).
    ``references[panel]`` (``None`` without ``col``) lists ``(y, label)`` horizontal lines."""
    if data.empty:
        raise ValueError("plot_seed_results needs at least one row")
    panels = list(pd.unique(data[col])) if col is not None else [None]
    order, hue_order = list(pd.unique(data[x])), list(pd.unique(data[hue]))
    fig, axes = plt.subplots(
        1, len(panels), figsize=(panel_inches * len(panels) + 1.2, 3.6), squeeze=False,
        sharey=True, layout="constrained",
    )  # fmt: skip
    for k, (ax, value) in enumerate(zip(axes.flat, panels, strict=True)):
        sub = data if col is None else data[data[col] == value]
        sns.stripplot(
            data=sub, x=x, y=y, hue=hue, order=order, hue_order=hue_order, dodge=True,
            jitter=0.12, alpha=0.55, size=6, palette="deep", ax=ax, legend=False,
        )  # fmt: skip
        sns.pointplot(
            data=sub, x=x, y=y, hue=hue, order=order, hue_order=hue_order, dodge=0.4,
            errorbar=("ci", 95), seed=0, linestyle="none", marker="D", markersize=7,
            capsize=0.08, palette="deep", ax=ax, legend=k == len(panels) - 1,
        )  # fmt: skip
        if percent:
            ax.set_ylim(-0.02, 1.08)
            ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        _reference_lines(ax, (references or {}).get(value, ()))
        if value is not None:
            ax.set_title(str(value), fontsize="medium")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
    sns.move_legend(axes.flat[len(panels) - 1], "upper left", bbox_to_anchor=(1.0, 1.0),
                    title=hue, frameon=False)  # fmt: skip
    return fig
