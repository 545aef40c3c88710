"""Chapter 05's figures draw what they are given, labelled."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from plancomm import plots


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _texts(fig) -> list[str]:
    return [t.get_text() for ax in fig.axes for t in ax.texts]


def test_ic_architecture_names_every_module_and_the_plan_steps():
    fig = plots.plot_ic_architecture(horizon=3, n_comp=8, n_sym=8)
    text = "\n".join(_texts(fig))
    for needle in (
        "encoder",
        "critic",
        "ITGM",
        "MGN",
        "self-attention",
        "mean pool",
        "8 heads",
        "teammate $j$ at step $t+1$",
        "$W_{trans}$",
        "real action",
    ):
        assert needle in text, needle
    assert "$z_{t+3}^{(i)}$" in text and "$z_{t+4}^{(i)}$" not in text
    assert "8 × 8 logits" in text and "of 0..7" in text
    short = "\n".join(_texts(plots.plot_ic_architecture(horizon=2, n_comp=4, n_sym=5)))
    assert "$z_{t+2}^{(i)}$" in short and "$z_{t+3}^{(i)}$" not in short
    assert "4 × 5 logits" in short and "$H = 2$" in short
    with pytest.raises(ValueError, match="horizon >= 1"):
        plots.plot_ic_architecture(horizon=0)


def test_attention_maps_show_each_matrix_with_its_values():
    rng = np.random.default_rng(0)
    maps = [rng.dirichlet(np.ones(3), size=3) for _ in range(3)]
    fig = plots.plot_attention_maps(maps, ["mean", "step a", "step b"], ncols=2)
    panels = [ax for ax in fig.axes if ax.images]
    assert [ax.get_title() for ax in panels] == ["mean", "step a", "step b"]
    for ax, m in zip(panels, maps, strict=True):
        np.testing.assert_allclose(ax.images[0].get_array(), m)
        assert ax.images[0].get_clim() == (0.0, 1.0)
        assert [t.get_text() for t in ax.texts] == [f"{v:.2f}" for v in m.ravel()]
        assert ax.get_xlabel() and ax.get_ylabel()
    assert any(ax.get_ylabel() == "attention weight" for ax in fig.axes)  # the colour bar
    with pytest.raises(ValueError, match="square"):
        plots.plot_attention_maps([np.ones((2, 3))], ["x"])
    with pytest.raises(ValueError, match="one title per map"):
        plots.plot_attention_maps(maps, ["only one"])


def _usage():
    rng = np.random.default_rng(1)
    freq = rng.dirichlet(np.ones(8), size=(2, 8))
    entropy = pd.DataFrame(
        [
            {"sender": a, "component": c, "H(M) bits": 2.0 + 0.1 * c, "H(M | plan) bits": 1.0 + a}
            for a in (0, 1)
            for c in range(8)
        ]
    )
    return freq, entropy


def test_message_usage_draws_frequencies_and_entropies():
    freq, entropy = _usage()
    fig = plots.plot_message_usage(freq, entropy)
    heat = [ax for ax in fig.axes if ax.images]
    assert len(heat) == 2
    for ax, f in zip(heat, freq, strict=True):
        np.testing.assert_allclose(ax.images[0].get_array(), f)
        assert ax.get_xlabel() == "symbol" and "component" in ax.get_ylabel()
    bars_ax = next(ax for ax in fig.axes if ax.get_ylabel() == "entropy (bits)")
    heights = sorted(round(p.get_height(), 6) for p in bars_ax.patches)
    expected = sorted(
        [round(v, 6) for v in entropy["H(M) bits"]]
        + [round(v, 6) for v in entropy["H(M | plan) bits"]]
    )
    assert heights == expected
    assert bars_ax.get_lines()[0].get_ydata()[0] == pytest.approx(3.0)  # log2 8
    with pytest.raises(ValueError, match="senders"):
        plots.plot_message_usage(freq[0], entropy)
    with pytest.raises(ValueError, match="columns"):
        plots.plot_message_usage(freq, entropy.drop(columns="H(M) bits"))


def test_probe_bars_one_panel_per_column_value_with_the_data():
    data = pd.DataFrame(
        {
            "agent": ["agent 0"] * 4 + ["agent 1"] * 4,
            "k": [1, 1, 2, 2] * 2,
            "source": ["probe", "baseline"] * 4,
            "accuracy": np.linspace(0.1, 0.8, 8),
        }
    )
    fig = plots.plot_probe_bars(data, x="k", hue="source", col="agent", xlabel="steps ahead k")
    panels = [ax for ax in fig.axes if ax.patches]
    assert [ax.get_title() for ax in panels] == ["agent 0", "agent 1"]
    for ax, (_, sub) in zip(panels, data.groupby("agent"), strict=True):
        heights = sorted(round(p.get_height(), 6) for p in ax.patches if p.get_height() > 0)
        assert heights == sorted(round(v, 6) for v in sub["accuracy"])
        assert ax.get_xlabel() == "steps ahead k" and ax.get_ylabel() == "held-out accuracy"
    with pytest.raises(ValueError, match="at least one row"):
        plots.plot_probe_bars(data.iloc[:0], x="k", hue="source")


def test_wrap_xticklabels_breaks_long_names():
    import matplotlib.pyplot as plt

    from plancomm.plots import wrap_xticklabels

    fig, ax = plt.subplots()
    ax.bar([0, 1], [1, 2])
    ax.set_xticks([0, 1], ["LDC (1-bit emergent)", "IC"])
    wrap_xticklabels(fig, width=10)
    labels = [t.get_text() for t in ax.get_xticklabels()]
    assert labels == ["LDC (1-bit\nemergent)", "IC"]
    plt.close(fig)
