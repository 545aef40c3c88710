"""The report as text: the summary of a reproduction (:func:`summary`, the rows of
:mod:`plancomm.report` and the extras of :mod:`plancomm.report_extras` with the tolerances and
references they were judged by), the paper-beside-ours Markdown tables (:func:`markdown_table`),
the README's headline (:func:`headline_table`, written between the results markers by
:func:`update_readme`) and the ``summary.json``/``summary.md`` files (:func:`write_summary`,
each written atomically). Formatting only: every number and verdict comes from the rows.
"""

from __future__ import annotations

import math
from pathlib import Path

from . import paper
from .experiments import SETTINGS, table5_condition
from .judgement import LOGIT_TOLERANCE, RELATIVE_TOLERANCE, TOLERANCE, VERDICTS
from .names import SCHEMES
from .records import RunRecord
from .report import PROTOCOL_DROP, random_levels, table_rows, tally, verdict_text
from .report_extras import extra_rows
from .runio import atomic_write, clean_json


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
        and e["evaluation"] == default_mode
        and e["ablate"] == "none"
        and (
            e["order"] != table5_condition(True, False)  # fixed order or a curriculum
            or SETTINGS[e["setting"]].get("forced_communication", False)
            or e["table"] == "5 at 3M"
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
#: Where the README's findings give the plans sweep's answer, in one line of a bullet.
PLANS_START, PLANS_END = "<!--plans-->", "<!--/plans-->"


def update_readme(
    readme: Path,
    block: str,
    markers: tuple[str, str] = (README_START, README_END),
    inline: bool = False,
) -> None:
    """Replace the text between ``markers`` in ``readme`` with ``block``, atomically (a killed
    call leaves the old README whole): on lines of their own (a table), or ``inline`` inside
    a sentence's line."""
    start, end = markers
    text = readme.read_text()
    if start not in text or end not in text:
        raise ValueError(f"{readme} has no {start} ... {end} markers")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    sep = "" if inline else "\n"
    atomic_write(readme, f"{head}{start}{sep}{block}{sep}{end}{tail}")
