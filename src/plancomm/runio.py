"""Run folders on disk: one way to write atomically, saving a trained run, and reading one back
with every file checked, so a damaged folder is named, never a traceback.

A run folder holds ``config.json`` (the :class:`~plancomm.config.Config`), ``metrics.csv`` (the
learning curve, one row per update) and, where kept, ``checkpoint.pt`` (the weights and the
config, read with ``torch.load(weights_only=True)``). Its *record* (what says the run finished,
and with which results) is ``eval.json`` for a run of ``plancomm train`` and ``result.json``
(spec, evaluations, compute) for a run of ``reproduce``; everything else is what the record
was made from. Every file is written under a temporary name in the same folder and renamed into
place, so a reader never sees half a file; a whole folder is published the same way
(:func:`atomic_dir`). Each reader (:func:`read_json`, :func:`read_config`,
:func:`read_metrics`, :func:`read_checkpoint`) raises a :class:`RunFileError` (a ValueError)
that names the file and what is wrong with it: missing, empty, truncated, or foreign.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import itertools
import json
import math
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import filelock
import numpy as np
import torch

from .a2c import TrainResult
from .agents.common import TeamAgent
from .config import Config, make_agent


# region: atomic-write
def atomic_write(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` atomically: a temporary file in the same folder, flushed to
    disk, then renamed over ``path``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


# endregion


def clean_json(value):
    """JSON-ready: NaN becomes null (strict JSON has no NaN), tuples become lists."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: clean_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean_json(v) for v in value]
    return value


def write_json(path: Path, value: object, indent: int = 2) -> None:
    """``value`` as strict JSON (NaN as null) at ``path``, atomically."""
    atomic_write(path, json.dumps(clean_json(value), indent=indent) + "\n")


@contextlib.contextmanager
def atomic_dir(final: Path) -> Iterator[Path]:
    """Build a folder under a temporary name beside ``final`` and rename it into place when
    the block ends without an error (replacing a stale ``final``); on an error it is removed."""
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=final.parent, prefix=f".{final.name}."))
    try:
        yield tmp
        if final.exists():  # a stale folder left by an interrupted or damaged run
            shutil.rmtree(final)
        os.replace(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


#: The most rows a run's ``metrics.csv`` keeps: a longer run's updates are merged into this
#: many consecutive groups (see :func:`compact_metrics`), so a 12M-step run stays ~100 KB.
METRICS_ROWS = 400
#: Per-update columns that a merged row sums; the episode-level ones are weighted by the
#: episodes each update finished; the running ones (update, env_steps, episodes, lr, wall_s)
#: keep the group's last value; every other column is the group's mean.
_LAST = ("update", "env_steps", "episodes", "lr", "wall_s")
_PER_EPISODE = ("success_rate", "mean_return", "mean_length")


def compact_metrics(metrics: list[dict], rows: int = METRICS_ROWS) -> list[dict]:
    """At most ``rows`` rows of a learning curve: consecutive updates merged into groups of
    (nearly) equal size, each row saying how many it holds (``updates``). Cumulative columns
    keep the group's last value, per-episode ones are averaged over the episodes finished in
    the group (nan where none finished), losses are averaged over its updates."""
    if rows < 1:
        raise ValueError(f"rows must be >= 1, got {rows!r}")
    if len(metrics) <= rows:
        return [dict(m, updates=1) for m in metrics]
    edges = np.linspace(0, len(metrics), rows + 1).round().astype(int)
    out, prev_episodes = [], 0
    for lo, hi in itertools.pairwise(edges):
        group = metrics[lo:hi]
        row = {}
        finished = []
        for m in group:
            finished.append(max(int(m.get("episodes", 0)) - prev_episodes, 0))
            prev_episodes = int(m.get("episodes", prev_episodes))
        weight = np.asarray(finished, dtype=float)
        for key in group[-1]:
            values = np.asarray([m.get(key, np.nan) for m in group], dtype=float)
            if key in _LAST:
                row[key] = group[-1][key]
            elif key in _PER_EPISODE:
                ok = ~np.isnan(values) & (weight > 0)
                row[key] = (
                    float((values[ok] * weight[ok]).sum() / weight[ok].sum())
                    if ok.any()
                    else float("nan")
                )
            else:
                row[key] = float(np.nanmean(values)) if (~np.isnan(values)).any() else float("nan")
        row["updates"] = len(group)
        out.append(row)
    return out


def metrics_csv(metrics: list[dict]) -> str:
    """The learning curve as CSV text (compacted to at most :data:`METRICS_ROWS` rows),
    floats to 6 significant digits (plenty for curves, a third of the size)."""
    metrics = compact_metrics(metrics)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(metrics[0]))
    writer.writeheader()
    writer.writerows(
        {k: f"{v:.6g}" if isinstance(v, float) else v for k, v in row.items()} for row in metrics
    )
    return buf.getvalue()


def save_run(
    result: TrainResult, out_dir: Path, evaluation: dict | None = None, checkpoint: bool = True
) -> None:
    """Write ``config.json``, ``metrics.csv``, ``checkpoint.pt`` (unless ``checkpoint`` is
    False) and ``eval.json`` into ``out_dir``, each atomically."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json(out_dir / "config.json", result.config.to_dict())
    if result.metrics:
        atomic_write(out_dir / "metrics.csv", metrics_csv(result.metrics))
    if checkpoint:
        buf = io.BytesIO()
        torch.save(
            {"state_dict": result.agent.state_dict(), "config": result.config.to_dict()}, buf
        )
        atomic_write(out_dir / "checkpoint.pt", buf.getvalue())
    if evaluation is not None:
        write_json(out_dir / "eval.json", evaluation)


# ---------------------------------------------------------------------------- reading back
#: The columns every ``metrics.csv`` has (the learning curve's spine).
METRICS_COLUMNS = ("update", "env_steps", "episodes", "success_rate", "lr", "loss")


class RunFileError(ValueError):
    """A file of a run folder that is missing, empty, truncated or foreign; the message names
    the file and the problem in one line."""

    def __init__(self, path: Path, problem: str) -> None:
        self.path, self.problem = Path(path), problem
        super().__init__(f"{self.path}: {problem}")


class StaleRunError(RunFileError):
    """A whole, readable run folder that was made with other settings than the ones asked for
    (another budget, an older learner): not damage, but not this run either."""


def _first_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


def read_json(path: Path, keys: tuple[str, ...] = ()) -> dict:
    """The JSON object in ``path``, which must have ``keys`` (RunFileError otherwise)."""
    path = Path(path)
    if not path.is_file():
        raise RunFileError(path, "missing")
    text = path.read_text(errors="replace")
    if not text.strip():
        raise RunFileError(path, "empty")
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise RunFileError(path, f"not valid JSON (truncated or edited?): {err}") from None
    if not isinstance(value, dict):
        raise RunFileError(path, f"expected a JSON object, found a {type(value).__name__}")
    missing = [k for k in keys if k not in value]
    if missing:
        raise RunFileError(path, f"not a plancomm file of this kind: no {', '.join(missing)}")
    return value


def read_config(path: Path) -> Config:
    """The :class:`Config` in a ``config.json`` (RunFileError naming the file and the bad or
    unknown setting)."""
    data = read_json(path, ("model",))
    try:
        return Config.from_dict(data)
    except (TypeError, ValueError) as err:
        raise RunFileError(path, f"not a valid config: {_first_line(err)}") from None


def read_metrics(path: Path, final_env_steps: int | None = None):
    """The learning curve in a ``metrics.csv`` as a DataFrame, checked: the spine columns
    present, at least one row, ``env_steps`` increasing and, if given, ending at
    ``final_env_steps`` (the run's record says where it ended; RunFileError otherwise)."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise RunFileError(path, "missing")
    try:
        df = pd.read_csv(path)
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError) as err:
        raise RunFileError(path, f"not a readable CSV: {_first_line(err)}") from None
    missing = [c for c in METRICS_COLUMNS if c not in df.columns]
    if missing:
        raise RunFileError(path, f"not a learning curve: no column {', '.join(missing)}")
    steps = pd.to_numeric(df["env_steps"], errors="coerce")
    if df.empty or steps.isna().any() or not steps.is_monotonic_increasing:
        raise RunFileError(path, "truncated or edited: env_steps missing or not increasing")
    if final_env_steps is not None and int(steps.iloc[-1]) != int(final_env_steps):
        raise RunFileError(
            path,
            f"ends at {int(steps.iloc[-1])} env steps, the run's record "
            f"says {int(final_env_steps)} (truncated?)",
        )
    return df


def read_checkpoint(path: Path) -> tuple[TeamAgent, Config]:
    """The agent and config in a ``checkpoint.pt`` (``torch.load`` with ``weights_only=True``);
    RunFileError for a missing, truncated or foreign file, or tensors that do not fit the
    config."""
    path = Path(path)
    if not path.is_file():
        raise RunFileError(path, "missing")
    try:
        blob = torch.load(path, weights_only=True, map_location="cpu")
    except Exception as err:  # torch raises RuntimeError, UnpicklingError, EOFError, ...
        raise RunFileError(
            path, f"not a readable checkpoint (truncated or foreign): {_first_line(err)}"
        ) from None
    if not isinstance(blob, dict) or not {"state_dict", "config"} <= set(blob):
        raise RunFileError(path, "not a plancomm checkpoint: no state_dict and config")
    try:
        cfg = Config.from_dict(blob["config"])
    except (TypeError, ValueError) as err:
        raise RunFileError(path, f"its config is not valid: {_first_line(err)}") from None
    agent = make_agent(cfg)
    try:
        agent.load_state_dict(blob["state_dict"])
    except (RuntimeError, TypeError, AttributeError) as err:
        raise RunFileError(
            path, f"its tensors do not fit its config ({cfg.model}): {_first_line(err)}"
        ) from None
    return agent, cfg


def load_run(run_dir: Path) -> tuple[TeamAgent, Config]:
    """The agent and config saved in ``run_dir``, checked: the checkpoint loads and fits its
    config, and ``config.json``, where present, agrees with it (RunFileError otherwise). The
    agent is loaded onto the CPU and the config says so, wherever the run was trained (move
    both with ``agent.to(d)`` and ``dataclasses.replace(cfg, device=d)``)."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunFileError(run_dir, "no such run folder")
    agent, cfg = read_checkpoint(run_dir / "checkpoint.pt")
    if (run_dir / "config.json").exists() and read_config(run_dir / "config.json") != cfg:
        raise RunFileError(run_dir / "config.json", "disagrees with the config in checkpoint.pt")
    return agent, dataclasses.replace(cfg, device="cpu")


# ---------------------------------------------------------------------------- the results folder
#: Free space a sweep needs before it starts: a run folder is up to a few MB.
MIN_FREE_BYTES = 64 * 2**20
#: The results folder's lock (a :class:`filelock.FileLock`) and, beside it, its holder's details
#: (pid, host, start time) as JSON, kept while the lock is held.
LOCK_NAME = ".reproduce.lock"
HOLDER_NAME = LOCK_NAME + ".json"


def check_writable(root: Path) -> None:
    """Fail early, before any training: ``root`` can be created, written and has room (a
    ValueError naming the folder and the reason)."""
    root = Path(root)
    try:
        root.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=root, prefix=".write-test."):
            pass
    except OSError as err:
        raise ValueError(
            f"results folder {str(root)!r} is not writable: {err.strerror or err}"
        ) from None
    free = shutil.disk_usage(root).free
    if free < MIN_FREE_BYTES:
        raise ValueError(
            f"results folder {str(root)!r} has only {free / 2**20:.0f} MB free; a sweep needs "
            f"at least {MIN_FREE_BYTES / 2**20:.0f} MB"
        )


def _holder(path: Path) -> dict:
    try:
        value = json.loads(path.read_text())
        return value if isinstance(value, dict) else {}
    except (OSError, ValueError):
        return {}


@contextlib.contextmanager
def folder_lock(root: Path, wait: bool = False, report=print) -> Iterator[None]:
    """Hold ``root``'s lock while a sweep writes into it: a second sweep on the same folder
    waits (``wait``) or is a ValueError naming who holds it (pid, host, start time). The lock is
    an OS file lock (:class:`filelock.FileLock`: flock on Unix, msvcrt on Windows), released when
    its holder dies, so a lock left by a killed process is taken over (and ``report`` says so);
    who holds it is kept beside it, in :data:`HOLDER_NAME`."""
    import socket

    root = Path(root)
    details = root / HOLDER_NAME
    lock = filelock.FileLock(root / LOCK_NAME)
    try:
        lock.acquire(timeout=-1 if wait else 0)  # 0: one try
    except filelock.Timeout:
        who = _holder(details)
        raise ValueError(
            f"results folder {str(root)!r} is in use by another reproduce (pid "
            f"{who.get('pid', '?')} on {who.get('host', '?')}, started "
            f"{who.get('started', '?')}): wait for it (--wait) or choose another --out"
        ) from None
    try:
        stale = _holder(details)
        if stale.get("pid"):
            report(
                f"took over the lock of {root} left by pid {stale['pid']} (started "
                f"{stale.get('started', '?')}), which is no longer running"
            )
        me = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": time.strftime("%Y-%m-%d %H:%M:%S"),
        }
        write_json(details, me, indent=None)
        try:
            yield
        finally:  # a live holder's release, clean or by an error, leaves nothing to take over
            details.unlink(missing_ok=True)
    finally:
        lock.release()
