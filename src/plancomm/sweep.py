"""Running the registry's experiments resumably: one run trains one agent, evaluates it under
every condition of its experiment's record and writes its folder ``ROOT/<run_id>/``
atomically, so an interrupted sweep resumes by skipping finished folders and results never
depend on ``--jobs``. A finished run is checked when it is read (:func:`~plancomm.runcheck.check_run`); a damaged
or superseded one is moved aside, never deleted, and redone.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import shutil
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

from .budgets import Budget
from .experiments import EXPERIMENTS, PLAIN_CONDITIONS, RunSpec, records_channel
from .names import EVAL_MODE_FLAGS, talks
from .records import SCHEMA_VERSION, Condition, RunRecord, read
from .runcheck import DAMAGED_DIR, SUPERSEDED_DIR, check_run, load_result, set_aside


# region: run-one
def run_one(
    spec: RunSpec, budget: Budget, root: Path, progress: bool = False, device: str = "cpu"
) -> RunRecord:
    """Train and evaluate one run (on ``device``) and write its folder atomically; returns its
    record as written."""
    import torch

    from .a2c import train
    from .config import make_agent, seed_everything
    from .evaluation import evaluate
    from .runio import atomic_dir, save_run, write_json

    torch.set_num_threads(1)
    experiment = EXPERIMENTS[spec.experiment]
    cfg = spec.config(budget, device)
    evaluations = {}
    if experiment.evaluate_untrained:
        seed_everything(cfg.seed)
        evaluations[str(Condition("greedy", "init"))] = evaluate(
            make_agent(cfg), cfg, cfg.eval_episodes, greedy=True
        )
    start, cpu_start = time.perf_counter(), time.process_time()
    watch = None
    if experiment.solve_target is not None:
        from .solve import SolveWatch

        interval = max(spec.env_steps // SOLVE_CHECKS, 1)
        watch = SolveWatch(
            cfg,
            experiment.solve_target(spec),
            interval,
            max(budget.agent_eval_episodes // 4, 16),
            extend=experiment.stop_when_solved(spec),
        )
    result = train(cfg, progress=progress, agent=warm_start_agent(spec, root, cfg), on_update=watch)
    conditions = experiment.conditions if talks(spec.model) else PLAIN_CONDITIONS
    for mode, ablate in conditions:
        greedy, greedy_messages = EVAL_MODE_FLAGS[mode]
        evaluations[str(Condition(mode, ablate))] = evaluate(
            result.agent,
            cfg,
            cfg.eval_episodes,
            greedy=greedy,
            ablate=ablate,
            record_protocol=ablate == "none",
            greedy_messages=greedy_messages,
        )
    summary = {
        "schema": SCHEMA_VERSION,
        "spec": asdict(spec),
        "run_id": spec.run_id,
        "budget": budget.name,
        "train_wall_s": result.wall_s,
        "run_wall_s": time.perf_counter() - start,
        "run_cpu_s": time.process_time() - cpu_start,
        "env_steps": result.metrics[-1]["env_steps"],
        "evaluations": evaluations,
        "plateau": run_plateau(result.metrics),
    }
    if watch is not None:
        summary["solve"] = watch.record()
    limit = experiment.deadline(spec)
    if limit is not None:  # the same agent judged at a shorter time limit
        short = dataclasses.replace(cfg, max_cycles=limit)
        summary["deadline"] = {"max_cycles": limit} | {
            str(Condition(mode, ablate)): evaluate(
                result.agent,
                short,
                cfg.eval_episodes,
                greedy=EVAL_MODE_FLAGS[mode][0],
                ablate=ablate,
                greedy_messages=EVAL_MODE_FLAGS[mode][1],
            )["success_rate"]
            for mode, ablate in DEADLINE_CONDITIONS
            if talks(spec.model) or ablate == "none"
        }
    if records_channel(spec.experiment, spec.model):
        from .analysis.protocol import channel_episodes, channel_measures

        summary["channel"] = channel_measures(result.agent, cfg, channel_episodes(cfg))
    with atomic_dir(Path(root) / spec.run_id) as tmp:
        save_run(result, tmp, checkpoint=experiment.keep_checkpoint(spec))
        write_json(tmp / "result.json", summary)  # the record: spec, evaluations, compute
    return read(Path(root) / spec.run_id / "result.json")


# endregion


#: The evaluations of a run at its experiment's deadline (success rates only).
DEADLINE_CONDITIONS = (("greedy", "none"), ("sampled", "none"), ("greedy", "shuffle"))
#: Greedy-success checks over a run whose experiment watches for solving (one every 1/25 of
#: its step cap).
SOLVE_CHECKS = 25


def warm_start_agent(spec: RunSpec, root: Path, cfg):
    """The agent ``spec``'s run starts from: None (a fresh one) unless it warm-starts, then
    the weights of the finished run ``spec.warm_start`` under ``root``, checked to be the same
    model with the same message space (ValueError otherwise; RunFileError if that run's
    checkpoint is missing or damaged)."""
    if spec.warm_start is None:
        return None
    from .runio import load_run

    agent, source = load_run(Path(root) / spec.warm_start)
    mine = (cfg.model, cfg.message_range, cfg.message_count)
    theirs = (source.model, source.message_range, source.message_count)
    if mine != theirs:
        raise ValueError(
            f"warm start {spec.warm_start!r} is a {theirs} run: "
            f"{spec.run_id} needs the same model and message space {mine}"
        )
    return agent.to(cfg.device)


def run_plateau(metrics: list[dict]) -> dict:
    """The plateau check of one run's learning curve (:func:`plancomm.results.plateau`):
    training success in the tenth of the run ending at 80% and in the last tenth, their
    change, and whether the run has flattened (|change| < 2 points)."""
    import pandas as pd

    from .results import plateau

    curve = pd.DataFrame(metrics, columns=list(metrics[0])).assign(run_id="run")
    from .results import success_windows

    row = plateau(curve).iloc[0]
    early = success_windows(curve, (0.6,)).iloc[0]["success_at_0.6"]

    def num(x):
        return None if pd.isna(x) else round(float(x), 6)

    return {
        "success_before": num(row["success_before"]),
        "success_last": num(row["success_last"]),
        "change": num(row["change"]),
        "flattened": bool(row["flattened"]),
        "success_at_0.6": num(early),
    }


#: Microseconds of one CPU core per environment step, per model: the medians of the committed
#: paper-budget runs (``reproduce.committed_costs``), rounded. Only the order matters here.
MODEL_STEP_COST_US = {"nocomm": 21.0, "ldc": 34.0, "ic": 138.0}


def longest_first(specs: list[RunSpec]) -> list[RunSpec]:
    """``specs`` ordered by their expected cost (steps times the model's cost per step), the
    longest first, so that two processes do not end on one long run started last."""
    top = max(MODEL_STEP_COST_US.values())
    return sorted(specs, key=lambda s: -s.env_steps * MODEL_STEP_COST_US.get(s.model, top))


def waves(todo: list[RunSpec]) -> list[list[RunSpec]]:
    """``todo`` in waves that can run in parallel: a run that warm-starts from another run of
    ``todo`` waits for the wave after its source's (order kept within each wave)."""
    depth: dict[str, int] = {}
    pending = {s.run_id for s in todo}
    by_id = {s.run_id: s for s in todo}

    def level(s: RunSpec) -> int:
        if s.run_id not in depth:
            w = s.warm_start
            depth[s.run_id] = 0 if w is None or w not in pending else level(by_id[w]) + 1
        return depth[s.run_id]

    out: list[list[RunSpec]] = []
    for s in todo:
        k = level(s)
        while len(out) <= k:
            out.append([])
        out[k].append(s)
    return out


def _worker(args: tuple[RunSpec, Budget, str, str]) -> RunRecord:
    spec, budget, root, device = args
    return run_one(spec, budget, Path(root), device=device)


#: How :func:`run_all` runs the unfinished runs: ``jobs``, local processes (the default, no
#: extra dependency); ``ray``, Ray tasks on a local Ray or a cluster (``pip install -e .[ray]``).
EXECUTORS = ("jobs", "ray")


def check_executor(executor: str, address: str | None = None) -> None:
    """ValueError unless ``executor`` is one of :data:`EXECUTORS` and an ``address`` comes
    only with ``ray``."""
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}")
    if address is not None and executor != "ray":
        raise ValueError(f"address {address!r} is a Ray cluster's: it needs executor 'ray'")
    if executor == "ray":
        import importlib.util

        if importlib.util.find_spec("ray") is None:
            raise ValueError(
                "executor 'ray' needs Ray, the package's [ray] extra: "
                "python -m pip install -e '.[ray]' (or use executor 'jobs')"
            )


def _run_on_ray(
    todo: list[RunSpec],
    budget: Budget,
    root: Path,
    jobs: int,
    device: str,
    address: str | None,
    bar,
) -> None:
    """Each run of ``todo`` as a Ray task of one CPU; a local Ray of ``jobs`` CPUs is started
    (and stopped) when no ``address`` is given. The tasks write the same run folders, so
    ``root`` must be a folder every Ray node sees."""
    try:
        import ray
    except ImportError:
        raise ValueError(
            "executor 'ray' needs Ray, which is an extra: pip install -e '.[ray]'"
        ) from None
    started = not ray.is_initialized()
    if started:
        ray.init(
            address=address,
            num_cpus=None if address else jobs,
            include_dashboard=False,
            log_to_driver=False,
            configure_logging=False,
        )
    try:
        task = ray.remote(num_cpus=1)(_worker)
        pending = [task.remote((s, budget, str(root), device)) for s in todo]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            ray.get(done)  # a failed run raises here, as it does under --jobs
            bar.update(len(done))
    finally:
        if started:
            ray.shutdown()


@dataclass
class Sweep:
    """What :func:`run_all` did: every spec's record, in order, and the run folders it moved
    aside (and redid): damaged ones, and whole ones made with other settings."""

    results: list[RunRecord | None]
    damaged: list[Path]
    superseded: list[Path]


def run_all(
    specs: list[RunSpec],
    budget: Budget,
    root: Path,
    jobs: int = 1,
    progress: bool = True,
    report: Callable[[str], None] | None = None,
    executor: str = "jobs",
    address: str | None = None,
    device: str = "cpu",
) -> Sweep:
    """Run every unfinished spec (``jobs`` processes, one torch thread each, or Ray tasks with
    ``executor='ray'`` at ``address``; on ``device``) and return all records in the order of
    ``specs``. A finished run whose files are damaged (see
    :func:`check_run`) is moved aside under ``ROOT/damaged/`` and redone; ``report`` (default
    a progress-bar line) is told about each in one line; so is a whole run made with other
    settings (moved under ``ROOT/superseded/``)."""
    from tqdm import tqdm  # text bars: no widget state saved into the notebooks

    from .runio import RunFileError, StaleRunError

    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    check_executor(executor, address)
    root = Path(root)
    say = report or tqdm.write
    todo, moved = [], {DAMAGED_DIR: [], SUPERSEDED_DIR: []}
    for s in specs:
        try:
            if check_run(root, s, budget) is not None:
                continue
        except RunFileError as err:
            stale = isinstance(err, StaleRunError)
            kind = SUPERSEDED_DIR if stale else DAMAGED_DIR
            where = set_aside(root, s, f"{err.path.name} {err.problem}", kind)
            moved[kind].append(where)
            say(
                f"{'superseded' if stale else 'damaged'} run {s.run_id} ({err.path.name}: "
                f"{err.problem}): moved to {where}, redoing it"
            )
        todo.append(s)
    for s in todo:  # what a killed run left behind: its temporary folder
        final = root / s.run_id
        for stale in final.parent.glob(f".{final.name}.*"):
            shutil.rmtree(stale, ignore_errors=True)
    with tqdm(
        total=len(specs),
        initial=len(specs) - len(todo),
        desc="runs",
        unit="run",
        disable=not progress,
    ) as bar:
        for wave in waves(todo):  # a curriculum run after the run it starts from
            wave = longest_first(wave)
            if executor == "ray":
                _run_on_ray(wave, budget, root, jobs, device, address, bar)
            elif jobs == 1:
                for s in wave:
                    run_one(s, budget, root, device=device)
                    bar.update()
            else:
                ctx = multiprocessing.get_context("spawn")
                with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
                    for _ in pool.map(_worker, [(s, budget, str(root), device) for s in wave]):
                        bar.update()
    return Sweep([load_result(root, s) for s in specs], moved[DAMAGED_DIR], moved[SUPERSEDED_DIR])
