"""Typed run records: every committed vintage reads into one schema, nothing read is lost, and
the tidy table has one row per run and evaluation condition."""

import copy
import json
import math

import pytest

from plancomm import records
from plancomm.records import Condition
from plancomm.results import channel_frame, evaluations_frame, load_results, paper_results_dir
from plancomm.runio import RunFileError


def _raw(experiment: str | None = None) -> list[dict]:
    """The committed ``result.json`` files as parsed JSON (what the reader starts from)."""
    pattern = f"{experiment}/*/*/result.json" if experiment else "*/*/*/result.json"
    paths = sorted(paper_results_dir().glob(pattern))
    return [json.loads(p.read_text()) for p in paths if not p.parent.name.startswith(".")]


def test_every_committed_record_reads_into_the_schema():
    raw = _raw()
    typed = {t.run_id: t for t in load_results(paper_results_dir())}
    assert len(typed) == len(raw) > 300
    for r in raw:
        t = typed[r["run_id"]]
        assert t.run_id == t.spec.run_id  # the spec rebuilds the same run id
        assert t.schema == records.SCHEMA_VERSION
        for key, ev in r["evaluations"].items():
            assert t.evaluations[Condition.parse(key)].success_rate == ev["success_rate"]
        if "deadline" in r:
            assert t.deadline_cycles == r["deadline"]["max_cycles"]
            assert t.at_deadline("greedy") == r["deadline"]["greedy/none"]


def test_conditions_are_typed_and_parse_back():
    assert Condition.parse("greedy-actions/shuffle") == ("greedy-actions", "shuffle")
    assert str(Condition("sampled", "zero")) == "sampled/zero"
    with pytest.raises(ValueError, match="'greedy' is not of the form"):
        Condition.parse("greedy")


def test_mean_success_is_over_seeds_and_nan_for_none():
    runs = load_results(paper_results_dir(), "table3")
    assert records.mean_success(runs) == pytest.approx(
        sum(r.success("greedy") for r in runs) / len(runs)
    )
    assert records.mean_success(runs, "sampled") != records.mean_success(runs, "greedy")
    assert math.isnan(records.mean_success([]))


def test_an_old_record_reads_like_a_new_one_of_the_same_run():
    new = next(r for r in _raw("table3") if r.get("run_wall_s") is not None)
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
    good = _raw("table3")[0]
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


def test_a_damaged_record_is_an_error_naming_its_file(tmp_path):
    path = tmp_path / "result.json"
    path.write_text(json.dumps({**_raw("table3")[0], "evaluations": {"greedy": {}}}))
    with pytest.raises(RunFileError, match=r"result\.json: not a readable run record"):
        records.read(path)


def test_the_tidy_table_has_a_row_per_run_and_condition():
    typed = load_results(paper_results_dir(), "table4")
    table = evaluations_frame(typed)
    assert len(table) == sum(len(r.evaluations) for r in typed)
    assert {"run_id", "model", "setting", "mode", "ablate", "success_rate"} <= set(table.columns)
    assert table.groupby(["run_id", "mode", "ablate"]).size().max() == 1


def test_the_channel_table_has_a_row_per_talking_run_with_its_record():
    typed = load_results(paper_results_dir(), "control_long")
    table = channel_frame(typed).set_index("run_id")
    talking = [r for r in typed if r.channel]
    assert len(table) == len(talking) and all(r.spec.model != "nocomm" for r in talking)
    assert {r.run_id for r in typed if r.spec.model == "nocomm"}.isdisjoint(table.index)
    r = talking[0]
    row = table.loc[r.run_id]
    assert row["saturation"] == r.channel["saturation"]
    assert row["speaker_bits"] == pytest.approx(sum(r.channel["speaker_bits"]) / 2)
    gap = 100 * (r.success("greedy") - r.success("sampled"))
    assert row["greedy_minus_sampled"] == pytest.approx(gap)
    assert channel_frame([]).empty


def test_upgrade_writes_the_schema_recomputes_only_what_is_missing_and_is_idempotent(tmp_path):
    import shutil

    source = next(p.parent for p in sorted(paper_results_dir().glob("table3/*/*/result.json")))
    run = tmp_path / "run"
    shutil.copytree(source, run, ignore=shutil.ignore_patterns("checkpoint.pt"))
    raw = json.loads((run / "result.json").read_text())
    raw["schema"] = 1
    kept = raw["plateau"].pop("success_at_0.6")  # a record from before the 60% window
    raw["plateau"]["success_last"] = 0.5  # a recorded value the upgrade must keep
    (run / "result.json").write_text(json.dumps(raw))
    assert records.upgrade(run) is True
    out = json.loads((run / "result.json").read_text())
    assert out["schema"] == records.SCHEMA_VERSION
    assert out["plateau"]["recomputed"] == ["success_at_0.6"]
    assert out["plateau"]["success_last"] == 0.5
    assert out["plateau"]["success_at_0.6"] == pytest.approx(kept, abs=0.005)
    assert records.upgrade(run) is False  # already current: left alone
    assert records.read(run / "result.json").plateau == out["plateau"]


def test_upgrade_measures_missing_channel_keys_on_the_kept_checkpoint_and_only_there(tmp_path):
    import shutil

    from plancomm.analysis.protocol import channel_measures
    from plancomm.runio import load_run

    source = next(iter(sorted(paper_results_dir().glob("plans/ldc_3x3*/seed0"))))
    run, bare = tmp_path / "run", tmp_path / "bare"
    shutil.copytree(source, run)
    shutil.copytree(source, bare, ignore=shutil.ignore_patterns("checkpoint.pt"))
    for folder in (run, bare):
        raw = json.loads((folder / "result.json").read_text())
        for key in ("decoded", "decoded_majority", "recomputed"):
            raw["channel"].pop(key, None)
        raw["channel"]["saturation"] = 0.123  # a recorded value the upgrade must keep
        (folder / "result.json").write_text(json.dumps(raw))
    assert records.upgrade(run) is True
    channel = json.loads((run / "result.json").read_text())["channel"]
    assert channel["recomputed"] == ["decoded", "decoded_majority"]
    assert channel["saturation"] == 0.123
    agent, cfg = load_run(run)
    fresh = channel_measures(agent, cfg, channel["episodes"])
    assert (
        channel["decoded"] == fresh["decoded"] and channel["speaker_bits"] == fresh["speaker_bits"]
    )
    assert records.upgrade(run) is False
    assert records.upgrade(bare) is False  # no checkpoint: nothing to measure on
    assert "decoded" not in json.loads((bare / "result.json").read_text())["channel"]


def test_upgrade_measures_every_channel_key_of_a_run_trained_before_its_experiment_asked(tmp_path):
    import shutil

    from plancomm.analysis.protocol import channel_measures
    from plancomm.runio import load_run

    source = paper_results_dir() / "control/ldc_6x6-FO-forced_rolling_K6M2/seed0"
    silent = paper_results_dir() / "control/nocomm_6x6-FO-forced_rolling/seed0"
    run, quiet, other = tmp_path / "run", tmp_path / "quiet", tmp_path / "other"
    for src, dst in ((source, run), (silent, quiet), (source, other)):
        shutil.copytree(src, dst)
        raw = json.loads((dst / "result.json").read_text())
        raw.pop("channel", None)  # as trained before the control recorded its channel
        (dst / "result.json").write_text(json.dumps(raw))
    raw = json.loads((other / "result.json").read_text())
    raw["spec"]["experiment"] = "table3"  # an experiment that records no channel
    (other / "result.json").write_text(json.dumps(raw))
    assert records.upgrade(run) is True
    channel = json.loads((run / "result.json").read_text())["channel"]
    assert channel["recomputed"] == list(records.CHANNEL_KEYS)
    agent, cfg = load_run(run)
    fresh = channel_measures(agent, cfg, min(cfg.eval_episodes, 500))
    assert {k: channel[k] for k in fresh} == fresh  # what training would have recorded
    assert records.upgrade(run) is False
    for folder in (quiet, other):  # a silent team, or an experiment that does not ask
        records.upgrade(folder)
        assert "channel" not in json.loads((folder / "result.json").read_text())


def test_every_committed_talking_run_of_a_channel_experiment_records_its_channel():
    from plancomm.experiments import EXPERIMENTS
    from plancomm.names import talks

    asking = [name for name, e in EXPERIMENTS.items() if e.channel_measures]
    assert {"control", "control_long", "plans"} <= set(asking)
    for name in asking:
        for r in load_results(paper_results_dir(), name):
            if talks(r.spec.model):
                assert r.channel and set(records.CHANNEL_KEYS) <= set(r.channel), r.run_id
                assert r.has("greedy") and r.has("sampled"), r.run_id  # the greedy-sampled gap
