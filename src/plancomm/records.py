"""A finished run's record (``result.json``) as typed data: one schema, a version, and the
migration that reads every older vintage into it, so readers stop guessing with ``.get``.

Records written before the schema existed lack fields that later runs have (the spec's
``shuffle_goals``, ``lr``, ``settings`` and ``warm_start``; ``run_wall_s``; the plateau check;
``greedy_messages`` in an evaluation): :func:`migrate` fills each with the value the code of its
time used, so an old record and a new one of the same run read alike. :func:`frame` is the one
tidy table (one row per run and evaluation condition) that analyses start from."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from .experiments import RunSpec

#: The version :func:`migrate` brings every record to. 1: records without a version (every
#: committed run before this module); 2: the typed schema below.
SCHEMA_VERSION = 2


@dataclass(frozen=True)
class Evaluation:
    """One evaluation condition of a trained run: ``mode`` (greedy, sampled, greedy-actions)
    and the message ablation, over ``episodes`` episodes."""

    mode: str
    ablate: str
    greedy: bool
    greedy_messages: bool
    episodes: int
    success_rate: float
    avg_steps: float | None
    mean_return: float
    mean_length: float
    protocol_counts: list | None = None

    @property
    def condition(self) -> str:
        """The key it has in ``result.json``: ``mode/ablate``."""
        return f"{self.mode}/{self.ablate}"


@dataclass(frozen=True)
class RunRecord:
    """A finished run: what was trained (``spec``), how long it took, and what it measured."""

    run_id: str
    budget: str
    spec: RunSpec
    env_steps: int
    train_wall_s: float
    run_wall_s: float | None
    evaluations: dict[str, Evaluation]
    plateau: dict | None = None
    solve: dict | None = None
    channel: dict | None = None
    deadline: dict | None = None
    schema: int = SCHEMA_VERSION
    extra: dict = field(default_factory=dict)
    """Fields of the JSON this schema does not know, kept so that nothing read is lost."""

    def evaluation(self, mode: str = "greedy", ablate: str = "none") -> Evaluation:
        """The evaluation under ``mode`` and ``ablate``; a ValueError naming the conditions
        the run has if it has not this one."""
        key = f"{mode}/{ablate}"
        if key not in self.evaluations:
            raise ValueError(
                f"run {self.run_id} has no evaluation {key!r}; it has {sorted(self.evaluations)}"
            )
        return self.evaluations[key]

    def success(self, mode: str = "greedy", ablate: str = "none") -> float:
        """Success rate under ``mode`` and ``ablate`` (:meth:`evaluation`)."""
        return self.evaluation(mode, ablate).success_rate


_KNOWN = {f.name for f in dataclasses.fields(RunRecord)} - {"extra"}


def migrate(raw: Mapping) -> dict:
    """``raw`` (a parsed ``result.json`` of any vintage) brought to :data:`SCHEMA_VERSION`, as
    plain JSON data: missing spec fields at :class:`RunSpec`'s defaults (what the code of the
    time used), a missing ``run_wall_s`` as None, an evaluation without ``greedy_messages``
    as one whose messages follow its actions (the only mode that existed then). A record
    from a newer schema is a ValueError: this code cannot know what it means."""
    version = raw.get("schema", 1)
    if version > SCHEMA_VERSION:
        raise ValueError(
            f"record {raw.get('run_id', '?')} has schema {version}; this code reads up to "
            f"{SCHEMA_VERSION}: update plancomm"
        )
    missing = [k for k in ("run_id", "spec", "env_steps", "evaluations") if k not in raw]
    if missing:
        raise ValueError(f"record {raw.get('run_id', '?')} lacks {missing}: not a run record")
    out = dict(raw)
    fields = dataclasses.fields(RunSpec)
    unknown = sorted(set(raw["spec"]) - {f.name for f in fields})
    if unknown:
        raise ValueError(f"record {raw['run_id']}'s spec has fields {unknown} that RunSpec lacks")
    spec = {}
    for f in fields:
        if f.name in raw["spec"]:
            spec[f.name] = raw["spec"][f.name]
        elif f.default is not dataclasses.MISSING:
            spec[f.name] = f.default  # what the code of the record's time used
        else:
            raise ValueError(f"record {raw['run_id']}'s spec lacks {f.name!r}")
    out["spec"] = spec
    out["evaluations"] = {
        cond: {"greedy_messages": ev.get("greedy", False), "protocol_counts": None, **ev}
        for cond, ev in raw["evaluations"].items()
    }
    out.setdefault("run_wall_s", None)
    out.setdefault("budget", "unknown")
    out["schema"] = SCHEMA_VERSION
    return out


def from_json(raw: Mapping) -> RunRecord:
    """A :class:`RunRecord` from a parsed ``result.json`` of any vintage (:func:`migrate`)."""
    data = migrate(raw)
    evaluations = {}
    for cond, ev in data["evaluations"].items():
        mode, ablate = cond.split("/")
        evaluations[cond] = Evaluation(
            mode=mode,
            ablate=ablate,
            greedy=bool(ev["greedy"]),
            greedy_messages=bool(ev["greedy_messages"]),
            episodes=int(ev["episodes"]),
            success_rate=float(ev["success_rate"]),
            avg_steps=None if ev.get("avg_steps") is None else float(ev["avg_steps"]),
            mean_return=float(ev["mean_return"]),
            mean_length=float(ev["mean_length"]),
            protocol_counts=ev.get("protocol_counts"),
        )
    return RunRecord(
        run_id=data["run_id"],
        budget=data["budget"],
        spec=RunSpec(**data["spec"]),
        env_steps=int(data["env_steps"]),
        train_wall_s=float(data["train_wall_s"]),
        run_wall_s=None if data["run_wall_s"] is None else float(data["run_wall_s"]),
        evaluations=evaluations,
        plateau=data.get("plateau"),
        solve=data.get("solve"),
        channel=data.get("channel"),
        deadline=data.get("deadline"),
        schema=data["schema"],
        extra={k: v for k, v in data.items() if k not in _KNOWN},
    )


def load(root: Path, experiment: str | None = None) -> list[RunRecord]:
    """Every finished run under ``root`` (optionally of one experiment) as typed records,
    sorted by run id (read and checked by :func:`plancomm.results.load_results`)."""
    from .results import load_results

    return [from_json(r) for r in load_results(root, experiment)]


def frame(records: Iterable[RunRecord]) -> pd.DataFrame:
    """The tidy table of results: one row per run and evaluation condition, with the run's
    spec as columns (``settings`` as a dict-like string), the condition's mode and ablation,
    and its measurements."""
    rows = []
    for r in records:
        spec = dataclasses.asdict(r.spec)
        spec["settings"] = str(dict(r.spec.settings)) if r.spec.settings else ""
        for ev in r.evaluations.values():
            rows.append(
                {
                    "run_id": r.run_id,
                    **spec,
                    "budget": r.budget,
                    "mode": ev.mode,
                    "ablate": ev.ablate,
                    "episodes": ev.episodes,
                    "success_rate": ev.success_rate,
                    "avg_steps": ev.avg_steps,
                    "mean_return": ev.mean_return,
                    "trained_steps": r.env_steps,
                    "train_wall_s": r.train_wall_s,
                }
            )
    return pd.DataFrame(rows)
