"""From run results to the paper-beside-ours tables: one row per number the paper reports.

Statistics: evaluation episodes are averaged within a seed first, then across seeds (mean and
interquartile mean, with a percentile-bootstrap 95% CI over seeds). A verdict compares the
paper's number with our CI using tolerances fixed here, before any run.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import paper
from .stats import bootstrap_ci, conditional_distribution, independence, iqm

#: Absolute tolerance around the CI for a "reproduced" verdict, per metric; "partly" when the
#: paper's number is within twice the tolerance, or the direction of an effect matches.
TOLERANCE = {
    "success_rate": 0.05,
    "avg_steps": 0.5,
    "p_action_given_message": 0.05,
    "converged": 0.2,
    "mutual_information_bits": 0.02,
}
PAPER_ACTION_INDEX = {"stay": 0, "up": 1, "down": 2, "left": 3, "right": 4}


def verdict(metric: str, paper_value: float, low: float, high: float) -> str:
    """``reproduced`` if the paper's value lies within our CI widened by the metric's
    tolerance, ``partly`` within twice that, else ``not reproduced``."""
    tol = TOLERANCE[metric]
    if any(map(math.isnan, (low, high))):
        return "not reproduced"
    if low - tol <= paper_value <= high + tol:
        return "reproduced"
    if low - 2 * tol <= paper_value <= high + 2 * tol:
        return "partly"
    return "not reproduced"


def _row(table, setting, model, metric, condition, scheme, paper_value, per_seed) -> dict:
    values = [v for v in per_seed if v is not None and not math.isnan(v)]
    if values:
        ci = bootstrap_ci(values)
        mean, low, high, q = ci.estimate, ci.low, ci.high, iqm(values)
    else:
        mean = low = high = q = float("nan")
    return {
        "table": table,
        "setting": setting,
        "model": model,
        "metric": metric,
        "condition": condition,
        "scheme": scheme,
        "paper": paper_value,
        "mean": mean,
        "iqm": q,
        "ci_low": low,
        "ci_high": high,
        "n_seeds": len(values),
        "per_seed": [None if v is None else float(v) for v in per_seed],
        "verdict": verdict(metric, paper_value, low, high),
    }


def _by(results: list[dict], **match) -> list[dict]:
    out = []
    for r in results:
        if r is None:
            continue
        spec = r["spec"]
        if all(spec.get(k) == v for k, v in match.items()):
            out.append(r)
    return sorted(out, key=lambda r: r["spec"]["seed"])


def table_rows(results: list[dict], mode: str = "greedy") -> list[dict]:
    """Rows for Tables 1-4 and 6 from run results (``mode``: evaluate greedy or sampled)."""
    rows: list[dict] = []
    for scheme in ("episode", "rolling"):
        # Tables 3 and 4: success rate (and steps) with messages and with messages set to 0.
        for table, setting, numbers in (
            ("3", "6x6 FO", paper.TABLE_3),
            ("4", "6x6 PO vision 3", paper.TABLE_4),
        ):
            runs = _by(results, experiment=f"table{table}", scheme=scheme)
            if not runs:
                continue
            for n in numbers:
                ablate = "none" if n.condition == "messages" else "zero"
                key = f"{mode}/{ablate}"
                per_seed = [r["evaluations"][key][n.metric] for r in runs]
                rows.append(_row(table, setting, "ldc", n.metric, n.condition, scheme,
                                 n.value, per_seed))  # fmt: skip
        # Tables 1-2: P(action | message received), from the sampled evaluation.
        runs = _by(results, experiment="table3", scheme=scheme)
        if runs:
            for table, numbers, receiver in (("1", paper.TABLE_1, 0), ("2", paper.TABLE_2, 1)):
                for n in numbers:
                    message = int(n.condition.split(" receives ")[1].split(",")[0])
                    action = PAPER_ACTION_INDEX[n.condition.rsplit("action ", 1)[1]]
                    per_seed = []
                    for r in runs:
                        counts = np.asarray(
                            r["evaluations"]["sampled/none"]["protocol_counts"][receiver]
                        )
                        per_seed.append(float(conditional_distribution(counts)[message, action]))
                    rows.append(_row(table, "6x6 FO", "ldc", n.metric, n.condition, scheme,
                                     n.value, per_seed))  # fmt: skip
                # The labelling-free comparison: how much the action depends on the message.
                mi = [
                    independence(
                        r["evaluations"]["sampled/none"]["protocol_counts"][receiver]
                    ).mutual_information_bits
                    for r in runs
                ]
                rows.append(_row(table, "6x6 FO", "ldc", "mutual_information_bits",
                                 f"agent {receiver + 1}: message vs action",
                                 scheme, paper.implied_mutual_information(table), mi))  # fmt: skip
        # Table 6: converged to > 1% success (greedy), fraction of seeds.
        runs = _by(results, experiment="table6", scheme=scheme)
        for n in paper.TABLE_6:
            k = int(n.condition.split("0-")[1].split(",")[0]) + 1
            m = int(n.condition.split(", ")[1].split(" ")[0])
            cell = [r for r in runs if r["spec"]["message_range"] == k
                    and r["spec"]["message_count"] == m]  # fmt: skip
            if not cell:
                continue
            per_seed = [float(r["evaluations"]["greedy/none"]["success_rate"] > 0.01) for r in cell]
            rows.append(_row("6", "6x6 FO", "ldc", "converged", n.condition, scheme, n.value,
                             per_seed))  # fmt: skip
    return rows


def _fmt(value: float, metric: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if metric in ("success_rate", "p_action_given_message", "converged"):
        return f"{100 * value:.1f}%"
    return f"{value:.2f}"


def markdown_table(rows: list[dict], tables: tuple[str, ...] = ("3", "4", "6")) -> str:
    """Paper beside ours as a Markdown table (mean and 95% CI over seeds, per-seed values)."""
    lines = [
        "| table | scheme | setting | metric | condition | paper | ours (mean [95% CI]) "
        "| per seed | verdict |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if r["table"] not in tables:
            continue
        m = r["metric"]
        seeds = ", ".join(_fmt(v, m) for v in r["per_seed"])
        lines.append(
            f"| {r['table']} | {r['scheme']} | {r['setting']} | {m} | {r['condition']} | "
            f"{_fmt(r['paper'], m)} | {_fmt(r['mean'], m)} [{_fmt(r['ci_low'], m)}, "
            f"{_fmt(r['ci_high'], m)}] | {seeds} | {r['verdict']} |"
        )
    return "\n".join(lines)


README_START, README_END = "<!-- results:start -->", "<!-- results:end -->"


def update_readme(readme: Path, block: str) -> None:
    """Replace the text between the results markers of ``readme`` with ``block``."""
    text = readme.read_text()
    if README_START not in text or README_END not in text:
        raise ValueError(f"{readme} has no {README_START} ... {README_END} markers")
    head, rest = text.split(README_START, 1)
    _, tail = rest.split(README_END, 1)
    readme.write_text(f"{head}{README_START}\n{block}\n{README_END}{tail}")
