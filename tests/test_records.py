"""Typed run records: every committed vintage reads into one schema, nothing read is lost, and
the tidy table has one row per run and evaluation condition."""

import copy
import json

import pytest

from plancomm import records
from plancomm.results import load_results, paper_results_dir


def test_every_committed_record_reads_into_the_schema():
    raw = load_results(paper_results_dir())
    typed = [records.from_json(r) for r in raw]
    assert len(typed) == len(raw) > 300
    for r, t in zip(raw, typed, strict=True):
        assert t.run_id == r["run_id"] == t.spec.run_id  # the spec rebuilds the same run id
        assert t.schema == records.SCHEMA_VERSION
        for cond, ev in r["evaluations"].items():
            assert t.evaluations[cond].success_rate == ev["success_rate"]


def test_an_old_record_reads_like_a_new_one_of_the_same_run():
    new = next(r for r in load_results(paper_results_dir(), "table3") if "plateau" in r)
    old = copy.deepcopy(new)
    for key in ("shuffle_goals", "lr", "settings", "warm_start"):
        old["spec"].pop(key, None)
    old.pop("run_wall_s")
    for ev in old["evaluations"].values():
        ev.pop("greedy_messages", None)
    a, b = records.from_json(new), records.from_json(old)
    assert a.spec == b.spec and a.evaluations.keys() == b.evaluations.keys()
    assert b.run_wall_s is None and a.run_wall_s is not None
    greedy = b.evaluation("greedy", "none")
    assert greedy.greedy_messages is True and greedy.success_rate == a.success("greedy")


def test_bad_records_are_clear_errors_and_unknown_fields_are_kept():
    good = load_results(paper_results_dir(), "table3")[0]
    newer = {**good, "schema": records.SCHEMA_VERSION + 1}
    with pytest.raises(ValueError, match="update plancomm"):
        records.from_json(newer)
    with pytest.raises(ValueError, match="lacks \\['evaluations'\\]"):
        records.from_json({k: v for k, v in good.items() if k != "evaluations"})
    with pytest.raises(ValueError, match="has no evaluation 'greedy/swapped'"):
        records.from_json(good).evaluation("greedy", "swapped")
    kept = records.from_json({**good, "note": "hand-added"})
    assert kept.extra == {"note": "hand-added"}
    json.dumps(records.migrate(good))  # still plain JSON


def test_the_tidy_table_has_a_row_per_run_and_condition():
    typed = records.load(paper_results_dir(), "table4")
    table = records.frame(typed)
    assert len(table) == sum(len(r.evaluations) for r in typed)
    assert {"run_id", "model", "setting", "mode", "ablate", "success_rate"} <= set(table.columns)
    assert table.groupby(["run_id", "mode", "ablate"]).size().max() == 1
