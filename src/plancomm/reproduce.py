"""One call reproduces the paper: run the registry resumably, then write ``summary.json`` and
``summary.md`` (and optionally the README's headline table). The command line and chapter 07
both call :func:`reproduce`; with ``train=False`` it only summarises the finished runs."""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from . import plans_rates
from .budgets import get_budget
from .experiments import (
    EXPERIMENTS,
    SETTINGS,
    experiments_for,
    registry,
    scripted_reference_table,
)
from .records import RunRecord
from .report_render import (
    PLANS_END,
    PLANS_START,
    headline_table,
    summary,
    update_readme,
    write_summary,
)
from .runcheck import check_run, prune_checkpoints
from .runio import check_writable, folder_lock
from .sweep import run_all


def default_experiments(plan, only: Sequence[str] | None = None) -> list[str]:
    """The experiments a sweep at ``plan`` trains: those behind ``only`` if given, else the
    budget's ``default_experiments`` (``quick``: what a class can watch in minutes), else all."""
    if only:
        return experiments_for(only)
    return list(plan.default_experiments or EXPERIMENTS)


#: What a summary at each budget below ``paper`` can and cannot show, said when it ends.
BUDGET_READING = {
    "smoke": "a smoke summary checks the machinery only: its numbers mean nothing",
    "quick": (
        "a quick summary shows the machinery end to end and what minutes can learn: LDC on the "
        "6 x 6 grids of Tables 1-4, and a protocol emerging on the forced 3 x 3 task; Table 5's "
        "10 x 10 and 15 x 15 runs have not taken off at this length, so their cells get no "
        "verdict. The findings of the book come from the committed paper-budget runs "
        "(data/results/paper: python -m plancomm reproduce --budget paper --no-train --out "
        "data/results/paper summarises them)"
    ),
}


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
    train: bool = True,
    report: Callable[[str], None] | None = None,
    summarise: bool = True,
) -> dict:
    """Train every unfinished run of the tables named in ``only`` (default: all), evaluate the
    scripted references when Table 5 is among them, write the summary files into ``out``
    (default ``runs/<budget>``) and, if ``readme`` is given, its headline table; returns the
    summary, which covers every finished run of the folder: the tables named and any other
    already there (the damaged or outdated runs of those named in ``skipped``). Finished runs
    are reused, so a killed call resumes where it stopped; damaged ones are moved aside and
    redone. The folder is checked writable before any training and locked
    while the sweep writes (a second sweep on it fails, or waits with ``wait``). ``executor``
    ``ray`` runs them as Ray tasks (at ``address``, else on a local Ray of ``jobs`` CPUs);
    ``device`` is where every run trains (a run's results do not depend on where it ran).
    With ``train=False`` nothing is trained, moved or deleted: the summary holds the finished
    runs that check whole and current, and every other run (missing, damaged, or made with
    other settings) is left out and named in one line to ``report`` (default ``print``).
    With ``summarise=False`` the runs are trained and nothing else is written (no summary, no
    README): a long sweep in the background leaves the files the chapters read alone, and
    ``reproduce --no-train`` summarises once it is done; the result is then only ``budget``
    and ``compute``."""
    from .config import check_device
    from .sweep import check_executor

    plan = get_budget(budget)
    check_executor(executor, address)  # here too: before the lock and any training
    check_device(device)
    chosen = default_experiments(plan, only)
    if seeds is not None and seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {seeds}")
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    if not summarise and (not train or readme is not None):
        raise ValueError(
            "summarise=False (--no-summary) trains and writes nothing else: it cannot go "
            "with train=False (--no-train) or a README to update (--update-readme)"
        )
    specs = registry(plan, chosen, seeds)
    if "plans" in chosen:
        from .plans_registry import plans_pending

        pending = plans_pending()
        if pending:
            (report or print)(
                f"plans: {len(pending)} (task, arm) pairs wait for their learning-rate search "
                f"(--only plans_tuning) and are not trained: "
                + ", ".join(f"{arm} on {task}" for task, arm in pending)
            )
    root = Path(out) if out is not None else Path("runs") / plan.name
    check_writable(root)
    with folder_lock(root, wait=wait):
        if not train:
            return _summarise(plan, specs, chosen, root, only, readme, report or print, seeds)
        return _sweep(
            plan,
            specs,
            chosen,
            root,
            jobs,
            progress,
            only,
            readme,
            {"executor": executor, "address": address, "device": device},
            seeds,
            summarise,
        )


def _others(plan, chosen, root: Path, seeds: int | None) -> tuple[list[dict], list[dict]]:
    """The finished runs of the experiments *not* in ``chosen`` under ``root`` (so that an
    ``--only`` call's summary still covers the whole folder), and those of their runs that are
    damaged or made with other settings; their missing runs are no one's concern here."""
    others = [name for name in EXPERIMENTS if name not in chosen]
    if not others:
        return [], []
    found, skipped = finished_runs(registry(plan, others, seeds), plan, root)
    return found, [s for s in skipped if s["state"] != MISSING]


def _sweep(
    plan,
    specs,
    chosen,
    root,
    jobs,
    progress,
    only,
    readme,
    how: dict,
    seeds: int | None = None,
    summarise: bool = True,
) -> dict:
    start = time.perf_counter()
    sweep = run_all(specs, plan, root, jobs=jobs, progress=progress, **how)
    prune_checkpoints(root, specs)
    compute = {
        "runs": len(specs),
        "jobs": jobs,
        "executor": how["executor"],
        "device": how["device"],
        "damaged_runs_redone": len(sweep.damaged),
        "superseded_runs_redone": len(sweep.superseded),
    }
    if not summarise:
        compute["this_call_wall_s"] = round(time.perf_counter() - start, 1)
        return {"budget": plan.name, "compute": compute}
    others, skipped = _others(plan, chosen, root, seeds)
    results = sweep.results + others
    return _write(
        plan,
        chosen,
        root,
        readme,
        results,
        sorted({r.spec.seed for r in results}),
        compute,
        start,
        skipped,
        f"--only {','.join(only)}" if only else "",
    )


#: Why a planned run is left out of a summary (``state`` of a skipped run).
MISSING, DAMAGED, STALE = "missing", "damaged", "made with other settings"


def finished_runs(specs, plan, root: Path) -> tuple[list[RunRecord], list[dict]]:
    """The records of the runs of ``specs`` under ``root`` that check whole and made with
    ``plan``'s settings (:func:`~plancomm.runcheck.check_run`), and every other run as
    ``{"run_id", "state", "reason"}`` (``state`` one of :data:`MISSING`, :data:`DAMAGED`,
    :data:`STALE`); reads only, nothing is moved or deleted."""
    from .runio import RunFileError, StaleRunError

    found, skipped = [], []
    for s in specs:
        try:
            result = check_run(root, s, plan)
        except StaleRunError as err:
            state, reason = STALE, f"{STALE} ({err.path.name}: {err.problem})"
        except RunFileError as err:
            state, reason = DAMAGED, f"{DAMAGED} ({err.path.name}: {err.problem})"
        else:
            if result is not None:
                found.append(result)
                continue
            state, reason = MISSING, f"{MISSING} (not finished)"
        skipped.append({"run_id": s.run_id, "state": state, "reason": reason})
    return found, skipped


def _summarise(
    plan, specs, chosen, root, only, readme, say: Callable[[str], None], seeds: int | None = None
) -> dict:
    start = time.perf_counter()
    found, skipped = finished_runs(specs, plan, root)
    others, other_skipped = _others(plan, chosen, root, seeds)
    found, skipped = found + others, skipped + other_skipped
    for s in skipped:
        say(f"left out {s['run_id']}: {s['reason']}")
    compute = {"runs": len(found), "runs_skipped": len(skipped), "trained": False}
    extra = " ".join(([f"--only {','.join(only)}"] if only else []) + ["--no-train"])
    return _write(
        plan,
        chosen,
        root,
        readme,
        found,
        sorted({r.spec.seed for r in found}),
        compute,
        start,
        skipped,
        extra,
    )


def _write(
    plan, chosen, root, readme, results, seeds, compute, start, skipped, extra_args: str
) -> dict:
    """The scripted references, the compute and the summary files of ``results``."""
    present = set(chosen) | {r.spec.experiment for r in results}
    needs_references = any(EXPERIMENTS[name].scripted_references for name in present)
    references = scripted_reference_table(plan) if needs_references else {}
    compute = {
        "wall_s": round(sum(r.wall_s for r in results), 1),
        "cost_s": round(sum(r.cost_s for r in results), 1),  # CPU time where a run kept it
        "this_call_wall_s": round(time.perf_counter() - start, 1),
        **compute,
        "cpu": f"{os.cpu_count()} cores, {platform.machine()} {platform.processor()}".strip(),
        "torch_threads_per_run": 1,
    }
    report = summary(results, plan.name, seeds, compute, references, skipped=skipped)
    write_summary(root, report, plan.name, extra_args)
    if readme is not None:
        update_readme(Path(readme), headline_table(report, beyond=False))
        plans_runs = [r for r in results if r.spec.experiment in ("plans", "plans_rates")]
        if plans_runs:  # the findings' one line on plans against percepts
            robust = plans_rates.answer_from_records(plans_runs)
            update_readme(
                Path(readme),
                plans_rates.verdicts_line(robust),
                (PLANS_START, PLANS_END),
                inline=True,
            )
        if any(r["table"] == "5" for r in report["rows"]):
            write_headline_figure(report, Path(readme).parent / HEADLINE_FIGURE)
    return report


#: The front page's figure, relative to the README (written with its table).
HEADLINE_FIGURE = Path("data/figures/headline.png")


def write_headline_figure(report: dict, path: Path) -> None:
    """The README's figure (:func:`plancomm.plots.plot_headline`) saved to ``path``
    atomically (a temporary file renamed), so a killed call never leaves half an image."""
    import matplotlib.pyplot as plt

    from .plots import plot_headline, set_style

    set_style()
    fig = plot_headline(report)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)


def _cost_key(spec) -> tuple:
    return spec.model, SETTINGS[spec.setting]["grid_size"], spec.scheme


def cost_per_step(records: Sequence[RunRecord]) -> dict[tuple, float]:
    """Measured single-thread seconds per environment step (a run's cost, evaluations
    included: :attr:`RunRecord.cost_s`, over its steps), the median per (model, grid size,
    scheme) and per model: the cost model that :func:`estimate` prices unfinished runs with."""
    rates: dict[tuple, list[float]] = {}
    for r in records:
        for key in (_cost_key(r.spec), (r.spec.model,)):
            rates.setdefault(key, []).append(r.cost_s / max(1, r.env_steps))
    return {key: float(np.median(v)) for key, v in rates.items()}


def committed_costs() -> dict[tuple, float]:
    """:func:`cost_per_step` of every committed paper-budget run (``data/results/paper``):
    what a fresh folder is priced with before any of its own runs has finished."""
    from .results import paper_results_dir

    plan = get_budget("paper")
    found, _ = finished_runs(registry(plan, None), plan, paper_results_dir())
    return cost_per_step(found)


def estimate(
    budget: str | None = "quick",
    only: Sequence[str] | None = None,
    seeds: int | None = None,
    out: Path | str | None = None,
    jobs: int = 1,
) -> dict:
    """The compute of a sweep: per experiment, the single-thread seconds its finished runs took
    (measured: :attr:`RunRecord.cost_s`) and an estimate for its unfinished ones at the cost per
    environment step (:func:`cost_per_step`) of the folder's own finished runs of the same
    model, grid size and scheme (else of the same model), else of the committed paper runs
    (:func:`committed_costs`; counted in ``priced_from_committed``), with the wall-clock at
    ``jobs`` processes. Short runs pay relatively more for their evaluations than the paper's,
    so an estimate from committed costs is a lower bound. Reads only."""
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    plan = get_budget(budget)
    chosen = default_experiments(plan, only)
    specs = registry(plan, chosen, seeds)
    root = Path(out) if out is not None else Path("runs") / plan.name
    found, _ = finished_runs(registry(plan, None, seeds), plan, root)
    own = cost_per_step(found)
    committed: dict[tuple, float] | None = None
    done = {r.run_id: r.cost_s for r in found}
    rows = {}
    for s in specs:
        row = rows.setdefault(
            s.experiment,
            {
                "runs": 0,
                "finished": 0,
                "measured_s": 0.0,
                "estimated_s": 0.0,
                "unknown": 0,
                "priced_from_committed": 0,
            },
        )
        row["runs"] += 1
        if s.run_id in done:
            row["finished"] += 1
            row["measured_s"] += done[s.run_id]
            continue
        rate = own.get(_cost_key(s)) or own.get((s.model,))
        if rate is None:
            committed = committed_costs() if committed is None else committed
            rate = committed.get(_cost_key(s)) or committed.get((s.model,))
            row["priced_from_committed"] += rate is not None
        if rate is not None:
            row["estimated_s"] += s.env_steps * rate
        else:
            row["unknown"] += 1
    keys = ("runs", "finished", "unknown", "priced_from_committed")
    total = {k: sum(r[k] for r in rows.values()) for k in keys}
    total["measured_s"] = sum(r["measured_s"] for r in rows.values())
    total["estimated_s"] = sum(r["estimated_s"] for r in rows.values())
    total["wall_s_at_jobs"] = (total["measured_s"] + total["estimated_s"]) / jobs
    return {"budget": plan.name, "jobs": jobs, "experiments": rows, "total": total}
