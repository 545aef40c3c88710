"""The registry of the paper's experiments, as data.

Each experiment is an :class:`Experiment` record: the run specs it trains at a budget (one
:class:`RunSpec` per model x setting x scheme x seed), the evaluations each run needs, which
runs keep their weights, and the table names ``reproduce --only`` accepts for it. The runner
(:mod:`plancomm.sweep`) reads the record and never asks which experiment it runs.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import NamedTuple

from .budgets import BUDGETS, Budget
from .names import MESSAGE_SPACE, MODELS, SCHEMES

BUDGET_PAPER = BUDGETS["paper"]
#: The grids of the paper's experiments.
SETTINGS: dict[str, dict] = {
    "6x6 FO": {"grid_size": 6, "vision_range": None},
    "6x6 PO vision 3": {"grid_size": 6, "vision_range": 3},
    "10x10 PO vision 2": {"grid_size": 10, "vision_range": 2},
    "15x15 PO vision 2": {"grid_size": 15, "vision_range": 2},
    # the positive control: goal i belongs to agent i and each sees only its teammate's goal
    "6x6 FO forced": {"grid_size": 6, "vision_range": None, "forced_communication": True},
    "10x10 PO vision 2 forced": {"grid_size": 10, "vision_range": 2, "forced_communication": True},
}
#: Table 6's grid: symbols per token K (message range 0..K-1) x tokens per step M.
CAPACITY_RANGES = (2, 3, 5, 10, 100)
CAPACITY_COUNTS = (1, 2, 4, 10)
#: A learning-rate comparison for Table 5's episode scheme, the same for every model (one seed,
#: 10 x 10, the paper budget's length): the paper's lr_0 = 1e-3 beside the scheme's 3e-3
#: (Table 5's seed 0).
TUNING_LRS: dict[str, tuple[float, ...]] = {"episode": (1e-3,)}
#: Table 5, the scaling showdown: every model on both partially observable large grids.
TABLE5_MODELS = MODELS
TABLE5_SETTINGS = ("10x10 PO vision 2", "15x15 PO vision 2")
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


class Table5Row(NamedTuple):
    """One row of Table 5: the runs of every model in ``models`` on ``setting`` under
    ``scheme``, with the goal order shuffled or not, from scratch (``source`` None) or
    warm-started from the same model and seed's run on ``source`` (a curriculum)."""

    setting: str
    scheme: str
    shuffle: bool
    source: str | None
    models: tuple[str, ...]

    @property
    def name(self) -> str:
        """The row in words, e.g. ``10 x 10: goal order fixed``."""
        return table5_row_name(self.setting, self.scheme, self.shuffle, self.source)

    @property
    def condition(self) -> str:
        """How :func:`plancomm.report.extra_rows` names the row's cells."""
        return table5_condition(self.shuffle, self.source is not None)

    @property
    def paper_grid(self) -> str | None:
        """The paper's grid this row is compared with: its setting when the paper reported
        it and the row differs from the paper's cells only by the scheme; else None."""
        same = self.setting in TABLE5_SETTINGS and self.shuffle and self.source is None
        return self.setting if same else None

    @property
    def is_paper_cell(self) -> bool:
        """The paper's cells: its grids, from scratch, goal order shuffled, rolling scheme."""
        return self.paper_grid is not None and self.scheme == "rolling"

    def holds(self, spec: RunSpec | dict) -> bool:
        """Whether a run (a :class:`RunSpec` or the ``spec`` dict of a result) is in the row."""
        sp = spec if isinstance(spec, dict) else dataclasses.asdict(spec)
        return (
            sp["experiment"] == "table5"
            and sp["model"] in self.models
            and (sp["setting"], sp["scheme"], sp.get("shuffle_goals", True))
            == (self.setting, self.scheme, self.shuffle)
            and (sp.get("warm_start") is None) == (self.source is None)
        )


#: Table 5's rows, the paper's cells and the rows beyond them, in the order the sweep trains
#: them (the paper's 10 x 10 cell first). The paper's cells are the rolling rows of both grids from scratch;
#: the ``episode`` row is the paper's literal learner at the same length; the curriculum row
#: starts every model's 15 x 15 run from its own 10 x 10 weights; the forced row is the
#: variant where a message is the only way to learn the goal (each model with its Table 5
#: message space); the fixed-order row turns the goal shuffle off (agent i may then take goal
#: i by convention).
TABLE5_ROWS: tuple[Table5Row, ...] = (
    Table5Row("10x10 PO vision 2", "rolling", True, None, MODELS),
    Table5Row("15x15 PO vision 2", "rolling", True, None, MODELS),
    Table5Row("10x10 PO vision 2 forced", "rolling", True, None, MODELS),
    Table5Row("15x15 PO vision 2", "rolling", True, "10x10 PO vision 2", MODELS),
    Table5Row("10x10 PO vision 2", "rolling", False, None, ("nocomm", "ic")),
    Table5Row("10x10 PO vision 2", "episode", True, None, MODELS),
)
#: The curriculum's name in tables and prose.
CURRICULUM = "warm start from the model's own 10 x 10 run"


def table5_row_name(setting: str, scheme: str, shuffle: bool, source: str | None) -> str:
    """A row of :data:`TABLE5_ROWS` in words, e.g. ``10 x 10: goal order fixed``."""
    grid = setting.split(" ")[0].replace("x", " x ")
    if setting.endswith("forced"):
        what = "forced communication"
    elif source is not None:
        what = f"curriculum ({CURRICULUM})"
    elif not shuffle:
        what = "goal order fixed"
    elif scheme == "episode":
        what = "the paper's learner (episode scheme)"
    else:
        what = "the paper's cell"
    return f"{grid}: {what}"


def table5_condition(shuffle: bool, warm: bool) -> str:
    """The condition a Table 5 cell beyond the paper's is named by in the summary's extras."""
    order = "goal order shuffled" if shuffle else "goal order fixed"
    return f"{order}, {CURRICULUM}" if warm else order


def table5_row_of(spec: RunSpec | dict) -> Table5Row:
    """The row of :data:`TABLE5_ROWS` a Table 5 run belongs to (ValueError if none)."""
    for row in TABLE5_ROWS:
        if row.holds(spec):
            return row
    sp = spec if isinstance(spec, dict) else dataclasses.asdict(spec)
    raise ValueError(
        f"run {sp.get('experiment')}/{sp.get('model')} on {sp.get('setting')!r} "
        f"({sp.get('scheme')}) is in no row of Table 5; its rows: "
        + "; ".join(r.name for r in TABLE5_ROWS)
    )


@dataclass(frozen=True)
class RunSpec:
    """One training run of the registry."""

    experiment: str
    model: str
    setting: str
    scheme: str
    seed: int
    env_steps: int
    message_range: int | None = None
    """K; None for a model that does not talk."""
    message_count: int | None = None
    """M; None for a model that does not talk."""
    shuffle_goals: bool = True
    lr: float | None = None
    """None: the scheme's learning rate (``config.SCHEME_SETTINGS``); set by the tuning sweep."""
    settings: tuple[tuple[str, object], ...] = ()
    """Any other :class:`~plancomm.config.Config` fields this run sets, as (name, value) pairs
    (e.g. the time-limit study's ``("bootstrap_truncation", False)``)."""
    warm_start: str | None = None
    """The run id of a finished run (same model) whose trained weights this run starts from
    instead of a fresh initialisation (a curriculum); None: from scratch."""

    def __post_init__(self) -> None:
        # JSON gives lists back: store pairs as tuples, so a reloaded spec equals the registry's
        object.__setattr__(self, "settings", tuple((str(k), v) for k, v in self.settings))

    @property
    def run_id(self) -> str:
        """A folder name unique to the run, e.g. ``table3/ldc_6x6-FO_rolling_K2M1/seed0``."""
        setting = self.setting.replace(" ", "-")
        msg = "" if self.message_range is None else f"_K{self.message_range}M{self.message_count}"
        order = "" if self.shuffle_goals else "_fixed-order"
        lr = "" if self.lr is None else f"_lr{self.lr:g}"
        extra = "".join(
            f"_{k}={v:g}" if isinstance(v, float) else f"_{k}={v}" for k, v in self.settings
        )
        warm = (
            ""
            if self.warm_start is None
            else "_warm-" + self.warm_start.split("/")[1].split("_")[1]
        )  # the source run's setting (the same model, scheme and seed)
        name = f"{self.model}_{setting}_{self.scheme}{msg}{order}{lr}{extra}{warm}"
        return f"{self.experiment}/{name}/seed{self.seed}"

    def config(self, budget: Budget, device: str = "cpu"):
        """The training :class:`~plancomm.config.Config` of this run (on ``device``)."""
        from .config import Config

        return Config(
            model=self.model,
            scheme=self.scheme,
            total_env_steps=self.env_steps,
            message_range=self.message_range,
            message_count=self.message_count,
            seed=self.seed,
            shuffle_goals=self.shuffle_goals,
            lr=self.lr,
            eval_episodes=budget.agent_eval_episodes,
            device=device,
            **SETTINGS[self.setting],
            **dict(self.settings),
        )


def spec(
    experiment: str,
    model: str,
    setting: str,
    scheme: str,
    seed: int,
    steps: int,
    space: tuple[int, int] | None = None,
    **kw,
) -> RunSpec:
    """A :class:`RunSpec` with the model's default message space unless ``space`` is given."""
    k, m = space or MESSAGE_SPACE[model] or (None, None)
    return RunSpec(experiment, model, setting, scheme, seed, steps, k, m, **kw)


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


def _table5(budget: Budget, seeds: int) -> list[RunSpec]:
    steps = budget.table5_env_steps
    runs = []
    for setting, scheme, shuffle, source, models in TABLE5_ROWS:
        for seed in range(seeds):
            for model in models:
                warm = None
                if source is not None:
                    warm = spec(
                        "table5", model, source, scheme, seed, steps, shuffle_goals=shuffle
                    ).run_id
                runs.append(
                    spec(
                        "table5",
                        model,
                        setting,
                        scheme,
                        seed,
                        steps,
                        shuffle_goals=shuffle,
                        warm_start=warm,
                    )
                )
    return runs


def _table5_keeps(s: RunSpec) -> bool:
    """Table 5 keeps seed 0's weights and those of every run a curriculum starts from."""
    sources = {row[3] for row in TABLE5_ROWS if row[3] is not None}
    return s.seed == 0 or (
        s.warm_start is None and s.setting in sources and s.scheme == "rolling" and s.shuffle_goals
    )


def _table5_3m(budget: Budget, seeds: int) -> list[RunSpec]:
    return [
        spec(
            "table5_3M",
            model,
            setting,
            "episode",
            seed,
            budget.train_env_steps(SETTINGS[setting]["grid_size"]),
        )
        for seed in range(seeds)
        for setting in TABLE5_SETTINGS
        for model in TABLE5_MODELS
    ]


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
#: the straight-through discrete channel for LDC. Intention Communication's discrete 2 x 6 arm
#: and its straight-through arm are not among these yet (a 12M-step run of it is about 20
#: CPU-minutes).
CONTROL_LONG_ARMS = (
    *(a for a in CONTROL_ARMS if a[0] == "ldc"),
    ("ldc", (2, 8), (("channel", "dial"), ("channel_noise", 0.0))),
    ("nocomm", None, ()),
    ("ic", (2, 8), (("channel", "dial"), ("channel_noise", 0.0))),
    ("ldc", (2, 8), (("channel", "straight-through"),)),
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


#: Plans versus percepts: two tasks where talking pays, on grids of growing size. ``forced``:
#: goal i is agent i's and each sees only its teammate's goal, so the helpful message is a
#: percept; the time limit, 10 (X - 1) steps, is five times the longest shortest path.
#: ``intention``: both goals seen at any distance, the teammate never (vision 0), so the helpful
#: message is an intention (which goal I take). It trains with a time limit of 4X steps and is
#: judged at a deadline of X - 1 steps (:func:`intention_deadline`), where the choice of
#: assignment decides success most often: trained under that deadline itself, the random
#: policy succeeds in 1.3% of the 4 x 4 episodes and neither no-comm (1M steps) nor Intention
#: Communication (3M) learned anything (the scripted teams' margins: tests/test_intention_task).
PLANS_FORCED = {3: 2_000_000, 4: 5_000_000, 5: 8_000_000, 6: 12_000_000}
PLANS_INTENTION = {4: 3_000_000, 6: 5_000_000}


def forced_setting(x: int) -> str:
    """The forced task's setting on an ``x`` by ``x`` grid (registered in :data:`SETTINGS`)."""
    return f"{x}x{x} FO forced T{10 * (x - 1)}"


def intention_setting(x: int) -> str:
    """The intention task's setting on an ``x`` by ``x`` grid (registered in :data:`SETTINGS`)."""
    return f"{x}x{x} intention vision 0 T{4 * x}"


def intention_deadline(setting: str) -> int:
    """The deadline the intention task is judged at: ``X - 1`` steps."""
    return SETTINGS[setting]["grid_size"] - 1


for _x in PLANS_FORCED:
    SETTINGS[forced_setting(_x)] = {
        "grid_size": _x,
        "vision_range": None,
        "forced_communication": True,
        "max_cycles": 10 * (_x - 1),
    }
for _x in PLANS_INTENTION:
    SETTINGS[intention_setting(_x)] = {
        "grid_size": _x,
        "vision_range": 0,
        "goals_visible": True,
        "max_cycles": 4 * _x,
    }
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


def _plans_tuning(budget: Budget, seeds: int) -> list[RunSpec]:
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


def _plans(budget: Budget, seeds: int) -> list[RunSpec]:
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


def _plans_deadline(s: RunSpec) -> int | None:
    """The intention task's runs are also judged at their deadline (X - 1 steps)."""
    return intention_deadline(s.setting) if plans_task(s.setting) == "intention" else None


def plans_lr_choices(records: list) -> dict[tuple[str, str], float]:
    """The learning rate of each (task, arm) that the tuning sweep's finished runs (their
    ``result.json`` records) choose by :func:`plancomm.judgement.pick_learning_rate`: final
    greedy success, then steps to solve (a run that never solved counts its cap). A (task,
    arm) whose search is not complete (every rate, every seed) has no choice yet."""
    from .judgement import pick_learning_rate

    trials: dict[tuple[str, str], list[tuple[float, float, float]]] = {}
    for r in records:
        sp = r.spec
        if sp.experiment != "plans_tuning":
            continue
        steps = r.solve["solve_env_steps"]
        trial = (sp.lr, r.success("greedy"), sp.env_steps if steps is None else steps)
        trials.setdefault((plans_task(sp.setting), plans_arm(sp)), []).append(trial)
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
_PLANS_RECORD = {
    "conditions": PLANS_CONDITIONS,
    "keep_checkpoint": lambda s: True,
    "solve_target": lambda s: PLANS_SOLVED,
    "stop_when_solved": lambda s: 1.5 if plans_task(s.setting) == "forced" else None,
    "channel_measures": True,
    "deadline": _plans_deadline,
}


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
            "length where the curves flatten, with the forced, fixed-order, curriculum "
            "and paper-learner rows",
            _table5,
            TABLE5_CONDITIONS,
            keep_checkpoint=_table5_keeps,
            tables=("table5",),
            scripted_references=True,
        ),
        Experiment(
            "table5_3M",
            "Table 5 at the paper budget's 3M steps with the paper's literal learner (the episode scheme)",
            _table5_3m,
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
            tables=("control",),
        ),
        Experiment(
            "control_long",
            "the positive control at the long runs' length (6 x 6)",
            _control_long,
            CONTROL_CONDITIONS,
            tables=("control_long",),
        ),
        Experiment(
            "plans_tuning",
            "plans versus percepts: the learning-rate search, every arm "
            "on the smallest grid of each task",
            _plans_tuning,
            tables=("plans_tuning",),
            **_PLANS_RECORD,
        ),
        Experiment(
            "plans",
            "plans versus percepts: every arm on the forced and intention tasks as the grid grows",
            _plans,
            tables=("plans",),
            **_PLANS_RECORD,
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


def keeps_checkpoint(spec: RunSpec) -> bool:
    """Whether ``spec``'s run keeps its weights (its experiment's rule)."""
    return EXPERIMENTS[spec.experiment].keep_checkpoint(spec)


#: Episodes of the random policy's reference level on each grid (at least; a larger
#: ``eval_episodes`` wins): its success there is a few percent or less, and the took-off rule
#: (:func:`plancomm.report.took_off`) compares trained cells with it to a point or two.
RANDOM_EPISODES = 8192


def scripted_reference_table(budget: Budget, seed: int = 0) -> dict[str, dict]:
    """Table 5's floor and ceiling on both large grids: the random policy (the level a trained
    cell must leave, ``max(budget.eval_episodes, RANDOM_EPISODES)`` episodes), the scripted
    no-communication and perfect-communication policies and the all-seeing oracle
    (``budget.eval_episodes`` each)."""
    from .env.core import GridConfig
    from .scripted import random_reference, scripted_references

    table = {}
    for setting in TABLE5_SETTINGS:
        config = GridConfig(**SETTINGS[setting])
        table[setting] = {
            "random": random_reference(config, max(budget.eval_episodes, RANDOM_EPISODES), seed),
            **scripted_references(config, budget.eval_episodes, seed),
        }
    return table
