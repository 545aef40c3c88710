"""Unit tests of the grid world's rules, on the batched core (:mod:`plancomm.env.core`).

Every expected value here is worked out by hand from the rules of the paper (Section 3.2) and
the specification in :mod:`plancomm.env`, never copied from a run of the code.
"""

import re

import pytest
import torch

from plancomm.env import (
    ACTION_NAMES,
    MOVES,
    NUM_ACTIONS,
    REWARD_COLLISION,
    REWARD_SUCCESS,
    STEP_PENALTY,
    GridConfig,
    GridCore,
    outcome_tables,
)

torch.set_num_threads(1)

# The rules, written out independently of the code under test.
STAY, UP, DOWN, LEFT, RIGHT = range(5)
DELTA = {STAY: (0, 0), UP: (-1, 0), DOWN: (1, 0), LEFT: (0, -1), RIGHT: (0, 1)}
R_SUCCESS = -0.01 + 1.0
R_COLLISION = -0.01 - 0.10
R_STEP = -0.01


def make(num_envs=1, seed=0, **config):
    return GridCore(GridConfig(**config), num_envs=num_envs, seed=seed)


def place(core, agents, goals, seed=None):
    return core.reset(seed=seed, layout={"agents": list(agents), "goals": list(goals)})


def step(core, *joint):
    """One step; ``joint`` is one (a0, a1) pair per copy (or a single pair for every copy)."""
    if len(joint) == 1 and core.num_envs > 1:
        joint = joint * core.num_envs
    reward, terminated, truncated = core.step(torch.tensor(joint, dtype=torch.long))
    return reward.tolist(), terminated.tolist(), truncated.tolist()


def positions(core, b=0):
    s = core.state()[b].tolist()
    return [(s[0], s[1]), (s[2], s[3]), (s[4], s[5]), (s[6], s[7])]


def obs_rows(core, b=0):
    return core.observe()[b].tolist()


def assert_rows(actual, expected):
    assert len(actual) == len(expected)
    for got, want in zip(actual, expected, strict=True):
        assert got == pytest.approx(want, abs=1e-6)


# --------------------------------------------------------------------------- constants


def test_constants_follow_the_spec():
    assert MOVES == tuple(DELTA[a] for a in range(5))
    assert NUM_ACTIONS == 5
    assert ACTION_NAMES == ("stay", "up", "down", "left", "right")
    assert pytest.approx(R_SUCCESS) == REWARD_SUCCESS
    assert pytest.approx(R_COLLISION) == REWARD_COLLISION
    assert pytest.approx(R_STEP) == STEP_PENALTY


# --------------------------------------------------------------------------- rewards


def test_success_step_rewards_and_terminates():
    core = make(grid_size=6)
    place(core, agents=[(2, 2), (4, 4)], goals=[(2, 3), (4, 3)])
    reward, term, trunc = step(core, (RIGHT, LEFT))
    assert positions(core)[:2] == [(2, 3), (4, 3)]
    assert reward == pytest.approx([R_SUCCESS])
    assert term == [True]
    assert trunc == [False]


def test_success_with_agents_on_the_goals_in_either_order():
    # Agent 0 on goal 1 and agent 1 on goal 0 is also "both on different goals".
    core = make(grid_size=6)
    place(core, agents=[(2, 2), (3, 3)], goals=[(2, 3), (3, 2)])
    reward, term, _ = step(core, (DOWN, UP))  # a0 -> (3, 2) = goal 1, a1 -> (2, 3) = goal 0
    assert positions(core)[:2] == [(3, 2), (2, 3)]
    assert reward == pytest.approx([R_SUCCESS])
    assert term == [True]


def test_collision_penalty_on_every_step_both_share_a_goal():
    core = make(grid_size=6)
    place(core, agents=[(2, 2), (2, 4)], goals=[(2, 3), (5, 5)])
    expected = [
        ((RIGHT, LEFT), R_COLLISION),  # both step onto goal 0
        ((STAY, STAY), R_COLLISION),  # and stay there
        ((STAY, STAY), R_COLLISION),
        ((DOWN, STAY), R_STEP),  # agent 0 leaves: agent 1 alone on a goal
        ((STAY, STAY), R_STEP),
    ]
    for joint, want in expected:
        reward, term, trunc = step(core, joint)
        assert reward == pytest.approx([want])
        assert term == [False]
        assert trunc == [False]


def test_step_penalty_otherwise():
    core = make(grid_size=6)
    place(core, agents=[(1, 1), (4, 4)], goals=[(1, 2), (0, 5)])
    cases = [
        (STAY, STAY),  # nobody on a goal
        (RIGHT, STAY),  # agent 0 alone on goal 0
        (STAY, STAY),
        (LEFT, STAY),  # off again
    ]
    for joint in cases:
        reward, term, _ = step(core, joint)
        assert reward == pytest.approx([R_STEP])
        assert term == [False]


def test_agents_sharing_a_plain_cell_is_not_a_collision():
    core = make(grid_size=6)
    place(core, agents=[(1, 1), (1, 3)], goals=[(4, 4), (5, 0)])
    reward, term, _ = step(core, (RIGHT, LEFT))
    assert positions(core)[:2] == [(1, 2), (1, 2)]
    assert reward == pytest.approx([R_STEP])
    assert term == [False]


# --------------------------------------------------------------------------- moves and walls


@pytest.mark.parametrize("action", range(5))
@pytest.mark.parametrize("grid_size", [4, 6, 15])
def test_each_action_moves_both_agents_by_its_delta(action, grid_size):
    x = grid_size
    a0, a1 = (1, 1), (x - 2, x - 2)
    goals = [(0, x - 1), (x - 1, 0)]
    core = make(grid_size=x)
    place(core, agents=[a0, a1], goals=goals)
    step(core, (action, action))
    dr, dc = DELTA[action]
    assert positions(core) == [(a0[0] + dr, a0[1] + dc), (a1[0] + dr, a1[1] + dc), *goals]


@pytest.mark.parametrize("action", range(5))
def test_each_action_on_a_3x3_grid_from_the_centre(action):
    core = make(grid_size=3)
    place(core, agents=[(1, 1), (0, 0)], goals=[(2, 2), (0, 2)])
    step(core, (action, STAY))
    dr, dc = DELTA[action]
    assert positions(core)[0] == (1 + dr, 1 + dc)
    assert positions(core)[1] == (0, 0)


def _edge_cases(x):
    last = x - 1
    mid = x // 2
    return [
        ((0, mid), UP),
        ((last, mid), DOWN),
        ((mid, 0), LEFT),
        ((mid, last), RIGHT),
        ((0, 0), UP),
        ((0, 0), LEFT),
        ((0, last), UP),
        ((0, last), RIGHT),
        ((last, 0), DOWN),
        ((last, 0), LEFT),
        ((last, last), DOWN),
        ((last, last), RIGHT),
    ]


@pytest.mark.parametrize("agent", [0, 1])
@pytest.mark.parametrize("case", _edge_cases(5), ids=str)
def test_moving_into_a_wall_leaves_the_agent_in_place(agent, case):
    cell, action = case
    other = (2, 2)
    goals = [(1, 1), (3, 3)]
    agents = [cell, other] if agent == 0 else [other, cell]
    core = make(grid_size=5)
    place(core, agents=agents, goals=goals)
    joint = (action, STAY) if agent == 0 else (STAY, action)
    for _ in range(3):  # pushing repeatedly changes nothing either
        reward, _, _ = step(core, joint)
        assert positions(core) == [*agents, *goals]
        assert reward == pytest.approx([R_STEP])


def test_walls_on_the_smallest_grid():
    # 2x2: every cell is a corner; each agent can only move along two directions.
    core = make(grid_size=2)
    place(core, agents=[(0, 0), (1, 1)], goals=[(0, 1), (1, 0)])
    for joint in [(UP, DOWN), (LEFT, RIGHT)]:
        step(core, joint)
        assert positions(core)[:2] == [(0, 0), (1, 1)]
    reward, term, _ = step(core, (DOWN, UP))  # a0 -> (1, 0) = goal 1, a1 -> (0, 1) = goal 0
    assert positions(core)[:2] == [(1, 0), (0, 1)]
    assert term == [True]
    assert reward == pytest.approx([R_SUCCESS])


def test_moving_along_a_wall_still_moves():
    core = make(grid_size=5)
    place(core, agents=[(0, 0), (4, 4)], goals=[(2, 2), (3, 1)])
    step(core, (RIGHT, UP))
    assert positions(core)[:2] == [(0, 1), (3, 4)]


def test_agents_move_independently_and_may_swap_or_share_cells():
    core = make(grid_size=6)
    place(core, agents=[(3, 1), (3, 2)], goals=[(0, 0), (5, 5)])
    step(core, (RIGHT, LEFT))  # they pass through each other
    assert positions(core)[:2] == [(3, 2), (3, 1)]
    step(core, (STAY, RIGHT))  # agent 1 joins agent 0's cell
    assert positions(core)[:2] == [(3, 2), (3, 2)]
    step(core, (UP, DOWN))  # and they separate again
    assert positions(core)[:2] == [(2, 2), (4, 2)]


def test_goals_never_move():
    core = make(grid_size=4, seed=3)
    goals = [(0, 3), (3, 0)]
    place(core, agents=[(1, 1), (2, 2)], goals=goals)
    gen = torch.Generator().manual_seed(0)
    for _ in range(200):
        step(core, tuple(torch.randint(0, 5, (2,), generator=gen).tolist()))
        assert positions(core)[2:] == goals


# --------------------------------------------------------------------------- episode end


def test_truncation_exactly_at_max_cycles():
    core = make(grid_size=6, max_cycles=5)
    place(core, agents=[(0, 0), (5, 5)], goals=[(2, 2), (3, 3)])
    for t in range(1, 6):
        reward, term, trunc = step(core, (STAY, STAY))
        assert core.t.tolist() == [t]
        assert reward == pytest.approx([R_STEP])
        assert term == [False]
        assert trunc == [t == 5]


def test_max_cycles_one_truncates_the_first_step():
    core = make(grid_size=6, max_cycles=1)
    place(core, agents=[(0, 0), (5, 5)], goals=[(2, 2), (3, 3)])
    _, term, trunc = step(core, (STAY, STAY))
    assert (term, trunc) == ([False], [True])


def test_success_on_the_last_step_is_terminated_not_truncated():
    core = make(grid_size=6, max_cycles=3)
    place(core, agents=[(0, 0), (5, 5)], goals=[(0, 3), (5, 4)])
    for joint in [(RIGHT, LEFT), (RIGHT, STAY)]:  # a1 waits on goal 1, a0 walks to goal 0
        reward, term, trunc = step(core, joint)
        assert reward == pytest.approx([R_STEP])
        assert (term, trunc) == ([False], [False])
    reward, term, trunc = step(core, (RIGHT, STAY))
    assert positions(core)[:2] == [(0, 3), (5, 4)]
    assert core.t.tolist() == [3]
    assert reward == pytest.approx([R_SUCCESS])
    assert (term, trunc) == ([True], [False])


def test_t_counts_steps_and_layout_reset_zeroes_it():
    core = make(grid_size=6)
    place(core, agents=[(0, 0), (5, 5)], goals=[(2, 2), (3, 3)])
    assert core.t.tolist() == [0]
    for t in range(1, 8):
        step(core, (STAY, STAY))
        assert core.t.tolist() == [t]
    place(core, agents=[(0, 0), (5, 5)], goals=[(2, 2), (3, 3)])
    assert core.t.tolist() == [0]
    core.reset()
    assert core.t.tolist() == [0]


# --------------------------------------------------------------------------- state and resets


def test_state_layout_and_dtype():
    core = make(num_envs=2, grid_size=7)
    place(core, agents=[(1, 2), (3, 4)], goals=[(5, 6), (0, 6)])
    s = core.state()
    assert s.dtype == torch.int64
    assert tuple(s.shape) == (2, 8)
    assert s.tolist() == [[1, 2, 3, 4, 5, 6, 0, 6]] * 2
    step(core, (DOWN, LEFT), (UP, RIGHT))
    assert core.state().tolist() == [[2, 2, 3, 3, 5, 6, 0, 6], [0, 2, 3, 5, 5, 6, 0, 6]]


@pytest.mark.parametrize("grid_size", [2, 3, 6, 15])
def test_random_resets_put_four_distinct_cells_in_bounds(grid_size):
    x = grid_size
    n = 3000
    core = make(num_envs=n, seed=11, grid_size=x)
    for _ in range(2):
        core.reset()
        s = core.state()
        assert int(s.min()) >= 0
        assert int(s.max()) <= x - 1
        cells = s.view(n, 4, 2)
        ids = (cells[..., 0] * x + cells[..., 1]).tolist()
        assert all(len(set(row)) == 4 for row in ids)
        assert core.t.tolist() == [0] * n
        if x <= 6:  # with >= 83 draws per cell on average, every cell is used by every entity
            for entity in range(4):
                assert {row[entity] for row in ids} == set(range(x * x))
        else:
            assert len({tuple(row) for row in ids}) > n // 2  # copies draw their own layouts


def test_reset_with_seed_reproduces_the_layout():
    core = make(num_envs=5, seed=0, grid_size=10)
    core.reset(seed=1234)
    first = core.state().clone()
    gen = torch.Generator().manual_seed(1)
    for _ in range(10):
        core.step(torch.randint(0, 5, (5, 2), generator=gen))
    core.reset(seed=1234)
    assert torch.equal(core.state(), first)
    core.reset(seed=4321)
    assert not torch.equal(core.state(), first)


def _agent1_goal_order(core):
    """Per copy: +1 if agent 1 sees goals in the true order, -1 if swapped (absolute obs)."""
    obs = core.observe()
    g0, g1 = core.goals[:, 0], core.goals[:, 1]
    out = []
    for view, name in [(obs[:, 1, 4:8], "agent_1"), (obs[:, 0, 4:8], "agent_0")]:
        straight = (view[:, :2] == g0).all(1) & (view[:, 2:] == g1).all(1)
        swapped = (view[:, :2] == g1).all(1) & (view[:, 2:] == g0).all(1)
        assert bool((straight ^ swapped).all()), name
        out.append(swapped)
    return out


def test_goal_order_shuffled_for_agent_1_in_about_half_the_episodes():
    n = 4000
    core = make(num_envs=n, seed=5, grid_size=6, obs_encoding="absolute", normalize=False)
    fractions = []
    for _ in range(3):
        core.reset()
        swapped1, swapped0 = _agent1_goal_order(core)
        assert not bool(swapped0.any())  # agent 0 is never swapped
        fractions.append(swapped1.float().mean().item())
        # the order stays fixed for the whole episode
        gen = torch.Generator().manual_seed(2)
        for _ in range(5):
            core.step(torch.randint(0, 5, (n, 2), generator=gen))
            again1, again0 = _agent1_goal_order(core)
            assert torch.equal(again1, swapped1)
            assert not bool(again0.any())
    # Binomial(4000, 1/2): the standard deviation of the fraction is ~0.008.
    assert all(0.45 < f < 0.55 for f in fractions), fractions


def test_goal_order_shuffle_is_drawn_per_episode_with_a_placed_layout_too():
    n = 2000
    core = make(num_envs=n, seed=6, grid_size=6, obs_encoding="absolute", normalize=False)
    place(core, agents=[(0, 0), (1, 1)], goals=[(2, 2), (3, 3)])
    swapped1, swapped0 = _agent1_goal_order(core)
    assert 0.44 < swapped1.float().mean().item() < 0.56
    assert not bool(swapped0.any())


def test_goal_order_shuffle_across_episodes_of_one_copy():
    core = make(num_envs=1, seed=9, grid_size=6, obs_encoding="absolute", normalize=False)
    seen = []
    for _ in range(200):
        core.reset()
        seen.append(bool(_agent1_goal_order(core)[0]))
    assert 60 < sum(seen) < 140


@pytest.mark.parametrize("forced", [False, True])
def test_no_goal_order_shuffle_when_off_or_in_the_forced_variant(forced):
    n = 2000
    core = make(
        num_envs=n,
        seed=7,
        grid_size=6,
        obs_encoding="absolute",
        normalize=False,
        shuffle_goals=forced,
        forced_communication=forced,
    )
    for _ in range(3):
        core.reset()
        obs = core.observe()
        if not forced:
            swapped1, swapped0 = _agent1_goal_order(core)
            assert not bool(swapped1.any())
            assert not bool(swapped0.any())
        else:
            # forced: goal_a is the teammate's goal, i.e. goal 1 for agent 0, goal 0 for agent 1
            assert torch.equal(obs[:, 0, 4:6], core.goals[:, 1])
            assert torch.equal(obs[:, 1, 4:6], core.goals[:, 0])


# --------------------------------------------------------------------------- observations

# A placed 6x6 layout used by the exact-value tests, with every vector worked out by hand:
# agent 0 at (1, 2), agent 1 at (4, 0), goal 0 at (0, 5), goal 1 at (3, 3).
LAYOUT = {"agents": [(1, 2), (4, 0)], "goals": [(0, 5), (3, 3)]}
FULL = {
    # own (row, col), then mate, goal_a, goal_b as offsets from own
    ("relative", False): [[1, 2, 3, -2, -1, 3, 2, 1], [4, 0, -3, 2, -4, 5, -1, 3]],
    # own, then mate, goal_a, goal_b as grid coordinates
    ("absolute", False): [[1, 2, 4, 0, 0, 5, 3, 3], [4, 0, 1, 2, 0, 5, 3, 3]],
}
SWAPPED_AGENT1 = {"relative": [4, 0, -3, 2, -1, 3, -4, 5], "absolute": [4, 0, 1, 2, 3, 3, 0, 5]}


def _scaled(rows, x, normalize, flags=0):
    if not normalize:
        return rows
    out = []
    for row in rows:
        coords = [v / (x - 1) for v in row[: len(row) - flags]]
        out.append(coords + list(row[len(row) - flags :]))
    return out


@pytest.mark.parametrize("normalize", [False, True])
@pytest.mark.parametrize("encoding", ["relative", "absolute"])
def test_full_observation_exact_values(encoding, normalize):
    core = make(grid_size=6, obs_encoding=encoding, normalize=normalize, shuffle_goals=False)
    obs = core.reset(layout=LAYOUT)
    assert obs.dtype == torch.float32
    assert tuple(obs.shape) == (1, 2, 8)
    assert core.config.obs_dim == 8
    assert_rows(obs[0].tolist(), _scaled(FULL[(encoding, False)], 6, normalize))


@pytest.mark.parametrize("normalize", [False, True])
@pytest.mark.parametrize("encoding", ["relative", "absolute"])
def test_full_observation_of_agent_1_with_swapped_goals(encoding, normalize):
    core = make(num_envs=64, seed=3, grid_size=6, obs_encoding=encoding, normalize=normalize)
    obs = core.reset(layout=LAYOUT)
    straight = _scaled(FULL[(encoding, False)], 6, normalize)
    swapped = _scaled([SWAPPED_AGENT1[encoding]], 6, normalize)[0]
    kinds = set()
    for b in range(64):
        rows = obs[b].tolist()
        assert_rows([rows[0]], [straight[0]])
        if rows[1] == pytest.approx(swapped, abs=1e-6):
            kinds.add("swapped")
        else:
            assert_rows([rows[1]], [straight[1]])
            kinds.add("straight")
    assert kinds == {"swapped", "straight"}


# Partial observability on LAYOUT, Chebyshev distances worked out by hand:
# agent 0 (1, 2): mate 3, goal 0 3, goal 1 2; agent 1 (4, 0): mate 3, goal 0 5, goal 1 3.
PARTIAL = {
    (2, "relative"): [[1, 2, 0, 0, 0, 0, 2, 1, 0, 0, 1], [4, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]],
    (2, "absolute"): [[1, 2, 0, 0, 0, 0, 3, 3, 0, 0, 1], [4, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]],
    (3, "relative"): [[1, 2, 3, -2, -1, 3, 2, 1, 1, 1, 1], [4, 0, -3, 2, 0, 0, -1, 3, 1, 0, 1]],
    (3, "absolute"): [[1, 2, 4, 0, 0, 5, 3, 3, 1, 1, 1], [4, 0, 1, 2, 0, 0, 3, 3, 1, 0, 1]],
    (5, "relative"): [[1, 2, 3, -2, -1, 3, 2, 1, 1, 1, 1], [4, 0, -3, 2, -4, 5, -1, 3, 1, 1, 1]],
    (5, "absolute"): [[1, 2, 4, 0, 0, 5, 3, 3, 1, 1, 1], [4, 0, 1, 2, 0, 5, 3, 3, 1, 1, 1]],
}


@pytest.mark.parametrize("normalize", [False, True])
@pytest.mark.parametrize("encoding", ["relative", "absolute"])
@pytest.mark.parametrize("vision_range", [2, 3, 5])
def test_partial_observation_exact_values(vision_range, encoding, normalize):
    core = make(
        grid_size=6,
        vision_range=vision_range,
        obs_encoding=encoding,
        normalize=normalize,
        shuffle_goals=False,
    )
    obs = core.reset(layout=LAYOUT)
    assert tuple(obs.shape) == (1, 2, 11)
    assert core.config.obs_dim == 11
    # the three flags are 0/1 and never scaled
    assert_rows(obs[0].tolist(), _scaled(PARTIAL[(vision_range, encoding)], 6, normalize, 3))


SLOTS = {"mate": (2, 8), "goal_a": (4, 9), "goal_b": (6, 10)}  # coordinate index, flag index


@pytest.mark.parametrize("encoding", ["relative", "absolute"])
@pytest.mark.parametrize("entity", ["mate", "goal_a", "goal_b"])
@pytest.mark.parametrize("vision_range", [0, 1, 2, 3])
def test_vision_window_edge(vision_range, entity, encoding):
    # 11x11 grid, agent 0 in the centre (5, 5); the two entities not under test sit in corners
    # at Chebyshev distance 5 > vision_range + 1; the one under test is moved around the window
    # edge, on the axes and on the diagonals.
    x, me = 11, (5, 5)
    far = [(0, 0), (10, 10), (10, 0)]
    reach = vision_range + 1
    coord, flag = SLOTS[entity]
    for dr in range(-reach, reach + 1):
        for dc in range(-reach, reach + 1):
            if (dr, dc) == (0, 0):
                continue
            cell = (me[0] + dr, me[1] + dc)
            others = list(far)
            entities = {"mate": others[0], "goal_a": others[1], "goal_b": others[2]}
            entities[entity] = cell
            layout = {
                "agents": [me, entities["mate"]],
                "goals": [entities["goal_a"], entities["goal_b"]],
            }
            core = make(
                grid_size=x,
                vision_range=vision_range,
                obs_encoding=encoding,
                normalize=False,
                shuffle_goals=False,
            )
            row = core.reset(layout=layout)[0, 0].tolist()
            visible = max(abs(dr), abs(dc)) <= vision_range
            want = (dr, dc) if encoding == "relative" else cell
            assert row[:2] == [5, 5]
            assert row[flag] == (1.0 if visible else 0.0), (dr, dc)
            assert row[coord : coord + 2] == (list(want) if visible else [0, 0]), (dr, dc)
            # the two far entities are hidden: coordinates 0, flag 0
            for name, (c, f) in SLOTS.items():
                if name != entity:
                    assert row[c : c + 2] == [0, 0]
                    assert row[f] == 0


def test_vision_range_zero_sees_only_its_own_cell():
    core = make(
        grid_size=6, vision_range=0, obs_encoding="absolute", normalize=False, shuffle_goals=False
    )
    place(core, agents=[(2, 2), (2, 3)], goals=[(3, 2), (3, 3)])
    rows = obs_rows(core)
    # everything is adjacent, nothing is seen
    assert rows == [[2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0], [2, 3, 0, 0, 0, 0, 0, 0, 0, 0, 0]]
    step(core, (STAY, LEFT))  # agent 1 joins agent 0 at (2, 2)
    rows = obs_rows(core)
    assert rows == [[2, 2, 2, 2, 0, 0, 0, 0, 1, 0, 0], [2, 2, 2, 2, 0, 0, 0, 0, 1, 0, 0]]
    step(core, (DOWN, STAY))  # agent 0 onto goal 0 at (3, 2)
    rows = obs_rows(core)
    assert rows == [[3, 2, 0, 0, 3, 2, 0, 0, 0, 1, 0], [2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0]]


def test_observations_follow_the_agents_after_steps():
    core = make(grid_size=6, obs_encoding="relative", normalize=False, shuffle_goals=False)
    core.reset(layout=LAYOUT)
    step(core, (DOWN, RIGHT))  # a0 (1, 2) -> (2, 2); a1 (4, 0) -> (4, 1)
    assert obs_rows(core) == [[2, 2, 2, -1, -2, 3, 1, 1], [4, 1, -2, 1, -4, 4, -1, 2]]


# --------------------------------------------------------------------------- forced communication


def test_forced_communication_observation_layout():
    core = make(grid_size=6, forced_communication=True, normalize=False)
    assert core.config.obs_dim == 11
    place(core, agents=[(1, 1), (4, 4)], goals=[(1, 4), (4, 1)])
    # agent 0: mate offset (3, 3); goal_a = goal 1 (4, 1) -> (3, 0); goal_b (own goal 0) masked
    # agent 1: mate offset (-3, -3); goal_a = goal 0 (1, 4) -> (-3, 0); goal_b masked
    assert obs_rows(core) == [
        [1, 1, 3, 3, 3, 0, 0, 0, 1, 1, 0],
        [4, 4, -3, -3, -3, 0, 0, 0, 1, 1, 0],
    ]
    absolute = make(
        grid_size=6, forced_communication=True, obs_encoding="absolute", normalize=False
    )
    place(absolute, agents=[(1, 1), (4, 4)], goals=[(1, 4), (4, 1)])
    assert obs_rows(absolute) == [
        [1, 1, 4, 4, 4, 1, 0, 0, 1, 1, 0],
        [4, 4, 1, 1, 1, 4, 0, 0, 1, 1, 0],
    ]


def test_forced_communication_own_goal_masked_even_within_vision():
    core = make(grid_size=6, vision_range=2, forced_communication=True, normalize=False)
    place(core, agents=[(2, 2), (3, 3)], goals=[(2, 3), (3, 2)])
    # everything within distance 1; each sees the teammate's goal, never its own
    assert obs_rows(core) == [
        [2, 2, 1, 1, 1, 0, 0, 0, 1, 1, 0],  # goal_a = goal 1 (3, 2)
        [3, 3, -1, -1, -1, 0, 0, 0, 1, 1, 0],  # goal_a = goal 0 (2, 3)
    ]
    for joint in [(RIGHT, LEFT), (DOWN, UP)]:  # on own goals, then on the teammates' goals
        place(core, agents=[(2, 2), (3, 3)], goals=[(2, 3), (3, 2)])
        step(core, joint)
        assert {positions(core)[0], positions(core)[1]} == {(2, 3), (3, 2)}
        for row in obs_rows(core):
            assert row[6:8] == [0, 0]
            assert row[10] == 0


def test_forced_communication_teammate_goal_seen_at_any_distance():
    core = make(grid_size=10, vision_range=2, forced_communication=True, normalize=False)
    place(core, agents=[(0, 0), (9, 9)], goals=[(0, 9), (9, 0)])
    # the teammate (distance 9) is hidden, its goal (9 cells away) is shown all the same
    rows = obs_rows(core)
    assert rows[0][2:4] == [0, 0] and rows[0][8] == 0  # mate hidden
    assert rows[0][4:6] == [9, 0] and rows[0][9] == 1  # goal 1, agent 1's goal, at (9, 0)
    assert rows[1][4:6] == [-9, 0] and rows[1][9] == 1  # goal 0 at (0, 9) from (9, 9)


# --------------------------------------------------------------------------- intention variant


def test_goals_visible_shows_both_goals_and_hides_a_distant_teammate():
    core = make(
        grid_size=10, vision_range=1, goals_visible=True, shuffle_goals=False, normalize=False
    )
    place(core, agents=[(0, 0), (9, 9)], goals=[(0, 9), (9, 0)])
    assert obs_rows(core) == [
        [0, 0, 0, 0, 0, 9, 9, 0, 0, 1, 1],
        [9, 9, 0, 0, -9, 0, 0, -9, 0, 1, 1],
    ]
    place(core, agents=[(4, 4), (5, 5)], goals=[(0, 9), (9, 0)])  # the teammate within 1
    assert [row[8] for row in obs_rows(core)] == [1, 1]
    assert obs_rows(core)[0][2:4] == [1, 1]


@pytest.mark.parametrize(
    "kw", [{"vision_range": None}, {"vision_range": 2, "forced_communication": True}]
)
def test_goals_visible_needs_a_vision_range_and_no_forced_goals(kw):
    with pytest.raises(ValueError, match=r"goals_visible=True .* needs an int vision_range"):
        GridConfig(grid_size=6, goals_visible=True, **kw)


def test_forced_communication_success_only_on_own_goals():
    layout = [(2, 2), (3, 3)], [(2, 3), (3, 2)]
    # wrong goals: a0 -> (3, 2) = goal 1, a1 -> (2, 3) = goal 0
    core = make(grid_size=6, forced_communication=True)
    place(core, *layout)
    reward, term, _ = step(core, (DOWN, UP))
    assert positions(core)[:2] == [(3, 2), (2, 3)]
    assert reward == pytest.approx([R_STEP])
    assert term == [False]
    # the same move succeeds in the standard variant
    plain = make(grid_size=6)
    place(plain, *layout)
    reward, term, _ = step(plain, (DOWN, UP))
    assert reward == pytest.approx([R_SUCCESS])
    assert term == [True]
    # own goals: a0 -> (2, 3) = goal 0, a1 -> (3, 2) = goal 1
    place(core, *layout)
    reward, term, trunc = step(core, (RIGHT, LEFT))
    assert reward == pytest.approx([R_SUCCESS])
    assert (term, trunc) == ([True], [False])


def test_forced_communication_collision_penalty():
    core = make(grid_size=6, forced_communication=True)
    place(core, agents=[(2, 2), (3, 3)], goals=[(2, 3), (3, 2)])
    reward, term, _ = step(core, (RIGHT, UP))  # both on goal 0
    assert reward == pytest.approx([R_COLLISION])
    assert term == [False]


# --------------------------------------------------------------------------- batches


def test_batched_copies_step_independently():
    core = make(num_envs=3, grid_size=6)
    place(core, agents=[(2, 2), (3, 3)], goals=[(2, 3), (3, 2)])
    reward, term, trunc = step(core, (RIGHT, LEFT), (RIGHT, UP), (STAY, DOWN))
    assert positions(core, 0)[:2] == [(2, 3), (3, 2)]
    assert positions(core, 1)[:2] == [(2, 3), (2, 3)]
    assert positions(core, 2)[:2] == [(2, 2), (4, 3)]
    assert reward == pytest.approx([R_SUCCESS, R_COLLISION, R_STEP])
    assert term == [True, False, False]
    assert trunc == [False, False, False]
    assert core.t.tolist() == [1, 1, 1]


def test_batched_random_copies_are_different():
    core = make(num_envs=16, seed=1, grid_size=10)
    core.reset()
    layouts = {tuple(row) for row in core.state().tolist()}
    assert len(layouts) == 16


def test_reset_envs_touches_only_the_masked_copies():
    n = 8
    core = make(num_envs=n, seed=2, grid_size=10)
    core.reset()
    gen = torch.Generator().manual_seed(0)
    for _ in range(3):
        core.step(torch.randint(0, 5, (n, 2), generator=gen))
    before_state = core.state().clone()
    before_obs = core.observe().clone()
    before_t = core.t.clone()
    mask = torch.tensor([True, False] * (n // 2))
    core.reset_envs(mask)
    keep = ~mask
    assert torch.equal(core.state()[keep], before_state[keep])
    assert torch.equal(core.observe()[keep], before_obs[keep])
    assert torch.equal(core.t[keep], before_t[keep])
    assert core.t[mask].tolist() == [0] * (n // 2)
    assert before_t[mask].tolist() == [3] * (n // 2)
    # the masked copies have new layouts (their goals, which never move, changed)
    assert not torch.equal(core.goals[mask], before_state[mask].view(-1, 4, 2)[:, 2:])
    cells = core.state()[mask].view(-1, 4, 2)
    for row in (cells[..., 0] * 10 + cells[..., 1]).tolist():
        assert len(set(row)) == 4
    # an empty mask changes nothing
    snapshot = core.state().clone()
    core.reset_envs(torch.zeros(n, dtype=torch.bool))
    assert torch.equal(core.state(), snapshot)


def test_step_autoreset_resets_finished_copies():
    core = make(num_envs=3, grid_size=6, max_cycles=2)
    place(core, agents=[(2, 2), (3, 3)], goals=[(2, 3), (3, 2)])
    joint = torch.tensor([(RIGHT, LEFT), (STAY, STAY), (STAY, STAY)])
    obs, reward, term, trunc = core.step_autoreset(joint)
    assert reward.tolist() == pytest.approx([R_SUCCESS, R_STEP, R_STEP])
    assert term.tolist() == [True, False, False]
    assert trunc.tolist() == [False, False, False]
    assert core.t.tolist() == [0, 1, 1]
    assert torch.equal(obs, core.observe())  # the new episode's observation where one ended
    assert positions(core, 1) == [(2, 2), (3, 3), (2, 3), (3, 2)]
    new = positions(core, 0)
    assert len(set(new)) == 4
    assert all(0 <= v < 6 for cell in new for v in cell)
    # copies 1 and 2 reach max_cycles on the next step and are reset too
    _, reward, term, trunc = core.step_autoreset(joint * 0)
    assert trunc.tolist() == [False, True, True]
    assert core.t.tolist() == [1, 0, 0]


def _rollout(seed, steps=500, n=4):
    core = make(num_envs=n, seed=seed, grid_size=6, vision_range=2, max_cycles=20)
    gen = torch.Generator().manual_seed(99)  # the same actions for every core
    trace = [(core.reset().clone(), core.state().clone())]
    for _ in range(steps):
        obs, reward, term, trunc = core.step_autoreset(torch.randint(0, 5, (n, 2), generator=gen))
        trace.append(
            (obs.clone(), reward.clone(), term.clone(), trunc.clone(), core.state().clone())
        )
    return trace


def test_same_seed_same_trajectories_with_autoreset():
    a, b = _rollout(123), _rollout(123)
    assert len(a) == len(b) == 501
    for x, y in zip(a, b, strict=True):
        assert all(torch.equal(u, v) for u, v in zip(x, y, strict=True))
    ended = sum(int((t[2] | t[3]).sum()) for t in a[1:])
    assert ended >= 4 * 500 // 20  # max_cycles=20: every copy finished at least 25 episodes


def test_different_seeds_differ():
    a, b = _rollout(1, steps=50), _rollout(2, steps=50)
    assert not torch.equal(a[0][1], b[0][1])
    assert any(not torch.equal(x[-1], y[-1]) for x, y in zip(a[1:], b[1:], strict=True))


# --------------------------------------------------------------------------- outcome tables


def test_outcome_tables_standard():
    rewards, successes = outcome_tables()
    # outcome 3 * g0 + g1, g_i in {0: no goal, 1: goal 0, 2: goal 1}
    want_success = [False] * 9
    want_success[3 * 1 + 2] = want_success[3 * 2 + 1] = True
    want_rewards = [R_STEP] * 9
    want_rewards[3 * 1 + 1] = want_rewards[3 * 2 + 2] = R_COLLISION
    want_rewards[3 * 1 + 2] = want_rewards[3 * 2 + 1] = R_SUCCESS
    assert successes == want_success
    assert rewards == pytest.approx(want_rewards)
    assert outcome_tables(forced_communication=False) == (rewards, successes)


def test_outcome_tables_forced_communication():
    rewards, successes = outcome_tables(forced_communication=True)
    want_success = [False] * 9
    want_success[3 * 1 + 2] = True  # agent 0 on goal 0 and agent 1 on goal 1 only
    want_rewards = [R_STEP] * 9
    want_rewards[3 * 1 + 1] = want_rewards[3 * 2 + 2] = R_COLLISION
    want_rewards[3 * 1 + 2] = R_SUCCESS
    assert successes == want_success
    assert rewards == pytest.approx(want_rewards)


# --------------------------------------------------------------------------- bad input


def _raises_naming(name, value):
    # every message names the argument and ends with "got <the value>"
    return pytest.raises(ValueError, match=rf"(?s){name}.*got {re.escape(repr(value))}$")


@pytest.mark.parametrize("value", [1, 0, -3, 2.5, 6.0, "6", True, None])
def test_bad_grid_size(value):
    with _raises_naming("grid_size", value):
        GridConfig(grid_size=value)


@pytest.mark.parametrize("value", [-1, -5, 1.5, 2.0, "2", True, False])
def test_bad_vision_range(value):
    with _raises_naming("vision_range", value):
        GridConfig(vision_range=value)


@pytest.mark.parametrize("value", [0, -1, 2.0, "200", True, None])
def test_bad_max_cycles(value):
    with _raises_naming("max_cycles", value):
        GridConfig(max_cycles=value)


@pytest.mark.parametrize("value", ["rel", "ABSOLUTE", "", None, 1])
def test_bad_obs_encoding(value):
    with _raises_naming("obs_encoding", value):
        GridConfig(obs_encoding=value)


@pytest.mark.parametrize("value", [0, -2, 1.5, "4", True])
def test_bad_num_envs(value):
    with _raises_naming("num_envs", value):
        GridCore(GridConfig(), num_envs=value)


def test_good_config_edge_values():
    cfg = GridConfig(grid_size=2, vision_range=0, max_cycles=1, obs_encoding="absolute")
    assert cfg.obs_dim == 11
    assert GridConfig().obs_dim == 8
    assert GridConfig(forced_communication=True).obs_dim == 11


@pytest.mark.parametrize(
    "layout",
    [
        {"agents": [(0, 0), (1, 6)], "goals": [(2, 2), (3, 3)]},  # col == grid_size
        {"agents": [(0, 0), (6, 1)], "goals": [(2, 2), (3, 3)]},  # row == grid_size
        {"agents": [(0, -1), (1, 1)], "goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0), (1, 1)], "goals": [(-1, 2), (3, 3)]},
        {"agents": [(0, 0), (1, 1)], "goals": [(2, 2), (3, 30)]},
    ],
)
def test_layout_out_of_bounds(layout):
    core = make(grid_size=6)
    with pytest.raises(ValueError, match="outside"):
        core.reset(layout=layout)


@pytest.mark.parametrize(
    "layout",
    [
        {"agents": [(0, 0), (0, 0)], "goals": [(2, 2), (3, 3)]},  # agents on one cell
        {"agents": [(0, 0), (1, 1)], "goals": [(2, 2), (2, 2)]},  # goals on one cell
        {"agents": [(0, 0), (1, 1)], "goals": [(1, 1), (3, 3)]},  # agent on a goal
        {"agents": [(3, 3), (1, 1)], "goals": [(2, 2), (3, 3)]},
    ],
)
def test_layout_overlapping(layout):
    core = make(grid_size=6)
    with pytest.raises(ValueError, match="distinct"):
        core.reset(layout=layout)


@pytest.mark.parametrize(
    "layout",
    [
        {"agents": [(0, 0)], "goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0), (1, 1), (4, 4)], "goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0), (1, 1)], "goals": []},
        {"agents": [(0, 0), (1, 1, 1)], "goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0), (1,)], "goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0), 5], "goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0), "ab"], "goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0), (1.0, 1)], "goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0), (1, 1)], "goals": [(2, 2), (3, "3")]},
        {"agents": [(0, 0), (1, 1)], "goals": [(2, 2), None]},
    ],
)
def test_layout_wrong_shape(layout):
    core = make(grid_size=6)
    with pytest.raises(ValueError):
        core.reset(layout=layout)


@pytest.mark.parametrize("group", [None, 5, "ab", [(0, 0), (True, 1)]])
def test_layout_group_not_a_sequence(group):
    core = make(grid_size=6)
    with pytest.raises(ValueError):
        core.reset(layout={"agents": group, "goals": [(2, 2), (3, 3)]})


@pytest.mark.parametrize(
    "layout",
    [
        {"agents": [(0, 0), (1, 1)]},
        {"goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0), (1, 1)], "goals": [(2, 2), (3, 3)], "walls": []},
        {"agent": [(0, 0), (1, 1)], "goals": [(2, 2), (3, 3)]},
        {},
        [[(0, 0), (1, 1)], [(2, 2), (3, 3)]],
        "layout",
    ],
)
def test_layout_wrong_keys(layout):
    core = make(grid_size=6)
    with pytest.raises(ValueError, match="agents"):
        core.reset(layout=layout)


def test_bad_layout_leaves_the_state_alone():
    core = make(grid_size=6)
    place(core, agents=[(0, 0), (1, 1)], goals=[(2, 2), (3, 3)])
    step(core, (RIGHT, STAY))
    before = core.state().clone()
    with pytest.raises(ValueError):
        core.reset(layout={"agents": [(0, 0), (1, 1)], "goals": [(2, 2), (2, 2)]})
    assert torch.equal(core.state(), before)
    assert core.t.tolist() == [1]
