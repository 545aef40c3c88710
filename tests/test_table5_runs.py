"""Table 5's run machinery: the curriculum's warm start, the plateau check recorded with each
run, and the report's reading of both."""

from __future__ import annotations

import dataclasses
import json

import pytest
import torch
from _helpers import record

from plancomm.budgets import get_budget
from plancomm.experiments import RunSpec, registry, spec
from plancomm.report import summary
from plancomm.results import load_results
from plancomm.runio import RunFileError
from plancomm.sweep import run_all, run_one, run_plateau, warm_start_agent

pytestmark = pytest.mark.slow  # smoke sweeps with warm starts

SMOKE = get_budget("smoke")


def _curve(before: float, last: float, n: int = 100) -> list[dict]:
    """A learning curve of ``n`` updates, success ``before`` up to 80% of it, then ``last``."""
    return [
        {
            "env_steps": 1000 * (i + 1),
            "episodes": 10 * (i + 1),
            "success_rate": before if i < 0.8 * n else last,
        }
        for i in range(n)
    ]


def test_run_plateau_tells_a_flat_curve_from_a_climbing_one():
    flat = run_plateau(_curve(0.90, 0.91))
    assert flat["flattened"] and flat["change"] == pytest.approx(0.01, abs=1e-6)
    climbing = run_plateau(_curve(0.50, 0.80))
    assert not climbing["flattened"] and climbing["change"] == pytest.approx(0.30, abs=1e-6)
    # no finished episode in the windows: not flattened, and no number invented
    empty = run_plateau([{**r, "episodes": 0, "success_rate": float("nan")} for r in _curve(0, 0)])
    assert not empty["flattened"] and empty["change"] is None


@pytest.fixture(scope="module")
def curriculum(tmp_path_factory):
    """A smoke-budget source run on 10 x 10 and the 15 x 15 run that warm-starts from it."""
    root = tmp_path_factory.mktemp("t5")
    specs = [
        s
        for s in registry(SMOKE, ["table5"])
        if s.model == "ldc"
        and s.scheme == "rolling"
        and s.shuffle_goals
        and s.setting in ("10x10 PO vision 2", "15x15 PO vision 2")
    ]
    warm = next(s for s in specs if s.warm_start is not None)
    # the dependent run listed first: the sweep must still train its source before it
    run_all(
        [warm, *[s for s in specs if s.warm_start is None]], SMOKE, root, jobs=2, progress=False
    )
    return root, warm


def test_the_curriculum_run_starts_from_its_sources_weights(curriculum):
    root, warm = curriculum
    cfg = warm.config(SMOKE)
    agent = warm_start_agent(warm, root, cfg)
    from plancomm.runio import load_run

    source, _ = load_run(root / warm.warm_start)
    for (name, a), (_, b) in zip(
        agent.state_dict().items(), source.state_dict().items(), strict=True
    ):
        assert torch.equal(a, b), name
    # and its training moved them (it did not just copy the source); seed 0 keeps its weights
    trained, _ = load_run(root / warm.run_id)
    assert any(
        not torch.equal(a, b)
        for a, b in zip(trained.state_dict().values(), source.state_dict().values(), strict=True)
    )
    result = json.loads((root / warm.run_id / "result.json").read_text())
    assert result["spec"]["warm_start"] == warm.warm_start
    assert set(result["plateau"]) == {
        "success_before",
        "success_last",
        "change",
        "flattened",
        "success_at_0.6",
    }


def test_a_warm_start_of_another_model_or_a_missing_source_is_refused(curriculum, tmp_path):
    root, warm = curriculum
    other = dataclasses.replace(warm, model="ic", message_range=8, message_count=8)
    with pytest.raises(ValueError, match="same model and message space"):
        warm_start_agent(other, root, other.config(SMOKE))
    with pytest.raises(RunFileError, match="no such run folder"):
        run_one(warm, SMOKE, tmp_path)  # its source was never trained there
    assert not any(tmp_path.iterdir())  # and nothing half-written is left


def test_the_report_keeps_the_curriculum_out_of_the_papers_cells(curriculum):
    root, _ = curriculum
    report = summary(load_results(root, "table5"), "smoke", [0], {})
    cells = [r for r in report["rows"] if r["table"] == "5"]
    assert [(r["model"], r["setting"]) for r in cells] == [
        ("ldc", "10x10 PO vision 2"),
        ("ldc", "15x15 PO vision 2"),
    ]
    assert all(r["n_seeds"] == 1 for r in cells)  # the warm-started seed is not pooled in
    curriculum_rows = [e for e in report["extras"] if "warm start" in e["condition"]]
    assert curriculum_rows and all(e["setting"] == "15x15 PO vision 2" for e in curriculum_rows)


def test_a_run_id_names_its_curriculum():
    source = spec("table5", "ic", "10x10 PO vision 2", "rolling", 3, 100)
    warm = spec("table5", "ic", "15x15 PO vision 2", "rolling", 3, 100, warm_start=source.run_id)
    assert warm.run_id == "table5/ic_15x15-PO-vision-2_rolling_K8M8_warm-10x10-PO-vision-2/seed3"
    assert RunSpec(**dataclasses.asdict(warm)) == warm


def test_every_table5_run_lies_in_exactly_one_row():
    from plancomm.experiments import TABLE5_ROWS, table5_row_of

    runs = registry(SMOKE, ["table5"])
    for s in runs:
        assert sum(row.holds(s) for row in TABLE5_ROWS) == 1, s.run_id
        assert table5_row_of(dataclasses.asdict(s)) is table5_row_of(s)
    names = [row.name for row in TABLE5_ROWS]
    assert len(set(names)) == len(names)
    # only the from-scratch, shuffled rows of the paper's grids are compared with the paper
    assert [row.paper_grid is not None for row in TABLE5_ROWS] == [
        row.shuffle and row.source is None and not row.setting.endswith("forced")
        for row in TABLE5_ROWS
    ]
    assert sum(row.is_paper_cell for row in TABLE5_ROWS) == 2
    other = dataclasses.replace(runs[0], experiment="table5_3M")
    with pytest.raises(ValueError, match="in no row of Table 5"):
        table5_row_of(other)


def test_table5_cells_group_the_finished_runs_by_row_and_model():
    from plancomm.report import table5_cells

    quick = get_budget("quick")  # two seeds per cell
    plan = registry(quick, ["table5"])
    done = [s for s in plan if s.seed != 1]  # seed 1 of every cell missing
    converged = {"success_at_0.6": 0.9, "success_before": 0.9, "success_last": 0.9}
    rising = {"success_at_0.6": 0.1, "success_before": 0.3, "success_last": 0.6}
    results = [
        record(
            {
                "spec": dataclasses.asdict(s),
                "plateau": converged if s.seed == 0 else rising,
                "evaluations": {"greedy/none": {"success_rate": 0.1 * s.seed}},
            }
        )
        for s in reversed(done)
    ]
    cells = table5_cells(results, "quick")
    assert sum(len(c.planned) for c in cells.values()) == len(plan)
    assert sum(len(c.runs) for c in cells.values()) == len(done)
    for (row, model), cell in cells.items():
        assert cell.row is row and cell.model == model
        assert [r.spec.seed for r in cell.runs] == sorted(
            s.seed for s in done if row.holds(s) and s.model == model
        )
        assert all(row.holds(r.spec) and r.spec.model == model for r in cell.runs)
        assert not cell.complete and cell.seeds_converged(0.03) == 1
        assert cell.success() == pytest.approx([0.1 * r.spec.seed for r in cell.runs])
    full = table5_cells([record({"spec": dataclasses.asdict(s)}) for s in plan], quick)
    assert all(c.complete for c in full.values())


def test_grids_are_read_from_the_settings_table_not_the_name():
    from plancomm.runspec import SETTINGS, grid_label, grid_size
    from plancomm.table5_registry import table5_row_name

    assert grid_size("15x15 PO vision 2") == 15 and grid_label("6x6 FO", "x") == "6x6"
    assert table5_row_name("10x10 PO vision 2 forced", "rolling", True, None) == (
        "10 x 10: forced communication"
    )
    assert table5_row_name("10x10 PO vision 2", "rolling", False, None) == (
        "10 x 10: goal order fixed"
    )
    with pytest.raises(ValueError, match=r"'7x7 FO'.*known"):
        grid_size("7x7 FO")
    assert "7x7 FO" not in SETTINGS
