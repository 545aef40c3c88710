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
            data=sub, x=x, y=y, hue=hue, order=order, hue_order=hue_order,
            dodge=len(hue_order) > 1,
            jitter=0.12, alpha=0.55, size=6, palette="deep", ax=ax, legend=False,
        )  # fmt: skip
        sns.pointplot(
            data=sub, x=x, y=y, hue=hue, order=order, hue_order=hue_order,
            dodge=0.4 if len(hue_order) > 1 else False,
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


# ---------------------------------------------------------------------------- chapter 03 (LDC)
def _box(ax: Axes, x: float, y: float, w: float, h: float, text: str, color: Any,
         fontsize: str = "small", alpha: float = 0.18) -> None:  # fmt: skip
    """A rounded box centred at ``(x, y)`` with ``text`` in it."""
    from matplotlib.patches import FancyBboxPatch

    ax.add_patch(FancyBboxPatch(
        (x - w / 2, y - h / 2), w, h, boxstyle="round,pad=0.02,rounding_size=0.12",
        facecolor=(*color[:3], alpha), edgecolor=color, lw=1.3,
    ))  # fmt: skip
    ax.text(x, y, text, ha="center", va="center", fontsize=fontsize)


def _arrow(ax: Axes, start: tuple[float, float], end: tuple[float, float], color: Any = "0.25",
           lw: float = 1.3, ls: str = "-", rad: float = 0.0) -> None:  # fmt: skip
    ax.annotate(
        "", xy=end, xytext=start,
        arrowprops={"arrowstyle": "-|>", "color": color, "lw": lw, "ls": ls,
                    "shrinkA": 0, "shrinkB": 0, "connectionstyle": f"arc3,rad={rad}"},
    )  # fmt: skip


def plot_ldc_architecture(names: Sequence[str] = ("i", "j")) -> Figure:
    """The LDC architecture (the paper's empty Figure 2): each agent's network at steps t and
    t+1, its observation and its teammate's previous message in, an action, a message and a
    value out; each message crosses to the teammate and is heard one step later."""
    from matplotlib.patches import FancyBboxPatch

    if len(names) != 2:
        raise ValueError(f"plot_ldc_architecture needs two agent names, got {names!r}")
    fig, ax = plt.subplots(figsize=(12.5, 6.4), layout="constrained")
    ax.set_xlim(-1.6, 16.6)
    ax.set_ylim(-0.9, 9.0)
    ax.set_axis_off()
    colors = [_rgb(AGENT_COLORS[0]), _rgb(AGENT_COLORS[1])]
    grey = (0.45, 0.45, 0.45)
    block_w, gap = 6.4, 2.6
    lefts = (0.0, block_w + gap)  # x of the left edge of the blocks at t and t+1
    rows = (6.3, 1.8)  # y of the centre of agent 0's and agent 1's blocks
    times = ("t", "t+1")
    msg_in: dict[tuple[int, int], tuple[float, float]] = {}
    msg_out: dict[tuple[int, int], tuple[float, float]] = {}
    for k, (left, tau) in enumerate(zip(lefts, times, strict=True)):
        prev = "t-1" if tau == "t" else "t"
        ax.text(left + block_w / 2, 8.75, f"time step ${tau}$", ha="center", fontsize="large",
                weight="bold")  # fmt: skip
        for a, (y0, color) in enumerate(zip(rows, colors, strict=True)):
            me, mate = names[a], names[1 - a]
            s = 1 if a == 0 else -1  # +1: the message side of the block is below (agent 0)
            ax.add_patch(FancyBboxPatch(
                (left, y0 - 1.85), block_w, 3.7, boxstyle="round,pad=0.05,rounding_size=0.25",
                facecolor="none", edgecolor=color, lw=2.0, ls="-",
            ))  # fmt: skip
            ax.text(left + 0.12, y0 + s * 1.6, f"agent ${me}$ (its own weights)",
                    ha="left", va="center", fontsize="small", color=color, weight="bold")  # fmt: skip
            # inputs: the observation away from the crossing, the received message next to it
            obs_xy, rin_xy = (left + 0.95, y0 + s * 0.6), (left + 0.95, y0 - s * 0.8)
            _box(ax, *obs_xy, 1.6, 0.8, f"$o_{{{tau}}}^{{({me})}}$\nlast 4 frames", color)
            _box(ax, *rin_xy, 1.6, 0.8, f"$m_{{{prev}}}^{{({mate})}}$\nheard bit", grey)
            trunk_xy = (left + 3.0, y0 - s * 0.1)
            _box(ax, *trunk_xy, 1.7, 1.9, "trunk\n2 × 64\nReLU", color)
            for xy in (obs_xy, rin_xy):
                _arrow(ax, (xy[0] + 0.8, xy[1]), (trunk_xy[0] - 0.85, trunk_xy[1]))
            heads = (
                (y0 + s * 0.85, f"softmax (5)\n$\\to a_{{{tau}}}^{{({me})}}$", color),
                (y0 - s * 0.05, f"critic\nvalue $V_{{{tau}}}^{{({me})}}$", color),
                (y0 - s * 0.95, f"sigmoid\n$\\to m_{{{tau}}}^{{({me})}} \\in \\{{0,1\\}}$", grey),
            )
            for hy, text, hcolor in heads:
                _box(ax, left + 5.25, hy, 1.95, 0.78, text, hcolor, fontsize="x-small")
                _arrow(ax, (trunk_xy[0] + 0.85, trunk_xy[1]), (left + 4.27, hy))
            msg_in[(k, a)] = (rin_xy[0] - 0.8, rin_xy[1])
            msg_out[(k, a)] = (left + 6.22, y0 - s * 0.95)
    red = (0.55, 0.0, 0.55)
    for a in (0, 1):  # the crossing: agent a's message at t is its teammate's input at t+1
        start, end = msg_out[(0, a)], msg_in[(1, 1 - a)]
        _arrow(ax, start, (end[0] - 0.05, end[1]), color=red, lw=2.2)
    mid = ((lefts[0] + block_w + lefts[1]) / 2, (rows[0] + rows[1]) / 2)
    ax.text(mid[0], mid[1], "one-step\ndelay", ha="center", va="center", fontsize="small",
            color=red, weight="bold",
            bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": red})  # fmt: skip
    for a in (0, 1):  # heard from t-1, and sent on to t+2
        x_in, y_in = msg_in[(0, a)]
        _arrow(ax, (x_in - 1.0, y_in), (x_in - 0.05, y_in), color=red, lw=1.6, ls="--")
        ax.text(x_in - 1.05, y_in + 0.25, "from $t-1$", ha="left", fontsize="x-small", color=red)
        x_out, y_out = msg_out[(1, a)]
        _arrow(ax, (x_out, y_out), (x_out + 1.0, y_out), color=red, lw=1.6, ls="--")
        ax.text(x_out + 1.05, y_out + 0.25, "to $t+2$", ha="right", fontsize="x-small",
                color=red)  # fmt: skip
    ax.text(
        (lefts[0] + lefts[1] + block_w) / 2, -0.65,
        "both the action and the message are sampled; the critic's value is the baseline of "
        "the A2C loss", ha="center", fontsize="small", color="0.3",
    )  # fmt: skip
    return fig


def plot_paired_seeds(
    data: pd.DataFrame,
    x: str,
    y: str = "success_rate",
    pair: str = "seed",
    col: str | None = None,
    row: str | None = None,
    order: Sequence[Any] | None = None,
    references: Mapping[Any, Sequence[tuple[float, str]]] | None = None,
    xlabel: str | None = None,
    ylabel: str = "success rate",
    percent: bool = True,
    panel_inches: float = 3.2,
) -> Figure:
    """Paired per-seed values: one line per value of ``pair`` (a seed) across the conditions
    ``x`` (in ``order``), and their mean in black; panels by ``row`` x ``col``.
    ``references[col value]`` lists ``(y, label)`` horizontal lines for that column's panels."""
    if data.empty:
        raise ValueError("plot_paired_seeds needs at least one row")
    order = list(order) if order is not None else list(pd.unique(data[x]))
    cols = list(pd.unique(data[col])) if col is not None else [None]
    rows = list(pd.unique(data[row])) if row is not None else [None]
    pairs = sorted(pd.unique(data[pair]))
    palette = dict(zip(pairs, sns.color_palette("deep", len(pairs)), strict=True))
    fig, axes = plt.subplots(
        len(rows), len(cols), figsize=(panel_inches * len(cols) + 1.3, 3.0 * len(rows) + 0.3),
        squeeze=False, sharey=True, layout="constrained",
    )  # fmt: skip
    position = {v: i for i, v in enumerate(order)}
    for r, row_value in enumerate(rows):
        for c, col_value in enumerate(cols):
            ax = axes[r, c]
            sub = data
            if row is not None:
                sub = sub[sub[row] == row_value]
            if col is not None:
                sub = sub[sub[col] == col_value]
            sub = sub[sub[x].isin(order)]
            for p in pairs:
                one = sub[sub[pair] == p].assign(_pos=lambda d: d[x].map(position))
                one = one.sort_values("_pos")
                if not one.empty:
                    ax.plot(one["_pos"], one[y], marker="o", ms=5, lw=1.2, alpha=0.75,
                            color=palette[p], label=f"{pair} {p}")  # fmt: skip
            means = sub.groupby(x)[y].mean().reindex(order)
            ax.plot(range(len(order)), means.to_numpy(), marker="D", ms=7, lw=2.4, color="black",
                    label=f"mean over {pair}s", zorder=5)  # fmt: skip
            ax.set_xticks(range(len(order)), [str(v) for v in order])
            ax.set_xlim(-0.4, len(order) - 0.6)
            if percent:
                ax.set_ylim(-0.02, 1.08)
                ax.yaxis.set_major_formatter(PercentFormatter(1.0))
            _reference_lines(ax, (references or {}).get(col_value, ()))
            title = " | ".join(str(v) for v in (row_value, col_value) if v is not None)
            if title:
                ax.set_title(title, fontsize="medium")
            ax.set_xlabel(xlabel or x)
            ax.set_ylabel(ylabel)
    handles = [Line2D([], [], color=palette[p], marker="o", label=f"{pair} {p}") for p in pairs]
    handles.append(Line2D([], [], color="black", marker="D", lw=2.4, label=f"mean over {pair}s"))
    fig.legend(handles=handles, loc="outside right center", frameon=False)
    return fig


def plot_against_paper(
    data: pd.DataFrame,
    paper: pd.DataFrame,
    x: str,
    y: str,
    hue: str,
    col: str,
    order: Sequence[Any] | None = None,
    xlabel: str | None = None,
    ylabel: str | None = None,
    panel_inches: float = 4.2,
) -> Figure:
    """Our per-seed values as dots (coloured by ``hue``) over the paper's values as grey bars,
    per ``x`` category, one panel per value of ``col``; ``paper`` has the columns ``col``,
    ``x`` and ``y``."""
    if data.empty:
        raise ValueError("plot_against_paper needs at least one row")
    panels = list(pd.unique(data[col]))
    order = list(order) if order is not None else list(pd.unique(data[x]))
    hue_order = list(pd.unique(data[hue]))
    fig, axes = plt.subplots(
        1, len(panels), figsize=(panel_inches * len(panels) + 1.4, 3.6), squeeze=False,
        sharey=True, layout="constrained",
    )  # fmt: skip
    for k, (ax, value) in enumerate(zip(axes.flat, panels, strict=True)):
        ref = paper[paper[col] == value].set_index(x)[y].reindex(order)
        ax.bar(range(len(order)), ref.to_numpy(), width=0.7, color="0.82", edgecolor="0.45",
               label="paper", zorder=1)  # fmt: skip
        sns.stripplot(
            data=data[data[col] == value], x=x, y=y, hue=hue, order=order, hue_order=hue_order,
            dodge=True, jitter=0.08, size=6, alpha=0.8, palette="deep", ax=ax,
            legend=k == len(panels) - 1, zorder=3,
        )  # fmt: skip
        ax.axhline(0, color="0.3", lw=0.8)
        ax.set_title(str(value), fontsize="medium")
        ax.set_xlabel(xlabel or x)
        ax.set_ylabel(ylabel or y)
    last = axes.flat[len(panels) - 1]
    handles, labels = last.get_legend_handles_labels()
    if last.get_legend() is not None:
        last.get_legend().remove()
    fig.legend(handles=handles, labels=labels, loc="outside right center", frameon=False,
               title=hue)  # fmt: skip
    return fig


def _capacity_axes(ax: Axes, ranges: Sequence[int], counts: Sequence[int]) -> None:
    """Ticks of a K x M grid: rows the message range 0..K-1, columns the tokens per step M."""
    ax.set_xticks(range(len(counts)), [str(m) for m in counts])
    ax.set_yticks(range(len(ranges)), [f"0-{k - 1}" for k in ranges])
    ax.set_xlabel("tokens per step M")
    ax.set_ylabel("message range (K symbols)")
    ax.grid(False)


def plot_capacity_grid(
    runs: pd.DataFrame,
    paper_grid: Mapping[tuple[int, int], bool],
    value: str = "success_rate",
    flag: str = "converged",
    row: str = "message_range",
    col: str = "message_count",
    notes: Mapping[tuple[int, int], str] | None = None,
    value_label: str = "mean greedy success rate",
    count_label: str = "rows",
    panel_inches: float = 4.4,
) -> Figure:
    """Two K x M grids side by side. Left, ours: each cell is coloured by the mean of ``value``
    over its rows (e.g. one per seed) and annotated with that mean and with how many of its rows
    have ``flag`` set ("3/5", rows called ``count_label`` in the title); a cell without rows
    says "no runs". Right, the paper's Yes/No
    (``paper_grid[(K, M)]``), "not in paper" where it has no entry; ``notes[(K, M)]`` adds a
    marker to a paper cell. Rows are K (message range 0..K-1), columns M (tokens per step)."""
    import numpy as np

    if runs.empty and not paper_grid:
        raise ValueError("plot_capacity_grid needs runs or a paper grid")
    cells = {(int(k), int(m)) for k, m in zip(runs[row], runs[col], strict=True)}
    ranges = sorted({k for k, _ in cells | set(paper_grid)})
    counts = sorted({m for _, m in cells | set(paper_grid)})
    stats = runs.groupby([row, col])[[value, flag]].agg(["mean", "sum", "count"])
    mean = np.full((len(ranges), len(counts)), np.nan)
    for (k, m), s in stats.iterrows():
        mean[ranges.index(int(k)), counts.index(int(m))] = s[(value, "mean")]
    fig, (ours, theirs) = plt.subplots(
        1, 2, figsize=(2 * panel_inches + 1.2, 0.5 * len(ranges) + 2.0), layout="constrained"
    )  # fmt: skip
    top = max(float(np.nanmax(mean)) if np.isfinite(mean).any() else 0.0, 0.01)
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.92")
    image = ours.imshow(np.ma.masked_invalid(mean), cmap=cmap, vmin=0.0, vmax=top, aspect="auto")
    for i, k in enumerate(ranges):
        for j, m in enumerate(counts):
            if (k, m) not in stats.index:
                ours.text(j, i, "no runs", ha="center", va="center", fontsize="x-small",
                          color="0.4")  # fmt: skip
                continue
            s = stats.loc[(k, m)]
            dark = mean[i, j] < 0.6 * top
            ours.text(
                j, i, f"{100 * mean[i, j]:.1f}%\n{int(s[(flag, 'sum')])}/{int(s[(flag, 'count')])}",
                ha="center", va="center", fontsize="x-small", color="white" if dark else "black",
            )  # fmt: skip
    bar = fig.colorbar(image, ax=ours, format=PercentFormatter(1.0), shrink=0.9)
    bar.set_label(value_label)
    _capacity_axes(ours, ranges, counts)
    ours.set_title(f"ours: {value_label}\n({flag} {count_label} / {count_label})",
                   fontsize="medium")  # fmt: skip
    colours = {True: (0.55, 0.8, 0.55), False: (0.93, 0.75, 0.72), None: (1.0, 1.0, 1.0)}
    grid = np.array([[colours[paper_grid.get((k, m))] for m in counts] for k in ranges])
    theirs.imshow(grid, aspect="auto")
    for i, k in enumerate(ranges):
        for j, m in enumerate(counts):
            v = paper_grid.get((k, m))
            label = "not in paper" if v is None else ("Yes" if v else "No")
            label += (notes or {}).get((k, m), "")
            theirs.text(j, i, label, ha="center", va="center",
                        fontsize="x-small" if v is None else "small")  # fmt: skip
    _capacity_axes(theirs, ranges, counts)
    theirs.set_title("paper (Table 6): converged to > 1% success", fontsize="medium")
    return fig


def plot_capacity_scatter(
    data: pd.DataFrame,
    x: str = "message_bits",
    y: str = "success_rate",
    hue: str = "message_range",
    group: Sequence[str] = ("message_range", "message_count"),
    references: Sequence[tuple[float, str]] = (),
    xlabel: str = "message-space size, log2(K^M) bits",
    ylabel: str = "greedy success rate",
    hue_label: str = "K",
    percent: bool = True,
    jitter: float = 0.12,
    seed: int = 0,
) -> Figure:
    """``y`` against a numeric ``x``: one small dot per row (e.g. per seed, jittered in x by up
    to ``jitter``) and one diamond per ``group`` at its mean, coloured by ``hue``.
    ``references`` lists ``(y, label)`` horizontal lines, labelled alternately at the right and
    the left end so that close lines stay readable."""
    if data.empty:
        raise ValueError("plot_capacity_scatter needs at least one row")
    import numpy as np

    rng = np.random.default_rng(seed)
    fig, ax = plt.subplots(figsize=(7.4, 3.8), layout="constrained")
    levels = sorted(pd.unique(data[hue]))
    palette = sns.color_palette("deep", len(levels))
    for colour, level in zip(palette, levels, strict=True):
        sub = data[data[hue] == level]
        ax.scatter(sub[x] + rng.uniform(-jitter, jitter, len(sub)), sub[y], s=16, alpha=0.5,
                   color=colour, lw=0)  # fmt: skip
        means = sub.groupby(list(group))[[x, y]].mean()
        ax.scatter(means[x], means[y], s=60, marker="D", color=colour, edgecolor="0.15",
                   lw=0.8, label=f"{hue_label} = {level}", zorder=3)  # fmt: skip
    if percent:
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
    for n, (ref_y, label) in enumerate(references):
        ax.axhline(ref_y, color="0.35", ls="--" if n % 2 == 0 else ":", lw=1.1, zorder=1)
        ax.annotate(
            label, (0.99 if n % 2 == 0 else 0.01, ref_y), xycoords=("axes fraction", "data"),
            ha="right" if n % 2 == 0 else "left", va="bottom", fontsize="small", color="0.25",
            xytext=(0, 2), textcoords="offset points",
        )  # fmt: skip
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False,
              title="dots: seeds\ndiamonds: means")  # fmt: skip
    return fig


def plot_capacity_effects(
    data: pd.DataFrame,
    y: str = "success_rate",
    k: str = "message_range",
    m: str = "message_count",
    references: Sequence[tuple[float, str]] = (),
    ylabel: str = "greedy success rate",
    percent: bool = True,
    panel_inches: float = 4.2,
) -> Figure:
    """Two panels: ``y`` against the tokens per step M with one line per K, and against the
    symbols per token K with one line per M; each line is the mean over rows (seeds) with a 95%
    bootstrap CI band, and the rows are drawn as dots. Both x axes are logarithmic."""
    if data.empty:
        raise ValueError("plot_capacity_effects needs at least one row")
    fig, axes = plt.subplots(
        1, 2, figsize=(2 * panel_inches + 1.6, 3.7), sharey=True, layout="constrained"
    )  # fmt: skip
    for ax, (x, line, xlabel, line_label) in zip(
        axes,
        ((m, k, "tokens per step M", "K"), (k, m, "symbols per token K (range 0..K-1)", "M")),
        strict=True,
    ):
        levels = sorted(pd.unique(data[line]))
        palette = dict(zip(levels, sns.color_palette("deep", len(levels)), strict=True))
        sns.lineplot(
            data=data, x=x, y=y, hue=line, hue_order=levels, palette=palette, marker="o",
            errorbar=("ci", 95), seed=0, ax=ax,
        )  # fmt: skip
        for level in levels:
            sub = data[data[line] == level]
            ax.scatter(sub[x], sub[y], s=12, alpha=0.35, color=palette[level], lw=0)
        ax.set_xscale("log")
        ticks = sorted(pd.unique(data[x]))
        ax.set_xticks(ticks, [str(t) for t in ticks])
        ax.minorticks_off()
        if percent:
            ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        _reference_lines(ax, references)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.legend(title=line_label, loc="best", frameon=True, fontsize="small")
    return fig


# ---------------------------------------------------------------------------- chapter 05 (IC)
def plot_ic_architecture(horizon: int = 3, n_comp: int = 8, n_sym: int = 8) -> Figure:
    """The Intention Communication architecture (Section 5), drawn like the LDC figure: agent
    i's observation and received message enter the encoder; ``z_t`` feeds the real action, the
    critic and the ITGM's latent rollout (which reuses ``pi_act``); the MGN's attention summarises
    the plan into ``n_comp`` symbols of ``n_sym`` that the teammate hears at ``t+1``."""
    from matplotlib.patches import FancyBboxPatch

    if horizon < 1 or n_comp < 1 or n_sym < 2:
        raise ValueError(
            f"plot_ic_architecture needs horizon >= 1, n_comp >= 1, n_sym >= 2; got {horizon}, "
            f"{n_comp}, {n_sym}"
        )
    fig, ax = plt.subplots(figsize=(13.5, 7.2), layout="constrained")
    ax.set_xlim(-1.4, 17.0)
    ax.set_ylim(-0.5, 9.6)
    ax.set_axis_off()
    blue, red = _rgb(AGENT_COLORS[0]), _rgb(AGENT_COLORS[1])
    grey, purple, green = (0.45, 0.45, 0.45), (0.55, 0.0, 0.55), _rgb(GOAL_COLOR)
    ax.add_patch(FancyBboxPatch(
        (-0.2, 2.35), 16.9, 6.85, boxstyle="round,pad=0.05,rounding_size=0.25",
        facecolor="none", edgecolor=blue, lw=2.0,
    ))  # fmt: skip
    ax.text(-0.05, 8.95, "agent $i$ at time step $t$ (its own weights)", ha="left", va="center",
            fontsize="small", color=blue, weight="bold")  # fmt: skip
    # inputs and encoder
    _box(ax, 1.1, 7.3, 2.1, 0.95, "$o_t^{(i)}$\nlast 4 frames", blue)
    _box(ax, 1.1, 4.7, 2.1, 0.95, f"$m_{{t-1}}^{{(j)}}$\n{n_comp} heard symbols", grey)
    _box(ax, 3.4, 4.7, 1.7, 0.95, f"embed(·)\n{n_comp} × 8", grey, fontsize="x-small")
    _arrow(ax, (2.15, 4.7), (2.55, 4.7))
    _box(ax, 5.0, 6.0, 2.0, 1.25, "encoder\n$W_{enc}$, ReLU\n$o_t \\oplus$ embed", blue)
    _arrow(ax, (2.15, 7.3), (4.0, 6.3))
    _arrow(ax, (4.25, 4.7), (4.3, 5.37))
    _box(ax, 7.1, 6.0, 1.2, 0.8, "$z_t^{(i)}$\n64", blue)
    _arrow(ax, (6.0, 6.0), (6.5, 6.0))
    # the action branch and the critic
    _box(ax, 5.0, 8.2, 1.7, 0.8, "critic\n$V(z_t)$", blue, fontsize="x-small")
    _arrow(ax, (6.8, 6.4), (5.6, 7.8))
    _box(ax, 9.6, 8.2, 2.6, 0.9, "$\\pi_{act}$ (one head, shared)\n64 → 64 → 5 logits", blue)
    _arrow(ax, (7.4, 6.4), (8.5, 7.75))
    _box(ax, 13.6, 8.2, 2.6, 0.9, "$a_t^{(i)} \\sim \\pi_{act}(\\cdot | z_t)$\nreal action", green)
    _arrow(ax, (10.9, 8.2), (12.3, 8.2))
    # the ITGM rollout
    xs = [9.4 + 2.3 * k for k in range(horizon)]
    ax.add_patch(FancyBboxPatch(
        (xs[0] - 1.45, 5.25), xs[-1] - xs[0] + 2.7, 1.5,
        boxstyle="round,pad=0.03,rounding_size=0.15", facecolor="none", edgecolor=blue,
        lw=1.2, ls="--",
    ))  # fmt: skip
    ax.text(xs[-1] + 1.25, 5.15, f"ITGM: latent rollout, $H = {horizon}$", ha="right",
            va="top", fontsize="x-small", color=blue)  # fmt: skip
    prev = 7.7
    for k, x in enumerate(xs, start=1):
        _box(ax, x, 6.0, 1.3, 0.8, f"$z_{{t+{k}}}^{{(i)}}$", blue)
        _arrow(ax, (prev, 6.0), (x - 0.65, 6.0))
        mid = (prev + x - 0.65) / 2
        ax.text(mid, 5.72, "$W_{trans}$", ha="center", va="top", fontsize="x-small")
        _arrow(ax, (9.6, 7.75), (mid, 6.12), color=grey, ls="--", lw=1.0)
        prev = x + 0.65
    ax.text(xs[-1] + 0.9, 7.1, "$\\tilde a_{t+k} \\sim \\pi_{act}(\\cdot | z_{t+k})$,\n"
            "straight-through one-hot, embedded", ha="center", va="center", fontsize="x-small",
            color="0.3")  # fmt: skip
    # the MGN
    mgn = ((8.4, f"self-attention, 1 head\n$Q, K, V = \\tau W$\n{horizon} × {horizon} weights"),
           (10.9, "mean pool\n$v_{pooled}$"), (12.9, "$h_1, h_2$\n2 × 64, ReLU"),
           (15.1, f"{n_comp} heads\n{n_comp} × {n_sym} logits"))  # fmt: skip
    ax.add_patch(FancyBboxPatch(
        (6.9, 2.75), 9.6, 1.5, boxstyle="round,pad=0.03,rounding_size=0.15", facecolor="none",
        edgecolor=grey, lw=1.2, ls="--",
    ))  # fmt: skip
    ax.text(7.0, 4.15, "MGN", ha="left", va="top", fontsize="x-small", color="0.3")
    for n, (x, text) in enumerate(mgn):
        _box(ax, x, 3.45, 2.2 if n == 0 else 1.7, 1.1, text, grey, fontsize="x-small")
        if n:
            _arrow(ax, (mgn[n - 1][0] + (1.1 if n == 1 else 0.85), 3.45), (x - 0.85, 3.45))
    _arrow(ax, (xs[len(xs) // 2], 5.25), (8.9, 4.0))
    ax.text((xs[len(xs) // 2] + 8.9) / 2 + 0.15, 4.75,
            f"plan $\\tau = \\langle z_{{t+1}}, \\dots, z_{{t+{horizon}}} \\rangle$",
            ha="left", va="center", fontsize="x-small")  # fmt: skip
    # the message and the teammate
    _box(ax, 15.1, 1.3, 2.4, 0.9, f"$m_t^{{(i)}}$: {n_comp} symbols\nof 0..{n_sym - 1}",
         purple)  # fmt: skip
    _arrow(ax, (15.1, 2.9), (15.1, 1.75), color=purple, lw=1.8)
    ax.text(15.25, 2.3, "sample", ha="left", va="center", fontsize="x-small", color=purple)
    _box(ax, 10.3, 1.3, 4.2, 0.9, "teammate $j$ at step $t+1$\nhears $m_t^{(i)}$ in its encoder",
         red)  # fmt: skip
    _arrow(ax, (13.9, 1.3), (12.4, 1.3), color=purple, lw=2.2)
    ax.text(13.15, 1.45, "one-step\ndelay", ha="center", va="bottom", fontsize="x-small",
            color=purple)  # fmt: skip
    _arrow(ax, (-1.3, 4.7), (0.05, 4.7), color=purple, lw=1.6, ls="--")
    ax.text(-1.35, 4.85, "from $j$\nat $t-1$", ha="left", va="bottom", fontsize="x-small",
            color=purple)  # fmt: skip
    ax.text(
        8.0, -0.2,
        "actions and message symbols are sampled; the message term $A_t \\sum_k \\log "
        "\\pi_{msg}^{(k)}(m_t^{(k)})$ of the A2C loss reaches the MGN, $W_{trans}$, $W_{enc}$ "
        "and, through the imagined actions, $\\pi_{act}$",
        ha="center", fontsize="small", color="0.3",
    )  # fmt: skip
    return fig


def plot_attention_maps(
    maps: Sequence[Any], titles: Sequence[str], ncols: int | None = None
) -> Figure:
    """One heatmap per ``H x H`` attention matrix (row i: how plan step ``z_{t+i}`` attends over
    the steps ``z_{t+j}``), each cell annotated with its weight, on a shared 0..1 colour scale."""
    import numpy as np

    arrays = [np.asarray(m, dtype=float) for m in maps]
    if not arrays or len(arrays) != len(titles):
        raise ValueError(
            f"plot_attention_maps needs one title per map and at least one map, got "
            f"{len(arrays)} maps and {len(titles)} titles"
        )
    if any(a.ndim != 2 or a.shape[0] != a.shape[1] for a in arrays):
        raise ValueError(f"attention maps must be square, got {[a.shape for a in arrays]}")
    ncols = ncols or len(arrays)
    nrows = -(-len(arrays) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(2.9 * ncols + 1.0, 2.8 * nrows + 0.4),
                             squeeze=False, layout="constrained")  # fmt: skip
    image = None
    for ax, a, title in zip(axes.flat, arrays, titles, strict=False):
        h = a.shape[0]
        image = ax.imshow(a, cmap="viridis", vmin=0.0, vmax=1.0)
        for i in range(h):
            for j in range(h):
                ax.text(j, i, f"{a[i, j]:.2f}", ha="center", va="center", fontsize="small",
                        color="white" if a[i, j] < 0.6 else "black")  # fmt: skip
        labels = [f"$z_{{t+{k + 1}}}$" for k in range(h)]
        ax.set_xticks(range(h), labels)
        ax.set_yticks(range(h), labels)
        ax.set_xlabel("key: plan step attended to")
        ax.set_ylabel("query: plan step")
        ax.set_title(title, fontsize="medium")
        ax.grid(False)
    for ax in list(axes.flat)[len(arrays) :]:
        ax.set_axis_off()
    bar = fig.colorbar(image, ax=axes, shrink=0.85)
    bar.set_label("attention weight")
    return fig


def plot_message_usage(
    frequencies: Any, entropy: pd.DataFrame, senders: Sequence[str] = ("agent 0", "agent 1")
) -> Figure:
    """How the channel is used. Left, one heatmap per sender of how often each symbol is sent
    in each message component (``frequencies[sender, component, symbol]``, fractions of steps);
    right, per component and sender the entropy of the sent symbol ``H(M)`` and the mean entropy
    of the message policy at a step ``H(M | plan)`` (``entropy`` has columns ``sender``,
    ``component``, ``H(M) bits`` and ``H(M | plan) bits``), with the channel's maximum."""
    import numpy as np

    freq = np.asarray(frequencies, dtype=float)
    if freq.ndim != 3 or freq.shape[0] != len(senders):
        raise ValueError(
            f"frequencies must be (senders, components, symbols) with {len(senders)} senders, "
            f"got shape {freq.shape}"
        )
    needed = {"sender", "component", "H(M) bits", "H(M | plan) bits"}
    if not needed <= set(entropy.columns):
        raise ValueError(f"entropy needs the columns {sorted(needed)}, got {list(entropy.columns)}")
    n_send, n_comp, n_sym = freq.shape
    fig, axes = plt.subplots(
        1, n_send + 1, figsize=(4.0 * n_send + 5.6, 3.9), layout="constrained",
        gridspec_kw={"width_ratios": [1.0] * n_send + [1.5]},
    )  # fmt: skip
    top = max(float(freq.max()), 1e-9)
    image = None
    for ax, f, name in zip(axes[:n_send], freq, senders, strict=True):
        image = ax.imshow(f, cmap="magma", vmin=0.0, vmax=top, aspect="auto")
        for c in range(n_comp):
            for s in range(n_sym):
                ax.text(s, c, f"{100 * f[c, s]:.0f}", ha="center", va="center",
                        fontsize="xx-small", color="white" if f[c, s] < 0.6 * top else "black")  # fmt: skip
        ax.set_xticks(range(n_sym))
        ax.set_yticks(range(n_comp))
        ax.set_xlabel("symbol")
        ax.set_ylabel("message component $k$")
        ax.set_title(f"{name}: symbols sent (%)", fontsize="medium")
        ax.grid(False)
    bar = fig.colorbar(image, ax=axes[:n_send], shrink=0.85, format=PercentFormatter(1.0))
    bar.set_label("share of steps")
    ax = axes[-1]
    palette = sns.color_palette("deep", n_send)
    width = 0.8 / n_send
    for n, (colour, name) in enumerate(zip(palette, senders, strict=True)):
        sub = entropy[entropy["sender"] == n].sort_values("component")
        x = sub["component"].to_numpy() + (n - (n_send - 1) / 2) * width
        ax.bar(x, sub["H(M) bits"], width=width, color=colour, alpha=0.35,
               label=f"{name}: $H(M^{{(k)}})$")  # fmt: skip
        ax.bar(x, sub["H(M | plan) bits"], width=width * 0.55, color=colour,
               label=f"{name}: $H(M^{{(k)}} \\mid \\tau)$")  # fmt: skip
    ax.axhline(np.log2(n_sym), color="0.3", ls="--", lw=1.1)
    ax.annotate(f"log2 {n_sym} = {np.log2(n_sym):.0f} bits", (0.99, np.log2(n_sym)),
                xycoords=("axes fraction", "data"), ha="right", va="bottom", fontsize="small",
                xytext=(0, 2), textcoords="offset points")  # fmt: skip
    ax.set_ylim(0, np.log2(n_sym) * 1.18)
    ax.set_xticks(range(n_comp))
    ax.set_xlabel("message component $k$")
    ax.set_ylabel("entropy (bits)")
    ax.set_title("entropy per component", fontsize="medium")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False, fontsize="small")
    return fig


def plot_probe_bars(
    data: pd.DataFrame,
    x: str,
    hue: str,
    y: str = "accuracy",
    col: str | None = None,
    xlabel: str | None = None,
    ylabel: str = "held-out accuracy",
    percent: bool = True,
    panel_inches: float = 5.2,
) -> Figure:
    """Grouped bars of a probe score (one bar per ``hue`` within each ``x``), one panel per
    value of ``col``, each bar labelled with its value."""
    if data.empty:
        raise ValueError("plot_probe_bars needs at least one row")
    panels = list(pd.unique(data[col])) if col is not None else [None]
    hue_order = list(pd.unique(data[hue]))
    fig, axes = plt.subplots(1, len(panels), figsize=(panel_inches * len(panels) + 2.2, 3.9),
                             squeeze=False, sharey=True, layout="constrained")  # fmt: skip
    low = min(0.0, float(data[y].min()))
    for ax, value in zip(axes.flat, panels, strict=True):
        sub = data if value is None else data[data[col] == value]
        sns.barplot(data=sub, x=x, y=y, hue=hue, hue_order=hue_order, ax=ax, errorbar=None,
                    palette="deep")  # fmt: skip
        for container in ax.containers:
            ax.bar_label(container, fontsize="xx-small", padding=1, rotation=90,
                         fmt=(lambda v: f"{100 * v:.0f}%") if percent else "%.2f")  # fmt: skip
        ax.set_ylim(low * 1.1, 1.18)
        if percent:
            ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        ax.set_xlabel(xlabel or x)
        ax.set_ylabel(ylabel)
        if value is not None:
            ax.set_title(str(value), fontsize="medium")
        ax.tick_params(axis="x", labelsize="small")
        if ax is not axes.flat[-1]:
            ax.get_legend().remove()
    sns.move_legend(axes.flat[-1], "upper left", bbox_to_anchor=(1.0, 1.0), title=None,
                    frameon=False)  # fmt: skip
    return fig


def wrap_xticklabels(fig: Figure, width: int = 16) -> Figure:
    """Break long category labels on the x axes of ``fig`` into lines of at most ``width``
    characters, so neighbouring labels (e.g. model names) do not overlap."""
    import textwrap

    for ax in fig.axes:
        labels = [t.get_text() for t in ax.get_xticklabels()]
        if any(labels):
            ax.set_xticks(ax.get_xticks(), [textwrap.fill(t, width) for t in labels])
    return fig
