"""The registry of the paper's experiments, as data.

Each experiment is an :class:`Experiment` record: the run specs it trains at a budget (one
:class:`RunSpec` per model x setting x scheme x seed), the evaluations each run needs, which
runs keep their weights, and the table names ``reproduce --only`` accepts for it. The runner
(:mod:`plancomm.sweep`) reads the record and never asks which experiment it runs.

A run and the grids are defined in :mod:`plancomm.runspec`, Table 5's rows in
:mod:`plancomm.table5_registry` and the plans sweep in :mod:`plancomm.plans_registry`; their
names are re-exported here (the ``import NAME as NAME`` lines), so ``plancomm.experiments.NAME``
reads every name of the registry.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

from .budgets import Budget
from .names import SCHEMES, talks
from .plans_registry import BUDGET_PAPER as BUDGET_PAPER
from .plans_registry import PLANS_ARMS as PLANS_ARMS
from .plans_registry import PLANS_BITS as PLANS_BITS
from .plans_registry import PLANS_CONDITIONS as PLANS_CONDITIONS
from .plans_registry import PLANS_EXTRA_ARMS as PLANS_EXTRA_ARMS
from .plans_registry import PLANS_MAIN_ARMS as PLANS_MAIN_ARMS
from .plans_registry import PLANS_RECORD, plans_rate_runs, plans_runs, plans_tuning_runs
from .plans_registry import PLANS_SOLVED as PLANS_SOLVED
from .plans_registry import PLANS_TUNING_LRS as PLANS_TUNING_LRS
from .plans_registry import PLANS_TUNING_SEEDS as PLANS_TUNING_SEEDS
from .plans_registry import plans_arm as plans_arm
from .plans_registry import plans_cap as plans_cap
from .plans_registry import plans_learning_rates as plans_learning_rates
from .plans_registry import plans_lr_choices as plans_lr_choices
from .plans_registry import plans_pending as plans_pending
from .plans_registry import plans_settings as plans_settings
from .plans_registry import plans_spec as plans_spec
from .plans_registry import plans_task as plans_task
from .runspec import PLANS_FORCED as PLANS_FORCED
from .runspec import PLANS_INTENTION as PLANS_INTENTION
from .runspec import SETTINGS, RunSpec, spec
from .runspec import forced_setting as forced_setting
from .runspec import intention_deadline as intention_deadline
from .runspec import intention_setting as intention_setting
from .table5_registry import CURRICULUM as CURRICULUM
from .table5_registry import RANDOM_EPISODES as RANDOM_EPISODES
from .table5_registry import (
    TABLE5_MODELS,
    TABLE5_SETTINGS,
    table5_3m_runs,
    table5_keeps,
    table5_runs,
)
from .table5_registry import TABLE5_ROWS as TABLE5_ROWS
from .table5_registry import Table5Row as Table5Row
from .table5_registry import scripted_reference_table as scripted_reference_table
from .table5_registry import table5_condition as table5_condition
from .table5_registry import table5_row_name as table5_row_name
from .table5_registry import table5_row_of as table5_row_of

#: Table 6's grid: symbols per token K (message range 0..K-1) x tokens per step M.
CAPACITY_RANGES = (2, 3, 5, 10, 100)
CAPACITY_COUNTS = (1, 2, 4, 10)
#: A learning-rate comparison for Table 5's episode scheme, the same for every model (one seed,
#: 10 x 10, the paper budget's length): the paper's lr_0 = 1e-3 beside the scheme's 3e-3
#: (Table 5's seed 0).
TUNING_LRS: dict[str, tuple[float, ...]] = {"episode": (1e-3,)}
#: The capacity sweep runs under the rolling scheme only: 20 message spaces x seeds is the
#: largest sweep of the book, and the episode scheme does not train even the 1-bit model
#: within the sweep's budget (book chapter 04 shows the measurement behind this choice).
TABLE6_SCHEMES = ("rolling",)
#: (mode, ablation) pairs evaluated for every run: a silent team needs only the plain modes.
PLAIN_CONDITIONS = (("sampled", "none"), ("greedy", "none"))
#: ... a talking team of Tables 3-4 also every ablation.
EVAL_CONDITIONS = (
    ("sampled", "none"),
    ("greedy", "none"),
    ("sampled", "zero"),
    ("greedy", "zero"),
    ("sampled", "one"),
    ("sampled", "shuffle"),
    ("sampled", "random"),
)
#: The shorter list of the 3M-step Table 5 runs and the tuning runs: the plain modes and
#: the shuffle ablation, which asks whether the messages carry anything about *this* episode.
TABLE5_3M_CONDITIONS = (
    ("sampled", "none"),
    ("greedy", "none"),
    ("sampled", "shuffle"),
    ("greedy", "shuffle"),
)
#: Table 5's evaluations: the plain modes, greedy actions with sampled messages (a greedy
#: message is constant and cannot test what messages do), and the two ablations (another
#: episode's messages, all-zero messages) under sampled and greedy-action evaluation.
TABLE5_CONDITIONS = (
    ("sampled", "none"),
    ("greedy", "none"),
    ("greedy-actions", "none"),
    ("sampled", "shuffle"),
    ("greedy-actions", "shuffle"),
    ("sampled", "zero"),
    ("greedy-actions", "zero"),
)


@dataclass(frozen=True)
class Experiment:
    """One experiment of the registry, as data: what it trains and how the runner treats it."""

    name: str
    """The folder under the results root and the key of :data:`EXPERIMENTS`."""
    summary: str
    """What it measures, in a line."""
    runs: Callable[[Budget, int], list[RunSpec]]
    """Its run specs at a budget with a number of seeds."""
    conditions: tuple[tuple[str, str], ...] = EVAL_CONDITIONS
    """(mode, ablation) evaluations of a talking run (a silent one gets the plain modes)."""
    keep_checkpoint: Callable[[RunSpec], bool] = lambda s: s.seed == 0
    """Which runs keep their weights (the rest keep curves and evaluations only, so the
    committed results stay small)."""
    evaluate_untrained: bool = False
    """Also evaluate the untrained policy (greedy): Table 6's "> 1%" criterion needs it."""
    tables: tuple[str, ...] = ()
    """Names ``reproduce --only`` accepts for it (the paper's tables it feeds)."""
    scripted_references: bool = False
    """Whether its summary needs the scripted floor and ceiling (Table 5's settings)."""
    solve_target: Callable[[RunSpec], float] | None = None
    """Greedy success that counts as solved for a run: its runs check greedy success as they
    train (:class:`plancomm.solve.SolveWatch`) and record the steps it took; None: no checks."""
    stop_when_solved: Callable[[RunSpec], float | None] = lambda s: None
    """For a checked run, stop at this multiple of its solving step (None: train to the cap)."""
    channel_measures: bool = False
    """Whether a talking run also records what its messages are (saturation, the speakers'
    information, listening: :func:`plancomm.analysis.protocol.channel_measures`)."""
    deadline: Callable[[RunSpec], int | None] = lambda s: None
    """A shorter time limit a run is also evaluated at (greedy, sampled, and greedy with another
    episode's messages), beside its training limit; None: none."""


def _simple(name: str, model: str, settings: tuple[str, ...]):
    def runs(budget: Budget, seeds: int) -> list[RunSpec]:
        steps = budget.train_env_steps(6)
        return [
            spec(name, model, setting, scheme, seed, steps)
            for scheme in SCHEMES
            for seed in range(seeds)
            for setting in settings
        ]

    return runs


def _table6(budget: Budget, seeds: int) -> list[RunSpec]:
    return [
        spec("table6", "ldc", "6x6 FO", scheme, seed, budget.capacity_env_steps, (k, m))
        for scheme in TABLE6_SCHEMES
        for seed in range(seeds)
        for k in CAPACITY_RANGES
        for m in CAPACITY_COUNTS
    ]


def _tuning(budget: Budget, seeds: int) -> list[RunSpec]:
    steps = budget.train_env_steps(SETTINGS[TABLE5_SETTINGS[0]]["grid_size"])
    return [
        spec("tuning", model, TABLE5_SETTINGS[0], scheme, 0, steps, lr=lr)
        for scheme, lrs in TUNING_LRS.items()
        for lr in lrs
        for model in TABLE5_MODELS
    ]


#: The time-limit study: no-comm on 10 x 10 vision 2 under the rolling scheme, each of the two
#: corrections of the learner on and off (a 2 x 2 table, the budget's seeds per cell).
TIMELIMIT_CELLS = tuple(
    (("bootstrap_truncation", boot), ("lr_schedule", schedule))
    for boot in (False, True)
    for schedule in ("linear", "constant")
)


def _timelimits(budget: Budget, seeds: int) -> list[RunSpec]:
    setting = TABLE5_SETTINGS[0]
    steps = budget.train_env_steps(SETTINGS[setting]["grid_size"])
    return [
        spec("timelimits", "nocomm", setting, "rolling", seed, steps, settings=cell)
        for cell in TIMELIMIT_CELLS
        for seed in range(seeds)
    ]


#: The positive control, where no message means no success: every model at equal bandwidth
#: (2 tokens of 6 symbols, about 5.2 bits a step) under the corrected (rolling) learner, and
#: DIAL's differentiable channel (8 bits) as the upper reference.
CONTROL_SETTINGS = ("6x6 FO forced", "10x10 PO vision 2 forced")
CONTROL_SPACE = (6, 2)
CONTROL_ARMS: tuple[tuple[str, tuple[int, int] | None, tuple[tuple[str, object], ...]], ...] = (
    ("nocomm", None, ()),
    ("ldc", CONTROL_SPACE, ()),
    ("ic", CONTROL_SPACE, ()),
    ("ldc", (2, 8), (("channel", "dial"),)),
)
#: The control's evaluations: the plain modes, greedy actions with sampled messages, and the
#: ablations that ask whether the receiver uses *this* episode's messages.
CONTROL_CONDITIONS = (
    ("sampled", "none"),
    ("greedy", "none"),
    ("greedy-actions", "none"),
    ("sampled", "shuffle"),
    ("greedy-actions", "shuffle"),
    ("sampled", "zero"),
)


def _control(budget: Budget, seeds: int) -> list[RunSpec]:
    return [
        spec(
            "control",
            model,
            setting,
            "rolling",
            seed,
            budget.train_env_steps(SETTINGS[setting]["grid_size"]),
            space,
            settings=extra,
        )
        for setting in CONTROL_SETTINGS
        for model, space, extra in CONTROL_ARMS
        for seed in range(seeds)
    ]


#: The control again at the long runs' length (``Budget.long_env_steps``), on 6 x 6: at the
#: paper budget's 3M steps even the DIAL reference has not taken off. No-comm and LDC's arms
#: of the control, DIAL without its channel noise (sigma = 0: soft bits sigmoid(l) while
#: training, discrete ones evaluated) for LDC and Intention Communication alike (8 bits), and
#: the straight-through discrete channel for both: Intention Communication's bits at LDC's
#: bandwidth (8 bits, its arm last: a 12M-step run of it is about 20 CPU-minutes).
CONTROL_LONG_ARMS = (
    *(a for a in CONTROL_ARMS if a[0] == "ldc"),
    ("ldc", (2, 8), (("channel", "dial"), ("channel_noise", 0.0))),
    ("nocomm", None, ()),
    ("ic", (2, 8), (("channel", "dial"), ("channel_noise", 0.0))),
    ("ldc", (2, 8), (("channel", "straight-through"),)),
    ("ic", (2, 8), (("channel", "straight-through"),)),
)


def _control_long(budget: Budget, seeds: int) -> list[RunSpec]:
    return [
        spec(
            "control_long",
            model,
            CONTROL_SETTINGS[0],
            "rolling",
            seed,
            budget.long_env_steps,
            space,
            settings=extra,
        )
        for model, space, extra in CONTROL_LONG_ARMS
        for seed in range(seeds)
    ]


# region: registry
EXPERIMENTS: dict[str, Experiment] = {
    e.name: e
    for e in (
        Experiment(
            "baseline",
            "no-communication baseline of the 6 x 6 chapters",
            _simple("baseline", "nocomm", ("6x6 FO", "6x6 PO vision 3")),
            tables=("baseline",),
        ),
        Experiment(
            "table3",
            "LDC on 6 x 6 fully observable: Tables 1-3",
            _simple("table3", "ldc", ("6x6 FO",)),
            keep_checkpoint=lambda s: True,
            tables=("table1", "table2", "table3"),
        ),
        Experiment(
            "table4",
            "LDC on 6 x 6 vision 3: Table 4",
            _simple("table4", "ldc", ("6x6 PO vision 3",)),
            keep_checkpoint=lambda s: True,
            tables=("table4",),
        ),
        Experiment(
            "table5",
            "the scaling showdown: every model on 10 x 10 and 15 x 15, at a "
            "length chosen for the curves to flatten, with the forced, fixed-order, curriculum "
            "and paper-learner rows",
            table5_runs,
            TABLE5_CONDITIONS,
            keep_checkpoint=table5_keeps,
            tables=("table5",),
            scripted_references=True,
        ),
        Experiment(
            "table5_3M",
            "Table 5 at the paper budget's 3M steps with the paper's literal learner (the episode scheme)",
            table5_3m_runs,
            TABLE5_3M_CONDITIONS,
            tables=("table5_3M",),
            scripted_references=True,
        ),
        Experiment(
            "table6",
            "LDC's message capacity: 20 message spaces",
            _table6,
            PLAIN_CONDITIONS,
            evaluate_untrained=True,
            tables=("table6",),
        ),
        Experiment(
            "tuning",
            "the paper's lr beside the episode scheme's, on Table 5's grids",
            _tuning,
            TABLE5_3M_CONDITIONS,
            keep_checkpoint=lambda s: False,
            tables=("tuning",),
        ),
        Experiment(
            "timelimits",
            "time-outs bootstrapped or not x lr decayed or constant",
            _timelimits,
            PLAIN_CONDITIONS,
            keep_checkpoint=lambda s: False,
            tables=("timelimits",),
        ),
        Experiment(
            "control",
            "the positive control: forced communication, every model",
            _control,
            CONTROL_CONDITIONS,
            keep_checkpoint=lambda s: True,
            channel_measures=True,
            tables=("control",),
        ),
        Experiment(
            "control_long",
            "the positive control at the long runs' length (6 x 6)",
            _control_long,
            CONTROL_CONDITIONS,
            keep_checkpoint=lambda s: True,
            channel_measures=True,
            tables=("control_long",),
        ),
        Experiment(
            "plans_tuning",
            "plans versus percepts: the learning-rate search, every arm "
            "on the smallest grid of each task",
            plans_tuning_runs,
            tables=("plans_tuning",),
            **PLANS_RECORD,
        ),
        Experiment(
            "plans",
            "plans versus percepts: every arm on the forced and intention tasks as the grid grows",
            plans_runs,
            tables=("plans",),
            **PLANS_RECORD,
        ),
        Experiment(
            "plans_rates",
            "plans versus percepts: each straight-through talking arm on every grid of each task "
            "past the smallest at the rate its search did not choose",
            plans_rate_runs,
            tables=("plans_rates",),
            **PLANS_RECORD,
        ),
    )
}
# endregion
#: What ``reproduce --only`` accepts, and the experiment behind each name.
TABLE_EXPERIMENTS = {t: e.name for e in EXPERIMENTS.values() for t in e.tables}


def experiments_for(names: Iterable[str]) -> list[str]:
    """The experiments behind table names such as ``table1`` or ``table5`` (ValueError for an
    unknown name, listing the known ones), in registry order."""
    names = list(names)
    unknown = [n for n in names if n not in TABLE_EXPERIMENTS and n not in EXPERIMENTS]
    if unknown:
        raise ValueError(f"unknown tables {unknown}: choose from {', '.join(TABLE_EXPERIMENTS)}")
    chosen = {TABLE_EXPERIMENTS.get(n, n) for n in names}
    return [e for e in EXPERIMENTS if e in chosen]


def registry(budget: Budget, only: Iterable[str] | None = None, seeds: int | None = None):
    """Every run of the experiments named in ``only`` (default all) at ``budget``; table
    names (``table1`` ... ``table6``) are accepted too."""
    chosen = experiments_for(only) if only is not None else list(EXPERIMENTS)
    n_seeds = budget.seeds if seeds is None else seeds
    if n_seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {n_seeds}")
    return [s for name in chosen for s in EXPERIMENTS[name].runs(budget, n_seeds)]


def records_channel(experiment: str, model: str) -> bool:
    """Whether a run of ``model`` in ``experiment`` records its channel's measures: a talking
    model in an experiment with ``channel_measures``."""
    e = EXPERIMENTS.get(experiment)
    return e is not None and e.channel_measures and talks(model)


def keeps_checkpoint(spec: RunSpec) -> bool:
    """Whether ``spec``'s run keeps its weights (its experiment's rule)."""
    return EXPERIMENTS[spec.experiment].keep_checkpoint(spec)
