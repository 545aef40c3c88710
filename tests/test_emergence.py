"""The emergence run of chapter 3: three arms on forced communication, trained in parallel
processes, measured the same way."""

import dataclasses

import pytest
import torch

from plancomm import emergence
from plancomm.config import Config, make_agent, seed_everything

LRS = {"nocomm": 1e-3, "ldc-pg": 3e-3, "ldc-st": 2e-3}


def test_the_three_configs_are_valid_and_differ_in_their_channel():
    configs = emergence.arm_configs(4_000, seed=3, lrs=LRS)
    assert list(configs) == list(emergence.ARMS)
    for arm, cfg in configs.items():
        assert isinstance(cfg, Config) and Config.from_dict(cfg.to_dict()) == cfg
        assert (cfg.total_env_steps, cfg.seed, cfg.scheme, cfg.lr) == (
            4_000,
            3,
            "rolling",
            LRS[arm],
        )
        assert cfg.env_config() == emergence.EMERGENCE_TASK
    assert not configs["nocomm"].talks
    talking = [configs["ldc-pg"], configs["ldc-st"]]
    assert [c.channel for c in talking] == ["discrete", "straight-through"]
    assert {(c.model, c.message_range, c.message_count) for c in talking} == {("ldc", 2, 4)}
    # nothing but the channel and its rate tells the two LDC arms apart
    same = dataclasses.replace(talking[1], channel="discrete", lr=talking[0].lr)
    assert same == talking[0]


def test_the_default_rates_come_from_the_committed_tuning():
    from plancomm.experiments import plans_learning_rates

    rates, chosen = emergence.arm_learning_rates(), plans_learning_rates()
    assert rates["nocomm"] == chosen[("forced", "nocomm")]
    assert rates["ldc-pg"] == rates["ldc-st"] == chosen[("forced", "ldc")]
    assert {a: c.lr for a, c in emergence.arm_configs(1_000).items()} == rates


@pytest.mark.parametrize("method", ["fork", pytest.param("spawn", marks=pytest.mark.slow)])
def test_the_parallel_trainer_is_deterministic_and_returns_curves_and_weights(method):
    configs = emergence.arm_configs(2_000, seed=1, lrs=LRS)
    first = emergence.train_arms(configs, jobs=2, start_method=method)
    again = emergence.train_arms(configs, jobs=2, start_method=method)
    assert list(first) == list(configs)
    for arm, run in first.items():
        assert run.config == configs[arm] and run.wall_s > 0
        assert run.curve[-1]["env_steps"] >= 2_000
        assert set(run.curve[0]) == set(emergence.CURVE_COLUMNS)
        strip = lambda curve: [{k: v for k, v in r.items() if k != "wall_s"} for r in curve]  # noqa: E731
        assert strip(run.curve) == strip(again[arm].curve)
        for name, tensor in run.state.items():
            assert torch.equal(tensor, again[arm].state[name])
        rebuilt = run.agent.state_dict()
        assert all(torch.equal(rebuilt[k], v) for k, v in run.state.items())
    # the weights moved: training happened in the workers, not only the seeding
    seed_everything(1)
    fresh = make_agent(configs["ldc-st"]).state_dict()
    assert any(not torch.equal(fresh[k], v) for k, v in first["ldc-st"].state.items())


def test_the_trainer_refuses_no_jobs():
    with pytest.raises(ValueError, match="jobs"):
        emergence.train_arms(emergence.arm_configs(1_000, lrs=LRS), jobs=0)


def test_the_measures_are_rates_and_bits_in_range():
    configs = emergence.arm_configs(1_000, lrs=LRS)
    for cfg in configs.values():
        seed_everything(0)
        m = emergence.measure_arm(make_agent(cfg), cfg, 64)
        assert 0.0 <= m["greedy"] <= 1.0 and 0.0 <= m["sampled"] <= 1.0
        if cfg.talks:
            assert 0.0 <= m["greedy, shuffled messages"] <= 1.0
            assert 0.0 < m["goal entropy bits"] <= torch.log2(torch.tensor(9.0)).item() + 1e-6
            assert 0.0 <= m["goal bits"] <= m["goal entropy bits"] + 1e-9
        else:
            assert m["greedy, shuffled messages"] is m["goal bits"] is None
    assert 0.0 < emergence.random_level(256) < 0.5


def test_the_verdict_separates_solved_from_taken_off_from_random():
    assert emergence.arm_verdict(0.95, 0.15) == emergence.SOLVED
    assert emergence.arm_verdict(0.40, 0.15) == emergence.ABOVE_RANDOM
    assert emergence.arm_verdict(0.16, 0.15) == emergence.AT_RANDOM
    assert emergence.arm_verdict(0.05, 0.15) == emergence.AT_RANDOM
