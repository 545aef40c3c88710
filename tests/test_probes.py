"""The chapter-05 probes: the recorder sees what the core and the model did, the ridge probe
finds linear maps that exist and none that do not, and the message term is the loss's."""

import dataclasses

import numpy as np
import pytest
import torch

from plancomm import probes
from plancomm.env.core import MOVES, GridCore
from plancomm.train import Config, Runner, a2c_loss, collect_rollout, make_agent, seed_everything

torch.set_num_threads(1)

CFG = Config(model="ic", grid_size=6, vision_range=2, max_cycles=25, message_range=8,
             message_count=8, scheme="rolling", num_envs=8, rollout_steps=5)  # fmt: skip


def untrained(cfg: Config = CFG):
    seed_everything(0)
    return make_agent(cfg)


@pytest.fixture(scope="module")
def trace() -> probes.ICTrace:
    return probes.record_ic_episodes(untrained(), CFG, episodes=24, seed=3)


# ---------------------------------------------------------------------------- the recorder
def test_recorded_shapes_and_row_order(trace):
    n = trace.rows
    assert trace.z.shape == (n, 2, 64) and trace.plan.shape == (n, 2, 3, 64)
    assert trace.imagined.shape == (n, 2, 3) and trace.attention.shape == (n, 2, 3, 3)
    assert trace.message_logits.shape == (n, 2, 8, 8) and trace.sent.shape == (n, 2, 8)
    assert trace.obs.shape == (n, 2, 11) and trace.goals.shape == (24, 2, 2)
    order = np.lexsort((trace.step, trace.episode))
    np.testing.assert_array_equal(order, np.arange(n))  # sorted by episode, then step
    for e in range(trace.episodes):  # each episode: steps 0..L-1, contiguous
        steps = trace.step[trace.episode == e]
        np.testing.assert_array_equal(steps, np.arange(len(steps)))
    np.testing.assert_allclose(trace.attention.sum(-1), 1.0, rtol=1e-5)
    assert (trace.z >= 0).all() and (trace.plan >= 0).all()  # ReLU outputs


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
    np.testing.assert_allclose(trace.obs[..., :2] * (CFG.grid_size - 1), trace.positions,
                               atol=1e-5)  # fmt: skip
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
    out = agent(stack, heard, imagined=torch.as_tensor(greedy.imagined[first]))
    np.testing.assert_allclose(out.message_logits.detach().numpy(),
                               greedy.message_logits[first], rtol=1e-5, atol=1e-6)  # fmt: skip


def test_recording_is_deterministic_per_seed(trace):
    again = probes.record_ic_episodes(untrained(), CFG, episodes=24, seed=3)
    for f in dataclasses.fields(probes.ICTrace):
        a, b = getattr(trace, f.name), getattr(again, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=f.name)
    other = probes.record_ic_episodes(untrained(), CFG, episodes=24, seed=4)
    assert not np.array_equal(other.goals, trace.goals)


def test_recorder_rejects_agents_without_a_plan_and_bad_sizes():
    ldc = dataclasses.replace(CFG, model="ldc", message_range=2, message_count=1)
    with pytest.raises(ValueError, match="IntentionAgent"):
        probes.record_ic_episodes(make_agent(ldc), ldc, episodes=2)
    with pytest.raises(ValueError, match="episodes must be"):
        probes.record_ic_episodes(untrained(), CFG, episodes=0)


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


# ---------------------------------------------------------------------------- the probe
def test_ridge_recovers_a_known_linear_map():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(2000, 6))
    w = rng.normal(size=(6, 3))
    y = x @ w + np.array([1.0, -2.0, 0.5]) + 0.01 * rng.normal(size=(2000, 3))
    probe = probes.fit_ridge(x, y, alpha=1e-3)
    np.testing.assert_allclose(probe.weight, w, atol=0.01)
    np.testing.assert_allclose(probe.bias, [1.0, -2.0, 0.5], atol=0.01)
    assert probes.r2_score(y, probe.predict(x)) > 0.999
    shrunk = probes.fit_ridge(x, y, alpha=1e6)  # heavy ridge shrinks towards the mean
    assert np.abs(shrunk.weight).max() < 0.05 * np.abs(w).max()


def test_r2_and_cell_accuracy():
    t = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]])
    assert probes.r2_score(t, t) == 1.0
    assert probes.r2_score(t, np.tile(t.mean(0), (3, 1))) == pytest.approx(0.0)
    cells = np.array([[0, 1], [2, 3], [5, 5]])
    pred = np.array([[0.4, 1.6], [2.2, 2.6], [9.0, 5.4]])  # -> (0, 2) wrong, (2, 3), (5, 5)
    assert probes.cell_accuracy(cells, pred, grid_size=6) == pytest.approx(2 / 3)  # clipped
    with pytest.raises(ValueError, match="equal"):
        probes.r2_score(t, t[:2])


def test_a_probe_on_pure_noise_is_at_chance():
    rng = np.random.default_rng(1)
    episode = np.repeat(np.arange(200), 20)
    test = probes.episode_split(episode, 0.3, seed=0)
    x = rng.normal(size=(len(episode), 16))
    labels = rng.integers(0, 5, len(episode))
    score = probes.probe_classes(x, labels, test, 5)
    assert abs(score["accuracy"] - 0.2) < 0.03
    cells = rng.integers(0, 4, (len(episode), 2))
    cell_score = probes.probe_cells(x, cells, test, grid_size=4)
    assert cell_score["R2"] < 0.01
    assert cell_score["accuracy"] < 0.15  # 16 cells: chance is 1/16 and at best a few % more


def test_constant_baselines():
    cells = np.array([[0, 0], [0, 0], [2, 2], [1, 1], [0, 0], [1, 1]])
    test = np.array([False, False, False, True, True, True])
    assert probes.majority_cell_accuracy(cells, test) == pytest.approx(1 / 3)  # mode (0, 0)
    # training mean (2/3, 2/3) rounds to (1, 1)
    assert probes.mean_cell_accuracy(cells, test, grid_size=3) == pytest.approx(2 / 3)


def test_a_probe_finds_a_signal_that_is_there():
    rng = np.random.default_rng(2)
    episode = np.repeat(np.arange(100), 10)
    test = probes.episode_split(episode, 0.3, seed=0)
    labels = rng.integers(0, 5, len(episode))
    x = np.eye(5)[labels] + 0.1 * rng.normal(size=(len(episode), 5))
    assert probes.probe_classes(x, labels, test, 5)["accuracy"] == 1.0


def test_episode_split_holds_out_whole_episodes_deterministically():
    episode = np.repeat(np.arange(50), 7)
    test = probes.episode_split(episode, 0.2, seed=5)
    assert np.array_equal(test, probes.episode_split(episode, 0.2, seed=5))
    assert not np.array_equal(test, probes.episode_split(episode, 0.2, seed=6))
    held = np.unique(episode[test])
    assert len(held) == 10 and not np.isin(held, episode[~test]).any()
    with pytest.raises(ValueError, match="test_fraction"):
        probes.episode_split(episode, 1.0)
    with pytest.raises(ValueError, match="2 episodes"):
        probes.episode_split(np.zeros(5, dtype=int))


def test_bad_probe_inputs_are_value_errors():
    with pytest.raises(ValueError, match="alpha"):
        probes.fit_ridge(np.ones((3, 2)), np.ones(3), alpha=-1.0)
    with pytest.raises(ValueError, match="shape"):
        probes.fit_ridge(np.ones((3, 2)), np.ones(4))
    with pytest.raises(ValueError, match=r"symbols in 0\.\.7"):
        probes.one_hot(np.array([[8]]), 8)
    with pytest.raises(ValueError, match="labels must lie"):
        probes.probe_classes(np.ones((4, 1)), np.array([0, 1, 2, 9]), np.array([0, 0, 1, 1]) > 0, 5)
    with pytest.raises(ValueError, match="training and test"):
        probes.probe_cells(np.ones((4, 1)), np.ones((4, 2)), np.ones(4, dtype=bool), 4)


# ---------------------------------------------------------------------------- chapter tables
def test_plan_probe_finds_a_plan_that_encodes_the_future(trace):
    """Write the true future positions into the imagined states: the probe from z_(t+k)
    must then find them exactly, for every k (this checks the alignment of k)."""
    planted = dataclasses.replace(trace, plan=trace.plan.copy())
    for k in range(1, trace.horizon + 1):
        future, _ = probes.future_positions(trace, k)
        planted.plan[:, :, k - 1, :2] = future
    test = probes.episode_split(trace.episode, 0.3, seed=0)
    table = probes.plan_position_probes(planted, test)
    imagined = table[table["source"] == "imagined z_(t+k)"]
    assert len(imagined) == 2 * trace.horizon
    assert (imagined["accuracy"] == 1.0).all()
    still = table[(table["source"] == "has not moved") & (table["k"] == 1)].set_index("agent")
    for a in (0, 1):
        expected = (trace.positions[test, a] == trace.next_positions[test, a]).all(-1).mean()
        assert still.loc[a, "accuracy"] == pytest.approx(expected)
    plain = probes.plan_position_probes(trace, test)  # an untrained plan encodes far less
    assert (plain[plain["source"] == "imagined z_(t+k)"]["accuracy"] < 0.9).all()


def test_message_probe_reads_a_message_that_names_the_action(trace):
    named = dataclasses.replace(trace, sent=trace.sent.copy())
    named.sent[:, :, 0] = trace.actions  # component 0 says the action taken at t
    test = probes.episode_split(trace.episode, 0.3, seed=0)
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
    flat = dataclasses.replace(trace, message_logits=np.zeros_like(trace.message_logits))
    _, uniform = probes.message_statistics(flat)
    np.testing.assert_allclose(uniform["H(M) bits"], 3.0)
    np.testing.assert_allclose(uniform["I(M; plan) bits"], 0.0, atol=1e-12)
    # a deterministic message: symbol = the agent's action at t (5 of 8 symbols used)
    chosen = np.eye(8)[trace.actions][:, :, None, :] > 0  # (N, 2, 1, 8)
    sharp = np.where(chosen, 0.0, -1e4) + np.zeros_like(trace.message_logits)
    _, det = probes.message_statistics(dataclasses.replace(trace, message_logits=sharp))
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
    test = probes.episode_split(trace.episode, 0.3, seed=0)
    moves = probes.counterfactual_moves(agent, trace, test)
    assert len(moves) == 2 * 3 * 5
    up = moves[(moves["action"] == "up") & (moves["k"] == 1)]
    assert (up["real d_row"] < 0).all() and (up["real d_col"] == 0).all()


# ---------------------------------------------------------------------------- gradients
@pytest.fixture(scope="module")
def batch():
    agent = untrained()
    runner = Runner(agent, CFG, CFG.num_envs, seed=0)
    runner.reset()
    return agent, collect_rollout(runner)


def test_message_term_is_the_losss(batch):
    agent, b = batch
    _, parts, _ = a2c_loss(agent, b, CFG)
    term = probes.message_term(agent, b, CFG)
    assert float(term.detach()) == pytest.approx(parts["message_loss"], rel=1e-5, abs=1e-7)


def test_message_gradient_reaches_w_trans_w_enc_and_pi_act_only_through_straight_through(batch):
    agent, b = batch
    on = probes.message_gradient_norms(agent, b, CFG, use_straight_through=True)
    off = probes.message_gradient_norms(agent, b, CFG, use_straight_through=False)
    assert agent.straight_through  # restored
    for name in ("W_enc (encoder)", "W_trans (ITGM)", "W_head (MGN)", "W_Q, W_K, W_V (MGN)"):
        assert on[name] > 0 and off[name] > 0, name
    assert on["pi_act output layer"] > 0 and off["pi_act output layer"] == 0.0
    assert on["critic"] == 0.0 and off["critic"] == 0.0
    with pytest.raises(ValueError, match="IntentionAgent"):
        probes.message_gradient_norms(torch.nn.Linear(2, 2), b, CFG, True)
