"""``python -m plancomm reproduce``: the summary's schema, resuming after SIGKILL, and results
that do not depend on ``--jobs``."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from plancomm import paper
from plancomm.budgets import get_budget
from plancomm.cli import main
from plancomm.experiments import RunSpec, experiments_for, registry
from plancomm.report import ROW_KEYS, TOLERANCE, verdict

pytestmark = pytest.mark.slow  # whole sweeps in subprocesses, SIGKILL

ARGS = ["reproduce", "--budget", "smoke", "--only", "table4", "--seeds", "2"]
VERDICTS = {"reproduced", "partly", "not reproduced"}


def _run(out: Path, jobs: int) -> subprocess.Popen:
    env = dict(os.environ, PYTHONHASHSEED="0")
    return subprocess.Popen(
        [sys.executable, "-m", "plancomm", *ARGS, "--jobs", str(jobs), "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
        text=True,
    )


def _finished(out: Path) -> list[Path]:
    return sorted(out.glob("table4/*/seed*/result.json"))


def _without_compute(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "compute"}


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict:
    """An uninterrupted run with two processes."""
    out = tmp_path_factory.mktemp("reference")
    proc = _run(out, jobs=2)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    return json.loads((out / "summary.json").read_text())


def test_summary_schema(reference):
    assert {"budget", "seeds", "compute", "rows"} <= set(reference)
    assert reference["budget"] == "smoke" and reference["seeds"] == [0, 1]
    assert {"wall_s", "cpu"} <= set(reference["compute"])
    assert reference["compute"]["wall_s"] > 0
    assert reference["tolerances"] == TOLERANCE  # the tolerances are printed with the results
    rows = reference["rows"]
    # one row per number of Table 4, for each update scheme
    assert len(rows) == 2 * len(paper.TABLE_4)
    for row in rows:
        assert list(row) == list(ROW_KEYS)
        assert row["table"] == "4" and row["model"] == "ldc"
        assert row["n_seeds"] == 2 and len(row["per_seed"]) == 2
        assert row["verdict"] in VERDICTS
        assert row["ci_low"] <= row["mean"] <= row["ci_high"]
        assert row["paper"] in {n.value for n in paper.TABLE_4}
    # the protocol row of every talking model is an extra, not a paper number
    extras = reference["extras"]
    assert {e["metric"] for e in extras} == {"formed_protocol"}
    assert all(e["paper"] is None and e["verdict"] is None for e in extras)


def test_killed_reproduce_resumes_and_ends_with_the_same_summary(tmp_path, reference):
    out = tmp_path / "killed"
    proc = _run(out, jobs=1)
    deadline = time.monotonic() + 300
    while not _finished(out) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = _finished(out)
    assert 1 <= len(done) < 4, "the kill should land mid-way"
    assert not (out / "summary.json").exists()
    # every run folder that exists is complete: finished runs have all their files
    for result in done:
        assert {"config.json", "metrics.csv", "result.json"} <= {
            p.name for p in result.parent.iterdir()
        }
    stamps = {p: p.stat().st_mtime_ns for p in done}
    proc = _run(out, jobs=1)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    for p, stamp in stamps.items():  # finished runs were skipped, not redone
        assert p.stat().st_mtime_ns == stamp
    assert len(_finished(out)) == 4
    assert not list(out.glob("table4/*/.seed*")), "no temporary folder is left behind"
    summary = json.loads((out / "summary.json").read_text())
    # jobs 1 (interrupted) and jobs 2 (uninterrupted): the same summary
    assert _without_compute(summary) == _without_compute(reference)


def test_jobs_do_not_change_the_results(tmp_path, reference, capsys):
    assert main([*ARGS, "--jobs", "1", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert _without_compute(summary) == _without_compute(reference)
    md = (tmp_path / "summary.md").read_text()
    assert "±0.05" in md and "reproduce --budget smoke" in md


def test_table_names_map_to_experiments():
    assert experiments_for(["table1", "table2", "table3"]) == ["table3"]
    assert experiments_for(["table6", "table5", "baseline"]) == ["baseline", "table5", "table6"]
    with pytest.raises(ValueError, match="table7"):
        experiments_for(["table7"])
    smoke = get_budget("smoke")
    assert registry(smoke, ["table1"]) == registry(smoke, ["table3"])


def test_unknown_table_is_status_2(capsys, tmp_path):
    assert main(["reproduce", "--budget", "smoke", "--only", "table9", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "table9" in err and "table5" in err and len(err.strip().splitlines()) == 1
    assert not any(tmp_path.iterdir())  # nothing was started


def test_table5_registry_covers_the_showdown():
    from plancomm.experiments import CURRICULUM, TABLE5_ROWS, keeps_checkpoint

    paper_budget = get_budget("paper")
    specs = registry(paper_budget, ["table5"])
    per_seed = sum(len(row[4]) for row in TABLE5_ROWS)
    assert len(specs) == per_seed * 5 and CURRICULUM
    assert {(s.model, s.message_range, s.message_count) for s in specs} == {
        ("nocomm", None, None),
        ("ldc", 2, 1),
        ("ic", 8, 8),
    }
    assert len({s.run_id for s in specs}) == len(specs)
    assert all(s.env_steps == paper_budget.table5_env_steps for s in specs)
    # the paper's cells: every model, both grids, from scratch, goal order shuffled
    cells = {
        (s.model, s.setting)
        for s in specs
        if s.scheme == "rolling" and s.shuffle_goals and s.warm_start is None
    }
    assert {
        ("ic", "15x15 PO vision 2"),
        ("nocomm", "10x10 PO vision 2"),
        ("ldc", "10x10 PO vision 2 forced"),
    } <= cells
    # the curriculum starts each 15 x 15 run from the same model and seed's 10 x 10 run,
    # whose weights are kept
    by_id = {s.run_id: s for s in specs}
    warm = [s for s in specs if s.warm_start is not None]
    assert len(warm) == 3 * 5
    for s in warm:
        source = by_id[s.warm_start]
        assert (source.model, source.seed, source.setting) == (s.model, s.seed, "10x10 PO vision 2")
        assert source.warm_start is None and keeps_checkpoint(source)
        assert s.setting == "15x15 PO vision 2"
    fixed = [s for s in specs if not s.shuffle_goals]
    assert {s.model for s in fixed} == {"nocomm", "ic"}
    assert all(s.config(paper_budget).shuffle_goals is False for s in fixed)
    assert {s.model for s in specs if s.scheme == "episode"} == {"nocomm", "ldc", "ic"}
    # the 3M-step runs of the paper's learner stay apart, under table5_3M
    short = registry(paper_budget, ["table5_3M"])
    assert {s.scheme for s in short} == {"episode"} and len(short) == 3 * 2 * 5
    assert all(s.env_steps == paper_budget.train_env_steps_large for s in short)
    assert {s.run_id for s in short}.isdisjoint({s.run_id for s in specs})


def test_waves_put_a_curriculum_run_after_its_source():
    from plancomm.sweep import waves

    specs = registry(get_budget("smoke"), ["table5"])
    out = waves(specs)
    flat = [s for w in out for s in w]
    assert sorted(map(id, flat)) == sorted(map(id, specs))
    first = {s.run_id for s in out[0]}
    assert all(s.warm_start is None for s in out[0])
    assert all(s.warm_start in first for s in out[1]) and len(out) == 2
    # a source already finished (not in todo) is no reason to wait
    alone = [s for s in specs if s.warm_start is not None]
    assert waves(alone) == [alone]


def test_the_default_registry_runs_everything():
    from plancomm.experiments import EXPERIMENTS

    paper_budget = get_budget("paper")
    default = {s.experiment for s in registry(paper_budget)}
    assert default == set(EXPERIMENTS)
    tuning = registry(paper_budget, ["tuning"])
    assert tuning and all(s.lr is not None for s in tuning)
    assert all(s.config(paper_budget).lr == s.lr for s in tuning)
    assert len({s.model for s in tuning}) == 3  # the same search for every model


@pytest.mark.parametrize(
    "paper_value, low, high, expected",
    [
        (0.50, 0.44, 0.46, "reproduced"),  # within the CI widened by 0.05
        (0.40, 0.44, 0.46, "reproduced"),
        (0.54, 0.44, 0.46, "partly"),  # within twice the tolerance
        (0.57, 0.44, 0.46, "not reproduced"),
        (0.50, math.nan, math.nan, "not reproduced"),
    ],
)
def test_verdict_logic(paper_value, low, high, expected):
    assert verdict("success_rate", paper_value, low, high) == expected


def test_verdict_tolerance_is_per_metric():
    assert verdict("avg_steps", 4.39, 4.9, 5.0) == "partly"  # 0.51 off, tolerance 0.5
    assert verdict("avg_steps", 4.39, 4.85, 5.0) == "reproduced"


def test_every_run_of_the_registry_has_its_own_folder():
    from plancomm.experiments import EXPERIMENTS

    for name in ("smoke", "paper"):
        specs = registry(get_budget(name), list(EXPERIMENTS))
        assert len({s.run_id for s in specs}) == len(specs) == len(set(specs))
    a = RunSpec("tuning", "ldc", "10x10 PO vision 2", "episode", 0, 10, lr=1e-3)
    assert (
        a.run_id
        != RunSpec(**{**a.__dict__, "lr": 1e-2}).run_id
        != RunSpec(**{**a.__dict__, "lr": None}).run_id
    )


def test_checkpoints_are_kept_for_seed_0_only(tmp_path):
    assert main([*ARGS, "--jobs", "1", "--out", str(tmp_path), "--only", "baseline"]) == 0
    kept = sorted(p.parent.name for p in tmp_path.glob("baseline/*/*/checkpoint.pt"))
    results = sorted(tmp_path.glob("baseline/*/*/result.json"))
    assert len(results) == 8 and kept == ["seed0"] * 4  # 2 settings x 2 schemes x 2 seeds
    # a run written before the rule (all seeds kept weights) is pruned on the next reproduce
    from plancomm.runcheck import prune_checkpoints

    specs = registry(get_budget("smoke"), ["baseline"], seeds=2)
    stale = tmp_path / specs[2].run_id / "checkpoint.pt"
    assert specs[2].seed == 1
    stale.write_bytes(b"old weights")
    assert prune_checkpoints(tmp_path, specs) == 1 and not stale.exists()
    assert len(list(tmp_path.glob("baseline/*/seed0/checkpoint.pt"))) == 4


# ---------------------------------------------------------------------------- Ray executor
def _run_ray(out: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONHASHSEED="0", RAY_USAGE_STATS_ENABLED="0")
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "plancomm",
            *ARGS,
            "--executor",
            "ray",
            "--jobs",
            "2",
            "--out",
            str(out),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
        text=True,
        start_new_session=True,  # its own process group: a kill takes Ray's processes too
    )


def _per_run(out: Path) -> dict:
    """Every run's evaluations, keyed by run id (what must not depend on the executor)."""
    return {
        p.parent.relative_to(out).as_posix(): json.loads(p.read_text())["evaluations"]
        for p in _finished(out)
    }


def test_ray_executor_matches_jobs_and_resumes_after_a_kill(tmp_path, reference):
    pytest.importorskip("ray", reason="Ray is the [ray] extra: pip install -e '.[ray]'")
    jobs = tmp_path / "jobs1"
    assert main([*ARGS, "--jobs", "1", "--out", str(jobs)]) == 0
    out = tmp_path / "ray"
    proc = _run_ray(out)
    deadline = time.monotonic() + 300
    while not _finished(out) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the driver and the Ray it started
    proc.wait()
    done = _finished(out)
    assert 1 <= len(done) < 4, "the kill should land mid-way"
    stamps = {p: p.stat().st_mtime_ns for p in done}
    proc = _run_ray(out)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    for p, stamp in stamps.items():  # finished runs were kept, not redone
        assert p.stat().st_mtime_ns == stamp
    assert not list(out.glob("table4/*/.seed*")), "no temporary folder is left behind"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["compute"]["executor"] == "ray"
    assert _without_compute(summary) == _without_compute(reference)
    assert _per_run(out) == _per_run(jobs)  # run for run, the same evaluations as --jobs 1


def test_executor_and_device_errors_are_one_line_and_status_2(tmp_path, capsys):
    import torch

    cases = [([*ARGS, "--address", "ray://x:1"], "needs executor 'ray'")]
    if not torch.cuda.is_available():
        cases.append(([*ARGS, "--device", "cuda"], "needs CUDA"))
    cases.append(([*ARGS, "--device", "tpu"], "device must be 'cpu', 'cuda' or 'cuda:N'"))
    for argv, message in cases:
        assert main([*argv, "--out", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) == 1
        assert not (tmp_path / "x" / "table4").exists()  # refused before any training


def test_a_warm_start_names_its_source_setting_and_a_bad_one_is_a_clear_error():
    from plancomm.runspec import RunSpec, run_id_setting

    source = RunSpec("table5", "ldc", "10x10 PO vision 2", "rolling", 3, 1000, 2, 1)
    assert run_id_setting(source.run_id) == "10x10-PO-vision-2"
    warm = RunSpec(
        "table5", "ldc", "15x15 PO vision 2", "rolling", 3, 1000, 2, 1, warm_start=source.run_id
    )
    assert warm.run_id.endswith("_warm-10x10-PO-vision-2/seed3")
    for bad in ("ldc_10x10-FO_rolling/seed0", "table5/ldc/seed0", "t/ldc_6x6-FO_rolling/s0"):
        with pytest.raises(ValueError, match="is not a run id"):
            RunSpec("table5", "ldc", "6x6 FO", "rolling", 0, 1000, 2, 1, warm_start=bad)
