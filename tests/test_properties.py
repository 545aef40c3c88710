"""Property tests of the numerical building blocks: returns, GAE, the compaction of learning
curves and the confidence interval of a mean, over hypothesis-drawn inputs."""

import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from plancomm.a2c import discounted_returns, gae
from plancomm.runio import compact_metrics
from plancomm.stats import mean_ci

SETTINGS = settings(max_examples=100, deadline=None, database=None)
rewards = st.lists(st.floats(-1.0, 1.0, allow_nan=False, width=32), min_size=1, max_size=12)


@SETTINGS
@given(rewards, st.floats(0.0, 1.0), st.data())
def test_discounted_returns_are_the_discounted_sums_over_the_episode(r, gamma, data):
    t = len(r)
    length = data.draw(st.integers(1, t))
    rew = torch.tensor(r).view(t, 1)
    valid = (torch.arange(t) < length).float().view(t, 1)
    out = discounted_returns(rew, valid, gamma)[:, 0]
    for i in range(t):
        want = sum(gamma ** (k - i) * r[k] for k in range(i, length)) if i < length else 0.0
        assert out[i].item() == pytest.approx(want, abs=1e-4)


@SETTINGS
@given(rewards, st.floats(0.0, 0.999), st.data())
def test_gae_at_lambda_one_is_the_bootstrapped_return_minus_the_value(r, gamma, data):
    t = len(r)
    values = torch.tensor(
        data.draw(st.lists(st.floats(-2, 2, width=32), min_size=t * 2, max_size=t * 2))
    ).view(t, 1, 2)
    last = torch.tensor(
        data.draw(st.lists(st.floats(-2, 2, width=32), min_size=2, max_size=2))
    ).view(1, 2)
    rew = torch.tensor(r).view(t, 1)
    dones = torch.zeros(t, 1, dtype=torch.bool)
    adv = gae(rew, values, dones, last, gamma, 1.0)
    for i in range(t):
        ret = sum(gamma ** (k - i) * r[k] for k in range(i, t)) + gamma ** (t - i) * last[0]
        assert torch.allclose(adv[i, 0], ret - values[i, 0], atol=1e-3)
    # lambda = 0: the one-step TD error
    adv0 = gae(rew, values, dones, last, gamma, 0.0)
    nxt = torch.cat((values[1:, 0], last), 0)
    assert torch.allclose(adv0[:, 0], rew + gamma * nxt - values[:, 0], atol=1e-4)


@SETTINGS
@given(st.integers(1, 60), st.integers(1, 25), st.data())
def test_compaction_keeps_the_count_the_end_and_the_episode_weighted_success(n, rows, data):
    finished = data.draw(st.lists(st.integers(0, 5), min_size=n, max_size=n))
    success = data.draw(st.lists(st.floats(0, 1), min_size=n, max_size=n))
    metrics, episodes = [], 0
    for i in range(n):
        episodes += finished[i]
        metrics.append(
            {
                "update": i + 1,
                "env_steps": 100 * (i + 1),
                "episodes": episodes,
                "success_rate": success[i] if finished[i] else float("nan"),
                "loss": float(i),
            }
        )
    out = compact_metrics(metrics, rows)
    assert len(out) == min(n, rows)
    assert sum(r["updates"] for r in out) == n
    assert out[-1]["env_steps"] == 100 * n and out[-1]["episodes"] == episodes
    assert [r["env_steps"] for r in out] == sorted(r["env_steps"] for r in out)
    total = sum(s * f for s, f in zip(success, finished, strict=True))
    merged = sum(
        r["success_rate"] * (r["episodes"] - prev)
        for r, prev in zip(out, [0] + [r["episodes"] for r in out[:-1]], strict=True)
        if not math.isnan(r["success_rate"])
    )
    assert merged == pytest.approx(total, abs=1e-6)


@SETTINGS
@given(
    st.lists(st.floats(-10, 10, allow_nan=False), min_size=2, max_size=30),
    st.floats(-5, 5),
    st.floats(0.1, 10),
)
def test_the_mean_ci_is_centred_and_moves_with_the_data(values, shift, scale):
    ci = mean_ci(values)
    assert ci.estimate == pytest.approx(np.mean(values), abs=1e-9)
    assert ci.low <= ci.estimate <= ci.high
    assert ci.estimate - ci.low == pytest.approx(ci.high - ci.estimate, abs=1e-9)
    moved = mean_ci([scale * v + shift for v in values])
    assert moved.low == pytest.approx(scale * ci.low + shift, abs=1e-6)
    assert moved.high == pytest.approx(scale * ci.high + shift, abs=1e-6)
