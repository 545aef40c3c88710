"""The intention task's yardsticks: the announcing team beats the convention team under the time
limit, because of its messages (another episode's messages cost it), and the convention team
never fails without one."""

import pytest
import torch

from plancomm.config import Config
from plancomm.env.core import GridConfig, GridCore
from plancomm.intention_task import (
    ConventionPolicy,
    IntentAnnouncer,
    _labelled_goals,
    intention_references,
)
from plancomm.rollout import play_episodes

torch.set_num_threads(1)


def intention(x: int, limit: int) -> Config:
    return Config(model="ldc", grid_size=x, vision_range=0, goals_visible=True, max_cycles=limit)


def test_goals_are_labelled_in_reading_order_whatever_order_they_come_in():
    goals = torch.tensor([[[3.0, 1.0], [0.0, 2.0]], [[0.0, 2.0], [3.0, 1.0]]])
    out = _labelled_goals(goals, 4)
    assert out.tolist() == [[[0.0, 2.0], [3.0, 1.0]]] * 2


def test_the_convention_team_takes_fixed_goals_and_always_arrives_without_a_limit():
    cfg = GridConfig(grid_size=5, vision_range=0, goals_visible=True, max_cycles=40)
    trace = play_episodes(ConventionPolicy(), cfg, 2000, seed=3)
    assert trace.success_rate == 1.0
    # agent 0 ends on the goal that comes first in reading order (unless both happen to stand
    # on the two goals on their way, the other way round)
    cells = trace.goals[:, :, 0] * 5 + trace.goals[:, :, 1]
    first = (cells[:, 1] < cells[:, 0]).astype(int)
    assert (trace.final_goal[:, 0] == first).mean() > 0.95


def test_the_announcer_needs_an_intention_variant():
    with pytest.raises(ValueError, match="goals_visible=True"):
        IntentAnnouncer(GridConfig(grid_size=4, vision_range=0))


@pytest.mark.parametrize("x", [4, 6])
def test_announcing_beats_the_convention_under_the_limit_and_needs_its_messages(x):
    refs = intention_references(intention(x, x - 1), 6000, seed=0)
    conv, ann = refs["convention"]["success_rate"], refs["announcer"]["success_rate"]
    assert ann - conv > 0.05  # a clear margin: 7.6 points on 4 x 4, 11.8 on 6 x 6 (20k episodes)
    assert refs["oracle"]["success_rate"] > ann > conv > 20 * refs["random"]["success_rate"]
    assert refs["announcer_shuffled"]["success_rate"] < conv - 0.1  # the messages matter
    # and with no time limit to speak of, both always arrive; announcing takes fewer steps
    loose = intention_references(intention(x, 4 * x), 3000, seed=0)
    assert loose["convention"]["success_rate"] == loose["announcer"]["success_rate"] == 1.0
    assert loose["announcer"]["avg_steps"] < loose["convention"]["avg_steps"] - 0.2


def test_intention_references_need_an_intention_config():
    with pytest.raises(ValueError, match="intention variant"):
        intention_references(Config(model="ldc", grid_size=4), 10)


def test_the_announcers_decision_is_shared_by_both_agents():
    # agent 0 prefers goal (0, 2) by 1 step, agent 1 prefers it by 5: agent 1 keeps it
    cfg = intention(4, 10)
    core = GridCore(cfg.env_config(), num_envs=1, seed=0)
    core.reset(layout={"agents": [(0, 0), (0, 3)], "goals": [(0, 2), (3, 0)]})
    announcer = IntentAnnouncer.from_config(cfg)
    obs = core.observe()
    stack = obs.repeat(1, 1, cfg.frames)
    first = announcer(stack, announcer.silence(1))
    said = first.message_logits.argmax(-1)  # (1, 2, 2): label, margin
    assert said[0, 0].tolist() == [0, 1] and said[0, 1].tolist() == [0, 5]
    second = announcer(stack, said.flip(1))
    # both act on the same two announcements: agent 1 keeps goal 0, agent 0 heads for goal 1
    assert announcer._state[0][0].tolist() == [1, 0]
    assert second.action_logits.argmax(-1)[0, 0].item() == 2  # agent 0 moves down, to (3, 0)
