"""Intention Communication's analysis figures (chapter 05): attention maps over the plan,
how the message channel is used, and probe scores as bars."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure
from matplotlib.ticker import PercentFormatter

from .style import other_palette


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
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(2.9 * ncols + 1.0, 2.8 * nrows + 0.4),
        squeeze=False,
        layout="constrained",
    )
    image = None
    for ax, a, title in zip(axes.flat, arrays, titles, strict=False):
        h = a.shape[0]
        image = ax.imshow(a, cmap="viridis", vmin=0.0, vmax=1.0)
        for i in range(h):
            for j in range(h):
                ax.text(
                    j,
                    i,
                    f"{a[i, j]:.2f}",
                    ha="center",
                    va="center",
                    fontsize="small",
                    color="white" if a[i, j] < 0.6 else "black",
                )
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
    frequencies: Any,
    entropy: pd.DataFrame,
    senders: Sequence[str] = ("agent 0", "agent 1"),
    min_bits: float = 1e-3,
) -> Figure:
    """How the channel is used. Left, one heatmap per sender of how often each symbol is sent
    in each message component (``frequencies[sender, component, symbol]``, fractions of steps),
    its colour bar below them; right, per component and sender the entropy of the sent symbol
    ``H(M)`` and the mean entropy of the message policy at a step ``H(M | plan)`` (``entropy``
    has columns ``sender``, ``component``, ``H(M) bits`` and ``H(M | plan) bits``), with the
    channel's maximum. The entropy panel is left out when no entropy reaches ``min_bits``: a
    panel of empty bars shows nothing the heatmaps do not (every row one symbol at 100%)."""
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
    with_entropy = float(entropy[["H(M) bits", "H(M | plan) bits"]].to_numpy().max()) >= min_bits
    fig, axes = plt.subplots(
        1,
        n_send + with_entropy,
        figsize=(4.0 * n_send + 5.6 * with_entropy + 0.4, 4.6),
        layout="constrained",
        gridspec_kw={"width_ratios": [1.0] * n_send + [1.5] * with_entropy},
        squeeze=False,
    )
    axes = axes[0]
    top = max(float(freq.max()), 1e-9)
    image = None
    for ax, f, name in zip(axes[:n_send], freq, senders, strict=True):
        image = ax.imshow(f, cmap="magma", vmin=0.0, vmax=top, aspect="auto")
        for c in range(n_comp):
            for s in range(n_sym):
                ax.text(
                    s,
                    c,
                    f"{100 * f[c, s]:.0f}",
                    ha="center",
                    va="center",
                    fontsize="xx-small",
                    color="white" if f[c, s] < 0.6 * top else "black",
                )
        ax.set_xticks(range(n_sym))
        ax.set_yticks(range(n_comp))
        ax.set_xlabel("symbol")
        ax.set_ylabel("message component $k$")
        ax.set_title(f"{name}: symbols sent (%)", fontsize="medium")
        ax.grid(False)
    bar = fig.colorbar(
        image, ax=axes[:n_send], location="bottom", shrink=0.6, format=PercentFormatter(1.0)
    )
    bar.set_label("share of steps")
    if not with_entropy:
        return fig
    ax = axes[-1]
    palette = list(other_palette(senders).values())
    width = 0.8 / n_send
    for n, (colour, name) in enumerate(zip(palette, senders, strict=True)):
        sub = entropy[entropy["sender"] == n].sort_values("component")
        x = sub["component"].to_numpy() + (n - (n_send - 1) / 2) * width
        ax.bar(
            x,
            sub["H(M) bits"],
            width=width,
            color=colour,
            alpha=0.35,
            label=f"{name}: $H(M^{{(c)}})$",
        )
        ax.bar(
            x,
            sub["H(M | plan) bits"],
            width=width * 0.55,
            color=colour,
            label=f"{name}: $H(M^{{(c)}} \\mid \\tau)$",
        )
    ax.axhline(np.log2(n_sym), color="0.3", ls="--", lw=1.1)
    ax.annotate(
        f"log2 {n_sym} = {np.log2(n_sym):.0f} bits",
        (0.99, np.log2(n_sym)),
        xycoords=("axes fraction", "data"),
        ha="right",
        va="bottom",
        fontsize="small",
        xytext=(0, 2),
        textcoords="offset points",
    )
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
    fig, axes = plt.subplots(
        1,
        len(panels),
        figsize=(panel_inches * len(panels) + 2.2, 3.9),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    low = min(0.0, float(data[y].min()))
    for ax, value in zip(axes.flat, panels, strict=True):
        sub = data if value is None else data[data[col] == value]
        sns.barplot(
            data=sub,
            x=x,
            y=y,
            hue=hue,
            hue_order=hue_order,
            ax=ax,
            errorbar=None,
            palette=other_palette(hue_order),
        )
        for container in ax.containers:
            ax.bar_label(
                container,
                fontsize="xx-small",
                padding=1,
                rotation=90,
                fmt=(lambda v: f"{100 * v:.0f}%") if percent else "%.2f",
            )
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
    sns.move_legend(
        axes.flat[-1], "upper left", bbox_to_anchor=(1.0, 1.0), title=None, frameon=False
    )
    return fig
