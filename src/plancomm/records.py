"""A finished run's record (``result.json``) as typed data: one schema, a version, and the
migration that reads every older vintage into it, so readers stop guessing with ``.get``.

Records written before the schema existed lack fields that later runs have (the spec's
``shuffle_goals``, ``lr``, ``settings`` and ``warm_start``; ``run_wall_s``; the plateau check;
``greedy_messages`` in an evaluation): :func:`migrate` fills each with the value the code of its
time used, so an old record and a new one of the same run read alike. :func:`read` is the one
reader of records; :func:`plancomm.results.evaluations_frame` the one tidy table of them."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

from .experiments import RunSpec, records_channel

#: The version :func:`migrate` brings every record to. 1: records without a version (every
#: committed run before this module); 2: the typed schema below.
SCHEMA_VERSION = 2
#: What every run record (``result.json``) has, of any vintage.
RESULT_KEYS = ("spec", "run_id", "evaluations", "env_steps")


class Condition(NamedTuple):
    """An evaluation condition: the mode (greedy, sampled, greedy-actions) and the message
    ablation (none, zero, shuffle, ...). Written ``mode/ablate`` in ``result.json``."""

    mode: str = "greedy"
    ablate: str = "none"

    def __str__(self) -> str:
        return f"{self.mode}/{self.ablate}"

    @classmethod
    def parse(cls, key: str) -> Condition:
        """The condition a ``result.json`` key (``mode/ablate``) names."""
        mode, sep, ablate = key.partition("/")
        if not sep or not mode or not ablate:
            raise ValueError(f"evaluation key {key!r} is not of the form 'mode/ablate'")
        return cls(mode, ablate)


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
    def condition(self) -> Condition:
        """Its condition (``mode``, ``ablate``)."""
        return Condition(self.mode, self.ablate)


@dataclass(frozen=True)
class RunRecord:
    """A finished run: what was trained (``spec``), how long it took, and what it measured.
    ``evaluations`` and ``deadline`` (success at the experiment's deadline) are keyed by
    :class:`Condition`; ``plateau``, ``solve`` and ``channel`` are the checks' own records
    (None where the run's experiment did not make them)."""

    run_id: str
    budget: str
    spec: RunSpec
    env_steps: int
    train_wall_s: float
    run_wall_s: float | None
    evaluations: dict[Condition, Evaluation]
    plateau: dict | None = None
    solve: dict | None = None
    channel: dict | None = None
    deadline: dict[Condition, float] | None = None
    deadline_cycles: int | None = None
    """The shorter time limit (``max_cycles``) ``deadline``'s evaluations ran under."""
    run_cpu_s: float | None = None
    """The run's CPU seconds (``time.process_time``), evaluations included: unlike
    ``run_wall_s``, not inflated by a paused sweep or by other work on the machine."""
    schema: int = SCHEMA_VERSION
    extra: dict = field(default_factory=dict)
    """Fields of the JSON this schema does not know, kept so that nothing read is lost."""

    @property
    def wall_s(self) -> float:
        """The run's single-thread seconds, evaluations included (training alone for a
        record from before ``run_wall_s`` was kept)."""
        return self.train_wall_s if self.run_wall_s is None else self.run_wall_s

    @property
    def cost_s(self) -> float:
        """What the run cost in single-thread seconds: its CPU time where the record kept it,
        else its wall-clock (:attr:`wall_s`)."""
        return self.wall_s if self.run_cpu_s is None else self.run_cpu_s

    def has(self, mode: str = "greedy", ablate: str = "none") -> bool:
        """Whether the run was evaluated under ``mode`` and ``ablate``."""
        return Condition(mode, ablate) in self.evaluations

    def evaluation(self, mode: str = "greedy", ablate: str = "none") -> Evaluation:
        """The evaluation under ``mode`` and ``ablate``; a ValueError naming the conditions
        the run has if it has not this one."""
        key = Condition(mode, ablate)
        if key not in self.evaluations:
            have = sorted(str(c) for c in self.evaluations)
            raise ValueError(f"run {self.run_id} has no evaluation {str(key)!r}; it has {have}")
        return self.evaluations[key]

    def success(self, mode: str = "greedy", ablate: str = "none") -> float:
        """Success rate under ``mode`` and ``ablate`` (:meth:`evaluation`)."""
        return self.evaluation(mode, ablate).success_rate

    def at_deadline(self, mode: str = "greedy", ablate: str = "none") -> float:
        """Success under ``mode`` and ``ablate`` at the experiment's deadline (NaN where the
        run was not evaluated there)."""
        return (self.deadline or {}).get(Condition(mode, ablate), math.nan)


def of_training(spec: RunSpec, result, evaluations: Mapping, budget: str = "live") -> RunRecord:
    """The record of a run trained in a notebook (``result`` of :func:`plancomm.a2c.train`)
    and evaluated under ``evaluations`` (:class:`Condition` -> what
    :func:`plancomm.evaluation.evaluate` returns): what ``reproduce`` would write for it, so
    live runs and committed ones go through the same tables."""
    raw = {
        "spec": dataclasses.asdict(spec),
        "run_id": spec.run_id,
        "budget": budget,
        "train_wall_s": float(result.wall_s),
        "env_steps": int(result.metrics[-1]["env_steps"]),
        "evaluations": {str(Condition(*k)): dict(ev) for k, ev in evaluations.items()},
    }
    return from_json(raw)


def mean_success(runs: Iterable[RunRecord], mode: str = "greedy", ablate: str = "none") -> float:
    """Mean over ``runs`` (one value per seed) of the success rate under ``mode`` and
    ``ablate``; NaN for no runs. The one mean of success the book and the report use."""
    values = [r.success(mode, ablate) for r in runs]
    return float(sum(values) / len(values)) if values else math.nan


_KNOWN = {f.name for f in dataclasses.fields(RunRecord)} - {"extra", "deadline_cycles"}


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
        cond: {**ev, "greedy_messages": ev.get("greedy_messages", ev.get("greedy", False))}
        | {"protocol_counts": ev.get("protocol_counts")}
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
    for key, ev in data["evaluations"].items():
        cond = Condition.parse(key)
        evaluations[cond] = Evaluation(
            mode=cond.mode,
            ablate=cond.ablate,
            greedy=bool(ev["greedy"]),
            greedy_messages=bool(ev["greedy_messages"]),
            episodes=int(ev["episodes"]),
            success_rate=float(ev["success_rate"]),
            avg_steps=None if ev.get("avg_steps") is None else float(ev["avg_steps"]),
            mean_return=float(ev["mean_return"]),
            mean_length=float(ev["mean_length"]),
            protocol_counts=ev.get("protocol_counts"),
        )
    deadline = data.get("deadline")
    return RunRecord(
        run_id=data["run_id"],
        budget=data["budget"],
        spec=RunSpec(**data["spec"]),
        env_steps=int(data["env_steps"]),
        train_wall_s=float(data["train_wall_s"]),
        run_wall_s=None if data["run_wall_s"] is None else float(data["run_wall_s"]),
        run_cpu_s=None if data.get("run_cpu_s") is None else float(data["run_cpu_s"]),
        evaluations=evaluations,
        plateau=data.get("plateau"),
        solve=data.get("solve"),
        channel=data.get("channel"),
        deadline=None
        if deadline is None
        else {Condition.parse(k): float(v) for k, v in deadline.items() if k != "max_cycles"},
        deadline_cycles=None if deadline is None else deadline.get("max_cycles"),
        schema=data["schema"],
        extra={k: v for k, v in data.items() if k not in _KNOWN},
    )


def read(path: Path) -> RunRecord:
    """The run record in ``path`` (a ``result.json``): the one reader of records. A file that
    is missing, does not parse or is not a record of any known vintage is a
    :class:`~plancomm.runio.RunFileError` naming it."""
    from .runio import RunFileError, read_json

    raw = read_json(path, RESULT_KEYS)
    try:
        return from_json(raw)
    except (ValueError, TypeError, KeyError) as err:
        raise RunFileError(path, f"not a readable run record: {err}") from None


#: What a record of a run's channel measures holds
#: (:func:`plancomm.analysis.protocol.channel_measures`).
CHANNEL_KEYS = ("saturation", "speaker_bits", "decoded", "decoded_majority", "listening")


def _remeasured_channel(run_dir: Path, channel: dict) -> dict:
    """``channel`` with the measures it lacks taken on ``run_dir``'s checkpoint, over as many
    episodes as it was measured on (a run never measured: as many as its training would have
    used); their names go in its ``recomputed``."""
    from .analysis.protocol import channel_episodes, channel_measures
    from .runio import load_run

    agent, cfg = load_run(run_dir)
    fresh = channel_measures(agent, cfg, int(channel.get("episodes", channel_episodes(cfg))))
    missing = [k for k in CHANNEL_KEYS if k not in channel]
    return {
        "episodes": fresh["episodes"],
        **channel,
        **{k: fresh[k] for k in missing},
        "recomputed": missing,
    }


def upgrade(run_dir: Path) -> bool:
    """Rewrite ``run_dir``'s ``result.json`` at :data:`SCHEMA_VERSION` (atomically): what
    :func:`migrate` fills in, written out, and what the plateau check lacks recomputed from the
    run's ``metrics.csv`` (the same computation training makes, on the stored curve, which
    long runs keep compacted: on 65 runs that kept both, within 0.61 points). The recomputed keys
    are named in the check's ``recomputed``; values the record has are kept. Likewise a record
    of the channel's measures that lacks some (:data:`CHANNEL_KEYS`) gets them measured on its
    kept checkpoint, on the same episodes (left as it is where no checkpoint was kept), and a
    talking run of an experiment that now records them, trained before it did, gets them all.
    Returns whether the file changed; a run already current is left alone."""
    from .runio import read_json, read_metrics, write_json
    from .sweep import run_plateau

    path = Path(run_dir) / "result.json"
    raw = read_json(path, RESULT_KEYS)
    data = migrate(raw)
    check = dict(data.get("plateau") or {})
    if "success_at_0.6" not in check:
        curve = read_metrics(Path(run_dir) / "metrics.csv", data["env_steps"])
        fresh = run_plateau(curve.to_dict("records"))
        missing = [k for k in fresh if k not in check]
        data["plateau"] = {**fresh, **check, "recomputed": missing}
    channel = data.get("channel")
    checkpoint = Path(run_dir) / "checkpoint.pt"
    spec = data["spec"]
    asks = channel is not None or records_channel(spec.get("experiment", ""), spec["model"])
    if asks and checkpoint.exists() and not set(CHANNEL_KEYS) <= set(channel or {}):
        data["channel"] = _remeasured_channel(Path(run_dir), channel or {})
    if data == raw:
        return False
    write_json(path, data)
    return True
