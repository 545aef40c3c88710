"""What ``reproduce`` trains by default at each budget, and what it says a sweep will cost
before any of its runs has finished (priced from the committed paper runs' measured cost)."""

import pytest

from plancomm.budgets import get_budget
from plancomm.experiments import EXPERIMENTS
from plancomm.reproduce import cost_per_step, default_experiments, estimate


def test_quick_trains_a_chosen_part_and_paper_everything():
    assert default_experiments(get_budget("paper")) == list(EXPERIMENTS)
    quick = default_experiments(get_budget("quick"))
    assert set(quick) < set(EXPERIMENTS) and "table5" in quick
    assert default_experiments(get_budget("quick"), ["table6"]) == ["table6"]


def test_cost_per_step_is_the_median_per_model_grid_and_scheme():
    def rec(model, seconds, steps, setting="6x6 FO"):
        spec = {
            "experiment": "x",
            "model": model,
            "setting": setting,
            "scheme": "rolling",
            "seed": 0,
            "env_steps": steps,
        }
        return {"spec": spec, "run_wall_s": seconds, "train_wall_s": seconds, "env_steps": steps}

    import dataclasses

    from plancomm.experiments import RunSpec

    fields = {f.name for f in dataclasses.fields(RunSpec)}
    records = [rec("ldc", s, 1000) for s in (1.0, 2.0, 9.0)] + [rec("ic", 4.0, 1000)]
    for r in records:  # every field a RunSpec needs, at its default where it has one
        r["spec"] = {k: v for k, v in r["spec"].items() if k in fields}
    from _helpers import record

    costs = cost_per_step([record(r) for r in records])
    assert costs[("ldc", 6, "rolling")] == pytest.approx(0.002)
    assert costs[("ldc",)] == pytest.approx(0.002) and costs[("ic",)] == pytest.approx(0.004)
    # a record that kept its CPU time is priced by it, not by a wall-clock a pause inflated
    paused = record(records[-1] | {"run_wall_s": 40.0, "run_cpu_s": 4.0})
    assert paused.wall_s == 40.0 and paused.cost_s == 4.0
    assert cost_per_step([paused])[("ic",)] == pytest.approx(0.004)
    assert record(records[-1]).run_cpu_s is None  # an older record: its wall-clock prices it


def test_a_fresh_folder_is_priced_from_the_committed_runs(tmp_path):
    e = estimate("quick", None, None, tmp_path / "fresh", jobs=2)
    t = e["total"]
    assert t["finished"] == 0 and t["unknown"] == 0
    assert t["priced_from_committed"] == t["runs"] > 0
    assert t["estimated_s"] > 60  # minutes of training, not the 0 h of an unpriced folder
    assert t["wall_s_at_jobs"] == pytest.approx(t["estimated_s"] / 2)


def test_a_sweep_starts_its_longest_runs_first():
    from plancomm.experiments import registry
    from plancomm.sweep import MODEL_STEP_COST_US, longest_first

    specs = registry(get_budget("quick"), ["plans", "table3"])
    ordered = longest_first(specs)
    costs = [s.env_steps * MODEL_STEP_COST_US[s.model] for s in ordered]
    assert sorted(ordered, key=lambda s: s.run_id) == sorted(specs, key=lambda s: s.run_id)
    assert costs == sorted(costs, reverse=True) and ordered[0].model == "ic"
