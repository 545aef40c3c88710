"""The PettingZoo wrappers: PettingZoo's own API suite, determinism, agreement with the core,
and the wrappers' input checks and rendering."""

import types

import numpy as np
import pytest
import torch
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    seed_test,
)

from plancomm.env import ENV_NAME, GridConfig, GridCore, GridWorldParallelEnv, env, parallel_env

torch.set_num_threads(1)

GRID_SIZES = [6, 10, 15]
VISION = [None, 2]
CONFIGS = [(x, v) for x in GRID_SIZES for v in VISION]
CONFIG_IDS = [f"X{x}-{'full' if v is None else f'vr{v}'}" for x, v in CONFIGS]
NUM_CYCLES = 300

BLUE, RED, GREEN = (31, 119, 180), (214, 39, 40), (44, 160, 44)
CELL_PX = 24


def both(value):
    return {"agent_0": value, "agent_1": value}


# --------------------------------------------------------------------------- PettingZoo's suite


@pytest.mark.parametrize(("grid_size", "vision_range"), CONFIGS, ids=CONFIG_IDS)
def test_parallel_api(grid_size, vision_range):
    parallel_api_test(
        parallel_env(grid_size=grid_size, vision_range=vision_range), num_cycles=NUM_CYCLES
    )


@pytest.mark.parametrize(("grid_size", "vision_range"), CONFIGS, ids=CONFIG_IDS)
def test_parallel_seed(grid_size, vision_range):
    parallel_seed_test(
        lambda: parallel_env(grid_size=grid_size, vision_range=vision_range),
        num_cycles=NUM_CYCLES,
    )


# An agent in the corner (0, 0) that sees nothing has an all-zero observation, legitimately.
@pytest.mark.filterwarnings("ignore:Observation numpy array is all zeros")
@pytest.mark.parametrize(("grid_size", "vision_range"), CONFIGS, ids=CONFIG_IDS)
def test_aec_api(grid_size, vision_range):
    api_test(env(grid_size=grid_size, vision_range=vision_range), num_cycles=NUM_CYCLES)


@pytest.mark.parametrize(("grid_size", "vision_range"), CONFIGS, ids=CONFIG_IDS)
def test_aec_seed(grid_size, vision_range):
    seed_test(lambda: env(grid_size=grid_size, vision_range=vision_range), num_cycles=NUM_CYCLES)


def _seeded(made, seed):
    """Reset once with a seed and seed the action spaces, then hand the env to the test."""
    made.reset(seed=seed)
    for i, agent in enumerate(made.possible_agents):
        made.action_space(agent).seed(seed + i)
    return made


@pytest.mark.parametrize(("grid_size", "vision_range"), CONFIGS, ids=CONFIG_IDS)
def test_max_cycles(grid_size, vision_range):
    # max_cycles_test(mod) builds mod.parallel_env(max_cycles=4) and mod.env(max_cycles=4),
    # resets them WITHOUT a seed and samples actions from unseeded spaces, and fails if an
    # episode ends in success before its 4 steps. To make it deterministic, the factories
    # below bind grid_size / vision_range, call reset(seed=...) once (the test's own unseeded
    # reset then continues that seeded generator) and seed the action spaces, which the env
    # caches (the same object every call), so the test's samples are reproducible.
    mod = types.SimpleNamespace(
        parallel_env=lambda **kw: _seeded(
            parallel_env(grid_size=grid_size, vision_range=vision_range, **kw), seed=2024
        ),
        env=lambda **kw: _seeded(
            env(grid_size=grid_size, vision_range=vision_range, **kw), seed=2025
        ),
    )
    max_cycles_test(mod)


@pytest.mark.parametrize(("grid_size", "vision_range"), CONFIGS, ids=CONFIG_IDS)
def test_render(grid_size, vision_range):
    # render_test first calls env_fn(render_mode="human") only to read metadata["render_modes"],
    # then tests each listed mode. This env has no "human" mode (it rejects it: only None,
    # "rgb_array" and "ansi"), so that first call is mapped to render_mode=None.
    def env_fn(render_mode=None):
        mode = None if render_mode == "human" else render_mode
        return env(grid_size=grid_size, vision_range=vision_range, render_mode=mode)

    assert env_fn(render_mode="human").metadata["render_modes"] == ["rgb_array", "ansi"]
    render_test(
        env_fn,
        custom_tests={
            "rgb_array": lambda img: img.shape == (grid_size * CELL_PX, grid_size * CELL_PX, 3),
            "ansi": lambda text: len(text.splitlines()) == grid_size + 1,
        },
    )


# --------------------------------------------------------------------------- determinism


def _parallel_rollout(seed, steps, grid_size=6, vision_range=2, action_seed=7):
    e = parallel_env(grid_size=grid_size, vision_range=vision_range, max_cycles=40)
    rng = np.random.default_rng(action_seed)
    obs, _ = e.reset(seed=seed)
    trace = [("reset", obs, e.state())]
    episodes = 1
    for _ in range(steps):
        actions = {a: int(rng.integers(5)) for a in e.agents}
        obs, rew, term, trunc, info = e.step(actions)
        trace.append(("step", obs, rew, term, trunc, info, e.state()))
        if not e.agents:
            obs, _ = e.reset()
            episodes += 1
            trace.append(("reset", obs, e.state()))
    return trace, episodes


def _same(x, y):
    if isinstance(x, dict):
        return x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    if isinstance(x, tuple | list):
        return len(x) == len(y) and all(_same(u, v) for u, v in zip(x, y, strict=True))
    if isinstance(x, np.ndarray):
        return isinstance(y, np.ndarray) and x.dtype == y.dtype and np.array_equal(x, y)
    return type(x) is type(y) and x == y


def test_long_horizon_determinism():
    # parallel_seed_test only compares the first step (an upstream bug), so check 2,000 steps.
    a, episodes = _parallel_rollout(seed=31, steps=2000)
    b, _ = _parallel_rollout(seed=31, steps=2000)
    assert episodes >= 2000 // 40  # many resets without a seed happened along the way
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert _same(x, y)


def test_different_seed_differs():
    a, _ = _parallel_rollout(seed=31, steps=300)
    b, _ = _parallel_rollout(seed=32, steps=300)
    assert not _same(a, b)
    assert not np.array_equal(a[0][2], b[0][2])  # different first layouts


@pytest.mark.parametrize(
    "config",
    [
        {"grid_size": 6},
        {"grid_size": 6, "vision_range": 2},
        {"grid_size": 10, "vision_range": 1, "obs_encoding": "absolute", "normalize": False},
        {"grid_size": 5, "forced_communication": True},
    ],
    ids=["full", "vr2", "absolute", "forced"],
)
def test_parallel_env_matches_the_core(config):
    seed, max_cycles = 77, 25
    core = GridCore(GridConfig(max_cycles=max_cycles, **config), num_envs=1, seed=seed)
    e = parallel_env(max_cycles=max_cycles, **config)
    rng = np.random.default_rng(0)
    core_obs = core.reset().numpy()[0]
    obs, _ = e.reset(seed=seed)
    episodes = 1
    for _ in range(1500):
        assert np.array_equal(obs["agent_0"], core_obs[0])
        assert np.array_equal(obs["agent_1"], core_obs[1])
        assert np.array_equal(e.state(), core.state().numpy()[0])
        joint = [int(rng.integers(5)), int(rng.integers(5))]
        reward, term, trunc = core.step(torch.tensor([joint]))
        core_obs = core.observe().numpy()[0]
        obs, rew, terms, truncs, infos = e.step({"agent_0": joint[0], "agent_1": joint[1]})
        assert rew == both(float(reward[0]))
        assert terms == both(bool(term[0]))
        assert truncs == both(bool(trunc[0]))
        assert infos == both({"success": bool(term[0])})
        if not e.agents:
            assert bool(term[0] | trunc[0])
            assert np.array_equal(obs["agent_0"], core_obs[0])
            assert np.array_equal(obs["agent_1"], core_obs[1])
            core.reset_envs(term | trunc)  # the trainers' auto-reset
            core_obs = core.observe().numpy()[0]
            obs, _ = e.reset()
            episodes += 1
        else:
            assert not bool(term[0] | trunc[0])
    assert episodes >= 1500 // max_cycles


def test_aec_env_matches_the_parallel_env():
    seed = 5
    par = parallel_env(grid_size=6, vision_range=2, max_cycles=15)
    aec = env(grid_size=6, vision_range=2, max_cycles=15)
    rng = np.random.default_rng(1)
    par_obs, _ = par.reset(seed=seed)
    aec.reset(seed=seed)
    episodes = 0
    while episodes < 40:
        assert aec.agents == par.agents == ["agent_0", "agent_1"]
        for agent in ("agent_0", "agent_1"):
            assert np.array_equal(aec.observe(agent), par_obs[agent])
        assert np.array_equal(aec.state(), par.state())
        joint = {"agent_0": int(rng.integers(5)), "agent_1": int(rng.integers(5))}
        for agent in ("agent_0", "agent_1"):
            assert aec.agent_selection == agent
            aec.step(joint[agent])
        par_obs, rew, term, trunc, info = par.step(joint)
        assert np.array_equal(aec.state(), par.state())
        for agent in ("agent_0", "agent_1"):
            assert np.array_equal(aec.observe(agent), par_obs[agent])
            assert aec.rewards[agent] == rew[agent]
            assert aec.terminations[agent] == term[agent]
            assert aec.truncations[agent] == trunc[agent]
            assert aec.infos[agent] == info[agent]
        if not par.agents:
            for agent in ("agent_0", "agent_1"):  # the AEC env's dead steps
                assert aec.agent_selection == agent
                _, reward, done_term, done_trunc, _ = aec.last()
                assert reward == rew[agent]
                assert (done_term, done_trunc) == (term[agent], trunc[agent])
                aec.step(None)
            assert aec.agents == []
            par_obs, _ = par.reset()
            aec.reset()
            episodes += 1


# --------------------------------------------------------------------------- spaces


@pytest.mark.parametrize(
    "config",
    [
        {},
        {"vision_range": 2},
        {"vision_range": 0, "obs_encoding": "absolute"},
        {"normalize": False},
        {"obs_encoding": "absolute", "normalize": False, "vision_range": 3},
        {"forced_communication": True},
    ],
    ids=["full", "vr2", "vr0-abs", "raw", "abs-raw-vr3", "forced"],
)
def test_observations_are_float32_inside_the_space(config):
    e = parallel_env(grid_size=7, max_cycles=30, **config)
    partial = config.get("vision_range") is not None or config.get("forced_communication")
    dim = 11 if partial else 8
    for agent in e.possible_agents:
        space = e.observation_space(agent)
        assert space.shape == (dim,)
        assert space.dtype == np.float32
        assert e.action_space(agent).n == 5
    rng = np.random.default_rng(2)
    obs, _ = e.reset(seed=0)
    for _ in range(600):
        for agent in e.possible_agents:
            o = obs[agent]
            assert isinstance(o, np.ndarray)
            assert o.dtype == np.float32
            assert o.shape == (dim,)
            assert e.observation_space(agent).contains(o)
        state = e.state()
        assert state.dtype == np.int64
        assert e.state_space.contains(state)
        obs, *_ = e.step({a: int(rng.integers(5)) for a in e.agents})
        if not e.agents:
            obs, _ = e.reset()


def test_space_objects_are_cached():
    e = parallel_env()
    for agent in e.possible_agents:
        assert e.observation_space(agent) is e.observation_space(agent)
        assert e.action_space(agent) is e.action_space(agent)
    e.reset(seed=0)
    e.step({"agent_0": 0, "agent_1": 0})
    assert e.observation_space("agent_0") is e.observation_spaces["agent_0"]
    assert e.action_space("agent_1") is e.action_spaces["agent_1"]
    a = env()
    assert a.observation_space("agent_0") is a.observation_space("agent_0")
    assert a.action_space("agent_0") is a.action_space("agent_0")


def test_metadata_and_factories():
    e = parallel_env()
    assert isinstance(e, GridWorldParallelEnv)
    assert e.metadata["name"] == ENV_NAME == "plancomm_gridworld_v0"
    assert e.possible_agents == ["agent_0", "agent_1"]
    assert e.agents == []
    e.reset(seed=0)
    assert e.agents == ["agent_0", "agent_1"]
    assert e.config == GridConfig()


# --------------------------------------------------------------------------- bad input


def _running(**kw):
    e = parallel_env(grid_size=6, **kw)
    e.reset(seed=0)
    return e


@pytest.mark.parametrize("bad", [5, -1, 7, 100])
def test_step_rejects_actions_out_of_range(bad):
    e = _running()
    with pytest.raises(ValueError, match=rf"agent_1.*got {bad}"):
        e.step({"agent_0": 0, "agent_1": bad})


@pytest.mark.parametrize("bad", [1.0, 2.5, "1", None, [1], np.float32(1), True, np.bool_(False)])
def test_step_rejects_non_int_actions(bad):
    e = _running()
    with pytest.raises(ValueError, match="agent_0"):
        e.step({"agent_0": bad, "agent_1": 0})


def test_step_accepts_numpy_ints():
    e = _running()
    e.reset(options={"layout": {"agents": [(2, 2), (3, 3)], "goals": [(0, 0), (5, 5)]}})
    e.step({"agent_0": np.int64(4), "agent_1": np.int32(1)})
    assert e.state().tolist() == [2, 3, 2, 3, 0, 0, 5, 5]


@pytest.mark.parametrize(
    "actions",
    [
        {"agent_0": 0},
        {"agent_1": 0},
        {},
        {"agent_0": 0, "agent_1": 0, "agent_2": 0},
        {"agent_0": 0, "agent_2": 0},
    ],
)
def test_step_rejects_bad_agent_sets(actions):
    e = _running()
    before = e.state().copy()
    with pytest.raises(ValueError, match="agent"):
        e.step(actions)
    assert np.array_equal(e.state(), before)


def test_invalid_action_does_not_half_apply():
    e = _running()
    e.reset(options={"layout": {"agents": [(2, 2), (3, 3)], "goals": [(0, 0), (5, 5)]}})
    with pytest.raises(ValueError):
        e.step({"agent_0": 1, "agent_1": 9})
    assert e.state().tolist() == [2, 2, 3, 3, 0, 0, 5, 5]
    e.step({"agent_0": 0, "agent_1": 0})
    assert e.core.t.tolist() == [1]


@pytest.mark.parametrize("finish", ["success", "truncation"])
def test_stepping_a_finished_episode_is_an_error(finish):
    e = parallel_env(grid_size=6, max_cycles=3)
    e.reset(options={"layout": {"agents": [(2, 2), (3, 3)], "goals": [(2, 3), (3, 2)]}})
    if finish == "success":
        _, _, term, trunc, _ = e.step({"agent_0": 4, "agent_1": 3})
        assert term == both(True)
    else:
        for _ in range(3):
            _, _, term, trunc, _ = e.step({"agent_0": 0, "agent_1": 0})
        assert trunc == both(True)
    assert e.agents == []
    with pytest.raises(ValueError, match="reset"):
        e.step({"agent_0": 0, "agent_1": 0})
    e.reset()
    e.step({"agent_0": 0, "agent_1": 0})  # fine again after a reset


def test_stepping_before_reset_is_an_error():
    with pytest.raises(ValueError, match="reset"):
        parallel_env().step({"agent_0": 0, "agent_1": 0})


@pytest.mark.parametrize("mode", ["human", "rgb", "ANSI", "", 1])
def test_unknown_render_mode(mode):
    with pytest.raises(ValueError, match="render_mode"):
        parallel_env(render_mode=mode)
    with pytest.raises(ValueError, match="render_mode"):
        env(render_mode=mode)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"grid_size": 1},
        {"grid_size": 6.0},
        {"vision_range": -1},
        {"max_cycles": 0},
        {"obs_encoding": "polar"},
    ],
)
def test_bad_constructor_arguments(kwargs):
    (name,) = kwargs
    with pytest.raises(ValueError, match=name):
        parallel_env(**kwargs)
    with pytest.raises(ValueError, match=name):
        env(**kwargs)


# --------------------------------------------------------------------------- layouts


def test_reset_places_a_layout():
    e = parallel_env(grid_size=8, obs_encoding="absolute", normalize=False, shuffle_goals=False)
    layout = {"agents": [(0, 7), (6, 1)], "goals": [(3, 4), (7, 7)]}
    obs, infos = e.reset(seed=1, options={"layout": layout})
    assert e.state().tolist() == [0, 7, 6, 1, 3, 4, 7, 7]
    assert obs["agent_0"].tolist() == [0, 7, 6, 1, 3, 4, 7, 7]
    assert obs["agent_1"].tolist() == [6, 1, 0, 7, 3, 4, 7, 7]
    assert infos == both({})
    # one step down/left from the placed cells
    obs, *_ = e.step({"agent_0": 2, "agent_1": 3})
    assert e.state().tolist() == [1, 7, 6, 0, 3, 4, 7, 7]
    # a reset without the option draws a random layout again
    seen = set()
    for _ in range(5):
        e.reset()
        seen.add(tuple(e.state().tolist()))
    assert len(seen) > 1


def test_aec_reset_places_a_layout():
    a = env(grid_size=8)
    a.reset(options={"layout": {"agents": [(0, 7), (6, 1)], "goals": [(3, 4), (7, 7)]}})
    assert a.state().tolist() == [0, 7, 6, 1, 3, 4, 7, 7]


@pytest.mark.parametrize(
    "layout",
    [
        {"agents": [(0, 0), (1, 1)], "goals": [(2, 2), (2, 2)]},
        {"agents": [(0, 0), (1, 8)], "goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0)], "goals": [(2, 2), (3, 3)]},
        {"agents": [(0, 0), (1, 1)]},
        {"agents": [(0, 0), (1, 1, 1)], "goals": [(2, 2), (3, 3)]},
    ],
)
def test_reset_rejects_a_bad_layout(layout):
    e = parallel_env(grid_size=8)
    with pytest.raises(ValueError):
        e.reset(options={"layout": layout})


# --------------------------------------------------------------------------- rendering


def _centre(cell):
    r, c = cell
    return r * CELL_PX + CELL_PX // 2, c * CELL_PX + CELL_PX // 2


@pytest.mark.parametrize("vision_range", [None, 0, 2])
@pytest.mark.parametrize("grid_size", [2, 6, 10])
def test_rgb_render(grid_size, vision_range):
    x = grid_size
    e = parallel_env(grid_size=x, vision_range=vision_range, render_mode="rgb_array")
    rng = np.random.default_rng(x)
    for _ in range(5):
        e.reset(seed=int(rng.integers(1000)))
        img = e.render()
        assert isinstance(img, np.ndarray)
        assert img.dtype == np.uint8
        assert img.shape == (x * CELL_PX, x * CELL_PX, 3)
        s = e.state().tolist()
        a0, a1, g0, g1 = (s[0], s[1]), (s[2], s[3]), (s[4], s[5]), (s[6], s[7])
        assert tuple(img[_centre(a0)]) == BLUE
        assert tuple(img[_centre(a1)]) == RED
        assert tuple(img[_centre(g0)]) == GREEN
        assert tuple(img[_centre(g1)]) == GREEN
        # nothing else on the board is an agent's or a goal's colour
        colours = {BLUE: 0, RED: 0, GREEN: 0}
        for (r, c), colour in [(a0, BLUE), (a1, RED), (g0, GREEN), (g1, GREEN)]:
            block = img[r * CELL_PX : (r + 1) * CELL_PX, c * CELL_PX : (c + 1) * CELL_PX]
            colours[colour] += int((block == colour).all(-1).sum())
        for colour, inside in colours.items():
            assert int((img == colour).all(-1).sum()) == inside


def test_rgb_render_after_moves_and_on_a_shared_cell():
    e = parallel_env(grid_size=6, render_mode="rgb_array")
    e.reset(options={"layout": {"agents": [(1, 1), (1, 3)], "goals": [(4, 4), (5, 0)]}})
    e.step({"agent_0": 4, "agent_1": 3})  # both to (1, 2)
    img = e.render()
    r, c = _centre((1, 2))
    assert tuple(img[r, c - CELL_PX // 4]) == BLUE  # two half-discs: agent 0 on the left
    assert tuple(img[r, c + CELL_PX // 4]) == RED
    assert tuple(img[_centre((1, 1))]) != BLUE  # the old cells are empty
    assert tuple(img[_centre((1, 3))]) != RED
    e.step({"agent_0": 2, "agent_1": 0})  # agent 0 down to (2, 2)
    img = e.render()
    assert tuple(img[_centre((2, 2))]) == BLUE
    assert tuple(img[_centre((1, 2))]) == RED


def test_ansi_render():
    e = parallel_env(grid_size=5, render_mode="ansi")
    e.reset(options={"layout": {"agents": [(0, 1), (4, 3)], "goals": [(2, 2), (3, 0)]}})
    text = e.render()
    assert isinstance(text, str)
    lines = text.splitlines()
    assert len(lines) == 6
    board = [line.split() for line in lines[:5]]
    want = [["."] * 5 for _ in range(5)]
    want[0][1], want[4][3], want[2][2], want[3][0] = "0", "1", "G", "G"
    assert board == want
    assert lines[5].startswith("5x5, full view")
    assert "0/1 agents" in lines[5]
    assert "G goals" in lines[5]
    e.step({"agent_0": 2, "agent_1": 0})  # agent 0 down to (1, 1)
    e.step({"agent_0": 2, "agent_1": 0})  # (2, 1)
    e.step({"agent_0": 4, "agent_1": 0})  # onto goal 0 at (2, 2)
    board = [line.split() for line in e.render().splitlines()[:5]]
    assert board[2][2] == "A"
    assert board[0][1] == "."


def test_ansi_render_partial_legend_and_shared_cell():
    e = parallel_env(grid_size=4, vision_range=1, render_mode="ansi")
    e.reset(options={"layout": {"agents": [(1, 1), (1, 2)], "goals": [(3, 3), (0, 0)]}})
    e.step({"agent_0": 0, "agent_1": 3})
    lines = e.render().splitlines()
    assert lines[1].split()[1] == "X"
    assert "vision range 1" in lines[-1]


def test_render_without_a_mode_returns_none():
    e = parallel_env()
    e.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert e.render() is None
