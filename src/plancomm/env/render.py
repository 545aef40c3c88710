"""Drawing the board: an RGB image (agents blue and red, goals green, vision windows tinted) or
a text board. Both take the global state vector, so they draw any state, live or replayed."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

RENDER_MODES = ("rgb_array", "ansi")
AGENT_COLORS = ((31, 119, 180), (214, 39, 40))  # blue, red (matplotlib's tab10)
GOAL_COLOR = (44, 160, 44)  # green
BACKGROUND = (250, 250, 250)
GRID_LINE = (200, 200, 200)


def _cells(state: Sequence[int]) -> list[tuple[int, int]]:
    s = [int(v) for v in state]
    if len(s) != 8:
        raise ValueError(f"a state has 8 integers, got {len(s)}")
    return [(s[0], s[1]), (s[2], s[3]), (s[4], s[5]), (s[6], s[7])]


def render_rgb(
    state: Sequence[int], grid_size: int, vision_range: int | None = None, cell_px: int = 24
) -> np.ndarray:
    """The board as an ``(X * cell_px, X * cell_px, 3)`` uint8 image.

    Goals are green squares, agents blue (agent 0) and red (agent 1) discs; two agents on one
    cell share it as two half-discs. With partial observability each agent's vision window is
    tinted in its colour.
    """
    a0, a1, g0, g1 = _cells(state)
    size = grid_size * cell_px
    img = np.empty((size, size, 3), dtype=np.float32)
    img[:] = BACKGROUND
    if vision_range is not None:
        for (r, c), color in zip((a0, a1), AGENT_COLORS, strict=True):
            r0, r1 = max(r - vision_range, 0), min(r + vision_range, grid_size - 1) + 1
            c0, c1 = max(c - vision_range, 0), min(c + vision_range, grid_size - 1) + 1
            win = img[r0 * cell_px : r1 * cell_px, c0 * cell_px : c1 * cell_px]
            win[:] = 0.82 * win + 0.18 * np.asarray(color, dtype=np.float32)
    pad = max(cell_px // 8, 1)
    for r, c in (g0, g1):
        img[
            r * cell_px + pad : (r + 1) * cell_px - pad, c * cell_px + pad : (c + 1) * cell_px - pad
        ] = GOAL_COLOR
    yy, xx = np.mgrid[0:cell_px, 0:cell_px] + 0.5
    centre = cell_px / 2
    disc = (yy - centre) ** 2 + (xx - centre) ** 2 <= (0.36 * cell_px) ** 2
    shared = a0 == a1
    for i, ((r, c), color) in enumerate(zip((a0, a1), AGENT_COLORS, strict=True)):
        mask = disc if not shared else disc & ((xx < centre) if i == 0 else (xx >= centre))
        block = img[r * cell_px : (r + 1) * cell_px, c * cell_px : (c + 1) * cell_px]
        block[mask] = color
    img[::cell_px, :] = GRID_LINE
    img[:, ::cell_px] = GRID_LINE
    img[-1, :] = GRID_LINE
    img[:, -1] = GRID_LINE
    return img.astype(np.uint8)


def render_ansi(state: Sequence[int], grid_size: int, vision_range: int | None = None) -> str:
    """The board as text: ``.`` empty, ``G`` goal, ``0``/``1`` an agent, ``A``/``B`` agent 0/1
    on a goal, ``X`` both agents on one cell, and a legend line."""
    a0, a1, g0, g1 = _cells(state)
    rows = [["." for _ in range(grid_size)] for _ in range(grid_size)]
    for r, c in (g0, g1):
        rows[r][c] = "G"
    for i, (r, c) in enumerate((a0, a1)):
        rows[r][c] = ("A", "B")[i] if (r, c) in (g0, g1) else str(i)
    if a0 == a1:
        rows[a0[0]][a0[1]] = "X"
    view = "full view" if vision_range is None else f"vision range {vision_range}"
    legend = f"{grid_size}x{grid_size}, {view}; 0/1 agents, G goals, A/B agent on goal, X shared"
    return "\n".join(" ".join(row) for row in rows) + "\n" + legend
