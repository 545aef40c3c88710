"""The measurements beyond the paper's numbers (:func:`extra_rows`), in the rows' format of
:mod:`plancomm.report` with ``paper`` None: for every Table 5 row (the paper's cells and the
forced, fixed-order and curriculum rows, at the budget's length and at 3M steps) its steps to
success, plateau check, message ablations and the fraction of seeds that formed a protocol
(hearing another episode's messages costs at least ``PROTOCOL_DROP`` of sampled success), the
learning-rate probe, and whether Tables 3-4's runs formed one. No verdicts: nothing to compare.
"""

from __future__ import annotations

from itertools import product

from .config import SCHEME_SETTINGS
from .experiments import TABLE5_ROWS, TABLE5_SETTINGS, TABLE_EXPERIMENTS, table5_condition
from .names import MODELS, SCHEMES, talks
from .records import RunRecord
from .report import PROTOCOL_DROP, TABLE_MODES, _by, _row
from .report_runs import flattened


def _formed_protocol(runs: list[RunRecord]) -> list[float]:
    """Per seed, 1.0 if hearing another episode's messages cost at least ``PROTOCOL_DROP``
    of sampled success, else 0.0."""
    return [
        float(r.success("sampled") - r.success("sampled", "shuffle") >= PROTOCOL_DROP) for r in runs
    ]


def _table5_extras(add, runs, label, setting, model, scheme, order, mode, paper_number):
    """The extras of one Table 5 cell: ``order`` names the row (goal
    order, curriculum). The ablations are read under greedy actions with sampled messages
    where the run was evaluated so (a greedy message is constant), else under ``mode``."""

    def cell(metric, condition, evaluation, per_seed, ablate="none"):
        add(label, setting, model, metric, condition, scheme, evaluation, per_seed, ablate, order)

    plain = [r.evaluation(mode) for r in runs]
    if not paper_number:  # Table 5's own success rows are paper numbers, in ``table_rows``
        cell("success_rate", order, mode, [e.success_rate for e in plain])
        cell(
            "success_rate",
            f"{order}, sampled actions",
            "sampled",
            [r.success("sampled") for r in runs],
        )
    cell("avg_steps", order, mode, [e.avg_steps for e in plain])
    if any(f is not None for f in flattened(runs)):
        cell("flattened", order, "training", flattened(runs))
    if not talks(model):
        return
    ablation_mode = "greedy-actions" if runs[0].has("greedy-actions") else mode
    if ablation_mode != mode:
        cell(
            "success_rate",
            f"{order}, greedy actions",
            ablation_mode,
            [r.success(ablation_mode) for r in runs],
        )
    for ablate, words in (("shuffle", "messages shuffled"), ("zero", "messages zeroed")):
        for how in dict.fromkeys((ablation_mode, "sampled")):
            if all(r.has(how, ablate) for r in runs):
                suffix = ", sampled actions" if how == "sampled" and how != ablation_mode else ""
                cell(
                    "success_rate",
                    f"{order}, {words}{suffix}",
                    how,
                    [r.success(how, ablate) for r in runs],
                    ablate,
                )
    cell("formed_protocol", order, "sampled", _formed_protocol(runs))


def extra_rows(results: list[RunRecord], mode: str = "greedy") -> list[dict]:
    """Measurements beyond the paper's numbers, in the rows' format with ``paper`` None:
    every Table 5 row's steps to success, plateau check and message ablations (the paper's
    cells and the forced, fixed-order and curriculum rows), the 3M-step runs, the
    learning-rate probe, and the fraction of seeds of each talking model that formed a
    protocol."""
    if mode not in TABLE_MODES:
        raise ValueError(f"mode must be one of {', '.join(TABLE_MODES)}, got {mode!r}")
    rows: list[dict] = []

    def add(
        table,
        setting,
        model,
        metric,
        condition,
        scheme,
        evaluation,
        per_seed,
        ablate="none",
        order="",
    ):
        rows.append(
            _row(
                table,
                setting,
                model,
                metric,
                condition,
                scheme,
                evaluation,
                None,
                per_seed,
                ablate=ablate,
                order=order,
            )
        )

    table5, table5_3m = TABLE_EXPERIMENTS["table5"], TABLE_EXPERIMENTS["table5_3M"]
    settings = tuple(dict.fromkeys(row[0] for row in TABLE5_ROWS))
    cells: dict[tuple, list[RunRecord]] = {}  # Table 5's runs by cell, each cell's seeds in order
    for r in _by(results):
        s = r.spec
        key = (
            s.scheme,
            s.experiment,
            s.setting,
            s.model,
            s.shuffle_goals,
            s.warm_start is not None,
        )
        cells.setdefault(key, []).append(r)
    experiments = ((table5, "5"), (table5_3m, "5 at 3M"))
    for scheme in SCHEMES:
        # every cell in the report's order: experiment, setting, model, goal order, curriculum
        for (experiment, label), setting, model, shuffle, warm in product(
            experiments, settings, MODELS, (True, False), (False, True)
        ):
            runs = cells.get((scheme, experiment, setting, model, shuffle, warm))
            if not runs:
                continue
            paper_cell = (
                experiment == table5 and setting in TABLE5_SETTINGS and shuffle and not warm
            )
            condition = table5_condition(shuffle, warm)
            _table5_extras(add, runs, label, setting, model, scheme, condition, mode, paper_cell)
        # The learning-rate search (one seed): the tuning runs and Table 5's seed 0 at the
        # same length (the paper budget's 3M steps).
        for model in MODELS:
            runs = _by(results, experiment=TABLE_EXPERIMENTS["tuning"], scheme=scheme, model=model)
            base = _by(
                results,
                experiment=table5_3m,
                scheme=scheme,
                model=model,
                setting=TABLE5_SETTINGS[0],
                shuffle_goals=True,
                seed=0,
            )
            if not runs:
                continue
            scheme_lr = SCHEME_SETTINGS[scheme]["lr"]
            for r in sorted(runs + base, key=lambda r: r.spec.lr or scheme_lr):
                lr = r.spec.lr
                label = f"lr {scheme_lr:g} (Table 5 at 3M)" if lr is None else f"lr {lr:g}"
                add(
                    "tuning",
                    r.spec.setting,
                    model,
                    "success_rate",
                    f"{label}, seed 0",
                    scheme,
                    mode,
                    [r.success(mode)],
                )
        for table, setting in (("3", "6x6 FO"), ("4", "6x6 PO vision 3")):
            runs = _by(results, experiment=TABLE_EXPERIMENTS[f"table{table}"], scheme=scheme)
            if runs:
                add(
                    table,
                    setting,
                    runs[0].spec.model,
                    "formed_protocol",
                    "messages",
                    scheme,
                    "sampled",
                    _formed_protocol(runs),
                )
    return rows
