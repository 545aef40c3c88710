"""Statistics figures: success bars, histograms, learning-rate schedules, learning curves and
per-seed results (paired seeds and our values against the paper's: :mod:`.comparisons`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import EngFormatter, PercentFormatter

from .style import REFERENCE_STYLE, _reference_lines, hue_colours, other_palette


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
    hue_order, palette = hue_colours(list(data[hue]))
    sns.barplot(
        data=data, x=x, y=y, hue=hue, hue_order=hue_order, ax=ax, errorbar=None, palette=palette
    )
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
    hue_order, palette = hue_colours(list(data[hue])) if hue is not None else (None, None)
    fig, axes = plt.subplots(
        1,
        len(panels),
        figsize=(panel_inches * len(panels), 3.4),
        squeeze=False,
        layout="constrained",
    )
    for ax, value in zip(axes.flat, panels, strict=True):
        sub = data[data[col] == value]
        sns.histplot(
            data=sub,
            x=x,
            hue=hue,
            hue_order=hue_order,
            stat="probability",
            common_norm=False,
            binwidth=None if discrete else binwidth,
            discrete=discrete,
            element="step",
            alpha=0.25,
            ax=ax,
            palette=palette,
        )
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
                label,
                (ref_x, 0.97 - 0.09 * k),
                xycoords=("data", "axes fraction"),
                ha="right" if right_half else "left",
                va="top",
                fontsize="small",
                xytext=(-4 if right_half else 4, 0),
                textcoords="offset points",
                bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8},
            )
        ax.set_title(str(value), fontsize="medium")
        ax.set_xlabel(xlabel or x)
        ax.set_ylabel(ylabel)
    return fig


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
    fig, ax = plt.subplots(figsize=(8.4, 3.6), layout="constrained")
    order = list(pd.unique(data[hue]))
    sns.lineplot(
        data=data,
        x=x,
        y=y,
        hue=hue,
        hue_order=order,
        style=hue,
        style_order=order,
        ax=ax,
        palette=other_palette(order),
        errorbar=None,
        lw=2,
    )
    if log_y:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    sns.move_legend(ax, "upper left", bbox_to_anchor=(1.01, 1.0), title=None, frameon=False)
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
    hue_order, palette = hue_colours(list(data[hue]))
    fig, axes = plt.subplots(
        1,
        len(panels),
        figsize=(panel_inches * len(panels) + 1.2, 3.6),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    for k, (ax, value) in enumerate(zip(axes.flat, panels, strict=True)):
        sub = data[data[col] == value]
        sns.lineplot(
            data=sub,
            x=x,
            y=y,
            hue=hue,
            hue_order=hue_order,
            errorbar=("ci", 95),
            seed=0,
            ax=ax,
            palette=palette,
            legend=k == len(panels) - 1,
        )
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))
        if percent:
            ax.set_ylim(-0.02, 1.05)
            ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        _reference_lines(ax, (references or {}).get(value, ()))
        ax.set_title(str(value), fontsize="medium")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
    legend_ax = axes.flat[len(panels) - 1]
    sns.move_legend(legend_ax, "upper left", bbox_to_anchor=(1.0, 1.0), title=hue, frameon=False)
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
    references_in_legend: bool = False,
) -> Figure:
    """One dot per row (e.g. per seed) and, beside the dots, the mean with its 95% bootstrap
    CI, grouped by ``x`` and coloured by ``hue``; one panel per value of ``col`` (if given).
    ``references[panel]`` (``None`` without ``col``) lists ``(y, label)`` horizontal lines,
    labelled on the panel or, with ``references_in_legend``, named once in the legend (where
    a label on the panel would sit on the data)."""
    if data.empty:
        raise ValueError("plot_seed_results needs at least one row")
    panels = list(pd.unique(data[col])) if col is not None else [None]
    order, (hue_order, palette) = list(pd.unique(data[x])), hue_colours(list(data[hue]))
    fig, axes = plt.subplots(
        1,
        len(panels),
        figsize=(panel_inches * len(panels) + 1.2, 3.6),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    for k, (ax, value) in enumerate(zip(axes.flat, panels, strict=True)):
        sub = data if col is None else data[data[col] == value]
        sns.stripplot(
            data=sub,
            x=x,
            y=y,
            hue=hue,
            order=order,
            hue_order=hue_order,
            dodge=len(hue_order) > 1,
            jitter=0.12,
            alpha=0.55,
            size=6,
            palette=palette,
            ax=ax,
            legend=False,
        )
        sns.pointplot(
            data=sub,
            x=x,
            y=y,
            hue=hue,
            order=order,
            hue_order=hue_order,
            dodge=0.4 if len(hue_order) > 1 else False,
            errorbar=("ci", 95),
            seed=0,
            linestyle="none",
            marker="D",
            markersize=7,
            capsize=0.08,
            palette=palette,
            ax=ax,
            legend=k == len(panels) - 1,
        )
        if percent:
            ax.set_ylim(-0.02, 1.08)
            ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        _reference_lines(ax, (references or {}).get(value, ()), annotate=not references_in_legend)
        if value is not None:
            ax.set_title(str(value), fontsize="medium")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
    last = axes.flat[len(panels) - 1]
    sns.move_legend(last, "upper left", bbox_to_anchor=(1.0, 1.0), title=hue, frameon=False)
    named = list(dict.fromkeys(label for refs in (references or {}).values() for _, label in refs))
    if references_in_legend and named:
        legend = last.get_legend()
        handles = [*legend.legend_handles, *(Line2D([], [], **REFERENCE_STYLE) for _ in named)]
        labels = [t.get_text() for t in legend.get_texts()] + named
        last.legend(
            handles, labels, loc="upper left", bbox_to_anchor=(1.0, 1.0), title=hue, frameon=False
        )
    return fig
