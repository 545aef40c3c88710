"""From run results to the paper-beside-ours tables: one row per number the paper reports.

Statistics: evaluation episodes are averaged within a seed first, then across seeds: the mean
with a Student-t 95% CI over seeds (:func:`plancomm.stats.mean_ci`, near-nominal coverage at 5
seeds) and the interquartile mean with a percentile-bootstrap CI.

Verdicts are :mod:`plancomm.judgement`'s, fixed there before any run (tolerances per metric;
success rates compared on the logit scale; no verdict for a cell that never took off).

Comparability: a row is *comparable* when the paper's number and ours measure the same thing.
A row that is not keeps its numbers, with ``comparable`` False, ``verdict`` None and the reason
in ``caveat``, and no tally (:func:`tally`) counts it: the cell-by-cell rows of Tables 1-2
(message labels are arbitrary per seed; their mutual-information row is labelling-free), a row
without any value (steps to success where no episode succeeded), and a Table 6 cell whose
untrained policies already pass the "> 1%" criterion in most seeds.

Evaluation: each row names the evaluation its numbers come from (``evaluation``, one of
``names.EVAL_MODES``): Tables 1-2 count messages and actions of the sampled evaluation, Tables
3-5 use the summary's mode (greedy by default), Table 6's criterion is greedy success.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import paper
from .budgets import Budget, get_budget
from .config import SCHEME_SETTINGS
from .experiments import (
    CURRICULUM,
    TABLE5_ROWS,
    TABLE5_SETTINGS,
    TABLE_EXPERIMENTS,
    Table5Row,
    registry,
    table5_condition,
    table5_row_of,
)
from .judgement import (  # the rules the report applies, re-exported for the chapters
    LOGIT_TOLERANCE as LOGIT_TOLERANCE,
)
from .judgement import (
    NO_TAKEOFF,
    RELATIVE_TOLERANCE,
    TOLERANCE,
    VERDICTS,
    took_off,
    verdict,
)
from .judgement import TAKEOFF_SHARE as TAKEOFF_SHARE
from .judgement import success_verdict as success_verdict
from .judgement import tolerance as tolerance
from .names import ACTION_NAMES, MODELS, SCHEMES, talks
from .records import RunRecord, mean_success
from .runio import atomic_write, clean_json
from .stats import (
    conditional_distribution,
    independence,
    iqm,
    mean_ci,
    stratified_bootstrap_ci,
)

#: The values a metric can take: its CI is clipped to them.
METRIC_RANGE = {
    "success_rate": (0.0, 1.0),
    "p_action_given_message": (0.0, 1.0),
    "converged": (0.0, 1.0),
    "formed_protocol": (0.0, 1.0),
    "flattened": (0.0, 1.0),
    "mutual_information_bits": (0.0, math.inf),
    "avg_steps": (0.0, math.inf),
}
#: The modes a table can be read in (each run is evaluated in both).
TABLE_MODES = ("greedy", "sampled")
#: Table 6's criterion: a seed converged when its greedy success exceeds this.
CONVERGED_ABOVE = 0.01
#: A seed "formed a protocol" when hearing another episode's messages (the shuffle ablation)
#: costs it at least this much sampled success: the messages carry something about *this*
#: episode that the policy uses. Fixed here before the runs.
PROTOCOL_DROP = 0.02
#: Why a row is not comparable, for the reasons the report itself finds.
LABELS_ARBITRARY = (
    "message labels are arbitrary per seed (a protocol and its relabelling are equally "
    "good), so a cell matches only by chance; the mutual-information row is labelling-free"
)
NO_VALUE = "no seed has a value (steps to success are undefined without a success)"
#: The columns of every row of the summary, in order.
ROW_KEYS = (
    "table",
    "setting",
    "model",
    "metric",
    "condition",
    "scheme",
    "evaluation",
    "paper",
    "mean",
    "ci_low",
    "ci_high",
    "iqm",
    "iqm_ci_low",
    "iqm_ci_high",
    "n_seeds",
    "per_seed",
    "verdict",
    "comparable",
    "caveat",
)


def random_levels(references: dict | None) -> dict[str, float]:
    """The random policy's success per setting, from a reference table
    (:func:`plancomm.experiments.scripted_reference_table`, or a summary's ``references``);
    settings without a random entry are left out."""
    return {
        setting: float(refs["random"]["success_rate"])
        for setting, refs in (references or {}).items()
        if "random" in refs
    }


def verdict_text(row: dict) -> str:
    """A row's verdict as a table shows it: the verdict, ``NO_TAKEOFF`` for a cell that never
    took off, "not comparable" for another row without one, "–" without a paper number."""
    if row.get("paper") is None:
        return "–"
    return row.get("verdict") or "not comparable"  # a NO_TAKEOFF row carries it as its verdict


def _row(
    table,
    setting,
    model,
    metric,
    condition,
    scheme,
    evaluation,
    paper_value,
    per_seed,
    comparable: bool = True,
    caveat: str = "",
    learned: bool = True,
) -> dict:
    values = [v for v in per_seed if v is not None and not math.isnan(v)]
    if values:
        ci = mean_ci(values)
        lo_edge, hi_edge = METRIC_RANGE.get(metric, (-math.inf, math.inf))
        # a t-interval can reach past a bounded quantity's edge; clipped, it covers as often
        mean, low, high = ci.estimate, max(ci.low, lo_edge), min(ci.high, hi_edge)
        q_ci = stratified_bootstrap_ci([values], statistic=iqm)
        q, q_low, q_high = q_ci.estimate, q_ci.low, q_ci.high
    else:
        mean = low = high = q = q_low = q_high = float("nan")
    if paper_value is None:  # a measurement beyond the paper: nothing to compare with
        comparable = False
    elif comparable and not values:
        comparable, caveat = False, NO_VALUE
    elif comparable and not learned:  # learned nothing: a match says nothing (NO_TAKEOFF)
        comparable, caveat = False, NO_TAKEOFF
    shown = (
        verdict(metric, paper_value, low, high)
        if comparable
        else NO_TAKEOFF
        if caveat == NO_TAKEOFF
        else None
    )
    return {
        "table": table,
        "setting": setting,
        "model": model,
        "metric": metric,
        "condition": condition,
        "scheme": scheme,
        "evaluation": evaluation,
        "paper": paper_value,
        "mean": mean,
        "ci_low": low,
        "ci_high": high,
        "iqm": q,
        "iqm_ci_low": q_low,
        "iqm_ci_high": q_high,
        "n_seeds": len(values),
        "per_seed": [None if v is None else float(v) for v in per_seed],
        "verdict": shown,
        "comparable": comparable,
        "caveat": caveat,
    }


def tally(rows: list[dict]) -> dict[str, int]:
    """How many comparable rows got each verdict, and how many rows are not comparable."""
    counts = dict.fromkeys(VERDICTS, 0)
    counts["not comparable"] = 0
    for r in rows:
        if r.get("comparable", True) and r["verdict"] in VERDICTS:
            counts[r["verdict"]] += 1
        else:
            counts["not comparable"] += 1
    return counts


def _by(results: list[RunRecord], **match) -> list[RunRecord]:
    out = [
        r
        for r in results
        if r is not None and all(getattr(r.spec, k) == v for k, v in match.items())
    ]
    return sorted(out, key=lambda r: r.spec.seed)


def table_rows(
    results: list[RunRecord], mode: str = "greedy", random_level: dict[str, float] | None = None
) -> list[dict]:
    """Rows for Tables 1-6 from run results; ``mode`` (greedy or sampled) is the evaluation of
    Tables 3-5 (Tables 1-2 always count the sampled evaluation, Table 6 the greedy one).
    ``random_level`` (the random policy's success per setting, :func:`random_levels`) applies
    the took-off rule to Table 5: a cell whose mean sampled success has not covered
    :data:`~plancomm.judgement.TAKEOFF_SHARE` of the way from it to the oracle's 100% is not
    comparable (:data:`NO_TAKEOFF`)."""
    random_level = random_level or {}
    if mode not in TABLE_MODES:
        raise ValueError(f"mode must be one of {', '.join(TABLE_MODES)}, got {mode!r}")
    rows: list[dict] = []
    for scheme in SCHEMES:
        # Tables 3 and 4: success rate (and steps) with messages and with messages set to 0.
        for table, setting, numbers in (
            ("3", "6x6 FO", paper.TABLE_3),
            ("4", "6x6 PO vision 3", paper.TABLE_4),
        ):
            runs = _by(results, experiment=TABLE_EXPERIMENTS[f"table{table}"], scheme=scheme)
            if not runs:
                continue
            for n in numbers:
                per_seed = [getattr(r.evaluation(mode, n.ablate), n.metric) for r in runs]
                rows.append(
                    _row(
                        table,
                        setting,
                        n.model,
                        n.metric,
                        n.condition,
                        scheme,
                        mode,
                        n.value,
                        per_seed,
                    )
                )
        # Tables 1-2: P(action | message received), from the sampled evaluation.
        runs = _by(results, experiment=TABLE_EXPERIMENTS["table1"], scheme=scheme)
        if runs:
            for table, numbers, receiver in (("1", paper.TABLE_1, 0), ("2", paper.TABLE_2, 1)):
                for n in numbers:
                    action = ACTION_NAMES.index(n.action)
                    per_seed = []
                    for r in runs:
                        counts = np.asarray(r.evaluation("sampled").protocol_counts[n.receiver])
                        per_seed.append(float(conditional_distribution(counts)[n.message, action]))
                    rows.append(
                        _row(
                            table,
                            n.setting,
                            n.model,
                            n.metric,
                            n.condition,
                            scheme,
                            "sampled",
                            n.value,
                            per_seed,
                            comparable=False,
                            caveat=LABELS_ARBITRARY,
                        )
                    )
                # The labelling-free comparison: how much the action depends on the message.
                mi = [
                    independence(
                        r.evaluation("sampled").protocol_counts[receiver]
                    ).mutual_information_bits
                    for r in runs
                ]
                rows.append(
                    _row(
                        table,
                        numbers[0].setting,
                        numbers[0].model,
                        "mutual_information_bits",
                        f"agent {receiver + 1}: message vs action",
                        scheme,
                        "sampled",
                        paper.implied_mutual_information(table),
                        mi,
                        caveat=f"the paper's value is implied by its Table {table} if "
                        "both messages were received equally often",
                    )
                )
        # Table 5: success of each model on the large partially observable grids, trained
        # from scratch with the goal order shuffled (the paper's cells).
        for n in paper.TABLE_5:
            runs = _by(
                results,
                experiment=TABLE_EXPERIMENTS["table5"],
                scheme=scheme,
                model=n.model,
                setting=n.setting,
                shuffle_goals=True,
                warm_start=None,
            )
            if runs:
                per_seed = [r.success(mode) for r in runs]
                sampled = mean_success(runs, "sampled")
                level = random_level.get(n.setting)
                rows.append(
                    _row(
                        "5",
                        n.setting,
                        n.model,
                        "success_rate",
                        "",
                        scheme,
                        mode,
                        n.value,
                        per_seed,
                        caveat=not_converged(runs),
                        learned=level is None or took_off(sampled, level),
                    )
                )
        # Table 6: converged to > 1% success (greedy), fraction of seeds.
        runs = _by(results, experiment=TABLE_EXPERIMENTS["table6"], scheme=scheme)
        for n in paper.TABLE_6:
            cell = [
                r
                for r in runs
                if r.spec.message_range == n.symbols and r.spec.message_count == n.tokens
            ]
            if not cell:
                continue
            per_seed = [float(r.success("greedy") > CONVERGED_ABOVE) for r in cell]
            rows.append(
                _row(
                    "6",
                    n.setting,
                    n.model,
                    "converged",
                    n.condition,
                    scheme,
                    "greedy",
                    n.value,
                    per_seed,
                    *_untrained_passes(cell),
                )
            )
    return rows


def _untrained_passes(cell: list[RunRecord]) -> tuple[bool, str]:
    """Whether a Table 6 cell is comparable, and why not: it is not when the untrained
    policies (``greedy/init``) of most of its seeds already pass the criterion."""
    before = [r.success("greedy", "init") if r.has("greedy", "init") else None for r in cell]
    passed = sum(b is not None and b > CONVERGED_ABOVE for b in before)
    if 2 * passed > len(cell):
        return False, (
            f"the untrained policy already passes > {CONVERGED_ABOVE:.0%} greedy "
            f"success in {passed} of {len(cell)} seeds: the criterion cannot tell "
            "training from none"
        )
    return True, ""


def flattened(runs: list[RunRecord]) -> list[float | None]:
    """Per seed, 1.0 if the run's learning curve has flattened by the plateau criterion
    recorded with it (``result["plateau"]``, :func:`plancomm.sweep.run_plateau`), 0.0 if not,
    None for a run recorded without the check."""
    out: list[float | None] = []
    for r in runs:
        check = r.plateau
        out.append(None if check is None else float(bool(check.get("flattened"))))
    return out


def not_converged(runs: list[RunRecord]) -> str:
    """The caveat of a cell whose runs have not all flattened (empty when they have, or when
    no run was recorded with the plateau check)."""
    flags = [f for f in flattened(runs) if f is not None]
    if not flags or all(flags):
        return ""
    from .results import PLATEAU_SPAN, PLATEAU_TOLERANCE

    return (
        f"not converged: {int(sum(flags))} of {len(flags)} seeds flattened (training "
        f"success changed by {100 * PLATEAU_TOLERANCE:g} points or more over the last "
        f"{PLATEAU_SPAN:.0%} of training)"
    )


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

    @property
    def seeds_flattened(self) -> int:
        """How many of the finished runs had flattened (a run without the check counts)."""
        return sum(f is None or bool(f) for f in flattened(list(self.runs)))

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
    plain = [r.evaluation(mode) for r in runs]
    if not paper_number:  # Table 5's own success rows are paper numbers, in ``table_rows``
        add(
            label,
            setting,
            model,
            "success_rate",
            order,
            scheme,
            mode,
            [e.success_rate for e in plain],
        )
        sampled = [r.success("sampled") for r in runs]
        add(
            label,
            setting,
            model,
            "success_rate",
            f"{order}, sampled actions",
            scheme,
            "sampled",
            sampled,
        )
    add(label, setting, model, "avg_steps", order, scheme, mode, [e.avg_steps for e in plain])
    if any(f is not None for f in flattened(runs)):
        add(label, setting, model, "flattened", order, scheme, "training", flattened(runs))
    if not talks(model):
        return
    ablation_mode = "greedy-actions" if runs[0].has("greedy-actions") else mode
    if ablation_mode != mode:
        add(
            label,
            setting,
            model,
            "success_rate",
            f"{order}, greedy actions",
            scheme,
            ablation_mode,
            [r.success(ablation_mode) for r in runs],
        )
    for ablate, words in (("shuffle", "messages shuffled"), ("zero", "messages zeroed")):
        for how in dict.fromkeys((ablation_mode, "sampled")):
            if all(r.has(how, ablate) for r in runs):
                suffix = ", sampled actions" if how == "sampled" and how != ablation_mode else ""
                add(
                    label,
                    setting,
                    model,
                    "success_rate",
                    f"{order}, {words}{suffix}",
                    scheme,
                    how,
                    [r.success(how, ablate) for r in runs],
                )
    add(label, setting, model, "formed_protocol", order, scheme, "sampled", _formed_protocol(runs))


def extra_rows(results: list[RunRecord], mode: str = "greedy") -> list[dict]:
    """Measurements beyond the paper's numbers, in the rows' format with ``paper`` None:
    every Table 5 row's steps to success, plateau check and message ablations (the paper's
    cells and the forced, fixed-order and curriculum rows), the 3M-step runs, the
    learning-rate probe, and the fraction of seeds of each talking model that formed a
    protocol."""
    if mode not in TABLE_MODES:
        raise ValueError(f"mode must be one of {', '.join(TABLE_MODES)}, got {mode!r}")
    rows: list[dict] = []

    def add(table, setting, model, metric, condition, scheme, evaluation, per_seed):
        rows.append(
            _row(table, setting, model, metric, condition, scheme, evaluation, None, per_seed)
        )

    table5, table5_3m = TABLE_EXPERIMENTS["table5"], TABLE_EXPERIMENTS["table5_3M"]
    settings = tuple(dict.fromkeys(row[0] for row in TABLE5_ROWS))
    for scheme in SCHEMES:
        for experiment, label in ((table5, "5"), (table5_3m, "5 at 3M")):
            for setting in settings:
                for model in MODELS:
                    for shuffle in (True, False):
                        for warm in (False, True):
                            runs = [
                                r
                                for r in _by(
                                    results,
                                    experiment=experiment,
                                    scheme=scheme,
                                    model=model,
                                    setting=setting,
                                    shuffle_goals=shuffle,
                                )
                                if (r.spec.warm_start is not None) == warm
                            ]
                            if not runs:
                                continue
                            paper_cell = (
                                experiment == table5
                                and setting in TABLE5_SETTINGS
                                and shuffle
                                and not warm
                            )
                            _table5_extras(
                                add,
                                runs,
                                label,
                                setting,
                                model,
                                scheme,
                                table5_condition(shuffle, warm),
                                mode,
                                paper_cell,
                            )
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


def summary(
    results: list[RunRecord],
    budget: str,
    seeds: list[int],
    compute: dict,
    references: dict | None = None,
    mode: str = "greedy",
    skipped: list[dict] | None = None,
) -> dict:
    """The reproduction's summary: one row per paper number (``rows``), measurements beyond
    the paper (``extras``), the scripted references, the tolerances, the compute and the runs
    left out of it (``skipped``: ``run_id`` and ``reason``, from ``reproduce --no-train``)."""
    return {
        "budget": budget,
        "seeds": list(seeds),
        "evaluation": mode,
        "compute": compute,
        "tolerances": dict(TOLERANCE),
        "relative_tolerances": dict(RELATIVE_TOLERANCE),
        "logit_tolerance": LOGIT_TOLERANCE,
        "protocol_drop": PROTOCOL_DROP,
        "rows": table_rows(results, mode, random_levels(references)),
        "extras": extra_rows(results, mode),
        "references": references or {},
        "skipped": list(skipped or []),
    }


def _fmt(value: float, metric: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if metric in (
        "success_rate",
        "p_action_given_message",
        "converged",
        "formed_protocol",
        "flattened",
    ):
        return f"{100 * value:.1f}%"
    if metric == "mutual_information_bits":
        return f"{value:.4f}"
    return f"{value:.2f}"


def markdown_table(rows: list[dict], tables: tuple[str, ...] | None = ("3", "4", "6")) -> str:
    """Paper beside ours as a Markdown table (the evaluation each number comes from, mean and
    95% CI over seeds, per-seed values, verdict)."""
    lines = [
        "| table | scheme | evaluation | setting | metric | condition | paper "
        "| ours (mean [95% CI]) | per seed | verdict |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if tables is not None and r["table"] not in tables:
            continue
        m = r["metric"]
        seeds = ", ".join(_fmt(v, m) for v in r["per_seed"])
        lines.append(
            f"| {r['table']} | {r['scheme']} | {r.get('evaluation', '–')} | {r['setting']} | "
            f"{m} | {r['condition']} | {_fmt(r['paper'], m)} | {_fmt(r['mean'], m)} "
            f"[{_fmt(r['ci_low'], m)}, {_fmt(r['ci_high'], m)}] | {seeds} | "
            f"{verdict_text(r)} |"
        )
    return "\n".join(lines)


def tolerance_rule(report: dict | None = None) -> str:
    """The tolerances in words, e.g. ``success_rate ±0.2 in logit, avg_steps ±max(0.5,
    10%)``: of ``report`` (a summary) or, without one, the module's."""
    floors = TOLERANCE if report is None else report["tolerances"]
    relative = RELATIVE_TOLERANCE if report is None else report.get("relative_tolerances", {})
    logit_tol = LOGIT_TOLERANCE if report is None else report.get("logit_tolerance")
    parts = []
    for metric, floor in floors.items():
        rel = relative.get(metric, 0.0)
        if metric == "success_rate" and logit_tol is not None:
            parts.append(f"success_rate ±{logit_tol:g} in logit (±5 points at 50%)")
            continue
        parts.append(
            f"{metric} ±max({floor:g}, {rel:.0%} of the paper's value)"
            if rel
            else f"{metric} ±{floor:g}"
        )
    return ", ".join(parts)


def write_summary(root: Path, report: dict, budget: str, extra_args: str = "") -> None:
    """Write ``summary.json`` and ``summary.md`` into ``root``, each atomically."""
    import json

    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    atomic_write(root / "summary.json", json.dumps(clean_json(report), indent=1) + "\n")
    command = f"python -m plancomm reproduce --budget {budget} --jobs 2 {extra_args}".strip()
    counts = tally(report["rows"])
    parts = [
        f"# Paper beside ours ({budget} budget; Tables 1-2 from the sampled evaluation, "
        f"Tables 3-5 {report['evaluation']}, Table 6 greedy)",
        f"Regenerate: `{command} --out {root}`",
        f"Seeds: {report['seeds']}. Mean over seeds with a bootstrap 95% CI; a verdict is "
        f"*reproduced* when the paper's number lies within our CI widened by the tolerance "
        f"({tolerance_rule(report)}), *partly* within twice that. Verdicts of the "
        f"comparable rows: {', '.join(f'{k} {counts[k]}' for k in VERDICTS)}; rows not "
        f"comparable (no verdict): {counts['not comparable']}.",
        markdown_table(report["rows"], tables=("1", "2", "3", "4", "5", "6")),
    ]
    reasons: dict[str, int] = {}
    for r in report["rows"]:
        if not r.get("comparable", True):
            reasons[r["caveat"]] = reasons.get(r["caveat"], 0) + 1
    if reasons:
        parts.append(
            "Not comparable:\n\n" + "\n".join(f"- {n} rows: {why}" for why, n in reasons.items())
        )
    if report["extras"]:
        parts += ["## Beyond the paper's numbers", markdown_table(report["extras"], tables=None)]
    if report["references"]:
        lines = [
            "## Scripted references",
            "",
            "| setting | policy | success | avg steps |",
            "|---|---|---|---|",
        ]
        for setting, refs in report["references"].items():
            for name, r in refs.items():
                lines.append(
                    f"| {setting} | {name} | {_fmt(r['success_rate'], 'success_rate')}"
                    f" | {_fmt(r['avg_steps'], 'avg_steps')} |"
                )
        parts.append("\n".join(lines))
    if report.get("skipped"):
        parts.append(
            "## Runs not summarised\n\n"
            + "\n".join(f"- `{s['run_id']}`: {s['reason']}" for s in report["skipped"])
        )
    c = report["compute"]
    if c:
        parts.append(
            f"Compute: {c.get('runs')} runs, {c.get('wall_s', 0) / 3600:.2f} h of "
            f"single-thread run time in all ({c.get('cpu')})."
        )
    atomic_write(root / "summary.md", "\n\n".join(parts) + "\n")


#: The paper reports Tables 1-2 as conditional probabilities; the mutual information beside
#: ours is derived from them (``paper.implied_mutual_information``), which the table says.
DERIVED_METRICS = {"mutual_information_bits": "mutual_information_bits (paper's: derived)"}


def headline_table(report: dict, beyond: bool = True) -> str:
    """The README's headline: each paper number of Tables 1-5 that is not a single protocol
    cell, with the evaluation it comes from and ours under both update schemes side by side,
    and Table 6 as one line (on how many of its comparable Yes/No cells our seeds agree);
    with ``beyond``, the success rates of the rows beyond the paper after them."""
    rows = report["rows"]
    default_mode = report.get("evaluation", "greedy")
    keyed: dict[tuple, dict[str, dict]] = {}
    for r in rows:
        if r["metric"] == "p_action_given_message" or r["table"] == "6":
            continue
        key = (
            r["table"],
            r["setting"],
            r["model"],
            r["metric"],
            r["condition"],
            r.get("evaluation", default_mode),
        )
        keyed.setdefault(key, {})[r["scheme"]] = r
    lines = [
        "| table | setting | model | metric | condition | evaluation | paper "
        "| ours, episode scheme | ours, rolling scheme |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (table, setting, model, metric, condition, mode), by_scheme in sorted(
        keyed.items(), key=lambda kv: kv[0][0]
    ):
        cells = []
        for scheme in SCHEMES:
            r = by_scheme.get(scheme)
            if r is None:
                cells.append("–")
                continue
            cells.append(
                f"{_fmt(r['mean'], metric)} [{_fmt(r['ci_low'], metric)}, "
                f"{_fmt(r['ci_high'], metric)}] *{verdict_text(r)}*"
            )
        paper_value = next(iter(by_scheme.values()))["paper"]
        lines.append(
            f"| {table} | {setting} | {paper.MODEL_NAMES.get(model, model)} | "
            f"{DERIVED_METRICS.get(metric, metric)} | "
            f"{condition or '–'} | {mode} | {_fmt(paper_value, metric)} | {cells[0]} | "
            f"{cells[1]} |"
        )
    t6 = [r for r in rows if r["table"] == "6" and r["n_seeds"] and r.get("comparable", True)]
    if t6:
        agree = sum((r["mean"] >= 0.5) == (r["paper"] >= 0.5) for r in t6)
        schemes = sorted({r["scheme"] for r in t6})
        lines.append(
            f"| 6 | 6x6 FO | {paper.MODEL_NAMES['ldc']} | converged (> 1% greedy success) | "
            f"{len(t6)} message spaces | greedy | {sum(r['paper'] >= 0.5 for r in t6)} of "
            f"{len(t6)} converge | – | most seeds agree with the paper on {agree} of {len(t6)} "
            f"({', '.join(schemes)} only) |"
        )
    if not beyond:
        return "\n".join(lines)
    beyond_rows = [
        e
        for e in report.get("extras", [])
        if e["table"] in ("5", "5 at 3M")
        and e["metric"] == "success_rate"
        and e.get("evaluation", default_mode) == default_mode
        and (
            e["condition"].startswith("goal order fixed")
            or CURRICULUM in e["condition"]
            or "forced" in e["setting"]
            or e["table"] == "5 at 3M"
        )
        and not any(
            w in e["condition"]
            for w in ("messages shuffled", "messages zeroed", "sampled actions", "greedy actions")
        )
    ]
    for e in beyond_rows:
        seeds = f"{e['n_seeds']} seed{'s' if e['n_seeds'] != 1 else ''}"
        what = "Table 5 at 3M steps" if e["table"] == "5 at 3M" else "Table 5 row"
        cell = (
            f"{_fmt(e['mean'], 'success_rate')} [{_fmt(e['ci_low'], 'success_rate')}, "
            f"{_fmt(e['ci_high'], 'success_rate')}]"
        )
        cells = [cell, "–"] if e["scheme"] == "episode" else ["–", cell]
        lines.append(
            f"| beyond: {what} ({seeds}) | {e['setting']} | "
            f"{paper.MODEL_NAMES.get(e['model'], e['model'])} | success_rate | "
            f"{e['condition']} | {e.get('evaluation', default_mode)} | – | {cells[0]} | "
            f"{cells[1]} |"
        )
    return "\n".join(lines)


README_START, README_END = "<!-- results:start -->", "<!-- results:end -->"


def update_readme(readme: Path, block: str) -> None:
    """Replace the text between the results markers of ``readme`` with ``block``, atomically
    (a killed call leaves the old README whole)."""
    text = readme.read_text()
    if README_START not in text or README_END not in text:
        raise ValueError(f"{readme} has no {README_START} ... {README_END} markers")
    head, rest = text.split(README_START, 1)
    _, tail = rest.split(README_END, 1)
    atomic_write(readme, f"{head}{README_START}\n{block}\n{README_END}{tail}")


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
