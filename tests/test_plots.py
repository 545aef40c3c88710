"""The book's figure functions draw what they are given, labelled."""

from __future__ import annotations

import io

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


def _gif_frames(anim) -> list[bytes]:
    from PIL import Image, ImageSequence

    with Image.open(io.BytesIO(anim.gif)) as im:
        return [f.convert("RGB").tobytes() for f in ImageSequence.Iterator(im)]


def test_episode_animation_is_a_gif_with_one_frame_per_state_up_to_the_limit():
    states = [[r, 0, 5, 5, 3, 3, 0, 5] for r in range(5)]
    titles = [f"step {t}" for t in range(5)]
    anim = plots.episode_animation(states, 6, vision_range=1, titles=titles)
    assert anim.frames == 5 and len(_gif_frames(anim)) == 5
    assert anim.gif[:6] == b"GIF89a"
    bundle = anim._repr_mimebundle_()
    assert bundle["text/html"].startswith('<img src="data:image/gif;base64,')
    assert "<script" not in bundle["text/html"]  # nothing to run, nothing to fetch
    short = plots.episode_animation(states, 6, max_frames=3)
    assert short.frames == 3 and len(_gif_frames(short)) == 3
    assert plt.get_fignums() == []  # the animation's figure is not left for pyplot to show


def test_episode_animation_frames_differ_when_the_state_changes():
    still = plots.episode_animation([STATE, STATE], 6)
    moving = plots.episode_animation([STATE, [1, 0, 1, 1, 3, 3, 5, 5]], 6)
    assert len(set(_gif_frames(moving))) == 2
    frames = _gif_frames(still)  # a still episode: every frame is the first
    assert all(f == frames[0] for f in frames)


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
        data,
        "length",
        "grid",
        "view",
        binwidth=10,
        log_y=True,
        references={"10x10": [(200, "truncated")]},
        xlabel="episode length",
    )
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
        plots.episode_animation([], 6)


# ---------------------------------------------------------------------------- chapter 02
def _curves_frame() -> pd.DataFrame:
    """Two settings x two schemes x three seeds; seed s of scheme k at step x has success
    0.1 s + 0.2 k + 0.05 x / 1000, so the mean over seeds is 0.1 + 0.2 k + 0.05 x / 1000."""
    rows = [
        {
            "setting": setting,
            "scheme": scheme,
            "seed": seed,
            "env_steps": 1000.0 * x,
            "success_rate": 0.1 * seed + 0.2 * k + 0.05 * x,
        }
        for setting in ("6x6 FO", "6x6 PO vision 3")
        for k, scheme in enumerate(("episode", "rolling"))
        for seed in range(3)
        for x in range(4)
    ]
    return pd.DataFrame(rows)


def _data_lines(ax) -> list:
    """Lines that carry data: not legend proxies (empty) and not axhline references."""
    return [line for line in ax.lines if len(line.get_xdata()) > 2]


def test_plot_lr_schedules_draws_each_schedule_on_a_log_scale():
    progress = np.linspace(0, 1, 11)
    data = pd.concat(
        pd.DataFrame(
            {
                "progress": progress,
                "lr": np.maximum(1e-3 * (1 - progress), floor),
                "schedule": f"floor {floor:g}",
            }
        )
        for floor in (1e-5, 1e-4)
    )
    fig = plots.plot_lr_schedules(data)
    (ax,) = fig.axes
    assert ax.get_yscale() == "log"
    assert ax.get_xlabel() and ax.get_ylabel() == "learning rate"
    lines = _data_lines(ax)
    assert len(lines) == 2
    for line, floor in zip(lines, (1e-5, 1e-4), strict=True):
        np.testing.assert_allclose(line.get_xdata(), progress)
        np.testing.assert_allclose(line.get_ydata(), np.maximum(1e-3 * (1 - progress), floor))
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["floor 1e-05", "floor 0.0001"]


def test_plot_learning_curves_draws_the_seed_mean_with_a_band_per_scheme_and_panel():
    data = _curves_frame()
    fig = plots.plot_learning_curves(data)
    assert [ax.get_title() for ax in fig.axes] == ["6x6 FO", "6x6 PO vision 3"]
    for ax in fig.axes:
        assert ax.get_xlabel() == "environment steps"
        assert ax.get_ylabel() == "training success rate"
        lines = _data_lines(ax)
        assert len(lines) == 2  # one per scheme
        for k, line in enumerate(lines):
            np.testing.assert_allclose(line.get_xdata(), [0, 1000, 2000, 3000])
            np.testing.assert_allclose(line.get_ydata(), 0.1 + 0.2 * k + 0.05 * np.arange(4))
        assert len(ax.collections) == 2  # a CI band per scheme (three seeds)
        for band, line in zip(ax.collections, lines, strict=True):
            (path,) = band.get_paths()
            ys = path.vertices[:, 1]
            assert ys.min() < line.get_ydata().min() and ys.max() > line.get_ydata().max()
    legend = fig.axes[-1].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["episode", "rolling"]
    assert fig.axes[0].get_legend() is None  # one legend for the figure


def test_plot_learning_curves_marks_references_only_on_their_panel():
    fig = plots.plot_learning_curves(
        _curves_frame(), references={"6x6 PO vision 3": [(0.2, "random"), (1.0, "oracle")]}
    )
    left, right = fig.axes
    assert len(left.texts) == 0
    refs = [line for line in right.lines if len(line.get_xdata()) == 2]
    assert sorted(line.get_ydata()[0] for line in refs) == [0.2, 1.0]
    labels = {t.get_text(): t for t in right.texts}
    assert set(labels) == {"random", "oracle"}
    assert labels["random"].get_va() == "bottom"  # above a low line
    assert labels["oracle"].get_va() == "top"  # below a line at the top of the panel


def test_plot_seed_results_one_dot_per_row_and_the_mean_beside_them():
    data = _curves_frame()
    final = data[data["env_steps"] == 3000].assign(
        mode=lambda d: np.where(d["seed"] == 2, "greedy", "sampled")
    )  # seeds 0-1 "sampled", seed 2 "greedy": panels of different sizes
    fig = plots.plot_seed_results(final, col="mode", references={"sampled": [(0.2, "random")]})
    assert [ax.get_title() for ax in fig.axes] == ["sampled", "greedy"]
    for ax, mode in zip(fig.axes, ("sampled", "greedy"), strict=True):
        sub = final[final["mode"] == mode]
        dots = np.concatenate([c.get_offsets() for c in ax.collections])
        assert len(dots) == len(sub)
        np.testing.assert_allclose(sorted(dots[:, 1]), sorted(sub["success_rate"]))
        assert ax.get_xlabel() == "setting" and ax.get_ylabel() == "success rate"
    sampled = fig.axes[0]
    means = [line for line in sampled.lines if line.get_marker() == "D" and len(line.get_xdata())]
    expected = final[final["mode"] == "sampled"].groupby("scheme", sort=False)["success_rate"]
    for line, (_, values) in zip(means, expected, strict=True):
        np.testing.assert_allclose(line.get_ydata(), [values.mean()] * 2)  # both settings
    assert [t.get_text() for t in sampled.texts] == ["random"]
    assert len(fig.axes[1].texts) == 0


def test_plot_seed_results_can_name_its_reference_lines_in_the_legend():
    final = _curves_frame().query("env_steps == 3000")
    refs = {"a": [(0.2, "random"), (0.9, "oracle")], "b": [(0.2, "random")]}
    fig = plots.plot_seed_results(
        final.assign(panel=np.where(final["seed"] == 2, "b", "a")),
        col="panel",
        references=refs,
        references_in_legend=True,
    )
    assert all(len(ax.texts) == 0 for ax in fig.axes)  # nothing written over the data
    assert [len([ln for ln in ax.lines if ln.get_linestyle() == "--"]) for ax in fig.axes] == [2, 1]
    labels = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
    assert labels[-2:] == ["random", "oracle"]  # once each, after the hue's entries
    assert set(labels[:-2]) == set(final["scheme"])


def test_plot_seed_results_with_a_single_scheme_keeps_dots_on_the_mean():
    final = _curves_frame().query("env_steps == 0 and scheme == 'episode'")
    fig = plots.plot_seed_results(final)
    (ax,) = fig.axes
    (mean_line,) = [line for line in ax.lines if line.get_marker() == "D" and len(line.get_xdata())]
    dots = np.concatenate([c.get_offsets() for c in ax.collections])
    for x_mean in mean_line.get_xdata():  # the dots of each setting sit around its mean marker
        near = dots[np.abs(dots[:, 0] - x_mean) < 0.3]
        assert len(near) == 3


def test_chapter_02_figure_functions_refuse_empty_data():
    empty = pd.DataFrame(
        columns=["progress", "lr", "schedule", "setting", "scheme", "env_steps", "success_rate"]
    )
    for fn in (plots.plot_lr_schedules, plots.plot_learning_curves, plots.plot_seed_results):
        with pytest.raises(ValueError, match="at least one row"):
            fn(empty)


# ---------------------------------------------------------------------------- chapter 03 (LDC)
def test_plot_ldc_architecture_draws_both_agents_twice_and_the_delayed_crossing():
    fig = plots.plot_ldc_architecture()
    (ax,) = fig.axes
    assert not ax.axison
    texts = [t.get_text() for t in ax.texts]
    assert sum("agent $i$" in t for t in texts) == 2 and sum("agent $j$" in t for t in texts) == 2
    assert "time step $t$" in texts and "time step $t+1$" in texts
    assert any("delay" in t for t in texts)
    # agent i's message at t is heard by agent j at t+1, and the other way round
    assert any("m_{t}^{(i)}" in t and "heard" in t for t in texts)
    assert any("m_{t}^{(j)}" in t and "heard" in t for t in texts)
    assert any("m_{t-1}^{(j)}" in t for t in texts)
    assert sum("sigmoid" in t for t in texts) == 4 and sum("softmax" in t for t in texts) == 4
    with pytest.raises(ValueError, match="two agent names"):
        plots.plot_ldc_architecture(("a",))


def _paired_frame() -> pd.DataFrame:
    rows = []
    for panel in ("Table 3", "Table 4"):
        for seed in range(3):
            for k, condition in enumerate(("messages", "ablated (0)")):
                rows.append(
                    {
                        "panel": panel,
                        "mode": "greedy",
                        "seed": seed,
                        "condition": condition,
                        "success_rate": 0.5 + 0.1 * seed - 0.05 * k,
                    }
                )
    return pd.DataFrame(rows)


def test_plot_paired_seeds_one_line_per_seed_and_the_mean():
    data = _paired_frame()
    fig = plots.plot_paired_seeds(
        data,
        "condition",
        col="panel",
        row="mode",
        order=["messages", "ablated (0)"],
        references={"Table 3": [(0.894, "paper")]},
        xlabel="condition",
    )
    axes = [ax for ax in fig.axes if ax.lines]
    assert [ax.get_title() for ax in axes] == ["greedy | Table 3", "greedy | Table 4"]
    first = axes[0]
    data_lines = [ln for ln in first.lines if ln.get_marker() not in (None, "None", "")]
    assert len(data_lines) == 4  # three seeds and the mean (the reference line has no marker)
    np.testing.assert_allclose(data_lines[0].get_ydata(), [0.5, 0.45])
    np.testing.assert_allclose(data_lines[-1].get_ydata(), [0.6, 0.55])  # mean over seeds
    assert [t.get_text() for t in first.texts] == ["paper"]
    assert not axes[1].texts
    assert [tick.get_text() for tick in first.get_xticklabels()] == ["messages", "ablated (0)"]
    assert first.get_xlabel() == "condition" and first.get_ylabel() == "success rate"
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()][-1] == "mean over seeds"


def test_plot_paired_seeds_skips_missing_conditions_of_a_seed():
    data = _paired_frame()
    data = data[~((data["seed"] == 0) & (data["condition"] == "ablated (0)"))]
    fig = plots.plot_paired_seeds(data, "condition", col="panel")
    lines = fig.axes[0].lines
    assert len(lines[0].get_xdata()) == 1  # seed 0 has only the "messages" point
    with pytest.raises(ValueError):
        plots.plot_paired_seeds(data.iloc[:0], "condition")


def test_plot_against_paper_bars_for_the_paper_and_dots_for_us():
    actions = list(paper.ACTIONS_IN_PAPER_ORDER)
    ours = pd.DataFrame(
        [
            {"table": t, "action": a, "scheme": s, "seed": k, "diff": 0.01 * k}
            for t in ("Table 1", "Table 2")
            for a in actions
            for s in ("episode", "rolling")
            for k in range(2)
        ]
    )
    ref = pd.DataFrame(
        [
            {"table": t, "action": a, "diff": 0.1 * i}
            for t in ("Table 1", "Table 2")
            for i, a in enumerate(actions)
        ]
    )
    fig = plots.plot_against_paper(
        ours, ref, "action", "diff", "scheme", "table", order=actions, ylabel="difference"
    )
    axes = [ax for ax in fig.axes if ax.patches]
    assert [ax.get_title() for ax in axes] == ["Table 1", "Table 2"]
    heights = [bar.get_height() for bar in axes[0].patches]
    np.testing.assert_allclose(heights, [0.0, 0.1, 0.2, 0.3, 0.4])
    assert sum(len(c.get_offsets()) for c in axes[0].collections) == len(actions) * 4
    assert [t.get_text() for t in axes[0].get_xticklabels()] == actions
    assert axes[0].get_ylabel() == "difference"
    (legend,) = fig.legends
    assert {t.get_text() for t in legend.get_texts()} == {"paper", "episode", "rolling"}


def _capacity_runs() -> pd.DataFrame:
    rows = []
    for k, m, values in ((2, 1, [0.3, 0.5]), (2, 4, [0.0, 0.02]), (10, 1, [0.004, 0.0])):
        for seed, v in enumerate(values):
            rows.append(
                {
                    "message_range": k,
                    "message_count": m,
                    "seed": seed,
                    "success_rate": v,
                    "converged": float(v > 0.01),
                    "message_bits": m * np.log2(k),
                }
            )
    return pd.DataFrame(rows)


def test_plot_capacity_grid_annotates_our_cells_and_shows_the_papers_yes_no():
    paper_grid = {(2, 1): True, (2, 4): False, (3, 1): False}
    fig = plots.plot_capacity_grid(_capacity_runs(), paper_grid, notes={(3, 1): " *"})
    ours, theirs = (ax for ax in fig.axes if ax.images)
    texts = [t.get_text() for t in ours.texts]
    assert "40.0%\n2/2" in texts and "1.0%\n1/2" in texts and "0.2%\n0/2" in texts
    assert texts.count("no runs") == 3  # the cells (3, 1), (3, 4), (10, 4) have no runs
    paper_texts = [t.get_text() for t in theirs.texts]
    assert paper_texts.count("Yes") == 1 and "No *" in paper_texts
    assert paper_texts.count("not in paper") == 3
    for ax in (ours, theirs):
        assert [t.get_text() for t in ax.get_yticklabels()] == ["0-1", "0-2", "0-9"]
        assert [t.get_text() for t in ax.get_xticklabels()] == ["1", "4"]
        assert ax.get_xlabel()
    # the panels share their rows: the left one names them, the right one's label would meet
    # the colour bar between the panels
    assert ours.get_ylabel() and not theirs.get_ylabel()
    assert any("success" in ax.get_ylabel() for ax in fig.axes if not ax.images)  # colour bar


def test_plot_capacity_scatter_one_dot_per_row_and_one_diamond_per_group():
    data = _capacity_runs()
    fig = plots.plot_capacity_scatter(data, references=[(0.01, "1%"), (0.012, "init")])
    (ax,) = fig.axes
    dots = sum(len(c.get_offsets()) for c in ax.collections if c.get_label().startswith("_"))
    diamonds = [c for c in ax.collections if not c.get_label().startswith("_")]
    assert dots == len(data)
    assert sum(len(c.get_offsets()) for c in diamonds) == 3
    assert sorted(c.get_label() for c in diamonds) == ["$N_{sym}$ = 10", "$N_{sym}$ = 2"]
    assert [t.get_text() for t in ax.texts] == ["1%", "init"]
    assert [t.get_ha() for t in ax.texts] == ["right", "left"]  # close lines: labels apart
    assert ax.get_xlabel() and ax.get_ylabel()


def test_plot_capacity_effects_two_log_panels_with_one_line_per_level():
    fig = plots.plot_capacity_effects(_capacity_runs())
    by_m, by_k = fig.axes
    assert by_m.get_xscale() == by_k.get_xscale() == "log"
    assert by_m.get_xlabel().startswith("tokens") and by_k.get_xlabel().startswith("symbols")
    assert [t.get_text() for t in by_m.get_legend().get_texts()] == ["2", "10"]
    assert [t.get_text() for t in by_k.get_legend().get_texts()] == ["1", "4"]
    assert by_m.get_ylabel()


def test_capacity_figures_refuse_empty_data():
    empty = pd.DataFrame(columns=["message_range", "message_count", "success_rate", "converged"])
    with pytest.raises(ValueError):
        plots.plot_capacity_grid(empty, {})
    with pytest.raises(ValueError):
        plots.plot_capacity_scatter(empty.assign(message_bits=[]))
    with pytest.raises(ValueError):
        plots.plot_capacity_effects(empty)


# ---------------------------------------------------------------------------- diagrams and style
def _all_text(fig) -> str:
    """Every text artist of ``fig`` (axes texts, titles, labels), joined."""
    from matplotlib.text import Text

    return "\n".join(t.get_text() for t in fig.findobj(Text))


def _shape(**changes):
    from types import SimpleNamespace

    from plancomm.config import Config

    fields = ("hidden", "layers", "frames", "horizon", "message_count", "message_range")
    base = {f: getattr(Config(), f) for f in fields}
    return SimpleNamespace(**(base | changes))


def test_ldc_architecture_labels_follow_the_config():
    default = _all_text(plots.plot_ldc_architecture())
    assert "128" not in default and "last 4 frames" in default and "2 × 64" in default
    wide = _all_text(plots.plot_ldc_architecture(cfg=_shape(hidden=128, layers=3, frames=6)))
    assert "3 × 128" in wide and "last 6 frames" in wide and "last 4 frames" not in wide
    assert "64" not in wide
    tokens = _all_text(plots.plot_ldc_architecture(cfg=_shape(message_range=4, message_count=3)))
    assert "sigmoid" not in tokens and "3 × softmax (4)" in tokens and "heard 3 tokens" in tokens
    assert "sigmoid" in default and "heard bit" in default


def test_ic_architecture_labels_follow_the_config_and_keywords_override_it():
    from plancomm.config import Config

    default = _all_text(plots.plot_ic_architecture())
    assert "128" not in default and "$H = 3$" in default and "last 4 frames" in default
    assert "8 × 8 logits" in default  # IC's own message space, not Config's single bit
    cfg = _shape(hidden=128, frames=6, horizon=2, message_count=4, message_range=5)
    text = _all_text(plots.plot_ic_architecture(cfg=cfg))
    assert "128 → 128 → 5 logits" in text and "2 × 128" in text and "64" not in text
    assert "last 6 frames" in text and "$H = 2$" in text and "$z_{t+3}^{(i)}$" not in text
    assert "4 × 5 logits" in text and "of 0..4" in text
    mixed = _all_text(plots.plot_ic_architecture(horizon=4, n_sym=3, cfg=cfg))
    assert "$H = 4$" in mixed and "4 × 3 logits" in mixed and "128" in mixed
    real = Config(model="ic", hidden=32, horizon=5)
    assert "$H = 5$" in _all_text(plots.plot_ic_architecture(cfg=real))


def test_model_order_and_colours_cover_every_model():
    from plancomm.names import MODELS

    assert set(plots.MODEL_ORDER) == set(MODELS) and len(plots.MODEL_ORDER) == len(MODELS)
    assert set(plots.MODEL_COLORS) == set(MODELS)
    assert len(set(plots.MODEL_COLORS.values())) == len(MODELS)  # distinguishable
    by_name = plots.model_palette(paper.MODEL_NAMES)
    assert list(by_name) == [paper.MODEL_NAMES[m] for m in plots.MODEL_ORDER]
    assert list(by_name.values()) == [plots.MODEL_COLORS[m] for m in plots.MODEL_ORDER]


def test_tables_write_rates_out_and_keep_scientific_notation_for_tiny_numbers():
    from plancomm.plots.style import plain_float

    assert [plain_float(x) for x in (0.0008, 0.9999, 5.327, 0.0, 1.0)] == [
        "0.0008",
        "0.9999",
        "5.327",
        "0",
        "1",
    ]
    assert plain_float(1.698e-23) == "1.70e-23" and plain_float(12_345_678.0) == "12,345,678"
    assert plain_float(float("nan")) == "nan"
    # a difference of two rates that is 1e-4 up to rounding reads as the rate it is
    assert plain_float(0.9785 - 0.9786) == "-0.0001" and plain_float(9.9e-5) == "9.90e-05"
    plots.set_style()
    assert "e-04" not in pd.DataFrame({"lr": [8e-4, 1.5e-3]}).to_string()
    assert plt.rcParams["figure.dpi"] >= 150


def test_models_get_the_same_colour_and_order_in_every_figure():
    from plancomm.plots.style import MODEL_COLORS, hue_colours

    order, palette = hue_colours(["ic", "nocomm", "ldc", "ic"])
    assert order == ["nocomm", "ldc", "ic"] and palette == MODEL_COLORS
    names, named = hue_colours(["Intention Comm.", "No communication"])
    assert names == ["No communication", "Intention Comm."]
    assert named["Intention Comm."] == MODEL_COLORS["ic"]
    # anything that is not the models gets colours no model has
    order, other = hue_colours(["rolling", "episode"])
    assert order == ["rolling", "episode"] and set(other) == {"rolling", "episode"}
    assert not set(other.values()) & set(MODEL_COLORS.values())
    # two arms of one model must not share a colour (nor take a model's)
    _, arms = hue_colours(["LDC, 2 x 6 symbols", "LDC, DIAL channel"])
    assert len(set(arms.values())) == 2 and not set(arms.values()) & set(MODEL_COLORS.values())


def test_reference_lines_keep_one_style_and_join_the_legend():
    import matplotlib.pyplot as plt
    import pytest

    from plancomm.plots import REFERENCE_STYLES, draw_levels, level_style

    assert level_style("the paper's LDC (Table 3)") == REFERENCE_STYLES["the paper"]
    with pytest.raises(ValueError, match="a guess"):
        level_style("a guess")
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label="LDC")
    ax.legend(title="model")
    draw_levels(ax, {"random policy": 0.1, "the paper's value": 0.9})
    legend = ax.get_legend()
    assert [t.get_text() for t in legend.get_texts()] == [
        "LDC",
        "random policy",
        "the paper's value",
    ]
    assert legend.get_title().get_text() == "model"
    assert [line.get_linestyle() for line in ax.get_lines()[1:]] == [":", "--"]
    plt.close(fig)


def test_the_headline_figure_draws_ours_and_the_papers_table_5():
    import matplotlib.pyplot as plt
    import pytest

    from plancomm.plots import plot_headline

    row = {"table": "5", "metric": "success_rate", "scheme": "rolling", "setting": "10x10"}
    rows = [
        {**row, "model": m, "mean": 0.5, "ci_low": 0.4, "ci_high": 0.6, "paper": p}
        for m, p in (("nocomm", 0.0), ("ldc", 0.3), ("ic", 0.99))
    ]
    fig = plot_headline({"rows": rows})
    ax = fig.axes[0]
    assert len(ax.patches) == 3 and ax.get_ylabel() and ax.get_xlabel()
    assert sorted(
        round(line.get_ydata()[0], 2) for line in ax.get_lines() if len(line.get_ydata()) == 2
    ) == [0.0, 0.3, 0.99]
    plt.close(fig)
    with pytest.raises(ValueError, match="no Table 5"):
        plot_headline({"rows": rows}, scheme="episode")


def _plans_runs() -> pd.DataFrame:
    rows = []
    for task, grids in (("forced", (3, 4)), ("intention", (4,))):
        for grid in grids:
            for arm in ("ldc", "ic"):
                for seed in range(3):
                    solved = not (arm == "ic" and grid == 4 and seed > 0)
                    rows.append(
                        {
                            "task": task,
                            "grid": grid,
                            "arm": arm,
                            "seed": seed,
                            "cap": 5_000_000,
                            "solve_steps": 1e6 * (grid + seed) if solved else float("nan"),
                            "decoded": 0.5 + 0.1 * seed if arm == "ldc" else 0.2,
                            "decoded_majority": 1 / grid**2,
                        }
                    )
    return pd.DataFrame(rows)


def test_steps_to_solve_draws_unsolved_seeds_at_their_cap_one_panel_per_task():
    names = {"ldc": "LDC", "ic": "IC"}
    fig = plots.plot_steps_to_solve(_plans_runs(), ["ldc", "ic"], names)
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["forced", "intention"]
    assert "steps to 90%" in axes[0].get_ylabel() and axes[0].get_xlabel() == "grid"
    # forced: IC on 4 x 4 has 2 unsolved seeds, drawn at the cap as open markers
    open_points = [
        c.get_offsets()
        for c in axes[0].collections
        if len(c.get_offsets()) and not c.get_facecolors().any()
    ]
    at_cap = np.concatenate(open_points)[:, 1]
    assert len(at_cap) == 2 and set(at_cap) == {5_000_000}
    legend = [t.get_text() for t in axes[-1].get_legend().get_texts()]
    assert legend[:2] == ["LDC", "IC"] and "step cap" in legend[-1]


def test_steps_to_solve_names_an_arm_without_a_model_colour():
    with pytest.raises(ValueError, match="ic-h1"):
        plots.plot_steps_to_solve(_plans_runs(), ["ldc", "ic-h1"], {})


def test_decoding_draws_each_seed_and_a_guessing_bar_per_group_one_panel_per_task():
    runs = _plans_runs()
    runs.loc[runs["arm"] == "ic", "decoded"] = [float("nan")] * 3 + [0.2] * 6  # one undecoded group
    fig = plots.plot_decoding(runs, ["ldc", "ic"], {"ldc": "LDC", "ic": "IC"})
    forced, intention = fig.axes[:2]
    assert [forced.get_title(), intention.get_title()] == ["forced", "intention"]
    assert forced.get_ylabel() == "held-out decoding accuracy" and forced.get_xlabel() == "grid"
    seeds = [
        len(c.get_offsets()) for c in forced.collections if type(c).__name__ == "PathCollection"
    ]
    assert seeds == [6, 3]  # LDC on 3 x 3 and 4 x 4, IC on 4 x 4 only (3 x 3 undecoded)
    bars = [c for c in forced.collections if type(c).__name__ == "LineCollection"]
    levels = sorted(seg[0, 1] for bar in bars for seg in bar.get_segments())
    assert levels == pytest.approx([1 / 16, 1 / 16, 1 / 9])
    legend = [t.get_text() for t in intention.get_legend().get_texts()]
    assert legend == ["LDC", "IC", "guessing the commonest answer"]
    plt.close(fig)
    with pytest.raises(ValueError, match="ic-h1"):
        plots.plot_decoding(runs, ["ic-h1"], {})
    with pytest.raises(ValueError, match="no decoded runs"):
        plots.plot_decoding(runs.assign(decoded=float("nan")), ["ldc"], {})


def test_solve_curves_draw_a_line_per_seed_and_the_random_level_per_setting():
    rows = [
        {"task": task, "grid": grid, "setting": f"{task}{grid}", "arm": arm, "seed": seed}
        | {"env_steps": step, "greedy": 0.1 * step}
        for task, grid in (("forced", 3), ("forced", 4), ("intention", 4))
        for arm in ("ldc", "ic", "ic-h1")  # ic-h1 has no model colour: not asked for, not drawn
        for seed in range(2)
        for step in (1, 2, 3)
    ]
    levels = {"forced3": 0.14, "forced4": 0.07, "intention4": 0.05}
    fig = plots.plot_solve_curves(
        pd.DataFrame(rows), ["ldc", "ic"], {"ldc": "L", "ic": "I"}, levels
    )
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["forced 3 x 3", "forced 4 x 4", "intention 4 x 4"]
    for ax, level in zip(axes, levels.values(), strict=True):
        flat = [ln for ln in ax.get_lines() if len(set(ln.get_ydata())) == 1]
        assert len(ax.get_lines()) == 5 and flat[0].get_ydata()[0] == level  # 4 seeds + level
    assert [t.get_text() for t in axes[-1].get_legend().get_texts()] == ["L", "I", "random policy"]
    assert axes[0].get_ylabel().startswith("greedy success") and axes[0].get_xlabel()
    plt.close(fig)
    with pytest.raises(ValueError, match="no curves"):
        plots.plot_solve_curves(pd.DataFrame(rows[:0], columns=list(rows[0])), ["ldc"], {}, levels)


def test_deadline_scores_draw_each_seed_and_both_scripted_teams_per_intention_grid():
    runs = _plans_runs().assign(deadline_greedy=lambda d: 0.4 + 0.05 * d["seed"])
    references = {4: {"convention": 0.55, "announcer": 0.65}}
    fig = plots.plot_deadline_scores(runs, ["ldc", "ic"], {"ldc": "L", "ic": "I"}, references)
    (ax,) = fig.axes  # the intention task's one grid; forced runs are left out
    assert ax.get_title() == "intention 4 x 4" and "deadline" in ax.get_ylabel()
    levels = sorted(ln.get_ydata()[0] for ln in ax.get_lines() if list(ln.get_xdata()) == [0, 1])
    assert levels == [0.55, 0.65]  # horizontal lines across the panel
    seeds = [c.get_offsets() for c in ax.collections if type(c).__name__ == "PathCollection"]
    assert [len(s) for s in seeds] == [3, 3]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["L", "I", "convention (never talks)", "announcer"]
    plt.close(fig)
    with pytest.raises(ValueError, match="no intention runs"):
        plots.plot_deadline_scores(runs[runs["task"] == "forced"], ["ldc"], {}, references)
