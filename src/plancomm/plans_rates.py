"""The rate check read back: each straight-through talking arm of the plans sweep at the
learning rate its search chose and at the other (the ``plans_rates`` runs), each cell at its
better rate, and the sweep's answer read both ways.

The search picks each arm's rate on the smallest grid of its task; a rate that suits that grid
need not suit a larger one, and an arm that fails there at its chosen rate may only have had the
wrong rate. These functions say where that is so."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from .experiments import PLANS_FORCED, PLANS_INTENTION, SETTINGS
from .plans import (
    ARM_NAMES,
    NOT_MEASURED,
    PLANS_SEEDS,
    RATE_DEPENDENT,
    answer,
    compare,
    random_levels,
    runs_frame,
    score_column,
)
from .plans_registry import PLANS_RATE_ARMS, plans_rate_settings, plans_task
from .records import RunRecord


def rate_check(runs: pd.DataFrame) -> pd.DataFrame:
    """The rate check against the main sweep, per arm of ``PLANS_RATE_ARMS`` and (task, grid)
    it checks: the deciding success (:func:`score_column`, points) at the rate the search chose
    (the ``plans`` runs) and at the other (``plans_rates``), the seeds of each, and the other
    rate's minus the chosen's (:func:`compare`: "the other rate ahead", "the chosen rate
    ahead", "no difference", "undecided", or :data:`NOT_MEASURED`)."""
    names = ("the other rate ahead", "the chosen rate ahead")
    rows = []
    for arm in PLANS_RATE_ARMS:
        for setting in plans_rate_settings(arm):
            task, grid = plans_task(setting), SETTINGS[setting]["grid_size"]
            mine = runs[(runs["task"] == task) & (runs["grid"] == grid) & (runs["arm"] == arm)]
            chosen, other = (mine[mine["experiment"] == e] for e in ("plans", "plans_rates"))
            col = score_column(task)
            a, b = (100 * g[col].to_numpy(dtype=float) for g in (other, chosen))
            rows.append(
                {
                    "arm": arm,
                    "task": task,
                    "grid": grid,
                    "chosen_lr": float(chosen["lr"].iloc[0]) if len(chosen) else float("nan"),
                    "other_lr": float(other["lr"].iloc[0]) if len(other) else float("nan"),
                    "chosen": float(b.mean()) if b.size else float("nan"),
                    "other": float(a.mean()) if a.size else float("nan"),
                    "chosen_seeds": b.size,
                    "other_seeds": a.size,
                    **compare(a, b, names=names),
                }
            )
    return pd.DataFrame(rows)


def best_rate_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs of each (task, grid, arm) at its better learning rate on that grid: of its
    rates with every seed (the sweep's and the rate check's), the one whose mean deciding score
    (:func:`score_column`) is higher; a cell with one complete rate keeps it, one with none
    keeps the sweep's runs. The same choice for every arm, made after the fact on the same
    seeds, so it flatters each arm alike."""
    main = runs[runs["experiment"].isin(("plans", "plans_rates"))]
    keep = []
    for (task, _, _), cell in main.groupby(["task", "grid", "arm"], sort=True):
        col = score_column(task)
        by_rate = {lr: g for lr, g in cell.groupby("lr") if len(g) >= PLANS_SEEDS}
        if by_rate:
            keep.append(max(by_rate.values(), key=lambda g: g[col].mean()))
        else:
            keep.append(cell[cell["experiment"] == "plans"])
    return pd.concat(keep, ignore_index=True) if keep else main.iloc[:0]


def robust_answer(at_chosen: pd.DataFrame, at_best: pd.DataFrame) -> pd.DataFrame:
    """The cells of two :func:`answer` tables (at the rates the search chose and at each arm's
    better rate, :func:`best_rate_runs`) read together: a cell keeps its verdict where both
    readings give it, is :data:`RATE_DEPENDENT` where they differ, and is measured only where
    both are."""
    keys = ["task", "grid"]
    both = at_chosen.merge(at_best, on=keys, suffixes=("", "_best"), validate="one_to_one")
    measured = both["measured"] & both["measured_best"]
    agree = both["verdict"] == both["verdict_best"]
    verdict = np.where(~measured, NOT_MEASURED, np.where(agree, both["verdict"], RATE_DEPENDENT))
    return both[keys].assign(
        verdict=verdict,
        measured=measured.to_numpy(),
        at_chosen=both["verdict"],
        at_best=both["verdict_best"],
    )


def rate_sentence(row: dict | pd.Series) -> str:
    """One sentence for a row of :func:`rate_check`, its numbers in points (on the intention
    task, success at the deadline)."""
    where = f"{ARM_NAMES[row['arm']]} on {row['task']} {row['grid']} x {row['grid']}"
    if not row["measured"]:
        return (
            f"{where}: {NOT_MEASURED} ({row['chosen_seeds']} seeds at the chosen rate, "
            f"{row['other_seeds']} at the other, of {PLANS_SEEDS})."
        )
    return (
        f"{where}: {row['chosen']:.1f}% at the chosen rate {row['chosen_lr']:g}, "
        f"{row['other']:.1f}% at {row['other_lr']:g}; {row['verdict']} "
        f"({row['difference']:+.1f} points [{row['low']:+.1f}, {row['high']:+.1f}])."
    )


def verdicts_line(robust: pd.DataFrame) -> str:
    """Each (task, grid) cell's verdict of :func:`robust_answer`, task by task in one line, the
    neighbouring grids that share a verdict named together, after the count of cells each
    side wins (the README's line, so its grids are written short: ``4x4/5x5 undecided``)."""
    measured = robust[robust["verdict"] != NOT_MEASURED]
    won = measured["verdict"].value_counts()
    lead = (
        f"IC ahead in {won.get('plans ahead', 0)} of {len(measured)} measured cells, LDC in "
        f"{won.get('percepts ahead', 0)}: "
    )
    parts = []
    for task, g in robust.sort_values(["task", "grid"]).groupby("task", sort=False):
        runs: list[tuple[str, list[int]]] = []
        for c in g.itertuples():
            if runs and runs[-1][0] == c.verdict:
                runs[-1][1].append(c.grid)
            else:
                runs.append((c.verdict, [c.grid]))
        named = ", ".join("/".join(f"{x}x{x}" for x in xs) + f" {v}" for v, xs in runs)
        parts.append(f"{task} {named}")
    return lead + "; ".join(parts)


def answer_from_records(records: Sequence[RunRecord]) -> pd.DataFrame:
    """:func:`robust_answer` of the plans runs among ``records`` (the sweep's and the rate
    check's), on every grid of both tasks: what chapter 09 and the README's findings state
    (ValueError if there is none)."""
    runs = runs_frame(records, random_levels())  # curve labels: a cell may not have taken off
    if runs.empty:
        raise ValueError("no plans run among the records: nothing to answer")
    grids = {"forced": sorted(PLANS_FORCED), "intention": sorted(PLANS_INTENTION)}
    at_chosen = answer(runs[runs["experiment"] == "plans"], grids)
    return robust_answer(at_chosen, answer(best_rate_runs(runs), grids))
