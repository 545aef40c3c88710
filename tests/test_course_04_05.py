"""The package functions of chapters 04 (the capacity study) and 05 (Intention Communication):
the judgements of an effect's sign and ratio, ``train``'s agent factory, the capacity
module's tables and fits, and the message-usage figure."""

from __future__ import annotations

import dataclasses
import math

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
import pytest
import torch

from plancomm import judgement, plots
from plancomm.a2c import train
from plancomm.agents.ldc import LDCAgent
from plancomm.analysis import capacity
from plancomm.budgets import get_budget
from plancomm.config import make_agent, seed_everything

# --- judgement: signs and ratios only where the interval excludes 0 -----------------------


@pytest.mark.parametrize(
    ("low", "high", "sign"),
    [
        (0.01, 0.02, "positive"),
        (-0.05, -0.02, "negative"),
        (-0.005, 0.012, judgement.INDISTINGUISHABLE),
        (1e-17, 3e-17, judgement.INDISTINGUISHABLE),  # a bootstrap of constant data
        (-3e-17, -1e-17, judgement.INDISTINGUISHABLE),
        (0.0, 0.0, judgement.INDISTINGUISHABLE),
        (float("nan"), float("nan"), judgement.INDISTINGUISHABLE),
    ],
)
def test_effect_sign_claims_a_sign_only_when_the_interval_excludes_zero(low, high, sign):
    assert judgement.effect_sign(low, high) == sign


def test_effect_sign_rejects_an_inverted_interval():
    with pytest.raises(ValueError, match="low <= high"):
        judgement.effect_sign(0.2, 0.1)


def test_effect_ratio_needs_both_intervals_to_exclude_zero():
    b_m, b_k = (-0.037, -0.051, -0.025), (0.003, -0.005, 0.012)
    assert judgement.effect_ratio(b_m, b_k) is None
    assert judgement.effect_ratio(b_k, b_m) is None
    assert judgement.effect_ratio(b_m, (-0.01, -0.02, -0.005)) == pytest.approx(3.7)


def test_compare_effects_states_a_ratio_only_between_nonzero_effects():
    zero = judgement.compare_effects("b_M", (-0.037, -0.05, -0.02), "b_K", (0.003, -0.005, 0.01))
    assert "no ratio" in zero and "times" not in zero
    assert "b_M is negative" in zero and f"b_K is {judgement.INDISTINGUISHABLE}" in zero
    both = judgement.compare_effects("b_M", (-0.04, -0.05, -0.03), "b_K", (-0.01, -0.02, -0.005))
    assert "4.0 times" in both and "no ratio" not in both


def test_effect_sentence_reads_its_sign_from_the_interval():
    text = judgement.effect_sentence("b_K", (-0.0, 1e-18, 2e-18), "per doubling")
    assert text.endswith(judgement.INDISTINGUISHABLE) and "positive" not in text
    assert judgement.effect_sentence("b_M", (-0.04, -0.05, -0.03)).endswith("negative")


# --- train: an agent factory in place of make_agent ----------------------------------------


def _tiny(k=2, m=1, **overrides):
    cfg = capacity.capacity_config(k, m, 0, get_budget("smoke"), **overrides)
    return dataclasses.replace(cfg, total_env_steps=cfg.num_envs * 2)


class _Marked(LDCAgent):
    """An LDC agent of another class, to see which class ``train`` builds."""


def test_train_builds_the_agent_the_factory_returns_after_the_same_seeding():
    cfg = _tiny()
    calls = []

    def factory(c):
        calls.append(c)
        return _Marked.from_config(c)

    result = train(cfg, progress=False, agent_factory=factory)
    assert calls == [cfg] and isinstance(result.agent, _Marked)
    # the factory is called after seed_everything(cfg.seed): the weights make_agent would start from
    seed_everything(cfg.seed)
    reference = make_agent(cfg)
    seed_everything(cfg.seed)
    built = factory(cfg)
    for a, b in zip(reference.parameters(), built.parameters(), strict=True):
        assert torch.equal(a, b)


def test_train_takes_an_agent_or_a_factory_not_both():
    cfg = _tiny()
    with pytest.raises(ValueError, match="not both"):
        train(cfg, progress=False, agent=make_agent(cfg), agent_factory=make_agent)


# --- the capacity module ------------------------------------------------------------------


def test_message_spaces_follow_the_input_and_loss_formulas():
    spaces = capacity.message_spaces(ranges=(2, 10), counts=(1, 4))
    assert len(spaces) == 4
    one_bit = spaces[(spaces["N_sym"] == 2) & (spaces["N_comp"] == 1)].iloc[0]
    assert one_bit["input width"] == capacity.OBS_WIDTH + 1 and one_bit["speaker outputs"] == 1
    wide = spaces[(spaces["N_sym"] == 10) & (spaces["N_comp"] == 4)].iloc[0]
    assert wide["input width"] == capacity.OBS_WIDTH + 40
    assert wide["speaker outputs"] == 40 and wide["log-prob terms"] == 4
    assert wide["bits = N_comp log2 N_sym"] == pytest.approx(4 * math.log2(10))


def _synthetic_runs(b_k, b_m, seeds=4, noise=0.01, seed=0):
    rng = np.random.default_rng(seed)
    rows = [
        {
            "message_range": k,
            "message_count": m,
            "seed": s,
            "greedy": 0.4 + b_k * np.log2(k) + b_m * np.log2(m) + rng.normal(0, noise),
        }
        for k in (2, 5, 10, 100)
        for m in (1, 2, 4, 10)
        for s in range(seeds)
    ]
    return pd.DataFrame(rows)


def test_capacity_slopes_recover_known_slopes_and_their_signs():
    slopes = capacity.capacity_slopes(_synthetic_runs(0.0, -0.04), "greedy", resamples=300)
    est, _, high = slopes["b_comp"]
    assert est == pytest.approx(-0.04, abs=0.005) and high < 0
    assert judgement.effect_sign(*slopes["b_sym"][1:]) == judgement.INDISTINGUISHABLE


def test_capacity_slopes_need_two_seeds_in_every_cell():
    with pytest.raises(ValueError, match="2 seeds"):
        capacity.capacity_slopes(_synthetic_runs(0.0, -0.04, seeds=1), "greedy", resamples=10)


def test_load_sweep_names_what_is_missing(tmp_path):
    with pytest.raises(ValueError, match="reproduce --budget paper --only table6"):
        capacity.load_sweep(tmp_path, get_budget("paper"))


def test_curve_labels_tell_a_climbing_run_from_a_flat_one():
    steps = np.arange(1, 101) * 1000
    climbing = pd.DataFrame(
        {
            "env_steps": steps,
            "episodes": 10 * np.arange(1, 101),
            "success_rate": np.linspace(0.3, 0.9, 100),
        }
    )
    flat = climbing.assign(success_rate=0.9)
    never = climbing.assign(success_rate=0.2)
    curves = pd.concat(
        [climbing.assign(run_id="up"), flat.assign(run_id="flat"), never.assign(run_id="low")]
    )
    labels = capacity.curve_labels(curves, random_level=0.2)
    assert labels.to_dict() == {
        "up": judgement.NOT_CONVERGED,
        "flat": judgement.CONVERGED,
        "low": judgement.NOT_TAKEN_OFF,
    }


# --- the message-usage figure: no empty panel ------------------------------------------------


def _channel(bits):
    return pd.DataFrame(
        [
            {"sender": a, "component": c, "H(M) bits": bits, "H(M | plan) bits": bits / 2}
            for a in (0, 1)
            for c in range(3)
        ]
    )


def test_message_usage_drops_the_entropy_panel_when_every_entropy_is_zero():
    freq = np.zeros((2, 3, 4))
    freq[:, :, 1] = 1.0  # one symbol per component: a constant message
    fig = plots.plot_message_usage(freq, _channel(0.0))
    titles = [ax.get_title() for ax in fig.axes]
    assert "entropy per component" not in titles
    assert sum("symbols sent" in t for t in titles) == 2


def test_message_usage_keeps_the_entropy_panel_when_the_channel_varies():
    freq = np.full((2, 3, 4), 0.25)
    fig = plots.plot_message_usage(freq, _channel(1.5))
    assert "entropy per component" in [ax.get_title() for ax in fig.axes]


def test_message_usage_colour_bar_sits_below_the_heatmaps():
    freq = np.full((2, 3, 4), 0.25)
    fig = plots.plot_message_usage(freq, _channel(1.5))
    fig.canvas.draw()
    bar = next(ax for ax in fig.axes if ax.get_xlabel() == "share of steps")
    heatmaps = [ax for ax in fig.axes if "symbols sent" in ax.get_title()]
    assert bar.get_position().y1 <= min(ax.get_position().y0 for ax in heatmaps)


def test_message_usage_draws_one_sender_without_an_entropy_panel():
    freq = np.zeros((1, 3, 4))
    freq[:, :, 0] = 1.0
    fig = plots.plot_message_usage(freq, _channel(0.0).query("sender == 0"), senders=["agent 0"])
    assert [ax.get_title() for ax in fig.axes if ax.get_title()] == ["agent 0: symbols sent (%)"]
