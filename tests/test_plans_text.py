"""The plans sweep in words: each sentence names what its table shows, and says so when a cell
has nothing to show yet."""

import dataclasses

import pytest
from _helpers import plans_record as _record

from plancomm import judgement, plans, plans_text
from plancomm.experiments import forced_setting, intention_setting


def test_the_trend_sentence_reads_one_arm_across_grids_and_names_missing_seeds():
    records = [_record("ic", forced_setting(3), s, 0.8, solve=5_000) for s in range(5)]
    records += [_record("ic", forced_setting(5), s, 0.02 * s) for s in range(3)]
    records += [_record("ldc", forced_setting(5), s, 0.99, solve=1) for s in range(5)]
    records += [_record("ldc", intention_setting(4), s, 1.0, deadline=0.4) for s in range(5)]
    cells = plans.cells_frame(plans.runs_frame(records))
    text = plans_text.trend_sentence(cells, "forced", "ic")
    assert text == (
        "IC: plans, straight-through bits, forced task, greedy success: 80.0% on 3 x 3 "
        "(5 of 5 seeds solved), 2.0% on 5 x 5 (0 of 3 seeds solved; 3 of 5 seeds so far)."
    )
    assert "no finished intention run" in plans_text.trend_sentence(cells, "intention", "ic")
    forced = plans_text.trend_paragraph(cells, "forced")
    assert forced.startswith("No communication has no finished forced run yet. LDC: percepts")
    assert plans_text.trend_paragraph(cells, "intention", ["ic"]) == (
        "No intention-task run of ic has finished yet."
    )
    assert plans_text.trend_sentence(cells, "intention", "ldc").endswith(
        "at the deadline: 40.0% on 4 x 4 (5 seeds)."
    )
    with pytest.raises(ValueError, match="arm must be one of"):
        plans_text.trend_sentence(cells, "forced", "LDC")


def test_the_information_sentence_names_the_mute_cells_beside_its_positive_control():
    f3, f5 = forced_setting(3), forced_setting(5)
    records = [_record("ldc", f3, s, 0.99) for s in range(5)]  # 1.5 bits (the helper's)
    quiet = {"speaker_bits": [0.01, 0.02], "saturation": 1.0, "listening": 0.0}
    mute = [dataclasses.replace(_record("ic", f5, s, 0.01), channel=quiet) for s in range(5)]
    silent = [dataclasses.replace(_record("nocomm", f3, s, 0.3), channel=None) for s in range(5)]
    cells = plans.cells_frame(plans.runs_frame(records + mute + silent))
    assert plans_text.information_sentence(cells, 5.16) == (
        "The measure that finds 5.16 bits in a scripted announcer's messages finds under 0.05 "
        "bits in 1 of the 2 talking cells: IC: plans, straight-through bits on forced 5 x 5 "
        "(0.015)."
    )
    talking = plans.cells_frame(plans.runs_frame(records))
    assert "at least 0.05 bits in every one of the 1 talking cells" in (
        plans_text.information_sentence(talking, 5.16)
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
    assert plans_text.decoding_sentence(cells, (1.0, 0.125)) == (
        "From a scripted announcer's message alone, a decoder fitted on other episodes names "
        "what the listener needs at 100.0% of steps (guessing the commonest answer: 12.5%). From "
        "the trained messages it gains +1.0 to +60.0 points over guessing across the 2 talking "
        "cells, most for LDC: percepts, straight-through bits on forced 3 x 3 (70.0% against "
        "10.0%); at most 2 points in 1: IC: plans, straight-through bits on forced 5 x 5."
    )
    assert plans_text.decoding_sentence(cells, (1.0, 0.125), floor=0.5).endswith(
        "(70.0% against 10.0%)."
    )
    assert plans_text.decoding_sentence(
        plans.cells_frame(plans.runs_frame(silent)), (1.0, 0.1)
    ).endswith("no finished talking run has been decoded yet.")


def test_a_learned_team_is_placed_between_its_scripted_teams_by_its_interval():
    band = judgement.reference_band
    assert band(0.30, 0.40, 0.5, 0.7) == "below the silent team"
    assert band(0.45, 0.55, 0.5, 0.7) == "level with the silent team"
    assert band(0.55, 0.65, 0.5, 0.7) == "between the two"
    assert band(0.65, 0.75, 0.5, 0.7) == "level with the talking team"
    assert band(0.75, 0.80, 0.5, 0.7) == "above the talking team"
    assert band(0.40, 0.80, 0.5, 0.7) == "undecided"
    with pytest.raises(ValueError, match="above the silent one"):
        band(0.4, 0.5, 0.7, 0.5)


def test_the_reference_sentence_reads_each_arm_at_the_deadline():
    i6 = intention_setting(6)
    records = [_record("ic", i6, s, 1.0, deadline=0.60 + 0.01 * (s % 2)) for s in range(5)]
    records += [_record("ldc", i6, s, 1.0, deadline=0.30 + 0.01 * (s % 2)) for s in range(5)]
    cells = plans.cells_frame(plans.runs_frame(records))
    text = plans_text.reference_sentence(cells, 6, 0.598, 0.716)
    assert text.startswith(
        "On intention 6 x 6 at the deadline the silent convention scores 59.8% and the "
        "announcer 71.6%: LDC: percepts, straight-through bits 30.4% ["
    )
    assert "(5 seeds), below the convention; IC: plans" in text
    assert text.endswith("(5 seeds), level with the convention.")
    assert "no learned team has finished" in plans_text.reference_sentence(cells, 4, 0.5, 0.6)
