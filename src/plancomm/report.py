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

The rest of the report builds on these rows: :mod:`plancomm.report_runs` reads the runs
(plateau checks, Table 5's cells, which planned runs are current), :mod:`plancomm.report_extras`
measures beyond the paper, and :mod:`plancomm.report_render` writes the summary, the tables and
the README's headline. Their public names are importable from here too.
"""

from __future__ import annotations

import math

import numpy as np

from . import paper
from .experiments import TABLE_EXPERIMENTS, table5_condition
from .judgement import (  # the rules the report applies, re-exported for the chapters
    LOGIT_TOLERANCE as LOGIT_TOLERANCE,
)
from .judgement import NO_TAKEOFF, VERDICTS, took_off, verdict
from .judgement import TAKEOFF_SHARE as TAKEOFF_SHARE
from .judgement import TOLERANCE as TOLERANCE
from .judgement import success_verdict as success_verdict
from .judgement import tolerance as tolerance
from .names import ACTION_NAMES, SCHEMES
from .records import RunRecord, mean_success
from .report_runs import Table5Cell as Table5Cell
from .report_runs import flattened as flattened
from .report_runs import not_converged
from .report_runs import plateau_labels as plateau_labels
from .report_runs import run_states as run_states
from .report_runs import table5_cells as table5_cells
from .stats import conditional_distribution, independence, iqm, mean_ci, stratified_bootstrap_ci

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
    "ablate",
    "order",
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
    *,
    comparable: bool = True,
    caveat: str = "",
    learned: bool = True,
    ablate: str = "none",
    order: str = "",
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
        "ablate": ablate,
        "order": order,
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
                        ablate=n.ablate,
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
                        order=table5_condition(True, False),
                        caveat=not_converged(runs, level),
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
                    **dict(zip(("comparable", "caveat"), _untrained_passes(cell), strict=True)),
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


#: The names of the modules built on this one (they import it, so it cannot import them at
#: its top), served from here on first use: ``from plancomm.report import summary`` still works.
_EXTRAS = frozenset({"extra_rows"})
_RENDER = frozenset(
    {
        "DERIVED_METRICS",
        "README_END",
        "README_START",
        "headline_table",
        "markdown_table",
        "summary",
        "tolerance_rule",
        "update_readme",
        "write_summary",
    }
)


def __getattr__(name: str):
    """A name of :mod:`plancomm.report_extras` or :mod:`plancomm.report_render`, looked up
    there each time (so a test that patches it there is seen here)."""
    if name in _EXTRAS:
        from . import report_extras

        return getattr(report_extras, name)
    if name in _RENDER:
        from . import report_render

        return getattr(report_render, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXTRAS, *_RENDER})
