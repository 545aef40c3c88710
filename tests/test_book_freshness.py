"""The committed notebooks come from today's sources: each one's stamped digest equals the
digest of what its outputs come from now (its code, the modules it uses, the data it reads);
a change of behaviour is caught, a docstring or comment is not a change."""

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


def _stamped_copy(tmp_path, chapter_index: int):
    """A copy of the package, of one chapter (stamped with its digest) and of a results folder
    with one experiment the chapter reads and one it does not."""
    book, package, results = tmp_path / "book", tmp_path / "plancomm", tmp_path / "results"
    shutil.copytree(
        ROOT / "src" / "plancomm", package, ignore=shutil.ignore_patterns("__pycache__")
    )
    book.mkdir()
    first = chapters()[chapter_index]
    for suffix in (".py", ".ipynb"):
        shutil.copy(first.with_suffix(suffix), book / first.with_suffix(suffix).name)
    chapter, notebook = book / first.name, book / first.with_suffix(".ipynb").name
    for name in ("table5", "plans"):
        (results / name / "run" / "seed0").mkdir(parents=True)
        (results / name / "run" / "seed0" / "result.json").write_text("{}")
    stamped = json.loads(notebook.read_text())
    stamped["metadata"]["plancomm"] = {"source_digest": source_digest(chapter, package, results)}
    notebook.write_text(json.dumps(stamped))
    assert stale_chapters(book, package, results) == []
    return book, package, results, chapter, notebook


def test_a_changed_chapter_makes_its_notebook_stale_but_a_comment_does_not(tmp_path):
    book, package, results, chapter, notebook = _stamped_copy(tmp_path, 0)
    original = chapter.read_text()
    chapter.write_text(original + "\n# %% [markdown]\n# More prose.\n\n# %%\n# a comment\n")
    assert stale_chapters(book, package, results) == []  # prose and comments run nothing
    chapter.write_text(original + "\n# %%\nprint('one more cell')\n")
    (problem,) = stale_chapters(book, package, results)
    assert notebook.name in problem and f"--only {chapter.name[:2]}" in problem
    chapter.write_text(original)
    assert stale_chapters(book, package, results) == []


def test_module_changes_count_by_behaviour_and_only_for_chapters_that_use_them(tmp_path):
    from plancomm.freshness import chapter_code, modules_used

    # chapter 01 (the environment) uses the environment but not the ambiguity log
    book, package, results, chapter, _ = _stamped_copy(tmp_path, 1)
    used = {p.name for p in modules_used(chapter_code(chapter), package)}
    assert {"core.py", "pettingzoo.py"} <= used and "ambiguities.py" not in used
    core = package / "env" / "core.py"
    text = core.read_text()
    core.write_text(text.replace('"""The grid world\'s dynamics', '"""The grid world\'s rules', 1))
    assert core.read_text() != text
    assert stale_chapters(book, package, results) == []  # a docstring edit: still fresh
    core.write_text(text.replace("# walls", "# the grid's walls"))
    assert stale_chapters(book, package, results) == []  # a comment: still fresh
    core.write_text(text.replace("STEP_PENALTY = -0.01", "STEP_PENALTY = -0.02"))
    assert len(stale_chapters(book, package, results)) == 1  # behaviour: stale
    core.write_text(text)
    amb = package / "ambiguities.py"
    amb.write_text(amb.read_text() + "\nX = 1\n")
    assert stale_chapters(book, package, results) == []  # a module it does not use


def test_new_data_stales_the_chapters_that_read_it_only(tmp_path):
    book, package, results, *_ = _stamped_copy(tmp_path, 0)  # the preface reads table5
    (results / "plans" / "run" / "seed1").mkdir()
    (results / "plans" / "run" / "seed1" / "result.json").write_text("{}")
    assert stale_chapters(book, package, results) == []
    (results / "table5" / "run" / "seed1").mkdir()
    (results / "table5" / "run" / "seed1" / "result.json").write_text("{}")
    assert len(stale_chapters(book, package, results)) == 1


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
        ("stderr", "train: 100%\n"),
        ("stdout", "success 91.7%\n"),
    ]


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
