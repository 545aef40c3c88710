"""Tests of the scripted search policies (:mod:`plancomm.scripted`): the no-communication
floor, the perfect-communication ceiling and their place below the oracle."""

import pytest
import torch

from plancomm.env import GridConfig, GridCore
from plancomm.rollout import play_episodes
from plancomm.scripted import (
    OraclePolicy,
    ScriptedNoCommPolicy,
    ScriptedPerfectCommPolicy,
    scripted_references,
)

torch.set_num_threads(1)

STAY, UP, DOWN, LEFT, RIGHT = range(5)
PO10 = GridConfig(grid_size=10, vision_range=2)


def place(core, agents, goals):
    core.reset(layout={"agents": list(agents), "goals": list(goals)})


def perturbed_pair(config, num_envs, hidden_from, seed, entity=3):
    """Two cores with the same layouts and goal-order shuffles, except that one entity (index
    into agent 0, agent 1, goal 0, goal 1) sits elsewhere in the second; in both it is outside
    the windows of the agents in ``hidden_from``. Returns the cores and the mask of copies
    where such a move was found."""
    core_a = GridCore(config, num_envs=num_envs, seed=seed)
    core_b = GridCore(config, num_envs=num_envs, seed=seed)
    core_a.reset()
    core_b.reset()
    assert torch.equal(core_a.pos, core_b.pos) and torch.equal(core_a.swap, core_b.swap)
    x, v = config.grid_size, config.vision_range
    gen = torch.Generator().manual_seed(seed + 1)
    valid = torch.zeros(num_envs, dtype=torch.bool)

    def hidden(cell, pos):
        return all(max(abs(cell[0] - pos[i][0]), abs(cell[1] - pos[i][1])) > v for i in hidden_from)

    for b in range(num_envs):
        pos = core_a.pos[b].long().tolist()
        if not hidden(pos[entity], pos):
            continue
        for cell in torch.randperm(x * x, generator=gen).tolist():
            new = [cell // x, cell % x]
            if new not in pos and hidden(new, pos):
                core_b.pos[b, entity] = torch.tensor(new, dtype=torch.float32)
                valid[b] = True
                break
    core_b._refresh_caches()  # the goal cells the core caches for its reward lookup
    return core_a, core_b, valid


def count_violations(make_policy, config, observers, steps=60, num_envs=256, seed=0, entity=3):
    """Play a policy in lockstep on two cores that differ only in an entity (a goal, or the
    teammate) that the agents in ``observers`` cannot see at the start. While those agents' observation histories are still
    identical in the two cores, a policy that acts on what they observed must give them the
    same actions. Returns (violations, comparisons)."""
    core_a, core_b, same = perturbed_pair(config, num_envs, observers, seed, entity)
    assert same.sum() > num_envs // 2
    policy_a, policy_b = make_policy(), make_policy()
    for policy in (policy_a, policy_b):
        if hasattr(policy, "reset"):
            policy.reset(num_envs)
    violations = comparisons = 0
    for _ in range(steps):
        obs_a, obs_b = core_a.observe(), core_b.observe()
        for i in observers:
            same &= (obs_a[:, i] == obs_b[:, i]).all(-1)
        act_a, act_b = policy_a(obs_a, core_a), policy_b(obs_b, core_b)
        for i in observers:
            violations += int((same & (act_a[:, i] != act_b[:, i])).sum())
            comparisons += int(same.sum())
        core_a.step(act_a)
        core_b.step(act_b)
    return violations, comparisons


# --------------------------------------------------------------------------- information use


@pytest.mark.parametrize("hide", ["goal", "mate"])
@pytest.mark.parametrize("agent", [0, 1])
@pytest.mark.parametrize("vision", [1, 2])
def test_nocomm_acts_only_on_its_own_observations(agent, vision, hide):
    config = GridConfig(grid_size=10, vision_range=vision)
    entity = 3 if hide == "goal" else 1 - agent
    violations, comparisons = count_violations(
        ScriptedNoCommPolicy, config, observers=(agent,), entity=entity
    )
    assert comparisons > 256 * 5  # the histories stay equal for a while
    assert violations == 0


def test_the_information_check_catches_a_policy_that_peeks():
    violations, _ = count_violations(OraclePolicy, PO10, observers=(0,))
    assert violations > 0
    violations, _ = count_violations(OraclePolicy, PO10, observers=(0, 1))
    assert violations > 0


def test_perfectcomm_acts_only_on_the_teams_pooled_observations():
    violations, comparisons = count_violations(ScriptedPerfectCommPolicy, PO10, observers=(0, 1))
    assert comparisons > 256 * 5
    assert violations == 0


def test_first_move_ignores_a_goal_out_of_sight():
    # Agent 0 at (2, 5) sees rows 0..4, cols 3..7; agent 1 and both goals lie outside that.
    # Knowing the goals would send it down in the first layout and up in the second (as the
    # oracle goes); seeing neither, it must make the same move in both.
    layouts = (
        ((2, 5), (9, 0)),
        [(8, 5), (9, 9)],
        ((2, 5), (9, 0)),
        [(0, 0), (0, 9)],
    )
    firsts, oracle_firsts = [], []
    for agents, goals in zip(layouts[::2], layouts[1::2], strict=True):
        core = GridCore(PO10, num_envs=1, seed=0)
        place(core, agents, goals)
        policy = ScriptedNoCommPolicy()
        policy.reset(1)
        firsts.append(int(policy(core.observe(), core)[0, 0]))
        oracle_firsts.append(int(OraclePolicy()(core.observe(), core)[0, 0]))
    assert firsts[0] == firsts[1]
    assert oracle_firsts[0] != oracle_firsts[1]  # the layouts do call for different moves


def test_a_clash_on_one_goal_is_settled_without_talking():
    # Both agents step onto the goal at (5, 5) at once; the other goal is out of sight.
    core = GridCore(PO10, num_envs=1, seed=0)
    place(core, [(4, 5), (6, 5)], [(5, 5), (0, 9)])
    policy = ScriptedNoCommPolicy()
    policy.reset(1)
    core.step(policy(core.observe(), core))
    assert core.agents[0].tolist() == [[5.0, 5.0], [5.0, 5.0]]
    core.step(policy(core.observe(), core))
    assert core.agents[0, 0].tolist() == [5.0, 5.0]  # agent 0 keeps the goal
    assert core.agents[0, 1].tolist() != [5.0, 5.0]  # agent 1 gives way
    for _ in range(100):
        _, terminated, _ = core.step(policy(core.observe(), core))
        if terminated.item():
            break
    assert terminated.item()
    assert core.agents[0].tolist() == [[5.0, 5.0], [0.0, 9.0]]


def test_an_agent_remembers_a_goal_it_no_longer_sees():
    # On 15 x 15, agent 1 at (7, 4) sees the goal at (9, 2) but takes the nearer one at (7, 5),
    # where it clashes with agent 0. From there (9, 2) is out of sight and its sweep would lead
    # it left along row 7; from memory it walks the shortest path (rows first) instead.
    core = GridCore(GridConfig(grid_size=15, vision_range=2), num_envs=1, seed=0)
    place(core, [(7, 6), (7, 4)], [(7, 5), (9, 2)])
    policy = ScriptedNoCommPolicy()
    policy.reset(1)
    moves = []
    for _ in range(20):
        actions = policy(core.observe(), core)
        moves.append(int(actions[0, 1]))
        _, terminated, _ = core.step(actions)
        if terminated.item():
            break
    assert moves == [RIGHT, DOWN, DOWN, LEFT, LEFT, LEFT]
    assert terminated.item()


@pytest.mark.parametrize("make", [ScriptedNoCommPolicy, ScriptedPerfectCommPolicy])
def test_a_copy_back_at_step_zero_starts_afresh(make):
    # The trainers' auto-reset calls no reset(): a copy whose step counter is 0 again must not
    # carry over the last episode's memories or sweep.
    reused, fresh = make(), make()
    core = GridCore(PO10, num_envs=1, seed=0)
    place(core, [(0, 0), (9, 9)], [(1, 1), (8, 8)])
    for _ in range(5):
        core.step(reused(core.observe(), core))
    layout = ([(2, 5), (7, 5)], [(9, 0), (0, 9)])
    place(core, *layout)
    other = GridCore(PO10, num_envs=1, seed=0)
    place(other, *layout)
    for _ in range(12):
        act, want = reused(core.observe(), core), fresh(other.observe(), other)
        assert act.tolist() == want.tolist()
        core.step(act)
        other.step(want)


def test_perfectcomm_shares_what_one_agent_sees():
    # Agent 0 sees both goals from (7, 7); agent 1, in the far corner, sees none. Told of them,
    # agent 1 walks straight to (9, 9) and the team takes the optimal 10 steps, like the oracle.
    config = GridConfig(grid_size=15, vision_range=2)
    lengths = {}
    for name, policy in (
        ("perfect", ScriptedPerfectCommPolicy()),
        ("nocomm", ScriptedNoCommPolicy()),
    ):
        core = GridCore(config, num_envs=1, seed=0)
        place(core, [(7, 7), (14, 14)], [(5, 5), (9, 9)])
        policy.reset(1)
        for _ in range(200):
            _, terminated, _ = core.step(policy(core.observe(), core))
            if terminated.item():
                break
        lengths[name] = int(core.t) if terminated.item() else None
    assert lengths["perfect"] == 10
    assert lengths["nocomm"] is not None and lengths["nocomm"] > 10  # alone, agent 1 must search


# --------------------------------------------------------------------------- success and steps


@pytest.mark.parametrize("grid_size", [10, 15])
def test_floor_ceiling_and_oracle_are_ordered(grid_size):
    config = GridConfig(grid_size=grid_size, vision_range=2)
    refs = scripted_references(config, episodes=512, seed=3)
    nocomm, perfect, oracle = (
        refs[k] for k in ("scripted_nocomm", "scripted_perfectcomm", "oracle")
    )
    assert all(r["episodes"] == 512 for r in refs.values())
    assert oracle["success_rate"] == 1.0
    assert nocomm["success_rate"] >= 0.95
    assert perfect["success_rate"] >= nocomm["success_rate"] - 0.005
    assert nocomm["success_rate"] <= oracle["success_rate"]
    assert perfect["success_rate"] <= oracle["success_rate"]
    assert perfect["avg_steps"] <= nocomm["avg_steps"] + 0.25
    assert perfect["avg_steps"] >= oracle["avg_steps"]
    assert nocomm["avg_steps"] > oracle["avg_steps"]  # searching costs steps


def test_full_view_perfectcomm_matches_the_oracle():
    config = GridConfig(grid_size=10, vision_range=None)
    refs = scripted_references(config, episodes=512, seed=4)
    perfect, oracle = refs["scripted_perfectcomm"], refs["oracle"]
    assert perfect["success_rate"] == oracle["success_rate"] == 1.0
    assert perfect["avg_steps"] == pytest.approx(oracle["avg_steps"], abs=0.05)


def test_same_seed_same_numbers():
    config = GridConfig(grid_size=10, vision_range=2)
    first = scripted_references(config, episodes=256, seed=7)
    assert scripted_references(config, episodes=256, seed=7) == first
    other = scripted_references(config, episodes=256, seed=8)
    assert other["scripted_nocomm"]["avg_steps"] != first["scripted_nocomm"]["avg_steps"]


@pytest.mark.parametrize("make", [ScriptedNoCommPolicy, ScriptedPerfectCommPolicy])
def test_a_reused_policy_forgets_the_last_episode(make):
    config = GridConfig(grid_size=10, vision_range=2)
    policy = make()
    play_episodes(policy, config, 128, seed=1)
    again = play_episodes(policy, config, 128, seed=2)
    fresh = play_episodes(make(), config, 128, seed=2)
    assert (again.length == fresh.length).all() and (again.success == fresh.success).all()


def test_avg_steps_is_none_without_successes():
    config = GridConfig(grid_size=15, vision_range=0, max_cycles=1)
    refs = scripted_references(config, episodes=64, seed=0)
    assert refs["scripted_nocomm"]["success_rate"] == 0.0
    assert refs["scripted_nocomm"]["avg_steps"] is None


def test_goal_cell_announcer_needs_its_messages():
    """The positive control of the message ablations: a team whose success needs messages."""
    from plancomm.config import Config
    from plancomm.evaluation import evaluate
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
    assert evaluate(team, cfg, 300)["success_rate"] == 1.0
    for ablate in ("shuffle", "zero"):  # another episode's goal, or cell (0, 0): lost
        assert evaluate(team, cfg, 300, ablate=ablate)["success_rate"] < 0.05, ablate
    with pytest.raises(ValueError, match="forced-communication"):
        GoalCellAnnouncer(GridConfig(grid_size=5))
