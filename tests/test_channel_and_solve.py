"""What a run records of its messages (saturation, the speakers' information, listening) and of
its path to solving (greedy-success checks, early stop); a straight-through channel trained for
a minute sends bits whose argmax serves the receiver as well as their samples."""

import pytest
import torch

from plancomm.a2c import train
from plancomm.analysis.protocol import channel_measures, message_saturation
from plancomm.config import Config, make_agent, seed_everything
from plancomm.evaluation import evaluate
from plancomm.intention_task import IntentAnnouncer
from plancomm.scripted import GoalCellAnnouncer
from plancomm.solve import SolveWatch

torch.set_num_threads(1)

FORCED3 = dict(grid_size=3, vision_range=None, forced_communication=True, max_cycles=20)


def test_scripted_codes_are_saturated_and_informative_an_untrained_one_is_not():
    cfg = Config(model="ldc", message_range=3, message_count=2, **FORCED3)
    announced = channel_measures(GoalCellAnnouncer.from_config(cfg), cfg, 256)
    assert announced["saturation"] == 1.0
    assert min(announced["speaker_bits"]) > 2.5  # one of 9 cells (3.17 bits), near enough
    assert announced["listening"] > 1.0
    # the held-out decoder names the teammate's goal from every announcement, not by guessing
    assert min(announced["decoded"]) == 1.0 and max(announced["decoded_majority"]) < 0.3
    bits = Config(
        model="ldc",
        scheme="rolling",
        message_range=2,
        message_count=6,
        channel="straight-through",
        **FORCED3,
    )
    seed_everything(0)
    fresh = channel_measures(make_agent(bits), bits, 256)
    assert fresh["saturation"] < 0.2 and max(fresh["speaker_bits"]) < 1.0
    gains = [d - m for d, m in zip(fresh["decoded"], fresh["decoded_majority"], strict=True)]
    assert max(gains) < 0.1  # babble: the decoder can do little better than guess
    intent = Config(model="ldc", grid_size=4, vision_range=0, goals_visible=True, max_cycles=3)
    measured = channel_measures(IntentAnnouncer.from_config(intent), intent, 256)
    assert measured["saturation"] == 1.0 and min(measured["speaker_bits"]) > 0.1
    assert (
        min(d - m for d, m in zip(measured["decoded"], measured["decoded_majority"], strict=True))
        > 0.05
    )


def test_saturation_counts_tokens_whose_top_symbol_is_sure():
    cfg = Config(model="ldc", message_range=2, message_count=1, **FORCED3)
    seed_everything(0)
    agent = make_agent(cfg)
    with torch.no_grad():
        agent.speaker.weight.zero_()
        agent.speaker.bias.fill_(10.0)  # P(1) = sigmoid(10) > 0.95 everywhere
    assert message_saturation(agent, cfg, 64) == 1.0
    with torch.no_grad():
        agent.speaker.bias.fill_(1.0)  # P(1) = 0.73: never saturated
    assert message_saturation(agent, cfg, 64) == 0.0


def test_solve_watch_checks_on_schedule_and_stops_after_solving():
    cfg = Config(model="nocomm", scheme="rolling", total_env_steps=12_800, **FORCED3)
    never = SolveWatch(cfg, 1.0, 2_560, 16, extend=None)
    result = train(cfg, progress=False, on_update=never)
    assert [s for s, _ in never.curve] == [2560, 5120, 7680, 10240, 12800]
    assert never.solved_at is None and result.metrics[-1]["env_steps"] == 12_800
    assert never.record()["solve_env_steps"] is None
    always = SolveWatch(cfg, 0.0, 2_560, 16, extend=2.0)  # solved at the first check
    result = train(cfg, progress=False, on_update=always)
    assert always.solved_at == 2560 and result.metrics[-1]["env_steps"] == 5120


@pytest.mark.parametrize("bad", [{"target": 1.5}, {"interval": 0}, {"extend": 0.5}])
def test_solve_watch_rejects_bad_settings_by_name(bad):
    cfg = Config(model="nocomm", **FORCED3)
    args = {"target": 0.9, "interval": 100, "episodes": 8, "extend": None} | bad
    with pytest.raises(ValueError, match=next(iter(bad))):
        SolveWatch(cfg, **args)


@pytest.mark.slow
def test_a_straight_through_channel_trains_bits_its_argmax_can_carry():
    # forced 3 x 3: success needs each agent to be told its goal; about a minute of one core
    cfg = Config(
        model="ldc",
        scheme="rolling",
        message_range=2,
        message_count=4,
        channel="straight-through",
        lr=3e-3,
        total_env_steps=1_200_000,
        seed=0,
        **FORCED3,
    )
    agent = train(cfg, progress=False).agent
    sampled = evaluate(agent, cfg, 1000)["success_rate"]
    greedy = evaluate(agent, cfg, 1000, greedy=True)["success_rate"]
    shuffled = evaluate(agent, cfg, 1000, greedy=True, ablate="shuffle")["success_rate"]
    assert sampled > 0.6  # a protocol emerged (the random policy: about 14%)
    assert greedy >= sampled - 0.05  # its argmax messages say what its samples say
    assert shuffled < greedy - 0.3  # and the receiver needs this episode's messages
    assert message_saturation(agent, cfg, 500) > 0.5
