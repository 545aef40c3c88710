"""Boards: one state drawn as the environment renders it, panels of boards with a legend, and
an episode replayed as a JavaScript player."""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..env.render import AGENT_COLORS, GOAL_COLOR, render_rgb
from .style import VisionRange, _rgb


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
        nrows,
        ncols,
        figsize=(panel_inches * ncols + extra, panel_inches * nrows + 0.35),
        squeeze=False,
        layout="constrained",
    )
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


class GifAnimation:
    """An animation as GIF bytes, shown by Jupyter as an image and by HTML pages (GitHub, the
    book's site) as a self-contained ``<img>``: no JavaScript, nothing fetched."""

    def __init__(self, gif: bytes, frames: int, caption: str = "") -> None:
        self.gif, self.frames, self.caption = gif, frames, caption

    def _data_uri(self) -> str:
        return "data:image/gif;base64," + base64.b64encode(self.gif).decode("ascii")

    def _repr_html_(self) -> str:
        return f'<img src="{self._data_uri()}" alt="{html.escape(self.caption)}"/>'

    def _repr_mimebundle_(self, include=None, exclude=None) -> dict[str, str]:
        return {
            "text/html": self._repr_html_(),
            "image/gif": base64.b64encode(self.gif).decode("ascii"),
            "text/plain": f"<GIF animation, {self.frames} frames>",
        }


def episode_animation(
    states: Sequence[Sequence[int]],
    grid_size: int,
    vision_range: VisionRange = None,
    titles: Sequence[str] | None = None,
    max_frames: int | None = None,
    fps: float = 3.0,
    panel_inches: float = 3.4,
    dpi: int = 110,
) -> GifAnimation:
    """An episode replayed from its state vectors, one frame per state (at most
    ``max_frames``), as a looping GIF: it renders on GitHub and in the offline site alike."""
    from PIL import Image

    if len(states) == 0:
        raise ValueError("an animation needs at least one state")
    if titles is not None and len(titles) != len(states):
        raise ValueError(f"got {len(titles)} titles for {len(states)} states")
    n = len(states) if max_frames is None else max(1, min(max_frames, len(states)))
    fig = Figure(figsize=(panel_inches, panel_inches + 0.3), layout="constrained", dpi=dpi)
    ax = fig.subplots()
    draw_board(ax, states[0], grid_size, vision_range, titles[0] if titles else None)
    image = ax.images[0]
    fig.draw_without_rendering()  # lay the figure out once, then freeze it: frames must not
    fig.set_layout_engine("none")  # shift when the title's text changes
    canvas = FigureCanvasAgg(fig)
    frames = []
    for i in range(n):
        image.set_data(render_rgb(states[i], grid_size, vision_range))
        if titles is not None:
            ax.set_title(titles[i], fontsize="medium")
        canvas.draw()
        frames.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3]))
    buf = io.BytesIO()
    frames[0].save(
        buf,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=int(1000 / fps),
        loop=0,
        disposal=1,
    )
    caption = titles[0] if titles else "episode"
    return GifAnimation(buf.getvalue(), n, f"an episode, {n} frames ({caption} first)")
