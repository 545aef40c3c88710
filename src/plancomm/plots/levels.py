"""Reference lines (the random policy, a scripted team, the paper's value) drawn the same way in
every figure, and named in the legend beside the panel rather than written over the data."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from matplotlib.axes import Axes
from matplotlib.lines import Line2D

#: How each reference line of the book is drawn: one style per kind of reference, so that a
#: reader learns once that dotted grey is the random policy.
REFERENCE_STYLES: dict[str, dict] = {
    "random policy": {"color": "0.3", "ls": ":", "lw": 1.4},
    "oracle": {"color": "0.3", "ls": "--", "lw": 1.2},
    "scripted team": {"color": "0.3", "ls": "-.", "lw": 1.2},
    "talking scripted team": {"color": "0.3", "ls": (0, (6, 1.5)), "lw": 1.4},
    "the paper": {"color": "black", "ls": "--", "lw": 1.3},
    "a training length": {"color": "0.1", "ls": (0, (5, 2, 1, 2)), "lw": 1.1},
}


def level_style(name: str, kind: str | None = None) -> dict:
    """The line style of the reference ``name``: its own entry of :data:`REFERENCE_STYLES`, the
    entry ``kind`` names, or the entry whose key ``name`` starts with ("the paper's LDC" is
    drawn as "the paper"); anything else is a ValueError listing the kinds."""
    key = kind or next((k for k in REFERENCE_STYLES if name.startswith(k)), None)
    if key not in REFERENCE_STYLES:
        raise ValueError(
            f"reference line {name!r} has no style: name it after one of "
            f"{sorted(REFERENCE_STYLES)} or pass kind="
        )
    return REFERENCE_STYLES[key]


def level_handles(names: Sequence[str], kinds: Mapping[str, str] | None = None) -> list[Line2D]:
    """Legend entries (nothing drawn) for the reference lines ``names``."""
    kinds = kinds or {}
    return [Line2D([], [], label=n, **level_style(n, kinds.get(n))) for n in names]


def add_to_legend(ax: Axes, handles: Sequence, labels: Sequence[str]) -> None:
    """Append entries to the legend of ``ax`` (a new legend beside the panel if it has none),
    keeping its title, outside the panel on the right."""
    legend = ax.get_legend()
    old_handles = list(legend.legend_handles) if legend else []
    old_labels = [t.get_text() for t in legend.get_texts()] if legend else []
    title = legend.get_title().get_text() if legend else None
    ax.legend(
        [*old_handles, *handles],
        [*old_labels, *labels],
        title=title,
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
        frameon=False,
    )


def draw_levels(
    ax: Axes,
    levels: Mapping[str, float],
    legend: bool = True,
    kinds: Mapping[str, str] | None = None,
) -> None:
    """Horizontal lines at ``levels`` (name -> y) on ``ax``, each in its :func:`level_style`,
    and, with ``legend``, their names added to the legend beside the panel."""
    kinds = kinds or {}
    for name, y in levels.items():
        ax.axhline(y, zorder=1, **level_style(name, kinds.get(name)))
    if legend:
        add_to_legend(ax, level_handles(list(levels), kinds), list(levels))
