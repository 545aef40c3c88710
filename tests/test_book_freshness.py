"""The committed notebooks come from today's sources: each one's stamped digest equals the
digest of its chapter and the package now; a changed chapter or module is caught."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from plancomm.book import chapters, source_digest, stale_chapters

ROOT = Path(__file__).resolve().parents[1]


def test_every_committed_notebook_comes_from_todays_sources():
    problems = stale_chapters()
    assert not problems, "\n".join(problems)


def test_a_changed_chapter_or_module_makes_its_notebook_stale(tmp_path):
    book, package = tmp_path / "book", tmp_path / "plancomm"
    shutil.copytree(ROOT / "src" / "plancomm", package,
                    ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
    book.mkdir()
    first = chapters()[0]
    for suffix in (".py", ".ipynb"):
        shutil.copy(first.with_suffix(suffix), book / first.with_suffix(suffix).name)
    chapter, notebook = book / first.name, book / first.with_suffix(".ipynb").name
    stamped = json.loads(notebook.read_text())
    stamped["metadata"]["plancomm"] = {"source_digest": source_digest(chapter, package)}
    notebook.write_text(json.dumps(stamped))
    assert stale_chapters(book, package) == []
    chapter.write_text(chapter.read_text() + "\n# %%\nprint('one more cell')\n")
    (problem,) = stale_chapters(book, package)
    assert notebook.name in problem and f"--only {first.name[:2]}" in problem
    chapter.write_text((ROOT / "book" / first.name).read_text())  # back as it was
    assert stale_chapters(book, package) == []
    module = package / "names.py"
    module.write_text(module.read_text() + "\n# a comment is a change too\n")
    assert len(stale_chapters(book, package)) == 1


def test_stored_progress_bars_keep_their_last_state_only():
    import nbformat

    from plancomm.book import clean_outputs, terminal_text

    assert terminal_text("\rrun:  10%|#\rrun: 100%|##########|\n") == "run: 100%|##########|\n"
    assert terminal_text("\rbar 5%\r      \r\x1b[A") == ""  # a cleared bar leaves nothing
    assert terminal_text("a long line\rshort") == "shortg line"  # overwritten from the left
    cell = nbformat.v4.new_code_cell("x")
    cell.outputs = [
        nbformat.v4.new_output("stream", name="stderr", text="\rtrain: 0%"),
        nbformat.v4.new_output("stream", name="stderr", text="\rtrain: 50%"),
        nbformat.v4.new_output("stream", name="stderr", text="\rtrain: 100%\n"),
        nbformat.v4.new_output("stream", name="stdout", text="success 91.7%\n"),
        nbformat.v4.new_output("stream", name="stderr", text="\rleft: 3%\r        \r"),
    ]
    nb = nbformat.v4.new_notebook(cells=[cell])
    assert clean_outputs(nb) == 3
    assert [(o["name"], o["text"]) for o in nb.cells[0].outputs] == [
        ("stderr", "train: 100%\n"), ("stdout", "success 91.7%\n")]


def test_the_student_edition_drops_every_solution_and_nothing_else(tmp_path, capsys):
    import nbformat
    from _helpers import run_cli

    from plancomm.book import STUDENT_NOTE, chapters

    code, out, _ = run_cli(["book", "--student", tmp_path], capsys)
    assert code == 0 and "solutions removed" in out
    total = 0
    for source in chapters():
        book = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
        student = nbformat.read(tmp_path / f"{source.stem}.ipynb", as_version=4)
        expected = sum(c.source.count("<summary>Solution</summary>") for c in book.cells)
        total += expected
        assert sum(c.source.count(STUDENT_NOTE) for c in student.cells) == expected
        assert not any("<summary>Solution</summary>" in c.source for c in student.cells)
        assert [c.get("outputs") for c in student.cells] == [c.get("outputs") for c in book.cells]
    assert total >= 10  # the book has exercises with solutions to remove


def test_the_teachers_kit_lists_every_chapters_run_time(tmp_path):
    from plancomm.book import RUNTIMES_END, RUNTIMES_START, chapters, update_runtimes

    page = tmp_path / "kit.md"
    page.write_text(f"# Kit\n{RUNTIMES_START}\nold\n{RUNTIMES_END}\nafter\n")
    update_runtimes(page)
    text = page.read_text()
    assert "old" not in text and text.endswith("after\n")
    assert all(f"({c.stem}.ipynb)" in text for c in chapters())
    page.write_text("no markers")
    with pytest.raises(ValueError, match="has no <!-- runtimes:start -->"):
        update_runtimes(page)
