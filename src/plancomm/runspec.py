"""One training run as data (:class:`RunSpec`) and the grids runs train on (:data:`SETTINGS`).

The base of the registry: :mod:`plancomm.experiments`, :mod:`plancomm.table5_registry` and
:mod:`plancomm.plans_registry` build their runs from these, so none of them imports another to
know what a run is, and every grid (the plans tasks' too) is registered once this is imported.
"""

from __future__ import annotations

from dataclasses import dataclass

from .budgets import Budget
from .names import MESSAGE_SPACE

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


def grid_size(setting: str) -> int:
    """The side of a registered setting's grid, read from :data:`SETTINGS` (never its name)."""
    if setting not in SETTINGS:
        raise ValueError(f"unknown setting {setting!r}; known: {sorted(SETTINGS)}")
    return SETTINGS[setting]["grid_size"]


def grid_label(setting: str, sep: str = " x ") -> str:
    """A setting's grid in words, e.g. ``10 x 10`` (``sep`` between the sides)."""
    n = grid_size(setting)
    return f"{n}{sep}{n}"


def intention_deadline(setting: str) -> int:
    """The deadline the intention task is judged at: ``X - 1`` steps."""
    return grid_size(setting) - 1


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


def run_id_setting(run_id: str) -> str:
    """The setting, as a folder name writes it (``6x6-FO``), of a run id
    (``experiment/model_setting_scheme.../seedN``, what :attr:`RunSpec.run_id` makes)."""
    parts = run_id.split("/")
    names = parts[1].split("_") if len(parts) == 3 else []
    if len(names) < 3 or not parts[2].startswith("seed") or not parts[2][4:].isdigit():
        raise ValueError(
            f"{run_id!r} is not a run id: expected experiment/model_setting_scheme.../seedN, "
            "e.g. 'table5/ldc_6x6-FO_rolling_K2M1/seed0'"
        )
    return names[1]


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
        if self.warm_start is not None:
            run_id_setting(self.warm_start)  # a clear error now, not a wrong folder name later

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
        # the source run's setting names the curriculum (the same model, scheme and seed)
        warm = "" if self.warm_start is None else "_warm-" + run_id_setting(self.warm_start)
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
