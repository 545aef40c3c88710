"""Reading a finished run back and judging it whole: its record under the spec it was made
with (:func:`load_result`), every file ``reproduce`` needs checked (:func:`check_run`), a
damaged or superseded folder moved aside, never deleted (:func:`set_aside`), and the weights
the registry does not keep pruned (:func:`prune_checkpoints`)."""

from __future__ import annotations

import dataclasses
import shutil
import time
from collections.abc import Iterable
from dataclasses import asdict
from pathlib import Path

from .budgets import Budget
from .experiments import EXPERIMENTS, PLAIN_CONDITIONS, RunSpec, keeps_checkpoint
from .names import talks
from .records import Condition, RunRecord, read


def prune_checkpoints(root: Path, specs: Iterable[RunSpec]) -> int:
    """Delete the weights of finished runs that :func:`keeps_checkpoint` does not keep (runs
    written before the rule existed kept all); returns how many were deleted."""
    removed = 0
    for s in specs:
        path = Path(root) / s.run_id / "checkpoint.pt"
        if not keeps_checkpoint(s) and path.is_file() and load_result(root, s) is not None:
            path.unlink()
            removed += 1
    return removed


def load_result(root: Path, spec: RunSpec) -> RunRecord | None:
    """The record (``result.json``, :func:`plancomm.records.read`) of ``spec``'s finished run
    under ``root``, or None if it has not finished (no folder: an interrupted run leaves only a
    temporary one); a folder without its record, a record that does not parse, or one that
    belongs to other settings (another budget's length) is a
    :class:`~plancomm.runio.RunFileError` naming the file."""
    from .runio import StaleRunError

    path = Path(root) / spec.run_id / "result.json"
    if not path.parent.exists():
        return None
    result = read(path)
    stored = result.spec
    if stored != spec:
        changed = [k for k, v in asdict(spec).items() if asdict(stored).get(k) != v]
        raise StaleRunError(
            path,
            "finished with other settings: "
            + ", ".join(f"{k} {asdict(stored)[k]!r} (wanted {asdict(spec)[k]!r})" for k in changed),
        )
    return result


def check_run(root: Path, spec: RunSpec, budget: Budget) -> RunRecord | None:
    """Every file ``reproduce`` needs of ``spec``'s run, checked: the record, the config (equal
    to the spec's), the learning curve (ending at the recorded step count), the evaluations the
    experiment asks for and, where kept, the checkpoint (loads and fits). Returns the record,
    None if the run has not finished, and raises RunFileError for the first damaged file."""
    from .runio import RunFileError, StaleRunError, read_checkpoint, read_config, read_metrics

    result = load_result(root, spec)
    if result is None:
        return None
    folder = Path(root) / spec.run_id
    experiment = EXPERIMENTS[spec.experiment]
    conditions = experiment.conditions if talks(spec.model) else PLAIN_CONDITIONS
    missing = [f"{m}/{a}" for m, a in conditions if Condition(m, a) not in result.evaluations]
    if missing:
        raise RunFileError(folder / "result.json", f"evaluations missing: {', '.join(missing)}")
    cfg, stored = spec.config(budget), read_config(folder / "config.json")
    stored = dataclasses.replace(stored, device=cfg.device)  # the same run on any device
    if stored != cfg:
        changed = [
            f"{k} {v!r} (wanted {getattr(cfg, k)!r})"
            for k, v in stored.to_dict().items()
            if getattr(cfg, k) != v
        ]
        raise StaleRunError(
            folder / "config.json", "made with other settings: " + ", ".join(changed)
        )
    read_metrics(folder / "metrics.csv", result.env_steps)
    if experiment.keep_checkpoint(spec):
        _, stored = read_checkpoint(folder / "checkpoint.pt")
        if dataclasses.replace(stored, device=cfg.device) != cfg:
            raise RunFileError(folder / "checkpoint.pt", "its config disagrees with the spec")
    return result


#: Where ``reproduce`` moves a run folder it must redo (kept, never deleted): damaged files
#: under ``ROOT/damaged/``, a whole run made with other settings under ``ROOT/superseded/``.
DAMAGED_DIR, SUPERSEDED_DIR = "damaged", "superseded"


def set_aside(root: Path, spec: RunSpec, problem: str, kind: str = DAMAGED_DIR) -> Path:
    """Move ``spec``'s run folder to ``ROOT/<kind>/<run_id>__<why>__<time>`` and return the
    new path; the name says which file was the problem and when it was found."""
    import re

    why = re.sub(r"[^A-Za-z0-9.]+", "-", problem)[:60].strip("-")
    stamp = time.strftime("%Y%m%dT%H%M%S")
    target = Path(root) / kind / f"{spec.run_id}__{why}__{stamp}"
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.move(str(Path(root) / spec.run_id), str(target))
    return target
