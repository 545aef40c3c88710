"""Unit tests of the statistics (:mod:`plancomm.stats`) against hand computations and known
distributions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plancomm.stats import (
    Interval,
    bootstrap_ci,
    chi2_sf,
    conditional_distribution,
    independence,
    iqm,
    mean_ci,
    stratified_bootstrap_ci,
    t_quantile,
)


# ---------------------------------------------------------------------------- IQM
def test_iqm_hand_examples():
    assert iqm([1, 2, 3, 4]) == pytest.approx(2.5)  # mean of the middle two
    assert iqm(list(range(10))) == pytest.approx(4.5)
    assert iqm([4, 1, 3, 2]) == pytest.approx(2.5)  # order does not matter
    assert iqm(np.array([[3.0, 1.0], [2.0, 4.0]])) == pytest.approx(2.5)  # flattened
    assert iqm([7.0]) == pytest.approx(7.0)
    assert iqm([1, 2, 3, 4, 5, 6, 7, 1000]) == pytest.approx(4.5)  # the outlier is trimmed


def test_iqm_fractional_trimming():
    # n = 5: the middle 50% spans ranks 1.25..3.75, i.e. weights 0, 0.75, 1, 0.75, 0 (sum 2.5)
    values = [0, 1, 2, 10, 100]
    assert iqm(values) == pytest.approx((0.75 * 1 + 2 + 0.75 * 10) / 2.5)  # 4.1
    # n = 10 puts the cut inside ranks 2 and 7: 0..9 gives half of 2 and half of 7
    assert iqm([0, 0, 1, 3, 4, 5, 6, 8, 9, 9]) == pytest.approx(
        (0.5 * 1 + 3 + 4 + 5 + 6 + 0.5 * 8) / 5
    )


def test_iqm_of_empty_is_value_error():
    with pytest.raises(ValueError, match="empty"):
        iqm([])


# ---------------------------------------------------------------------------- mean over seeds
def _coverage(interval, n: int, reps: int = 2000, seed: int = 5) -> float:
    rng = np.random.default_rng(seed)
    hits = 0
    for r in range(reps):
        ci = interval(rng.normal(0.6, 0.1, size=n), r)
        hits += ci.low <= 0.6 <= ci.high
    return hits / reps


def test_the_mean_ci_keeps_its_coverage_at_5_seeds_where_the_bootstrap_does_not():
    # 2000 (600) repetitions: a binomial standard error of 0.5 (1.5) points on the coverage
    t = _coverage(lambda x, r: mean_ci(x), 5)
    boot = _coverage(lambda x, r: bootstrap_ci(x, resamples=400, seed=r), 5, reps=600)
    assert 0.93 <= t <= 0.97
    assert boot < 0.88  # the percentile bootstrap is too narrow for 5 values (about 83%)


def test_t_quantiles_match_the_tables():
    assert t_quantile(0.975, 4) == pytest.approx(2.776445, abs=1e-5)
    assert t_quantile(0.975, 1) == pytest.approx(12.706205, abs=1e-4)
    assert t_quantile(0.975, 30) == pytest.approx(2.042272, abs=1e-5)
    assert t_quantile(0.05, 9) == pytest.approx(-1.833113, abs=1e-5)
    with pytest.raises(ValueError, match="q in"):
        t_quantile(1.0, 3)


def test_mean_ci_of_one_value_has_no_width_to_give():
    ci = mean_ci([0.7])
    assert ci.estimate == 0.7 and np.isnan(ci.low) and np.isnan(ci.high)
    with pytest.raises(ValueError, match="empty"):
        mean_ci([])


# ---------------------------------------------------------------------------- bootstrap
def test_bootstrap_ci_covers_the_true_mean_at_about_the_nominal_rate():
    rng = np.random.default_rng(2024)
    hits, reps = 0, 300
    for r in range(reps):
        x = rng.normal(3.0, 2.0, size=20)
        ci = bootstrap_ci(x, resamples=300, seed=r)
        assert ci.low <= ci.estimate <= ci.high
        assert ci.estimate == pytest.approx(x.mean())
        hits += ci.low <= 3.0 <= ci.high
    assert 0.88 * reps <= hits <= 0.99 * reps


def test_bootstrap_ci_width_follows_the_confidence():
    x = np.random.default_rng(0).normal(size=40)
    wide = bootstrap_ci(x, confidence=0.99, resamples=1000)
    narrow = bootstrap_ci(x, confidence=0.5, resamples=1000)
    assert wide.low < narrow.low < narrow.high < wide.high
    # the 95% interval of a mean of 40 standard normals is about +-1.96/sqrt(40) = +-0.31
    mid = bootstrap_ci(x, resamples=1000)
    assert 0.4 < mid.high - mid.low < 0.85


def test_bootstrap_ci_same_seed_same_interval():
    x = [0.1, 0.5, 0.3, 0.9, 0.2]
    a, b = bootstrap_ci(x, seed=7, resamples=500), bootstrap_ci(x, seed=7, resamples=500)
    assert a == b
    assert isinstance(a, Interval)
    c = bootstrap_ci(x, seed=8, resamples=500)
    assert (c.low, c.high) != (a.low, a.high)


def test_bootstrap_ci_custom_statistic_and_constant_data():
    ci = bootstrap_ci([2.0] * 6, resamples=200)
    assert (ci.estimate, ci.low, ci.high) == (2.0, 2.0, 2.0)
    med = bootstrap_ci([1, 2, 3, 100], statistic=np.median, resamples=200)
    assert med.estimate == pytest.approx(2.5)
    assert 1 <= med.low <= med.high <= 100


def test_bootstrap_ci_rejects_empty_input_and_bad_confidence():
    with pytest.raises(ValueError, match="empty"):
        bootstrap_ci([])
    with pytest.raises(ValueError, match="confidence"):
        bootstrap_ci([1.0, 2.0], confidence=1.0)


def test_stratified_bootstrap_keeps_group_sizes():
    # group 0 is all zeros, group 1 a single one: if every resample keeps the group sizes
    # (3 and 1) the pooled mean is always 1/4 and the interval collapses onto it
    ci = stratified_bootstrap_ci([[0.0, 0.0, 0.0], [1.0]], resamples=300, seed=1)
    assert (ci.estimate, ci.low, ci.high) == (0.25, 0.25, 0.25)
    sizes = []
    stratified_bootstrap_ci(
        [[1, 2, 3], [10, 20]], statistic=lambda v: sizes.append(len(v)) or 0.0, resamples=50
    )
    assert set(sizes) == {5}
    # within-group resampling still varies
    ci = stratified_bootstrap_ci([[0.0, 1.0, 0.0, 1.0], [5.0, 6.0]], resamples=500, seed=0)
    assert ci.low < ci.estimate < ci.high
    assert ci.estimate == pytest.approx(13 / 6)


def test_stratified_bootstrap_same_seed_and_rejects_empty_groups():
    groups = [[0.1, 0.4, 0.3], [0.8, 0.9]]
    assert stratified_bootstrap_ci(groups, seed=3, resamples=200) == stratified_bootstrap_ci(
        groups, seed=3, resamples=200
    )
    with pytest.raises(ValueError):
        stratified_bootstrap_ci([[1.0], []])
    with pytest.raises(ValueError):
        stratified_bootstrap_ci([])


# ---------------------------------------------------------------------------- independence
def test_independence_2x2_by_hand():
    # expected counts are all 20: chi2 = 4 * 10^2 / 20 = 20 with 1 degree of freedom
    res = independence([[30, 10], [10, 30]])
    assert res.chi2 == pytest.approx(20.0)
    assert res.dof == 1
    assert res.p_value == pytest.approx(math.erfc(math.sqrt(10.0)), rel=1e-3)  # 7.74e-6
    assert res.p_value == pytest.approx(7.74e-6, rel=2e-3)
    # MI = 2 * (0.375 log2(0.375 / 0.25)) + 2 * (0.125 log2(0.125 / 0.25))
    mi = 2 * 0.375 * math.log2(1.5) + 2 * 0.125 * math.log2(0.5)
    assert res.mutual_information_bits == pytest.approx(mi)


def test_mutual_information_extremes():
    dep = independence([[50, 0], [0, 50]])
    assert dep.mutual_information_bits == pytest.approx(1.0)
    assert dep.chi2 == pytest.approx(100.0)  # n for a perfectly dependent 2x2 table
    ind = independence([[10, 20], [30, 60]])
    assert ind.mutual_information_bits == pytest.approx(0.0, abs=1e-12)
    assert ind.chi2 == pytest.approx(0.0, abs=1e-12)
    assert ind.p_value == pytest.approx(1.0)
    # a 2 x 5 table like Tables 1-2 (message x action): 4 degrees of freedom
    assert independence([[1, 2, 3, 4, 5], [5, 4, 3, 2, 1]]).dof == 4


def test_independence_drops_empty_rows_and_columns_and_rejects_bad_tables():
    a = independence([[30, 0, 10], [10, 0, 30], [0, 0, 0]])
    assert (a.chi2, a.dof) == (pytest.approx(20.0), 1)
    degenerate = independence([[5, 7]])
    assert degenerate.dof == 0
    assert math.isnan(degenerate.p_value)
    with pytest.raises(ValueError):
        independence([[1, -1], [2, 3]])
    with pytest.raises(ValueError):
        independence([1, 2, 3])


@pytest.mark.parametrize(
    ("x", "dof", "p"),
    [
        (3.841459, 1, 0.05),
        (5.991465, 2, 0.05),
        (6.634897, 1, 0.01),
        (9.487729, 4, 0.05),
        (2.0, 2, math.exp(-1.0)),
        (0.0, 3, 1.0),
    ],
)
def test_chi2_sf_known_quantiles(x, dof, p):
    assert chi2_sf(x, dof) == pytest.approx(p, rel=1e-3)


def test_chi2_sf_rounded_quantiles_and_bad_dof():
    assert chi2_sf(3.841, 1) == pytest.approx(0.05, abs=2e-4)
    assert chi2_sf(5.991, 2) == pytest.approx(0.05, abs=2e-4)
    assert math.isnan(chi2_sf(1.0, 0))


def test_conditional_distribution_normalises_rows():
    got = conditional_distribution([[1, 3], [0, 0], [2, 2]])
    np.testing.assert_allclose(got[0], [0.25, 0.75])
    assert np.isnan(got[1]).all()
    np.testing.assert_allclose(got[2], [0.5, 0.5])


def test_welchs_interval_of_a_difference():
    import pytest

    from plancomm.stats import difference_ci

    d = difference_ci([1, 2, 3, 4, 5], [0, 1, 2, 3, 4])  # se 1, 8 degrees of freedom
    assert d.estimate == pytest.approx(1.0)
    assert (d.low, d.high) == pytest.approx((1 - 2.306, 1 + 2.306), abs=1e-3)
    one = difference_ci([1.0], [0.0, 1.0])
    assert one.estimate == pytest.approx(0.5) and one.low != one.low  # NaN: spread unknown
    with pytest.raises(ValueError, match="at least one value"):
        difference_ci([], [1.0])
