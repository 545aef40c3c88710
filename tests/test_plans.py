"""The plans-versus-percepts sweep as data: its tasks and grids, its arms (every one that talks
sends bits while it trains), its learning-rate search and the rule that reads its choice."""

import dataclasses

import pytest
from _helpers import record

from plancomm import experiments as ex
from plancomm import plans_registry
from plancomm.budgets import get_budget
from plancomm.config import Config

PAPER, QUICK = get_budget("paper"), get_budget("quick")


def test_the_tasks_grids_and_time_limits():
    settings = ex.plans_settings(PAPER)
    assert [ex.SETTINGS[s]["grid_size"] for s in settings] == [3, 4, 5, 6, 4, 6]
    assert [ex.plans_task(s) for s in settings] == ["forced"] * 4 + ["intention"] * 2
    for s in settings:
        cfg = Config(model="nocomm", **ex.SETTINGS[s])
        x = cfg.grid_size
        if ex.plans_task(s) == "forced":
            assert cfg.forced_communication and cfg.max_cycles == 10 * (x - 1)
        else:  # trained at 4X steps, judged at X - 1
            assert cfg.goals_visible and cfg.vision_range == 0 and cfg.max_cycles == 4 * x
            assert ex.intention_deadline(s) == x - 1
    assert ex.plans_settings(QUICK) == [ex.forced_setting(3), ex.intention_setting(4)]
    with pytest.raises(ValueError, match="not a setting of the plans sweep"):
        ex.plans_task("6x6 FO")


def test_every_talking_arm_sends_bits_while_it_trains():
    for arm, (model, space, settings) in ex.PLANS_ARMS.items():
        cfg = Config(
            model=model,
            scheme="rolling",
            message_range=space and space[0],
            message_count=space and space[1],
            **dict(settings),
            **ex.SETTINGS[ex.forced_setting(3)],
        )
        if cfg.talks:
            assert cfg.channel in ("straight-through", "dial"), arm
            assert cfg.channel != "dial" or cfg.channel_noise == 2.0, arm  # DIAL's own noise
            assert cfg.message_range == 2 and cfg.message_count == ex.PLANS_BITS
        assert ex.plans_arm(ex.plans_spec("plans", arm, ex.forced_setting(3), 0, PAPER, 1e-3))
    assert 2**ex.PLANS_BITS >= 36  # a goal cell of the largest grid, 6 x 6


def test_the_search_covers_every_arm_where_it_plays():
    runs = ex.registry(PAPER, ["plans_tuning"])
    assert len({r.run_id for r in runs}) == len(runs) == 40
    assert {r.lr for r in runs} == set(ex.PLANS_TUNING_LRS)
    assert {r.seed for r in runs} == {0, 1}
    smallest = {ex.forced_setting(3), ex.intention_setting(4)}
    assert {r.setting for r in runs} == smallest
    arms = {(ex.plans_task(r.setting), ex.plans_arm(r)) for r in runs}
    assert ("forced", "ic-dial") in arms and ("intention", "ic-dial") not in arms
    assert ("intention", "ic-h1") in arms and len(arms) == 10
    assert ex.registry(QUICK, ["plans_tuning"]) == []  # the search runs at the paper budget


def _record(
    task: str, arm: str, lr: float, seed: int, greedy: float, steps: int | None, deadline=None
):
    setting = ex.forced_setting(3) if task == "forced" else ex.intention_setting(4)
    spec = ex.plans_spec("plans_tuning", arm, setting, seed, PAPER, lr)
    raw = {
        "spec": dataclasses.asdict(spec),
        "evaluations": {"greedy/none": {"success_rate": greedy}},
        "solve": {"solve_env_steps": steps},
    }
    if deadline is not None:
        raw["deadline"] = {"max_cycles": 3, "greedy/none": deadline}
    return record(raw)


def test_a_search_decides_only_once_it_is_complete_and_by_the_rule():
    whole = [
        _record("forced", "ldc", 1e-3, 0, 0.95, 900_000),
        _record("forced", "ldc", 1e-3, 1, 0.96, 1_100_000),
        _record("forced", "ldc", 3e-3, 0, 0.97, 500_000),
        _record("forced", "ldc", 3e-3, 1, 0.95, 700_000),  # a tie on success: the faster
        _record("forced", "nocomm", 1e-3, 0, 0.02, None),
    ]
    assert ex.plans_lr_choices(whole) == {("forced", "ldc"): 3e-3}
    assert ex.plans_lr_choices(whole[:3]) == {}


def test_an_intention_search_ranks_by_success_at_the_deadline_not_at_the_limit():
    # every rate solves the task at the training time limit; only the deadline tells them apart
    runs = [
        _record("intention", "ic", 1e-3, 0, 1.0, 500_000, deadline=0.48),
        _record("intention", "ic", 1e-3, 1, 1.0, 500_000, deadline=0.47),
        _record("intention", "ic", 3e-3, 0, 1.0, 300_000, deadline=0.41),
        _record("intention", "ic", 3e-3, 1, 1.0, 300_000, deadline=0.40),
    ]
    # by the limit it is a tie the faster 3e-3 would win; the deadline picks 1e-3
    assert ex.plans_lr_choices(runs) == {("intention", "ic"): 1e-3}


def test_the_sweep_trains_the_arms_whose_search_is_done(monkeypatch):
    # patched where it is defined: the sweep (plans_registry.plans_runs) reads it from there
    monkeypatch.setattr(plans_registry, "plans_learning_rates", lambda: {("forced", "ldc"): 3e-3})
    runs = ex.registry(PAPER, ["plans"])
    assert {(ex.plans_arm(r), r.setting) for r in runs} == {
        ("ldc", ex.forced_setting(x)) for x in ex.PLANS_FORCED
    }
    assert all(r.lr == 3e-3 for r in runs) and len(runs) == 5 * len(ex.PLANS_FORCED)
    quick = ex.registry(QUICK, ["plans"])
    assert [(r.setting, r.seed) for r in quick] == [(ex.forced_setting(3), 0)]


def test_the_controls_keep_every_seed_s_weights_so_any_cell_can_be_re_evaluated():
    for name in ("control", "control_long"):
        runs = ex.registry(PAPER, [name])
        assert sorted({s.seed for s in runs}) == list(range(PAPER.seeds))
        assert all(ex.keeps_checkpoint(s) for s in runs), name
    ic_st = [
        s
        for s in ex.registry(PAPER, ["control_long"])
        if s.model == "ic" and dict(s.settings).get("channel") == "straight-through"
    ]
    assert len(ic_st) == PAPER.seeds and ic_st[0].message_count == 8  # LDC's 8 bits a step
    # the baseline's runs still keep seed 0's weights only (the default rule)
    kept = [s.seed for s in ex.registry(PAPER, ["baseline"]) if ex.keeps_checkpoint(s)]
    assert kept and set(kept) == {0}


def test_the_rate_check_trains_each_talking_arm_at_the_rate_its_search_did_not_choose():
    paper = get_budget("paper")
    lrs = ex.plans_learning_rates()
    specs = ex.registry(paper, ["plans_rates"])
    past_smallest = {ex.forced_setting(x) for x in (4, 5, 6)} | {ex.intention_setting(6)}
    for s in specs:
        arm = ex.plans_arm(s)
        assert s.setting in past_smallest and s.env_steps == ex.plans_cap(s.setting, paper)
        assert s.lr in ex.PLANS_TUNING_LRS and s.lr != lrs[(ex.plans_task(s.setting), arm)]
    cells = {(ex.plans_arm(s), s.setting) for s in specs}
    # the main arms on every grid past the smallest of each task, the one-step plan where it
    # plays (forced 4 x 4; on the intention task it plays the smallest grid only)
    assert cells == {(a, st) for a in ("ldc", "ic") for st in past_smallest} | {
        ("ic-h1", ex.forced_setting(4))
    }
    assert len(specs) == 5 * len(cells)
    # the same cell at its chosen rate is the main sweep's run, under another id
    main = {s.run_id for s in ex.registry(paper, ["plans"])}
    assert not main & {s.run_id for s in specs}
    assert ex.registry(get_budget("quick"), ["plans_rates"]) == []
