"""The plumbing of Chapter 2 (A2C and the no-communication baseline): where each setting of a run
comes from, the committed runs the chapter reads, and the small tables it shows (success per
seed, the mean with the range of the seeds, the gap between the two update schemes in points,
the gains of the two time-limit corrections). Every function takes data and returns data; the
chapter calls them so that what stays visible is the learner itself."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from . import paper
from .config import Config, field_docs

#: ``Config`` field -> its entry of Table 7 (:data:`plancomm.paper.HYPERPARAMETERS`).
TABLE7_FIELDS: dict[str, str] = {
    "lr": "lr_initial",
    "lr_final": "lr_final",
    "gamma": "gamma",
    "critic_coef": "critic_coef",
    "max_cycles": "max_episode_length",
    "frames": "frame_stack",
    "hidden": "hidden_dim",
    "layers": "hidden_layers",
    "message_coef": "message_coef",
    "horizon": "itgm_horizon",
}
#: ``Config`` fields whose value the paper's text (not Table 7) gives, and where.
FROM_TEXT: dict[str, str] = {
    "model": "text (Sections 4-5)",
    "grid_size": "text (Section 3.2)",
    "vision_range": "text (Sections 3.2, 4.4, 6)",
    "obs_encoding": "text (appendix)",
    "shuffle_goals": "text (Section 3.2)",
    "forced_communication": "text (appendix)",
    "scheme": "text (Section 3.3): 'episode'",
    "message_range": "text (Section 4), Table 6",
    "message_count": "text (Section 4), Table 6",
    "straight_through": "text (Section 5.3)",
    "lr_schedule": "text (Section 3.3): 'linear'",
}
#: What :func:`setting_source` says of a setting the paper does not state.
OURS = "ours (not in the paper)"
#: The two time-limit corrections of Section 4, as ``Config`` fields.
CORRECTIONS = ("bootstrap_truncation", "lr_schedule")
#: The cells of the time-limit study: ``(bootstrap_truncation, lr_schedule)`` -> name.
TIMELIMIT_NAMES: dict[tuple[bool, str], str] = {
    (False, "linear"): "the paper's reading",
    (True, "linear"): "bootstrap only",
    (False, "constant"): "constant lr only",
    (True, "constant"): "both (the rolling scheme)",
}


def setting_source(name: str, doc: str = "") -> str:
    """Where the value of the ``Config`` field ``name`` comes from: Table 7, the paper's text,
    or us (``doc``, the field's docstring, marks a later Table 7 field by naming it)."""
    if name == "lr_final":
        return "text (Section 3.3), not Table 7"
    if name in TABLE7_FIELDS:
        return "Table 7"
    if name in FROM_TEXT:
        return FROM_TEXT[name]
    return "Table 7" if "Table 7" in doc else OURS


def settings_table(configs: Mapping[str, Config]) -> pd.DataFrame:
    """Every field of ``Config``: its default, its value in each of ``configs`` (label ->
    config), where the value comes from (:func:`setting_source`), Table 7's value and the
    field's docstring, indexed by field."""
    docs = field_docs(Config)
    rows = []
    for f in dataclasses.fields(Config):
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        table7 = paper.HYPERPARAMETERS.get(TABLE7_FIELDS.get(f.name, ""), "")
        rows.append(
            {
                "field": f.name,
                "default": repr(default),
                **{label: repr(getattr(c, f.name)) for label, c in configs.items()},
                "source": setting_source(f.name, docs.get(f.name, "")),
                "Table 7": repr(table7) if table7 != "" else "",
                "description": docs.get(f.name, ""),
            }
        )
    return pd.DataFrame(rows).set_index("field")


def table7_departures(configs: Mapping[str, Config]) -> list[str]:
    """One line per Table 7 setting that a config of ``configs`` (label -> config) sets to
    another value than Table 7, e.g. ``"lr: Table 7 says 0.001; episode uses 0.003"``."""
    fields = {f.name for f in dataclasses.fields(Config)}
    lines = []
    for name, key in TABLE7_FIELDS.items():
        if name not in fields:
            continue
        t7 = paper.HYPERPARAMETERS[key]
        for label, c in configs.items():
            if getattr(c, name) != t7:
                lines.append(f"{name}: Table 7 says {t7!r}; {label} uses {getattr(c, name)!r}")
    return lines


def committed_runs(root: Path, experiment: str, expected: int) -> list:
    """The committed results of ``experiment`` under ``root`` (``results.load_results``); a
    ValueError naming the command that writes them if fewer than ``expected`` are present."""
    from .results import load_results

    runs = load_results(root, experiment)
    if len(runs) < expected:
        raise ValueError(
            f"{len(runs)} of the {expected} runs of {experiment!r} are in {root}: write them with "
            f"python -m plancomm reproduce --budget paper --only {experiment} --out {root}"
        )
    return runs


def timelimit_cell(result) -> str:
    """The name (:data:`TIMELIMIT_NAMES`) of the time-limit cell a run (its record) belongs
    to, from the settings its spec records."""
    settings = dict(result.spec.settings)
    return TIMELIMIT_NAMES[tuple(settings[k] for k in CORRECTIONS)]


def seed_summary(evals: pd.DataFrame, by: Iterable[str]) -> pd.DataFrame:
    """Per group of ``by`` (e.g. setting, scheme, mode) of an evaluations frame without
    ablations: the seeds, their mean success, the lowest and the highest seed, and the mean
    steps of the successful episodes. Groups keep their order of appearance."""
    by = list(by)
    evals = evals[evals["ablate"] == "none"] if "ablate" in evals else evals
    rows = []
    for key, g in evals.groupby(by, sort=False):
        steps = pd.to_numeric(g["avg_steps"]).dropna()
        rows.append(
            {
                **dict(zip(by, key if isinstance(key, tuple) else (key,), strict=True)),
                "seeds": len(g),
                "success rate": float(g["success_rate"].mean()),
                "lowest seed": float(g["success_rate"].min()),
                "highest seed": float(g["success_rate"].max()),
                "avg steps to success": float(steps.mean()) if len(steps) else np.nan,
            }
        )
    return pd.DataFrame(rows).set_index(by)


def per_seed_table(evals: pd.DataFrame) -> pd.DataFrame:
    """Success and average steps to success of every run, sampled and greedy side by side,
    indexed by setting, scheme and seed."""
    evals = evals.assign(avg_steps=pd.to_numeric(evals["avg_steps"]))
    wide = evals.pivot_table(
        index=["setting", "scheme", "seed"],
        columns="mode",
        values=["success_rate", "avg_steps"],
        sort=False,
    )
    wide.columns = [f"{mode} {metric.replace('_', ' ')}" for metric, mode in wide.columns]
    order = ["sampled success rate", "greedy success rate", "sampled avg steps", "greedy avg steps"]
    return wide[[c for c in order if c in wide]]


def ranges_separate(low_a: float, high_a: float, low_b: float, high_b: float) -> bool:
    """Whether two ranges of seeds, ``[low_a, high_a]`` and ``[low_b, high_b]``, do not
    overlap: every seed of one is above every seed of the other."""
    return bool(low_a > high_b or low_b > high_a)


def scheme_gaps(summary: pd.DataFrame) -> pd.DataFrame:
    """Per setting and mode of a :func:`seed_summary` by (setting, scheme, mode): the mean
    success of each scheme, the rolling-minus-episode gap in points, and whether the two
    ranges of seeds separate (:func:`ranges_separate`; None with fewer than two seeds, where
    a range is one value and says nothing of the spread)."""
    rows = []
    for (setting, mode), g in summary.groupby(level=["setting", "mode"], sort=False):
        e, r = g.xs("episode", level="scheme").iloc[0], g.xs("rolling", level="scheme").iloc[0]
        rows.append(
            {
                "setting": setting,
                "mode": mode,
                "seeds": int(min(e["seeds"], r["seeds"])),
                "episode": e["success rate"],
                "rolling": r["success rate"],
                "rolling - episode (points)": 100 * (r["success rate"] - e["success rate"]),
                "seed ranges separate": ranges_separate(
                    r["lowest seed"], r["highest seed"], e["lowest seed"], e["highest seed"]
                )
                if min(e["seeds"], r["seeds"]) >= 2
                else None,
            }
        )
    return pd.DataFrame(rows).set_index(["setting", "mode"])


def correction_gains(success: pd.DataFrame) -> pd.DataFrame:
    """The gains of the two time-limit corrections, in points, from a table of success (rows
    the names of :data:`TIMELIMIT_NAMES`, columns e.g. the evaluation modes): each correction
    alone and added to the other, both together, and their interaction (both minus the two
    gains alone); with each gain's share of the gain of both."""
    cell = {key: success.loc[name] for key, name in TIMELIMIT_NAMES.items()}
    paper_cell, both = cell[(False, "linear")], cell[(True, "constant")]
    boot, const = cell[(True, "linear")], cell[(False, "constant")]
    gains = pd.DataFrame(
        {
            "bootstrap alone": boot - paper_cell,
            "constant lr alone": const - paper_cell,
            "bootstrap, added to constant lr": both - const,
            "constant lr, added to bootstrap": both - boot,
            "both": both - paper_cell,
            "interaction": (both - paper_cell) - (boot - paper_cell) - (const - paper_cell),
        }
    ).T
    return pd.concat(
        {"gain (points)": 100 * gains, "share of both": gains / gains.loc["both"]}, axis=1
    )


def greedy_vs_sampled(evals: pd.DataFrame) -> dict[str, int]:
    """In how many runs (setting, scheme, seed) greedy success is below, equal to or above
    sampled success."""
    wide = evals.pivot_table(
        index=["setting", "scheme", "seed"], columns="mode", values="success_rate"
    )
    diff = wide["greedy"] - wide["sampled"]
    return {
        "runs": len(wide),
        "below": int((diff < 0).sum()),
        "equal": int((diff == 0).sum()),
        "above": int((diff > 0).sum()),
    }


def window_success(curves: pd.DataFrame, low: float, high: float) -> pd.Series:
    """Mean training success over the updates with ``low < env_steps <= high``, per run, then
    averaged over the runs of each (setting, scheme)."""
    w = curves[(curves["env_steps"] > low) & (curves["env_steps"] <= high)]
    per_run = w.groupby(["setting", "scheme", "run_id"])["success_rate"].mean()
    return per_run.groupby(["setting", "scheme"]).mean()


def first_crossing(binned: pd.DataFrame, level: float = 0.5) -> pd.Series:
    """Per run of binned learning curves, the env steps of the first bin whose success is
    above ``level`` (runs that never cross are absent)."""
    above = binned[binned["success_rate"] > level]
    return above.groupby("run_id")["env_steps"].min()


def lr_text(lr: float) -> str:
    """A learning rate written out to two significant digits (``0.00067``, not ``6.7e-04``)."""
    return np.format_float_positional(lr, precision=2, unique=False, fractional=False, trim="-")


def pct(x: float, digits: int = 1) -> str:
    """A rate as a percentage with ``digits`` decimals (``0.8526`` -> ``"85.3%"``)."""
    return f"{100 * x:.{digits}f}%"


def seed_range_text(row: Mapping) -> str:
    """A :func:`seed_summary` row's mean and range of seeds, e.g. ``"91.7% (seeds 89.0% to
    93.9%)"``; a single seed is its value alone."""
    if row["seeds"] < 2:
        return pct(row["success rate"])
    return f"{pct(row['success rate'])} (seeds {pct(row['lowest seed'])} to {pct(row['highest seed'])})"


def paper_ldc_success(settings: Iterable[str] = ("6x6 FO", "6x6 PO vision 3")) -> dict[str, float]:
    """The paper's LDC success with messages per setting (Tables 3 and 4, the only numbers it
    reports on 6 x 6); a setting the paper does not report is a ValueError."""
    found = {
        n.setting: n.value
        for n in paper.ALL_NUMBERS
        if n.model == "ldc" and n.metric == "success_rate" and n.condition == "messages"
    }
    missing = [s for s in settings if s not in found]
    if missing:
        raise ValueError(
            f"the paper reports no LDC success for {missing}; it does for {sorted(found)}"
        )
    return {s: found[s] for s in settings}


def spec_columns(spec) -> dict:
    """The columns that tie a live run's metrics rows to its spec (as ``results.curves_frame``
    gives them for committed runs): ``run_id``, ``setting``, ``scheme`` and ``seed``."""
    return {
        "run_id": spec.run_id,
        "setting": spec.setting,
        "scheme": spec.scheme,
        "seed": spec.seed,
    }


def mark_levels(fig, levels: Mapping[str, float], paper_values: Mapping[str, float]) -> None:
    """On every panel of a per-setting figure (``plots.plot_seed_results``): the reference
    lines ``levels`` (name -> y, e.g. the random policy and the oracle) in their
    ``plots.level_style``, and over each setting's tick a short line at ``paper_values[setting]``
    (the paper's LDC); all named once, in the legend beside the last panel."""
    from . import plots

    label = "the paper's LDC, with messages"
    style = plots.level_style(label)
    for ax in fig.axes:
        for i, tick in enumerate(ax.get_xticklabels()):
            if tick.get_text() in paper_values:
                ax.hlines(paper_values[tick.get_text()], i - 0.42, i + 0.42, zorder=4, **style)
        plots.draw_levels(ax, levels, legend=False)
    names = [*levels, label]
    plots.add_to_legend(fig.axes[-1], plots.level_handles(names), names)


def points(x: float) -> str:
    """A difference of success rates already in points, signed, one decimal (``+7.6``), and a
    difference that rounds to nothing written ``0.0`` rather than ``-0.0``."""
    return "0.0" if round(x, 1) == 0 else f"{x:+.1f}"
