"""The plans-versus-percepts sweep read back: one tidy row per run, one per cell (task, grid,
arm), and the comparison that answers the paper's question for each task and grid.

The question (the paper's title): does communicating a plan (Intention Communication, IC)
scale where communicating a percept (LDC) does not? Two tasks make talking necessary: on
*forced* the helpful message is a percept (the teammate's goal, which only the speaker sees);
on *intention* it is a plan (which goal I take). Both arms send the same 6 bits a step through
the straight-through channel, tuned by the same search. The sentences that say what these tables
show are :mod:`plancomm.plans_text`'s."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from .experiments import (
    SETTINGS,
    plans_arm,
    plans_task,
)
from .judgement import NOT_TAKEN_OFF, cell_label
from .records import RunRecord
from .report_runs import plateau_labels
from .results import channel_columns
from .stats import difference_ci, mean_ci

#: Seeds per cell at the paper budget: a cell with fewer is "incomplete".
PLANS_SEEDS = 5
#: What each arm is, in the book's words.
ARM_NAMES = {
    "nocomm": "no communication",
    "ldc": "LDC: percepts, straight-through bits",
    "ic": "IC: plans, straight-through bits",
    "ic-h1": "IC with a one-step plan",
    "ldc-dial": "LDC, DIAL channel (sigma 2)",
    "ic-dial": "IC, DIAL channel (sigma 2)",
}
#: The two arms whose comparison answers the question, and the main arms (the silent floor
#: too), each named after its model so that figures give it the model's colour.
PERCEPT_ARM, PLAN_ARM = "ldc", "ic"
MAIN_ARMS = ("nocomm", "ldc", "ic")
#: A difference whose interval lies within +-EQUAL_POINTS points is "no difference".
EQUAL_POINTS = 5.0


def _rate(r: RunRecord, mode: str, ablate: str = "none") -> float:
    return r.success(mode, ablate) if r.has(mode, ablate) else float("nan")


def random_levels(episodes: int = 2000, seed: int = 0) -> dict[str, float]:
    """The random policy's success on every setting of the sweep, at its training time limit
    (what a run's training curve must leave to have taken off), over ``episodes`` layouts."""
    from .env.core import GridConfig
    from .experiments import PLANS_FORCED, PLANS_INTENTION, forced_setting, intention_setting
    from .scripted import random_reference

    settings = [forced_setting(x) for x in sorted(PLANS_FORCED)]
    settings += [intention_setting(x) for x in sorted(PLANS_INTENTION)]
    return {
        st: random_reference(GridConfig(**SETTINGS[st]), episodes, seed)["success_rate"]
        for st in settings
    }


def runs_frame(
    records: Sequence[RunRecord], random_level: Mapping[str, float] | None = None
) -> pd.DataFrame:
    """One row per finished plans run (its ``result.json`` record): task, grid side, arm,
    seed, learning rate, step cap and steps trained, steps to :data:`PLANS_SOLVED` greedy
    success (NaN if never), final greedy and sampled success, greedy success with another
    episode's messages and the drop it costs (points), the channel's measures (mean speaker
    bits, the held-out decoder's accuracy and the majority answer's, saturation, listening), on the intention task greedy success at its deadline, and,
    given the random policy's success per setting (:func:`random_levels`), the training
    curve's label (converged, not converged, not taken off; None without it or without the
    run's plateau check)."""
    rows = []
    for r in records:
        sp = r.spec
        if sp.experiment not in ("plans", "plans_tuning", "plans_rates"):
            continue
        known = random_level is not None and sp.setting in random_level and r.plateau
        curve = plateau_labels([r], random_level[sp.setting])[0] if known else None
        solve = r.solve or {}
        greedy, shuffled = _rate(r, "greedy"), _rate(r, "greedy", "shuffle")
        rows.append(
            {
                "experiment": sp.experiment,
                "task": plans_task(sp.setting),
                "grid": SETTINGS[sp.setting]["grid_size"],
                "setting": sp.setting,
                "arm": plans_arm(sp),
                "seed": sp.seed,
                "lr": sp.lr,
                "cap": sp.env_steps,
                "trained_steps": r.env_steps,
                "solve_steps": solve.get("solve_env_steps") or float("nan"),
                "greedy": greedy,
                "sampled": _rate(r, "sampled"),
                "greedy_shuffled": shuffled,
                "shuffle_drop_points": 100 * (greedy - shuffled),
                **channel_columns(r),
                "deadline": float("nan") if r.deadline_cycles is None else r.deadline_cycles,
                "deadline_greedy": r.at_deadline("greedy"),
                "deadline_shuffled": r.at_deadline("greedy", "shuffle"),
                "curve": curve,
            }
        )
    return pd.DataFrame(rows)


def score_column(task: str) -> str:
    """The success that decides a task: greedy success at the deadline on the intention task
    (it trains with a loose time limit and is judged at X - 1 steps), greedy success on
    forced."""
    if task not in ("forced", "intention"):
        raise ValueError(f"task must be 'forced' or 'intention', got {task!r}")
    return "deadline_greedy" if task == "intention" else "greedy"


def _cell_curve(runs: pd.DataFrame) -> str | None:
    """:func:`plancomm.judgement.cell_label` of the runs' curve labels; None where there are no
    runs, no labels, or a seed without one."""
    curves = runs["curve"] if "curve" in runs else pd.Series(dtype=object)
    return cell_label(curves) if len(curves) and curves.notna().all() else None


def cells_frame(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (task, grid, arm): seeds finished (and whether the cell is complete), the
    deciding success (:func:`score_column`) as mean [95% t-interval] in points, seeds that
    solved, the median steps to solve among them, and the cell's curve label
    (:func:`plancomm.judgement.cell_label` of its seeds'; None where a seed has none)."""
    rows = []
    for (task, grid, arm), g in runs.groupby(["task", "grid", "arm"], sort=True):
        score = 100 * g[score_column(task)].to_numpy(dtype=float)
        ci = mean_ci(score)
        solved = g["solve_steps"].notna()
        rows.append(
            {
                "task": task,
                "grid": int(grid),
                "arm": arm,
                "seeds": len(g),
                "complete": len(g) >= PLANS_SEEDS,
                "score": ci.estimate,
                "score_low": max(0.0, ci.low),  # a rate's interval stays within 0-100%
                "score_high": min(100.0, ci.high),
                "solved": int(solved.sum()),
                "median_solve_steps": float(g.loc[solved, "solve_steps"].median())
                if solved.any()
                else float("nan"),
                "shuffle_drop_points": float(g["shuffle_drop_points"].mean()),
                "speaker_bits": float(g["speaker_bits"].mean()),
                "decoded": float(g["decoded"].mean()),
                "decoded_majority": float(g["decoded_majority"].mean()),
                "saturation": float(g["saturation"].mean()),
                "curve": _cell_curve(g),
            }
        )
    return pd.DataFrame(rows)


#: The verdict of a cell whose arms lack some of their seeds.
NOT_MEASURED = "not measured"
#: The verdict of a cell where no seed of either arm left the random level.
NEITHER_TOOK_OFF = "neither took off"


def compare(
    plan_scores: Sequence[float],
    percept_scores: Sequence[float],
    equal: float = EQUAL_POINTS,
    names: tuple[str, str] = ("plans ahead", "percepts ahead"),
) -> dict:
    """Plans against percepts on one cell, from per-seed scores in points: the difference of
    means with Welch's 95% interval (kept within +-100 points) and a verdict: ``names``
    ("plans ahead" / "percepts ahead") when the interval excludes 0, "no difference" when it
    lies within +-``equal`` points, else "undecided"; :data:`NOT_MEASURED` (``measured``
    False) while either arm has fewer than :data:`PLANS_SEEDS` seeds."""
    a, b = np.asarray(plan_scores, dtype=float), np.asarray(percept_scores, dtype=float)
    if a.size < PLANS_SEEDS or b.size < PLANS_SEEDS:
        return {
            "difference": float("nan"),
            "low": float("nan"),
            "high": float("nan"),
            "verdict": NOT_MEASURED,
            "measured": False,
        }
    d = difference_ci(a, b)
    if d.low > 0:
        verdict = names[0]
    elif d.high < 0:
        verdict = names[1]
    elif -equal <= d.low and d.high <= equal:
        verdict = "no difference"
    else:
        verdict = "undecided"
    return {
        "difference": d.estimate,
        "low": max(-100.0, d.low),  # two rates differ by at most 100 points
        "high": min(100.0, d.high),
        "verdict": verdict,
        "measured": True,
    }


def _compare_arms(
    cell: pd.DataFrame,
    col: str,
    arm: str,
    other: str,
    names: tuple[str, str] = ("plans ahead", "percepts ahead"),
) -> tuple[np.ndarray, np.ndarray, list[str | None], dict]:
    """``arm`` against ``other`` on one cell's runs by score ``col``, in points: both arms'
    scores, their curve labels and :func:`compare`'s result, which is :data:`NEITHER_TOOK_OFF`
    where neither arm's seeds left the random level (two curves that never started answer
    nothing, whatever the difference)."""
    a, b = (100 * cell.loc[cell["arm"] == x, col].to_numpy(dtype=float) for x in (arm, other))
    out = compare(a, b, names=names)
    curves = [_cell_curve(cell[cell["arm"] == x]) for x in (arm, other)]
    if out["measured"] and curves == [NOT_TAKEN_OFF] * 2:
        out["verdict"] = NEITHER_TOOK_OFF
    return a, b, curves, out


def answer(runs: pd.DataFrame, grids: dict[str, Sequence[int]]) -> pd.DataFrame:
    """The question answered per task and grid of ``grids`` (task -> grid sides): IC's
    deciding success minus LDC's (:func:`compare`), with each arm's mean, seeds and curve
    label (:func:`cells_frame`'s; None where ``runs`` has none). A cell where neither arm's
    seeds took off from the random level is :data:`NEITHER_TOOK_OFF`, whatever the difference:
    it answers nothing."""
    rows = []
    for task, sides in grids.items():
        for grid in sides:
            cell = runs[(runs["task"] == task) & (runs["grid"] == grid)]
            plan, percept, curves, out = _compare_arms(
                cell, score_column(task), PLAN_ARM, PERCEPT_ARM
            )
            rows.append(
                {
                    "task": task,
                    "grid": grid,
                    "ic": float(plan.mean()) if plan.size else float("nan"),
                    "ldc": float(percept.mean()) if percept.size else float("nan"),
                    "ic_seeds": plan.size,
                    "ldc_seeds": percept.size,
                    "ic_curve": curves[0],
                    "ldc_curve": curves[1],
                    **out,
                }
            )
    return pd.DataFrame(rows)


#: The arm every talking arm is measured against by :func:`against_silence`.
SILENT_ARM = "nocomm"


def against_silence(
    runs: pd.DataFrame,
    grids: dict[str, Sequence[int]],
    arms: Sequence[str] = (PERCEPT_ARM, PLAN_ARM),
) -> pd.DataFrame:
    """Does talking pay at all? Each of ``arms`` against the silent arm on every cell of
    ``grids``, on the score that decides the task (:func:`compare` with the verdicts "talking
    ahead" / "silence ahead"; :data:`NEITHER_TOOK_OFF` as in :func:`answer`): a way of talking
    that cannot beat silence has nothing to scale."""
    rows = []
    for task, sides in grids.items():
        col = score_column(task)
        for grid in sides:
            cell = runs[(runs["task"] == task) & (runs["grid"] == grid)]
            for arm in arms:
                talk, quiet, _, out = _compare_arms(
                    cell, col, arm, SILENT_ARM, ("talking ahead", "silence ahead")
                )
                rows.append(
                    {
                        "task": task,
                        "grid": grid,
                        "arm": arm,
                        "talking": float(talk.mean()) if talk.size else float("nan"),
                        "silent": float(quiet.mean()) if quiet.size else float("nan"),
                        **out,
                    }
                )
    return pd.DataFrame(rows)


def solve_curves(records: Sequence[RunRecord]) -> pd.DataFrame:
    """The greedy checks made while each plans run trained (``solve.curve``): one row per check
    with the run's task, grid, setting, arm and seed, its environment step and greedy success."""
    rows = []
    for r in records:
        sp = r.spec
        for step, success in (r.solve or {}).get("curve", []):
            rows.append(
                {
                    "task": plans_task(sp.setting),
                    "grid": SETTINGS[sp.setting]["grid_size"],
                    "setting": sp.setting,
                    "arm": plans_arm(sp),
                    "seed": sp.seed,
                    "env_steps": int(step),
                    "greedy": float(success),
                }
            )
    return pd.DataFrame(rows)


#: The verdict of a cell whose answer at the search's rates and at each arm's better rate differ
#: (:func:`plancomm.plans_rates.robust_answer`).
RATE_DEPENDENT = "depends on the rate"
