"""The capacity study's figures (chapter 04, the paper's Table 6): the grid of symbols per token
N_sym by tokens per message N_comp against the paper's, success against message-space size, and
the effects of N_sym and N_comp (the labels write the symbols of ``book/notation.md``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import PercentFormatter

from .style import _reference_lines, other_palette


def _capacity_axes(ax: Axes, ranges: Sequence[int], counts: Sequence[int]) -> None:
    """Ticks of an N_sym x N_comp grid: rows the message range 0..N_sym-1, columns the tokens
    per message N_comp."""
    ax.set_xticks(range(len(counts)), [str(m) for m in counts])
    ax.set_yticks(range(len(ranges)), [f"0-{k - 1}" for k in ranges])
    ax.set_xlabel("tokens per message $N_{comp}$")
    ax.set_ylabel("message range ($N_{sym}$ symbols per token)")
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
    """Two N_sym x N_comp grids side by side. Left, ours: each cell is coloured by the mean of
    ``value`` over its rows (e.g. one per seed) and annotated with that mean and with how many of
    its rows have ``flag`` set ("3/5", rows called ``count_label`` in the title); a cell without
    rows says "no runs". Right, the paper's Yes/No (``paper_grid[(k, m)]``), "not in paper"
    where it has no entry; ``notes[(k, m)]`` adds a marker to a paper cell. Rows are N_sym (the
    message range 0..N_sym-1), columns N_comp (tokens per message). The right panel shares the
    left one's rows and leaves them unlabelled: its label would meet the colour bar."""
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
    )
    top = max(float(np.nanmax(mean)) if np.isfinite(mean).any() else 0.0, 0.01)
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.92")
    image = ours.imshow(np.ma.masked_invalid(mean), cmap=cmap, vmin=0.0, vmax=top, aspect="auto")
    for i, k in enumerate(ranges):
        for j, m in enumerate(counts):
            if (k, m) not in stats.index:
                ours.text(
                    j, i, "no runs", ha="center", va="center", fontsize="x-small", color="0.4"
                )
                continue
            s = stats.loc[(k, m)]
            dark = mean[i, j] < 0.6 * top
            ours.text(
                j,
                i,
                f"{100 * mean[i, j]:.1f}%\n{int(s[(flag, 'sum')])}/{int(s[(flag, 'count')])}",
                ha="center",
                va="center",
                fontsize="x-small",
                color="white" if dark else "black",
            )
    bar = fig.colorbar(image, ax=ours, format=PercentFormatter(1.0), shrink=0.9)
    bar.set_label(value_label)
    _capacity_axes(ours, ranges, counts)
    ours.set_title(
        f"ours: {value_label}\n({flag} {count_label} / {count_label})", fontsize="medium"
    )
    colours = {True: (0.55, 0.8, 0.55), False: (0.93, 0.75, 0.72), None: (1.0, 1.0, 1.0)}
    grid = np.array([[colours[paper_grid.get((k, m))] for m in counts] for k in ranges])
    theirs.imshow(grid, aspect="auto")
    for i, k in enumerate(ranges):
        for j, m in enumerate(counts):
            v = paper_grid.get((k, m))
            label = "not in paper" if v is None else ("Yes" if v else "No")
            label += (notes or {}).get((k, m), "")
            theirs.text(
                j, i, label, ha="center", va="center", fontsize="x-small" if v is None else "small"
            )
    _capacity_axes(theirs, ranges, counts)
    theirs.set_ylabel("")  # the rows of the left panel: its label would meet the colour bar's
    theirs.set_title("paper (Table 6): converged to > 1% success", fontsize="medium")
    return fig


def plot_capacity_scatter(
    data: pd.DataFrame,
    x: str = "message_bits",
    y: str = "success_rate",
    hue: str = "message_range",
    group: Sequence[str] = ("message_range", "message_count"),
    references: Sequence[tuple[float, str]] = (),
    xlabel: str = "message-space size, $N_{comp} \\, \\log_2 N_{sym}$ bits",
    ylabel: str = "greedy success rate",
    hue_label: str = "$N_{sym}$",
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
    palette = list(other_palette(levels).values())
    for colour, level in zip(palette, levels, strict=True):
        sub = data[data[hue] == level]
        ax.scatter(
            sub[x] + rng.uniform(-jitter, jitter, len(sub)),
            sub[y],
            s=16,
            alpha=0.5,
            color=colour,
            lw=0,
        )
        means = sub.groupby(list(group))[[x, y]].mean()
        ax.scatter(
            means[x],
            means[y],
            s=60,
            marker="D",
            color=colour,
            edgecolor="0.15",
            lw=0.8,
            label=f"{hue_label} = {level}",
            zorder=3,
        )
    if percent:
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
    for n, (ref_y, label) in enumerate(references):
        ax.axhline(ref_y, color="0.35", ls="--" if n % 2 == 0 else ":", lw=1.1, zorder=1)
        ax.annotate(
            label,
            (0.99 if n % 2 == 0 else 0.01, ref_y),
            xycoords=("axes fraction", "data"),
            ha="right" if n % 2 == 0 else "left",
            va="bottom",
            fontsize="small",
            color="0.25",
            xytext=(0, 2),
            textcoords="offset points",
        )
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
        frameon=False,
        title="dots: seeds\ndiamonds: means",
    )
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
    """Two panels: ``y`` against the tokens per message N_comp with one line per N_sym, and
    against the symbols per token N_sym with one line per N_comp; each line is the mean over rows (seeds) with a 95%
    bootstrap CI band, and the rows are drawn as dots. Both x axes are logarithmic."""
    if data.empty:
        raise ValueError("plot_capacity_effects needs at least one row")
    fig, axes = plt.subplots(
        1, 2, figsize=(2 * panel_inches + 1.6, 3.7), sharey=True, layout="constrained"
    )
    for ax, (x, line, xlabel, line_label) in zip(
        axes,
        (
            (m, k, "tokens per message $N_{comp}$", "$N_{sym}$"),
            (k, m, "symbols per token $N_{sym}$", "$N_{comp}$"),
        ),
        strict=True,
    ):
        levels = sorted(pd.unique(data[line]))
        palette = other_palette(levels)
        sns.lineplot(
            data=data,
            x=x,
            y=y,
            hue=line,
            hue_order=levels,
            palette=palette,
            marker="o",
            errorbar=("ci", 95),
            seed=0,
            ax=ax,
        )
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
        ax.legend(
            title=line_label,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            frameon=False,
            fontsize="small",
        )  # off the data
    return fig
