"""Table 5, the scaling showdown, as data: its rows (the paper's cells and the rows beyond them),
the runs each row trains, and the scripted floor and ceiling its cells are read against.

:mod:`plancomm.experiments` registers these runs as its ``table5`` and ``table5_3M`` experiments
(and re-exports every name here); the report and the chapters name a row through
:class:`Table5Row`.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

from .budgets import Budget
from .names import MODELS
from .runspec import SETTINGS, RunSpec, grid_label, spec

#: Table 5, the scaling showdown: every model on both partially observable large grids.
TABLE5_MODELS = MODELS
TABLE5_SETTINGS = ("10x10 PO vision 2", "15x15 PO vision 2")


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
    grid = grid_label(setting)
    if SETTINGS[setting].get("forced_communication", False):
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


def table5_runs(budget: Budget, seeds: int) -> list[RunSpec]:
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


def table5_keeps(s: RunSpec) -> bool:
    """Table 5 keeps seed 0's weights and those of every run a curriculum starts from."""
    sources = {row[3] for row in TABLE5_ROWS if row[3] is not None}
    return s.seed == 0 or (
        s.warm_start is None and s.setting in sources and s.scheme == "rolling" and s.shuffle_goals
    )


def table5_3m_runs(budget: Budget, seeds: int) -> list[RunSpec]:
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
