"""Unit tests of the team runner and the episode recorder (:mod:`plancomm.rollout`): message
timing, ablations, evaluation and the Trace.

Expected values are worked out by hand from the paper (Section 4) and the documented rules, never
copied from a run of the code.
"""

from __future__ import annotations

import pytest
import torch
from _helpers import make_runner, play, tiny

from plancomm.config import Config, make_agent
from plancomm.evaluation import evaluate
from plancomm.names import SILENCE
from plancomm.rollout import Runner

torch.set_num_threads(1)


# ---------------------------------------------------------------------------- message timing
@pytest.mark.parametrize(("k", "m"), [(2, 1), (5, 3)])
def test_message_sent_at_t_is_received_by_the_teammate_at_t_plus_1(k, m):
    """Section 4: m_t^(i) is broadcast to agent j for use at t+1; pi(. | o_t^(i), m_{t-1}^(j))."""
    runner = make_runner(message_range=k, message_count=m, max_cycles=50)
    recs = play(runner, 6)
    sent = torch.stack([r.messages for r in recs])
    assert sent.shape == (6, 16, 2, m)
    assert len(set(sent.flatten().tolist())) == k  # messages vary: the check below means something
    for t in range(5):
        for i, j in ((0, 1), (1, 0)):
            assert torch.equal(recs[t].messages[:, i], recs[t + 1].received[:, j])
    # and Runner.received() between steps says the same
    heard = runner.received()
    assert torch.equal(heard[:, 0], recs[-1].messages[:, 1])
    assert torch.equal(heard[:, 1], recs[-1].messages[:, 0])


def test_nothing_is_received_at_an_episodes_first_step():
    runner = make_runner(max_cycles=50)
    recs = play(runner, 4)
    assert bool((recs[0].received == SILENCE).all())  # nothing heard: no message at all
    assert int(sum(int(r.messages.sum()) for r in recs)) > 0  # ones were sent meanwhile
    runner.reset()  # a new batch of episodes: nothing received, frame stacks restarted
    assert bool((runner.received() == SILENCE).all())
    d = runner.core.config.obs_dim
    torch.testing.assert_close(runner.stack.buffer[..., -d:], runner.core.observe())
    assert float(runner.stack.buffer[..., :-d].abs().sum()) == 0.0
    rec = runner.step(autoreset=False)
    assert bool((rec.received == SILENCE).all())


def test_autoreset_clears_messages_and_restarts_frame_stacks():
    runner = make_runner(num_envs=12, max_cycles=3, frames=3)
    d = runner.core.config.obs_dim
    runner.reset()
    resets = ones_at_reset = 0
    prev = runner.step(autoreset=True)
    for _ in range(8):
        done = prev.done
        obs_now = runner.core.observe()
        buf = runner.stack.buffer.clone()
        rec = runner.step(autoreset=True)
        if bool(done.any()):
            resets += int(done.sum())
            ones_at_reset += int(prev.messages[done].sum())
            # the finished episodes' successors: nothing heard, stack = zeros + first frame
            assert bool((rec.received[done] == SILENCE).all())
            assert float(rec.stack[done][..., :-d].abs().sum()) == 0.0
            torch.testing.assert_close(rec.stack[done][..., -d:], obs_now[done])
            torch.testing.assert_close(buf[done], rec.stack[done])
        keep = ~done
        # the others: the teammate's message and one more frame
        assert torch.equal(rec.received[keep], prev.messages[keep].flip(1))
        expected = torch.cat((prev.stack[keep][..., d:], obs_now[keep]), dim=-1)
        torch.testing.assert_close(rec.stack[keep], expected)
        prev = rec
    assert resets >= 12  # max_cycles 3: every env restarted at least once
    assert ones_at_reset > 0  # some of the cleared messages were ones


def test_autoreset_restarts_the_environment():
    runner = make_runner(num_envs=6, max_cycles=2)
    runner.reset()
    runner.step(autoreset=True)
    rec = runner.step(autoreset=True)  # t = 2 = max_cycles: every episode ended
    assert bool(rec.done.all())
    assert runner.core.t.tolist() == [0] * 6


# ---------------------------------------------------------------------------- ablations
def test_ablate_zero_and_one_replace_every_received_message():
    for ablate, value in (("zero", 0), ("one", 1)):
        runner = make_runner(ablate=ablate, message_range=5, message_count=3, max_cycles=50)
        recs = play(runner, 6)
        assert len(set(torch.cat([r.messages.flatten() for r in recs]).tolist())) == 5
        for r in recs:
            assert bool((r.received == value).all()), ablate


def test_ablate_shuffle_hears_another_environments_messages():
    n = 6
    runner = make_runner(
        ablate="shuffle", num_envs=n, message_range=5, message_count=3, max_cycles=50
    )
    recs = play(runner, 8)
    true_heard = [r.messages.flip(1) for r in recs]  # agent i hears agent j's message
    source = {}
    for b in range(n):
        candidates = [
            c
            for c in range(n)
            if all(torch.equal(recs[t + 1].received[b], true_heard[t][c]) for t in range(7))
        ]
        assert len(candidates) == 1, (b, candidates)
        source[b] = candidates[0]
    assert all(source[b] != b for b in range(n))  # a derangement: nobody hears its own
    assert sorted(source.values()) == list(range(n))  # a permutation of the environments


def test_ablate_random_draws_symbols_independent_of_the_true_ones():
    runner = make_runner(
        ablate="random", num_envs=32, message_range=5, message_count=3, max_cycles=50
    )
    recs = play(runner, 20)
    got = torch.stack([r.received for r in recs[1:]])
    true = torch.stack([r.messages.flip(1) for r in recs[:-1]])
    assert int(got.min()) >= 0
    assert int(got.max()) <= 4
    assert set(got.flatten().tolist()) == {0, 1, 2, 3, 4}
    agree = float((got == true).float().mean())
    assert agree < 0.4  # chance agreement is about 1/5; the true messages would give 1
    binary = make_runner(ablate="random", num_envs=32, max_cycles=50)
    recs = play(binary, 10)
    got = torch.stack([r.received for r in recs])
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


# ---------------------------------------------------------------------------- evaluation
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


def test_shuffle_ablation_needs_two_environments():
    cfg = Config(model="ldc", grid_size=4)
    with pytest.raises(ValueError, match="shuffle"):
        evaluate(make_agent(cfg), cfg, episodes=1, ablate="shuffle")


def test_play_episodes_records_rows_that_match_the_summary():
    from plancomm.rollout import play_episodes
    from plancomm.scripted import RandomPolicy

    cfg = tiny(max_cycles=15)
    torch.manual_seed(0)
    trace = play_episodes(
        make_agent(cfg), cfg, 40, seed=3, record=("actions", "sent", "received", "positions")
    )
    assert trace.rows == int(trace.length.sum())  # one row per step inside an episode
    assert (trace.step[trace.episode == 0] == range(trace.length[0])).all()  # contiguous, in order
    dense = trace.dense("actions")
    assert dense.shape == (40, int(trace.length.max()), 2)
    assert ((dense >= 0) == trace.alive[..., None]).all()  # -1 exactly after each episode's end
    summary = trace.summary()
    assert summary["success_rate"] == trace.success.mean()
    assert summary["mean_length"] == trace.length.mean()
    policy = play_episodes(RandomPolicy(1), cfg.env_config(), 40, seed=3)
    assert policy.success_rate == play_episodes(RandomPolicy(1), cfg, 40, seed=3).success_rate
    with pytest.raises(ValueError, match="talks"):
        play_episodes(RandomPolicy(1), cfg, 4, record=("sent",))
    with pytest.raises(ValueError, match="nothing"):
        play_episodes(make_agent(cfg), cfg, 4, record=("nothing",))


def test_nothing_received_is_a_zero_input_for_every_talking_agent():
    """At an episode's first step the teammate has said nothing: the network input of the
    message is the zero vector, not the embedding or one-hot of symbol 0."""
    from plancomm.agents.ldc import message_features

    silent = torch.full((3, 2, 4), SILENCE)
    assert float(message_features(silent, 5).abs().sum()) == 0.0
    assert float(message_features(torch.zeros(3, 2, 4, dtype=torch.long), 5).sum()) == 24.0
    cfg = Config(model="ic", grid_size=4)
    agent = make_agent(cfg)
    with torch.no_grad():
        emb = agent.encoder.embed(torch.full((2, 3, 8), SILENCE))
    assert emb.shape == (2, 3, 64) and float(emb.abs().sum()) == 0.0
    assert (
        float(agent.encoder.embed(torch.zeros(2, 3, 8, dtype=torch.long)).detach().abs().sum()) > 0
    )
