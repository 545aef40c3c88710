"""The measured effects of the ambiguity log (:mod:`plancomm.ambiguities`): each a sentence whose
numbers are read from the committed paper-budget runs (``data/results/paper``) when it is called,
never typed here; an effect whose runs are absent from the checkout says so, and importing this
module reads nothing.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable

from .experiments import RunSpec
from .records import RunRecord, mean_success


@functools.cache
def _committed(experiment: str) -> tuple[RunRecord, ...]:
    """The committed paper-budget runs of ``experiment`` (read and checked by
    :func:`plancomm.results.load_results`); () where the experiment is not committed."""
    from .results import load_results, paper_results_dir

    try:
        root = paper_results_dir()
    except ValueError:  # no data folder in this installation
        return ()
    return tuple(load_results(root, experiment))


@functools.cache
def _config(run_id: str) -> dict:
    """The ``config.json`` of a committed run, as JSON ({} where it has none)."""
    from .results import paper_results_dir

    path = paper_results_dir() / run_id / "config.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def _both_modes(runs) -> str:
    """'sampled / greedy' mean success of ``runs``, with the number of seeds."""
    if not runs:
        return "not run"
    return f"{mean_success(runs, 'sampled'):.1%} / {mean_success(runs, 'greedy'):.1%} ({len(runs)} seeds)"


def _select(runs, keep: Callable[[RunSpec], bool]) -> list[RunRecord]:
    return [r for r in runs if keep(r.spec)]


#: How the effects name the models.
_MODEL = {"nocomm": "no-comm", "ldc": "LDC", "ic": "Intention Communication"}


def _timelimit_cell(boot: bool, schedule: str) -> str:
    def keep(spec: RunSpec) -> bool:
        settings = dict(spec.settings)
        return (settings.get("bootstrap_truncation"), settings.get("lr_schedule")) == (
            boot,
            schedule,
        )

    return _both_modes(_select(_committed("timelimits"), keep))


def _learners() -> str:
    """Which committed experiments were trained with which reading of the learner (from each
    run's config.json)."""
    groups: dict[tuple, list[str]] = {}
    for name in (
        "baseline",
        "table3",
        "table4",
        "table5",
        "table5_3M",
        "table6",
        "tuning",
        "control",
        "control_long",
    ):
        kinds = {
            (_config(r.run_id).get("bootstrap_truncation"), _config(r.run_id).get("lr_schedule"))
            for r in _committed(name)
        }
        for kind in kinds:
            groups.setdefault(kind, []).append(name)
    if not groups:
        return "no committed runs in this checkout"
    words = {
        (False, "linear"): "time-outs terminal and the lr decayed over the run",
        (True, "constant"): "both corrections",
    }
    return "; ".join(
        f"{', '.join(names)} trained with {words.get(kind, f'bootstrap={kind[0]}, {kind[1]} lr')}"
        for kind, names in sorted(groups.items(), key=lambda kv: str(kv[0]))
    )


def timelimit_effect() -> str:
    if not _committed("timelimits"):
        return "measured in chapter 02, whose runs (timelimits) are not in this checkout"
    steps = _committed("timelimits")[0].spec.env_steps
    return (
        f"measured in chapter 02 (no-comm, 10 x 10 vision 2, rolling scheme, {steps:,} steps, "
        f"mean sampled / greedy success over seeds, read from data/results/paper/timelimits): "
        f"time-outs terminal with lr decayed over the run (the paper's reading) "
        f"{_timelimit_cell(False, 'linear')}, bootstrapped only {_timelimit_cell(True, 'linear')}, "
        f"constant lr only {_timelimit_cell(False, 'constant')}, both "
        f"{_timelimit_cell(True, 'constant')}; committed experiments: {_learners()}"
    )


def schedule_effect() -> str:
    if not _committed("timelimits"):
        return "measured in chapter 02 with the time-outs; its runs are not in this checkout"
    return (
        f"measured in chapter 02 with the time-outs (the 2 x 2 of 'time-outs', sampled / greedy "
        f"success): a constant lr alone {_timelimit_cell(False, 'constant')} against "
        f"{_timelimit_cell(False, 'linear')} for the paper's reading, both corrections "
        f"{_timelimit_cell(True, 'constant')}; a fixed decay horizon not measured; committed "
        f"experiments: {_learners()}"
    )


def _fixed_order_pairs(runs: tuple[RunRecord, ...]) -> list[str]:
    """Per model with runs both ways, greedy success with the goal order shuffled and fixed
    (10 x 10, rolling, from scratch)."""

    def pick(model: str, shuffled: bool) -> list[RunRecord]:
        return _select(
            runs,
            lambda s: (
                s.model == model
                and s.scheme == "rolling"
                and s.setting == "10x10 PO vision 2"
                and s.warm_start is None
                and s.shuffle_goals == shuffled
            ),
        )

    return [
        f"{name} {mean_success(pick(m, True), 'greedy'):.1%} shuffled "
        f"({len(pick(m, True))} seeds), {mean_success(pick(m, False), 'greedy'):.1%} fixed "
        f"({len(pick(m, False))} seeds)"
        for m, name in _MODEL.items()
        if pick(m, True) and pick(m, False)
    ]


def shuffle_effect() -> str:
    pairs = _fixed_order_pairs(_committed("table5"))
    if pairs:
        steps = _committed("table5")[0].spec.env_steps
        return (
            f"measured by Table 5's fixed-order row (10 x 10 vision 2, rolling, {steps:,} "
            f"steps, chapter 06), greedy success: " + "; ".join(pairs)
        )
    return "measured by Table 5's fixed-order row (chapter 06), not in this checkout"


def tuning_effect() -> str:
    if not _committed("tuning"):
        return "the tuning runs of chapter 06 are not in this checkout"
    parts, same = [], ("model", "setting", "scheme", "seed")
    for r in sorted(_committed("tuning"), key=lambda r: r.spec.model):
        spec = r.spec
        base = _select(
            _committed("table5_3M"),
            lambda s, spec=spec: all(getattr(s, k) == getattr(spec, k) for k in same),
        )
        base_lr = _config(base[0].run_id).get("lr") if base else None
        scheme_lr = f" {base_lr:g}" if base_lr is not None else ""
        parts.append(
            f"{_MODEL[spec.model]} {mean_success([r], 'sampled'):.1%} with lr_0 = "
            f"{spec.lr:g}, {mean_success(base, 'sampled'):.1%} with the scheme's{scheme_lr}"
        )
    return (
        "the success of the literal reading is not measured in the book; chapter 02 measures "
        "its wall-clock cost (one environment per forward pass), the reason for the batch; the "
        "paper's lr_0 = 1e-3 in the episode scheme is measured on Table 5's 10 x 10 grid "
        "(chapter 06, one seed per model, sampled success): " + "; ".join(parts)
    )


def length_effect() -> str:
    if not _committed("table5_3M"):
        return "measured in chapter 06, whose runs are not in this checkout"
    cells: dict[tuple, list[RunRecord]] = {}
    for r in _committed("table5_3M"):
        cells.setdefault((r.spec.model, r.spec.setting), []).append(r)
    sampled = [mean_success(rs, "sampled") for rs in cells.values()]
    steps = _committed("table5_3M")[0].spec.env_steps
    scratch = {}
    for r in _committed("table5"):
        s = r.spec
        if (s.scheme, s.shuffle_goals, s.warm_start, s.setting) == (
            "rolling",
            True,
            None,
            "10x10 PO vision 2",
        ):
            scratch.setdefault(s.model, []).append(r)
    later = "; ".join(
        f"{_MODEL[m]} {mean_success(rs, 'greedy'):.1%} ({len(rs)} seeds)"
        for m, rs in sorted(scratch.items())
    )
    length = f"{_committed('table5')[0].spec.env_steps:,}" if _committed("table5") else "Table 5's"
    return (
        f"with the paper's learner (the episode scheme) at the paper's {steps:,} steps the "
        f"mean sampled success of every Table 5 cell lies between {min(sampled):.1%} and "
        f"{max(sampled):.1%} (chapter 06 sets it beside the random policy's); with the "
        f"corrected learner (rolling) at the evidence-chosen {length} steps, greedy success on "
        f"10 x 10: {later or 'not committed yet'}"
    )


def mode_effect() -> str:
    runs = [
        r
        for r in _committed("table5")
        if r.spec.scheme == "rolling"
        and r.spec.setting in ("10x10 PO vision 2", "15x15 PO vision 2")
    ]
    gaps = [r.success("sampled") - r.success("greedy") for r in runs]
    if not gaps:
        return "both modes are evaluated in chapters 03 and 06"
    return (
        f"both modes are in the chapters and in summary.json; in Table 5's rolling runs "
        f"(chapter 06, {len(gaps)} runs) sampled success exceeds greedy success by "
        f"{100 * min(gaps):.1f} to {100 * max(gaps):.1f} points"
    )


def greedy_messages_effect() -> str:
    """Greedy against greedy-action evaluation of the talking runs that have both (Table 5
    and the control): how much picking the argmax message changes success."""
    parts = []
    for name, runs in (
        ("Table 5", _committed("table5")),
        ("the 12M control", _committed("control_long")),
    ):
        both = [
            r
            for r in runs
            if r.spec.model != "nocomm" and r.has("greedy") and r.has("greedy-actions")
        ]
        if both:
            gaps = [r.success("greedy-actions") - r.success("greedy") for r in both]
            parts.append(
                f"in {name}'s {len(both)} talking runs greedy-actions success minus "
                f"greedy success is {100 * min(gaps):.1f} to {100 * max(gaps):.1f} "
                "points"
            )
    if not parts:
        return "measured where greedy-actions is evaluated (Table 5, the control): not committed"
    return "; ".join(parts)
