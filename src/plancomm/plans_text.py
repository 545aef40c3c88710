"""The plans-versus-percepts sweep in words: the sentences chapter 09 and the README print
from :mod:`plancomm.plans`'s tables (a cell's answer, the tally of answers, an arm's trend across
grids, what the messages carry beside their positive controls, where a learned team sits between
scripted ones). Each reads a table and returns text; none decides anything the tables do not."""

from __future__ import annotations

import math
from collections.abc import Sequence

import pandas as pd

from .judgement import CONVERGED, reference_band
from .plans import (
    ARM_NAMES,
    MAIN_ARMS,
    NEITHER_TOOK_OFF,
    NOT_MEASURED,
    PLANS_SEEDS,
    RATE_DEPENDENT,
    score_column,
)

#: Mean speaker information (bits) below which a cell's messages say nothing measurable about
#: what the listener needs: under 1% of the 5.2 bits that name a goal cell of 6 x 6.
NO_INFORMATION_BITS = 0.05

#: A held-out decoder that gains at most this many points over guessing the commonest answer
#: reads nothing from a cell's messages (the plateau rule's tolerance).
NO_DECODING_POINTS = 2.0


def answer_sentence(row: dict | pd.Series) -> str:
    """One sentence for a row of :func:`answer`, its numbers in points, naming an arm whose
    seeds had not converged (or not taken off) when they reached the step cap."""
    where = f"{row['task']} {row['grid']} x {row['grid']}"
    caveats = [
        f"{name}'s seeds {row.get(key)} by the step cap"
        for name, key in (("IC", "ic_curve"), ("LDC", "ldc_curve"))
        if row.get(key) not in (None, CONVERGED)
    ]
    if not row["measured"]:
        return (
            f"{where}: {NOT_MEASURED} ({row['ic_seeds']} and {row['ldc_seeds']} of "
            f"{PLANS_SEEDS} seeds)."
        )
    diff = (
        f"IC {row['ic']:.1f}% against LDC {row['ldc']:.1f}%, a difference of "
        f"{row['difference']:+.1f} points [{row['low']:+.1f}, {row['high']:+.1f}]"
    )
    return f"{where}: {row['verdict']} ({'; '.join([diff, *caveats])})."


def steps_to_solve_text(steps: float) -> str:
    """Steps to solve for a table: millions with one decimal, or "never" (NaN)."""
    return "never" if steps is None or math.isnan(steps) else f"{steps / 1e6:.1f}M"


def tally_sentence(answer_table: pd.DataFrame) -> str:
    """How the cells of :func:`answer` came out, counted by verdict, in one sentence."""
    measured = answer_table[answer_table["measured"]]
    waiting = len(answer_table) - len(measured)
    counts = measured["verdict"].value_counts()
    verdicts = ["plans ahead", "percepts ahead", "no difference", "undecided"]
    verdicts += [v for v in (NEITHER_TOOK_OFF, RATE_DEPENDENT) if v in counts]
    parts = [f"{counts.get(v, 0)} {v}" for v in verdicts]
    wait = f"; {waiting} {'cell still waits' if waiting == 1 else 'cells still wait'} for its seeds"
    return (
        f"Of the {len(measured)} (task, grid) cells measured with every seed: {', '.join(parts)}"
        f"{wait if waiting else ''}."
    )


def coverage_sentence(answer_table: pd.DataFrame) -> str:
    """How many cells of :func:`answer` have every seed of both arms, naming the others with
    the seeds they have (what a reader must not yet read as an answer)."""
    waiting = answer_table[~answer_table["measured"]]
    if waiting.empty:
        return f"All {len(answer_table)} (task, grid) cells have every seed of both arms."
    named = "; ".join(
        f"{r.task} {r.grid} x {r.grid} (IC {r.ic_seeds}, LDC {r.ldc_seeds} of {PLANS_SEEDS})"
        for r in waiting.itertuples()
    )
    return (
        f"{len(answer_table) - len(waiting)} of {len(answer_table)} (task, grid) cells have "
        f"every seed of both arms; still waiting for seeds: {named}."
    )


def trend_sentence(cells: pd.DataFrame, task: str, arm: str) -> str:
    """How one arm's deciding score (:func:`score_column`) moves as the grid grows on ``task``,
    from :func:`cells_frame`: its mean per grid, on forced the seeds that solved (reached 90%
    greedy success), and, for a cell still short of seeds, how many it has. The scaling
    question read off one arm."""
    if arm not in ARM_NAMES:
        raise ValueError(f"arm must be one of {', '.join(ARM_NAMES)}, got {arm!r}")
    at_deadline = score_column(task) == "deadline_greedy"
    what = "greedy success at the deadline" if at_deadline else "greedy success"
    sub = cells[(cells["task"] == task) & (cells["arm"] == arm)].sort_values("grid")
    name = ARM_NAMES[arm][0].upper() + ARM_NAMES[arm][1:]  # it starts a sentence
    if sub.empty:
        return f"{name} has no finished {task} run yet."
    parts = []
    for c in sub.itertuples():
        # solving is judged at the training limit: it decides forced, not intention
        seeds = f"{c.seeds} seeds" if at_deadline else f"{c.solved} of {c.seeds} seeds solved"
        if not c.complete:
            seeds += f"; {c.seeds} of {PLANS_SEEDS} seeds so far"
        parts.append(f"{c.score:.1f}% on {c.grid} x {c.grid} ({seeds})")
    return f"{name}, {task} task, {what}: {', '.join(parts)}."


def trend_paragraph(cells: pd.DataFrame, task: str, arms: Sequence[str] = MAIN_ARMS) -> str:
    """:func:`trend_sentence` of each of ``arms`` on ``task``, or one sentence when none of
    them has a finished run there yet."""
    if not (cells["task"].eq(task) & cells["arm"].isin(arms)).any():
        return f"No {task}-task run of {', '.join(arms)} has finished yet."
    return " ".join(trend_sentence(cells, task, arm) for arm in arms)


def information_sentence(
    cells: pd.DataFrame, control_bits: float, floor: float = NO_INFORMATION_BITS
) -> str:
    """Which talking cells of :func:`cells_frame` send messages that carry under ``floor``
    bits about what the listener needs, beside ``control_bits``, what the same measure finds
    in a scripted announcer's messages (the positive control that lets it say "nothing")."""
    talking = cells[cells["speaker_bits"].notna()].sort_values(["task", "grid", "arm"])
    control = f"The measure that finds {control_bits:.2f} bits in a scripted announcer's messages"
    if talking.empty:
        return f"{control} has no finished talking run to read yet."
    mute = talking[talking["speaker_bits"] < floor]
    if mute.empty:
        return f"{control} finds at least {floor:g} bits in every one of the {len(talking)} talking cells."
    names = "; ".join(
        f"{ARM_NAMES[c.arm]} on {c.task} {c.grid} x {c.grid} ({c.speaker_bits:.3f})"
        for c in mute.itertuples()
    )
    return (
        f"{control} finds under {floor:g} bits in {len(mute)} of the {len(talking)} talking "
        f"cells: {names}."
    )


def decoding_sentence(
    cells: pd.DataFrame, control: tuple[float, float], floor: float = NO_DECODING_POINTS
) -> str:
    """How far the held-out decoder of each talking cell of :func:`cells_frame` gains over
    guessing the commonest answer, beside ``control`` (its accuracy and the guess's, in
    ``0..1``, on a scripted announcer's messages: the positive control); the cells where it
    gains at most ``floor`` points are named."""
    talking = cells[cells["decoded"].notna()].sort_values(["task", "grid", "arm"])
    lead = (
        f"From a scripted announcer's message alone, a decoder fitted on other episodes names "
        f"what the listener needs at {control[0]:.1%} of steps (guessing the commonest answer: "
        f"{control[1]:.1%})"
    )
    if talking.empty:
        return f"{lead}; no finished talking run has been decoded yet."
    gain = 100 * (talking["decoded"] - talking["decoded_majority"])
    best = talking.loc[gain.idxmax()]
    text = (
        f"{lead}. From the trained messages it gains {gain.min():+.1f} to {gain.max():+.1f} "
        f"points over guessing across the {len(talking)} talking cells, most for "
        f"{ARM_NAMES[best.arm]} on {best.task} {best.grid} x {best.grid} "
        f"({best.decoded:.1%} against {best.decoded_majority:.1%})"
    )
    mute = talking[gain <= floor]
    if mute.empty:
        return f"{text}."
    names = "; ".join(
        f"{ARM_NAMES[c.arm]} on {c.task} {c.grid} x {c.grid}" for c in mute.itertuples()
    )
    return f"{text}; at most {floor:g} points in {len(mute)}: {names}."


def _named(band: str) -> str:
    """A :func:`~plancomm.judgement.reference_band` in the intention task's words."""
    return (
        band.replace("the two", "the convention and the announcer")
        .replace("the silent team", "the convention")
        .replace("the talking team", "the announcer")
    )


def reference_sentence(
    cells: pd.DataFrame, grid: int, silent: float, talking: float, arms: Sequence[str] = MAIN_ARMS
) -> str:
    """Each of ``arms`` on the intention task's ``grid`` (:func:`cells_frame`, success at the
    deadline) placed between its scripted teams (:func:`plancomm.judgement.reference_band`):
    the convention that never talks (``silent``) and the announcer (``talking``), in ``0..1``."""
    sub = cells[(cells["task"] == "intention") & (cells["grid"] == grid)].set_index("arm")
    lead = (
        f"On intention {grid} x {grid} at the deadline the silent convention scores "
        f"{silent:.1%} and the announcer {talking:.1%}"
    )
    done = [a for a in arms if a in sub.index]
    if not done:
        return f"{lead}; no learned team has finished there yet."
    parts = [
        f"{ARM_NAMES[a]} {sub.at[a, 'score']:.1f}% [{sub.at[a, 'score_low']:.1f}, "
        f"{sub.at[a, 'score_high']:.1f}] ({sub.at[a, 'seeds']} seeds), "
        + _named(
            reference_band(
                sub.at[a, "score_low"] / 100, sub.at[a, "score_high"] / 100, silent, talking
            )
        )
        for a in done
    ]
    return f"{lead}: " + "; ".join(parts) + "."


def silence_sentence(table: pd.DataFrame, task: str) -> str:
    """One sentence for ``task``'s rows of :func:`plancomm.plans.against_silence`: each
    talking arm's score minus the silent arm's, grid by grid, with its verdict."""
    parts = []
    for r in table[table["task"] == task].itertuples():
        where = f"{ARM_NAMES[r.arm].split(':')[0]} on {r.grid} x {r.grid}"
        parts.append(
            f"{where} {r.talking:.1f}% against {r.silent:.1f}%, {r.difference:+.1f} points "
            f"[{r.low:+.1f}, {r.high:+.1f}], {r.verdict}"
            if r.measured
            else f"{where} {NOT_MEASURED}"
        )
    return f"Against {ARM_NAMES['nocomm']} on {task}: {'; '.join(parts)}."
