"""The report on synthetic results: Table 5 rows, the extras, the headline and the summary
files (strict JSON, atomically written)."""

import json
from dataclasses import asdict

import pytest

from plancomm import paper
from plancomm.experiments import RunSpec
from plancomm.report import (
    PROTOCOL_DROP,
    extra_rows,
    headline_table,
    summary,
    table_rows,
    write_summary,
)


def fake(model, setting, scheme, seed, success, shuffled=None, fixed_order=False):
    """A finished Table 5 run (a long run with ``fixed_order``) with the given success."""
    k, m = (8, 8) if model == "ic" else (2, 1)
    experiment = "long" if fixed_order else "table5"
    spec = RunSpec(experiment, model, setting, scheme, seed, 1000, k, m, not fixed_order)
    ev = {"success_rate": success, "avg_steps": 20.0 if success else None}
    evaluations = {"sampled/none": ev, "greedy/none": ev}
    if model != "nocomm":
        heard = {"success_rate": success if shuffled is None else shuffled, "avg_steps": 21.0}
        evaluations |= {"sampled/shuffle": heard, "greedy/shuffle": heard}
    return {"spec": asdict(spec), "run_id": spec.run_id, "train_wall_s": 1.0,
            "env_steps": 1000, "evaluations": evaluations}  # fmt: skip


S10 = "10x10 PO vision 2"


@pytest.fixture
def results():
    out = []
    for seed in range(4):
        out.append(fake("nocomm", S10, "rolling", seed, 0.9))
        out.append(fake("ldc", S10, "rolling", seed, 0.3, shuffled=0.3))
        out.append(fake("ic", S10, "rolling", seed, 0.99, shuffled=0.5 if seed < 3 else 0.985))
        out.append(fake("ic", S10, "rolling", seed, 0.7, fixed_order=True))
    return out


def test_table5_rows_follow_the_paper_numbers(results):
    rows = {r["model"]: r for r in table_rows(results) if r["table"] == "5"}
    assert set(rows) == {"nocomm", "ldc", "ic"}  # only the grid that was run
    assert rows["ic"]["paper"] == 0.999 and rows["ic"]["verdict"] == "reproduced"
    assert rows["nocomm"]["verdict"] == "not reproduced"  # 90% against the paper's 0%
    assert rows["ldc"]["verdict"] == "reproduced"  # 30% against 30.8%
    assert rows["ic"]["n_seeds"] == 4  # the fixed-order runs are not Table 5's numbers
    assert rows["ic"]["mean"] == pytest.approx(0.99)


def test_extras_hold_fixed_order_and_protocols(results):
    extras = extra_rows(results)
    fixed = [e for e in extras if e["condition"] == "goal order fixed"
             and e["metric"] == "success_rate"]  # fmt: skip
    assert len(fixed) == 1 and fixed[0]["model"] == "ic" and fixed[0]["mean"] == pytest.approx(0.7)
    assert fixed[0]["table"] == "long" and fixed[0]["n_seeds"] == 4
    formed = {(e["model"], e["condition"]): e for e in extras if e["metric"] == "formed_protocol"}
    ic = formed[("ic", "goal order shuffled")]
    assert ic["per_seed"] == [1.0, 1.0, 1.0, 0.0]  # the last seed lost < PROTOCOL_DROP
    assert formed[("ldc", "goal order shuffled")]["mean"] == 0.0
    assert all(e["paper"] is None and e["verdict"] is None for e in extras)
    assert 0.99 - 0.985 < PROTOCOL_DROP


def test_headline_puts_schemes_side_by_side(results):
    results.append(fake("ic", S10, "episode", 0, 0.1))
    table = headline_table(summary(results, "smoke", [0, 1, 2, 3], {}))
    ic_line = next(line for line in table.splitlines() if paper.MODEL_NAMES["ic"] in line)
    assert "99.9%" in ic_line  # the paper's number
    assert "10.0%" in ic_line and "99.0%" in ic_line  # episode, then rolling
    assert ic_line.index("10.0%") < ic_line.index("99.0%")


def test_summary_files_are_strict_json(results, tmp_path):
    results.append(fake("nocomm", "15x15 PO vision 2", "rolling", 0, 0.0))  # avg_steps None
    report = summary(results, "smoke", [0], {"wall_s": 1.0, "cpu": "test"})
    write_summary(tmp_path, report, "smoke", "--only table5")

    def no_nan(name):
        raise AssertionError(f"non-standard JSON constant {name}")

    data = json.loads((tmp_path / "summary.json").read_text(), parse_constant=no_nan)
    assert data["budget"] == "smoke" and data["rows"]
    steps = [e for e in data["extras"] if e["metric"] == "avg_steps" and e["mean"] is None]
    assert steps, "a cell without successes has a null mean, not NaN"
    md = (tmp_path / "summary.md").read_text()
    assert "reproduce --budget smoke --jobs 2 --only table5" in md
    assert not list(tmp_path.glob(".summary*")), "no temporary file is left"


def test_plateau_tells_a_flat_curve_from_a_rising_one():
    import pandas as pd

    from plancomm.results import plateau

    steps = list(range(1, 101))

    def run(run_id, success):
        return pd.DataFrame({"run_id": run_id, "env_steps": [1000 * s for s in steps],
                             "episodes": [10 * s for s in steps],
                             "success_rate": [success(s) for s in steps]})  # fmt: skip

    curves = pd.concat([run("flat", lambda s: 0.9 + 0.001 * (s % 2)),
                        run("rising", lambda s: s / 100),
                        run("late", lambda s: 0.0 if s < 90 else 1.0)])  # fmt: skip
    out = plateau(curves).set_index("run_id")
    assert out.loc["flat", "flattened"] and abs(out.loc["flat", "change"]) < 0.01
    assert not out.loc["rising", "flattened"]
    assert out.loc["rising", "change"] == pytest.approx(0.955 - 0.755, abs=1e-9)
    assert not out.loc["late", "flattened"] and out.loc["late", "success_before"] == 0.0
    with pytest.raises(ValueError, match="span must be in"):
        plateau(curves, span=0.0)
