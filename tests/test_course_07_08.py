"""The package functions chapters 07 and 08 call: the state of each planned run, read from the
specs (never parsed out of run ids or reasons)."""

import dataclasses

from _helpers import record

from plancomm.budgets import BUDGETS
from plancomm.experiments import registry
from plancomm.report import run_states


def test_run_states_read_experiment_and_scheme_from_the_spec():
    specs = registry(BUDGETS["smoke"], ["table4"], seeds=1)
    assert len(specs) >= 2
    done = [record({"spec": dataclasses.asdict(specs[0])})]
    missing = [
        {"run_id": s.run_id, "state": "missing", "reason": "missing (not finished)"}
        for s in specs[1:]
    ]
    states = run_states(specs, done, missing)
    assert [s["run_id"] for s in states] == [s.run_id for s in specs]
    assert states[0]["state"] == "current" and states[0]["reason"] == ""
    assert all(s["state"] == "left out" for s in states[1:])
    assert all(s["reason"] == "missing (not finished)" for s in states[1:])
    assert [s["scheme"] for s in states] == [s.scheme for s in specs]
    assert {s["experiment"] for s in states} == {s.experiment for s in specs}


def test_a_run_found_nowhere_is_left_out_unchecked():
    specs = registry(BUDGETS["smoke"], ["table4"], seeds=1)
    states = run_states(specs, [], [])
    assert {s["state"] for s in states} == {"left out"}
    assert {s["reason"] for s in states} == {"not checked"}
