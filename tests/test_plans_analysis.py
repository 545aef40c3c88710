"""Reading the plans-versus-percepts sweep back: rows per run and per cell, and the comparison
that answers the question (it must be able to say plans, percepts, no difference, or wait)."""

import dataclasses

import numpy as np
import pytest
from _helpers import plans_record as _record

from plancomm import plans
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
    sentence = plans.answer_sentence(table.iloc[0])
    assert "+40.0 points" in sentence and sentence.startswith("forced 3 x 3: plans ahead")
    short = plans.answer_sentence(table.iloc[1])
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
    sentence = plans.answer_sentence(row)
    assert sentence.startswith("forced 6 x 6: percepts ahead (IC 0.3% against LDC 95.0%")
    assert sentence.endswith("; IC's seeds not taken off by the step cap).")
    # flat well above the random level is converged, not "not taken off"
    flat = [_record("ic", f6, s, 0.2, plateau=(0.2, 0.2, 0.2)) for s in range(5)]
    assert plans.cells_frame(plans.runs_frame(flat, {f6: 0.028}))["curve"].iloc[0] == "converged"


def test_the_trend_sentence_reads_one_arm_across_grids_and_names_missing_seeds():
    records = [_record("ic", forced_setting(3), s, 0.8, solve=5_000) for s in range(5)]
    records += [_record("ic", forced_setting(5), s, 0.02 * s) for s in range(3)]
    records += [_record("ldc", forced_setting(5), s, 0.99, solve=1) for s in range(5)]
    records += [_record("ldc", intention_setting(4), s, 1.0, deadline=0.4) for s in range(5)]
    cells = plans.cells_frame(plans.runs_frame(records))
    text = plans.trend_sentence(cells, "forced", "ic")
    assert text == (
        "IC: plans, straight-through bits, forced task, greedy success: 80.0% on 3 x 3 "
        "(5 of 5 seeds solved), 2.0% on 5 x 5 (0 of 3 seeds solved; 3 of 5 seeds so far)."
    )
    assert "no finished intention run" in plans.trend_sentence(cells, "intention", "ic")
    forced = plans.trend_paragraph(cells, "forced")
    assert forced.startswith("No communication has no finished forced run yet. LDC: percepts")
    assert plans.trend_paragraph(cells, "intention", ["ic"]) == (
        "No intention-task run of ic has finished yet."
    )
    assert plans.trend_sentence(cells, "intention", "ldc").endswith(
        "at the deadline: 40.0% on 4 x 4 (5 seeds)."
    )
    with pytest.raises(ValueError, match="arm must be one of"):
        plans.trend_sentence(cells, "forced", "LDC")


def test_the_information_sentence_names_the_mute_cells_beside_its_positive_control():
    f3, f5 = forced_setting(3), forced_setting(5)
    records = [_record("ldc", f3, s, 0.99) for s in range(5)]  # 1.5 bits (the helper's)
    quiet = {"speaker_bits": [0.01, 0.02], "saturation": 1.0, "listening": 0.0}
    mute = [dataclasses.replace(_record("ic", f5, s, 0.01), channel=quiet) for s in range(5)]
    silent = [dataclasses.replace(_record("nocomm", f3, s, 0.3), channel=None) for s in range(5)]
    cells = plans.cells_frame(plans.runs_frame(records + mute + silent))
    assert plans.information_sentence(cells, 5.16) == (
        "The measure that finds 5.16 bits in a scripted announcer's messages finds under 0.05 "
        "bits in 1 of the 2 talking cells: IC: plans, straight-through bits on forced 5 x 5 "
        "(0.015)."
    )
    talking = plans.cells_frame(plans.runs_frame(records))
    assert "at least 0.05 bits in every one of the 1 talking cells" in (
        plans.information_sentence(talking, 5.16)
    )


def test_the_decoding_sentence_gives_the_gain_over_guessing_and_names_the_mute_cells():
    f3, f5 = forced_setting(3), forced_setting(5)
    records = [_record("ldc", f3, s, 0.99) for s in range(5)]  # 70% against 10% (the helper's)
    quiet = {"decoded": [0.05, 0.07], "decoded_majority": [0.05, 0.05], "speaker_bits": [0.0]}
    mute = [dataclasses.replace(_record("ic", f5, s, 0.01), channel=quiet) for s in range(5)]
    silent = [dataclasses.replace(_record("nocomm", f3, s, 0.3), channel=None) for s in range(5)]
    runs = plans.runs_frame(records + mute + silent)
    assert runs.loc[0, "decoded"] == pytest.approx(0.7) and runs["decoded"].isna().sum() == 5
    cells = plans.cells_frame(runs)
    assert plans.decoding_sentence(cells, (1.0, 0.125)) == (
        "From a scripted announcer's message alone, a decoder fitted on other episodes names "
        "what the listener needs at 100.0% of steps (guessing the commonest answer: 12.5%). From "
        "the trained messages it gains +1.0 to +60.0 points over guessing across the 2 talking "
        "cells, most for LDC: percepts, straight-through bits on forced 3 x 3 (70.0% against "
        "10.0%); at most 2 points in 1: IC: plans, straight-through bits on forced 5 x 5."
    )
    assert plans.decoding_sentence(cells, (1.0, 0.125), floor=0.5).endswith(
        "(70.0% against 10.0%)."
    )
    assert plans.decoding_sentence(
        plans.cells_frame(plans.runs_frame(silent)), (1.0, 0.1)
    ).endswith("no finished talking run has been decoded yet.")


def test_random_levels_cover_every_setting_and_fall_as_the_grid_grows():
    from plancomm.experiments import PLANS_FORCED, PLANS_INTENTION

    levels = plans.random_levels(episodes=300)
    forced = [levels[forced_setting(x)] for x in sorted(PLANS_FORCED)]
    assert len(levels) == len(PLANS_FORCED) + len(PLANS_INTENTION)
    assert all(0 < v < 0.5 for v in levels.values())
    assert forced == sorted(forced, reverse=True)  # a random walk finds a far goal less often
    assert plans.random_levels(episodes=300) == levels  # seeded: the same numbers again
