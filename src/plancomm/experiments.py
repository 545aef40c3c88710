"""The registry of the paper's experiments and a resumable runner for them.

Each experiment is a list of :class:`RunSpec` (one model x setting x scheme x seed). A run
trains one agent, evaluates it under every condition the tables need, and writes its folder
``ROOT/<run_id>/`` atomically (written under a temporary name, then renamed), so an
interrupted sweep resumes by skipping finished folders and results never depend on ``--jobs``.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import tempfile
import time
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

from .budgets import Budget

#: Settings of the two update schemes, the same for every model (see book chapter 02).
SCHEME_SETTINGS: dict[str, dict] = {
    "episode": {"num_envs": 16, "lr": 3e-3},
    "rolling": {"num_envs": 64, "rollout_steps": 20, "gae_lambda": 0.95, "lr": 1e-3},
}
SETTINGS: dict[str, dict] = {
    "6x6 FO": {"grid_size": 6, "vision_range": None},
    "6x6 PO vision 3": {"grid_size": 6, "vision_range": 3},
    "10x10 PO vision 2": {"grid_size": 10, "vision_range": 2},
    "15x15 PO vision 2": {"grid_size": 15, "vision_range": 2},
}
#: Table 6's grid: symbols per token K (message range 0..K-1) x tokens per step M.
CAPACITY_RANGES = (2, 3, 5, 10, 100)
CAPACITY_COUNTS = (1, 2, 4, 10)
EXPERIMENTS = ("baseline", "table3", "table4", "table5", "table6", "long", "tuning")
#: What ``reproduce`` runs without ``--only``: everything.
DEFAULT_EXPERIMENTS = EXPERIMENTS
#: A learning-rate probe for Table 5's episode scheme, the same for every model (one seed,
#: 10 x 10, the paper budget's length): the paper's lr_0 = 1e-3 beside the scheme's 3e-3
#: (Table 5's seed 0). A wider search did not fit this book's compute (see chapter 06).
TUNING_LRS: dict[str, tuple[float, ...]] = {"episode": (1e-3,)}
#: Table 5, the scaling showdown: every model on both partially observable large grids.
TABLE5_MODELS = ("nocomm", "ldc", "ic")
TABLE5_SETTINGS = ("10x10 PO vision 2", "15x15 PO vision 2")
#: Beyond Table 5: longer runs (``Budget.long_env_steps``) on the 10 x 10 grid under the
#: rolling scheme, every model with the paper's goal-order shuffle and no-comm and IC also
#: without it (agent i could then take goal i by convention).
LONG_RUNS = (
    ("nocomm", True), ("ldc", True), ("ic", True), ("nocomm", False), ("ic", False),
)  # fmt: skip
LONG_SEEDS = 1
#: Message spaces: LDC's single bit (Table 7) and Intention Communication's 8 x 8 symbols.
MESSAGE_SPACE = {"nocomm": (2, 1), "ldc": (2, 1), "ic": (8, 8)}
#: The capacity sweep runs under the rolling scheme only: 20 message spaces x seeds is the
#: largest sweep of the book, and the episode scheme does not train even the 1-bit model
#: within the sweep's budget (book chapter 04 shows the measurement behind this choice).
TABLE6_SCHEMES = ("rolling",)
#: (mode, ablation) pairs evaluated for every run that talks; no-comm runs need only "none".
EVAL_CONDITIONS = (
    ("sampled", "none"), ("greedy", "none"), ("sampled", "zero"), ("greedy", "zero"),
    ("sampled", "one"), ("sampled", "shuffle"), ("sampled", "random"),
)  # fmt: skip
#: Table 5's shorter list (its evaluations are 10-15x longer): the plain modes and the
#: shuffle ablation, which asks whether the messages carry anything about *this* episode.
TABLE5_CONDITIONS = (
    ("sampled", "none"), ("greedy", "none"), ("sampled", "shuffle"), ("greedy", "shuffle"),
)  # fmt: skip


@dataclass(frozen=True)
class RunSpec:
    """One training run of the registry."""

    experiment: str
    model: str
    setting: str
    scheme: str
    seed: int
    env_steps: int
    message_range: int = 2
    message_count: int = 1
    shuffle_goals: bool = True
    lr: float | None = None
    """None: the scheme's learning rate (``SCHEME_SETTINGS``); set by the tuning sweep."""

    @property
    def run_id(self) -> str:
        """A folder name unique to the run, e.g. ``table3/ldc_6x6-FO_rolling_K2M1/seed0``."""
        setting = self.setting.replace(" ", "-")
        msg = f"_K{self.message_range}M{self.message_count}" if self.model == "ldc" else ""
        order = "" if self.shuffle_goals else "_fixed-order"
        lr = "" if self.lr is None else f"_lr{self.lr:g}"
        name = f"{self.model}_{setting}_{self.scheme}{msg}{order}{lr}"
        return f"{self.experiment}/{name}/seed{self.seed}"

    def config(self, budget: Budget):
        """The training :class:`~plancomm.train.Config` of this run."""
        from .train import Config

        scheme = dict(SCHEME_SETTINGS[self.scheme])
        if self.lr is not None:
            scheme["lr"] = self.lr
        return Config(
            model=self.model,
            scheme=self.scheme,
            total_env_steps=self.env_steps,
            message_range=self.message_range,
            message_count=self.message_count,
            seed=self.seed,
            shuffle_goals=self.shuffle_goals,
            eval_episodes=budget.agent_eval_episodes,
            **SETTINGS[self.setting],
            **scheme,
        )


#: What ``reproduce --only`` accepts: the paper's tables (Tables 1-2 come from Table 3's runs)
#: and the no-communication baseline of the 6 x 6 chapters.
TABLE_EXPERIMENTS = {
    "table1": "table3", "table2": "table3", "table3": "table3", "table4": "table4",
    "table5": "table5", "table6": "table6", "baseline": "baseline", "long": "long",
    "tuning": "tuning",
}  # fmt: skip


def experiments_for(names: Iterable[str]) -> list[str]:
    """The experiments behind table names such as ``table1`` or ``table5`` (ValueError for an
    unknown name, listing the known ones)."""
    names = list(names)
    unknown = [n for n in names if n not in TABLE_EXPERIMENTS]
    if unknown:
        raise ValueError(f"unknown tables {unknown}: choose from {', '.join(TABLE_EXPERIMENTS)}")
    return sorted({TABLE_EXPERIMENTS[n] for n in names}, key=EXPERIMENTS.index)


def registry(budget: Budget, only: Iterable[str] | None = None, seeds: int | None = None):
    """Every run of the experiments named in ``only`` (default all) at ``budget``; table
    names (``table1`` ... ``table6``) are accepted too."""
    chosen = list(only) if only is not None else list(DEFAULT_EXPERIMENTS)
    chosen = [TABLE_EXPERIMENTS.get(e, e) for e in chosen]
    unknown = [e for e in chosen if e not in EXPERIMENTS]
    if unknown:
        raise ValueError(
            f"unknown experiments {unknown}: choose from {', '.join(TABLE_EXPERIMENTS)}"
        )
    n_seeds = budget.seeds if seeds is None else seeds
    if n_seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {n_seeds}")
    specs: list[RunSpec] = []
    steps = budget.train_env_steps(6)
    for experiment in EXPERIMENTS:  # registry order: experiment, scheme, seed
        if experiment not in chosen:
            continue
        if experiment == "table5":
            specs += _table5(budget, n_seeds)
            continue
        if experiment == "tuning":
            specs += _tuning(budget)
            continue
        if experiment == "long":
            specs += _long(budget)
            continue
        schemes = TABLE6_SCHEMES if experiment == "table6" else tuple(SCHEME_SETTINGS)
        for scheme in schemes:
            for seed in range(n_seeds):
                if experiment == "baseline":
                    for setting in ("6x6 FO", "6x6 PO vision 3"):
                        specs.append(RunSpec("baseline", "nocomm", setting, scheme, seed, steps))
                elif experiment == "table3":
                    specs.append(RunSpec("table3", "ldc", "6x6 FO", scheme, seed, steps))
                elif experiment == "table4":
                    specs.append(RunSpec("table4", "ldc", "6x6 PO vision 3", scheme, seed, steps))
                else:
                    for k in CAPACITY_RANGES:
                        for m in CAPACITY_COUNTS:
                            specs.append(
                                RunSpec(
                                    "table6", "ldc", "6x6 FO", scheme, seed,
                                    budget.capacity_env_steps, k, m,
                                )
                            )  # fmt: skip
    return specs


def _table5(budget: Budget, n_seeds: int) -> list[RunSpec]:
    """Table 5: the three models on both large grids under both schemes, with the paper's
    goal-order shuffle."""
    specs = []
    for scheme in SCHEME_SETTINGS:
        for seed in range(n_seeds):
            for setting in TABLE5_SETTINGS:
                for model in TABLE5_MODELS:
                    k, m = MESSAGE_SPACE[model]
                    steps = budget.train_env_steps(SETTINGS[setting]["grid_size"])
                    specs.append(RunSpec("table5", model, setting, scheme, seed, steps, k, m))
    return specs


def _long(budget: Budget) -> list[RunSpec]:
    """The long runs: rolling scheme, 10 x 10, ``Budget.long_env_steps`` each."""
    setting = TABLE5_SETTINGS[0]
    specs = []
    for seed in range(LONG_SEEDS):
        for model, shuffle in LONG_RUNS:
            k, m = MESSAGE_SPACE[model]
            specs.append(RunSpec("long", model, setting, "rolling", seed, budget.long_env_steps,
                                 k, m, shuffle))  # fmt: skip
    return specs


def _tuning(budget: Budget) -> list[RunSpec]:
    """The learning-rate sweep: every model, both schemes, 10 x 10, seed 0 (one seed: a
    search, not a result)."""
    setting = TABLE5_SETTINGS[0]
    steps = budget.train_env_steps(SETTINGS[setting]["grid_size"])
    specs = []
    for scheme, lrs in TUNING_LRS.items():
        for lr in lrs:
            for model in TABLE5_MODELS:
                k, m = MESSAGE_SPACE[model]
                specs.append(RunSpec("tuning", model, setting, scheme, 0, steps, k, m, True, lr))
    return specs


def keeps_checkpoint(spec: RunSpec) -> bool:
    """Which runs keep their weights: every Table 3-4 run (chapter 03 reads their protocols)
    and seed 0 of every other group (the figures of chapters 05-06); the rest keep only their
    curves and evaluations, so the committed results stay small."""
    return spec.experiment in ("table3", "table4") or (
        spec.seed == 0 and spec.experiment != "tuning"
    )


def prune_checkpoints(root: Path, specs: Iterable[RunSpec]) -> int:
    """Delete the weights of finished runs that :func:`keeps_checkpoint` does not keep (runs
    written before the rule existed kept all); returns how many were deleted."""
    removed = 0
    for spec in specs:
        path = Path(root) / spec.run_id / "checkpoint.pt"
        if not keeps_checkpoint(spec) and path.is_file() and load_result(root, spec) is not None:
            path.unlink()
            removed += 1
    return removed


def scripted_reference_table(budget: Budget, seed: int = 0) -> dict[str, dict]:
    """Table 5's floor and ceiling: the scripted no-communication and perfect-communication
    policies (and the all-seeing oracle) on both large grids, ``budget.eval_episodes`` each."""
    from .env.core import GridConfig
    from .scripted import scripted_references

    out = {}
    for setting in TABLE5_SETTINGS:
        config = GridConfig(**SETTINGS[setting])
        out[setting] = scripted_references(config, budget.eval_episodes, seed=seed)
    return out


def run_one(spec: RunSpec, budget: Budget, root: Path, progress: bool = False) -> dict:
    """Train and evaluate one run and write its folder atomically; returns its result."""
    import torch

    from .train import evaluate, save_run, train

    torch.set_num_threads(1)
    cfg = spec.config(budget)
    init_eval = None
    if spec.experiment == "table6":  # the untrained policy's level, for the >1% criterion
        from .train import make_agent, seed_everything

        seed_everything(cfg.seed)
        init_eval = evaluate(make_agent(cfg), cfg, cfg.eval_episodes, greedy=True)
    start = time.perf_counter()
    result = train(cfg, progress=progress)
    talks = spec.model != "nocomm"
    plain = (("sampled", "none"), ("greedy", "none"))
    conditions = EVAL_CONDITIONS if talks and spec.experiment != "table6" else plain
    if talks and spec.experiment in ("table5", "long", "tuning"):
        conditions = TABLE5_CONDITIONS
    evaluations = {}
    for mode, ablate in conditions:
        evaluations[f"{mode}/{ablate}"] = evaluate(
            result.agent, cfg, cfg.eval_episodes, greedy=mode == "greedy", ablate=ablate,
            record_protocol=talks and ablate == "none",
        )  # fmt: skip
    if init_eval is not None:
        evaluations["greedy/init"] = init_eval
    summary = {
        "spec": asdict(spec),
        "run_id": spec.run_id,
        "budget": budget.name,
        "train_wall_s": result.wall_s,
        "run_wall_s": time.perf_counter() - start,
        "env_steps": result.metrics[-1]["env_steps"],
        "evaluations": evaluations,
    }
    final = root / spec.run_id
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=final.parent, prefix=f".{final.name}."))
    save_run(result, tmp, evaluations, checkpoint=keeps_checkpoint(spec))
    (tmp / "result.json").write_text(json.dumps(summary, indent=2))
    if final.exists():  # a stale folder without result.json from an interrupted run
        shutil.rmtree(final)
    os.replace(tmp, final)
    return summary


def load_result(root: Path, spec: RunSpec) -> dict | None:
    """The result of ``spec`` under ``root``, or None if it has not finished (or finished
    with other settings, e.g. another budget's length: then it is redone)."""
    path = root / spec.run_id / "result.json"
    if not path.is_file():
        return None
    result = json.loads(path.read_text())
    try:  # fields added later take their defaults, so older finished runs still count
        stored = RunSpec(**result.get("spec", {}))
    except TypeError:
        return None
    return result if stored == spec else None


def _worker(args: tuple[RunSpec, Budget, str]) -> dict:
    spec, budget, root = args
    return run_one(spec, budget, Path(root))


def run_all(
    specs: list[RunSpec], budget: Budget, root: Path, jobs: int = 1, progress: bool = True
) -> list[dict]:
    """Run every unfinished spec (``jobs`` processes, one torch thread each) and return all
    results in the order of ``specs``."""
    from tqdm import tqdm  # text bars: no widget state saved into the notebooks

    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    root = Path(root)
    todo = [s for s in specs if load_result(root, s) is None]
    for spec in todo:  # what a killed run left behind: its temporary folder
        final = root / spec.run_id
        for stale in final.parent.glob(f".{final.name}.*"):
            shutil.rmtree(stale, ignore_errors=True)
    bar = tqdm(total=len(specs), initial=len(specs) - len(todo), desc="runs", unit="run",
               disable=not progress)  # fmt: skip
    if jobs == 1:
        for spec in todo:
            run_one(spec, budget, root)
            bar.update()
    elif todo:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            for _ in pool.map(_worker, [(s, budget, str(root)) for s in todo]):
                bar.update()
    bar.close()
    return [load_result(root, s) for s in specs]
