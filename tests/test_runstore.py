"""The run store survives damage: a table of faults (truncated, empty, foreign or missing files;
a checkpoint that does not fit its config; stale and live locks; an unwritable folder; a write
that fails mid-sweep) against ``reproduce``, ``evaluate`` and ``load_run``. Every fault ends in
a one-line message or a clean redo, none in a traceback, and nothing finished is lost."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import torch
from _helpers import run_cli

from plancomm import runio
from plancomm.cli import main
from plancomm.config import Config, make_agent
from plancomm.results import curves_frame, load_results
from plancomm.runio import RunFileError, folder_lock, load_run

pytestmark = pytest.mark.slow  # smoke sweeps damaged and redone

torch.set_num_threads(1)

ARGS = ["reproduce", "--budget", "smoke", "--only", "table4", "--seeds", "1"]
VICTIM = "table4/ldc_6x6-PO-vision-3_episode_K2M1/seed0"  # the run each fault damages
OTHER = "table4/ldc_6x6-PO-vision-3_rolling_K2M1/seed0"  # must never be touched


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    """A finished smoke sweep of Table 4 (two runs, both keep their checkpoints)."""
    out = tmp_path_factory.mktemp("pristine") / "runs"
    assert main([*ARGS, "--out", str(out)]) == 0
    return out


@pytest.fixture
def store(pristine, tmp_path) -> Path:
    out = tmp_path / "runs"
    shutil.copytree(pristine, out)
    return out


def _foreign_checkpoint(path: Path) -> None:
    torch.save({"weights": torch.zeros(3)}, path)


def _misfit_checkpoint(path: Path) -> None:
    """Weights of another network under this run's config: the tensors do not fit."""
    blob = torch.load(path, weights_only=True)
    other = make_agent(Config.from_dict(blob["config"] | {"hidden": 8}))
    torch.save({"state_dict": other.state_dict(), "config": blob["config"]}, path)


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: min(200, len(data) // 2)])


WRONG_SCHEMA = {
    "result.json": '{"hello": 1}',
    "config.json": '{"model": "ldc", "learning_rate": 1}',
    "metrics.csv": "a,b\n1,2\n",
}
FAULTS = {
    "truncated": _truncate,
    "empty": lambda p: p.write_bytes(b""),
    "missing": lambda p: p.unlink(),
    "foreign": lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\n not a run file"),
    "wrong schema": lambda p: p.write_text(WRONG_SCHEMA.get(p.name, "")),
}
FILES = ("result.json", "metrics.csv", "config.json", "checkpoint.pt")
TABLE = [(f, n) for f in FILES for n in FAULTS if (f, n) != ("checkpoint.pt", "wrong schema")] + [
    ("checkpoint.pt", "foreign checkpoint"),
    ("checkpoint.pt", "does not fit its config"),
]
EXTRA = {"foreign checkpoint": _foreign_checkpoint, "does not fit its config": _misfit_checkpoint}


def _damage(store: Path, file: str, fault: str) -> bytes | None:
    path = store / VICTIM / file
    before = path.read_bytes()
    (FAULTS.get(fault) or EXTRA[fault])(path)
    return before


@pytest.mark.parametrize(("file", "fault"), TABLE)
def test_reproduce_moves_a_damaged_run_aside_and_redoes_it(store, file, fault, capsys):
    other_stamp = (store / OTHER / "result.json").stat().st_mtime_ns
    _damage(store, file, fault)
    damaged_bytes = {
        p.name: p.read_bytes() for p in (store / VICTIM).iterdir() if p.is_file()
    }  # what must be kept
    code, out, err = run_cli([*ARGS, "--out", store], capsys)
    assert code == 0, err
    assert "Traceback" not in err + out
    lines = [ln for ln in (out + err).splitlines() if ln.startswith("damaged run ")]
    assert len(lines) == 1 and VICTIM in lines[0] and file in lines[0], out + err
    kept = list((store / "damaged").glob(f"{VICTIM}__*"))
    assert len(kept) == 1 and file.split(".")[0] in kept[0].name  # the name says why
    assert {p.name: p.read_bytes() for p in kept[0].iterdir()} == damaged_bytes  # nothing lost
    summary = json.loads((store / "summary.json").read_text())
    assert summary["compute"]["damaged_runs_redone"] == 1
    assert "redone: 1 damaged" in out
    load_run(store / VICTIM)  # the redone run is whole again
    assert (store / OTHER / "result.json").stat().st_mtime_ns == other_stamp  # not redone


CHECKPOINT_FAULTS = [(f, n) for f, n in TABLE if f in ("checkpoint.pt", "config.json")]


@pytest.mark.parametrize(("file", "fault"), CHECKPOINT_FAULTS)
def test_evaluate_and_load_run_name_the_file(store, file, fault, capsys):
    _damage(store, file, fault)
    if file == "config.json" and fault == "missing":  # the checkpoint holds the config
        load_run(store / VICTIM)
        return
    with pytest.raises(RunFileError) as info:
        load_run(store / VICTIM)
    assert file in str(info.value) and "\n" not in str(info.value)
    code, out, err = run_cli(["evaluate", "--run", store / VICTIM, "--episodes", "4"], capsys)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and file in err and "Traceback" not in err


@pytest.mark.parametrize("fault", sorted(FAULTS))
def test_book_loaders_name_the_damaged_file(store, fault):
    _damage(store, "result.json", fault)
    if fault == "missing":  # a folder without its record is not a finished run
        assert [r.run_id for r in load_results(store, "table4")] == [OTHER]
        return
    with pytest.raises(ValueError, match=r"result\.json"):
        load_results(store, "table4")


@pytest.mark.parametrize("fault", sorted(FAULTS))
def test_curves_loader_names_a_damaged_learning_curve(store, fault):
    results = load_results(store, "table4")
    _damage(store, "metrics.csv", fault)
    with pytest.raises(ValueError, match=r"metrics\.csv"):
        curves_frame(store, results)


def test_a_stale_lock_is_taken_over(store, capsys):
    (store / runio.LOCK_NAME).touch()  # the lock itself is free: its holder was killed
    (store / runio.HOLDER_NAME).write_text(json.dumps({"pid": 999_999_999, "started": "then"}))
    code, out, err = run_cli([*ARGS, "--out", store], capsys)
    assert code == 0, err
    assert "took over the lock" in out + err and "999999999" in out + err
    assert not (store / runio.HOLDER_NAME).exists()  # released cleanly: no holder left


def test_a_held_lock_is_one_line_naming_its_holder(store, capsys):
    with folder_lock(store):
        stamp = (store / VICTIM / "result.json").stat().st_mtime_ns
        code, _, err = run_cli([*ARGS, "--out", store], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "in use by another reproduce" in lines[0]
    assert f"pid {__import__('os').getpid()}" in lines[0] and "--wait" in lines[0]
    assert (store / VICTIM / "result.json").stat().st_mtime_ns == stamp


@pytest.mark.parametrize("where", ["under a file", "in /proc"])
def test_an_unwritable_folder_fails_before_any_training(tmp_path, where, capsys, monkeypatch):
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" / "runs" if where == "under a file" else Path("/proc/plancomm-x")
    trained = []
    monkeypatch.setattr("plancomm.sweep.run_one", lambda *a, **k: trained.append(a))
    code, _, err = run_cli([*ARGS, "--out", out], capsys)
    assert code == 2 and not trained
    assert len(err.strip().splitlines()) == 1 and "not writable" in err and str(out) in err


def test_a_full_disk_fails_before_any_training(tmp_path, capsys, monkeypatch):
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(runio.shutil, "disk_usage", lambda p: usage._replace(free=1024))
    trained = []
    monkeypatch.setattr("plancomm.sweep.run_one", lambda *a, **k: trained.append(a))
    code, _, err = run_cli([*ARGS, "--out", tmp_path / "runs"], capsys)
    assert code == 2 and not trained
    assert len(err.strip().splitlines()) == 1 and "MB free" in err


def test_a_write_that_fails_mid_sweep_loses_no_finished_run(tmp_path, capsys, monkeypatch):
    out = tmp_path / "runs"
    real = runio.atomic_write
    calls = {"result": 0}

    def flaky(path, data):  # the second run's record cannot be written: the disk filled up
        if Path(path).name == "result.json":
            calls["result"] += 1
            if calls["result"] == 2:
                raise OSError(28, "No space left on device", str(path))
        return real(path, data)

    monkeypatch.setattr(runio, "atomic_write", flaky)
    code, _, err = run_cli([*ARGS, "--out", out], capsys)
    errors = [ln for ln in err.splitlines() if "error" in ln]  # (the rest: the progress bar)
    assert code == 2 and len(errors) == 1 and "Traceback" not in err
    assert "No space left on device" in errors[0] and "resume" in errors[0]
    finished = sorted(out.glob("table4/*/seed0/result.json"))
    assert len(finished) == 1  # the first run is whole
    stamp = finished[0].stat().st_mtime_ns
    assert not list(out.glob("table4/*/.seed0.*"))  # the failed one left no half folder
    monkeypatch.setattr(runio, "atomic_write", real)
    code, _, err = run_cli([*ARGS, "--out", out], capsys)
    assert code == 0, err
    assert finished[0].stat().st_mtime_ns == stamp  # resumed: the finished run was kept
    assert len(sorted(out.glob("table4/*/seed0/result.json"))) == 2


def test_a_run_made_with_other_settings_is_superseded_not_damaged(store, capsys):
    """A whole run whose config differs from what the registry now asks (an older learner) is
    moved under superseded/, kept whole, and redone."""
    path = store / VICTIM / "config.json"
    cfg = json.loads(path.read_text()) | {"entropy_coef": 0.5}
    path.write_text(json.dumps(cfg))
    code, out, err = run_cli([*ARGS, "--out", store], capsys)
    assert code == 0, err
    line = next(ln for ln in out.splitlines() if ln.startswith("superseded run "))
    assert "entropy_coef 0.5 (wanted 0.01)" in line
    kept = list((store / "superseded").glob(f"{VICTIM}__*"))
    assert len(kept) == 1 and json.loads((kept[0] / "config.json").read_text()) == cfg
    summary = json.loads((store / "summary.json").read_text())
    assert summary["compute"]["superseded_runs_redone"] == 1
    assert summary["compute"]["damaged_runs_redone"] == 0


def test_wait_waits_for_the_holder_then_runs(store, capsys):
    import threading
    import time

    released = {}

    def hold() -> None:
        with folder_lock(store):
            time.sleep(1.5)
            released["at"] = time.monotonic()

    holder = threading.Thread(target=hold)
    holder.start()
    time.sleep(0.3)  # the holder has the lock
    code, _, err = run_cli([*ARGS, "--out", store, "--wait"], capsys)
    finished = time.monotonic()
    holder.join()
    assert code == 0, err
    assert finished >= released["at"]  # it ran only after the holder let go


def test_a_run_keeps_its_cpu_time_and_is_priced_by_it(pristine):
    from plancomm.records import read

    record = read(pristine / OTHER / "result.json")
    assert record.run_cpu_s is not None and record.run_cpu_s > 0
    assert record.cost_s == record.run_cpu_s != record.wall_s
