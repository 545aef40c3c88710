"""The book's figure functions draw what they are given, labelled."""

from __future__ import annotations

import re

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from plancomm import paper, plots
from plancomm.env import render_rgb

STATE = [0, 0, 1, 1, 3, 3, 5, 5]  # agent 0, agent 1, goal 0, goal 1 on a 6 x 6 board


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _table5_frame() -> pd.DataFrame:
    return pd.DataFrame(
        [
            {"setting": setting, "model": paper.MODEL_NAMES[model], "success_rate": rate}
            for (setting, model), rate in paper.table5().items()
        ]
    )


def test_draw_board_shows_render_rgb_with_row_zero_on_top():
    _, ax = plt.subplots()
    plots.draw_board(ax, STATE, 6, vision_range=2, title="board")
    (image,) = ax.images
    np.testing.assert_array_equal(image.get_array(), render_rgb(STATE, 6, 2))
    assert ax.get_xlabel() == "column" and ax.get_ylabel() == "row"
    assert ax.get_title() == "board"
    bottom, top = ax.get_ylim()
    assert top < bottom  # row 0 at the top, as in the environment


def test_plot_boards_one_panel_per_state_with_its_vision_and_title():
    other = [5, 0, 0, 5, 2, 2, 4, 4]
    fig = plots.plot_boards([STATE, other, STATE], 6, [None, 2, 0], titles=["a", "b", "c"])
    axes = [ax for ax in fig.axes if ax.images]
    assert [ax.get_title() for ax in axes] == ["a", "b", "c"]
    expected = [render_rgb(STATE, 6, None), render_rgb(other, 6, 2), render_rgb(STATE, 6, 0)]
    for ax, image in zip(axes, expected, strict=True):
        np.testing.assert_array_equal(ax.images[0].get_array(), image)
        assert ax.get_xlabel() and ax.get_ylabel()


def test_plot_boards_wraps_rows_and_hides_spare_panels():
    fig = plots.plot_boards([STATE] * 5, 6, ncols=3)
    assert len(fig.axes) == 6
    assert sum(1 for ax in fig.axes if ax.images) == 5
    assert sum(1 for ax in fig.axes if not ax.axison) == 1


def test_plot_boards_legend_names_agents_and_goals():
    fig = plots.plot_boards([STATE], 6, 2, legend=True)
    (legend,) = fig.legends
    labels = [t.get_text() for t in legend.get_texts()]
    assert labels[:3] == ["agent 0", "agent 1", "goal"]
    assert any("vision" in label for label in labels)


def test_plot_boards_rejects_mismatched_lengths():
    with pytest.raises(ValueError, match="titles"):
        plots.plot_boards([STATE, STATE], 6, titles=["only one"])
    with pytest.raises(ValueError, match="vision"):
        plots.plot_boards([STATE, STATE], 6, [None])
    with pytest.raises(ValueError, match="at least one"):
        plots.plot_boards([], 6)


def test_episode_animation_html_has_one_frame_per_state_up_to_the_limit():
    states = [[r, 0, 5, 5, 3, 3, 0, 5] for r in range(5)]
    titles = [f"step {t}" for t in range(5)]
    html = plots.episode_animation_html(states, 6, vision_range=1, titles=titles)
    frames = set(re.findall(r"frames\[(\d+)\]\s*=", html))
    assert frames == {str(i) for i in range(5)}
    assert html.count("data:image/png;base64") == 5
    short = plots.episode_animation_html(states, 6, max_frames=3)
    assert set(re.findall(r"frames\[(\d+)\]\s*=", short)) == {"0", "1", "2"}
    assert plt.get_fignums() == []  # the animation's figure is not left for pyplot to show


def test_episode_animation_html_frames_differ_when_the_state_changes():
    still = plots.episode_animation_html([STATE, STATE], 6)
    moving = plots.episode_animation_html([STATE, [1, 0, 1, 1, 3, 3, 5, 5]], 6)

    def frames(html: str) -> list[str]:
        return re.findall(r'frames\[\d+\]\s*=\s*"([^"]+)"', html)

    assert len(set(frames(still))) == 1
    assert len(set(frames(moving))) == 2


def test_plot_success_bars_draws_one_labelled_bar_per_row():
    data = _table5_frame()
    fig = plots.plot_success_bars(data)
    (ax,) = fig.axes
    bars = [bar for container in ax.containers for bar in container]
    assert len(bars) == len(data)
    np.testing.assert_allclose(
        sorted(bar.get_height() for bar in bars), sorted(data["success_rate"])
    )
    labels = [t.get_text() for t in ax.texts]
    assert "99.9%" in labels and "0.0%" in labels
    assert ax.get_xlabel() and ax.get_ylabel()
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == list(pd.unique(data["model"]))


def test_plot_histograms_one_panel_per_value_with_reference_lines():
    rng = np.random.default_rng(0)
    data = pd.DataFrame(
        {
            "length": rng.integers(1, 201, 400),
            "grid": np.repeat(["6x6", "10x10"], 200),
            "view": np.tile(["full", "partial"], 200),
        }
    )
    fig = plots.plot_histograms(
        data, "length", "grid", "view", binwidth=10, log_y=True,
        references={"10x10": [(200, "truncated")]}, xlabel="episode length",
    )  # fmt: skip
    assert [ax.get_title() for ax in fig.axes] == ["6x6", "10x10"]
    for ax in fig.axes:
        assert ax.get_xlabel() == "episode length"
        assert ax.get_ylabel() == "fraction of episodes"
        assert ax.get_yscale() == "log"
    assert len(fig.axes[0].lines) == 0
    assert [line.get_xdata()[0] for line in fig.axes[1].lines] == [200]
    assert [t.get_text() for t in fig.axes[1].texts] == ["truncated"]
    assert fig.axes[1].texts[0].get_ha() == "right"  # a line at the right edge: label to its left


def test_plot_histograms_discrete_centres_bars_on_integers_and_labels_right_of_left_lines():
    data = pd.DataFrame({"steps": [1, 2, 2, 3, 3, 3, 9], "grid": ["6x6"] * 7})
    fig = plots.plot_histograms(
        data, "steps", "grid", discrete=True, references={"6x6": [(2, "a"), (2.2, "b")]}
    )
    (ax,) = fig.axes
    (outline,) = ax.collections
    xs = outline.get_paths()[0].vertices[:, 0]
    assert xs.min() == pytest.approx(0.5) and xs.max() == pytest.approx(9.5)
    assert [t.get_ha() for t in ax.texts] == ["left", "left"]
    (_, y_a), (_, y_b) = (t.xy for t in ax.texts)
    assert y_b < y_a  # close lines: labels stacked, not on top of each other


def test_plot_histograms_normalises_each_hue_on_its_own():
    # hue "a": half its episodes at 1 step; hue "b": all at 5 steps
    data = pd.DataFrame(
        {"steps": [1, 1, 1, 2, 3, 2, 5, 5], "grid": ["6x6"] * 8, "view": ["a"] * 6 + ["b"] * 2}
    )
    fig = plots.plot_histograms(data, "steps", "grid", "view")
    (ax,) = fig.axes
    peaks = sorted(c.get_paths()[0].vertices[:, 1].max() for c in ax.collections)
    assert peaks == pytest.approx([0.5, 1.0])
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["a", "b"]


def test_figure_functions_refuse_empty_data():
    with pytest.raises(ValueError):
        plots.plot_success_bars(pd.DataFrame(columns=["setting", "model", "success_rate"]))
    with pytest.raises(ValueError):
        plots.plot_histograms(pd.DataFrame(columns=["x", "c"]), "x", "c")
    with pytest.raises(ValueError):
        plots.episode_animation_html([], 6)
