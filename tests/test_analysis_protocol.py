"""Unit tests of the protocol analysis (:mod:`plancomm.analysis.protocol`) with scripted teams
whose messages are known (``GoalAnnouncer``): one that announces its goal (about 1 bit about
the goal, as much as the goal's entropy) and one that sends coin flips (about 0 bits)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from plancomm.agents.common import TeamAgent
from plancomm.analysis.protocol import (
    GoalAnnouncer,
    action_given_received,
    contingency,
    entropy_bits,
    first_tokens,
    goal_targets,
    message_information,
    mutual_information,
    plugin_bias_bits,
    record_episodes,
)
from plancomm.config import Config
from plancomm.env.core import MOVES
from plancomm.evaluation import evaluate, protocol_counts
from plancomm.names import SILENCE
from plancomm.rollout import play_episodes

torch.set_num_threads(1)
GRID = 6


def config(**kw) -> Config:
    return Config(model="ldc", grid_size=GRID, frames=2, max_cycles=40, **kw)


@pytest.fixture(scope="module")
def traces():
    cfg = config()
    return {
        "announce": record_episodes(GoalAnnouncer(GRID, True), cfg, episodes=600, seed=1),
        "random": record_episodes(GoalAnnouncer(GRID, False), cfg, episodes=600, seed=1),
    }


def test_goal_announcer_is_a_talking_team_agent():
    agent = GoalAnnouncer(GRID)
    assert isinstance(agent, TeamAgent) and agent.talks
    assert (agent.message_range, agent.message_count) == (2, 1)


def test_scripted_team_succeeds_and_the_trace_is_consistent(traces):
    trace = traces["announce"]
    assert trace.success.mean() > 0.9
    assert trace.swap.mean() == pytest.approx(0.5, abs=0.1)  # both goal orders occur
    won = trace.success
    assert (trace.final_goal[won] >= 0).all()
    assert (trace.final_goal[won, 0] != trace.final_goal[won, 1]).all()  # distinct goals
    assert (trace.final_goal[~won] == -1).all()
    # the alive mask is a prefix; outside it every dense entry is -1
    alive = trace.alive
    assert (alive[:, 0]).all()
    assert (np.diff(alive.astype(int), axis=1) <= 0).all()
    sent, received = first_tokens(trace, "sent"), first_tokens(trace, "received")
    actions = trace.dense("actions")
    assert sent.shape == received.shape == actions.shape == (*alive.shape, 2)
    assert (sent[~alive] == -1).all() and (actions[~alive] == -1).all()
    assert (sent[alive] >= 0).all() and (actions[alive] >= 0).all()
    # message timing: what agent i sends at t, agent j receives at t + 1 (nothing at t = 0)
    both = alive[:, 1:]
    assert (received[:, 0] == SILENCE).all()  # nothing heard at the first step
    for i, j in ((0, 1), (1, 0)):
        assert (sent[:, :-1, i][both] == received[:, 1:, j][both]).all()
    # positions: each agent stands on the grid, and where its moves took it
    positions = trace.dense("positions")
    a0 = positions[:, :, 0]
    assert (a0[alive] >= 0).all() and (a0[alive] < GRID).all()
    moved = np.clip(positions[:, :-1] + np.asarray(MOVES)[actions[:, :-1]], 0, GRID - 1)
    np.testing.assert_array_equal(moved[both], positions[:, 1:][both])


def test_a_message_that_names_the_goal_carries_its_entropy(traces):
    info = message_information(traces["announce"]).set_index(["sender", "target"])
    for sender in ("agent 0", "agent 1"):
        row = info.loc[(sender, "goal slot")]
        assert row["H(target) bits"] > 0.9  # the slots are about equally often the goal
        assert row["MI bits"] > 0.9
        assert row["MI bits"] == pytest.approx(row["H(target) bits"], abs=0.05)
        assert row["p"] < 1e-6
    # agent 0's slots are the goal's index; agent 1's are shuffled by the swap bit it cannot
    # see, so its message says nothing about the index: the conversion to the sender's view
    # is what makes the message meaningful
    assert info.loc[("agent 0", "goal index"), "MI bits"] > 0.9
    assert info.loc[("agent 1", "goal index"), "MI bits"] < 0.02


def test_a_random_message_carries_nothing(traces):
    info = message_information(traces["random"])
    assert (info["H(message) bits"] > 0.95).all()  # the coin flips are fair
    assert (info["MI bits"] < 0.02).all()
    first = message_information(traces["random"], first_step_only=True)
    assert (first["samples"] <= 600).all()
    assert (first.loc[first["target"] == "goal slot", "p"] > 1e-3).all()


def test_first_step_only_counts_one_sample_per_episode(traces):
    trace = traces["announce"]
    first = message_information(trace, first_step_only=True, targets=["goal slot", "own action"])
    assert list(first["target"]) == ["goal slot", "own action"] * 2
    slot = first[first["target"] == "goal slot"]
    assert (slot["samples"] == trace.success.sum()).all()
    assert (first[first["target"] == "own action"]["samples"] == trace.episodes).all()


def test_goal_targets_are_undefined_outside_successful_episodes(traces):
    trace = traces["announce"]
    targets = goal_targets(trace)
    alive = trace.alive
    for name, values in targets.items():
        assert values.shape == (*alive.shape, 2), name
        assert (values[~alive] == -1).all(), name
    assert (targets["goal slot"][~trace.success] == -1).all()
    # the slot is the index for agent 0 and the index xor swap for agent 1
    won = trace.success
    assert (targets["goal slot"][won, 0, 0] == trace.final_goal[won, 0]).all()
    expected = trace.final_goal[won, 1] ^ trace.swap[won].astype(int)
    assert (targets["goal slot"][won, 0, 1] == expected).all()
    # agent 0 walks to the goal nearer to it: at the start its goal is never the farther one
    assert (targets["goal nearer to sender"][won, 0, 0] >= 1).all()


def test_side_from_teammate_on_a_placed_layout():
    trace = record_episodes(GoalAnnouncer(GRID, True), config(), episodes=4, seed=0)
    trace.goals[:] = [[1, 1], [4, 5]]  # goal 0 up-left, goal 1 down-right
    trace.positions[trace.step == 0] = [[0, 0], [3, 3]]  # agent 0 at (0, 0), agent 1 at (3, 3)
    trace.final_goal[:] = [0, 1]
    trace.success[:] = True
    t = goal_targets(trace)
    assert list(t["goal side from teammate (horizontal)"][0, 0]) == [0, 2]  # left of 1; right of 0
    assert list(t["goal side from teammate (vertical)"][0, 0]) == [0, 2]  # above 1; below 0
    assert list(t["goal nearer to sender"][0, 0]) == [2, 2]


def test_mutual_information_hand_cases():
    rng = np.random.default_rng(0)
    x = rng.integers(0, 2, 20000)
    assert mutual_information(x, x) == pytest.approx(entropy_bits(x))
    assert entropy_bits(x) == pytest.approx(1.0, abs=0.01)
    assert mutual_information(x, 1 - x) == pytest.approx(mutual_information(x, x))  # relabelled
    assert mutual_information(x, rng.integers(0, 5, 20000)) < 0.005
    # negative entries are undefined and ignored
    y = np.where(rng.random(20000) < 0.5, -1, x)
    assert mutual_information(x, y) == pytest.approx(entropy_bits(x[y >= 0]))
    assert entropy_bits(np.array([3, 3, 3])) == 0.0
    assert entropy_bits(np.array([-1, -1])) == 0.0


def test_plugin_bias_matches_independent_samples():
    rng = np.random.default_rng(1)
    n = 4000
    measured = [
        mutual_information(rng.integers(0, 2, n), rng.integers(0, 5, n)) for _ in range(200)
    ]
    table = contingency(rng.integers(0, 2, n), rng.integers(0, 5, n))
    assert plugin_bias_bits(table) == pytest.approx(4 / (2 * n * np.log(2)))
    assert np.mean(measured) == pytest.approx(plugin_bias_bits(table), rel=0.2)
    assert plugin_bias_bits(np.array([[3, 0], [0, 0]])) == 0.0  # one row, one column: no bias
    assert np.isnan(plugin_bias_bits(np.zeros((2, 2))))


def test_contingency_counts_pairs():
    table = contingency(np.array([0, 0, 1, 1, 1, -1]), np.array([2, 0, 2, 2, -1, 1]))
    np.testing.assert_array_equal(table, [[1, 0, 1], [0, 0, 2]])
    with pytest.raises(ValueError, match="same number"):
        contingency(np.zeros(3), np.zeros(4))


def test_record_episodes_and_evaluate_count_p_action_given_message_alike():
    """One implementation of the P(action | message) counts: the trace's (received, action)
    counts without each episode's first step are evaluate()'s protocol_counts (same seed)."""
    cfg = config()
    agent = GoalAnnouncer(GRID, False)
    trace = record_episodes(agent, cfg, episodes=50, seed=3)
    counts = evaluate(agent, cfg, episodes=50, seed=3, record_protocol=True)["protocol_counts"]
    np.testing.assert_array_equal(protocol_counts(trace), counts)
    assert np.asarray(counts).sum() > 0
    for receiver in (0, 1):
        np.testing.assert_array_equal(
            action_given_received(trace, receiver, skip_first=True), counts[receiver]
        )
    # the first steps hear SILENCE, no message, so counting them adds nothing; under the
    # zero ablation they hear symbol 0, and each episode adds one count to that row
    zeroed = record_episodes(agent, cfg, episodes=50, seed=3, ablate="zero")
    for receiver in (0, 1):
        every = action_given_received(trace, receiver)
        np.testing.assert_array_equal(every, action_given_received(trace, receiver, True))
        every = action_given_received(zeroed, receiver)
        skipped = action_given_received(zeroed, receiver, skip_first=True)
        assert skipped.sum() == every.sum() - zeroed.episodes
        assert (every[1:] == skipped[1:]).all() and every[0].sum() > skipped[0].sum()
    # the counts are contingency's table of the dense first tokens (independent check)
    heard, acts = first_tokens(trace, "received")[:, 1:, 0], trace.dense("actions")[:, 1:, 0]
    table = contingency(heard, acts)
    np.testing.assert_array_equal(
        action_given_received(trace, 0, skip_first=True)[: table.shape[0], : table.shape[1]],
        table,
    )
    with pytest.raises(ValueError, match="receiver"):
        action_given_received(trace, 2)


def test_record_episodes_refuses_a_silent_agent():
    from plancomm.agents import NoCommAgent

    with pytest.raises(ValueError, match="sends messages"):
        record_episodes(NoCommAgent(8, 2, 8, 1), config(), episodes=2)


def test_lowe_measures_find_the_announcers_protocol_and_not_a_babbler():
    """Signalling and listening are measures that can fail: the scripted announcer, whose
    messages name the teammate's goal cell and whose actions follow them, scores high on
    both; an untrained LDC team (babble it does not act on) scores near zero."""
    from plancomm.analysis.protocol import listening_distance, speaker_goal_information
    from plancomm.config import make_agent
    from plancomm.scripted import GoalCellAnnouncer

    cfg = Config(
        model="ldc",
        grid_size=5,
        forced_communication=True,
        message_range=5,
        message_count=2,
        scheme="rolling",
    )
    team = GoalCellAnnouncer(cfg.env_config())
    trace = play_episodes(team, cfg, 300, seed=1, record=("sent",))
    info = speaker_goal_information(trace)
    assert min(info) > 0.8 * math.log2(25 - 2)  # nearly every cell, told exactly (bits)
    assert listening_distance(team, cfg, episodes=64, steps=10) > 0.5
    torch.manual_seed(0)
    babbler = make_agent(cfg)
    trace = play_episodes(babbler, cfg, 300, seed=1, record=("sent",))
    assert max(speaker_goal_information(trace)) < 0.3 * min(info)
    assert listening_distance(babbler, cfg, episodes=64, steps=10) < 0.5
