"""Statistics for few-seed RL results: confidence intervals of a mean over seeds (Student-t,
which keeps its coverage at 5 seeds), bootstrap intervals (for the interquartile mean and
other statistics), the interquartile mean, and the test of independence and mutual
information behind the protocol tables (1-2).

Seeds of emergent-communication runs are often bimodal, so the book reports per-seed values
beside every mean. A small NumPy bootstrap replaces rliable (whose pins clash with pandas 3).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch


def iqm(values: Sequence[float] | np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50% of the values, 25% trimmed each side
    with fractional end points weighted (rliable trims whole values instead; the two agree
    when the number of values is a multiple of 4)."""
    x = np.sort(np.asarray(values, dtype=float).ravel())
    n = x.size
    if n == 0:
        raise ValueError("iqm of an empty sequence")
    lo, hi = 0.25 * n, 0.75 * n
    weights = np.clip(np.minimum(np.arange(1, n + 1), hi) - np.maximum(np.arange(n), lo), 0, 1)
    return float((weights * x).sum() / weights.sum())


@dataclass(frozen=True)
class Interval:
    """A point estimate with a bootstrap confidence interval."""

    estimate: float
    low: float
    high: float


@functools.lru_cache(maxsize=256)
def t_quantile(q: float, dof: int) -> float:
    """The ``q`` quantile of Student's t distribution with ``dof`` degrees of freedom, by
    bisection on its CDF (the density integrated numerically; exact to about 1e-7)."""
    if not 0 < q < 1 or dof < 1:
        raise ValueError(f"t_quantile needs q in (0, 1) and dof >= 1, got q={q!r}, dof={dof!r}")
    if q < 0.5:
        return -t_quantile(1 - q, dof)
    log_norm = math.lgamma((dof + 1) / 2) - math.lgamma(dof / 2) - 0.5 * math.log(dof * math.pi)

    def cdf(t: float) -> float:  # P(T <= t) for t >= 0: 1/2 plus the density from 0 to t
        x = np.linspace(0.0, t, 4001)
        density = np.exp(log_norm - (dof + 1) / 2 * np.log1p(x * x / dof))
        return 0.5 + float(np.sum((density[1:] + density[:-1]) / 2 * np.diff(x)))

    lo, hi = 0.0, 1.0
    while cdf(hi) < q:
        lo, hi = hi, hi * 2
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if cdf(mid) < q else (lo, mid)
    return (lo + hi) / 2


def mean_ci(values: Sequence[float] | np.ndarray, confidence: float = 0.95) -> Interval:
    """Student-t interval of the mean over ``values`` (one per seed): ``mean +- t s / sqrt(n)``.
    At 5 seeds it covers the true mean at the nominal rate where the percentile bootstrap
    covers it about 83% of the time (it is too narrow for so few values); NaN bounds for a
    single value, whose spread is unknown."""
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        raise ValueError("mean_ci of an empty sequence")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    mean = float(x.mean())
    if x.size < 2:
        return Interval(mean, float("nan"), float("nan"))
    half = (
        t_quantile(1 - (1 - confidence) / 2, x.size - 1) * float(x.std(ddof=1)) / math.sqrt(x.size)
    )
    return Interval(mean, mean - half, mean + half)


def bootstrap_ci(
    values: Sequence[float] | np.ndarray,
    statistic: Callable[[np.ndarray], float] = np.mean,
    confidence: float = 0.95,
    resamples: int = 5000,
    seed: int = 0,
) -> Interval:
    """Percentile bootstrap interval of ``statistic`` over ``values`` (e.g. one value per
    seed). Same inputs and seed, same interval."""
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        raise ValueError("bootstrap_ci of an empty sequence")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, x.size, size=(resamples, x.size))
    stats = np.array([statistic(x[row]) for row in idx])
    alpha = (1 - confidence) / 2
    return Interval(
        float(statistic(x)), float(np.quantile(stats, alpha)), float(np.quantile(stats, 1 - alpha))
    )


def stratified_bootstrap_ci(
    groups: Sequence[Sequence[float]],
    statistic: Callable[[np.ndarray], float] = np.mean,
    confidence: float = 0.95,
    resamples: int = 5000,
    seed: int = 0,
) -> Interval:
    """Bootstrap interval of ``statistic`` over the pooled values of several groups (e.g.
    seeds of several tasks), resampling within each group so every group keeps its size."""
    arrays = [np.asarray(g, dtype=float).ravel() for g in groups]
    if not arrays or any(a.size == 0 for a in arrays):
        raise ValueError("stratified_bootstrap_ci needs non-empty groups")
    rng = np.random.default_rng(seed)
    pooled = np.concatenate(arrays)
    stats = np.empty(resamples)
    for r in range(resamples):
        stats[r] = statistic(np.concatenate([a[rng.integers(0, a.size, a.size)] for a in arrays]))
    alpha = (1 - confidence) / 2
    return Interval(
        float(statistic(pooled)),
        float(np.quantile(stats, alpha)),
        float(np.quantile(stats, 1 - alpha)),
    )


@dataclass(frozen=True)
class Independence:
    """Pearson's chi-square test of independence and the mutual information of a table."""

    chi2: float
    dof: int
    p_value: float
    mutual_information_bits: float


def chi2_sf(x: float, dof: int) -> float:
    """Survival function of the chi-square distribution, ``P(X > x)``."""
    if dof <= 0:
        return float("nan")
    return float(torch.special.gammaincc(torch.tensor(dof / 2.0), torch.tensor(x / 2.0)))


def independence(counts: Sequence[Sequence[float]] | np.ndarray) -> Independence:
    """Test whether rows (e.g. the message received) and columns (the action taken) of a
    contingency table of counts are independent; rows or columns of zeros are dropped."""
    table = np.asarray(counts, dtype=float)
    if table.ndim != 2 or (table < 0).any():
        raise ValueError(f"counts must be a 2-d table of non-negative counts, got {table!r}")
    table = table[table.sum(1) > 0][:, table.sum(0) > 0]
    n = table.sum()
    if n == 0 or min(table.shape) < 2:
        return Independence(0.0, 0, float("nan"), 0.0)
    expected = table.sum(1, keepdims=True) * table.sum(0, keepdims=True) / n
    chi2 = float(((table - expected) ** 2 / expected).sum())
    dof = (table.shape[0] - 1) * (table.shape[1] - 1)
    p = table / n
    nz = p > 0
    mi = float((p[nz] * np.log2(p[nz] / (expected[nz] / n))).sum())
    return Independence(chi2, dof, chi2_sf(chi2, dof), max(mi, 0.0))


def conditional_distribution(counts: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """Rows of a count table normalised to probabilities (NaN for an empty row)."""
    table = np.asarray(counts, dtype=float)
    totals = table.sum(1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(totals > 0, table / totals, math.nan)


def difference_ci(
    a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray, confidence: float = 0.95
) -> Interval:
    """Welch's interval of ``mean(a) - mean(b)`` over independent seeds (unequal variances,
    Welch-Satterthwaite degrees of freedom); NaN bounds where either side has one value."""
    x, y = (np.asarray(v, dtype=float).ravel() for v in (a, b))
    if x.size == 0 or y.size == 0:
        raise ValueError("difference_ci needs at least one value on each side")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    diff = float(x.mean() - y.mean())
    if x.size < 2 or y.size < 2:
        return Interval(diff, float("nan"), float("nan"))
    vx, vy = x.var(ddof=1) / x.size, y.var(ddof=1) / y.size
    se = math.sqrt(vx + vy)
    if se == 0:
        return Interval(diff, diff, diff)
    dof = (vx + vy) ** 2 / (vx**2 / (x.size - 1) + vy**2 / (y.size - 1))
    half = t_quantile(1 - (1 - confidence) / 2, max(1, round(dof))) * se
    return Interval(diff, diff - half, diff + half)
