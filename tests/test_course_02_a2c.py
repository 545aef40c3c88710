"""Chapter 2's plumbing (``plancomm.course_a2c``): where settings come from, the summaries over
seeds, the scheme gaps in points, the gains of the time-limit corrections, and its figure marks."""

import math

import pandas as pd
import pytest

from plancomm import course_a2c as course
from plancomm.config import Config


def _evals(rates):
    """An evaluations frame: ``rates[(setting, scheme, mode)]`` lists one success per seed."""
    rows = []
    for (setting, scheme, mode), seeds in rates.items():
        for seed, rate in enumerate(seeds):
            rows.append(
                {
                    "setting": setting,
                    "scheme": scheme,
                    "mode": mode,
                    "seed": seed,
                    "ablate": "none",
                    "success_rate": rate,
                    "avg_steps": 10.0 + seed if rate > 0 else None,
                    "run_id": f"{setting}/{scheme}/seed{seed}",
                }
            )
    return pd.DataFrame(rows)


def test_settings_say_where_each_value_comes_from():
    assert course.setting_source("gamma") == "Table 7"
    assert course.setting_source("lr_final").startswith("text")
    assert course.setting_source("scheme").startswith("text")
    assert course.setting_source("entropy_coef") == course.OURS
    assert course.setting_source("new_field", "the value of Table 7") == "Table 7"
    cfgs = {"a": Config(scheme="episode"), "b": Config(scheme="rolling")}
    table = course.settings_table(cfgs)
    assert {"default", "a", "b", "source", "Table 7", "description"} <= set(table.columns)
    assert table.loc["scheme", "a"] == "'episode'" and table.loc["scheme", "b"] == "'rolling'"
    assert table.loc["entropy_coef", "source"] == course.OURS
    lines = course.table7_departures(cfgs)
    assert any(line.startswith("lr_final: Table 7 says") for line in lines)
    as_table7 = course.table7_departures({"t7": Config(lr=1e-3, lr_final=1e-4)})
    assert not [line for line in as_table7 if line.startswith(("lr:", "lr_final:"))]


def test_absent_committed_runs_are_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match=r"0 of the 4 runs of 'baseline'.*reproduce"):
        course.committed_runs(tmp_path, "baseline", 4)
    assert course.committed_runs(tmp_path, "baseline", 0) == []


def test_timelimit_cells_are_named_from_the_spec():
    from _helpers import record

    def run(settings):
        spec = {"experiment": "timelimits", "model": "nocomm", "setting": "6x6 FO"}
        spec |= {"scheme": "rolling", "seed": 0, "env_steps": 1000, "settings": settings}
        return record({"spec": spec})

    result = run([["bootstrap_truncation", True], ["lr_schedule", "linear"]])
    assert course.timelimit_cell(result) == "bootstrap only"
    result = run([["lr_schedule", "constant"], ["bootstrap_truncation", True]])
    assert course.timelimit_cell(result) == course.TIMELIMIT_NAMES[(True, "constant")]


def test_seed_summary_gives_the_mean_and_the_range_of_the_seeds():
    evals = _evals({("6x6 FO", "rolling", "sampled"): [0.2, 0.6, 1.0]})
    evals = pd.concat([evals, evals.assign(ablate="zero", success_rate=0.0)])  # ignored
    row = course.seed_summary(evals, ["setting", "scheme", "mode"]).iloc[0]
    assert row["seeds"] == 3
    assert row["success rate"] == pytest.approx(0.6)
    assert (row["lowest seed"], row["highest seed"]) == (0.2, 1.0)
    assert row["avg steps to success"] == pytest.approx(11.0)
    assert course.seed_range_text(row) == "60.0% (seeds 20.0% to 100.0%)"
    assert course.seed_range_text({**row, "seeds": 1}) == "60.0%"


def test_per_seed_table_puts_the_modes_side_by_side():
    evals = _evals(
        {("6x6 FO", "episode", "sampled"): [0.5, 0.7], ("6x6 FO", "episode", "greedy"): [0.0, 0.9]}
    )
    table = course.per_seed_table(evals)
    assert list(table.columns[:2]) == ["sampled success rate", "greedy success rate"]
    assert table.loc[("6x6 FO", "episode", 1), "greedy success rate"] == 0.9
    assert math.isnan(table.loc[("6x6 FO", "episode", 0), "greedy avg steps"])


def test_ranges_separate_only_when_every_seed_of_one_is_above_the_other():
    assert course.ranges_separate(0.8, 0.9, 0.1, 0.7)
    assert course.ranges_separate(0.1, 0.7, 0.8, 0.9)
    assert not course.ranges_separate(0.5, 0.9, 0.1, 0.6)


def test_scheme_gaps_are_in_points_and_judge_ranges_only_with_two_seeds():
    rates = {
        ("6x6 FO", "episode", "sampled"): [0.2, 0.3],
        ("6x6 FO", "rolling", "sampled"): [0.9, 1.0],
        ("6x6 PO", "episode", "sampled"): [0.4, 0.8],
        ("6x6 PO", "rolling", "sampled"): [0.5, 0.9],
    }
    summary = course.seed_summary(_evals(rates), ["setting", "scheme", "mode"])
    gaps = course.scheme_gaps(summary)
    assert gaps.loc[("6x6 FO", "sampled"), "rolling - episode (points)"] == pytest.approx(70.0)
    assert gaps.loc[("6x6 FO", "sampled"), "seed ranges separate"] == True  # noqa: E712
    assert gaps.loc[("6x6 PO", "sampled"), "seed ranges separate"] == False  # noqa: E712
    one_seed = {k: v[:1] for k, v in rates.items()}
    single = course.scheme_gaps(
        course.seed_summary(_evals(one_seed), ["setting", "scheme", "mode"])
    )
    assert single["seed ranges separate"].isna().all()


def test_correction_gains_split_the_gain_of_both_and_their_interaction():
    names = course.TIMELIMIT_NAMES
    success = pd.DataFrame(
        {"sampled": [0.0, 0.2, 0.1, 0.9]}, index=[names[k] for k in names]
    )  # paper, bootstrap only, constant only, both
    gains = course.correction_gains(success)
    points, share = gains["gain (points)"]["sampled"], gains["share of both"]["sampled"]
    assert points["both"] == pytest.approx(90.0)
    assert points["bootstrap alone"] == pytest.approx(20.0)
    assert points["constant lr, added to bootstrap"] == pytest.approx(70.0)
    assert points["interaction"] == pytest.approx(60.0)
    assert share["both"] == pytest.approx(1.0) and share["constant lr alone"] == pytest.approx(
        1 / 9
    )


def test_greedy_against_sampled_counts_runs():
    evals = _evals(
        {
            ("6x6 FO", "episode", "sampled"): [0.5, 0.7, 0.4],
            ("6x6 FO", "episode", "greedy"): [0.1, 0.7, 0.9],
        }
    )
    assert course.greedy_vs_sampled(evals) == {"runs": 3, "below": 1, "equal": 1, "above": 1}


def test_window_success_and_first_crossing_read_the_curves():
    curves = pd.DataFrame(
        {
            "setting": "s",
            "scheme": "rolling",
            "run_id": ["a"] * 4 + ["b"] * 4,
            "env_steps": [10, 20, 30, 40] * 2,
            "success_rate": [0.1, 0.2, 0.6, 0.8, 0.0, 0.1, 0.2, 0.4],
        }
    )
    window = course.window_success(curves, 20, 40)  # steps 30 and 40
    assert window.loc[("s", "rolling")] == pytest.approx((0.7 + 0.3) / 2)
    crossed = course.first_crossing(curves, 0.5)
    assert crossed.to_dict() == {"a": 30}


def test_numbers_are_written_for_reading():
    assert course.pct(0.8525866270065308) == "85.3%"
    assert course.pct(0.6000000238418579, 0) == "60%"
    assert course.lr_text(0.00066666) == "0.00067"
    assert "e" not in course.lr_text(1e-5)


def test_paper_ldc_success_reads_tables_3_and_4():
    ldc = course.paper_ldc_success(("6x6 FO", "6x6 PO vision 3"))
    assert set(ldc) == {"6x6 FO", "6x6 PO vision 3"} and all(0 < v < 1 for v in ldc.values())
    with pytest.raises(ValueError, match="no LDC success"):
        course.paper_ldc_success(("3x3 nowhere",))


def test_spec_columns_tie_a_live_run_to_its_spec():
    from plancomm.experiments import RunSpec

    spec = RunSpec("baseline", "nocomm", "6x6 FO", "rolling", 1, 1000)
    cols = course.spec_columns(spec)
    assert cols == {"run_id": spec.run_id, "setting": "6x6 FO", "scheme": "rolling", "seed": 1}


def test_mark_levels_names_every_reference_once_in_the_last_legend():
    import matplotlib

    matplotlib.use("Agg")
    from plancomm import plots

    evals = _evals(
        {
            ("6x6 FO", "episode", "sampled"): [0.5, 0.7],
            ("6x6 FO", "rolling", "sampled"): [0.9, 1.0],
            ("6x6 FO", "episode", "greedy"): [0.1, 0.2],
            ("6x6 FO", "rolling", "greedy"): [0.8, 0.9],
        }
    )
    fig = plots.plot_seed_results(evals, col="mode")
    course.mark_levels(fig, {"random policy": 0.2, "oracle": 1.0}, {"6x6 FO": 0.894})
    labels = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
    for name in ("random policy", "oracle", "the paper's LDC, with messages"):
        assert labels.count(name) == 1
    assert fig.axes[0].get_legend() is None or "oracle" not in [
        t.get_text() for t in fig.axes[0].get_legend().get_texts()
    ]
    assert any(abs(y - 0.894) < 1e-9 for c in fig.axes[0].collections for y in _ys(c))


def _ys(collection):
    try:
        return [seg[0][1] for seg in collection.get_segments()]
    except AttributeError:
        return []


def test_the_update_schemes_keep_their_colours():
    from plancomm.plots import SCHEME_COLORS, hue_colours

    order, palette = hue_colours(["rolling", "episode", "rolling"])
    assert order == ["rolling", "episode"]
    assert palette == {"rolling": SCHEME_COLORS["rolling"], "episode": SCHEME_COLORS["episode"]}
    _, one = hue_colours(["episode"])
    assert one == {"episode": SCHEME_COLORS["episode"]}


def test_points_never_read_minus_zero():
    assert course.points(7.64) == "+7.6"
    assert course.points(-3.0) == "-3.0"
    assert course.points(-0.01) == "0.0" and course.points(0.04) == "0.0"
