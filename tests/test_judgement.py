"""The plateau label: a curve flat at the random level has not taken off, a rising one has not
converged; on synthetic curves and on committed learning curves cut short."""

import numpy as np
import pandas as pd
import pytest

from plancomm.env.core import GridConfig
from plancomm.judgement import (
    CONVERGED,
    NOT_CONVERGED,
    NOT_TAKEN_OFF,
    curve_label,
    plateau_label,
    takeoff_level,
    took_off,
)
from plancomm.results import paper_results_dir
from plancomm.scripted import random_reference

PAPER = paper_results_dir()


def curve(success, steps=1_000_000, episodes_per_update=50):
    """A learning curve with the given training success per update (equal episodes each)."""
    n = len(success)
    return pd.DataFrame(
        {
            "env_steps": np.linspace(steps / n, steps, n).astype(int),
            "episodes": episodes_per_update * np.arange(1, n + 1),
            "success_rate": success,
        }
    )


def test_takeoff_level_is_a_share_of_the_way_to_the_ceiling():
    assert takeoff_level(0.0, 1.0) == pytest.approx(0.1)
    assert takeoff_level(0.2, 0.8) == pytest.approx(0.26)
    assert took_off(0.27, 0.2, 0.8) and not took_off(0.25, 0.2, 0.8)
    assert not took_off(float("nan"), 0.0, 1.0)


@pytest.mark.parametrize("bad", [{"random_level": 1.2}, {"ceiling": 0.1}, {"share": 0.0}])
def test_takeoff_level_rejects_bad_values_by_name(bad):
    args = {"random_level": 0.2, "ceiling": 0.9, "share": 0.1} | bad
    name = next(iter(bad))
    with pytest.raises(ValueError, match=name if name != "ceiling" else "above the random"):
        takeoff_level(**args)


def test_synthetic_curves_get_each_label():
    flat_low = np.full(100, 0.03)
    rising = np.linspace(0.03, 0.9, 100)
    saturated = np.concatenate((np.linspace(0.03, 0.95, 40), np.full(60, 0.95)))
    assert curve_label(curve(flat_low), 0.03, 1.0) == NOT_TAKEN_OFF
    assert curve_label(curve(rising), 0.03, 1.0) == NOT_CONVERGED
    assert curve_label(curve(saturated), 0.03, 1.0) == CONVERGED
    # under 2 points over the last fifth, but 4.4 points since 60% of the run: still climbing
    assert plateau_label(0.50, 0.525, 0.544, 0.03, 1.0) == NOT_CONVERGED
    assert plateau_label(0.52, 0.525, 0.544, 0.03, 1.0) == CONVERGED
    # the same flat curve is "converged" on a task whose random level is far below it
    assert curve_label(curve(np.full(100, 0.5)), 0.03, 1.0) == CONVERGED
    # a run stopped soon after it solved: still rising, but at the ceiling (the committed
    # forced 3 x 3 LDC seed 0's windows), so it has no room left to rise
    assert plateau_label(0.661, 0.959, 0.996, 0.14, 1.0) == CONVERGED
    assert plateau_label(0.661, 0.959, 0.979, 0.14, 1.0) == NOT_CONVERGED  # 2.1 points short
    assert plateau_label(0.661, 0.959, 0.979, 0.14, 0.99) == CONVERGED  # a lower ceiling


def test_label_from_windows_without_episodes_is_not_converged():
    assert plateau_label(float("nan"), 0.9, 0.9, 0.0, 1.0) == NOT_CONVERGED
    assert plateau_label(0.9, 0.9, float("nan"), 0.0, 1.0) == NOT_TAKEN_OFF


def _committed(run: str, cut: float | None = None) -> list[pd.DataFrame]:
    paths = sorted((PAPER / run).glob("seed*/metrics.csv"))
    assert len(paths) == 5, f"expected 5 committed seeds of {run}, found {len(paths)}"
    frames = [pd.read_csv(p) for p in paths]
    return [f[f["env_steps"] <= cut] if cut else f for f in frames]


def test_15x15_curves_cut_at_4M_have_not_taken_off_though_they_later_rise():
    # Table 5's 15 x 15 runs from scratch: flat near the random level (0.6%) at 4M steps...
    for run in (
        "table5/nocomm_15x15-PO-vision-2_rolling",
        "table5/ldc_15x15-PO-vision-2_rolling_K2M1",
    ):
        assert [curve_label(c, 0.00625, 1.0) for c in _committed(run, 4e6)] == [NOT_TAKEN_OFF] * 5
    # ... and at their full 12M steps they climb (63-89% training success), not yet flat
    full = _committed("table5/nocomm_15x15-PO-vision-2_rolling")
    assert [curve_label(c, 0.00625, 1.0) for c in full] == [NOT_CONVERGED] * 5


def test_forced_6x6_dial_cut_at_3M_has_not_taken_off():
    run = "control_long/ldc_6x6-FO-forced_rolling_K2M8_channel=dial"
    config = GridConfig(grid_size=6, vision_range=None, forced_communication=True)
    level = random_reference(config, 4096)["success_rate"]  # about 11% within 200 steps
    assert 0.05 < level < 0.2
    cut = [curve_label(c, level, 1.0) for c in _committed(run, 3e6)]
    assert cut == [NOT_TAKEN_OFF] * 5
    assert NOT_TAKEN_OFF not in [curve_label(c, level, 1.0) for c in _committed(run)]


def test_the_papers_learner_on_10x10_is_not_converged_at_12M():
    # its curves rise a little every decile near the random level (3.1%): never "converged"
    labels = [
        curve_label(c, 0.0311, 1.0) for c in _committed("table5/nocomm_10x10-PO-vision-2_episode")
    ]
    assert CONVERGED not in labels
    rolling = _committed("table5/nocomm_10x10-PO-vision-2_rolling")
    assert [curve_label(c, 0.0311, 1.0) for c in rolling] == [CONVERGED] * 5


def test_pick_learning_rate_takes_the_best_success_then_the_fastest():
    from plancomm.judgement import pick_learning_rate

    # 3e-3 clearly better
    assert (
        pick_learning_rate(
            [(1e-3, 0.5, 2e6), (1e-3, 0.6, 2e6), (3e-3, 0.9, 1e6), (3e-3, 0.95, 1e6)]
        )
        == 3e-3
    )
    # within 2 points: the one that solved sooner
    assert pick_learning_rate([(1e-3, 0.95, 5e5), (3e-3, 0.96, 9e5)]) == 1e-3
    # a full tie: the smaller rate
    assert pick_learning_rate([(3e-3, 0.5, 1e6), (1e-3, 0.5, 1e6)]) == 1e-3
    with pytest.raises(ValueError, match="at least one"):
        pick_learning_rate([])
    with pytest.raises(ValueError, match="success"):
        pick_learning_rate([(1e-3, 1.5, 1e6)])


def test_success_rates_near_one_are_judged_by_their_failure_rate():
    from plancomm.judgement import verdict

    # Intention Communication on 10 x 10: 95.4% [94.1, 96.5] against the paper's 99.9%, a
    # failure rate 46 times smaller; +-5 points would have called it reproduced
    assert verdict("success_rate", 0.999, 0.941, 0.965) == "not reproduced"
    assert verdict("success_rate", 0.97, 0.941, 0.965) == "reproduced"
    # at 50% the tolerance is the old 5 points
    assert verdict("success_rate", 0.50, 0.53, 0.56) == "reproduced"
    assert verdict("success_rate", 0.50, 0.57, 0.60) == "partly"
    assert verdict("success_rate", 0.50, 0.62, 0.66) == "not reproduced"
    # a measured 0.0-0.2% reproduces a reported 0.0%; 1.6-3.4% does not
    assert verdict("success_rate", 0.0, 0.0, 0.002) == "reproduced"
    assert verdict("success_rate", 0.0, 0.016, 0.034) == "not reproduced"
    # other metrics keep their absolute and relative tolerances
    assert verdict("avg_steps", 4.39, 4.6, 4.8) == "reproduced"
    assert verdict("success_rate", 0.5, float("nan"), float("nan")) == "not reproduced"


def test_a_cell_a_few_points_above_random_has_not_taken_off():
    from plancomm.judgement import NO_TAKEOFF, success_verdict

    # the paper's learner without communication on 10 x 10: 5.51% sampled against the random
    # policy's 3.11%, 2.40 points; a 2-point margin let it through to "reproduce" the paper's 0%
    assert not took_off(0.0551, 0.0311)
    assert success_verdict(0.0, 0.016, 0.034, 0.0551, 0.0311) == NO_TAKEOFF
    # a cell that covered a tenth of the way to the oracle's 100% is judged
    assert took_off(0.14, 0.0311)
    assert success_verdict(0.308, 0.95, 0.97, 0.99, 0.0311) == "not reproduced"


def test_row_verdict_reads_a_report_row_and_its_sampled_twin():
    from plancomm.judgement import NO_TAKEOFF, row_verdict

    row = {"mean": 0.953, "ci_low": 0.941, "ci_high": 0.965}
    assert row_verdict(row, None) == "-"
    assert row_verdict(row, 0.999) == "not reproduced"
    assert row_verdict(row, 0.96, {"mean": 0.97}, 0.0311) == "reproduced"
    # a low sampled mean means no verdict, whatever the greedy interval says
    assert row_verdict(row, 0.96, {"mean": 0.0551}, 0.0311) == NO_TAKEOFF


def test_with_convergence_marks_only_cells_still_moving():
    from plancomm.judgement import with_convergence

    assert with_convergence("reproduced", NOT_CONVERGED) == "reproduced, not converged"
    assert with_convergence("reproduced", CONVERGED) == "reproduced"
    assert with_convergence("partly", NOT_TAKEN_OFF) == "partly"
    with pytest.raises(ValueError, match="flattened"):
        with_convergence("reproduced", "flattened")


def test_cell_verdict_joins_the_row_verdict_and_the_cells_plateau_label():
    from plancomm.judgement import NO_TAKEOFF, cell_verdict

    row, sampled = {"mean": 0.953, "ci_low": 0.941, "ci_high": 0.965}, {"mean": 0.97}
    assert cell_verdict(row, 0.96, sampled, 0.0311, CONVERGED) == "reproduced"
    assert cell_verdict(row, 0.96, sampled, 0.0311, NOT_CONVERGED) == "reproduced, not converged"
    assert cell_verdict(row, 0.999, sampled, 0.0311, CONVERGED) == "not reproduced"
    assert cell_verdict(row, 0.96, {"mean": 0.0551}, 0.0311, NOT_TAKEN_OFF) == NO_TAKEOFF
    # no paper number: nothing to judge, whatever the label
    assert cell_verdict(row, None, sampled, 0.0311, NOT_CONVERGED) == "-"
    with pytest.raises(ValueError, match="plateaued"):
        cell_verdict(row, 0.96, sampled, 0.0311, "plateaued")
