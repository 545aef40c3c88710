"""The course plan of the teacher's kit, sized from measurements instead of guesses.

Each chapter's class time is its reading time (:func:`plancomm.book.reading_minutes` of its
source, so a chapter shortened today is sized as it is today) plus the minutes its committed
notebook took to execute (the stamp :func:`plancomm.book.execute_chapter` writes, the numbers
of the kit's run-time table). :func:`plan_sessions` packs the chapters, in reading order, into
sessions of a fixed length with time left for discussion, keeping the chapters of one part
together where they fit; :func:`course_plan_table` prints the
plan as markdown and :func:`update_course_plan` writes it between the plan markers of the kit
(``python -m plancomm.course`` does that for ``book/README.md``)."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from .book import chapter_title, chapters, reading_minutes
from .paths import repo_root

#: A class session, in minutes, and the part of it kept for discussion and exercises.
SESSION_MINUTES, DISCUSSION_MINUTES = 90, 15
#: Chapters that always have a session of their own (the closing chapter on the title claim).
OWN_SESSION = ("09",)
#: Chapters taught together where they fit: the environment, the learner, emergent messages,
#: Intention Communication and its scaling, the report and the positive control.
PARTS = (("00", "01"), ("02",), ("03", "04"), ("05", "06"), ("07", "08"), ("09",))
#: Chapters the plan names before their source is in the checkout: number -> title.
PLANNED = {"09": "Plans versus percepts"}
PLAN_START, PLAN_END = "<!-- plan:start -->", "<!-- plan:end -->"


@dataclass(frozen=True)
class ChapterTime:
    """One chapter's measured class time: reading and running, in minutes (NaN: unmeasured)."""

    number: str
    title: str
    reading: float
    running: float

    @property
    def total(self) -> float:
        return self.reading + (0.0 if math.isnan(self.running) else self.running)


def chapter_time(source: Path) -> ChapterTime:
    """The reading minutes of a chapter's source and the run minutes stamped on its notebook
    (NaN when the notebook is absent or was never executed by ``python -m plancomm book``)."""
    import jupytext
    import nbformat

    source = Path(source)
    nb = jupytext.read(source)
    notebook = source.with_suffix(".ipynb")
    running = math.nan
    if notebook.is_file():
        stamp = nbformat.read(notebook, as_version=4).metadata.get("plancomm", {})
        if "seconds" in stamp:
            running = stamp["seconds"] / 60
    return ChapterTime(source.name[:2], chapter_title(nb), reading_minutes(nb), running)


def chapter_times_all(book_dir: Path | None = None) -> list[ChapterTime]:
    """:func:`chapter_time` of every chapter, in reading order, with a row of unknown minutes
    for each chapter of :data:`PLANNED` whose source is not in ``book_dir`` yet."""
    times = [chapter_time(source) for source in chapters(book_dir)]
    have = {t.number for t in times}
    times += [
        ChapterTime(number, f"Chapter {int(number)}. {title}", math.nan, math.nan)
        for number, title in PLANNED.items()
        if number not in have
    ]
    return sorted(times, key=lambda t: t.number)


def plan_sessions(
    times: list[ChapterTime],
    session_minutes: float = SESSION_MINUTES,
    discussion_minutes: float = DISCUSSION_MINUTES,
    parts: tuple[tuple[str, ...], ...] | None = None,
    own_session: tuple[str, ...] = OWN_SESSION,
) -> list[list[ChapterTime]]:
    """Pack chapters, in order, into sessions whose reading and running fit in
    ``session_minutes - discussion_minutes``. Chapters of one of ``parts`` (default
    :data:`PARTS`; a chapter in none is a part of its own) join the current session only all
    together and only if they fit; else they open a new session and fill it chapter by
    chapter. A chapter longer than the room gets a session of its own (the kit gives its
    reading path), and a chapter in ``own_session`` shares its session with none."""
    room = session_minutes - discussion_minutes
    if room <= 0:
        raise ValueError(f"no time left for chapters: {session_minutes=} {discussion_minutes=}")
    parts = PARTS if parts is None else parts
    groups: list[list[ChapterTime]] = []
    for t in times:
        part = next((p for p in parts if t.number in p), (t.number,))
        if groups and groups[-1][0].number in part and t.number not in own_session:
            groups[-1].append(t)
        else:
            groups.append([t])
    sessions: list[list[ChapterTime]] = []

    def fits(session: list[ChapterTime], more: list[ChapterTime]) -> bool:
        alone = any(c.number in own_session for c in session + more)
        return not alone and sum(c.total for c in session + more) <= room

    for group in groups:
        if sessions and fits(sessions[-1], group):
            sessions[-1].extend(group)
            continue
        sessions.append([group[0]])
        for t in group[1:]:
            if fits(sessions[-1], [t]):
                sessions[-1].append(t)
            else:
                sessions.append([t])
    return sessions


def _minutes(x: float, digits: int = 0) -> str:
    return "not measured" if math.isnan(x) else f"{x:.{digits}f}"


def _short(title: str) -> str:
    """'Chapter 1. The environment' -> 'The environment'."""
    return re.sub(r"^Chapter \d+\.\s*", "", title)


def course_plan_table(
    book_dir: Path | None = None,
    session_minutes: float = SESSION_MINUTES,
    discussion_minutes: float = DISCUSSION_MINUTES,
) -> str:
    """The course plan as markdown: one row per session with its chapters, their reading and
    run minutes (measured, see :func:`chapter_time`) and the session's total, and a note where a
    session is longer than ``session_minutes`` (its reading then goes before the class) or a
    chapter is not measured yet."""
    times = chapter_times_all(book_dir)
    room = session_minutes - discussion_minutes
    lines = [
        "| session | chapters | reading (min) | running (min) | total (min) | note |",
        "|---|---|---|---|---|---|",
    ]
    for n, session in enumerate(plan_sessions(times, session_minutes, discussion_minutes), 1):
        reading = sum(t.reading for t in session)
        running = sum(t.running for t in session)
        total = sum(t.total for t in session)
        if any(math.isnan(t.reading) for t in session):
            note = "not in this checkout yet: size it from its notebook once executed"
        elif any(math.isnan(t.running) for t in session):
            note = "never executed: the total is its reading alone until the book is run"
        elif total > room:
            note = (
                f"over {room:.0f} minutes: students read the chapter before class "
                f"({reading:.0f} min) and the session runs it and discusses it"
            )
        else:
            note = f"{session_minutes - total:.0f} min left for discussion and exercises"
        names = "; ".join(f"{t.number} {_short(t.title)}" for t in session)
        lines.append(
            f"| {n} | {names} | {_minutes(reading)} | {_minutes(running, 1)} | "
            f"{_minutes(total) if not math.isnan(reading) else 'not measured'} | {note} |"
        )
    return "\n".join(lines)


def update_course_plan(page: Path | None = None, book_dir: Path | None = None) -> None:
    """Write :func:`course_plan_table` between the plan markers of ``page`` (default: the
    teacher's kit, ``book/README.md``); a page without both markers is a ValueError."""
    page = Path(page or repo_root() / "book" / "README.md")
    text = page.read_text()
    if PLAN_START not in text or PLAN_END not in text:
        raise ValueError(f"{page} has no {PLAN_START} ... {PLAN_END} markers")
    head, rest = text.split(PLAN_START, 1)
    _, tail = rest.split(PLAN_END, 1)
    table = course_plan_table(book_dir)
    page.write_text(f"{head}{PLAN_START}\n{table}\n{PLAN_END}{tail}")


if __name__ == "__main__":  # python -m plancomm.course: refresh the kit's plan
    update_course_plan()
    print(course_plan_table())
