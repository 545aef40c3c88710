"""Property tests of the grid world's invariants over random layouts and action sequences.

Each test replays a hypothesis-drawn episode on a one-copy :class:`GridCore` and checks, after
every step, an invariant that follows from the rules of :mod:`plancomm.env`.
"""

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from plancomm.env import GridConfig, GridCore

torch.set_num_threads(1)

DELTA = ((0, 0), (-1, 0), (1, 0), (0, -1), (0, 1))
REWARDS = (0.99, -0.11, -0.01)
SETTINGS = settings(max_examples=200, deadline=None, database=None)


@st.composite
def episodes(draw, vision=None, encodings=("relative", "absolute"), forced=None):
    """(config, layout or None, seed, actions); ``vision``: None any, True an int, False none."""
    x = draw(st.integers(2, 9))
    ranges = {None: st.none() | st.integers(0, x), True: st.integers(0, x), False: st.none()}
    vision_range = draw(ranges[vision])
    forced_communication = draw(st.booleans()) if forced is None else forced
    # the intention variant (both goals always seen) needs a vision range and no forced goals
    goals_visible = vision_range is not None and not forced_communication and draw(st.booleans())
    cfg = GridConfig(
        grid_size=x,
        vision_range=vision_range,
        max_cycles=draw(st.integers(1, 40)),
        obs_encoding=draw(st.sampled_from(encodings)),
        shuffle_goals=draw(st.booleans()),
        forced_communication=forced_communication,
        normalize=draw(st.booleans()),
        goals_visible=goals_visible,
    )
    if draw(st.booleans()):  # a placed layout
        cells = draw(st.lists(st.integers(0, x * x - 1), min_size=4, max_size=4, unique=True))
        cells = [divmod(i, x) for i in cells]
        layout = {"agents": cells[:2], "goals": cells[2:]}
    else:  # a random one
        layout = None
    seed = draw(st.integers(0, 2**32 - 1))
    # 0..4 are actions; 5 and 6 mean "step towards goal 0 / goal 1", resolved when played, so
    # that episodes often reach the goals (success, collisions, the wrong goals)
    token = st.one_of(st.integers(0, 4), st.just(5), st.just(6))
    actions = draw(st.lists(st.tuples(token, token), min_size=1, max_size=40))
    return cfg, layout, seed, actions


def towards(me, goal):
    """The action that moves ``me`` one cell towards ``goal`` (rows first), or stay."""
    if goal[0] != me[0]:
        return 1 if goal[0] < me[0] else 2
    if goal[1] != me[1]:
        return 3 if goal[1] < me[1] else 4
    return 0


def run(cfg, layout, seed, actions):
    """Yield one record per step until the episode ends or the actions run out."""
    core = GridCore(cfg, num_envs=1, seed=seed)
    obs = core.reset(layout=layout)[0].tolist()
    pos = cells(core)
    start = {"pos": pos, "obs": obs, "swap": bool(core.swap[0]), "t": int(core.t[0])}
    records = []
    for tokens in actions:
        joint = tuple(a if a < 5 else towards(pos[i], pos[2 + a - 5]) for i, a in enumerate(tokens))
        reward, term, trunc = core.step(torch.tensor([joint]))
        new = cells(core)
        records.append(
            {
                "before": pos,
                "joint": joint,
                "pos": new,
                "reward": float(reward[0]),
                "term": bool(term[0]),
                "trunc": bool(trunc[0]),
                "obs": core.observe()[0].tolist(),
                "swap": bool(core.swap[0]),
                "t": int(core.t[0]),
            }
        )
        pos = new
        if term or trunc:
            break
    return start, records


def cells(core):
    s = core.state()[0].tolist()
    return [(s[0], s[1]), (s[2], s[3]), (s[4], s[5]), (s[6], s[7])]


def unscale(cfg, values):
    k = cfg.grid_size - 1 if cfg.normalize else 1
    out = [v * k for v in values]
    assert all(abs(v - round(v)) < 1e-4 for v in out), values
    return [round(v) for v in out]


def cheb(a, b):
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


def views(cfg, pos, swap):
    """The entities [self, mate, goal_a, goal_b] each agent sees, by the spec."""
    a0, a1, g0, g1 = pos
    if cfg.forced_communication:  # goal_a: the teammate's goal; goal_b: one's own
        return [(a0, a1, g1, g0), (a1, a0, g0, g1)]
    return [(a0, a1, g0, g1), (a1, a0, g1, g0) if swap else (a1, a0, g0, g1)]


# --------------------------------------------------------------------------- dynamics


@SETTINGS
@given(episodes())
def test_positions_stay_in_bounds_and_layouts_start_distinct(ep):
    cfg, layout, _, _ = ep
    start, records = run(*ep)
    assert len(set(start["pos"])) == 4
    if layout is not None:
        assert start["pos"] == [*layout["agents"], *layout["goals"]]
    for rec in [start, *records]:
        for r, c in rec["pos"]:
            assert 0 <= r < cfg.grid_size
            assert 0 <= c < cfg.grid_size


@SETTINGS
@given(episodes())
def test_goals_never_move(ep):
    start, records = run(*ep)
    for rec in records:
        assert rec["pos"][2:] == start["pos"][2:]


@SETTINGS
@given(episodes())
def test_agents_move_one_cell_at_most_as_the_action_says(ep):
    cfg, *_ = ep
    last = cfg.grid_size - 1
    _, records = run(*ep)
    for rec in records:
        for i in range(2):
            (r, c), (nr, nc) = rec["before"][i], rec["pos"][i]
            assert abs(nr - r) + abs(nc - c) <= 1
            dr, dc = DELTA[rec["joint"][i]]
            assert (nr, nc) == (min(max(r + dr, 0), last), min(max(c + dc, 0), last))


@SETTINGS
@given(episodes())
def test_reward_values_and_termination(ep):
    cfg, *_ = ep
    _, records = run(*ep)
    for rec in records:
        reward, term = rec["reward"], rec["term"]
        assert any(reward == pytest.approx(v, abs=1e-6) for v in REWARDS)
        assert (reward == pytest.approx(0.99, abs=1e-6)) == term
        a0, a1, g0, g1 = rec["pos"]
        on0 = (a0 == g0) + 2 * (a0 == g1)  # 0 none, 1 goal 0, 2 goal 1
        on1 = (a1 == g0) + 2 * (a1 == g1)
        if cfg.forced_communication:
            success = on0 == 1 and on1 == 2
        else:
            success = on0 > 0 and on1 > 0 and on0 != on1
        collision = on0 > 0 and on0 == on1
        assert term == success
        want = 0.99 if success else (-0.11 if collision else -0.01)
        assert reward == pytest.approx(want, abs=1e-6)


@SETTINGS
@given(episodes())
def test_t_counts_steps_and_truncation(ep):
    cfg, *_ = ep
    start, records = run(*ep)
    assert start["t"] == 0
    for t, rec in enumerate(records, start=1):
        assert rec["t"] == t
        assert rec["trunc"] == (t >= cfg.max_cycles and not rec["term"])
        assert not (rec["term"] and rec["trunc"])
    assert len(records) <= cfg.max_cycles


# --------------------------------------------------------------------------- observations


@SETTINGS
@given(episodes())
def test_own_coordinates_equal_the_state(ep):
    cfg, *_ = ep
    start, records = run(*ep)
    for rec in [start, *records]:
        obs = rec["obs"]
        assert len(obs) == 2
        assert all(len(row) == cfg.obs_dim for row in obs)
        for i in range(2):
            assert tuple(unscale(cfg, obs[i][:2])) == rec["pos"][i]


@SETTINGS
@given(episodes(vision=False, encodings=("relative",), forced=False))
def test_full_relative_view_reconstructs_the_state(ep):
    cfg, *_ = ep
    start, records = run(*ep)
    assert cfg.obs_dim == 8
    order = None
    for rec in [start, *records]:
        a0, a1, g0, g1 = rec["pos"]
        for i, row in enumerate(rec["obs"]):
            v = unscale(cfg, row)
            own = (v[0], v[1])
            mate, ga, gb = ((own[0] + v[k], own[1] + v[k + 1]) for k in (2, 4, 6))
            assert (own, mate) == ((a0, a1) if i == 0 else (a1, a0))
            if i == 0 or not cfg.shuffle_goals:
                assert (ga, gb) == (g0, g1)
            else:
                assert (ga, gb) in ((g0, g1), (g1, g0))
                swapped = (ga, gb) == (g1, g0)
                assert swapped == rec["swap"]
                if order is None:
                    order = swapped
                assert swapped == order  # fixed for the episode


@SETTINGS
@given(episodes())
def test_observation_matches_the_spec(ep):
    # Every entry, derived from the rules: own absolute, others as offsets or coordinates,
    # shown only within the Chebyshev window (or per the forced or intention variant), 0 where
    # hidden.
    cfg, *_ = ep
    start, records = run(*ep)
    for rec in [start, *records]:
        for row, (me, *others) in zip(rec["obs"], views(cfg, rec["pos"], rec["swap"]), strict=True):
            coords = unscale(cfg, row[:8])
            assert tuple(coords[:2]) == me
            for k, other in enumerate(others):
                if cfg.forced_communication and k == 2:
                    seen = False
                elif cfg.forced_communication and k == 1:
                    seen = True  # the teammate's goal, at any distance, whatever the vision
                elif cfg.goals_visible and k >= 1:
                    seen = True  # the intention variant: both goals at any distance
                elif cfg.vision_range is None:
                    seen = True
                else:
                    seen = cheb(me, other) <= cfg.vision_range
                if cfg.obs_encoding == "relative":
                    want = (other[0] - me[0], other[1] - me[1])
                else:
                    want = other
                got = tuple(coords[2 + 2 * k : 4 + 2 * k])
                assert got == (want if seen else (0, 0))
                if cfg.partially_observable:
                    assert row[8 + k] == (1.0 if seen else 0.0)


@SETTINGS
@given(episodes(vision=True, forced=False))
def test_partial_view_shows_exactly_what_is_in_range(ep):
    cfg, *_ = ep
    vr = cfg.vision_range
    start, records = run(*ep)
    for rec in [start, *records]:
        a0, a1, g0, g1 = rec["pos"]
        for i, row in enumerate(rec["obs"]):
            me = (a0, a1)[i]
            v = unscale(cfg, row[:8])
            flags = row[8:]
            assert set(flags) <= {0.0, 1.0}
            mate = (a1, a0)[i]
            assert (flags[0] == 1.0) == (cheb(me, mate) <= vr)
            in_range = [cfg.goals_visible or cheb(me, g) <= vr for g in (g0, g1)]
            assert flags[1] + flags[2] == sum(in_range)
            for k in range(3):
                xy = v[2 + 2 * k : 4 + 2 * k]
                if flags[k] == 0.0:
                    assert xy == [0, 0]  # hidden: coordinates 0
                else:  # visible: an entity within vision_range
                    target = (
                        tuple(xy)
                        if cfg.obs_encoding == "absolute"
                        else (me[0] + xy[0], me[1] + xy[1])
                    )
                    assert target in ((mate,) if k == 0 else (g0, g1))
                    assert cheb(me, target) <= vr or (k > 0 and cfg.goals_visible)


@SETTINGS
@given(episodes())
def test_observation_bounds(ep):
    cfg, *_ = ep
    lo, hi = (-1.0, 1.0) if cfg.normalize else (-(cfg.grid_size - 1.0), cfg.grid_size - 1.0)
    if cfg.obs_encoding == "absolute":
        lo = 0.0
    start, records = run(*ep)
    for rec in [start, *records]:
        for row in rec["obs"]:
            assert all(lo - 1e-6 <= v <= hi + 1e-6 for v in row[:8])
