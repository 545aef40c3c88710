"""Reading finished runs (``result.json`` + ``metrics.csv`` per run folder) into DataFrames
for the book's tables and figures."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .paths import data_dir
from .records import RunRecord, read
from .runio import read_metrics


def paper_results_dir() -> Path:
    """Where the committed paper-budget results live: ``data/results/paper``."""
    return data_dir() / "results" / "paper"


def load_results(root: Path, experiment: str | None = None) -> list[RunRecord]:
    """Every finished run under ``root`` (optionally of one experiment) as typed records
    (:func:`plancomm.records.read`), sorted by run id; a damaged record is a ValueError naming
    its file (``reproduce`` moves such a run aside)."""
    root = Path(root)
    pattern = f"{experiment}/*/*/result.json" if experiment else "*/*/*/result.json"
    paths = [p for p in sorted(root.glob(pattern)) if not p.parent.name.startswith(".")]
    found = [read(p) for p in paths]  # (".name.*" folders are unfinished)
    return sorted(found, key=lambda r: r.run_id)


#: The spec's fields every row of :func:`evaluations_frame` and :func:`curves_frame` carries.
SPEC_COLUMNS = (
    "experiment",
    "model",
    "setting",
    "scheme",
    "seed",
    "message_range",
    "message_count",
    "shuffle_goals",
    "warm_start",
    "lr",
    "env_steps",
)


def _spec_columns(record: RunRecord) -> dict:
    spec = {k: getattr(record.spec, k) for k in SPEC_COLUMNS}
    spec["trained_steps"] = record.env_steps  # (the spec's env_steps is the planned length)
    spec["settings"] = str(dict(record.spec.settings)) if record.spec.settings else ""
    return {**spec, "run_id": record.run_id}


def evaluations_frame(records: list[RunRecord]) -> pd.DataFrame:
    """The tidy table of results: one row per run and evaluation condition (``mode``,
    ``ablate``), with the run's spec as columns (``settings`` as text) and the condition's
    measurements. Every table and figure of results starts from it."""
    rows = []
    for r in records:
        for ev in r.evaluations.values():
            rows.append(
                {
                    **_spec_columns(r),
                    "mode": ev.mode,
                    "ablate": ev.ablate,
                    "episodes": ev.episodes,
                    "success_rate": ev.success_rate,
                    "avg_steps": ev.avg_steps,
                    "mean_return": ev.mean_return,
                    "train_wall_s": r.train_wall_s,
                }
            )
    return pd.DataFrame(rows)


def channel_columns(record: RunRecord) -> dict:
    """A run's channel record as table columns (NaN where it lacks one): the speakers' mean
    information about what only they see (bits), the held-out decoder's mean accuracy and the
    majority answer's, saturation and listening."""
    import math

    c = record.channel or {}

    def mean(key: str) -> float:
        values = c.get(key)
        return sum(values) / len(values) if values else math.nan

    return {
        "speaker_bits": mean("speaker_bits"),
        "decoded": mean("decoded"),
        "decoded_majority": mean("decoded_majority"),
        "saturation": c.get("saturation", math.nan),
        "listening": c.get("listening", math.nan),
    }


def channel_frame(records: list[RunRecord]) -> pd.DataFrame:
    """One row per run that records its channel's measures (a talking run of an experiment
    with ``channel_measures``), with its spec as columns: :func:`channel_columns`, and greedy
    minus sampled success in points (NaN where a mode was not evaluated). Runs without the
    record are left out."""
    import math

    def rate(r: RunRecord, mode: str) -> float:
        return r.success(mode) if r.has(mode) else math.nan

    return pd.DataFrame(
        [
            {
                **_spec_columns(r),
                **channel_columns(r),
                "greedy_minus_sampled": 100 * (rate(r, "greedy") - rate(r, "sampled")),
            }
            for r in records
            if r.channel
        ]
    )


def curves_frame(root: Path, records: list[RunRecord]) -> pd.DataFrame:
    """The learning curves (``metrics.csv``) of ``records``, one row per update."""
    frames = []
    for r in records:
        df = read_metrics(Path(root) / r.run_id / "metrics.csv", r.env_steps)
        for key, value in _spec_columns(r).items():
            if key != "env_steps":  # the curve's own column
                df[key] = value
        frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def binned_curves(curves: pd.DataFrame, bins: int = 40, by: tuple[str, ...] = ()) -> pd.DataFrame:
    """Learning curves averaged within ``bins`` equal env-step bins per run (so runs with
    different update sizes line up), each update weighted by the episodes it finished;
    columns ``env_steps`` (bin centre) and the metrics."""
    if curves.empty:
        return curves
    top = curves["env_steps"].max()
    edges = pd.interval_range(0, top * (1 + 1e-9), periods=bins)
    out = curves.assign(bin=pd.cut(curves["env_steps"], edges))
    # Weight each update by the episodes it finished: a rolling update that finished few
    # (early on, only quick successes can end) must not count as much as one that finished
    # many, or the first bins read far too high.
    finished = out.groupby("run_id")["episodes"].diff().fillna(out["episodes"])
    out = out.assign(_w=finished.clip(lower=0))
    metrics = ["success_rate", "mean_return", "mean_length"]
    for m in metrics:
        out[m] = out[m].fillna(0.0) * out["_w"]
    keys = ["run_id", *by, "seed", "bin"]
    sums = out.groupby(keys, observed=True)[[*metrics, "_w"]].sum()
    agg = sums[metrics].div(sums["_w"].where(sums["_w"] > 0), axis=0).reset_index()
    agg["env_steps"] = agg["bin"].map(lambda i: i.mid).astype(float)
    return agg.drop(columns="bin")


#: The plateau criterion: a run has flattened when its training success changes by less than
#: ``PLATEAU_TOLERANCE`` over the last ``PLATEAU_SPAN`` of its training (the success of the
#: last ``PLATEAU_WINDOW`` of env steps against that of the window ending where the span
#: starts, each weighted by the episodes it finished). :func:`plancomm.judgement.plateau_label`
#: reads these windows (and the one ending at 60% of the run) together with the task's random
#: level: a flat curve is "converged" only once it has taken off.
PLATEAU_SPAN, PLATEAU_WINDOW, PLATEAU_TOLERANCE = 0.2, 0.1, 0.02
#: Where the windows :func:`success_windows` measures end, as fractions of the run.
WINDOW_ENDS = (0.6, 0.8, 1.0)


def success_windows(
    curves: pd.DataFrame, ends: tuple[float, ...] = WINDOW_ENDS, window: float = PLATEAU_WINDOW
) -> pd.DataFrame:
    """Per run of ``curves`` (as :func:`curves_frame` gives them), the training success in the
    ``window`` of env steps ending at each fraction of ``ends`` of the run, each update weighted
    by the episodes it finished; NaN where a window finished no episode. Columns ``run_id`` and
    ``success_at_<end>`` (e.g. ``success_at_0.8``)."""
    if not 0 < window <= 1:
        raise ValueError(f"window must be in (0, 1], got {window!r}")
    bad = [e for e in ends if not window - 1e-12 <= e <= 1]
    if bad:
        raise ValueError(
            f"window ends {bad} do not fit a window of {window!r} in the run: "
            f"each must be in [{window}, 1]"
        )
    rows = []
    for run_id, run in curves.groupby("run_id", sort=True):
        run = run.sort_values("env_steps")
        finished = run["episodes"].diff().fillna(run["episodes"]).clip(lower=0)
        success = run["success_rate"].fillna(0.0) * finished
        steps = run["env_steps"] / float(run["env_steps"].max())  # fraction of the run
        row = {"run_id": run_id}
        for end in ends:
            inside = (steps > end - window + 1e-9) & (steps <= end + 1e-9)
            weight = float(finished[inside].sum())
            row[f"success_at_{end:g}"] = (
                float(success[inside].sum()) / weight if weight > 0 else float("nan")
            )
        rows.append(row)
    return pd.DataFrame(rows, columns=["run_id", *(f"success_at_{e:g}" for e in ends)])


def plateau(
    curves: pd.DataFrame,
    span: float = PLATEAU_SPAN,
    window: float = PLATEAU_WINDOW,
    tolerance: float = PLATEAU_TOLERANCE,
) -> pd.DataFrame:
    """Per run of ``curves`` (as :func:`curves_frame` gives them): training success in the
    window ending at ``1 - span`` of the run and in the last window, their difference, and
    whether the run has flattened (``|change| < tolerance``). A run whose windows hold no
    finished episode has NaN success and does not count as flattened. Flattened is not
    converged: a curve flat at the random level has not taken off
    (:func:`plancomm.judgement.plateau_label` tells the two apart)."""
    for name, value in (("span", span), ("window", window)):
        if not 0 < value <= 1:
            raise ValueError(f"{name} must be in (0, 1], got {value!r}")
    if window > 1 - span + 1e-12 and span < 1:
        raise ValueError(f"window {window!r} does not fit before the span's start {1 - span!r}")
    found = success_windows(curves, (1 - span, 1.0), window)
    before, last = found[f"success_at_{1 - span:g}"], found["success_at_1"]
    change = last - before
    return pd.DataFrame(
        {
            "run_id": found["run_id"],
            "success_before": before,
            "success_last": last,
            "change": change,
            "flattened": (change.abs() < tolerance).astype(bool),
        },
        columns=["run_id", "success_before", "success_last", "change", "flattened"],
    )
