"""The judgements of the reproduction report: a claim's parts, their statuses, the claim's
verdict, and how intervals over a few seeds and differences of rates are written."""

import math

import pytest

from plancomm import claims
from plancomm.claims import Claim, Part


def test_a_part_holds_only_where_every_measured_scheme_holds():
    assert claims.part_outcome({"episode": True, "rolling": True}) == claims.HOLDS
    assert claims.part_outcome({"episode": False, "rolling": True}) == claims.HOLDS_ONLY
    assert claims.part_outcome({"episode": False, "rolling": False}) == claims.DOES_NOT_HOLD
    assert claims.part_outcome({"episode": None}) == claims.NOT_MEASURED
    assert claims.part_outcome({"episode": None, "rolling": True}) == claims.HOLDS


def test_a_status_names_the_schemes_it_holds_under_and_those_not_measured():
    assert claims.part_status({"episode": True, "rolling": True}) == "holds"
    assert (
        claims.part_status({"episode": False, "rolling": True})
        == "holds only under the rolling scheme"
    )
    status = claims.part_status({"episode": None, "rolling": False})
    assert status == (
        "does not hold under the rolling scheme (the episode scheme not yet measured)"
    )


@pytest.mark.parametrize(
    ("parts", "expected"),
    [
        ([{"rolling": True}, {"rolling": True}], "reproduced"),
        ([{"rolling": False}, {"rolling": False}], "not reproduced"),
        ([{"rolling": True}, {"rolling": False}], "partly reproduced"),
        ([{"rolling": True, "episode": False}], "partly reproduced"),
        ([{"rolling": None}], "not yet measured"),
        ([{"rolling": True}, {"rolling": None}], "reproduced so far"),
    ],
)
def test_a_claim_is_concluded_from_its_parts(parts, expected):
    assert claims.conclude(parts) == expected


def test_a_claim_prints_its_verdict_then_each_part_with_status_and_evidence():
    claim = Claim(
        "C9",
        "messages help",
        (
            Part("the ablation costs success", {"rolling": True}, "7 points."),
            Part("silence fails", {"rolling": False}, "3%.", note="see the control"),
        ),
        after="Trained with the corrected learner.",
    )
    assert claim.verdict == "partly reproduced"
    text = claim.markdown()
    assert text.startswith("**C9, messages help: partly reproduced.**")
    assert "- *the ablation costs success*: holds. 7 points." in text
    assert "- *silence fails*: does not hold (see the control). 3%." in text
    assert text.endswith("Trained with the corrected learner.")


def test_an_interval_over_few_seeds_is_a_range_not_a_ci():
    assert claims.interval_text([0.5]) == "50.0% (1 seed)"
    two = claims.interval_text([0.2, 0.4])
    assert two == "30.0% (range of 2 seeds: 20.0% to 40.0%)" and "[" not in two
    five = claims.interval_text([0.1, 0.2, 0.3, 0.4, 0.5])
    assert five.startswith("30.0% [") and "range" not in five
    with pytest.raises(ValueError, match="no seed"):
        claims.interval_text([None, float("nan")])


def test_a_rate_interval_is_clipped_to_the_rates_range():
    text = claims.rate_text([0.0, 1.0, 1.0, 1.0, 0.99])
    low, high = (float(x.strip(" %")) for x in text.split("[")[1].rstrip("]").split(","))
    assert 0.0 <= low and high == pytest.approx(100.0)
    unclipped = claims.interval_text([0.0, 1.0, 1.0, 1.0, 0.99])
    assert "100.0%]" not in unclipped  # the t-interval itself reaches past 100%


def test_differences_of_rates_are_written_in_signed_points():
    assert claims.points_text([0.076]) == "+7.6 points"
    assert claims.points_text([-0.05, -0.03]).startswith("-4.0 (range of 2 seeds")
    assert "%" not in claims.points_text([0.01, 0.02, 0.03])


def test_a_seed_formed_a_protocol_when_the_shuffle_costs_it_the_drop():
    gaps = claims.paired_gaps([0.5, 0.89, 0.2], [0.9, 0.9, 0.2])
    assert gaps == pytest.approx([-0.4, -0.01, 0.0])
    assert claims.formed(gaps, drop=0.02) == [True, False, False]
    assert claims.most_formed(gaps, drop=0.02) is False
    assert claims.most_formed([-0.3, -0.3, 0.0], drop=0.02) is True
    assert claims.most_formed([]) is None


def test_the_control_note_is_empty_only_where_the_control_found_a_protocol():
    assert claims.control_note([-0.5, -0.4, -0.6]) == ""
    assert claims.control_note([0.0, 0.0, -0.5]) == claims.NO_CONTROL
    with pytest.raises(ValueError, match="positive control"):
        claims.control_note([])


def test_the_learner_is_read_from_the_run_config():
    assert (
        claims.learner_of({"bootstrap_truncation": True, "lr_schedule": "constant"})
        == "the corrected learner"
    )
    assert claims.learner_of({"bootstrap_truncation": False, "lr_schedule": "linear"}) == (
        "the paper's reading of the learner"
    )
    other = claims.learner_of({"bootstrap_truncation": True, "lr_schedule": "linear"})
    assert "True" in other and "linear" in other


def test_a_message_space_smaller_than_the_grid_is_capacity_limited():
    assert claims.channel_bits(6, 2) == pytest.approx(2 * math.log2(6))
    assert not claims.capacity_limited(6, 2, 6)  # 36 values, 36 cells
    assert claims.capacity_limited(6, 2, 10)  # 36 values, 100 cells
    assert claims.capacity_limited(2, 1, 10)  # Table 5's one bit
    assert not claims.capacity_limited(2, 8, 10)  # 256 values
    with pytest.raises(ValueError):
        claims.channel_bits(1, 3)


def test_a_channel_is_described_beside_the_grid_it_must_name():
    assert claims.capacity_text(None, None, 10) == "silent"
    assert claims.capacity_text(6, 2, 10) == "36 values: capacity-limited by construction"
    assert claims.capacity_text(2, 8, 10) == "256 values: enough"


def test_every_verdict_needs_matching_rows_and_all_of_them_reproduced():
    import pandas as pd

    rows = pd.DataFrame(
        {
            "model": ["nocomm", "nocomm", "ldc"],
            "scheme": ["rolling", "rolling", "rolling"],
            "verdict": ["reproduced", "reproduced", "not reproduced"],
        }
    )
    assert claims.every_verdict(rows, model="nocomm", scheme="rolling") is True
    assert claims.every_verdict(rows, scheme="rolling") is False
    assert claims.every_verdict(rows, "not reproduced", model="ldc") is True
    # no cell measured: not measured, never vacuously true
    assert claims.every_verdict(rows, model="ic") is None


def test_a_fall_counts_only_when_the_intervals_do_not_overlap():
    small = {"ci_low": 0.80, "ci_high": 0.90}
    assert claims.ci_below({"ci_low": 0.60, "ci_high": 0.79}, small)
    assert not claims.ci_below({"ci_low": 0.60, "ci_high": 0.85}, small)  # overlapping
    assert not claims.ci_below(small, {"ci_low": 0.60, "ci_high": 0.79})


def test_most_needs_more_than_half_and_some_seeds():
    assert claims.most_of([True, True, False]) is True
    assert claims.most_of([True, False]) is False  # a tie is not most
    assert claims.most_of([]) is None
