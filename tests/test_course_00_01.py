"""The course plan of the teacher's kit (``plancomm.course``): chapters are sized from their
measured reading and run minutes and packed, in order, into sessions that leave time to talk."""

import math

import jupytext
import nbformat
import pytest

from plancomm.book import reading_minutes
from plancomm.course import (
    PLAN_END,
    PLAN_START,
    ChapterTime,
    chapter_time,
    chapter_times_all,
    course_plan_table,
    plan_sessions,
    update_course_plan,
)


def _t(number: str, reading: float, running: float = 0.0) -> ChapterTime:
    return ChapterTime(number, f"Chapter {int(number)}. Title {number}", reading, running)


def _numbers(sessions):
    return [[t.number for t in s] for s in sessions]


def test_sessions_pack_chapters_in_order_within_the_room_left_for_discussion():
    times = [_t("00", 20, 1), _t("01", 40, 5), _t("02", 50), _t("03", 10), _t("04", 30)]
    # room = 90 - 15 = 75; chapter by chapter: 00+01 = 66 fits, +02 does not; 02+03 = 60, +04
    # = 90 does not
    assert _numbers(plan_sessions(times, parts=())) == [["00", "01"], ["02", "03"], ["04"]]
    # a longer session takes more chapters
    assert _numbers(plan_sessions(times, session_minutes=200, parts=())) == [
        ["00", "01", "02", "03", "04"]
    ]


def test_the_chapters_of_a_part_stay_together_where_they_fit():
    times = [_t("00", 20, 1), _t("01", 40, 5), _t("02", 50), _t("03", 10), _t("04", 30)]
    parts = (("00", "01"), ("02",), ("03", "04"))
    # 03 would fit beside 02, but its part (03, 04) does not: it opens a session
    assert _numbers(plan_sessions(times, parts=parts)) == [["00", "01"], ["02"], ["03", "04"]]
    # a part longer than a session is split, chapter by chapter
    long = [_t("03", 60), _t("04", 30)]
    assert _numbers(plan_sessions(long, parts=parts)) == [["03"], ["04"]]
    # the default parts keep the book's pairs together
    book = [_t(n, 10) for n in ("00", "01", "02", "03", "04", "05", "06", "07", "08", "09")]
    assert _numbers(plan_sessions(book, session_minutes=40, discussion_minutes=10)) == [
        ["00", "01", "02"],
        ["03", "04"],
        ["05", "06"],
        ["07", "08"],
        ["09"],
    ]


def test_a_long_chapter_has_a_session_of_its_own_and_the_last_chapter_shares_none():
    times = [_t("00", 10), _t("01", 120), _t("02", 10), _t("09", 5)]
    assert _numbers(plan_sessions(times, parts=())) == [["00"], ["01"], ["02"], ["09"]]
    assert _numbers(plan_sessions(times, parts=(), own_session=())) == [
        ["00"],
        ["01"],
        ["02", "09"],
    ]
    with pytest.raises(ValueError, match="no time left"):
        plan_sessions(times, session_minutes=10, discussion_minutes=10)


def _book(tmp_path, chapters: dict[str, tuple[str, float | None]]):
    """A book folder: for each stem, a source with a title and ``words`` words of prose, and a
    notebook stamped with its run seconds (None: no notebook)."""
    book = tmp_path / "book"
    book.mkdir()
    for stem, (words, seconds) in chapters.items():
        number = int(stem[:2])
        text = f"# %% [markdown]\n# # Chapter {number}. About {stem}\n#\n# {words}\n"
        (book / f"{stem}.py").write_text(text)
        if seconds is not None:
            nb = jupytext.read(book / f"{stem}.py")
            nb.metadata["plancomm"] = {"budget": "quick", "seconds": seconds, "cpus": 2}
            nbformat.write(nb, book / f"{stem}.ipynb")
    return book


def test_chapter_time_reads_the_source_and_the_stamp(tmp_path):
    book = _book(tmp_path, {"00_a": ("word " * 300, 120), "01_b": ("word " * 30, None)})
    a, b = chapter_time(book / "00_a.py"), chapter_time(book / "01_b.py")
    assert a.number == "00" and a.title == "Chapter 0. About 00_a"
    assert a.reading == pytest.approx(reading_minutes(jupytext.read(book / "00_a.py")))
    assert a.reading > 2 and a.running == pytest.approx(2.0)
    assert math.isnan(b.running) and b.total == pytest.approx(b.reading)


def test_the_plan_names_a_planned_chapter_that_is_not_written_yet(tmp_path):
    book = _book(tmp_path, {"00_a": ("word " * 300, 60)})
    numbers = [t.number for t in chapter_times_all(book)]
    assert numbers == ["00", "09"]
    table = course_plan_table(book)
    rows = [line for line in table.splitlines() if line.startswith("| ") and "session" not in line]
    assert len(rows) == 2
    assert rows[0].startswith("| 1 | 00 About 00_a |")
    assert "09 Plans versus percepts" in rows[1] and "not measured" in rows[1]


def test_a_chapter_never_executed_is_sized_by_its_reading_and_says_so(tmp_path):
    book = _book(tmp_path, {"00_a": ("word " * 150, 60), "09_b": ("word " * 300, None)})
    rows = course_plan_table(book).splitlines()[2:]
    assert len(rows) == 2 and "09 About 09_b" in rows[1]
    assert "never executed" in rows[1] and "| 2 | not measured | 2 |" in rows[1]


def test_a_session_over_its_length_says_its_reading_goes_before_class(tmp_path):
    long_words = "word " * (150 * 100)  # 100 minutes of reading
    book = _book(tmp_path, {"00_a": ("word " * 150, 60), "01_b": (long_words, 600)})
    rows = course_plan_table(book).splitlines()[2:]
    assert "min left for discussion" in rows[0]
    assert "before class" in rows[1] and "| 110 |" in rows[1]  # 100 reading + 10 running


def test_update_course_plan_writes_between_the_markers(tmp_path):
    book = _book(tmp_path, {"00_a": ("word " * 150, 60)})
    page = tmp_path / "README.md"
    page.write_text(f"# Kit\n\n{PLAN_START}\nold\n{PLAN_END}\n\nafter\n")
    update_course_plan(page, book)
    text = page.read_text()
    assert "old" not in text and text.endswith("after\n")
    assert course_plan_table(book) in text
    page.write_text("no markers")
    with pytest.raises(ValueError, match="markers"):
        update_course_plan(page, book)
