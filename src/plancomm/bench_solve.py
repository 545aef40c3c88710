"""Time to solve (``python -m plancomm bench --solve``): env steps and training seconds until
each model first reaches a greedy-success target; apart from :mod:`plancomm.bench` because it
trains to a target rather than timing a fixed loop."""

from __future__ import annotations

import os
import platform

import torch

# region: solve
#: Time to solve, the headline benchmark: each model on the task where the book's learner can
#: solve it (no-comm on Table 5's 10 x 10 vision 2 grid; the talking models on the forced-
#: communication control, with the 8-bit channel that made communication emerge there), all
#: under the corrected (rolling) learner.
SOLVE_TASKS: dict[str, tuple[str, dict]] = {
    "nocomm": ("10x10 PO vision 2", {}),
    "ldc": (
        "6x6 FO forced",
        {"message_range": 2, "message_count": 8, "channel": "dial", "channel_noise": 0.0},
    ),
    "ic": (
        "6x6 FO forced",
        {"message_range": 2, "message_count": 8, "channel": "dial", "channel_noise": 0.0},
    ),
}
SOLVE_TARGET = 0.95
"""Greedy success (greedy actions and messages) that counts as solved."""
#: ``bench --solve --solve-task forced-3x3``: the smallest forced task of the plans sweep (goal
#: i is agent i's, each sees only its teammate's goal, 20 steps), LDC and Intention
#: Communication with the straight-through channel at the sweep's bits and learning rates,
#: to 90% greedy success.
SOLVE_FORCED3_TARGET = 0.9
SOLVE_TASK_NAMES = ("default", "forced-3x3")


def solve_task(model: str, task: str = "default") -> tuple[str, dict, float]:
    """``(setting, config fields, target)`` of ``model`` on a ``bench --solve`` task."""
    if task not in SOLVE_TASK_NAMES:
        raise ValueError(f"task must be one of {', '.join(SOLVE_TASK_NAMES)}, got {task!r}")
    if task == "default":
        if model not in SOLVE_TASKS:
            raise ValueError(f"model must be one of {', '.join(SOLVE_TASKS)}, got {model!r}")
        return (*SOLVE_TASKS[model], SOLVE_TARGET)
    from .plans_registry import PLANS_ARMS, plans_learning_rates
    from .runspec import forced_setting

    if model not in ("ldc", "ic"):
        raise ValueError(f"the forced-3x3 task times the talking models ldc and ic, got {model!r}")
    lrs = plans_learning_rates()
    if ("forced", model) not in lrs:
        raise ValueError(
            f"the forced-3x3 task needs {model}'s learning rate from the plans "
            "search (reproduce --budget paper --only plans_tuning)"
        )
    _, (k, m), extra = PLANS_ARMS[model]
    fields = {"message_range": k, "message_count": m, "lr": lrs[("forced", model)], **dict(extra)}
    return forced_setting(3), fields, SOLVE_FORCED3_TARGET


SOLVE_EVAL_EPISODES = 1000


def time_to_solve(
    model: str,
    cap_env_steps: int,
    interval: int = 100_000,
    episodes: int = SOLVE_EVAL_EPISODES,
    seed: int = 0,
    device: str = "cpu",
    progress: bool = True,
    task: str = "default",
) -> dict:
    """Train ``model`` on its ``task`` (:func:`solve_task`: by default its :data:`SOLVE_TASKS`
    task), evaluating greedy success on ``episodes`` episodes every ``interval`` env steps,
    until it first reaches the task's target or ``cap_env_steps``. ``solve_wall_s`` is
    training time only (the evaluations are timed apart); both solve keys are None where the
    cap came first."""
    from .a2c import train
    from .config import Config
    from .experiments import SETTINGS
    from .solve import SolveWatch

    setting, extra, target = solve_task(model, task)
    for name, value in (
        ("cap_env_steps", cap_env_steps),
        ("interval", interval),
        ("episodes", episodes),
    ):
        if value < 1:
            raise ValueError(f"{name} must be >= 1, got {value!r}")
    cfg = Config(
        model=model,
        scheme="rolling",
        total_env_steps=cap_env_steps,
        seed=seed,
        device=device,
        **SETTINGS[setting],
        **extra,
    )
    watch = SolveWatch(cfg, target, interval, episodes, extend=1.0)
    train(cfg, progress=progress, on_update=watch)
    found = watch.record()
    return {
        "model": model,
        "setting": setting,
        "settings": extra,
        "target": target,
        "task": task,
        "solve_env_steps": found["solve_env_steps"],
        "solve_wall_s": found["solve_wall_s"],
        "cap_env_steps": cap_env_steps,
        "interval": interval,
        "eval_episodes": episodes,
        "eval_wall_s": round(found["eval_wall_s"], 1),
        "best_greedy_success": found["best_greedy_success"],
        "curve": [tuple(c) for c in found["curve"]],
    }


def run_solve(
    models: tuple[str, ...],
    cap_env_steps: int,
    interval: int = 100_000,
    seed: int = 0,
    device: str = "cpu",
    task: str = "default",
) -> dict:
    """:func:`time_to_solve` for each of ``models`` on ``task``, with the machine it ran on;
    the JSON line of ``bench --solve`` (keys ``solve_env_steps`` and ``solve_wall_s`` per
    model)."""
    torch.set_num_threads(1)
    runs = {
        m: time_to_solve(m, cap_env_steps, interval, seed=seed, device=device, task=task)
        for m in models
    }
    return {
        "solve_env_steps": {m: r["solve_env_steps"] for m, r in runs.items()},
        "solve_wall_s": {m: r["solve_wall_s"] for m, r in runs.items()},
        "solve": runs,
        "device": device,
        "cpu_count": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "torch_version": torch.__version__,
        "machine": platform.machine(),
        "python": platform.python_version(),
    }


def format_solve(result: dict) -> str:
    """``bench --solve``'s table: one line per model."""
    targets = sorted({r["target"] for r in result["solve"].values()})
    lines = [
        f"time to {' / '.join(f'{t:.0%}' for t in targets)} greedy success ({result['device']}, "
        f"{result['cpu_count']} cores, {result['torch_threads']} torch thread)"
    ]
    for model, r in result["solve"].items():
        where = f"{model:>6} on {r['setting']:<18}"
        if r["solve_env_steps"] is None:
            best = r["best_greedy_success"]
            lines.append(
                f"{where} not solved within {r['cap_env_steps']:,} env steps (best "
                f"greedy success {best:.1%})"
            )
        else:
            lines.append(
                f"{where} {r['solve_env_steps']:>10,} env steps, "
                f"{r['solve_wall_s']:7.1f} s of training"
            )
    return "\n".join(lines)


# endregion
