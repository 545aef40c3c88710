"""Reading the plans-versus-percepts sweep back: rows per run and per cell, and the comparison
that answers the question (it must be able to say plans, percepts, no difference, or wait)."""

import numpy as np
import pytest
from _helpers import plans_record as _record

from plancomm import plans, plans_text
from plancomm.budgets import get_budget
from plancomm.experiments import forced_setting, intention_setting

PAPER = get_budget("paper")


def test_runs_and_cells_read_every_field_and_the_deciding_score_per_task():
    f3, i4 = forced_setting(3), intention_setting(4)
    records = [_record("ldc", f3, s, 0.9 + 0.01 * s, solve=10_000 * (s + 1)) for s in range(5)]
    records += [_record("ic", i4, s, 1.0, deadline=0.5) for s in range(3)]
    runs = plans.runs_frame(records)
    assert len(runs) == 8 and set(runs["task"]) == {"forced", "intention"}
    row = runs.iloc[0]
    assert row["shuffle_drop_points"] == pytest.approx(80.0) and row["speaker_bits"] == 1.5
    cells = plans.cells_frame(runs).set_index(["task", "arm"])
    forced = cells.loc[("forced", "ldc")]
    assert forced["complete"] and forced["solved"] == 5 and forced["median_solve_steps"] == 30_000
    assert forced["score"] == pytest.approx(92.0) and forced["score_high"] <= 100
    intention = cells.loc[("intention", "ic")]
    assert not intention["complete"] and intention["score"] == pytest.approx(50.0)  # deadline
    with pytest.raises(ValueError, match="task must be"):
        plans.score_column("table5")


@pytest.mark.parametrize(
    "plan, percept, verdict",
    [
        ([90, 92, 94, 91, 93], [50, 52, 49, 51, 48], "plans ahead"),
        ([50, 52, 49, 51, 48], [90, 92, 94, 91, 93], "percepts ahead"),
        ([90, 91, 92, 91, 90], [91, 90, 92, 90, 91], "no difference"),
        ([10, 90, 50, 30, 70], [40, 60, 50, 55, 45], "undecided"),
    ],
)
def test_the_comparison_can_reach_each_verdict(plan, percept, verdict):
    out = plans.compare(plan, percept)
    assert out["verdict"] == verdict
    assert out["low"] <= out["difference"] <= out["high"]
    assert out["difference"] == pytest.approx(np.mean(plan) - np.mean(percept))


def test_a_cell_short_of_seeds_is_not_measured_and_says_how_many():
    out = plans.compare([90, 91], [50, 52, 49, 51, 48])
    assert out["verdict"] == "not measured" and not out["measured"]
    assert np.isnan(out["difference"])


def test_the_answer_sentence_states_the_points():
    f3 = forced_setting(3)
    records = [_record("ldc", f3, s, 0.5 + 0.01 * s) for s in range(5)]
    records += [_record("ic", f3, s, 0.9 + 0.01 * s) for s in range(5)]
    table = plans.answer(plans.runs_frame(records), {"forced": [3, 4]})
    assert list(table["verdict"]) == ["plans ahead", "not measured"]
    assert list(table["measured"]) == [True, False]
    sentence = plans_text.answer_sentence(table.iloc[0])
    assert "+40.0 points" in sentence and sentence.startswith("forced 3 x 3: plans ahead")
    short = plans_text.answer_sentence(table.iloc[1])
    assert short == "forced 4 x 4: not measured (0 and 0 of 5 seeds)."
    curves = plans.solve_curves(records)
    assert len(curves) == 20 and set(curves["arm"]) == {"ldc", "ic"}


def test_cells_and_answers_carry_the_curve_labels_against_the_random_level():
    f6 = forced_setting(6)
    records = [_record("ldc", f6, s, 0.95, 10_000, plateau=(0.6, 0.97, 0.99)) for s in range(5)]
    records += [_record("ic", f6, s, 0.003, plateau=(0.03, 0.03, 0.031)) for s in range(5)]
    unlabelled = plans.cells_frame(plans.runs_frame(records))
    assert unlabelled["curve"].isna().all()  # no random level given: no label, no guess
    runs = plans.runs_frame(records, {f6: 0.028})
    cells = plans.cells_frame(runs).set_index("arm")
    assert cells.loc["ldc", "curve"] == "converged" and cells.loc["ic", "curve"] == "not taken off"
    row = plans.answer(runs, {"forced": [6]}).iloc[0]
    assert (row["ic_curve"], row["ldc_curve"]) == ("not taken off", "converged")
    sentence = plans_text.answer_sentence(row)
    assert sentence.startswith("forced 6 x 6: percepts ahead (IC 0.3% against LDC 95.0%")
    assert sentence.endswith("; IC's seeds not taken off by the step cap).")
    # flat well above the random level is converged, not "not taken off"
    flat = [_record("ic", f6, s, 0.2, plateau=(0.2, 0.2, 0.2)) for s in range(5)]
    assert plans.cells_frame(plans.runs_frame(flat, {f6: 0.028}))["curve"].iloc[0] == "converged"
    # neither arm left the random level: no verdict, however the two means compare
    stuck = [_record("ldc", f6, s, 0.003, plateau=(0.029, 0.03, 0.03)) for s in range(5)]
    both = plans.runs_frame(stuck + records[5:], {f6: 0.028})
    row = plans.answer(both, {"forced": [6]}).iloc[0]
    assert plans.compare([0.3] * 5, [0.3] * 5)["verdict"] == "no difference"
    assert row["verdict"] == plans.NEITHER_TOOK_OFF and row["measured"]
    assert "neither took off" in plans_text.tally_sentence(plans.answer(both, {"forced": [6]}))


def test_random_levels_cover_every_setting_and_fall_as_the_grid_grows():
    from plancomm.experiments import PLANS_FORCED, PLANS_INTENTION

    levels = plans.random_levels(episodes=300)
    forced = [levels[forced_setting(x)] for x in sorted(PLANS_FORCED)]
    assert len(levels) == len(PLANS_FORCED) + len(PLANS_INTENTION)
    assert all(0 < v < 0.5 for v in levels.values())
    assert forced == sorted(forced, reverse=True)  # a random walk finds a far goal less often
    assert plans.random_levels(episodes=300) == levels  # seeded: the same numbers again


def test_a_difference_of_two_rates_keeps_its_interval_within_100_points():
    """Five seeds split between 0 and 100% give a Welch interval past -100 points; no two rates
    differ by more, so the interval stops there and the verdict is the same."""
    from plancomm.stats import difference_ci

    plan, percept = [1, 2, 1, 2, 1], [100, 100, 99, 10, 15]
    raw = difference_ci(plan, percept)
    assert raw.low < -100  # the premise: the unclipped interval leaves the range
    out = plans.compare(plan, percept)
    assert out["low"] == -100.0 and out["high"] == pytest.approx(raw.high) and raw.high < 0
    assert out["verdict"] == "percepts ahead"


def test_each_talking_arm_is_measured_against_silence():
    f4, f6 = forced_setting(4), forced_setting(6)
    flat = (0.029, 0.03, 0.03)  # at the random level (2.8%) on 6 x 6
    records = [_record("nocomm", f4, s, 0.08 + 0.01 * (s % 2)) for s in range(5)]
    records += [_record("ldc", f4, s, 0.99 - 0.01 * (s % 2)) for s in range(5)]
    records += [_record("ic", f4, s, 0.08 + 0.01 * (s % 3)) for s in range(5)]
    records += [_record(a, f6, s, 0.003, plateau=flat) for a in ("nocomm", "ldc") for s in range(5)]
    runs = plans.runs_frame(records, {f4: 0.07, f6: 0.028})
    table = plans.against_silence(runs, {"forced": [4, 6]}).set_index(["grid", "arm"])
    assert table.loc[(4, "ldc"), "verdict"] == "talking ahead"
    assert table.loc[(4, "ldc"), "silent"] == pytest.approx(8.4)
    assert table.loc[(4, "ic"), "verdict"] == "no difference"
    assert table.loc[(6, "ldc"), "verdict"] == plans.NEITHER_TOOK_OFF
    assert table.loc[(6, "ic"), "verdict"] == plans.NOT_MEASURED  # no IC seeds on 6 x 6
    text = plans_text.silence_sentence(table.reset_index(), "forced")
    assert text.startswith("Against no communication on forced: LDC on 4 x 4 98.6% against 8.4%")
    assert "IC on 6 x 6 not measured." in text
