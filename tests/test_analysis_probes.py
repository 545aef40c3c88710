"""The chapter-05 analysis (:mod:`plancomm.analysis.probes`): the recorder sees what the core
and the model did, the probes of the chapter's tables find signals that are planted and the
message term is the loss's."""

import dataclasses

import numpy as np
import pytest
import torch

from plancomm.a2c import Batch, a2c_loss, collect_rollout
from plancomm.analysis import gradients, probes
from plancomm.config import Config, make_agent, seed_everything
from plancomm.env.core import MOVES, GridCore
from plancomm.regression import episode_split
from plancomm.rollout import Runner, Trace, play_episodes

torch.set_num_threads(1)

CFG = Config(
    model="ic",
    grid_size=6,
    vision_range=2,
    max_cycles=25,
    message_range=8,
    message_count=8,
    scheme="rolling",
    num_envs=8,
    rollout_steps=5,
)


def untrained(cfg: Config = CFG):
    seed_everything(0)
    return make_agent(cfg)


def with_steps(trace: Trace, **fields: np.ndarray) -> Trace:
    """A copy of ``trace`` with some per-step fields replaced."""
    return dataclasses.replace(trace, steps={**trace.steps, **fields})


@pytest.fixture(scope="module")
def trace() -> Trace:
    return probes.record_ic_episodes(untrained(), CFG, episodes=24, seed=3)


# ---------------------------------------------------------------------------- the recorder
def test_recorded_shapes_and_row_order(trace):
    n = trace.rows
    assert set(trace.steps) == set(probes.RECORDED) | set(probes.INTERNALS)
    assert probes.plan_horizon(trace) == 3
    assert trace.z.shape == (n, 2, 64) and trace.plan.shape == (n, 2, 3, 64)
    assert trace.imagined.shape == (n, 2, 3) and trace.attention.shape == (n, 2, 3, 3)
    assert trace.message_logits.shape == (n, 2, 8, 8) and trace.sent.shape == (n, 2, 8)
    assert trace.obs.shape == (n, 2, 11) and trace.goals.shape == (24, 2, 2)
    order = np.lexsort((trace.step, trace.episode))
    np.testing.assert_array_equal(order, np.arange(n))  # sorted by episode, then step
    for e in range(trace.episodes):  # each episode: steps 0..L-1, contiguous
        steps = trace.step[trace.episode == e]
        np.testing.assert_array_equal(steps, np.arange(len(steps)))
        assert len(steps) == trace.length[e]
    np.testing.assert_allclose(trace.attention.sum(-1), 1.0, rtol=1e-5)
    assert (trace.z >= 0).all() and (trace.plan >= 0).all()  # ReLU outputs


def test_recorder_plays_the_shared_episodes(trace):
    """The hooks only watch: the same seed without them plays the same episodes."""
    plain = play_episodes(untrained(), CFG, 24, seed=3, record=("actions", "sent"))
    for name in ("success", "length", "ret", "goals", "swap", "final_goal", "episode", "step"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(trace, name), err_msg=name)
    np.testing.assert_array_equal(plain.actions, trace.actions)
    np.testing.assert_array_equal(plain.sent, trace.sent)


def test_recorder_positions_match_the_core_and_its_dynamics(trace):
    core = GridCore(CFG.env_config(), num_envs=24, seed=3)  # the Runner's core, same seed
    core.reset()
    first = trace.step == 0
    np.testing.assert_array_equal(trace.positions[first], core.agents.long().numpy())
    np.testing.assert_array_equal(trace.goals, core.goals.long().numpy())
    np.testing.assert_array_equal(trace.swap, core.swap.numpy())
    moved = np.clip(trace.positions + np.asarray(MOVES)[trace.actions], 0, CFG.grid_size - 1)
    np.testing.assert_array_equal(trace.next_positions, moved)
    # the observation's own position is the core's (scaled by 1 / (X - 1))
    np.testing.assert_allclose(trace.obs[..., :2] * (CFG.grid_size - 1), trace.positions, atol=1e-5)
    nxt, valid = probes.future_positions(trace, 1)
    np.testing.assert_array_equal(nxt, trace.next_positions)
    assert valid.all()
    two, valid2 = probes.future_positions(trace, 2)
    same = trace.episode[1:] == trace.episode[:-1]  # row r+1 is step t+1 of the same episode
    np.testing.assert_array_equal(valid2[:-1], same)
    assert not valid2[-1]
    np.testing.assert_array_equal(two[:-1][same], trace.next_positions[1:][same])
    np.testing.assert_array_equal(trace.positions[1:][same], trace.next_positions[:-1][same])


def test_recorder_internals_are_the_models_and_hooks_are_removed():
    agent = untrained()
    greedy = probes.record_ic_episodes(agent, CFG, episodes=6, seed=1, greedy=True)
    np.testing.assert_array_equal(greedy.sent, greedy.message_logits.argmax(-1))
    assert not agent.encoder._forward_hooks and not agent.mgn._forward_hooks
    assert not agent.itgm._forward_hooks
    # replaying the recorded imagined actions from the same inputs gives the recorded logits
    runner = Runner(agent, CFG, 6, seed=1, greedy=True)
    runner.reset()
    stack, heard = runner.stack.buffer.clone(), runner.received()
    first = greedy.step == 0
    out = agent(stack, heard, replay=torch.as_tensor(greedy.imagined[first]))
    np.testing.assert_allclose(
        out.message_logits.detach().numpy(), greedy.message_logits[first], rtol=1e-5, atol=1e-6
    )


def test_recording_is_deterministic_per_seed(trace):
    again = probes.record_ic_episodes(untrained(), CFG, episodes=24, seed=3)
    for f in dataclasses.fields(Trace):
        a, b = getattr(trace, f.name), getattr(again, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=f.name)
    assert set(trace.steps) == set(again.steps)
    for name in trace.steps:
        np.testing.assert_array_equal(trace[name], again[name], err_msg=name)
    other = probes.record_ic_episodes(untrained(), CFG, episodes=24, seed=4)
    assert not np.array_equal(other.goals, trace.goals)


def test_recorder_rejects_agents_without_a_plan_and_bad_sizes():
    ldc = dataclasses.replace(CFG, model="ldc", message_range=2, message_count=1)
    with pytest.raises(ValueError, match="IntentionAgent"):
        probes.record_ic_episodes(make_agent(ldc), ldc, episodes=2)
    agent = untrained()
    with pytest.raises(ValueError, match="episodes must be"):
        probes.record_ic_episodes(agent, CFG, episodes=0)
    assert not agent.encoder._forward_hooks  # removed on failure too


# ---------------------------------------------------------------------------- targets
def test_goals_in_view_follow_each_agents_order(trace):
    view = probes.goals_in_view(trace)
    g = trace.goals[trace.episode]
    np.testing.assert_array_equal(view[:, 0], g)
    sw = trace.swap[trace.episode]
    assert sw.any() and (~sw).any()
    np.testing.assert_array_equal(view[sw, 1, 0], g[sw, 1])
    np.testing.assert_array_equal(view[~sw, 1, 0], g[~sw, 0])
    seen = probes.goal_visible(trace)
    offset = np.abs(view - trace.positions[:, :, None]).max(-1)
    np.testing.assert_array_equal(seen, offset <= CFG.vision_range)


def test_walk_actions_moves_and_stops_at_walls():
    start = np.array([[0, 0], [2, 3]])
    acts = np.array([[1, 3, 4], [2, 2, 0]])  # up, left (both into walls), right; down, down, stay
    np.testing.assert_array_equal(probes.walk_actions(start, acts, 4), [[0, 1], [3, 3]])
    with pytest.raises(ValueError, match="leading axes"):
        probes.walk_actions(start, acts[:1], 4)
    with pytest.raises(ValueError, match="k must be"):
        probes.future_positions(None, -1)


# ---------------------------------------------------------------------------- chapter tables
def test_plan_probe_finds_a_plan_that_encodes_the_future(trace):
    """Write the true future positions into the imagined states: the probe from z_(t+k)
    must then find them exactly, for every k (this checks the alignment of k)."""
    horizon = probes.plan_horizon(trace)
    planted = with_steps(trace, plan=trace.plan.copy())
    for k in range(1, horizon + 1):
        future, _ = probes.future_positions(trace, k)
        planted.plan[:, :, k - 1, :2] = future
    test = episode_split(trace.episode, 0.3, seed=0)
    table = probes.plan_position_probes(planted, test)
    imagined = table[table["source"] == "imagined z_(t+k)"]
    assert len(imagined) == 2 * horizon
    assert (imagined["accuracy"] == 1.0).all()
    still = table[(table["source"] == "has not moved") & (table["k"] == 1)].set_index("agent")
    for a in (0, 1):
        expected = (trace.positions[test, a] == trace.next_positions[test, a]).all(-1).mean()
        assert still.loc[a, "accuracy"] == pytest.approx(expected)
    plain = probes.plan_position_probes(trace, test)  # an untrained plan encodes far less
    assert (plain[plain["source"] == "imagined z_(t+k)"]["accuracy"] < 0.9).all()


def test_message_probe_reads_a_message_that_names_the_action(trace):
    named = with_steps(trace, sent=trace.sent.copy())
    named.sent[:, :, 0] = trace.actions  # component 0 says the action taken at t
    test = episode_split(trace.episode, 0.3, seed=0)
    table = probes.message_probes(named, test).set_index(["sender", "target"])
    for a in (0, 1):
        assert table.loc[(a, "own action at t"), "from message"] == 1.0
        assert table.loc[(a, "own action at t"), "majority"] < 0.7
    assert {"goal_a position (when seen)", "own position at t+3"} <= set(
        table.index.get_level_values("target")
    )


def test_message_statistics_measure_information_in_bits(trace):
    freq, stats = probes.message_statistics(trace)
    assert len(stats) == 16
    assert freq.shape == (2, 8, 8)
    np.testing.assert_allclose(freq.sum(-1), 1.0)
    flat = with_steps(trace, message_logits=np.zeros_like(trace.message_logits))
    _, uniform = probes.message_statistics(flat)
    np.testing.assert_allclose(uniform["H(M) bits"], 3.0)
    np.testing.assert_allclose(uniform["I(M; plan) bits"], 0.0, atol=1e-12)
    # a deterministic message: symbol = the agent's action at t (5 of 8 symbols used)
    chosen = np.eye(8)[trace.actions][:, :, None, :] > 0  # (N, 2, 1, 8)
    sharp = np.where(chosen, 0.0, -1e4) + np.zeros_like(trace.message_logits)
    _, det = probes.message_statistics(with_steps(trace, message_logits=sharp))
    np.testing.assert_allclose(det["H(M | plan) bits"], 0.0, atol=1e-9)
    np.testing.assert_allclose(det["I(M; plan) bits"], det["H(M) bits"], atol=1e-9)
    assert (det["H(M) bits"] > 1.0).all()
    np.testing.assert_allclose(probes.mean_attention(trace).sum(-1), 1.0, rtol=1e-5)


def test_imagining_each_action_is_the_itgm_replaying_it(trace):
    agent = untrained()
    plans = probes.imagine_each_action(agent, trace.z[:40])
    assert plans.shape == (40, 2, 5, 3, 64)
    first = trace.imagined[:40, :, 0]  # the recorded plan's first action, per row and agent
    for a in (0, 1):
        chosen = plans[np.arange(40), a, first[:, a], 0]
        np.testing.assert_allclose(chosen, trace.plan[:40, a, 0], rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="z must be"):
        probes.imagine_each_action(agent, trace.z[:4, 0])
    test = episode_split(trace.episode, 0.3, seed=0)
    moves = probes.counterfactual_moves(agent, trace, test)
    assert len(moves) == 2 * 3 * 5
    up = moves[(moves["action"] == "up") & (moves["k"] == 1)]
    assert (up["real d_row"] < 0).all() and (up["real d_col"] == 0).all()


# ---------------------------------------------------------------------------- gradients
@pytest.fixture(scope="module")
def batch() -> tuple[torch.nn.Module, Batch]:
    agent = untrained()
    runner = Runner(agent, CFG, CFG.num_envs, seed=0)
    runner.reset()
    return agent, collect_rollout(runner)


def test_message_term_is_the_losss(batch):
    agent, b = batch
    assert isinstance(b, Batch) and b.steps.stack.shape[:2] == b.valid.shape
    _, parts, _ = a2c_loss(agent, b, CFG)
    term = gradients.message_term(agent, b, CFG)
    assert float(term.detach()) == pytest.approx(parts["message_loss"], rel=1e-5, abs=1e-7)


def test_message_gradient_reaches_w_trans_w_enc_and_pi_act_only_through_straight_through(batch):
    agent, b = batch
    on = gradients.message_gradient_norms(agent, b, CFG, use_straight_through=True)
    off = gradients.message_gradient_norms(agent, b, CFG, use_straight_through=False)
    assert agent.straight_through  # restored
    for name in ("W_enc (encoder)", "W_trans (ITGM)", "W_head (MGN)", "W_Q, W_K, W_V (MGN)"):
        assert on[name] > 0 and off[name] > 0, name
    assert on["pi_act output layer"] > 0 and off["pi_act output layer"] == 0.0
    assert on["critic"] == 0.0 and off["critic"] == 0.0
    with pytest.raises(ValueError, match="IntentionAgent"):
        gradients.message_gradient_norms(torch.nn.Linear(2, 2), b, CFG, True)
    with pytest.raises(ValueError, match="straight_through"):
        with gradients.straight_through(torch.nn.Linear(2, 2), True):
            pass
