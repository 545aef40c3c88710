"""The paper's claims as the reproduction report judges them: a claim, the parts it rests on,
the evidence for each part, and its status, as small pure functions with tests.

A claim is more than its table cells: "the messages are used" is a statement about what
removing them changes. So a :class:`Claim` has :class:`Part` s, each tested under every update
scheme that has runs for it (``True``: holds there, ``False``: does not, ``None``: not measured
there). A part *holds* when it holds under every scheme measured, *holds only under* some
schemes, *does not hold*, or is *not yet measured* (:func:`part_status`). A claim is
*reproduced* when every measured part holds, *not reproduced* when none holds anywhere, *partly
reproduced* otherwise, and *not yet measured* when no part is (:func:`conclude`).

Also here: how an interval over a few seeds is written (:func:`interval_text`: a Student-t
95% CI from 3 seeds on, the range of 2 seeds, never a "CI" of 2), how a paired difference of
two rates is written (:func:`points_text`, in points), whether most seeds formed a protocol
(:func:`most_formed`), which learner a run was trained with (:func:`learner_of`), and whether
a message space can name a cell of the grid at all (:func:`capacity_limited`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from .report import PROTOCOL_DROP
from .stats import mean_ci

#: The status words of a part (:func:`part_status` adds the schemes to the middle two).
HOLDS, HOLDS_ONLY, DOES_NOT_HOLD, NOT_MEASURED = (
    "holds",
    "holds only",
    "does not hold",
    "not yet measured",
)
#: The verdicts of a claim (:func:`conclude`).
CLAIM_VERDICTS = ("reproduced", "partly reproduced", "not reproduced", "not yet measured")
#: From how many seeds an interval is a Student-t 95% CI (below: the range of the seeds).
MIN_SEEDS_FOR_CI = 3


def part_outcome(by_scheme: Mapping[str, bool | None]) -> str:
    """:data:`HOLDS`, :data:`HOLDS_ONLY`, :data:`DOES_NOT_HOLD` or :data:`NOT_MEASURED`, from
    a part's test under each scheme (None: not measured under that scheme)."""
    measured = [bool(v) for v in by_scheme.values() if v is not None]
    if not measured:
        return NOT_MEASURED
    if all(measured):
        return HOLDS
    return HOLDS_ONLY if any(measured) else DOES_NOT_HOLD


def part_status(by_scheme: Mapping[str, bool | None]) -> str:
    """A part's status in words: :func:`part_outcome` with the schemes it holds under, and the
    schemes not measured yet, e.g. ``"holds only under the rolling scheme"``."""
    outcome = part_outcome(by_scheme)
    if outcome == NOT_MEASURED:
        return outcome
    measured = [s for s, v in by_scheme.items() if v is not None]
    missing = [s for s, v in by_scheme.items() if v is None]
    where = f" under the {' and '.join(measured)} scheme" if missing else ""
    later = f" (the {' and '.join(missing)} scheme not yet measured)" if missing else ""
    if outcome == HOLDS_ONLY:
        held = [s for s, v in by_scheme.items() if v]
        return f"holds only under the {' and '.join(held)} scheme{later}"
    return f"{outcome}{where}{later}"


def conclude(parts: Iterable[Mapping[str, bool | None]]) -> str:
    """A claim's verdict (one of :data:`CLAIM_VERDICTS`, with " so far" while a part or a
    scheme of one is not measured yet) from its parts' tests under each scheme."""
    parts = list(parts)
    outcomes = [part_outcome(p) for p in parts]
    found = [o for o in outcomes if o != NOT_MEASURED]
    if not found:
        return NOT_MEASURED
    so_far = " so far" if any(v is None for p in parts for v in p.values()) or not parts else ""
    if all(o == HOLDS for o in found):
        return "reproduced" + so_far
    if all(o == DOES_NOT_HOLD for o in found):
        return "not reproduced" + so_far
    return "partly reproduced" + so_far


@dataclass(frozen=True)
class Part:
    """One part of a claim: its test in words, whether it holds under each scheme, the
    evidence (numbers read from the runs), and a note on the status (e.g. its positive
    control)."""

    test: str
    by_scheme: Mapping[str, bool | None]
    evidence: str
    note: str = ""

    @property
    def status(self) -> str:
        """:func:`part_status`, with the note in brackets."""
        s = part_status(self.by_scheme)
        return f"{s} ({self.note})" if self.note and s != NOT_MEASURED else s


@dataclass(frozen=True)
class Claim:
    """A claim of the paper: its label (C1 ...), its statement, its parts, and what follows
    the parts (further evidence that bears on no single part)."""

    label: str
    statement: str
    parts: tuple[Part, ...]
    after: str = ""

    @property
    def verdict(self) -> str:
        """:func:`conclude` of the parts."""
        return conclude(p.by_scheme for p in self.parts)

    def markdown(self) -> str:
        """The claim as the report prints it: the verdict in bold, then each part with its
        status and evidence, then ``after``."""
        lines = [f"**{self.label}, {self.statement}: {self.verdict}.**", ""]
        lines += [f"- *{p.test}*: {p.status}. {p.evidence}" for p in self.parts]
        return "\n".join(lines) + (f"\n\n{self.after}" if self.after else "")


def _clean(values: Iterable[float | None]) -> list[float]:
    return [float(v) for v in values if v is not None and not math.isnan(float(v))]


def interval_text(
    values: Iterable[float | None],
    fmt: str = "{:.1%}",
    bounds: tuple[float, float] = (-math.inf, math.inf),
) -> str:
    """The mean of per-seed ``values`` with its spread, formatted: from
    :data:`MIN_SEEDS_FOR_CI` seeds on the Student-t 95% CI ``mean [low, high]`` (clipped to
    ``bounds``, e.g. ``(0, 1)`` for a rate); with 2 seeds ``mean (range of 2 seeds: a to b)``;
    with one, its value and "1 seed". No values is a ValueError."""
    x = _clean(values)
    if not x:
        raise ValueError("interval_text of no values: no seed has a measurement")
    if len(x) == 1:
        return f"{fmt.format(x[0])} (1 seed)"
    if len(x) < MIN_SEEDS_FOR_CI:
        return (
            f"{fmt.format(sum(x) / len(x))} (range of {len(x)} seeds: "
            f"{fmt.format(min(x))} to {fmt.format(max(x))})"
        )
    ci = mean_ci(x)
    lo, hi = max(ci.low, bounds[0]), min(ci.high, bounds[1])
    return f"{fmt.format(ci.estimate)} [{fmt.format(lo)}, {fmt.format(hi)}]"


def rate_text(values: Iterable[float | None]) -> str:
    """:func:`interval_text` of success rates (the CI clipped to [0%, 100%])."""
    return interval_text(values, "{:.1%}", (0.0, 1.0))


def points_text(differences: Iterable[float | None]) -> str:
    """:func:`interval_text` of per-seed differences of two rates, in signed points
    (``+7.6 [+2.1, +13.1] points``; one difference alone: ``+7.6 points``; never percent)."""
    x = [100 * v + 0.0 for v in _clean(differences)]
    if len(x) == 1:  # one run: its difference, no spread to show
        return f"{x[0]:+.1f} points"
    return interval_text(x, "{:+.1f}") + " points"


def paired_gaps(ablated: Sequence[float], plain: Sequence[float]) -> list[float]:
    """Per seed, success under an ablation minus success with the real messages."""
    return [a - b for a, b in zip(ablated, plain, strict=True)]


def formed(gaps: Iterable[float], drop: float = PROTOCOL_DROP) -> list[bool]:
    """Per seed, whether it formed a protocol: hearing another episode's messages (a gap as
    :func:`paired_gaps` gives it, sampled evaluation) cost it at least ``drop`` of success."""
    return [-g >= drop for g in gaps]


def most_of(flags: Iterable[bool]) -> bool | None:
    """Whether more than half of ``flags`` hold (a tie is not most); None without any."""
    flags = [bool(f) for f in flags]
    return None if not flags else 2 * sum(flags) > len(flags)


def most_formed(gaps: Iterable[float], drop: float = PROTOCOL_DROP) -> bool | None:
    """Whether most seeds formed a protocol (:func:`formed`, :func:`most_of`); None without
    seeds."""
    return most_of(formed(gaps, drop))


#: A control note of a part whose test rests on an ablation finding nothing, when the model
#: did not learn to talk on the forced row either (so silence there tells nothing).
NO_CONTROL = (
    "on Table 5's forced row the model did not learn to talk either, so the measure's "
    "positive controls are Chapter 8's scripted and gradient-trained senders"
)


def control_note(forced_gaps: Sequence[float], drop: float = PROTOCOL_DROP) -> str:
    """The note of a part that rests on an ablation finding nothing, from the model's sampled
    shuffle gaps on Table 5's forced-communication row (the positive control): empty when most
    seeds formed a protocol there (the ablation finds one where it is used), else
    :data:`NO_CONTROL`. No seeds is a ValueError: the control must be measured."""
    found = most_formed(forced_gaps, drop)
    if found is None:
        raise ValueError("the positive control (Table 5's forced row) has no committed run")
    return "" if found else NO_CONTROL


#: The learners of the committed runs, by (time-outs bootstrapped, learning-rate schedule).
LEARNERS = {
    (True, "constant"): "the corrected learner",
    (False, "linear"): "the paper's reading of the learner",
}


def learner_of(config: Mapping) -> str:
    """The learner a run was trained with, from its ``config.json``: "the corrected learner"
    (time-outs bootstrapped, constant learning rate), "the paper's reading of the learner"
    (time-outs terminal, linear decay), or the two settings in words."""
    key = (config.get("bootstrap_truncation"), config.get("lr_schedule"))
    return LEARNERS.get(key, f"time-outs bootstrapped {key[0]}, lr schedule {key[1]}")


def channel_bits(message_range: int, message_count: int) -> float:
    """The bits a message of ``message_count`` tokens of ``message_range`` symbols carries
    at most (``message_count * log2(message_range)``)."""
    if message_range < 2 or message_count < 1:
        raise ValueError(
            f"a message space needs >= 2 symbols and >= 1 token, got {message_range} x "
            f"{message_count}"
        )
    return message_count * math.log2(message_range)


def capacity_limited(message_range: int, message_count: int, grid_size: int) -> bool:
    """Whether a message cannot name one of the ``grid_size ** 2`` cells: its space has fewer
    values than the grid has cells. A forced-communication run with such a channel is limited
    by construction (its receiver cannot learn its goal from one message), not a result."""
    return message_range**message_count < grid_size**2


def capacity_text(message_range: int | None, message_count: int | None, grid_size: int) -> str:
    """A channel beside the grid in words: "silent" without one, else its number of values and
    whether that is :func:`capacity_limited` ("capacity-limited by construction") or "enough"."""
    if message_range is None or message_count is None:
        return "silent"
    limited = capacity_limited(message_range, message_count, grid_size)
    verdict = "capacity-limited by construction" if limited else "enough"
    return f"{message_range**message_count:,} values: {verdict}"


def every_verdict(rows, verdict: str = "reproduced", **match) -> bool | None:
    """Whether every report row (a DataFrame of them) whose columns equal ``match`` got
    ``verdict``; None when no row matches: a part with no cells is not measured, not true."""
    chosen = rows
    for column, value in match.items():
        chosen = chosen[chosen[column] == value]
    if chosen.empty:
        return None
    return bool((chosen["verdict"] == verdict).all())


def ci_below(lower: Mapping, upper: Mapping) -> bool:
    """Whether the report row ``lower``'s 95% CI lies wholly below ``upper``'s (``ci_high`` of
    one under ``ci_low`` of the other): a fall that the seeds' spread cannot explain."""
    return bool(lower["ci_high"] < upper["ci_low"])
