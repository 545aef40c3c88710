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
EXPERIMENTS = ("baseline", "table3", "table4", "table6")
#: The capacity sweep runs under the rolling scheme only: 20 message spaces x seeds is the
#: largest sweep of the book, and the episode scheme does not train even the 1-bit model
#: within the sweep's budget (book chapter 04 shows the measurement behind this choice).
TABLE6_SCHEMES = ("rolling",)
#: (mode, ablation) pairs evaluated for every run that talks; no-comm runs need only "none".
EVAL_CONDITIONS = (
    ("sampled", "none"), ("greedy", "none"), ("sampled", "zero"), ("greedy", "zero"),
    ("sampled", "one"), ("sampled", "shuffle"), ("sampled", "random"),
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

    @property
    def run_id(self) -> str:
        """A folder name unique to the run, e.g. ``table3/ldc_6x6-FO_rolling_K2M1/seed0``."""
        setting = self.setting.replace(" ", "-")
        msg = f"_K{self.message_range}M{self.message_count}" if self.model == "ldc" else ""
        return f"{self.experiment}/{self.model}_{setting}_{self.scheme}{msg}/seed{self.seed}"

    def config(self, budget: Budget):
        """The training :class:`~plancomm.train.Config` of this run."""
        from .train import Config

        return Config(
            model=self.model,
            scheme=self.scheme,
            total_env_steps=self.env_steps,
            message_range=self.message_range,
            message_count=self.message_count,
            seed=self.seed,
            eval_episodes=budget.agent_eval_episodes,
            **SETTINGS[self.setting],
            **SCHEME_SETTINGS[self.scheme],
        )


def registry(budget: Budget, only: Iterable[str] | None = None, seeds: int | None = None):
    """Every run of the experiments named in ``only`` (default all) at ``budget``."""
    chosen = list(only) if only is not None else list(EXPERIMENTS)
    unknown = [e for e in chosen if e not in EXPERIMENTS]
    if unknown:
        raise ValueError(f"unknown experiments {unknown}: choose from {', '.join(EXPERIMENTS)}")
    n_seeds = budget.seeds if seeds is None else seeds
    if n_seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {n_seeds}")
    specs: list[RunSpec] = []
    steps = budget.train_env_steps(6)
    for experiment in EXPERIMENTS:  # registry order: experiment, scheme, seed
        if experiment not in chosen:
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
    result = train(cfg, progress=progress)
    talks = spec.model != "nocomm"
    plain = (("sampled", "none"), ("greedy", "none"))
    conditions = EVAL_CONDITIONS if talks and spec.experiment != "table6" else plain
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
        "env_steps": result.metrics[-1]["env_steps"],
        "evaluations": evaluations,
    }
    final = root / spec.run_id
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=final.parent, prefix=f".{final.name}."))
    save_run(result, tmp, evaluations)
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
    return result if result.get("spec") == asdict(spec) else None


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
