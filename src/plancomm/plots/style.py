"""The look every figure shares: the seaborn theme, the one model order and model colours, and
small helpers (colour conversion, labelled reference lines, wrapped tick labels)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import seaborn as sns
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..names import MODELS

VisionRange = int | None
Colour = tuple[float, float, float]

#: The three agents of the paper, in the order every table and figure shows them.
MODEL_ORDER: tuple[str, ...] = MODELS
#: One colour per model: seaborn's "deep" palette in ``MODEL_ORDER``, which is what the figures
#: give the models when they appear in that order.
MODEL_COLORS: dict[str, Colour] = dict(
    zip(MODEL_ORDER, (tuple(c) for c in sns.color_palette("deep", len(MODEL_ORDER))), strict=True)
)


#: Resolution of every figure of the book (inline and saved): sharp enough for slides.
FIGURE_DPI = 150


def plain_float(x: float) -> str:
    """A number for a table: four significant digits written out (``0.0008``, ``5.327``),
    large ones whole (``12,345,678``), scientific notation only below 1e-4 (a p-value), never
    ``8.000e-04`` for a rate."""
    if x != x or x in (float("inf"), float("-inf")):
        return str(x)
    if x == 0:
        return "0"
    if abs(float(f"{x:.4g}")) < 1e-4:  # as written: 0.99999e-4 reads 0.0001, not 1.00e-04
        return f"{x:.2e}"
    if abs(x) >= 1000:  # counts: every digit, grouped
        return f"{x:,.0f}"
    return np.format_float_positional(x, precision=4, unique=False, fractional=False, trim="-")


def set_style() -> None:
    """The book's look: seaborn's whitegrid theme at notebook scale, figures at
    :data:`FIGURE_DPI`, and tables whose floats read as :func:`plain_float` writes them."""
    import matplotlib as mpl
    import pandas as pd

    sns.set_theme(context="notebook", style="whitegrid")
    mpl.rcParams["figure.dpi"] = FIGURE_DPI
    mpl.rcParams["savefig.dpi"] = FIGURE_DPI
    pd.set_option("display.float_format", plain_float)


#: Colours for everything that is not a model (seeds, schemes, settings, probe sources,
#: ablations): seaborn's "deep" palette without its first three colours, which are the models'.
OTHER_COLORS: tuple[Colour, ...] = tuple(tuple(c) for c in sns.color_palette("deep", 10)[3:])
#: The two update schemes keep their colours in every figure.
SCHEME_COLORS: dict[str, Colour] = {"rolling": OTHER_COLORS[1], "episode": OTHER_COLORS[2]}


def other_palette(values: Sequence[object]) -> dict[object, Colour]:
    """Colours for a hue that is not the models, from :data:`OTHER_COLORS` in order of
    appearance (a hue with more values than colours reuses them with a seaborn "husl" set)."""
    unique = list(dict.fromkeys(values))
    colours = list(OTHER_COLORS)
    if len(unique) > len(colours):
        colours = [tuple(c) for c in sns.color_palette("husl", len(unique))]
    return dict(zip(unique, colours[: len(unique)], strict=True))


def model_palette(names: Mapping[str, str] | None = None) -> dict[str, Colour]:
    """``MODEL_COLORS`` keyed by model id or, with ``names`` (e.g. ``paper.MODEL_NAMES``), by
    each model's display name, in ``MODEL_ORDER``: pass it as a seaborn ``palette``."""
    if names is None:
        return dict(MODEL_COLORS)
    return {names[m]: MODEL_COLORS[m] for m in MODEL_ORDER if m in names}


def hue_colours(values: Sequence[object]) -> tuple[list, dict | str]:
    """The order and palette for a hue: model ids or display names (``paper.MODEL_NAMES`` or
    any name that starts with a model's, e.g. "LDC, 2 x 6 symbols") get ``MODEL_ORDER`` and
    ``MODEL_COLORS``, the same in every figure (when each model appears once); any other hue
    keeps its order of appearance and :func:`other_palette`'s colours, except the update
    schemes, which keep :data:`SCHEME_COLORS` in every figure."""
    from ..paper import MODEL_NAMES

    prefixes = {
        **{m: m for m in MODEL_ORDER},
        **{v: m for m, v in MODEL_NAMES.items()},
        "No communication": "nocomm",
        "LDC": "ldc",
        "Intention Comm": "ic",
    }
    unique = list(dict.fromkeys(values))
    if unique and set(unique) <= set(SCHEME_COLORS):  # the update schemes: their own colours
        return unique, {v: SCHEME_COLORS[v] for v in unique}

    def model_of(value: object) -> str | None:
        text = str(value)
        hits = [m for p, m in prefixes.items() if text == p or text.startswith(p)]
        return hits[0] if hits else None

    models = [model_of(v) for v in unique]
    if not unique or any(m is None for m in models) or len(set(models)) < len(models):
        return unique, other_palette(unique)  # not models (or one twice): not models' colours
    order = sorted(unique, key=lambda v: (MODEL_ORDER.index(model_of(v)), unique.index(v)))
    return order, {v: MODEL_COLORS[model_of(v)] for v in order}


def _rgb(color: Sequence[int]) -> tuple[float, ...]:
    return tuple(c / 255 for c in color)


#: How an unnamed reference line is drawn (``_reference_lines``).
REFERENCE_STYLE = {"color": "0.35", "ls": "--", "lw": 1.1}


def _reference_lines(ax: Axes, refs: Sequence[tuple[float, str]], annotate: bool = True) -> None:
    """Dashed horizontal lines at ``y`` with their labels at the right end of the panel,
    above the line or, near the top of the panel, below it (with ``annotate`` False, the lines
    only: the caller names them in the legend)."""
    bottom, top = ax.get_ylim()
    for ref_y, label in refs:
        ax.axhline(ref_y, zorder=1, **REFERENCE_STYLE)
        if not annotate:
            continue
        below = ref_y > bottom + 0.9 * (top - bottom)
        ax.annotate(
            label,
            (0.99, ref_y),
            xycoords=("axes fraction", "data"),
            ha="right",
            va="top" if below else "bottom",
            fontsize="small",
            color="0.25",
            xytext=(0, -2 if below else 2),
            textcoords="offset points",
        )


def wrap_xticklabels(fig: Figure, width: int = 16) -> Figure:
    """Break long category labels on the x axes of ``fig`` into lines of at most ``width``
    characters, so neighbouring labels (e.g. model names) do not overlap."""
    import textwrap

    for ax in fig.axes:
        labels = [t.get_text() for t in ax.get_xticklabels()]
        if any(labels):
            ax.set_xticks(ax.get_xticks(), [textwrap.fill(t, width) for t in labels])
    return fig
