"""Unit tests of the A2C training code (:mod:`plancomm.train`): message timing and ablations in
the Runner, returns, GAE and the loss against hand computations, the learning-rate schedule,
the Config, determinism, run folders, and one learning test that could fail.

Expected values are worked out by hand from the paper (Sections 3.3 and 4, Table 7) and the
documented rules, never copied from a run of the code.
"""

from __future__ import annotations

import ast
import csv
import dataclasses
import json
import math
from pathlib import Path

import pytest
import torch

from plancomm.agents import LDCAgent, NoCommAgent
from plancomm.env.core import GridConfig
from plancomm.rollout import RandomPolicy, run_episodes
from plancomm.train import (
    Config,
    Runner,
    a2c_loss,
    collect_episodes,
    collect_rollout,
    discounted_returns,
    evaluate,
    gae,
    linear_lr,
    load_run,
    make_agent,
    save_run,
    train,
)

torch.set_num_threads(1)

SRC = Path(__file__).resolve().parents[1] / "src" / "plancomm"


def tiny(**kw) -> Config:
    """A small, fast configuration."""
    base = dict(
        model="ldc", grid_size=4, max_cycles=20, num_envs=8, total_env_steps=1000,
        frames=2, hidden=16, eval_episodes=16,
    )  # fmt: skip
    base.update(kw)
    return Config(**base)


def make_runner(ablate="none", num_envs=16, seed=0, **kw) -> Runner:
    cfg = tiny(num_envs=num_envs, **kw)
    torch.manual_seed(seed)
    return Runner(make_agent(cfg), cfg, num_envs, seed=seed, ablate=ablate)


def play(runner: Runner, steps: int, autoreset: bool = False) -> list[dict]:
    runner.reset()
    return [runner.step(autoreset=autoreset) for _ in range(steps)]


# ---------------------------------------------------------------------------- message timing
@pytest.mark.parametrize(("k", "m"), [(2, 1), (5, 3)])
def test_message_sent_at_t_is_received_by_the_teammate_at_t_plus_1(k, m):
    """Section 4: m_t^(i) is broadcast to agent j for use at t+1; pi(. | o_t^(i), m_{t-1}^(j))."""
    runner = make_runner(message_range=k, message_count=m, max_cycles=50)
    recs = play(runner, 6)
    sent = torch.stack([r["messages"] for r in recs])
    assert sent.shape == (6, 16, 2, m)
    assert len(set(sent.flatten().tolist())) == k  # messages vary: the check below means something
    for t in range(5):
        for i, j in ((0, 1), (1, 0)):
            assert torch.equal(recs[t]["messages"][:, i], recs[t + 1]["received"][:, j])
    # and Runner.received() between steps says the same
    heard = runner.received()
    assert torch.equal(heard[:, 0], recs[-1]["messages"][:, 1])
    assert torch.equal(heard[:, 1], recs[-1]["messages"][:, 0])


def test_nothing_is_received_at_an_episodes_first_step():
    runner = make_runner(max_cycles=50)
    recs = play(runner, 4)
    assert int(recs[0]["received"].abs().sum()) == 0
    assert int(sum(int(r["messages"].sum()) for r in recs)) > 0  # ones were sent meanwhile
    runner.reset()  # a new batch of episodes: nothing received, frame stacks restarted
    assert int(runner.received().abs().sum()) == 0
    d = runner.core.config.obs_dim
    torch.testing.assert_close(runner.stack.buffer[..., -d:], runner.core.observe())
    assert float(runner.stack.buffer[..., :-d].abs().sum()) == 0.0
    rec = runner.step(autoreset=False)
    assert int(rec["received"].abs().sum()) == 0


def test_autoreset_clears_messages_and_restarts_frame_stacks():
    runner = make_runner(num_envs=12, max_cycles=3, frames=3)
    d = runner.core.config.obs_dim
    runner.reset()
    resets = ones_at_reset = 0
    prev = runner.step(autoreset=True)
    for _ in range(8):
        done = prev["done"]
        obs_now = runner.core.observe()
        buf = runner.stack.buffer.clone()
        rec = runner.step(autoreset=True)
        if bool(done.any()):
            resets += int(done.sum())
            ones_at_reset += int(prev["messages"][done].sum())
            # the finished episodes' successors: nothing heard, stack = zeros + first frame
            assert int(rec["received"][done].abs().sum()) == 0
            assert float(rec["stack"][done][..., :-d].abs().sum()) == 0.0
            torch.testing.assert_close(rec["stack"][done][..., -d:], obs_now[done])
            torch.testing.assert_close(buf[done], rec["stack"][done])
        keep = ~done
        # the others: the teammate's message and one more frame
        assert torch.equal(rec["received"][keep], prev["messages"][keep].flip(1))
        expected = torch.cat((prev["stack"][keep][..., d:], obs_now[keep]), dim=-1)
        torch.testing.assert_close(rec["stack"][keep], expected)
        prev = rec
    assert resets >= 12  # max_cycles 3: every env restarted at least once
    assert ones_at_reset > 0  # some of the cleared messages were ones


def test_autoreset_restarts_the_environment():
    runner = make_runner(num_envs=6, max_cycles=2)
    runner.reset()
    runner.step(autoreset=True)
    rec = runner.step(autoreset=True)  # t = 2 = max_cycles: every episode ended
    assert bool(rec["done"].all())
    assert runner.core.t.tolist() == [0] * 6


# ---------------------------------------------------------------------------- ablations
def test_ablate_zero_and_one_replace_every_received_message():
    for ablate, value in (("zero", 0), ("one", 1)):
        runner = make_runner(ablate=ablate, message_range=5, message_count=3, max_cycles=50)
        recs = play(runner, 6)
        assert len(set(torch.cat([r["messages"].flatten() for r in recs]).tolist())) == 5
        for r in recs:
            assert bool((r["received"] == value).all()), ablate


def test_ablate_shuffle_hears_another_environments_messages():
    n = 6
    runner = make_runner(ablate="shuffle", num_envs=n, message_range=5, message_count=3,
                         max_cycles=50)  # fmt: skip
    recs = play(runner, 8)
    true_heard = [r["messages"].flip(1) for r in recs]  # agent i hears agent j's message
    source = {}
    for b in range(n):
        candidates = [
            c for c in range(n)
            if all(torch.equal(recs[t + 1]["received"][b], true_heard[t][c]) for t in range(7))
        ]  # fmt: skip
        assert len(candidates) == 1, (b, candidates)
        source[b] = candidates[0]
    assert all(source[b] != b for b in range(n))  # a derangement: nobody hears its own
    assert sorted(source.values()) == list(range(n))  # a permutation of the environments


def test_ablate_random_draws_symbols_independent_of_the_true_ones():
    runner = make_runner(ablate="random", num_envs=32, message_range=5, message_count=3,
                         max_cycles=50)  # fmt: skip
    recs = play(runner, 20)
    got = torch.stack([r["received"] for r in recs[1:]])
    true = torch.stack([r["messages"].flip(1) for r in recs[:-1]])
    assert int(got.min()) >= 0
    assert int(got.max()) <= 4
    assert set(got.flatten().tolist()) == {0, 1, 2, 3, 4}
    agree = float((got == true).float().mean())
    assert agree < 0.4  # chance agreement is about 1/5; the true messages would give 1
    binary = make_runner(ablate="random", num_envs=32, max_cycles=50)
    recs = play(binary, 10)
    got = torch.stack([r["received"] for r in recs])
    assert set(got.flatten().tolist()) == {0, 1}


def test_unknown_ablation_is_a_value_error():
    cfg = tiny()
    with pytest.raises(ValueError, match="ablate"):
        Runner(make_agent(cfg), cfg, 4, seed=0, ablate="silence")


def test_evaluate_protocol_counts_follow_the_ablation():
    cfg = tiny(max_cycles=15)
    torch.manual_seed(0)
    agent = make_agent(cfg)
    for ablate, empty_row in (("zero", 1), ("one", 0)):
        r = evaluate(agent, cfg, 64, seed=1, ablate=ablate, record_protocol=True)
        counts = torch.tensor(r["protocol_counts"])  # (agent, message, action)
        assert counts.shape == (2, 2, 5)
        assert int(counts[:, empty_row].sum()) == 0
        # one (message, action) pair per agent per step of every episode but its first,
        # where nothing has been received yet
        total_steps = round(r["mean_length"] * r["episodes"]) - r["episodes"]
        assert counts[0].sum().item() == counts[1].sum().item() == total_steps
        assert r["ablate"] == ablate


# ---------------------------------------------------------------------------- returns
def test_discounted_returns_by_hand():
    g = 0.99
    rewards = torch.tensor([[-0.01, -0.01], [-0.01, 0.99], [0.99, 5.0]])  # (T, B)
    valid = torch.tensor([[1.0, 1.0], [1.0, 1.0], [1.0, 0.0]])  # env 1 ended at t = 1
    got = discounted_returns(rewards, valid, g)
    e0_2 = 0.99
    e0_1 = -0.01 + g * e0_2
    e0_0 = -0.01 + g * e0_1
    e1_1 = 0.99
    e1_0 = -0.01 + g * e1_1
    expected = torch.tensor([[e0_0, e1_0], [e0_1, e1_1], [e0_2, 0.0]])
    torch.testing.assert_close(got, expected)
    assert abs(e0_0 - 0.950399) < 1e-9  # -0.01 + 0.99 (-0.01 + 0.99 * 0.99)


def test_discounted_returns_gamma_one_sums_rewards():
    rewards = torch.tensor([[1.0], [2.0], [3.0], [4.0]])
    valid = torch.tensor([[1.0], [1.0], [1.0], [0.0]])
    torch.testing.assert_close(
        discounted_returns(rewards, valid, 1.0), torch.tensor([[6.0], [5.0], [3.0], [0.0]])
    )


def test_gae_by_hand_with_a_done_in_the_middle():
    gamma, lam = 0.9, 0.5
    rewards = torch.tensor([[1.0], [2.0], [3.0]])  # (T=3, B=1)
    values = torch.tensor([[[0.5]], [[1.0]], [[2.0]]])  # (T, B, agents=1)
    dones = torch.tensor([[False], [True], [False]])
    last = torch.tensor([[4.0]])
    # t=2: delta = 3 + 0.9 * 4 - 2 = 4.6;             A2 = 4.6
    # t=1: done, no bootstrap: delta = 2 - 1 = 1;      A1 = 1 (nothing from t=2)
    # t=0: delta = 1 + 0.9 * 1 - 0.5 = 1.4;            A0 = 1.4 + 0.9 * 0.5 * 1 = 1.85
    got = gae(rewards, values, dones, last, gamma, lam)
    torch.testing.assert_close(got, torch.tensor([[[1.85]], [[1.0]], [[4.6]]]))
    # lambda = 1: A + V is the discounted return, bootstrapped with last_value after the end
    # G2 = 3 + 0.9 * 4 = 6.6; G1 = 2 (episode ended); G0 = 1 + 0.9 * 2 = 2.8
    got1 = gae(rewards, values, dones, last, gamma, 1.0) + values
    torch.testing.assert_close(got1, torch.tensor([[[2.8]], [[2.0]], [[6.6]]]))
    # lambda = 0: one-step TD errors
    got0 = gae(rewards, values, dones, last, gamma, 0.0)
    torch.testing.assert_close(got0, torch.tensor([[[1.4]], [[1.0]], [[4.6]]]))


def test_gae_lambda_one_is_bootstrapped_discounted_return_per_agent():
    gamma = 0.99
    T, B = 4, 3
    gen = torch.Generator().manual_seed(0)
    rewards = torch.randn(T, B, generator=gen)
    values = torch.randn(T, B, 2, generator=gen)
    last = torch.randn(B, 2, generator=gen)
    dones = torch.zeros(T, B, dtype=torch.bool)
    got = gae(rewards, values, dones, last, gamma, 1.0) + values
    for b in range(B):
        for a in range(2):
            for t in range(T):
                g = sum(gamma**k * float(rewards[t + k, b]) for k in range(T - t))
                g += gamma ** (T - t) * float(last[b, a])
                assert abs(float(got[t, b, a]) - g) < 1e-5


# ---------------------------------------------------------------------------- the loss
def _loss_batch(m_count=2, k=3, seed=0):
    gen = torch.Generator().manual_seed(seed)
    T, B, D = 3, 2, 8
    batch = {
        "stack": torch.randn(T, B, 2, D, generator=gen),
        "received": torch.randint(0, k, (T, B, 2, m_count), generator=gen),
        "actions": torch.randint(0, 5, (T, B, 2), generator=gen),
        "messages": torch.randint(0, k, (T, B, 2, m_count), generator=gen),
        "returns": torch.randn(T, B, 2, generator=gen),
        "valid": torch.tensor([[True, True], [True, False], [False, False]]),
    }
    # poison the invalid steps: they must not enter the loss
    invalid = ~batch["valid"]
    batch["returns"][invalid] = 1e6
    batch["stack"][invalid] = 1e3
    return batch


def _log_softmax(logits):
    return logits - logits.logsumexp(-1, keepdim=True)


def _grads(agent):
    return [p.grad.clone() for p in agent.parameters()]


def test_a2c_loss_matches_the_formula_for_ldc():
    cfg = Config(model="ldc", grid_size=3, frames=1, hidden=8, message_range=3, message_count=2,
                 critic_coef=0.5, message_coef=0.1, entropy_coef=0.01,
                 message_entropy_coef=0.02)  # fmt: skip
    torch.manual_seed(0)
    agent = make_agent(cfg)
    batch = _loss_batch()
    loss, parts, count = a2c_loss(agent, batch, cfg)
    assert count == 3  # three valid (step, env) entries
    agent.zero_grad()
    loss.backward()
    got_grads = _grads(agent)

    rows = [(0, 0), (0, 1), (1, 0)]
    pick = lambda name: torch.stack([batch[name][t, b] for t, b in rows])  # noqa: E731
    out = agent(pick("stack"), pick("received"))
    g, v = pick("returns"), out.value
    adv = g - v.detach()
    lp_all = _log_softmax(out.action_logits)
    lp = lp_all.gather(-1, pick("actions").unsqueeze(-1)).squeeze(-1)
    ent = -(lp_all.exp() * lp_all).sum(-1)
    mlp_all = _log_softmax(out.message_logits)
    mlp = mlp_all.gather(-1, pick("messages").unsqueeze(-1)).squeeze(-1).sum(-1)  # sum over k
    ment = -(mlp_all.exp() * mlp_all).sum(-1)
    actor = -(adv * lp).mean()
    critic = ((g - v) ** 2).mean()
    message = -(adv * mlp).mean()
    expected = actor + 0.5 * critic - 0.01 * ent.mean() + 0.1 * message - 0.02 * ment.mean()
    torch.testing.assert_close(loss, expected)
    assert parts["actor_loss"] == pytest.approx(actor.item(), rel=1e-5)
    assert parts["critic_loss"] == pytest.approx(critic.item(), rel=1e-5)
    assert parts["message_loss"] == pytest.approx(message.item(), rel=1e-5)
    assert parts["entropy"] == pytest.approx(ent.mean().item(), rel=1e-5)
    assert parts["loss"] == pytest.approx(expected.item(), rel=1e-5)
    agent.zero_grad()
    expected.backward()  # same gradients: in particular the advantage is detached
    for a, b in zip(got_grads, _grads(agent), strict=True):
        torch.testing.assert_close(a, b)


def test_a2c_loss_matches_the_formula_for_nocomm():
    cfg = Config(model="nocomm", grid_size=3, frames=1, hidden=8, critic_coef=0.5,
                 entropy_coef=0.0)  # fmt: skip
    torch.manual_seed(1)
    agent = make_agent(cfg)
    batch = _loss_batch(m_count=1, k=2, seed=3)
    loss, parts, count = a2c_loss(agent, batch, cfg)
    assert count == 3
    assert "message_loss" not in parts
    rows = [(0, 0), (0, 1), (1, 0)]
    pick = lambda name: torch.stack([batch[name][t, b] for t, b in rows])  # noqa: E731
    out = agent(pick("stack"))
    g, v = pick("returns"), out.value
    lp = _log_softmax(out.action_logits).gather(-1, pick("actions").unsqueeze(-1)).squeeze(-1)
    expected = -((g - v.detach()) * lp).mean() + 0.5 * ((g - v) ** 2).mean()
    torch.testing.assert_close(loss, expected)


def test_a2c_loss_advantage_is_detached_from_the_critic():
    # without the critic and entropy terms the critic head gets no gradient at all
    cfg = Config(model="ldc", grid_size=3, frames=1, hidden=8, critic_coef=0.0,
                 entropy_coef=0.0)  # fmt: skip
    torch.manual_seed(0)
    agent = make_agent(cfg)
    loss, _, _ = a2c_loss(agent, _loss_batch(m_count=1, k=2), cfg)
    loss.backward()
    assert float(agent.critic.weight.grad.abs().max()) == 0.0
    assert float(agent.actor.weight.grad.abs().max()) > 0.0
    assert float(agent.speaker.weight.grad.abs().max()) > 0.0


# ---------------------------------------------------------------------------- collection
def test_collect_episodes_marks_each_episode_and_its_returns():
    runner = make_runner(num_envs=10, max_cycles=12)
    batch = collect_episodes(runner)
    valid, done, reward = batch["valid"], batch["done"], batch["reward"]
    T = valid.shape[0]
    assert T <= 12
    for b in range(10):
        steps = int(valid[:, b].sum())
        assert bool(valid[:steps, b].all())
        assert not bool(valid[steps:, b].any())  # a prefix
        assert bool(done[steps - 1, b])  # ends with its done step
        assert not bool(done[: steps - 1, b].any())
        g = 0.0
        for t in range(steps - 1, -1, -1):
            g = float(reward[t, b]) + 0.99 * g
            for a in range(2):
                assert abs(float(batch["returns"][t, b, a]) - g) < 1e-5
    assert int(valid.sum(0).max()) == T  # stops when the last episode ends


def test_collect_rollout_returns_are_the_reward_at_an_episode_end():
    runner = make_runner(num_envs=8, max_cycles=4, rollout_steps=10, scheme="rolling")
    runner.reset()
    batch = collect_rollout(runner)
    assert batch["reward"].shape == (10, 8)
    assert batch["returns"].shape == (10, 8, 2)
    assert bool(batch["valid"].all())
    done = batch["done"]
    assert int(done.sum()) >= 16  # max_cycles 4 in 10 steps: every env ended twice
    ret_at_end = batch["returns"][done]  # no bootstrap beyond an episode's end: G = r
    torch.testing.assert_close(ret_at_end, batch["reward"][done].unsqueeze(-1).expand(-1, 2))


# ---------------------------------------------------------------------------- schedule, Config
def test_linear_lr_schedule():
    cfg = Config(lr=1e-3, lr_final=1e-5)
    assert linear_lr(cfg, 0.0) == pytest.approx(1e-3)
    assert linear_lr(cfg, 0.25) == pytest.approx(7.5e-4)
    assert linear_lr(cfg, 0.5) == pytest.approx(5e-4)
    assert linear_lr(cfg, 0.995) == pytest.approx(1e-5)  # 5e-6 clipped to the floor
    assert linear_lr(cfg, 1.0) == pytest.approx(1e-5)
    a, b, c = linear_lr(cfg, 0.1), linear_lr(cfg, 0.2), linear_lr(cfg, 0.3)
    assert a - b == pytest.approx(b - c)  # linear in between
    floor = Config(lr=1e-3, lr_final=4e-4)
    assert linear_lr(floor, 0.5) == pytest.approx(5e-4)
    assert linear_lr(floor, 0.7) == pytest.approx(4e-4)


def test_config_defaults_are_table7():
    cfg = Config()
    assert (cfg.lr, cfg.gamma, cfg.critic_coef, cfg.message_coef) == (1e-3, 0.99, 0.5, 0.1)
    assert (cfg.frames, cfg.hidden, cfg.layers, cfg.max_cycles) == (4, 64, 2, 200)
    assert cfg.lr_final == 1e-5  # the text's clip
    assert (cfg.message_range, cfg.message_count) == (2, 1)  # LDC: one bit
    assert cfg.scheme == "episode"  # "updates are performed at the end of each episode"


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("model", "transformer"), ("scheme", "online"), ("num_envs", 0),
        ("total_env_steps", 0), ("rollout_steps", 0), ("gamma", 1.5), ("gamma", -0.1),
        ("gae_lambda", 1.01), ("lr", 0.0), ("lr_final", 2e-3), ("lr_final", -1e-5),
        ("frames", 0), ("message_range", 1), ("message_count", 0), ("eval_episodes", 0),
        ("grid_size", 1), ("vision_range", -1), ("max_cycles", 0), ("obs_encoding", "polar"),
    ],
)  # fmt: skip
def test_config_rejects_bad_values(field, value):
    with pytest.raises(ValueError, match=field):
        Config(**{field: value})


@pytest.mark.parametrize(
    ("field", "value"),
    [("hidden", 0), ("layers", 0), ("max_grad_norm", -1.0), ("max_grad_norm", 0.0)],
)
def test_config_rejects_unusable_network_settings(field, value):
    with pytest.raises(ValueError, match=field):
        Config(**{field: value})


def test_config_round_trips_through_a_dict_and_json():
    cfg = Config(model="nocomm", grid_size=10, vision_range=2, scheme="rolling", num_envs=7,
                 max_grad_norm=None, seed=3, extra={"note": "x"})  # fmt: skip
    data = cfg.to_dict()
    assert data["vision_range"] == 2
    assert data["max_grad_norm"] is None
    assert set(data) == {f.name for f in dataclasses.fields(Config)}
    assert Config.from_dict(data) == cfg
    assert Config.from_dict(json.loads(json.dumps(data))) == cfg


def test_config_from_dict_rejects_unknown_keys():
    data = Config().to_dict() | {"learning_rate": 0.1}
    with pytest.raises(ValueError, match="learning_rate"):
        Config.from_dict(data)


def test_make_agent_builds_the_named_model():
    ldc = make_agent(Config(model="ldc", grid_size=5, vision_range=1, message_range=4,
                            message_count=2))  # fmt: skip
    assert isinstance(ldc, LDCAgent)
    assert (ldc.message_range, ldc.message_count) == (4, 2)
    assert ldc.obs_dim == 11  # partial view: 8 coordinates + 3 flags
    nocomm = make_agent(Config(model="nocomm", grid_size=5))
    assert isinstance(nocomm, NoCommAgent)
    assert nocomm.obs_dim == 8


# ---------------------------------------------------------------------------- the loop
def _metrics_json(metrics):
    return json.dumps([{k: v for k, v in row.items() if k != "wall_s"} for row in metrics])


@pytest.mark.parametrize("scheme", ["episode", "rolling"])
@pytest.mark.parametrize("model", ["ldc", "nocomm"])
def test_train_is_deterministic_given_the_seed(scheme, model):
    cfg = tiny(model=model, scheme=scheme, grid_size=3, max_cycles=10, num_envs=8,
               rollout_steps=10, total_env_steps=2000)  # fmt: skip
    a, b = train(cfg, progress=False), train(cfg, progress=False)
    assert _metrics_json(a.metrics) == _metrics_json(b.metrics)
    sa, sb = a.agent.state_dict(), b.agent.state_dict()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    c = train(dataclasses.replace(cfg, seed=1), progress=False)
    sc = c.agent.state_dict()
    assert not all(torch.equal(sa[k], sc[k]) for k in sa)


def test_train_metrics_follow_the_schedule_and_count_steps():
    cfg = tiny(scheme="rolling", grid_size=3, max_cycles=10, num_envs=8, rollout_steps=5,
               total_env_steps=1000)  # fmt: skip
    result = train(cfg, progress=False)
    rows = result.metrics
    assert len(rows) == 1000 // 40  # 40 env steps per update
    before = 0
    for k, row in enumerate(rows):
        assert row["env_steps"] == 40 * (k + 1)
        assert row["lr"] == pytest.approx(max(1e-3 * (1 - before / 1000), 1e-5))
        before = row["env_steps"]
        for key in ("actor_loss", "critic_loss", "entropy", "message_loss", "loss"):
            assert math.isfinite(row[key])
    assert rows[-1]["lr"] < rows[0]["lr"]
    ep = train(dataclasses.replace(cfg, scheme="episode", num_envs=4), progress=False).metrics
    for k, row in enumerate(ep):
        assert row["episodes"] == 4 * (k + 1)  # one episode per env per update
        assert 1 <= row["mean_length"] <= 10
        assert 0.0 <= row["success_rate"] <= 1.0
    assert ep[-1]["env_steps"] >= 1000


def test_evaluate_is_deterministic_given_the_seed():
    cfg = tiny(max_cycles=15)
    torch.manual_seed(0)
    agent = make_agent(cfg)
    for greedy in (False, True):
        a = evaluate(agent, cfg, 64, seed=5, greedy=greedy)
        b = evaluate(agent, cfg, 64, seed=5, greedy=greedy)
        assert a == b
        assert a["episodes"] == 64
        assert a["greedy"] is greedy
    c = evaluate(agent, cfg, 64, seed=6)
    assert c != evaluate(agent, cfg, 64, seed=5)


# ---------------------------------------------------------------------------- run folders
def test_save_and_load_run_round_trip(tmp_path):
    cfg = tiny(scheme="rolling", grid_size=3, max_cycles=10, rollout_steps=5, message_range=3,
               message_count=2, total_env_steps=400)  # fmt: skip
    result = train(cfg, progress=False)
    evaluation = {"sampled": evaluate(result.agent, cfg, 32, seed=9)}
    run = tmp_path / "run"
    save_run(result, run, evaluation)
    assert sorted(p.name for p in run.iterdir()) == [
        "checkpoint.pt",
        "config.json",
        "eval.json",
        "metrics.csv",
    ]  # atomic writes leave no temporary files behind
    assert json.loads((run / "config.json").read_text()) == cfg.to_dict()
    assert json.loads((run / "eval.json").read_text()) == evaluation
    with (run / "metrics.csv").open() as fh:
        reader = csv.DictReader(fh)
        header = reader.fieldnames
        rows = list(reader)
    for col in ("env_steps", "episodes", "success_rate", "mean_return", "mean_length", "lr",
                "actor_loss", "critic_loss", "entropy", "loss", "message_loss"):  # fmt: skip
        assert col in header
    assert len(rows) == len(result.metrics)
    assert int(rows[-1]["env_steps"]) == result.metrics[-1]["env_steps"]

    agent, loaded_cfg = load_run(run)
    assert loaded_cfg == cfg
    assert isinstance(agent, LDCAgent)
    assert (agent.message_range, agent.message_count) == (3, 2)
    sa, sb = result.agent.state_dict(), agent.state_dict()
    assert sa.keys() == sb.keys()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    for kw in ({"seed": 9}, {"seed": 2, "greedy": True}, {"seed": 2, "ablate": "shuffle"}):
        assert evaluate(agent, loaded_cfg, 32, **kw) == evaluate(result.agent, cfg, 32, **kw)


def test_load_run_needs_a_checkpoint(tmp_path):
    with pytest.raises(ValueError, match=r"checkpoint\.pt"):
        load_run(tmp_path)
    with pytest.raises(ValueError, match=r"checkpoint\.pt"):
        load_run(tmp_path / "missing")


def test_every_torch_load_passes_weights_only_true():
    calls = []
    for path in sorted(SRC.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "load"
                and isinstance(node.func.value, ast.Name)
                and node.func.value.id == "torch"
            ):
                kw = {k.arg: k.value for k in node.keywords}
                ok = (
                    isinstance(kw.get("weights_only"), ast.Constant)
                    and kw["weights_only"].value is True
                )
                calls.append((f"{path.name}:{node.lineno}", ok))
    assert calls, "expected at least the torch.load of load_run"
    assert all(ok for _, ok in calls), calls


# ---------------------------------------------------------------------------- learning
def test_rolling_a2c_nocomm_learns_a_3x3_grid():
    """A2C on the 3x3 fully observable grid beats the random policy clearly in 60k steps."""
    env = GridConfig(grid_size=3, max_cycles=50)
    rand = run_episodes(RandomPolicy(0), env, 1000, seed=100)
    assert 0.3 < rand.success_rate < 0.8  # the random baseline leaves room above it
    for seed in range(3):
        cfg = Config(model="nocomm", grid_size=3, max_cycles=50, scheme="rolling", num_envs=32,
                     rollout_steps=5, lr=3e-3, gamma=0.9, max_grad_norm=None,
                     total_env_steps=60_000, seed=seed, eval_episodes=1000)  # fmt: skip
        agent = train(cfg, progress=False).agent
        sampled = evaluate(agent, cfg, 1000, seed=100)
        greedy = evaluate(agent, cfg, 1000, seed=100, greedy=True)
        assert sampled["success_rate"] > rand.success_rate + 0.25, (seed, sampled)
        assert greedy["success_rate"] > rand.success_rate + 0.15, (seed, greedy)
        assert sampled["mean_return"] > rand.ret.mean() + 0.4, (seed, sampled)
        assert sampled["avg_steps"] < rand.mean_steps_to_success - 5, (seed, sampled)


def test_shuffle_ablation_needs_two_environments():
    cfg = Config(model="ldc", grid_size=4)
    with pytest.raises(ValueError, match="shuffle"):
        evaluate(make_agent(cfg), cfg, episodes=1, ablate="shuffle")
