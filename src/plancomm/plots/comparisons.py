"""Comparison figures: one seed's result under two conditions joined by a line (paired seeds),
and our values against the paper's."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import PercentFormatter

from .style import _reference_lines, hue_colours, other_palette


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
    palette = other_palette(pairs)
    fig, axes = plt.subplots(
        len(rows),
        len(cols),
        figsize=(panel_inches * len(cols) + 1.3, 3.0 * len(rows) + 0.3),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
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
                    ax.plot(
                        one["_pos"],
                        one[y],
                        marker="o",
                        ms=5,
                        lw=1.2,
                        alpha=0.75,
                        color=palette[p],
                        label=f"{pair} {p}",
                    )
            means = sub.groupby(x)[y].mean().reindex(order)
            ax.plot(
                range(len(order)),
                means.to_numpy(),
                marker="D",
                ms=7,
                lw=2.4,
                color="black",
                label=f"mean over {pair}s",
                zorder=5,
            )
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
    hue_order, palette = hue_colours(list(data[hue]))
    fig, axes = plt.subplots(
        1,
        len(panels),
        figsize=(panel_inches * len(panels) + 1.4, 3.6),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    for k, (ax, value) in enumerate(zip(axes.flat, panels, strict=True)):
        ref = paper[paper[col] == value].set_index(x)[y].reindex(order)
        ax.bar(
            range(len(order)),
            ref.to_numpy(),
            width=0.7,
            color="0.82",
            edgecolor="0.45",
            label="paper",
            zorder=1,
        )
        sns.stripplot(
            data=data[data[col] == value],
            x=x,
            y=y,
            hue=hue,
            order=order,
            hue_order=hue_order,
            dodge=True,
            jitter=0.08,
            size=6,
            alpha=0.8,
            palette=palette,
            ax=ax,
            legend=k == len(panels) - 1,
            zorder=3,
        )
        ax.axhline(0, color="0.3", lw=0.8)
        ax.set_title(str(value), fontsize="medium")
        ax.set_xlabel(xlabel or x)
        ax.set_ylabel(ylabel or y)
    last = axes.flat[len(panels) - 1]
    handles, labels = last.get_legend_handles_labels()
    if last.get_legend() is not None:
        last.get_legend().remove()
    fig.legend(handles=handles, labels=labels, loc="outside right center", frameon=False, title=hue)
    return fig
