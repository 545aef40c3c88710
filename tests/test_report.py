"""The report on synthetic results: Table 5 rows, the extras, the headline and the summary
files (strict JSON, atomically written)."""

import dataclasses
import json
from dataclasses import asdict

import pytest
from _helpers import record

from plancomm import paper
from plancomm.experiments import RunSpec
from plancomm.report import (
    LABELS_ARBITRARY,
    NO_VALUE,
    PROTOCOL_DROP,
    extra_rows,
    headline_table,
    summary,
    table_rows,
    tally,
    tolerance,
    verdict,
    write_summary,
)


def fake(model, setting, scheme, seed, success, shuffled=None, fixed_order=False):
    """A finished Table 5 run (of the fixed-order row with ``fixed_order``) with the given
    success."""
    k, m = (8, 8) if model == "ic" else (2, 1)
    spec = RunSpec("table5", model, setting, scheme, seed, 1000, k, m, not fixed_order)
    ev = {"success_rate": success, "avg_steps": 20.0 if success else None}
    evaluations = {"sampled/none": ev, "greedy/none": ev}
    if model != "nocomm":
        heard = {"success_rate": success if shuffled is None else shuffled, "avg_steps": 21.0}
        evaluations |= {"sampled/shuffle": heard, "greedy/shuffle": heard}
    return record(
        {"spec": asdict(spec), "run_id": spec.run_id, "env_steps": 1000, "evaluations": evaluations}
    )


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
    # 99% fails ten times as often as the paper's 99.9%: on the logit scale, not reproduced
    assert rows["ic"]["paper"] == 0.999 and rows["ic"]["verdict"] == "not reproduced"
    assert rows["nocomm"]["verdict"] == "not reproduced"  # 90% against the paper's 0%
    assert rows["ldc"]["verdict"] == "reproduced"  # 30% against 30.8%
    assert rows["ic"]["n_seeds"] == 4  # the fixed-order runs are not Table 5's numbers
    assert rows["ic"]["mean"] == pytest.approx(0.99)


def test_extras_hold_fixed_order_and_protocols(results):
    extras = extra_rows(results)
    fixed = [
        e for e in extras if e["condition"] == "goal order fixed" and e["metric"] == "success_rate"
    ]
    assert len(fixed) == 1 and fixed[0]["model"] == "ic" and fixed[0]["mean"] == pytest.approx(0.7)
    assert fixed[0]["table"] == "5" and fixed[0]["n_seeds"] == 4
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
        return pd.DataFrame(
            {
                "run_id": run_id,
                "env_steps": [1000 * s for s in steps],
                "episodes": [10 * s for s in steps],
                "success_rate": [success(s) for s in steps],
            }
        )

    curves = pd.concat(
        [
            run("flat", lambda s: 0.9 + 0.001 * (s % 2)),
            run("rising", lambda s: s / 100),
            run("late", lambda s: 0.0 if s < 90 else 1.0),
        ]
    )
    out = plateau(curves).set_index("run_id")
    assert out.loc["flat", "flattened"] and abs(out.loc["flat", "change"]) < 0.01
    assert not out.loc["rising", "flattened"]
    assert out.loc["rising", "change"] == pytest.approx(0.955 - 0.755, abs=1e-9)
    assert not out.loc["late", "flattened"] and out.loc["late", "success_before"] == 0.0
    with pytest.raises(ValueError, match="span must be in"):
        plateau(curves, span=0.0)


# ----------------------------------------------------------------- scale-aware tolerances
def test_a_small_quantity_is_not_reproduced_by_a_tolerance_larger_than_itself():
    paper_mi = paper.implied_mutual_information("2")
    assert paper_mi == pytest.approx(0.0085, abs=5e-5)
    assert tolerance("mutual_information_bits", paper_mi) == pytest.approx(0.25 * paper_mi)
    assert tolerance("mutual_information_bits", paper_mi) < paper_mi
    # ours 0.0008 bits [0.0006, 0.0011] against the paper's 0.0085: ten times weaker
    assert verdict("mutual_information_bits", paper_mi, 0.0006, 0.0011) == "not reproduced"
    assert verdict("mutual_information_bits", paper_mi, 0.0075, 0.0095) == "reproduced"
    assert verdict("mutual_information_bits", paper_mi, 0.0080, 0.0090) == "reproduced"
    assert verdict("mutual_information_bits", paper_mi, 0.0055, 0.0060) == "partly"  # 0.0025 off
    # the absolute floor governs where the quantity is small against it
    assert tolerance("mutual_information_bits", 0.002) == 0.001
    assert tolerance("success_rate", 0.999) == 0.05 and tolerance("avg_steps", 4.39) == 0.5
    assert tolerance("avg_steps", 30.0) == pytest.approx(3.0)  # relative for long episodes
    with pytest.raises(ValueError, match=r"unknown metric 'reward'.*success_rate"):
        verdict("reward", 0.5, 0.4, 0.6)


# ------------------------------------------------------------ comparability and evaluation
def protocol_run(scheme, seed, success, counts, steps=5.0, experiment="table3"):
    """A finished Table 3 run (a Table 4 run with ``experiment``) with protocol counts."""
    spec = RunSpec(experiment, "ldc", "6x6 FO", scheme, seed, 1000, 2, 1)
    ev = {"success_rate": success, "avg_steps": steps}
    evaluations = {
        f"{m}/{a}": dict(ev) for m in ("greedy", "sampled") for a in ("none", "zero", "shuffle")
    }
    evaluations["sampled/none"]["protocol_counts"] = [counts, counts]
    evaluations["sampled/shuffle"]["success_rate"] = success - 0.1
    return record(
        {"spec": asdict(spec), "run_id": spec.run_id, "env_steps": 1000, "evaluations": evaluations}
    )


def capacity_run(k, m, seed, before, after):
    """A finished Table 6 run with greedy success ``before`` and ``after`` training."""
    spec = RunSpec("table6", "ldc", "6x6 FO", "rolling", seed, 1000, k, m)
    evaluations = {
        "greedy/init": {"success_rate": before, "avg_steps": None},
        "greedy/none": {"success_rate": after, "avg_steps": 9.0},
        "sampled/none": {"success_rate": after, "avg_steps": 9.0},
    }
    return record(
        {"spec": asdict(spec), "run_id": spec.run_id, "env_steps": 1000, "evaluations": evaluations}
    )


def test_ill_posed_rows_keep_their_numbers_but_get_no_verdict_and_no_tally():
    dependent = [[40, 10, 10, 10, 30], [10, 30, 30, 20, 10]]  # action depends on the message
    results = [protocol_run("rolling", s, 0.9, dependent) for s in range(3)]
    results += [capacity_run(2, 1, s, 0.0, 0.3) for s in range(3)]  # learned: comparable
    results += [capacity_run(2, 2, s, 0.05, 0.3) for s in range(3)]  # passes untrained
    rows = table_rows(results)
    cells = [r for r in rows if r["metric"] == "p_action_given_message"]
    assert len(cells) == 2 * 10 and all(r["comparable"] is False for r in cells)
    assert all(r["verdict"] is None and r["caveat"] == LABELS_ARBITRARY for r in cells)
    assert all(r["n_seeds"] == 3 and r["mean"] == r["mean"] for r in cells)  # numbers kept
    mi = [r for r in rows if r["metric"] == "mutual_information_bits"]
    assert len(mi) == 2 and all(r["comparable"] and r["verdict"] for r in mi)
    t6 = {r["condition"]: r for r in rows if r["table"] == "6"}
    assert t6["range 0-1, 1 token(s)"]["verdict"] == "reproduced"
    untrained = t6["range 0-1, 2 token(s)"]
    assert not untrained["comparable"] and untrained["verdict"] is None
    assert "already passes > 1% greedy success in 3 of 3 seeds" in untrained["caveat"]
    counts = tally(rows)
    assert counts["not comparable"] == len(cells) + 1
    assert sum(counts.values()) == len(rows)
    assert sum(counts[v] for v in ("reproduced", "partly", "not reproduced")) == len(rows) - 21


def test_a_row_without_any_value_is_not_comparable():
    results = [protocol_run("episode", s, 0.0, [[1, 1, 1, 1, 1]] * 2, steps=None) for s in range(2)]
    steps = [r for r in table_rows(results) if r["metric"] == "avg_steps"]
    assert steps and all(not r["comparable"] and r["caveat"] == NO_VALUE for r in steps)
    assert all(r["verdict"] is None and r["n_seeds"] == 0 for r in steps)


@pytest.mark.slow
def test_each_row_names_the_evaluation_its_numbers_come_from(results):
    results = [*results, protocol_run("rolling", 0, 0.9, [[5, 1, 1, 1, 1], [1, 5, 1, 1, 1]])]
    results.append(capacity_run(2, 1, 0, 0.0, 0.3))
    for mode in ("greedy", "sampled"):
        by_table = {}
        for r in table_rows(results, mode):
            by_table.setdefault(r["table"], set()).add(r["evaluation"])
        assert by_table == {
            "1": {"sampled"},
            "2": {"sampled"},
            "3": {mode},
            "5": {mode},
            "6": {"greedy"},
        }
    extras = {(e["metric"], e["condition"]): e["evaluation"] for e in extra_rows(results)}
    assert extras[("success_rate", "goal order fixed, sampled actions")] == "sampled"
    assert extras[("formed_protocol", "goal order shuffled")] == "sampled"
    assert extras[("success_rate", "goal order fixed")] == "greedy"
    with pytest.raises(ValueError, match="mode must be one of greedy, sampled, got 'argmax'"):
        table_rows(results, "argmax")
    table = headline_table(summary(results, "smoke", [0], {}))
    mi_line = next(line for line in table.splitlines() if "mutual_information_bits" in line)
    assert "| sampled |" in mi_line
    assert "| greedy |" in next(line for line in table.splitlines() if line.startswith("| 5 "))


def test_summary_md_states_the_rule_and_lists_rows_not_comparable(tmp_path):
    results = [
        protocol_run("rolling", s, 0.9, [[5, 1, 1, 1, 1], [1, 5, 1, 1, 1]]) for s in range(2)
    ]
    report = summary(results, "smoke", [0, 1], {})
    assert report["relative_tolerances"]["mutual_information_bits"] == 0.25
    write_summary(tmp_path, report, "smoke")
    md = (tmp_path / "summary.md").read_text()
    assert "mutual_information_bits ±max(0.001, 25% of the paper's value)" in md
    assert f"- 20 rows: {LABELS_ARBITRARY}" in md
    assert "rows not comparable (no verdict): 20" in md
    assert "| not comparable |" in md


def test_a_cell_at_the_random_level_has_not_taken_off():
    from plancomm.report import TAKEOFF_SHARE, took_off

    assert not took_off(0.031, 0.030)  # one point above random: nothing learned
    assert not took_off(0.0551, 0.0311)  # 2.4 points: still nothing much
    assert took_off(0.030 + TAKEOFF_SHARE * 0.970, 0.030) and took_off(0.97, 0.03)
    with pytest.raises(ValueError, match="success must be a success rate"):
        took_off(97.0, 0.03)  # a percentage, not a rate


def test_the_took_off_rule_withholds_the_verdict_of_a_cell_at_the_random_level():
    from plancomm.report import NO_TAKEOFF, random_levels, success_verdict, verdict_text

    runs = [fake("nocomm", S10, "episode", s, 0.004) for s in range(3)]  # ~ the paper's 0.0%
    runs += [fake("ldc", S10, "episode", s, 0.30) for s in range(3)]  # 30% ~ the paper's 30.8%
    refs = {S10: {"random": {"success_rate": 0.03, "avg_steps": 50.0, "episodes": 8192}}}
    assert random_levels(refs) == {S10: 0.03} and random_levels(None) == {}
    plain = {r["model"]: r for r in table_rows(runs) if r["table"] == "5"}
    assert plain["nocomm"]["verdict"] == "reproduced"  # without the rule: a match of nothing
    judged = {
        r["model"]: r
        for r in table_rows(runs, random_level=random_levels(refs))
        if r["table"] == "5"
    }
    nocomm, ldc = judged["nocomm"], judged["ldc"]
    assert nocomm["verdict"] == NO_TAKEOFF and not nocomm["comparable"]
    assert nocomm["caveat"] == NO_TAKEOFF and verdict_text(nocomm) == NO_TAKEOFF
    assert nocomm["mean"] == pytest.approx(0.004)  # the numbers stay
    assert ldc["verdict"] == "reproduced" and ldc["comparable"]  # 27 points above random
    counts = tally(list(judged.values()))
    assert counts["reproduced"] == 1 and counts["not comparable"] == 1
    # The same rule for a cell the chapters judge themselves.
    assert success_verdict(0.0, 0.0, 0.02, sampled_success=0.04, random_success=0.03) == NO_TAKEOFF
    assert success_verdict(0.0, 0.0, 0.02, 0.04, None) == "reproduced"
    assert success_verdict(0.308, 0.28, 0.32, 0.30, 0.03) == "reproduced"
    report = summary(runs, "smoke", [0, 1, 2], {}, references=refs)
    assert {r["model"]: r["verdict"] for r in report["rows"] if r["table"] == "5"} == {
        "nocomm": NO_TAKEOFF,
        "ldc": "reproduced",
    }


def test_the_reference_table_holds_the_random_level_on_every_large_grid(monkeypatch):
    from plancomm import experiments, table5_registry
    from plancomm.budgets import get_budget

    smoke = get_budget("smoke")
    # a floor, patched where scripted_reference_table reads it
    monkeypatch.setattr(table5_registry, "RANDOM_EPISODES", 2 * smoke.eval_episodes)
    table = experiments.scripted_reference_table(smoke)
    assert set(table) == set(experiments.TABLE5_SETTINGS)
    for refs in table.values():
        assert refs["random"]["episodes"] == 2 * smoke.eval_episodes
        assert refs["oracle"]["episodes"] == smoke.eval_episodes
        assert refs["random"]["success_rate"] < refs["scripted_nocomm"]["success_rate"]


def test_the_readme_headline_holds_the_papers_rows_and_says_what_is_derived(results):
    report = summary(results, "smoke", [0, 1, 2, 3], {})
    full, headline = headline_table(report), headline_table(report, beyond=False)
    assert headline.splitlines() == [line for line in full.splitlines() if "| beyond:" not in line]
    assert all("mutual_information_bits |" not in line for line in headline.splitlines())


def test_a_cell_with_a_seed_that_never_took_off_is_not_converged():
    from plancomm.report import not_converged, plateau_labels

    def with_plateau(seed, at_06, at_08, last):
        r = fake("ldc", S10, "rolling", seed, last)
        check = {"success_at_0.6": at_06, "success_before": at_08, "success_last": last}
        return dataclasses.replace(r, plateau=check)

    flat = [with_plateau(s, 0.9, 0.9, 0.905) for s in range(3)]
    assert plateau_labels(flat, 0.03) == ["converged"] * 3 and not_converged(flat, 0.03) == ""
    stuck = with_plateau(3, 0.03, 0.031, 0.032)  # flat, but at the random level
    rising = with_plateau(4, 0.2, 0.5, 0.8)
    caveat = not_converged([*flat, stuck, rising], 0.03)
    assert caveat.startswith("not converged: of 5 seeds, 3 converged, 1 not converged, 1 not taken")
    assert not_converged([fake("ldc", S10, "rolling", 0, 0.9)], 0.03) == ""  # no check: no caveat
