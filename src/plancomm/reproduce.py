"""One call reproduces the paper: run the registry resumably, then write ``summary.json`` and
``summary.md`` (and optionally the README's headline table). The command line and chapter 07
both call :func:`reproduce`."""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Sequence
from pathlib import Path

from .budgets import get_budget
from .experiments import EXPERIMENTS, experiments_for, registry, scripted_reference_table
from .report import headline_table, summary, update_readme, write_summary
from .runio import check_writable, folder_lock
from .sweep import prune_checkpoints, run_all


def reproduce(
    budget: str | None = "quick",
    only: Sequence[str] | None = None,
    seeds: int | None = None,
    jobs: int = 1,
    out: Path | str | None = None,
    readme: Path | None = None,
    progress: bool = True,
    wait: bool = False,
    executor: str = "jobs",
    address: str | None = None,
    device: str = "cpu",
) -> dict:
    """Train every unfinished run of the tables named in ``only`` (default: all), evaluate the
    scripted references when Table 5 is among them, write the summary files into ``out``
    (default ``runs/<budget>``) and, if ``readme`` is given, its headline table; returns the
    summary. Finished runs are reused, so a killed call resumes where it stopped; damaged ones
    are moved aside and redone. The folder is checked writable before any training and locked
    while the sweep writes (a second sweep on it fails, or waits with ``wait``). ``executor``
    ``ray`` runs them as Ray tasks (at ``address``, else on a local Ray of ``jobs`` CPUs);
    ``device`` is where every run trains (a run's results do not depend on where it ran)."""
    from .config import check_device
    from .sweep import EXECUTORS

    plan = get_budget(budget)
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}")
    if address is not None and executor != "ray":
        raise ValueError(f"address {address!r} is a Ray cluster's: it needs executor 'ray'")
    check_device(device)
    chosen = experiments_for(only) if only else list(EXPERIMENTS)
    if seeds is not None and seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {seeds}")
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    specs = registry(plan, chosen, seeds)
    root = Path(out) if out is not None else Path("runs") / plan.name
    check_writable(root)
    with folder_lock(root, wait=wait):
        return _sweep(plan, specs, chosen, root, jobs, progress, only, readme,
                      {"executor": executor, "address": address, "device": device})


def _sweep(plan, specs, chosen, root, jobs, progress, only, readme, how: dict) -> dict:
    start = time.perf_counter()
    sweep = run_all(specs, plan, root, jobs=jobs, progress=progress, **how)
    results = sweep.results
    prune_checkpoints(root, specs)
    needs_references = any(EXPERIMENTS[name].scripted_references for name in chosen)
    references = scripted_reference_table(plan) if needs_references else {}
    compute = {
        "wall_s": round(sum(r.get("run_wall_s", r["train_wall_s"]) for r in results), 1),
        "this_call_wall_s": round(time.perf_counter() - start, 1),
        "runs": len(specs),
        "jobs": jobs,
        "executor": how["executor"],
        "device": how["device"],
        "cpu": f"{os.cpu_count()} cores, {platform.machine()} {platform.processor()}".strip(),
        "torch_threads_per_run": 1,
        "damaged_runs_redone": len(sweep.damaged),
        "superseded_runs_redone": len(sweep.superseded),
    }
    report = summary(results, plan.name, sorted({s.seed for s in specs}), compute, references)
    write_summary(root, report, plan.name, f"--only {','.join(only)}" if only else "")
    if readme is not None:
        update_readme(Path(readme), headline_table(report))
    return report
