"""Unit tests of the A2C code (:mod:`plancomm.a2c`): returns, GAE and the loss against hand
computations, the collectors, the learning-rate schedule, determinism, and one learning test
that could fail.

Expected values are worked out by hand from the paper (Sections 3.3 and 4, Table 7) and the
documented rules, never copied from a run of the code.
"""

from __future__ import annotations

import dataclasses
import json
import math

import pytest
import torch
from _helpers import make_runner, tiny

from plancomm.a2c import (
    Batch,
    a2c_loss,
    a2c_terms,
    collect_episodes,
    collect_rollout,
    discounted_returns,
    gae,
    linear_lr,
    train,
)
from plancomm.config import Config, make_agent
from plancomm.env.core import GridConfig
from plancomm.evaluation import evaluate
from plancomm.rollout import Transition, play_episodes, stack_transitions
from plancomm.scripted import RandomPolicy

torch.set_num_threads(1)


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
def _loss_batch(m_count=2, k=3, seed=0, talks=True):
    gen = torch.Generator().manual_seed(seed)
    T, B, D = 3, 2, 8
    valid = torch.tensor([[True, True], [True, False], [False, False]])
    stack = torch.randn(T, B, 2, D, generator=gen)
    received = torch.randint(0, k, (T, B, 2, m_count), generator=gen)
    actions = torch.randint(0, 5, (T, B, 2), generator=gen)
    messages = torch.randint(0, k, (T, B, 2, m_count), generator=gen)
    returns = torch.randn(T, B, 2, generator=gen)
    # poison the invalid steps: they must not enter the loss
    returns[~valid] = 1e6
    stack[~valid] = 1e3
    zeros = torch.zeros(T, B)
    steps = Transition(
        stack,
        received if talks else None,
        actions,
        messages if talks else None,
        None,
        zeros.unsqueeze(-1).expand(T, B, 2),
        zeros,
        zeros.bool(),
        zeros.bool(),
    )
    return Batch(steps, valid, returns)


def _pick(batch, name, rows):
    source = batch.returns if name == "returns" else getattr(batch.steps, name)
    return torch.stack([source[t, b] for t, b in rows])


def _log_softmax(logits):
    return logits - logits.logsumexp(-1, keepdim=True)


def _grads(agent):
    return [p.grad.clone() for p in agent.parameters()]


def test_a2c_loss_matches_the_formula_for_ldc():
    cfg = Config(
        model="ldc",
        grid_size=3,
        frames=1,
        hidden=8,
        message_range=3,
        message_count=2,
        critic_coef=0.5,
        message_coef=0.1,
        entropy_coef=0.01,
        message_entropy_coef=0.02,
    )
    torch.manual_seed(0)
    agent = make_agent(cfg)
    batch = _loss_batch()
    loss, parts, count = a2c_loss(agent, batch, cfg)
    assert count == 3  # three valid (step, env) entries
    agent.zero_grad()
    loss.backward()
    got_grads = _grads(agent)

    rows = [(0, 0), (0, 1), (1, 0)]
    pick = lambda name: _pick(batch, name, rows)  # noqa: E731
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
    cfg = Config(model="nocomm", grid_size=3, frames=1, hidden=8, critic_coef=0.5, entropy_coef=0.0)
    torch.manual_seed(1)
    agent = make_agent(cfg)
    batch = _loss_batch(m_count=1, k=2, seed=3, talks=False)
    loss, parts, count = a2c_loss(agent, batch, cfg)
    assert count == 3
    assert "message_loss" not in parts
    rows = [(0, 0), (0, 1), (1, 0)]
    pick = lambda name: _pick(batch, name, rows)  # noqa: E731
    out = agent(pick("stack"))
    g, v = pick("returns"), out.value
    lp = _log_softmax(out.action_logits).gather(-1, pick("actions").unsqueeze(-1)).squeeze(-1)
    expected = -((g - v.detach()) * lp).mean() + 0.5 * ((g - v) ** 2).mean()
    torch.testing.assert_close(loss, expected)


def test_a2c_loss_advantage_is_detached_from_the_critic():
    # without the critic and entropy terms the critic head gets no gradient at all
    cfg = Config(model="ldc", grid_size=3, frames=1, hidden=8, critic_coef=0.0, entropy_coef=0.0)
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
    valid, done, reward = batch.valid, batch.steps.done, batch.steps.reward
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
                assert abs(float(batch.returns[t, b, a]) - g) < 1e-5
    assert int(valid.sum(0).max()) == T  # stops when the last episode ends


def test_collect_rollout_returns_are_the_reward_at_an_episode_end():
    runner = make_runner(
        num_envs=8, max_cycles=4, rollout_steps=10, scheme="rolling", bootstrap_truncation=False
    )
    runner.reset()
    batch = collect_rollout(runner)
    assert batch.steps.reward.shape == (10, 8)
    assert batch.returns.shape == (10, 8, 2)
    assert bool(batch.valid.all())
    assert batch.steps.bootstrap is None
    done = batch.steps.done
    assert int(done.sum()) >= 16  # max_cycles 4 in 10 steps: every env ended twice
    ret_at_end = batch.returns[done]  # time-outs scored as terminal: G = r at every end
    torch.testing.assert_close(ret_at_end, batch.steps.reward[done].unsqueeze(-1).expand(-1, 2))


def test_collect_rollout_bootstraps_a_time_out_from_the_last_states_value():
    runner = make_runner(
        num_envs=8,
        max_cycles=4,
        rollout_steps=10,
        scheme="rolling",
        bootstrap_truncation=True,
        gae_lambda=1.0,
        training=True,
    )
    runner.reset()
    s = [runner.step(autoreset=True) for _ in range(10)]  # collect_rollout's steps
    trunc = torch.stack([t.truncated for t in s])
    term = torch.stack([t.terminated for t in s])
    assert bool(trunc.any()), "max_cycles 4 in 10 steps: time-outs happen"
    boot = torch.stack([t.bootstrap for t in s])
    assert bool((boot[~trunc] == 0).all()) and bool((boot[trunc] != 0).any())
    # at a terminated step the return is the reward; at a truncated one r + gamma V(s_T)
    batch = stack_transitions(s)
    last = runner.agent(runner.stack.buffer, runner.received()).value.detach()
    adv = gae(batch.reward, batch.value, batch.done, last, 0.99, 1.0, batch.bootstrap)
    ret = adv + batch.value
    r = batch.reward.unsqueeze(-1).expand(-1, -1, 2)
    torch.testing.assert_close(ret[term], r[term])
    torch.testing.assert_close(ret[trunc], r[trunc] + 0.99 * boot[trunc])


def test_truncation_value_is_the_critics_value_of_the_cut_off_state():
    runner = make_runner(num_envs=6, max_cycles=3, bootstrap_truncation=True, training=True)
    runner.reset()
    for _ in range(2):
        runner.step(autoreset=False)
    before = runner.stack.buffer.clone()
    tr = runner.step(autoreset=False)  # t = 3 = max_cycles: every unfinished episode times out
    assert bool(tr.truncated.any())
    final_stack = runner.stack.buffer  # s_T: the last frame pushed, no reset without autoreset
    assert not torch.equal(final_stack, before)
    value = runner.agent(final_stack, runner.sent.flip(1)).value
    idx = tr.truncated
    torch.testing.assert_close(tr.bootstrap[idx], value[idx])


def test_gae_by_hand_with_a_truncated_and_a_terminated_episode():
    gamma, lam = 0.9, 0.5
    # env 0 times out at t = 1 (V(s_T) = 3), env 1 terminates at t = 1 (success)
    rewards = torch.tensor([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])  # (T=3, B=2)
    values = torch.tensor([[0.5, 0.5], [1.0, 1.0], [2.0, 2.0]]).unsqueeze(-1)  # one agent
    dones = torch.tensor([[False, False], [True, True], [False, False]])
    boot = torch.zeros(3, 2, 1)
    boot[1, 0] = 3.0  # V(s_T) of env 0's truncated episode
    last = torch.tensor([[4.0], [4.0]])
    got = gae(rewards, values, dones, last, gamma, lam, boot)
    # t=2 (both): delta = 3 + 0.9 * 4 - 2 = 4.6
    # t=1 env 0: delta = 2 + 0.9 * 3 - 1 = 3.7 (bootstrapped from V(s_T), not from t=2's state)
    # t=1 env 1: delta = 2 - 1 = 1 (terminated: nothing beyond)
    # t=0 env 0: delta = 1 + 0.9 * 1 - 0.5 = 1.4; A0 = 1.4 + 0.9 * 0.5 * 3.7 = 3.065
    # t=0 env 1: A0 = 1.4 + 0.45 * 1 = 1.85
    expected = torch.tensor([[3.065, 1.85], [3.7, 1.0], [4.6, 4.6]]).unsqueeze(-1)
    torch.testing.assert_close(got, expected)
    torch.testing.assert_close(
        gae(rewards, values, dones, last, gamma, lam)[1, 0], torch.tensor([1.0])
    )  # without it: the time-out scored as an end


def test_discounted_returns_bootstrap_a_truncated_episode_by_hand():
    g = 0.9
    rewards = torch.tensor([[1.0, 1.0], [2.0, 2.0]])  # env 0 truncated at t = 1, env 1 ended
    valid = torch.ones(2, 2)
    boot = torch.zeros(2, 2, 2)
    boot[1, 0] = torch.tensor([5.0, 6.0])  # V(s_T) per agent
    got = discounted_returns(rewards, valid, g, boot)
    expected = torch.tensor(
        [
            [[1 + g * (2 + g * 5.0), 1 + g * (2 + g * 6.0)], [1 + g * 2, 1 + g * 2]],
            [[2 + g * 5.0, 2 + g * 6.0], [2.0, 2.0]],
        ]
    )
    torch.testing.assert_close(got, expected)


def test_collect_episodes_bootstraps_only_time_outs():
    runner = make_runner(num_envs=10, max_cycles=5, bootstrap_truncation=True, training=True)
    batch = collect_episodes(runner)
    s = batch.steps
    assert batch.returns.shape == (*s.reward.shape, 2)
    for b in range(10):
        end = int(batch.valid[:, b].sum()) - 1
        r = float(s.reward[end, b])
        if bool(s.truncated[end, b]):
            torch.testing.assert_close(batch.returns[end, b], r + 0.99 * s.bootstrap[end, b])
        else:
            torch.testing.assert_close(batch.returns[end, b], torch.full((2,), r))


# ---------------------------------------------------------------------------- schedule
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


# ---------------------------------------------------------------------------- the loop
def _metrics_json(metrics):
    return json.dumps([{k: v for k, v in row.items() if k != "wall_s"} for row in metrics])


@pytest.mark.parametrize("scheme", ["episode", "rolling"])
@pytest.mark.parametrize("model", ["ldc", "nocomm"])
def test_train_is_deterministic_given_the_seed(scheme, model):
    cfg = tiny(
        model=model,
        scheme=scheme,
        grid_size=3,
        max_cycles=10,
        num_envs=8,
        rollout_steps=10,
        total_env_steps=2000,
    )
    a, b = train(cfg, progress=False), train(cfg, progress=False)
    assert _metrics_json(a.metrics) == _metrics_json(b.metrics)
    sa, sb = a.agent.state_dict(), b.agent.state_dict()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    c = train(dataclasses.replace(cfg, seed=1), progress=False)
    sc = c.agent.state_dict()
    assert not all(torch.equal(sa[k], sc[k]) for k in sa)


def test_train_metrics_follow_the_schedule_and_count_steps():
    cfg = tiny(
        scheme="rolling",
        grid_size=3,
        max_cycles=10,
        num_envs=8,
        rollout_steps=5,
        total_env_steps=1000,
        lr_schedule="linear",
    )
    result = train(cfg, progress=False)
    rows = result.metrics
    assert len(rows) == 1000 // 40  # 40 env steps per update
    before = 0
    for k, row in enumerate(rows):
        assert row["env_steps"] == 40 * (k + 1)
        assert row["lr"] == pytest.approx(max(cfg.lr * (1 - before / 1000), 1e-5))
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


# ---------------------------------------------------------------------------- learning
@pytest.mark.slow
def test_rolling_a2c_nocomm_learns_a_3x3_grid():
    """A2C on the 3x3 fully observable grid beats the random policy clearly in 60k steps."""
    env = GridConfig(grid_size=3, max_cycles=50)
    rand = play_episodes(RandomPolicy(0), env, 1000, seed=100)
    assert 0.3 < rand.success_rate < 0.8  # the random baseline leaves room above it
    for seed in range(3):
        cfg = Config(
            model="nocomm",
            grid_size=3,
            max_cycles=50,
            scheme="rolling",
            num_envs=32,
            rollout_steps=5,
            lr=3e-3,
            gamma=0.9,
            max_grad_norm=None,
            total_env_steps=60_000,
            seed=seed,
            eval_episodes=1000,
        )
        agent = train(cfg, progress=False).agent
        sampled = evaluate(agent, cfg, 1000, seed=100)
        greedy = evaluate(agent, cfg, 1000, seed=100, greedy=True)
        assert sampled["success_rate"] > rand.success_rate + 0.25, (seed, sampled)
        assert greedy["success_rate"] > rand.success_rate + 0.15, (seed, greedy)
        assert sampled["mean_return"] > rand.ret.mean() + 0.4, (seed, sampled)
        assert sampled["avg_steps"] < rand.avg_steps - 5, (seed, sampled)


def test_learning_rate_schedules():
    from plancomm.a2c import learning_rate

    const = Config(lr=2e-3, lr_schedule="constant", total_env_steps=1000)
    assert {learning_rate(const, n) for n in (0, 500, 999)} == {2e-3}
    run = Config(lr=1e-3, lr_schedule="linear", total_env_steps=1000)
    assert learning_rate(run, 500) == pytest.approx(5e-4)  # decays over the run
    longer = dataclasses.replace(run, total_env_steps=4000)
    assert learning_rate(longer, 500) == pytest.approx(8.75e-4)  # a longer run decays slower
    fixed = dataclasses.replace(run, lr_decay_env_steps=1000)
    fixed_long = dataclasses.replace(fixed, total_env_steps=4000)
    for n in (0, 250, 500, 999, 3000):  # with a horizon the shape ignores the budget
        assert learning_rate(fixed, n) == learning_rate(fixed_long, n)
    assert learning_rate(fixed_long, 3000) == pytest.approx(1e-5)  # the floor, held
    assert Config(scheme="rolling").lr_schedule == "constant"
    assert Config(scheme="episode").lr_schedule == "linear"  # the paper's
    with pytest.raises(ValueError, match="lr_schedule"):
        Config(lr_schedule="cosine")
    with pytest.raises(ValueError, match="lr_decay_env_steps"):
        Config(lr_decay_env_steps=0)


# ---------------------------------------------------------------------------- ingredients
def _ingredient_grads(**coefs):
    cfg = Config(
        model="ldc",
        grid_size=3,
        frames=1,
        hidden=8,
        message_range=3,
        message_count=2,
        critic_coef=0.0,
        entropy_coef=0.0,
        message_coef=0.0,
        **coefs,
    )
    torch.manual_seed(0)
    agent = make_agent(cfg)
    batch = _loss_batch()
    parts, _ = a2c_terms(agent, batch, cfg)
    name = {
        "signalling_coef": "signalling",
        "listening_coef": "listening",
        "autoencoder_coef": "autoencoder",
    }[next(iter(coefs))]
    agent.zero_grad()
    parts[name].backward()
    grads = {
        n: (p.grad is not None and float(p.grad.abs().sum()) > 0)
        for n, p in agent.named_parameters()
    }
    return parts, grads


def test_signalling_gradient_reaches_the_speaker_only():
    parts, grads = _ingredient_grads(signalling_coef=0.1)
    assert grads["speaker.weight"] and grads["trunk.layers.0.weight"]
    assert not grads["actor.weight"] and not grads["critic.weight"]
    assert float(parts["signalling"].detach()) >= -1e-6  # a mutual information estimate


def test_listening_gradient_reaches_the_actor_through_the_heard_message():
    parts, grads = _ingredient_grads(listening_coef=0.1)
    assert grads["actor.weight"] and grads["trunk.layers.0.weight"]
    assert not grads["speaker.weight"] and not grads["critic.weight"]
    assert 0.0 <= float(parts["listening"].detach()) <= 2.0  # an L1 distance of distributions


def test_autoencoder_gradient_reaches_the_decoder_and_the_speaker():
    parts, grads = _ingredient_grads(autoencoder_coef=1.0)
    assert grads["decoder.hidden.weight"] and grads["decoder.out.weight"]
    assert grads["speaker.weight"] and not grads["actor.weight"]
    assert float(parts["autoencoder"].detach()) > 0


def test_ingredients_join_the_loss_with_their_signs():
    cfg = Config(
        model="ldc",
        grid_size=3,
        frames=1,
        hidden=8,
        message_range=3,
        message_count=2,
        signalling_coef=0.3,
        listening_coef=0.2,
        autoencoder_coef=0.5,
    )
    torch.manual_seed(0)
    agent = make_agent(cfg)
    batch = _loss_batch()
    loss, parts, _ = a2c_loss(agent, batch, cfg)
    plain = dataclasses.replace(cfg, signalling_coef=0.0, listening_coef=0.0, autoencoder_coef=0.0)
    torch.manual_seed(0)
    base, _, _ = a2c_loss(make_agent(plain), batch, plain)
    expected = base - 0.3 * parts["signalling"] - 0.2 * parts["listening"]
    expected = expected + 0.5 * parts["autoencoder"]
    assert float(loss.detach()) == pytest.approx(float(expected.detach()), rel=1e-5)


@pytest.mark.parametrize(
    "name", ["signalling_coef", "listening_coef", "autoencoder_coef", "message_entropy_coef"]
)
def test_an_ingredient_on_a_silent_model_is_an_error(name):
    with pytest.raises(ValueError, match=f"{name}=0.1 needs a model that talks"):
        Config(model="nocomm", **{name: 0.1})
    with pytest.raises(ValueError, match=f"{name} must be >= 0"):
        Config(model="ldc", **{name: -0.1})


# ---------------------------------------------------------------------------- DIAL's channel
def _dial_runner(channel: str, model: str = "ldc", **extra):
    cfg = Config(
        model=model,
        grid_size=4,
        max_cycles=8,
        frames=2,
        hidden=16,
        message_count=3,
        message_range=2,
        scheme="rolling",
        num_envs=6,
        rollout_steps=6,
        channel=channel,
        message_coef=0.0,
        entropy_coef=0.0,
        **extra,
    )
    torch.manual_seed(0)
    from plancomm.rollout import Runner

    runner = Runner(make_agent(cfg), cfg, 6, seed=0, training=True)
    runner.reset()
    return cfg, runner


def test_dial_trains_the_sender_through_the_receivers_loss():
    cfg, runner = _dial_runner("dial")
    batch = collect_rollout(runner)
    assert batch.steps.received.is_floating_point()  # soft bits while training
    loss, parts, _ = a2c_loss(runner.agent, batch, cfg)
    assert "message_loss" not in parts  # no policy gradient on the message
    runner.agent.zero_grad()
    loss.backward()
    assert float(runner.agent.speaker.weight.grad.abs().sum()) > 0  # reached through the channel
    cfg, runner = _dial_runner("discrete")  # the same without the channel: nothing reaches it
    batch = collect_rollout(runner)
    loss, _, _ = a2c_loss(runner.agent, batch, cfg)
    runner.agent.zero_grad()
    loss.backward()
    assert float(runner.agent.speaker.weight.grad.abs().sum()) == 0


def test_dial_replays_the_bits_it_sent():
    from plancomm.channels import dial_bits

    cfg, runner = _dial_runner("dial")
    batch = collect_rollout(runner)
    s = batch.steps
    with torch.no_grad():  # the update recomputes exactly what was sent while acting
        out = runner.agent(s.stack[1], s.received[1])
        _, sent = dial_bits(out.message_logits, cfg.channel_noise, noise=s.messages[1])
    keep = ~s.done[1]
    torch.testing.assert_close(sent.flip(1)[keep], s.received[2][keep])


def test_dial_evaluates_with_discrete_bits_and_needs_ldc_rolling():
    cfg, runner = _dial_runner("dial")
    trace = play_episodes(runner.agent, cfg, 8, record=("sent",))
    assert set(trace.sent.ravel().tolist()) <= {0, 1}
    for bad in (
        {"model": "nocomm", "message_range": None},
        {"scheme": "episode"},
        {"message_range": 3},
    ):
        with pytest.raises(ValueError, match="channel='dial'"):
            Config(
                **(
                    {"model": "ldc", "scheme": "rolling", "channel": "dial", "message_range": 2}
                    | bad
                )
            )


def _speaker_grad(agent) -> float:
    head = agent.speaker.weight if hasattr(agent, "speaker") else agent.mgn.heads.weight
    return float(head.grad.abs().sum())


@pytest.mark.parametrize("model", ["ldc", "ic"])
@pytest.mark.parametrize("channel", ["dial", "straight-through"])
def test_gradient_channels_train_every_speaker_through_its_receiver(model, channel):
    cfg, runner = _dial_runner(channel, model)
    batch = collect_rollout(runner)
    assert batch.steps.received.is_floating_point()
    loss, parts, _ = a2c_loss(runner.agent, batch, cfg)
    assert "message_loss" not in parts
    runner.agent.zero_grad()
    loss.backward()
    assert _speaker_grad(runner.agent) > 0  # the receiver's loss reached the sender's head
    cfg, runner = _dial_runner("discrete", model)  # no channel, no message term: nothing
    loss, _, _ = a2c_loss(runner.agent, collect_rollout(runner), cfg)
    runner.agent.zero_grad()
    loss.backward()
    assert _speaker_grad(runner.agent) == 0


def test_the_straight_through_channel_sends_the_policys_own_discrete_bits():
    from plancomm.channels import straight_through_bits

    _, runner = _dial_runner("straight-through")
    received = collect_rollout(runner).steps.received
    assert set(received.unique().tolist()) <= {-1.0, 0.0, 1.0}  # silence, 0 or 1: no soft bits
    logits = torch.stack((torch.zeros(20000), torch.full((20000,), 1.2)), -1).requires_grad_()
    gen = torch.Generator().manual_seed(0)
    noise, bits = straight_through_bits(logits.view(20000, 1, 1, 2), gen)
    assert abs(float(bits.detach().mean()) - float(torch.sigmoid(torch.tensor(1.2)))) < 0.01
    bits.sum().backward()  # the gradient of sigmoid(l + n): positive on l's logit
    assert float(logits.grad[:, 1].min()) > 0 and float(logits.grad[:, 0].max()) < 0
    _, again = straight_through_bits(logits.view(20000, 1, 1, 2), noise=noise)
    torch.testing.assert_close(again, bits)  # the update replays the same bits


def test_intention_embeds_float_bits_as_a_mix_of_its_two_symbols():
    from plancomm.agents.intention import Encoder

    enc = Encoder(obs_in=4, n_comp=3, n_sym=2, hidden=8)
    bits = torch.tensor([[[0.0, 1.0, 0.25]], [[1.0, -1.0, 0.5]]])  # (2 agents, N=1, 3 tokens)
    out = enc.embed(bits).view(2, 1, 3, -1)
    e = enc.embedding.detach()
    torch.testing.assert_close(out[0, 0, 0], e[0, 0])
    torch.testing.assert_close(out[0, 0, 1], e[0, 1])
    torch.testing.assert_close(out[0, 0, 2], 0.75 * e[0, 0] + 0.25 * e[0, 1])
    torch.testing.assert_close(out[1, 0, 1], torch.zeros_like(e[1, 0]))  # silence: zero input
    symbols = enc.embed(bits.round().clamp_min(-1).long()).view(2, 1, 3, -1)
    torch.testing.assert_close(symbols[0, 0, :2], out[0, 0, :2])  # 0/1 floats: the symbols


def test_gradient_channels_refuse_the_discrete_channels_terms_and_a_stray_noise():
    base = {"model": "ic", "scheme": "rolling", "message_range": 2}
    with pytest.raises(ValueError, match=r"signalling_coef=0\.1 is a term of the discrete"):
        Config(**base, channel="straight-through", signalling_coef=0.1)
    with pytest.raises(ValueError, match=r"channel_noise=0\.0 is the noise of DIAL"):
        Config(**base, channel="straight-through", channel_noise=0.0)
    with pytest.raises(ValueError, match=r"channel_noise=1\.0 is the noise of DIAL"):
        Config(model="ldc", channel_noise=1.0)
    assert Config(**base, channel="dial", channel_noise=0.0).channel_noise == 0.0


def test_an_evaluation_runner_skips_the_time_out_values():
    """V(s_T) is a training target: an evaluation (or recording) runner does not compute it,
    and skipping that greedy forward pass changes none of its draws."""
    kw = {"num_envs": 6, "max_cycles": 3, "bootstrap_truncation": True, "seed": 3}
    trained, evaluated = make_runner(training=True, **kw), make_runner(**kw)
    for runner in (trained, evaluated):
        runner.reset()
    for _ in range(7):
        a, b = trained.step(autoreset=True), evaluated.step(autoreset=True)
        assert b.bootstrap is None and a.bootstrap is not None
        assert torch.equal(a.actions, b.actions) and torch.equal(a.reward, b.reward)
