"""The figures of chapter 06 (Table 5 as the grid grows): the scripted references, learning
curves with their reference lines, Table 5 beside the paper, and the message ablations.

Each function takes the data the chapter has already computed and returns a Figure; colours
are the book's (one per model, :func:`~plancomm.plots.other_palette` for anything else) and
every reference line is drawn by :mod:`plancomm.plots.levels`."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import EngFormatter, PercentFormatter

from .comparisons import plot_against_paper
from .figures import plot_seed_results
from .levels import draw_levels, level_handles, level_style
from .style import hue_colours, other_palette, wrap_xticklabels

#: The kind of every vertical line these figures draw (see :data:`REFERENCE_STYLES`).
LENGTH_KIND = "a training length"


def _kinds(levels: Mapping, lengths: Mapping) -> dict[str, str]:
    """Reference names that do not start with a kind of :data:`REFERENCE_STYLES` get theirs:
    a training length for the vertical lines, a scripted team for the rest."""
    kinds = {name: LENGTH_KIND for name in lengths}
    for name in levels:
        try:
            level_style(name)
        except ValueError:
            kinds[name] = "scripted team"
    return kinds


def plot_scripted_references(data: pd.DataFrame, order: Sequence[str]) -> Figure:
    """Success rate (left) and steps of the successful episodes (right) per policy (``order``),
    one bar per grid (``setting``); ``data`` has the columns ``policy``, ``setting``,
    ``success_rate`` and ``avg_steps``."""
    if data.empty:
        raise ValueError("plot_scripted_references needs at least one row")
    palette = other_palette(list(data["setting"]))
    fig, axes = plt.subplots(1, 2, figsize=(11.5, 3.6), layout="constrained")
    for ax, y, label in (
        (axes[0], "success_rate", "success rate"),
        (axes[1], "avg_steps", "steps to success (successful episodes)"),
    ):
        sns.barplot(
            data=data,
            x="policy",
            y=y,
            hue="setting",
            order=list(order),
            palette=palette,
            ax=ax,
            legend=ax is axes[1],
        )
        ax.set_xlabel("policy")
        ax.set_ylabel(label)
    axes[0].yaxis.set_major_formatter(PercentFormatter(1.0))
    sns.move_legend(axes[1], "upper left", bbox_to_anchor=(1.0, 1.0), title="grid", frameon=False)
    wrap_xticklabels(fig, width=12)
    return fig


def plot_training_curves(
    curves: pd.DataFrame,
    panel: str,
    levels: Mapping[object, Mapping[str, float]],
    lengths: Mapping[str, float] | None = None,
    panel_order: Sequence | None = None,
    ncols: int = 3,
) -> Figure:
    """Training success against environment steps, one panel per value of ``panel`` (in
    ``panel_order``), one colour per model (``model`` holds display names): the mean over seeds
    with a 95% bootstrap band (no band for a single seed). ``levels[value]`` are the horizontal
    reference lines of that panel (name -> success), ``lengths`` the vertical ones (name ->
    env steps), drawn where the curves reach them; all are named once in the legend."""
    if curves.empty:
        raise ValueError("plot_training_curves needs at least one row")
    present = list(dict.fromkeys(curves[panel]))
    panels = [p for p in (panel_order or []) if p in present] or present
    hue_order, palette = hue_colours(list(curves["model"]))
    lengths = dict(lengths or {})
    ncols = min(ncols, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(4.3 * ncols + 2.8, 3.3 * nrows + 0.2),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    top = float(curves["env_steps"].max())
    drawn = {name: x for name, x in lengths.items() if top >= 0.98 * x}
    shown: list[str] = []
    kinds = _kinds({n: 0 for lv in levels.values() for n in lv}, lengths)
    for ax, value in zip(axes.flat, panels, strict=False):
        sub = curves[curves[panel] == value]
        single = sub.groupby("model")["run_id"].nunique().max() < 2 if "run_id" in sub else True
        sns.lineplot(
            data=sub,
            x="env_steps",
            y="success_rate",
            hue="model",
            hue_order=hue_order,
            palette=palette,
            errorbar=None if single else ("ci", 95),
            seed=0,
            ax=ax,
            legend=False,
        )
        draw_levels(ax, dict(levels.get(value, {})), legend=False, kinds=kinds)
        shown += list(levels.get(value, {}))
        for name, x in drawn.items():
            ax.axvline(x, zorder=1, **level_style(name, LENGTH_KIND))
        ax.set_xlim(0, 1.02 * top)
        ax.set_ylim(-0.02, 1.05)
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))
        ax.set_title(str(value), fontsize="medium")
        ax.set_xlabel("environment steps")
        ax.set_ylabel("training success rate")
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    names = list(dict.fromkeys(shown)) + list(drawn)
    handles = [Line2D([], [], color=palette[m], lw=2, label=m) for m in hue_order]
    handles += level_handles(names, kinds)
    fig.legend(handles=handles, loc="outside right upper", frameon=False)
    return fig


def plot_table5_against_paper(
    dots: pd.DataFrame,
    paper: pd.DataFrame,
    levels: Mapping[str, Mapping[str, float]],
    order: Sequence[str],
    hue: str = "training",
) -> Figure:
    """Per-seed greedy success (``dots``: ``setting``, ``model``, ``hue``, ``success_rate``)
    over the paper's bars (``paper``: ``setting``, ``model``, ``success_rate``), one panel per
    grid, with the reference lines ``levels[setting]`` (name -> success) named in the legend."""
    fig = plot_against_paper(
        dots,
        paper,
        x="model",
        y="success_rate",
        hue=hue,
        col="setting",
        order=list(order),
        xlabel="model",
        ylabel="greedy success rate",
        panel_inches=5.2,
    )
    kinds = _kinds({n: 0 for lv in levels.values() for n in lv}, {})
    names: list[str] = []
    for ax, setting in zip(fig.axes, dict.fromkeys(dots["setting"]), strict=False):
        ax.set_ylim(-0.02, 1.05)
        ax.yaxis.set_major_formatter(PercentFormatter(1.0))
        draw_levels(ax, dict(levels.get(setting, {})), legend=False, kinds=kinds)
        names += list(levels.get(setting, {}))
    legend = fig.legends[0]
    handles, title = list(legend.legend_handles), legend.get_title().get_text()
    labels = [t.get_text() for t in legend.get_texts()]
    legend.remove()
    extra = level_handles(list(dict.fromkeys(names)), kinds)
    fig.legend(
        handles=handles + extra,
        labels=labels + [h.get_label() for h in extra],
        loc="outside right center",
        frameon=False,
        title=title,
    )
    wrap_xticklabels(fig, width=13)
    return fig


def plot_ablation_effects(
    effect: pd.DataFrame, threshold: float, threshold_label: str = "formed-protocol threshold"
) -> Figure:
    """The change in success (points) each message ablation makes, per row (``row``, short
    labels) and seed, one panel per talking ``model``, with the ``threshold`` (points) as a
    dashed line named in the legend. Long row labels are wrapped so that neighbours do not run
    together."""
    models = list(dict.fromkeys(effect["model"]))
    rows = list(dict.fromkeys(effect["row"]))
    fig = plot_seed_results(
        effect,
        x="row",
        y="change (points)",
        hue="ablation",
        col="model",
        percent=False,
        references={m: [(threshold, threshold_label)] for m in models},
        xlabel="Table 5 row",
        ylabel="change in success (points)",
        panel_inches=max(5.0, 1.15 * len(rows)),
        references_in_legend=True,
    )
    wrap_xticklabels(fig, width=10)
    return fig
