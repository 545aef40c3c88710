"""The architecture diagrams of chapters 03 (LDC) and 05 (Intention Communication). Every
size in their labels (widths, layers, frames, horizon, message space) comes from a config, so the
drawings follow the model that was trained."""

from __future__ import annotations

from collections.abc import Sequence
from types import SimpleNamespace
from typing import Any, Protocol

import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..env.render import AGENT_COLORS, GOAL_COLOR
from ..names import NUM_ACTIONS
from .style import _rgb

#: Width of the IC encoder's embedding of one received symbol (``agents.intention.Encoder``'s
#: ``d_embed``; not a training setting).
_D_EMBED = 8


class ArchitectureConfig(Protocol):
    """What the diagrams read from a config (``plancomm.config.Config`` has all of it)."""

    hidden: int
    layers: int
    frames: int
    horizon: int
    message_count: int
    message_range: int


def _sizes(cfg: ArchitectureConfig | None, model: str) -> SimpleNamespace:
    """The six sizes of ``cfg``; without one, the defaults of ``Config(model=model)`` (each
    model's own message space: LDC's single bit, Intention Communication's 8 x 8)."""
    fields = ("hidden", "layers", "frames", "horizon", "message_count", "message_range")
    if cfg is None:
        from ..config import Config

        cfg = Config(model=model)
    return SimpleNamespace(**{f: int(getattr(cfg, f)) for f in fields})


def _frames(frames: int) -> str:
    return "last frame" if frames == 1 else f"last {frames} frames"


def _box(
    ax: Axes,
    x: float,
    y: float,
    w: float,
    h: float,
    text: str,
    color: Any,
    fontsize: str = "small",
    alpha: float = 0.18,
) -> None:
    """A rounded box centred at ``(x, y)`` with ``text`` in it."""
    from matplotlib.patches import FancyBboxPatch

    ax.add_patch(
        FancyBboxPatch(
            (x - w / 2, y - h / 2),
            w,
            h,
            boxstyle="round,pad=0.02,rounding_size=0.12",
            facecolor=(*color[:3], alpha),
            edgecolor=color,
            lw=1.3,
        )
    )
    ax.text(x, y, text, ha="center", va="center", fontsize=fontsize)


def _arrow(
    ax: Axes,
    start: tuple[float, float],
    end: tuple[float, float],
    color: Any = "0.25",
    lw: float = 1.3,
    ls: str = "-",
    rad: float = 0.0,
) -> None:
    ax.annotate(
        "",
        xy=end,
        xytext=start,
        arrowprops={
            "arrowstyle": "-|>",
            "color": color,
            "lw": lw,
            "ls": ls,
            "shrinkA": 0,
            "shrinkB": 0,
            "connectionstyle": f"arc3,rad={rad}",
        },
    )


def plot_ldc_architecture(
    names: Sequence[str] = ("i", "j"), cfg: ArchitectureConfig | None = None
) -> Figure:
    """The LDC architecture (the paper's empty Figure 2): each agent's network at steps t and
    t+1, its observation and its teammate's previous message in, an action, a message and a
    value out; each message crosses to the teammate and is heard one step later.

    The sizes in the labels (frames, trunk layers x width, message space) are ``cfg``'s, by
    default those of ``Config()``: the paper's 4 frames, 2 x 64 trunk and one bit."""
    from matplotlib.patches import FancyBboxPatch

    if len(names) != 2:
        raise ValueError(f"plot_ldc_architecture needs two agent names, got {names!r}")
    size = _sizes(cfg, "ldc")
    n_actions, n_sym, n_tok = NUM_ACTIONS, size.message_range, size.message_count
    binary = n_sym == 2 and n_tok == 1  # the paper's bit (a sigmoid); else M softmaxes of K
    heard = "heard bit" if binary else f"heard {n_tok} token{'s' if n_tok > 1 else ''}"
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
        ax.text(
            left + block_w / 2,
            8.75,
            f"time step ${tau}$",
            ha="center",
            fontsize="large",
            weight="bold",
        )
        for a, (y0, color) in enumerate(zip(rows, colors, strict=True)):
            me, mate = names[a], names[1 - a]
            s = 1 if a == 0 else -1  # +1: the message side of the block is below (agent 0)
            ax.add_patch(
                FancyBboxPatch(
                    (left, y0 - 1.85),
                    block_w,
                    3.7,
                    boxstyle="round,pad=0.05,rounding_size=0.25",
                    facecolor="none",
                    edgecolor=color,
                    lw=2.0,
                    ls="-",
                )
            )
            ax.text(
                left + 0.12,
                y0 + s * 1.6,
                f"agent ${me}$ (its own weights)",
                ha="left",
                va="center",
                fontsize="small",
                color=color,
                weight="bold",
            )
            # inputs: the observation away from the crossing, the received message next to it
            obs_xy, rin_xy = (left + 0.95, y0 + s * 0.6), (left + 0.95, y0 - s * 0.8)
            obs_text = f"$o_{{{tau}}}^{{({me})}}$\n{_frames(size.frames)}"
            _box(ax, *obs_xy, 1.6, 0.8, obs_text, color)
            _box(ax, *rin_xy, 1.6, 0.8, f"$m_{{{prev}}}^{{({mate})}}$\n{heard}", grey)
            trunk_xy = (left + 3.0, y0 - s * 0.1)
            _box(ax, *trunk_xy, 1.7, 1.9, f"trunk\n{size.layers} × {size.hidden}\nReLU", color)
            for xy in (obs_xy, rin_xy):
                _arrow(ax, (xy[0] + 0.8, xy[1]), (trunk_xy[0] - 0.85, trunk_xy[1]))
            message = f"$\\to m_{{{tau}}}^{{({me})}} \\in "
            if binary:
                message = f"sigmoid\n{message}\\{{0,1\\}}$"
            else:
                space = f"\\{{0, \\dots, {n_sym - 1}\\}}^{{{n_tok}}}$"
                message = f"{n_tok} × softmax ({n_sym})\n{message}{space}"
            heads = (
                (y0 + s * 0.85, f"softmax ({n_actions})\n$\\to a_{{{tau}}}^{{({me})}}$", color),
                (y0 - s * 0.05, f"critic\nvalue $V_{{{tau}}}^{{({me})}}$", color),
                (y0 - s * 0.95, message, grey),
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
    ax.text(
        mid[0],
        mid[1],
        "one-step\ndelay",
        ha="center",
        va="center",
        fontsize="small",
        color=red,
        weight="bold",
        bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": red},
    )
    for a in (0, 1):  # heard from t-1, and sent on to t+2
        x_in, y_in = msg_in[(0, a)]
        _arrow(ax, (x_in - 1.0, y_in), (x_in - 0.05, y_in), color=red, lw=1.6, ls="--")
        ax.text(x_in - 1.05, y_in + 0.25, "from $t-1$", ha="left", fontsize="x-small", color=red)
        x_out, y_out = msg_out[(1, a)]
        _arrow(ax, (x_out, y_out), (x_out + 1.0, y_out), color=red, lw=1.6, ls="--")
        ax.text(x_out + 1.05, y_out + 0.25, "to $t+2$", ha="right", fontsize="x-small", color=red)
    ax.text(
        (lefts[0] + lefts[1] + block_w) / 2,
        -0.65,
        "both the action and the message are sampled; the critic's value is the baseline of "
        "the A2C loss",
        ha="center",
        fontsize="small",
        color="0.3",
    )
    return fig


def plot_ic_architecture(
    horizon: int | None = None,
    n_comp: int | None = None,
    n_sym: int | None = None,
    cfg: ArchitectureConfig | None = None,
) -> Figure:
    """The Intention Communication architecture (Section 5), drawn like the LDC figure: agent
    i's observation and received message enter the encoder; ``z_t`` feeds the real action, the
    critic and the ITGM's latent rollout (which reuses ``pi_act``); the MGN's attention summarises
    the plan into ``n_comp`` symbols of ``n_sym`` that the teammate hears at ``t+1``.

    The sizes in the labels are ``cfg``'s (``horizon``, ``message_count``, ``message_range``,
    ``frames``, ``hidden``; the IC agent has no ``layers``), by default ``Config()``'s with IC's
    8 x 8 message space; ``horizon``, ``n_comp`` and ``n_sym``, when given, override them."""
    from matplotlib.patches import FancyBboxPatch

    size = _sizes(cfg, "ic")
    horizon = size.horizon if horizon is None else horizon
    n_comp = size.message_count if n_comp is None else n_comp
    n_sym = size.message_range if n_sym is None else n_sym
    hidden, n_actions = size.hidden, NUM_ACTIONS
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
    ax.add_patch(
        FancyBboxPatch(
            (-0.2, 2.35),
            16.9,
            6.85,
            boxstyle="round,pad=0.05,rounding_size=0.25",
            facecolor="none",
            edgecolor=blue,
            lw=2.0,
        )
    )
    ax.text(
        -0.05,
        8.95,
        "agent $i$ at time step $t$ (its own weights)",
        ha="left",
        va="center",
        fontsize="small",
        color=blue,
        weight="bold",
    )
    # inputs and encoder
    _box(ax, 1.1, 7.3, 2.1, 0.95, f"$o_t^{{(i)}}$\n{_frames(size.frames)}", blue)
    _box(ax, 1.1, 4.7, 2.1, 0.95, f"$m_{{t-1}}^{{(j)}}$\n{n_comp} heard symbols", grey)
    _box(ax, 3.4, 4.7, 1.7, 0.95, f"embed(·)\n{n_comp} × {_D_EMBED}", grey, fontsize="x-small")
    _arrow(ax, (2.15, 4.7), (2.55, 4.7))
    _box(ax, 5.0, 6.0, 2.0, 1.25, "encoder\n$W_{enc}$, ReLU\n$o_t \\oplus$ embed", blue)
    _arrow(ax, (2.15, 7.3), (4.0, 6.3))
    _arrow(ax, (4.25, 4.7), (4.3, 5.37))
    _box(ax, 7.1, 6.0, 1.2, 0.8, f"$z_t^{{(i)}}$\n{hidden}", blue)
    _arrow(ax, (6.0, 6.0), (6.5, 6.0))
    # the action branch and the critic
    _box(ax, 5.0, 8.2, 1.7, 0.8, "critic\n$V(z_t)$", blue, fontsize="x-small")
    _arrow(ax, (6.8, 6.4), (5.6, 7.8))
    pi_act = f"$\\pi_{{act}}$ (one head, shared)\n{hidden} → {hidden} → {n_actions} logits"
    _box(ax, 9.6, 8.2, 2.6, 0.9, pi_act, blue)
    _arrow(ax, (7.4, 6.4), (8.5, 7.75))
    _box(ax, 13.6, 8.2, 2.6, 0.9, "$a_t^{(i)} \\sim \\pi_{act}(\\cdot | z_t)$\nreal action", green)
    _arrow(ax, (10.9, 8.2), (12.3, 8.2))
    # the ITGM rollout
    xs = [9.4 + 2.3 * k for k in range(horizon)]
    ax.add_patch(
        FancyBboxPatch(
            (xs[0] - 1.45, 5.25),
            xs[-1] - xs[0] + 2.7,
            1.5,
            boxstyle="round,pad=0.03,rounding_size=0.15",
            facecolor="none",
            edgecolor=blue,
            lw=1.2,
            ls="--",
        )
    )
    ax.text(
        xs[-1] + 1.25,
        5.15,
        f"ITGM: latent rollout, $H = {horizon}$",
        ha="right",
        va="top",
        fontsize="x-small",
        color=blue,
    )
    prev = 7.7
    for k, x in enumerate(xs, start=1):
        _box(ax, x, 6.0, 1.3, 0.8, f"$z_{{t+{k}}}^{{(i)}}$", blue)
        _arrow(ax, (prev, 6.0), (x - 0.65, 6.0))
        mid = (prev + x - 0.65) / 2
        ax.text(mid, 5.72, "$W_{trans}$", ha="center", va="top", fontsize="x-small")
        _arrow(ax, (9.6, 7.75), (mid, 6.12), color=grey, ls="--", lw=1.0)
        prev = x + 0.65
    ax.text(
        xs[-1] + 0.9,
        7.1,
        "$\\tilde a_{t+k} \\sim \\pi_{act}(\\cdot | z_{t+k})$,\nstraight-through one-hot, embedded",
        ha="center",
        va="center",
        fontsize="x-small",
        color="0.3",
    )
    # the MGN
    mgn = (
        (
            8.4,
            "self-attention, 1 head\n$\\mathbf{Q}, \\mathbf{K}, \\mathbf{V} = \\tau \\mathbf{W}$\n"
            f"{horizon} × {horizon} weights",
        ),
        (10.9, "mean pool\n$v_{pooled}$"),
        (12.9, f"$h_1, h_2$\n2 × {hidden}, ReLU"),
        (15.1, f"{n_comp} heads\n{n_comp} × {n_sym} logits"),
    )
    ax.add_patch(
        FancyBboxPatch(
            (6.9, 2.75),
            9.6,
            1.5,
            boxstyle="round,pad=0.03,rounding_size=0.15",
            facecolor="none",
            edgecolor=grey,
            lw=1.2,
            ls="--",
        )
    )
    ax.text(7.0, 4.15, "MGN", ha="left", va="top", fontsize="x-small", color="0.3")
    for n, (x, text) in enumerate(mgn):
        _box(ax, x, 3.45, 2.2 if n == 0 else 1.7, 1.1, text, grey, fontsize="x-small")
        if n:
            _arrow(ax, (mgn[n - 1][0] + (1.1 if n == 1 else 0.85), 3.45), (x - 0.85, 3.45))
    _arrow(ax, (xs[len(xs) // 2], 5.25), (8.9, 4.0))
    ax.text(
        (xs[len(xs) // 2] + 8.9) / 2 + 0.15,
        4.75,
        f"plan $\\tau = \\langle z_{{t+1}}, \\dots, z_{{t+{horizon}}} \\rangle$",
        ha="left",
        va="center",
        fontsize="x-small",
    )
    # the message and the teammate
    _box(ax, 15.1, 1.3, 2.4, 0.9, f"$m_t^{{(i)}}$: {n_comp} symbols\nof 0..{n_sym - 1}", purple)
    _arrow(ax, (15.1, 2.9), (15.1, 1.75), color=purple, lw=1.8)
    ax.text(15.25, 2.3, "sample", ha="left", va="center", fontsize="x-small", color=purple)
    _box(
        ax, 10.3, 1.3, 4.2, 0.9, "teammate $j$ at step $t+1$\nhears $m_t^{(i)}$ in its encoder", red
    )
    _arrow(ax, (13.9, 1.3), (12.4, 1.3), color=purple, lw=2.2)
    ax.text(
        13.15, 1.45, "one-step\ndelay", ha="center", va="bottom", fontsize="x-small", color=purple
    )
    _arrow(ax, (-1.3, 4.7), (0.05, 4.7), color=purple, lw=1.6, ls="--")
    ax.text(
        -1.35, 4.85, "from $j$\nat $t-1$", ha="left", va="bottom", fontsize="x-small", color=purple
    )
    ax.text(
        8.0,
        -0.2,
        "actions and message symbols are sampled; the message term $A_t \\sum_k \\log "
        "\\pi_{msg}^{(k)}(m_t^{(k)})$ of the A2C loss reaches the MGN, $W_{trans}$, $W_{enc}$ "
        "and, through the imagined actions, $\\pi_{act}$",
        ha="center",
        fontsize="small",
        color="0.3",
    )
    return fig
