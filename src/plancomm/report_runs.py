"""The runs behind the report's rows, read run by run: whether each seed's learning curve has
flattened or converged by the plateau check recorded with it (:func:`plateau_labels`, and the
caveat :func:`not_converged` a Table 5 row carries), the cells of Table 5 with the runs the
registry plans for each at a budget (:func:`table5_cells`), and which planned runs are current
(:func:`run_states`). Nothing here builds a row; :mod:`plancomm.report` does, from these.
"""

from __future__ import annotations

from dataclasses import dataclass

from .budgets import Budget, get_budget
from .experiments import TABLE5_ROWS, Table5Row, registry, table5_row_of
from .judgement import CONVERGED, PLATEAU_LABELS, plateau_label
from .records import RunRecord, mean_success


def flattened(runs: list[RunRecord]) -> list[float | None]:
    """Per seed, 1.0 if the run's learning curve has flattened by the plateau criterion
    recorded with it (``result["plateau"]``, :func:`plancomm.sweep.run_plateau`), 0.0 if not,
    None for a run recorded without the check."""
    out: list[float | None] = []
    for r in runs:
        check = r.plateau
        out.append(None if check is None else float(bool(check.get("flattened"))))
    return out


def plateau_labels(runs: list[RunRecord], random_level: float | None) -> list[str]:
    """Per seed, :func:`plancomm.judgement.plateau_label` of the run's recorded plateau windows
    against the task's random level (0 where it is not known): converged, not converged, or
    not taken off."""
    out = []
    for r in runs:
        p = r.plateau
        if p is None:
            raise ValueError(f"run {r.run_id} has no plateau check (plancomm.records.upgrade)")
        out.append(
            plateau_label(
                p["success_at_0.6"],
                p["success_before"],
                p["success_last"],
                random_level or 0.0,
                1.0,
            )
        )
    return out


def not_converged(runs: list[RunRecord], random_level: float | None = None) -> str:
    """The caveat of a cell whose seeds have not all converged by
    :func:`plancomm.judgement.plateau_label` (empty when they have): how many converged, how
    many are still rising or falling, how many never took off. Runs without the check are
    not counted."""
    checked = [r for r in runs if r.plateau is not None]  # (hand-made records may lack it)
    labels = plateau_labels(checked, random_level)
    if all(x == CONVERGED for x in labels):
        return ""
    counts = ", ".join(f"{labels.count(k)} {k}" for k in PLATEAU_LABELS if k in labels)
    return f"not converged: of {len(labels)} seeds, {counts} (training success, last windows)"


@dataclass(frozen=True)
class Table5Cell:
    """One cell of Table 5: a row and a model, the run ids the registry plans for it at a
    budget (one per seed) and the finished results among ``results`` (seed order)."""

    row: Table5Row
    model: str
    planned: tuple[str, ...]
    runs: tuple[RunRecord, ...]

    @property
    def complete(self) -> bool:
        """Every planned seed has a finished run."""
        return len(self.runs) == len(self.planned)

    def seeds_converged(self, random_level: float | None) -> int:
        """How many of the finished runs have converged (:func:`plateau_labels`)."""
        return plateau_labels(list(self.runs), random_level).count(CONVERGED)

    def success(self, mode: str = "greedy", ablate: str = "none") -> list[float]:
        """Per seed, the success rate under one evaluation condition."""
        return [r.success(mode, ablate) for r in self.runs]

    def mean_success(self, mode: str = "greedy", ablate: str = "none") -> float:
        """The cell's mean success over its finished seeds (NaN without any)."""
        return mean_success(self.runs, mode, ablate)


def table5_cells(
    results: list[RunRecord], budget: Budget | str
) -> dict[tuple[Table5Row, str], Table5Cell]:
    """Every cell of Table 5 at ``budget`` (a :class:`~plancomm.budgets.Budget` or its name),
    keyed by (row, model) in the registry's order, with its finished runs from ``results``:
    the one grouping chapters 00 and 05 to 08 read Table 5 through."""
    plan = get_budget(budget) if isinstance(budget, str) else budget
    found = {r.run_id: r for r in results}
    planned: dict[tuple[Table5Row, str], list[str]] = {
        (row, m): [] for row in TABLE5_ROWS for m in row.models
    }
    for spec in registry(plan, ["table5"]):
        row = table5_row_of(spec)
        planned[(row, spec.model)].append(spec.run_id)
    return {
        key: Table5Cell(
            key[0],
            key[1],
            tuple(ids),
            tuple(sorted((found[i] for i in ids if i in found), key=lambda r: r.spec.seed)),
        )
        for key, ids in planned.items()
    }


def run_states(specs, current: list[RunRecord], left_out: list[dict]) -> list[dict]:
    """One row per planned run of ``specs`` (registry specs), from what
    :func:`plancomm.reproduce.finished_runs` found: its ``experiment``, ``scheme`` and ``model``
    (read from the spec, not from the run id), ``state`` ("current" or "left out") and the
    ``reason`` a left-out run carries (empty for a current one)."""
    done = {r.run_id for r in current}
    why = {s["run_id"]: s["reason"] for s in left_out}
    return [
        {
            "run_id": s.run_id,
            "experiment": s.experiment,
            "scheme": s.scheme,
            "model": s.model,
            "state": "current" if s.run_id in done else "left out",
            "reason": "" if s.run_id in done else why.get(s.run_id, "not checked"),
        }
        for s in specs
    ]
