"""Intention Communication: shapes, the shared policy head, message timing, gradient flow."""

import json

import pytest
import torch

from plancomm.a2c import train
from plancomm.agents.common import log_prob_entropy
from plancomm.agents.intention import IntentionAgent
from plancomm.config import Config, make_agent
from plancomm.evaluation import evaluate
from plancomm.names import SILENCE
from plancomm.rollout import Runner

torch.set_num_threads(1)


def agent(**kw) -> IntentionAgent:
    torch.manual_seed(0)
    return IntentionAgent(obs_dim=11, frames=4, **kw)


def inputs(n=6, comp=8, sym=8):
    g = torch.Generator().manual_seed(1)
    return torch.randn(n, 2, 44, generator=g), torch.randint(0, sym, (n, 2, comp), generator=g)


def major(*xs):
    """The modules work agent-major, (2, N, ...)."""
    return [x.transpose(0, 1) for x in xs]


def test_shapes_of_every_module():
    a = agent(horizon=3, message_count=8, message_range=8)
    x, m = major(*inputs())
    z = a.encoder(x, m)
    assert z.shape == (2, 6, 64)
    assert (z >= 0).all()  # ReLU
    tau, imagined = a.itgm(z, a.policy)
    assert tau.shape == (2, 6, 3, 64) and imagined.shape == (2, 6, 3)
    assert a.mgn(tau).shape == (2, 6, 8, 8)
    assert a.mgn.last_attention.shape == (2, 6, 3, 3)
    torch.testing.assert_close(a.mgn.last_attention.sum(-1), torch.ones(2, 6, 3))
    x, m = inputs()
    out = a(x, m)
    assert out.action_logits.shape == (6, 2, 5)
    assert out.value.shape == (6, 2)
    assert out.message_logits.shape == (6, 2, 8, 8)
    assert out.replay.shape == (6, 2, 3)


def test_rollout_reuses_the_one_policy_head():
    a = agent()
    # One set of policy weights: the module holds a single PolicyHead and the ITGM has none.
    assert not any("policy" in n for n, _ in a.itgm.named_parameters())
    x, m = major(*inputs())
    z = a.encoder(x, m)
    # With greedy imagination, the first imagined action is the argmax of the real policy.
    _, imagined = a.itgm(z, a.policy, greedy=True)
    assert torch.equal(imagined[..., 0], a.policy(z).argmax(-1))
    # Changing the policy head changes the plan: the rollout depends on it.
    tau_before, _ = a.itgm(z, a.policy, imagined=imagined)
    with torch.no_grad():
        a.policy.out.bias.add_(torch.tensor([[10.0, 0, 0, 0, 0]] * 2))  # stay, both agents
    tau_after, imagined_after = a.itgm(z, a.policy, greedy=True)
    assert (imagined_after == 0).all()
    assert not torch.allclose(tau_before, tau_after)


def reference_forward(a: IntentionAgent, x, m, imagined):
    """Section 5's equations written out per agent with plain tensor ops (no batching over
    agents, no straight-through): the layout tricks of the module must not change a number."""
    logits_all, values, messages = [], [], []
    for i in range(2):

        def lin(layer, v, i=i):
            return v @ layer.weight[i] + layer.bias[i]

        emb = a.encoder.embedding[i][m[:, i]].flatten(-2)
        z = torch.relu(lin(a.encoder.linear, torch.cat((x[:, i], emb), -1)))
        pi = lambda v: lin(a.policy.out, torch.relu(lin(a.policy.hidden, v)))  # noqa: E731
        logits_all.append(pi(z))
        values.append(lin(a.critic.out, torch.relu(lin(a.critic.hidden, z))).squeeze(-1))
        plan, zk = [], z
        for k in range(a.horizon):
            e = a.itgm.action_embedding[i][imagined[:, i, k]]
            zk = torch.relu(lin(a.itgm.trans, torch.cat((zk, e), -1)))
            plan.append(zk)
        tau = torch.stack(plan, 1)  # (N, H, D)
        d = tau.shape[-1]
        w, b = a.mgn.qkv.weight[i], a.mgn.qkv.bias[i]
        q, kk, v = (
            tau @ w[:, :d] + b[:d],
            tau @ w[:, d : 2 * d] + b[d : 2 * d],
            tau @ w[:, 2 * d :] + b[2 * d :],
        )
        att = torch.softmax(q @ kk.transpose(1, 2) / d**0.5, -1)
        pooled = (att @ v).mean(1)
        h = torch.relu(lin(a.mgn.h2, torch.relu(lin(a.mgn.h1, pooled))))
        messages.append(lin(a.mgn.heads, h).view(-1, a.message_count, a.message_range))
    return torch.stack(logits_all, 1), torch.stack(values, 1), torch.stack(messages, 1)


def test_the_batched_model_equals_the_equations_written_out_per_agent():
    a = agent()
    x, m = inputs()
    imagined = torch.randint(0, 5, (6, 2, 3), generator=torch.Generator().manual_seed(4))
    with torch.no_grad():
        out = a(x, m, replay=imagined)
        logits, values, messages = reference_forward(a, x, m, imagined)
    torch.testing.assert_close(out.action_logits, logits)
    torch.testing.assert_close(out.value, values)
    torch.testing.assert_close(out.message_logits, messages)


def test_straight_through_changes_gradients_not_values():
    x, m = inputs()
    imagined = torch.randint(0, 5, (6, 2, 3), generator=torch.Generator().manual_seed(4))
    a, b = agent(straight_through=True), agent(straight_through=False)
    oa, ob = a(x, m, replay=imagined), b(x, m, replay=imagined)
    torch.testing.assert_close(oa.message_logits, ob.message_logits)  # forward: the one-hot
    oa.message_logits.sum().backward()
    ob.message_logits.sum().backward()
    assert a.policy.hidden.weight.grad.abs().sum() > 0
    assert b.policy.hidden.weight.grad is None  # no path from messages to pi_act without it


def test_replaying_imagined_actions_reproduces_the_message_logits():
    a = agent()
    x, m = inputs()
    g = torch.Generator().manual_seed(3)
    out = a(x, m, generator=g)
    again = a(x, m, replay=out.replay)
    torch.testing.assert_close(out.message_logits, again.message_logits)


@pytest.mark.parametrize("straight_through", [True, False])
def test_message_gradient_reaches_encoder_transition_and_policy(straight_through):
    a = agent(straight_through=straight_through)
    x, m = inputs()
    out = a(x, m)
    logp, _ = log_prob_entropy(out.message_logits, torch.zeros(6, 2, 8, dtype=torch.long))
    logp.sum().backward()
    grads = {n: p.grad for n, p in a.named_parameters()}
    for name in (
        "encoder.linear.weight",
        "itgm.trans.weight",
        "mgn.qkv.weight",
        "mgn.heads.weight",
    ):
        assert grads[name] is not None and grads[name].abs().sum() > 0, name
    policy_grad = grads["policy.out.weight"]
    if straight_through:  # the paper's step 7: the message term updates pi_act
        assert policy_grad is not None and policy_grad.abs().sum() > 0
    else:
        assert policy_grad is None or policy_grad.abs().sum() == 0
    assert grads["critic.out.weight"] is None


def test_agents_have_independent_weights():
    a = agent()
    x, m = inputs()
    before = a(x, m, replay=torch.zeros(6, 2, 3, dtype=torch.long))
    with torch.no_grad():
        a.encoder.linear.weight[0].add_(1.0)  # agent 0's encoder only
    after = a(x, m, replay=torch.zeros(6, 2, 3, dtype=torch.long))
    assert not torch.allclose(before.action_logits[:, 0], after.action_logits[:, 0])
    torch.testing.assert_close(before.action_logits[:, 1], after.action_logits[:, 1])


def test_message_timing_in_the_runner():
    cfg = Config(model="ic", grid_size=5, message_range=8, message_count=8, num_envs=4)
    runner = Runner(make_agent(cfg), cfg, 4, seed=0)
    runner.reset()
    records = [runner.step(autoreset=False) for _ in range(4)]
    assert (records[0].received == SILENCE).all()
    for t in range(3):
        sent, heard = records[t].messages, records[t + 1].received
        assert torch.equal(heard[:, 1], sent[:, 0]) and torch.equal(heard[:, 0], sent[:, 1])


def test_ic_trains_deterministically_per_seed():
    kw = dict(
        model="ic",
        grid_size=4,
        scheme="rolling",
        num_envs=8,
        total_env_steps=1600,
        message_range=8,
        message_count=8,
        eval_episodes=16,
    )
    a, b = train(Config(**kw), progress=False), train(Config(**kw), progress=False)

    def strip(rows):  # wall-clock differs; NaN != NaN, so compare as JSON text
        return json.dumps([{k: v for k, v in r.items() if k != "wall_s"} for r in rows])

    assert strip(a.metrics) == strip(b.metrics)
    for (n, p), (_, q) in zip(
        a.agent.state_dict().items(), b.agent.state_dict().items(), strict=True
    ):
        assert torch.equal(p, q), n
    assert evaluate(a.agent, a.config, 16, seed=5) == evaluate(b.agent, b.config, 16, seed=5)


def test_bad_sizes_are_value_errors():
    with pytest.raises(ValueError, match="horizon"):
        IntentionAgent(obs_dim=8, horizon=0)
    with pytest.raises(ValueError, match="horizon"):
        Config(model="ic", horizon=0)
