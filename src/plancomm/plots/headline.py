"""The front page's one figure: the paper's Table 5 beside ours, per model and grid."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import PercentFormatter

from ..names import MODELS
from .levels import add_to_legend
from .style import MODEL_COLORS


def plot_headline(report: dict, scheme: str = "rolling") -> Figure:
    """Greedy success of each model on Table 5's grids: our mean over seeds with its interval
    (bars in the model's colour) and the paper's number (a black dash), from a summary
    (``summary.json``'s dict). A summary without Table 5's rows is a ValueError."""
    from ..paper import MODEL_NAMES

    rows = [
        r
        for r in report["rows"]
        if r["table"] == "5" and r["metric"] == "success_rate" and r["scheme"] == scheme
    ]
    if not rows:
        raise ValueError(f"the summary has no Table 5 success rows under scheme {scheme!r}")
    settings = list(dict.fromkeys(r["setting"] for r in rows))
    fig, ax = plt.subplots(figsize=(7.6, 3.4), layout="constrained")
    width = 0.26
    for i, model in enumerate(MODELS):
        for j, setting in enumerate(settings):
            r = next((r for r in rows if r["model"] == model and r["setting"] == setting), None)
            if r is None or r["mean"] is None:
                continue
            x = j + (i - 1) * width
            err = np.array([[r["mean"] - r["ci_low"]], [r["ci_high"] - r["mean"]]])
            ax.bar(
                x,
                r["mean"],
                width * 0.9,
                yerr=err,
                capsize=3,
                color=MODEL_COLORS[model],
                label=MODEL_NAMES[model] if j == 0 else None,
            )
            ax.plot([x - width * 0.45, x + width * 0.45], [r["paper"]] * 2, color="black", lw=2)
    ax.set_xticks(range(len(settings)), settings)
    ax.set_xlabel("grid (Table 5)")
    ax.set_ylabel("greedy success rate")
    ax.yaxis.set_major_formatter(PercentFormatter(1.0))
    ax.set_ylim(0, 1.05)
    ax.legend(title="ours (mean, 95% CI)", loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.legend_.set_frame_on(False)
    paper = Line2D([], [], color="black", lw=2)
    add_to_legend(ax, [paper], ["the paper's value"])
    return fig
