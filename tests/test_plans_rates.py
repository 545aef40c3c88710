"""The rate check read back: each talking arm at both rates, each cell at its better one, and
the answer read both ways (a cell whose verdict moves with the rate must say so)."""

import pandas as pd
import pytest
from _helpers import plans_record

from plancomm import plans, plans_rates, plans_text
from plancomm.experiments import forced_setting


def test_the_rate_check_compares_each_arm_at_its_two_rates():
    f4 = forced_setting(4)

    def at(arm, lr, greedy, experiment, seeds=5):
        return [
            plans_record(arm, f4, s, greedy + 0.01 * (s % 2), experiment=experiment, lr=lr)
            for s in range(seeds)
        ]

    records = at("ic", 3e-3, 0.15, "plans") + at("ic", 1e-3, 0.95, "plans_rates")
    records += at("ldc", 3e-3, 0.99, "plans") + at("ldc", 1e-3, 0.99, "plans_rates")
    records += at("ic-h1", 1e-3, 0.98, "plans") + at("ic-h1", 3e-3, 0.5, "plans_rates", seeds=2)
    runs = plans.runs_frame(records)
    check = plans_rates.rate_check(runs).set_index(["arm", "task", "grid"])
    assert len(check) == 9  # ldc and ic on forced 4-6 and intention 6, the one-step plan on 4
    assert check.loc[("ic", "forced", 4), "verdict"] == "the other rate ahead"
    assert check.loc[("ic", "forced", 4), "difference"] == pytest.approx(80.0)
    assert check.loc[("ldc", "forced", 4), "verdict"] == "no difference"
    assert check.loc[("ic-h1", "forced", 4), "verdict"] == "not measured"
    assert check.loc[("ic", "forced", 6), "verdict"] == "not measured"  # no runs there yet
    assert check.loc[("ldc", "intention", 6), "verdict"] == "not measured"
    rows = check.reset_index().set_index(["arm", "task", "grid"], drop=False)
    text = plans_rates.rate_sentence(rows.loc[("ldc", "forced", 4)])
    assert text.startswith("LDC: percepts, straight-through bits on forced 4 x 4: 99.4% at the ")
    assert "chosen rate 0.003, 99.4% at 0.001; no difference (+0.0 points" in text
    short = plans_rates.rate_sentence(rows.loc[("ic-h1", "forced", 4)])
    assert short.endswith("not measured (5 seeds at the chosen rate, 2 at the other, of 5).")
    # each arm at its better rate with every seed: IC's other rate, the one-step plan's own
    best = plans_rates.best_rate_runs(runs)
    lr = best.groupby("arm")["lr"].agg(set)
    assert lr["ic"] == {1e-3} and lr["ic-h1"] == {1e-3} and len(lr["ldc"]) == 1
    assert len(best) == 15


def test_a_cell_whose_verdict_moves_with_the_rate_says_so():
    f4, f5 = forced_setting(4), forced_setting(5)

    def cell(arm, setting, greedy, experiment="plans", lr=3e-3):
        return [
            plans_record(arm, setting, s, greedy + 0.01 * (s % 2), experiment=experiment, lr=lr)
            for s in range(5)
        ]

    # 4 x 4: IC behind at its chosen rate, level with LDC at its other; 5 x 5: LDC ahead both ways
    records = (
        cell("ldc", f4, 0.99) + cell("ic", f4, 0.2) + cell("ic", f4, 0.99, "plans_rates", 1e-3)
    )
    records += (
        cell("ldc", f5, 0.99) + cell("ic", f5, 0.1) + cell("ic", f5, 0.05, "plans_rates", 1e-3)
    )
    runs = plans.runs_frame(records)
    grids = {"forced": [4, 5, 6]}
    chosen = plans.answer(runs[runs["experiment"] == "plans"], grids)
    best = plans.answer(plans_rates.best_rate_runs(runs), grids)
    both = plans_rates.robust_answer(chosen, best).set_index("grid")
    assert both.loc[4, "verdict"] == plans.RATE_DEPENDENT
    assert (both.loc[4, "at_chosen"], both.loc[4, "at_best"]) == ("percepts ahead", "no difference")
    assert both.loc[5, "verdict"] == "percepts ahead" and both.loc[5, "measured"]
    assert both.loc[6, "verdict"] == plans.NOT_MEASURED and not both.loc[6, "measured"]
    tally = plans_text.tally_sentence(both.reset_index())
    assert "1 percepts ahead" in tally and "1 depends on the rate" in tally
    assert tally.endswith("; 1 cell still waits for its seeds.")
    assert plans_text.coverage_sentence(chosen) == (
        "2 of 3 (task, grid) cells have every seed of both arms; still waiting for seeds: "
        "forced 6 x 6 (IC 0, LDC 0 of 5)."
    )
    done = both.reset_index().iloc[:2]
    assert plans_text.tally_sentence(done).endswith("1 depends on the rate.")
    assert plans_text.coverage_sentence(chosen.iloc[:2]) == (
        "All 2 (task, grid) cells have every seed of both arms."
    )


def test_the_rate_check_judges_the_intention_task_at_its_deadline():
    from plancomm.experiments import intention_setting

    i6 = intention_setting(6)
    records = [
        plans_record("ldc", i6, s, 1.0, deadline=0.3 + 0.01 * (s % 2), lr=3e-3) for s in range(5)
    ]
    records += [
        plans_record("ldc", i6, s, 1.0, deadline=0.5, experiment="plans_rates", lr=1e-3)
        for s in range(5)
    ]
    check = plans_rates.rate_check(plans.runs_frame(records)).set_index(["arm", "task", "grid"])
    row = check.loc[("ldc", "intention", 6)]
    assert row["verdict"] == "the other rate ahead"  # by the deadline: both 100% at the limit
    assert row["chosen"] == pytest.approx(30.4) and row["other"] == pytest.approx(50.0)
    text = plans_rates.rate_sentence(check.reset_index().iloc[list(check.index).index(row.name)])
    assert text.startswith("LDC: percepts, straight-through bits on intention 6 x 6: 30.4% at")


def test_the_readme_line_names_each_cells_verdict_and_joins_neighbours_that_share_one():
    robust = pd.DataFrame(
        {
            "task": ["forced"] * 4 + ["intention"] * 2,
            "grid": [3, 4, 5, 6, 4, 6],
            "verdict": ["percepts ahead", "undecided", "undecided", "percepts ahead"]
            + ["not measured"] * 2,
        }
    )
    assert plans_rates.verdicts_line(robust.iloc[::-1]) == (
        "IC ahead in 0 of 4 measured cells, LDC in 2: "
        "forced 3x3 percepts ahead, 4x4/5x5 undecided, 6x6 percepts ahead; "
        "intention 4x4/6x6 not measured"
    )
    with pytest.raises(ValueError, match="no plans run"):
        plans_rates.answer_from_records([])
