"""The plans-versus-percepts sweep as data: its arms, which settings of its two tasks (forced and
intention) it trains at a budget and for how long, its runs, and the learning rate each (task,
arm) takes from the committed search.

:mod:`plancomm.experiments` registers these runs as its ``plans_tuning`` and ``plans``
experiments (and re-exports every name here); the tasks' grids are registered with the others in
:mod:`plancomm.runspec`.
"""

from __future__ import annotations

from .budgets import BUDGETS, Budget
from .runspec import (
    PLANS_FORCED,
    PLANS_INTENTION,
    SETTINGS,
    RunSpec,
    forced_setting,
    intention_deadline,
    intention_setting,
    spec,
)

BUDGET_PAPER = BUDGETS["paper"]

#: Bits per step of every talking arm: a goal cell of the largest grid (6 x 6) takes 5.2.
PLANS_BITS = 6
_ST = (("channel", "straight-through"),)
#: The arms: (model, message space, settings). Every talking arm sends discrete bits while it
#: trains: the straight-through channel, or DIAL with its noise (sigma = 2, Foerster et al.
#: 2016), which pushes the code to saturate; ``ic-h1`` imagines one step only (no plan).
PLANS_ARMS: dict[str, tuple[str, tuple[int, int] | None, tuple[tuple[str, object], ...]]] = {
    "nocomm": ("nocomm", None, ()),
    "ldc": ("ldc", (2, PLANS_BITS), _ST),
    "ic": ("ic", (2, PLANS_BITS), _ST),
    "ic-h1": ("ic", (2, PLANS_BITS), (*_ST, ("horizon", 1))),
    "ldc-dial": ("ldc", (2, PLANS_BITS), (("channel", "dial"),)),
    "ic-dial": ("ic", (2, PLANS_BITS), (("channel", "dial"),)),
}
#: Where each arm runs beyond the arms every grid has (nocomm, ldc, ic): the no-plan ablation
#: on the smaller grid of each task, DIAL on the forced task's 4 x 4 (the middle of its sizes).
PLANS_EXTRA_ARMS = {
    "ic-h1": (forced_setting(4), intention_setting(4)),
    "ldc-dial": (forced_setting(4),),
    "ic-dial": (forced_setting(4),),
}
PLANS_MAIN_ARMS = ("nocomm", "ldc", "ic")
#: The learning-rate search: every arm, these rates, seeds 0 and 1, on the smallest grid of
#: each task; :func:`plancomm.judgement.pick_learning_rate` chooses.
PLANS_TUNING_LRS = (1e-3, 3e-3)
PLANS_TUNING_SEEDS = 2
#: Greedy success (at the training time limit) that counts as solved; a forced run stops at 1.5
#: times the step it first got there (an intention run trains to its cap: a team can keep
#: learning the shorter assignment after it succeeds).
PLANS_SOLVED = 0.9
#: The conditions of every plans run: the plain modes, greedy actions with sampled messages,
#: and another episode's messages under each.
PLANS_CONDITIONS = (
    ("sampled", "none"),
    ("greedy", "none"),
    ("greedy-actions", "none"),
    ("sampled", "shuffle"),
    ("greedy", "shuffle"),
    ("greedy-actions", "shuffle"),
)


def plans_task(setting: str) -> str:
    """``forced`` or ``intention``: the task of a plans setting (ValueError for another)."""
    cfg = SETTINGS[setting]
    if cfg.get("forced_communication"):
        return "forced"
    if cfg.get("goals_visible"):
        return "intention"
    raise ValueError(f"{setting!r} is not a setting of the plans sweep")


def plans_settings(budget: Budget) -> list[str]:
    """The sweep's settings at ``budget``: every grid at ``paper``, the smallest of each task
    below it."""
    forced, intention = sorted(PLANS_FORCED), sorted(PLANS_INTENTION)
    if budget.name != "paper":
        forced, intention = forced[:1], intention[:1]
    return [forced_setting(x) for x in forced] + [intention_setting(x) for x in intention]


def plans_cap(setting: str, budget: Budget) -> int:
    """The step cap of a plans setting at ``budget``."""
    x = SETTINGS[setting]["grid_size"]
    caps = PLANS_FORCED if plans_task(setting) == "forced" else PLANS_INTENTION
    return max(int(caps[x] * budget.plans_scale), 1_000)


def plans_spec(
    experiment: str, arm: str, setting: str, seed: int, budget: Budget, lr: float
) -> RunSpec:
    """One plans run: ``arm`` on ``setting`` with learning rate ``lr``."""
    model, space, extra = PLANS_ARMS[arm]
    return spec(
        experiment,
        model,
        setting,
        "rolling",
        seed,
        plans_cap(setting, budget),
        space,
        lr=lr,
        settings=extra,
    )


def plans_arm(spec: RunSpec) -> str:
    """The arm of :data:`PLANS_ARMS` a plans run (its spec) belongs to."""
    for arm, (model, _, extra) in PLANS_ARMS.items():
        if model == spec.model and spec.settings == extra:
            return arm
    raise ValueError(f"run {spec.model} with settings {spec.settings} is no plans arm")


_COST_ORDER = ("ic", "ic-dial", "ic-h1", "ldc", "ldc-dial", "nocomm")  # slowest first


def _arm_tasks(arm: str) -> set[str]:
    """The tasks an arm of the sweep plays."""
    if arm in PLANS_MAIN_ARMS:
        return {"forced", "intention"}
    return {plans_task(s) for s in PLANS_EXTRA_ARMS[arm]}


def plans_tuning_runs(budget: Budget, seeds: int) -> list[RunSpec]:
    if budget.name != "paper":  # the search runs at the paper budget; others use its choice
        return []
    smallest = {
        "forced": forced_setting(min(PLANS_FORCED)),
        "intention": intention_setting(min(PLANS_INTENTION)),
    }
    return [
        plans_spec("plans_tuning", arm, setting, seed, budget, lr)
        for arm in _COST_ORDER
        for task, setting in smallest.items()
        if task in _arm_tasks(arm)
        for lr in PLANS_TUNING_LRS
        for seed in range(min(seeds, PLANS_TUNING_SEEDS))
    ]


def plans_runs(budget: Budget, seeds: int) -> list[RunSpec]:
    lrs = plans_learning_rates()
    settings = plans_settings(budget)
    if budget.name != "paper":  # one seed of each main arm on the smallest forced grid
        seeds, settings = 1, settings[:1]
    out = []
    for setting in settings:  # smallest grids first
        for arm in _COST_ORDER:
            if arm not in PLANS_MAIN_ARMS and setting not in PLANS_EXTRA_ARMS[arm]:
                continue
            key = (plans_task(setting), arm)
            if key not in lrs:  # its search is not complete: the run waits (plans_pending)
                continue
            lr = lrs[key]
            out += [plans_spec("plans", arm, setting, seed, budget, lr) for seed in range(seeds)]
    return out


#: The rate check: each straight-through talking arm on every grid of each task past the
#: smallest (where its rate was chosen) at the rate of the search that it did not choose, so
#: that a cell's result can be told from its learning rate's.
PLANS_RATE_ARMS = ("ldc", "ic", "ic-h1")


def plans_rate_settings(arm: str) -> list[str]:
    """The settings the rate check trains ``arm`` on: every grid of each task it plays past the
    smallest, forced first."""
    past = [forced_setting(x) for x in sorted(PLANS_FORCED)[1:]]
    past += [intention_setting(x) for x in sorted(PLANS_INTENTION)[1:]]
    return [s for s in past if arm in PLANS_MAIN_ARMS or s in PLANS_EXTRA_ARMS.get(arm, ())]


def plans_rate_runs(budget: Budget, seeds: int) -> list[RunSpec]:
    if budget.name != "paper":  # the check runs at the paper budget only, like the search
        return []
    lrs = plans_learning_rates()
    out = []
    for arm in PLANS_RATE_ARMS:
        for setting in plans_rate_settings(arm):
            chosen = lrs.get((plans_task(setting), arm))
            if chosen is None:  # its search is not complete: nothing to check yet
                continue
            out += [
                plans_spec("plans_rates", arm, setting, seed, budget, lr)
                for lr in PLANS_TUNING_LRS
                if lr != chosen
                for seed in range(seeds)
            ]
    return out


def _plans_deadline(s: RunSpec) -> int | None:
    """The intention task's runs are also judged at their deadline (X - 1 steps)."""
    return intention_deadline(s.setting) if plans_task(s.setting) == "intention" else None


def plans_lr_choices(records: list) -> dict[tuple[str, str], float]:
    """The learning rate of each (task, arm) that the tuning sweep's finished runs (their
    ``result.json`` records) choose by :func:`plancomm.judgement.pick_learning_rate`: final
    greedy success where the task is judged (a forced run at its time limit, an intention
    run at its deadline, where every arm is below 100%), then steps to solve (a run that never
    solved counts its cap). A (task, arm) whose search is not complete (every rate, every
    seed) has no choice yet."""
    from .judgement import pick_learning_rate

    trials: dict[tuple[str, str], list[tuple[float, float, float]]] = {}
    for r in records:
        sp = r.spec
        if sp.experiment != "plans_tuning":
            continue
        task, steps = plans_task(sp.setting), r.solve["solve_env_steps"]
        success = r.at_deadline("greedy") if task == "intention" else r.success("greedy")
        trial = (sp.lr, success, sp.env_steps if steps is None else steps)
        trials.setdefault((task, plans_arm(sp)), []).append(trial)
    complete = len(PLANS_TUNING_LRS) * PLANS_TUNING_SEEDS  # a search decides once it is whole
    return {key: pick_learning_rate(t) for key, t in sorted(trials.items()) if len(t) == complete}


def plans_pending() -> list[tuple[str, str]]:
    """The (task, arm) pairs of the plans sweep whose learning-rate search is not complete:
    their runs are not in the registry until it is."""
    lrs = plans_learning_rates()
    wanted = {
        (plans_task(st), arm)
        for st in plans_settings(BUDGET_PAPER)
        for arm in _COST_ORDER
        if arm in PLANS_MAIN_ARMS or st in PLANS_EXTRA_ARMS[arm]
    }
    return sorted(wanted - set(lrs))


def plans_learning_rates() -> dict[tuple[str, str], float]:
    """The learning rate of each (task, arm), chosen by :func:`plans_lr_choices` from the
    committed tuning runs (``data/results/paper/plans_tuning``): the search decides, nothing
    is typed in."""
    from .results import load_results, paper_results_dir

    return plans_lr_choices(load_results(paper_results_dir(), "plans_tuning"))


#: How the runner treats both plans experiments: every seed keeps its weights (a reader can
#: re-evaluate any cell), greedy success is checked as they train, a forced run stops at 1.5
#: times its solving step, talking runs record their channel, intention runs their deadline.
PLANS_RECORD = {
    "conditions": PLANS_CONDITIONS,
    "keep_checkpoint": lambda s: True,
    "solve_target": lambda s: PLANS_SOLVED,
    "stop_when_solved": lambda s: 1.5 if plans_task(s.setting) == "forced" else None,
    "channel_measures": True,
    "deadline": _plans_deadline,
}
