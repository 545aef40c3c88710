"""Chapter 06's package pieces: the judgements it calls (a cell's label from its seeds, where a
paper number stands, which model is the most sample-efficient) and its figures."""

import math

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from plancomm import plots
from plancomm.judgement import (
    CONVERGED,
    NOT_CONVERGED,
    NOT_TAKEN_OFF,
    cell_label,
    reproduced_elsewhere,
    sample_efficiency_verdict,
    status,
)
from plancomm.paper import MODEL_NAMES


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def test_a_cell_is_converged_only_when_every_seed_is():
    assert cell_label([CONVERGED] * 5) == CONVERGED
    assert cell_label([NOT_TAKEN_OFF] * 3) == NOT_TAKEN_OFF
    assert cell_label([CONVERGED, CONVERGED, NOT_CONVERGED]) == NOT_CONVERGED
    # seeds that never took off beside seeds still rising: the cell is not converged
    assert cell_label([NOT_CONVERGED] * 3 + [NOT_TAKEN_OFF] * 2) == NOT_CONVERGED
    assert cell_label([CONVERGED, NOT_TAKEN_OFF]) == NOT_CONVERGED


@pytest.mark.parametrize("labels", [[], ["flat"], [CONVERGED, "flattened"]])
def test_a_cell_label_needs_plateau_labels(labels):
    with pytest.raises(ValueError, match="cell_label"):
        cell_label(labels)


def test_status_names_the_conditions_that_reproduce_where_the_main_cell_does_not():
    others = {"goal order fixed": "reproduced", "curriculum": "not reproduced", "3M": "partly"}
    assert reproduced_elsewhere("not reproduced", others) == ["goal order fixed"]
    assert status("not reproduced", others) == (
        "not reproduced; reproduced only under goal order fixed"
    )
    both = {"a": "reproduced", "b": "reproduced"}
    assert status("partly", both) == "partly; reproduced only under a and b"
    # where the paper's own cell reproduces, nothing is added
    assert reproduced_elsewhere("reproduced", both) == []
    assert status("reproduced", both) == "reproduced"
    assert status("not reproduced", {}) == "not reproduced"


def test_the_most_sample_efficient_model_must_be_first_on_every_grid():
    nan = float("nan")
    first = {"10": {"ic": 1.0e6, "ldc": 2.0e6, "nocomm": nan}, "15": {"ic": 3e6, "ldc": 3e6}}
    assert sample_efficiency_verdict(first, "ic") == "reproduced"  # a tie is not slower
    slower = {"10": {"ic": 1.0e6, "ldc": 2.0e6}, "15": {"ic": 4e6, "ldc": 3e6}}
    assert sample_efficiency_verdict(slower, "ic") == "not reproduced"
    assert sample_efficiency_verdict(slower, "ldc") == "not reproduced"
    # a model that never reaches the level is not the most efficient, even if no one does
    never = {"10": {"ic": nan, "ldc": nan}}
    assert sample_efficiency_verdict(never, "ic") == "not reproduced"
    assert sample_efficiency_verdict({"10": {"ic": None, "ldc": 5.0}}, "ic") == "not reproduced"


@pytest.mark.parametrize("steps", [{}, {"10": {"ldc": 1.0}}])
def test_sample_efficiency_needs_the_model_on_every_grid(steps):
    with pytest.raises(ValueError, match="ic"):
        sample_efficiency_verdict(steps, "ic")


def _curves(models=("nocomm", "ic"), seeds=2, steps=1_000_000, panel="grid", value="10x10"):
    rows = []
    for m in models:
        for seed in range(seeds):
            for x in np.linspace(steps / 10, steps, 10):
                rows.append(
                    {
                        "model": MODEL_NAMES[m],
                        "run_id": f"{m}/{seed}",
                        "env_steps": x,
                        "success_rate": min(1.0, x / steps),
                        panel: value,
                    }
                )
    return pd.DataFrame(rows)


def _legend_labels(fig):
    return [t.get_text() for legend in fig.legends for t in legend.get_texts()]


def test_training_curves_name_every_reference_line_once_and_only_lengths_reached():
    curves = _curves()
    levels = {"10x10": {"random policy": 0.03, "scripted team (no communication)": 1.0}}
    fig = plots.plot_training_curves(
        curves, "grid", levels, lengths={"3M steps": 3e6, "0.5M steps": 5e5}
    )
    labels = _legend_labels(fig)
    assert labels[:2] == [MODEL_NAMES["nocomm"], MODEL_NAMES["ic"]]
    assert labels.count("random policy") == 1
    assert "0.5M steps" in labels and "3M steps" not in labels  # the curves end at 1M
    ax = fig.axes[0]
    vertical = [ln for ln in ax.get_lines() if len(set(ln.get_xdata())) == 1]
    assert len(vertical) == 1
    style = plots.level_style("x", "a training length")
    assert vertical[0].get_linestyle() != "-" and vertical[0].get_color() == style["color"]


def test_scripted_references_take_the_other_palette_not_the_model_colours():
    data = pd.DataFrame(
        {
            "policy": ["random", "oracle"] * 2,
            "setting": ["10x10", "10x10", "15x15", "15x15"],
            "success_rate": [0.03, 1.0, 0.01, 1.0],
            "avg_steps": [100.0, 7.0, 104.0, 10.0],
        }
    )
    fig = plots.plot_scripted_references(data, ["random", "oracle"])
    model = {tuple(np.round(matplotlib.colors.to_rgb(c), 3)) for c in plots.MODEL_COLORS.values()}
    bars = {tuple(np.round(p.get_facecolor()[:3], 3)) for p in fig.axes[0].patches}
    assert bars and not bars & model
    assert fig.axes[0].get_ylabel() == "success rate"


def test_ablation_labels_are_wrapped_without_breaking_words():
    rows = ["10 x 10 scratch", "15 x 15 curriculum", "10 x 10 paper's learner"]
    effect = pd.DataFrame(
        [
            {
                "row": r,
                "model": MODEL_NAMES[m],
                "ablation": a,
                "seed": s,
                "change (points)": -float(s),
            }
            for r in rows
            for m in ("ldc", "ic")
            for a in ("sampled, shuffle", "sampled, zero")
            for s in range(3)
        ]
    )
    fig = plots.plot_ablation_effects(effect, threshold=-2.0)
    ticks = [t.get_text() for t in fig.axes[0].get_xticklabels()]
    assert all("\n" in t for t in ticks)
    words = {w for t in ticks for w in t.split()}
    assert {"scratch", "curriculum", "learner"} <= words
    labels = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
    assert "formed-protocol threshold" in labels


def test_table5_against_paper_adds_the_levels_to_the_legend():
    dots = pd.DataFrame(
        {
            "setting": ["10x10", "10x10"],
            "model": [MODEL_NAMES["nocomm"], MODEL_NAMES["ic"]],
            "training": ["12M", "12M"],
            "success_rate": [0.97, 0.95],
        }
    )
    paper = dots.assign(success_rate=[0.0, 0.999]).drop(columns="training")
    levels = {"10x10": {"random policy": 0.03, "scripted team (no communication)": 1.0}}
    fig = plots.plot_table5_against_paper(
        dots, paper, levels, [MODEL_NAMES["nocomm"], MODEL_NAMES["ic"]]
    )
    labels = _legend_labels(fig)
    assert "random policy" in labels and "scripted team (no communication)" in labels
    assert "12M" in labels
    assert math.isclose(fig.axes[0].get_ylim()[1], 1.05)
