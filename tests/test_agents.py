"""Unit tests of the agents (:mod:`plancomm.agents`): shapes, per-agent weights, the LDC message
head and input, frame stacking and the categorical helpers.

Expected values are worked out by hand from the paper (Sections 3.3 and 4, Table 7) and the
modules' documented rules, never copied from a run of the code.
"""

from __future__ import annotations

import math

import pytest
import torch

from plancomm.agents import AgentLinear, FrameStack, LDCAgent, NoCommAgent, Trunk
from plancomm.agents.common import log_prob_entropy, sample_categorical
from plancomm.agents.ldc import message_features, message_input_dim

torch.set_num_threads(1)

NUM_ACTIONS = 5  # stay, up, down, left, right


def _obs(n: int, dim: int, seed: int = 0) -> torch.Tensor:
    return torch.randn(n, 2, dim, generator=torch.Generator().manual_seed(seed))


def _received(n: int, m: int, k: int, seed: int = 1) -> torch.Tensor:
    return torch.randint(0, k, (n, 2, m), generator=torch.Generator().manual_seed(seed))


# ---------------------------------------------------------------------------- shapes
@pytest.mark.parametrize(("obs_dim", "frames"), [(8, 4), (11, 4), (8, 1)])
def test_nocomm_output_shapes(obs_dim, frames):
    torch.manual_seed(0)
    agent = NoCommAgent(obs_dim, frames)
    out = agent(_obs(7, obs_dim * frames))
    assert out.action_logits.shape == (7, 2, NUM_ACTIONS)
    assert out.value.shape == (7, 2)
    assert out.message_logits is None
    assert agent.message_count == 0


@pytest.mark.parametrize(("k", "m"), [(2, 1), (5, 3), (2, 2), (3, 1)])
def test_ldc_output_shapes(k, m):
    torch.manual_seed(0)
    agent = LDCAgent(8, frames=4, message_range=k, message_count=m)
    out = agent(_obs(6, 32), _received(6, m, k))
    assert out.action_logits.shape == (6, 2, NUM_ACTIONS)
    assert out.value.shape == (6, 2)
    assert out.message_logits.shape == (6, 2, m, k)
    assert (agent.message_range, agent.message_count) == (k, m)


def test_trunk_has_table7_architecture():
    # Table 7: two hidden layers of 64 units with ReLU.
    trunk = Trunk(32)
    assert len(trunk.layers) == 2
    assert [(layer.in_features, layer.out_features) for layer in trunk.layers] == [
        (32, 64),
        (64, 64),
    ]
    out = trunk(_obs(5, 32))
    assert out.shape == (5, 2, 64)
    assert bool((out >= 0).all())  # after a ReLU


# ---------------------------------------------------------------------------- per-agent weights
def test_agent_linear_equals_two_separate_linear_layers():
    torch.manual_seed(0)
    layer = AgentLinear(6, 3)
    x = _obs(4, 6)
    y = layer(x)
    for i in range(2):
        expected = x[:, i] @ layer.weight[i] + layer.bias[i]
        torch.testing.assert_close(y[:, i], expected)
    assert layer.weight.shape == (2, 6, 3)
    assert layer.bias.shape == (2, 3)


def test_agent_linear_initialised_like_nn_linear():
    torch.manual_seed(0)
    layer = AgentLinear(16, 200).requires_grad_(False)
    bound = 1 / math.sqrt(16)
    assert float(layer.weight.abs().max()) <= bound
    assert float(layer.bias.abs().max()) <= bound
    assert float(layer.weight.abs().max()) > 0.9 * bound  # uniform over the whole range
    assert not torch.equal(layer.weight[0], layer.weight[1])  # separately drawn


def test_changing_agent0_weights_leaves_agent1_output_unchanged():
    torch.manual_seed(0)
    layer = AgentLinear(5, 4)
    x = _obs(3, 5)
    before = layer(x)
    with torch.no_grad():
        layer.weight[0].add_(1.0)
        layer.bias[0].sub_(2.0)
    after = layer(x)
    torch.testing.assert_close(after[:, 1], before[:, 1], rtol=0, atol=0)
    assert not torch.allclose(after[:, 0], before[:, 0])


@pytest.mark.parametrize(
    "make", [lambda: NoCommAgent(8, 2), lambda: LDCAgent(8, 2, message_range=5, message_count=3)]
)
def test_agents_share_no_weights(make):
    """Perturbing every agent-0 slice of every parameter changes agent 0's outputs only, and
    agent 1's loss sends no gradient into agent 0's slices."""
    torch.manual_seed(0)
    agent = make()
    x, r = _obs(4, 16), _received(4, 3, 5)
    before = agent(x, r)
    for p in agent.parameters():
        assert p.shape[0] == 2  # every parameter is per agent
    with torch.no_grad():
        for p in agent.parameters():
            p[0].add_(0.3)
    after = agent(x, r)
    for name in ("action_logits", "value", "message_logits"):
        b, a = getattr(before, name), getattr(after, name)
        if b is None:
            continue
        torch.testing.assert_close(a[:, 1], b[:, 1], rtol=0, atol=0)
        assert not torch.allclose(a[:, 0], b[:, 0])
    # gradients: agent 1's outputs depend on agent 1's slices only
    agent.zero_grad()
    out = agent(x, r)
    total = out.action_logits[:, 1].sum() + out.value[:, 1].sum()
    if out.message_logits is not None:
        total = total + out.message_logits[:, 1].sum()
    total.backward()
    for p in agent.parameters():
        assert float(p.grad[0].abs().max()) == 0.0
        assert float(p.grad[1].abs().max()) > 0.0


def test_agent_input_of_one_agent_does_not_reach_the_other():
    torch.manual_seed(0)
    agent = NoCommAgent(8, 1)
    x = _obs(3, 8)
    y = x.clone()
    y[:, 0] += 5.0  # only agent 0 sees something else
    a, b = agent(x), agent(y)
    torch.testing.assert_close(a.action_logits[:, 1], b.action_logits[:, 1], rtol=0, atol=0)
    assert not torch.allclose(a.action_logits[:, 0], b.action_logits[:, 0])


# ---------------------------------------------------------------------------- the LDC message
def _manual_trunk(agent, x):
    h = x
    for layer in agent.trunk.layers:
        h = torch.relu(
            torch.stack([h[:, i] @ layer.weight[i] + layer.bias[i] for i in range(2)], 1)
        )
    return h


def test_binary_ldc_message_is_sigmoid_of_speaker_output():
    """Section 4: the message logit passes through a sigmoid, P(m = 1) = sigmoid(l)."""
    torch.manual_seed(0)
    agent = LDCAgent(8, frames=2)
    obs, received = _obs(9, 16), _received(9, 1, 2)
    out = agent(obs, received)
    # by hand: the input is the stack then the received bit itself; l = speaker(trunk(input))
    x = torch.cat((obs, received.float()), dim=-1)
    h = _manual_trunk(agent, x)
    sp = agent.speaker
    logit = torch.stack([h[:, i] @ sp.weight[i] + sp.bias[i] for i in range(2)], 1).squeeze(-1)
    probs = torch.softmax(out.message_logits, dim=-1)  # (N, 2, 1, 2)
    assert probs.shape == (9, 2, 1, 2)
    torch.testing.assert_close(probs[..., 0, 1], torch.sigmoid(logit))
    torch.testing.assert_close(probs[..., 0, 0], 1 - torch.sigmoid(logit))
    # the action and value heads read the same hidden layer
    ac = agent.actor
    logits = torch.stack([h[:, i] @ ac.weight[i] + ac.bias[i] for i in range(2)], 1)
    torch.testing.assert_close(out.action_logits, logits)


def test_kary_ldc_message_logits_are_the_speaker_output_per_token():
    torch.manual_seed(0)
    k, m = 5, 3
    agent = LDCAgent(8, frames=1, message_range=k, message_count=m)
    obs, received = _obs(4, 8), _received(4, m, k)
    out = agent(obs, received)
    onehot = torch.zeros(4, 2, m * k)
    for n in range(4):
        for i in range(2):
            for j in range(m):
                onehot[n, i, j * k + int(received[n, i, j])] = 1.0
    h = _manual_trunk(agent, torch.cat((obs, onehot), -1))
    sp = agent.speaker
    flat = torch.stack([h[:, i] @ sp.weight[i] + sp.bias[i] for i in range(2)], 1)
    torch.testing.assert_close(out.message_logits, flat.view(4, 2, m, k))


def test_received_message_changes_the_policy():
    torch.manual_seed(0)
    agent = LDCAgent(8, frames=1)
    obs = _obs(5, 8)
    zeros = torch.zeros(5, 2, 1, dtype=torch.long)
    ones = torch.ones(5, 2, 1, dtype=torch.long)
    assert not torch.allclose(agent(obs, zeros).action_logits, agent(obs, ones).action_logits)


def test_message_features_binary_is_the_bit():
    received = torch.tensor([[[0], [1]], [[1], [1]]])
    feats = message_features(received, 2)
    assert feats.dtype == torch.float32
    torch.testing.assert_close(feats, torch.tensor([[[0.0], [1.0]], [[1.0], [1.0]]]))
    assert message_input_dim(1, 2) == 1


def test_message_features_kary_is_one_hot_per_token():
    received = torch.tensor([[[2, 0], [1, 1]]])  # K = 3, M = 2
    feats = message_features(received, 3)
    expected = torch.tensor([[[0, 0, 1, 1, 0, 0], [0, 1, 0, 0, 1, 0]]], dtype=torch.float32)
    torch.testing.assert_close(feats, expected)
    assert message_input_dim(2, 3) == 6
    # two binary tokens are one-hot too (4 inputs), only the single bit is raw
    two_bits = message_features(torch.tensor([[[1, 0], [0, 0]]]), 2)
    torch.testing.assert_close(
        two_bits, torch.tensor([[[0, 1, 1, 0], [1, 0, 1, 0]]], dtype=torch.float32)
    )
    assert message_input_dim(2, 2) == 4


@pytest.mark.parametrize(("k", "m"), [(1, 1), (0, 1), (2, 0), (5, -1)])
def test_ldc_rejects_bad_message_space(k, m):
    with pytest.raises(ValueError, match=r"message_range|message_count"):
        LDCAgent(8, message_range=k, message_count=m)


# ---------------------------------------------------------------------------- frame stacking
def test_frame_stack_push_drops_the_oldest_frame():
    fs = FrameStack(num_envs=2, obs_dim=2, frames=3, device=torch.device("cpu"))
    f1 = torch.full((2, 2, 2), 1.0)
    f2 = torch.full((2, 2, 2), 2.0)
    f3 = torch.full((2, 2, 2), 3.0)
    f4 = torch.full((2, 2, 2), 4.0)
    out = fs.reset(f1)
    assert out.shape == (2, 2, 6)
    assert out[0, 0].tolist() == [0, 0, 0, 0, 1, 1]  # older frames are zeros
    fs.push(f2)
    assert fs.buffer[1, 1].tolist() == [0, 0, 1, 1, 2, 2]
    fs.push(f3)
    out = fs.push(f4)
    assert out[0, 1].tolist() == [2, 2, 3, 3, 4, 4]  # oldest first, f1 dropped


def test_frame_stack_reset_zeros_the_old_frames():
    fs = FrameStack(2, 2, 3, torch.device("cpu"))
    fs.reset(torch.ones(2, 2, 2))
    fs.push(torch.full((2, 2, 2), 2.0))
    fs.push(torch.full((2, 2, 2), 3.0))
    out = fs.reset(torch.full((2, 2, 2), 9.0))
    assert out[0, 0].tolist() == [0, 0, 0, 0, 9, 9]
    assert out[1, 1].tolist() == [0, 0, 0, 0, 9, 9]


def test_frame_stack_masked_reset_only_touches_masked_envs():
    fs = FrameStack(3, 1, 3, torch.device("cpu"))
    fs.reset(torch.ones(3, 2, 1))
    fs.push(torch.full((3, 2, 1), 2.0))  # every stack is [0, 1, 2]
    new = torch.full((3, 2, 1), 7.0)
    out = fs.reset(new, mask=torch.tensor([False, True, False]))
    assert out[0].tolist() == [[0, 1, 2], [0, 1, 2]]
    assert out[1].tolist() == [[0, 0, 7], [0, 0, 7]]
    assert out[2].tolist() == [[0, 1, 2], [0, 1, 2]]


# ---------------------------------------------------------------------------- sampling
def test_sample_categorical_greedy_is_argmax():
    logits = torch.tensor([[0.1, 2.0, -1.0], [3.0, 0.0, 2.9], [-5.0, -4.0, -4.5]])
    assert sample_categorical(logits, greedy=True).tolist() == [1, 0, 1]
    batched = logits.view(1, 3, 3).expand(4, 3, 3)
    assert sample_categorical(batched, greedy=True).tolist() == [[1, 0, 1]] * 4


def test_sample_categorical_frequencies_match_softmax():
    probs = torch.tensor([0.5, 0.3, 0.15, 0.05])
    logits = probs.log().expand(20000, 4) + 1.7  # a shift does not change the distribution
    gen = torch.Generator().manual_seed(123)
    draws = sample_categorical(logits, gen)
    assert draws.shape == (20000,)
    freq = torch.bincount(draws, minlength=4).float() / 20000
    # 4 standard errors of a frequency near 0.5 with 20000 draws is about 0.014
    torch.testing.assert_close(freq, probs, atol=0.015, rtol=0)


def test_sample_categorical_is_seeded_and_never_picks_impossible():
    logits = torch.tensor([0.0, 0.0, float("-inf"), 0.0]).expand(5000, 4)
    a = sample_categorical(logits, torch.Generator().manual_seed(5))
    b = sample_categorical(logits, torch.Generator().manual_seed(5))
    c = sample_categorical(logits, torch.Generator().manual_seed(6))
    assert torch.equal(a, b)
    assert not torch.equal(a, c)
    assert int((a == 2).sum()) == 0
    assert set(a.tolist()) == {0, 1, 3}


def test_log_prob_entropy_hand_values():
    # probabilities 1/6, 2/6, 3/6
    logits = torch.tensor([[0.0, math.log(2), math.log(3)], [1.0, 1.0, 1.0]])
    choice = torch.tensor([2, 0])
    logp, entropy = log_prob_entropy(logits, choice)
    h = -(1 / 6 * math.log(1 / 6) + 2 / 6 * math.log(2 / 6) + 3 / 6 * math.log(3 / 6))
    torch.testing.assert_close(logp, torch.tensor([math.log(0.5), math.log(1 / 3)]))
    torch.testing.assert_close(entropy, torch.tensor([h, math.log(3)]))


def test_log_prob_entropy_batched_shapes():
    logits = torch.zeros(4, 2, 3, 5)  # (N, agents, tokens, symbols), uniform
    choice = torch.zeros(4, 2, 3, dtype=torch.long)
    logp, entropy = log_prob_entropy(logits, choice)
    assert logp.shape == entropy.shape == (4, 2, 3)
    torch.testing.assert_close(logp, torch.full((4, 2, 3), -math.log(5)))
    torch.testing.assert_close(entropy, torch.full((4, 2, 3), math.log(5)))
