"""Every judgement of the book, as small pure functions with tests: does our number reproduce
the paper's (:func:`verdict`), has a cell or a run left the random level (:func:`took_off`),
has a learning curve stopped rising (:func:`plateau_label`), which learning rate did a search
choose (:func:`pick_learning_rate`)? The report and the chapters call them and define none of
their own.

**Verdicts**, fixed before any run: around the paper's value ``p`` a metric has a tolerance
``tol = max(TOLERANCE[m], RELATIVE_TOLERANCE[m] |p|)``; *reproduced* when ``p`` lies within our
confidence interval widened by ``tol``, *partly* within twice that, else *not reproduced*.
Success rates are compared on the logit scale instead, with a tolerance of
:data:`LOGIT_TOLERANCE` (5 points of success at 50%), so that near 0 and 1 the tolerance
shrinks with the failure (or success) rate: 95.4% does not reproduce 99.9%, whose failure rate
is 46 times smaller, while 50% and 54% agree.

**Curves.** A flat learning curve is not a converged one:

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

#: The absolute floor of the tolerance around the paper's value, per metric (success rates:
#: see :data:`LOGIT_TOLERANCE`).
TOLERANCE = {
    "success_rate": 0.05,
    "avg_steps": 0.5,
    "p_action_given_message": 0.05,
    "converged": 0.2,
    "mutual_information_bits": 0.001,
}
#: The relative part of the tolerance, a fraction of ``|paper value|``, per metric.
RELATIVE_TOLERANCE = {
    "success_rate": 0.0,
    "avg_steps": 0.1,
    "p_action_given_message": 0.0,
    "converged": 0.0,
    "mutual_information_bits": 0.25,
}
#: Success rates are compared as ``logit(p)``, within this tolerance: at 50% it is the 5
#: points of ``TOLERANCE["success_rate"]``; near 0 or 1 it is a fixed ratio of the odds.
LOGIT_TOLERANCE = 0.2
#: Rates are clipped to ``[SUCCESS_EPS, 1 - SUCCESS_EPS]`` before the logit: a measured 0% or
#: 100% over a few thousand episodes means "under half a point from the edge", not infinity.
SUCCESS_EPS = 0.005
#: The verdicts a comparable row can get.
VERDICTS = ("reproduced", "partly", "not reproduced")
#: The verdict text of a cell that never left the random level.
NO_TAKEOFF = "no verdict: never left the random level"


def tolerance(metric: str, paper_value: float) -> float:
    """The tolerance around ``paper_value`` for ``metric``: ``max(TOLERANCE[metric],
    RELATIVE_TOLERANCE[metric] * |paper_value|)`` (success rates are judged on the logit
    scale by :func:`verdict`; this is their tolerance at 50%)."""
    if metric not in TOLERANCE:
        raise ValueError(
            f"unknown metric {metric!r}: tolerances are fixed for {', '.join(TOLERANCE)}"
        )
    return max(TOLERANCE[metric], RELATIVE_TOLERANCE[metric] * abs(paper_value))


def logit(p: float) -> float:
    """``log(p / (1 - p))`` of a rate clipped to ``[SUCCESS_EPS, 1 - SUCCESS_EPS]``."""
    q = min(max(float(p), SUCCESS_EPS), 1 - SUCCESS_EPS)
    return math.log(q / (1 - q))


def verdict(metric: str, paper_value: float, low: float, high: float) -> str:
    """``reproduced`` if the paper's value lies within our CI ``[low, high]`` widened by the
    metric's tolerance, ``partly`` within twice that, else ``not reproduced`` (a CI with NaN
    bounds, from a single seed, reproduces nothing). Success rates are compared on the logit
    scale (:data:`LOGIT_TOLERANCE`)."""
    tolerance(metric, paper_value)  # an unknown metric is a ValueError
    if any(map(math.isnan, (low, high))):
        return "not reproduced"
    if metric == "success_rate":
        p, lo, hi, tol = logit(paper_value), logit(low), logit(high), LOGIT_TOLERANCE
    else:
        p, lo, hi, tol = paper_value, low, high, tolerance(metric, paper_value)
    if lo - tol <= p <= hi + tol:
        return "reproduced"
    if lo - 2 * tol <= p <= hi + 2 * tol:
        return "partly"
    return "not reproduced"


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
    success: float, random_level: float, ceiling: float = 1.0, share: float = TAKEOFF_SHARE
) -> bool:
    """Whether ``success`` has covered ``share`` of the way from ``random_level`` to
    ``ceiling`` (by default 1, where the all-seeing oracle always succeeds; NaN, a window
    with no finished episode, has not)."""
    if success is None or (isinstance(success, float) and math.isnan(success)):
        return False
    return _rate("success", success) >= takeoff_level(random_level, ceiling, share)


def success_verdict(
    paper_value: float,
    low: float,
    high: float,
    sampled_success: float,
    random_success: float | None,
    ceiling: float = 1.0,
) -> str:
    """The verdict of a success cell: :data:`NO_TAKEOFF` where its mean sampled success has not
    taken off from ``random_success`` towards ``ceiling`` (:func:`took_off`; no check when
    ``random_success`` is None), else :func:`verdict` of its CI ``[low, high]``. The one rule
    every Table 5 cell is judged by, in the summary and in the chapters."""
    if random_success is not None and not took_off(sampled_success, random_success, ceiling):
        return NO_TAKEOFF
    return verdict("success_rate", paper_value, low, high)


def row_verdict(
    row, paper_value: float | None, sampled=None, random_success: float | None = None
) -> str:
    """The verdict of a report row (``ci_low``, ``ci_high``) against ``paper_value``: "-" with
    no paper number, :func:`verdict` alone with no ``sampled`` row, else
    :func:`success_verdict` with the sampled row's mean for the take-off check."""
    if paper_value is None:
        return "-"
    if sampled is None:
        return verdict("success_rate", paper_value, row["ci_low"], row["ci_high"])
    return success_verdict(
        paper_value, row["ci_low"], row["ci_high"], sampled["mean"], random_success
    )


def with_convergence(verdict_text: str, label: str) -> str:
    """``verdict_text`` with ", not converged" added when the cell's :func:`cell_label` is
    :data:`NOT_CONVERGED`: a number read off a curve still moving is a provisional one."""
    if label not in PLATEAU_LABELS:
        raise ValueError(f"label must be one of {PLATEAU_LABELS}, got {label!r}")
    return verdict_text + (", not converged" if label == NOT_CONVERGED else "")


def cell_verdict(
    row, paper_value: float | None, sampled, random_success: float | None, label: str
) -> str:
    """A table cell's verdict as the tables print it: :func:`row_verdict` of its greedy
    ``row`` (take-off read from its ``sampled`` row), with :func:`with_convergence` of its
    cell's plateau ``label``; "-" without a paper number."""
    text = row_verdict(row, paper_value, sampled, random_success)
    return text if paper_value is None else with_convergence(text, label)


def plateau_label(
    success_at_06: float,
    success_at_08: float,
    success_last: float,
    random_level: float,
    ceiling: float,
    tolerance: float = PLATEAU_TOLERANCE,
) -> str:
    """``"not taken off"`` unless the last tenth's training success has taken off
    (:func:`took_off`); then ``"converged"`` if it is within ``tolerance`` of the ceiling (no
    room left to rise: a run stopped soon after it solved the task), or within ``tolerance``
    of the tenth ending at 80% of the run and less than ``2 * tolerance`` above the tenth
    ending at 60%; else ``"not converged"`` (still rising, or falling)."""
    if not took_off(success_last, random_level, ceiling):
        return NOT_TAKEN_OFF
    if success_last >= _rate("ceiling", ceiling) - tolerance:
        return CONVERGED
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


def cell_label(labels) -> str:
    """The label of a cell from its seeds' :func:`plateau_label` (or :func:`curve_label`):
    ``"converged"`` when every seed has converged, ``"not taken off"`` when none has taken off,
    else ``"not converged"`` (some seed still rising or falling, or seeds that disagree)."""
    labels = list(labels)
    bad = [x for x in labels if x not in PLATEAU_LABELS]
    if not labels or bad:
        raise ValueError(f"cell_label needs seeds labelled with {PLATEAU_LABELS}, got {labels!r}")
    if all(x == CONVERGED for x in labels):
        return CONVERGED
    if all(x == NOT_TAKEN_OFF for x in labels):
        return NOT_TAKEN_OFF
    return NOT_CONVERGED


def reproduced_elsewhere(main_verdict: str, others) -> list[str]:
    """The conditions of ``others`` (condition -> verdict of the paper's number under it) that
    reproduce the paper's number where the main cell (the paper's own setting, verdict
    ``main_verdict``) does not; empty when the main cell reproduces it."""
    if main_verdict == "reproduced":
        return []
    return [condition for condition, v in dict(others).items() if v == "reproduced"]


def status(main_verdict: str, others) -> str:
    """Where a paper number stands: ``main_verdict`` (the cell trained as the paper did), and,
    where that is not *reproduced*, the conditions of ``others`` (condition -> verdict) that
    reproduce it: "not reproduced; reproduced only under A and B"."""
    under = reproduced_elsewhere(main_verdict, others)
    return main_verdict + (f"; reproduced only under {' and '.join(under)}" if under else "")


def sample_efficiency_verdict(steps, model: str) -> str:
    """Whether ``model`` is the most sample-efficient: ``steps`` maps each grid to
    {model: median env steps to a training-success level}, NaN or None where the model's runs
    never reached it. *reproduced* when, on every grid, ``model`` reached the level and no other
    model reached it in fewer steps; else *not reproduced*."""
    grids = dict(steps)
    if not grids or any(model not in per for per in grids.values()):
        raise ValueError(f"every grid of steps needs a value for {model!r}, got {grids!r}")

    def at(v) -> float:
        return math.inf if v is None or math.isnan(float(v)) else float(v)

    first = all(
        at(per[model]) < math.inf and at(per[model]) <= min(at(v) for v in per.values())
        for per in grids.values()
    )
    return "reproduced" if first else "not reproduced"


#: An interval bound within this of 0 counts as 0: a bootstrap over constant data gives
#: ``[-1e-17, 1e-17]``, which says nothing about a sign.
EFFECT_EPS = 1e-9
#: The word for an effect whose interval contains 0.
INDISTINGUISHABLE = "indistinguishable from 0"


def effect_sign(low: float, high: float, eps: float = EFFECT_EPS) -> str:
    """The sign an interval ``[low, high]`` supports: ``"positive"`` when it lies above 0,
    ``"negative"`` below, else :data:`INDISTINGUISHABLE` (NaN bounds, from one seed, too)."""
    if any(math.isnan(float(v)) for v in (low, high)):
        return INDISTINGUISHABLE
    if low > high:
        raise ValueError(f"an interval needs low <= high, got [{low!r}, {high!r}]")
    if low > eps:
        return "positive"
    if high < -eps:
        return "negative"
    return INDISTINGUISHABLE


def effect_ratio(
    a: tuple[float, float, float], b: tuple[float, float, float], eps: float = EFFECT_EPS
) -> float | None:
    """``a / b`` of two estimates given as ``(estimate, low, high)``, or None unless both
    intervals exclude 0 (:func:`effect_sign`): a ratio to an effect that may be 0 is no ratio."""
    if INDISTINGUISHABLE in (effect_sign(*a[1:], eps), effect_sign(*b[1:], eps)):
        return None
    return a[0] / b[0]


def effect_sentence(
    name: str, effect: tuple[float, float, float], unit: str = "", digits: int = 3
) -> str:
    """``name = +0.012 unit [95% CI +0.005, +0.020]: positive``, the sign from
    :func:`effect_sign` (or "indistinguishable from 0")."""
    est, low, high = effect
    unit = f" {unit}" if unit else ""
    return (
        f"{name} = {est:+.{digits}f}{unit} [95% CI {low:+.{digits}f}, {high:+.{digits}f}]: "
        f"{effect_sign(low, high)}"
    )


def compare_effects(
    name_a: str,
    a: tuple[float, float, float],
    name_b: str,
    b: tuple[float, float, float],
    eps: float = EFFECT_EPS,
) -> str:
    """One sentence comparing two effects given as ``(estimate, low, high)``: each one's sign
    (:func:`effect_sign`), and their ratio only where both intervals exclude 0
    (:func:`effect_ratio`); otherwise the sentence says which one is indistinguishable from 0
    and that the two have no ratio."""
    sign_a, sign_b = effect_sign(*a[1:], eps), effect_sign(*b[1:], eps)
    head = f"{name_a} is {sign_a} and {name_b} is {sign_b}"
    ratio = effect_ratio(a, b, eps)
    if ratio is not None:
        return f"{head}: {name_a} is {ratio:.1f} times {name_b}."
    zero = " and ".join(
        n for n, s in ((name_a, sign_a), (name_b, sign_b)) if s == INDISTINGUISHABLE
    )
    return f"{head}: with {zero} possibly 0, the two have no ratio."


def reference_band(low: float, high: float, silent: float, talking: float) -> str:
    """Where a learned team's interval ``[low, high]`` sits between two scripted teams on the
    same scale: one that never talks (``silent``) and one that talks (``talking``, above it).
    "below the silent team", "level with the silent team", "between the two", "level with the
    talking team", "above the talking team", or "undecided" where it spans both."""
    if not silent < talking:
        raise ValueError(
            f"the talking team must score above the silent one, got {talking!r} <= {silent!r}"
        )
    if high < silent:
        return "below the silent team"
    if low > talking:
        return "above the talking team"
    if low <= silent and high >= talking:
        return "undecided"
    if low <= silent:
        return "level with the silent team"
    if high >= talking:
        return "level with the talking team"
    return "between the two"
