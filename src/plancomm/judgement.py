"""Judgements on learning curves, as small pure functions: has a run left the random level, and
has its curve stopped rising?

A curve flat at the random level has not converged: it has not taken off, and says nothing
about whether the task can be learned. So a run is labelled by two questions in turn:

1. *Taken off?* Its training success over the last tenth of the run must cover a real share
   (:data:`TAKEOFF_SHARE`) of the way from the random policy's success to the task's ceiling
   (the all-seeing oracle's, or a scripted team's): :func:`took_off`.
2. *Stopped rising?* Its success over the last tenth must differ from the tenth ending at 80% of
   the run by less than :data:`~plancomm.results.PLATEAU_TOLERANCE`, and must not have risen by
   twice that since the tenth ending at 60% (a slow climb of a point per decile is still a
   climb): :func:`plateau_label`.
"""

from __future__ import annotations

import math

from .results import PLATEAU_TOLERANCE

#: The share of the way from the random level to the ceiling a run must cover to count as
#: taken off: 10% (on a task whose oracle always succeeds and whose random policy never does,
#: 10 points of training success).
TAKEOFF_SHARE = 0.1
#: The labels of :func:`plateau_label`.
CONVERGED, NOT_CONVERGED, NOT_TAKEN_OFF = "converged", "not converged", "not taken off"
PLATEAU_LABELS = (CONVERGED, NOT_CONVERGED, NOT_TAKEN_OFF)


def _rate(name: str, value: float) -> float:
    if value is None or isinstance(value, bool) or not 0.0 <= float(value) <= 1.0:
        raise ValueError(f"{name} must be a success rate in [0, 1], got {value!r}")
    return float(value)


def takeoff_level(random_level: float, ceiling: float, share: float = TAKEOFF_SHARE) -> float:
    """The success a run must reach to have taken off: ``random + share (ceiling - random)``."""
    lo, hi = _rate("random_level", random_level), _rate("ceiling", ceiling)
    if hi <= lo:
        raise ValueError(f"ceiling {hi!r} must lie above the random level {lo!r}")
    if not 0.0 < share <= 1.0:
        raise ValueError(f"share must be in (0, 1], got {share!r}")
    return lo + share * (hi - lo)


def took_off(
    success: float, random_level: float, ceiling: float, share: float = TAKEOFF_SHARE
) -> bool:
    """Whether ``success`` has covered ``share`` of the way from ``random_level`` to
    ``ceiling`` (NaN, a window with no finished episode, has not)."""
    if success is None or (isinstance(success, float) and math.isnan(success)):
        return False
    return _rate("success", success) >= takeoff_level(random_level, ceiling, share)


def plateau_label(
    success_at_06: float,
    success_at_08: float,
    success_last: float,
    random_level: float,
    ceiling: float,
    tolerance: float = PLATEAU_TOLERANCE,
) -> str:
    """``"not taken off"`` unless the last tenth's training success has taken off
    (:func:`took_off`); then ``"converged"`` if it is within ``tolerance`` of the tenth ending
    at 80% of the run and less than ``2 * tolerance`` above the tenth ending at 60%, else
    ``"not converged"`` (still rising, or falling)."""
    if not took_off(success_last, random_level, ceiling):
        return NOT_TAKEN_OFF
    windows = (success_at_06, success_at_08)
    if any(w is None or (isinstance(w, float) and math.isnan(w)) for w in windows):
        return NOT_CONVERGED  # a window without a finished episode shows no plateau
    s06, s08 = (
        _rate(n, w) for n, w in zip(("success_at_06", "success_at_08"), windows, strict=True)
    )
    flat = abs(success_last - s08) < tolerance and success_last - s06 < 2 * tolerance
    return CONVERGED if flat else NOT_CONVERGED


def curve_label(curve, random_level: float, ceiling: float) -> str:
    """:func:`plateau_label` of one run's learning curve (a metrics DataFrame with ``env_steps``,
    ``episodes`` and ``success_rate``, as ``metrics.csv`` holds it), cut wherever it ends."""
    from .results import success_windows

    w = success_windows(curve.assign(run_id="run")).iloc[0]
    return plateau_label(
        w["success_at_0.6"], w["success_at_0.8"], w["success_at_1"], random_level, ceiling
    )


#: Two learning rates whose mean final greedy success differs by less than this are a tie,
#: settled by the steps they took to solve.
LR_TIE = 0.02


def pick_learning_rate(trials: list[tuple[float, float, float]], tie: float = LR_TIE) -> float:
    """The learning rate of a search, from ``(lr, final greedy success, env steps to solve)``
    per run (a run that never solved counts its step cap): the highest mean final greedy
    success over the seeds wins; rates within ``tie`` of the best are a tie, and the one that
    solved in the fewest mean steps among them wins (then the smaller rate)."""
    if not trials:
        raise ValueError("pick_learning_rate needs at least one (lr, success, steps) trial")
    by: dict[float, list[tuple[float, float]]] = {}
    for lr, success, steps in trials:
        by.setdefault(float(lr), []).append((_rate("success", success), float(steps)))
    mean = {
        lr: (sum(s for s, _ in v) / len(v), sum(n for _, n in v) / len(v)) for lr, v in by.items()
    }
    best = max(m[0] for m in mean.values())
    tied = [lr for lr, m in mean.items() if m[0] > best - tie]
    return min(tied, key=lambda lr: (mean[lr][1], lr))
