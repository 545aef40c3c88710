"""The book as a course: every chapter holds to a core path (visible code it can be read in),
opens with objectives and times, ends with what it found, and its solutions live in tagged cells
that the student edition removes with their outputs."""

import re

import nbformat
import pytest

from plancomm.book import (
    MAX_CELL_LINES,
    MAX_VISIBLE_LINES,
    SOLUTION_TAG,
    STUDENT_NOTE,
    chapter_times,
    chapters,
    reading_minutes,
    student_edition,
    visible_code,
)

CHAPTERS = chapters()


def _read(source):
    import jupytext

    return jupytext.read(source)


def _cell(kind: str, text: str, tags=()):
    make = nbformat.v4.new_code_cell if kind == "code" else nbformat.v4.new_markdown_cell
    cell = make(text)
    if tags:
        cell.metadata["tags"] = list(tags)
    return cell


def test_visible_code_counts_only_what_the_site_shows():
    nb = nbformat.v4.new_notebook(
        cells=[
            _cell("code", "a = 1\n\nb = 2\n"),
            _cell("code", "x = 1\ny = 2\nz = 3\n", ["remove-input"]),
            _cell("code", "s = 1\n", [SOLUTION_TAG]),
            _cell("markdown", "some words here"),
        ]
    )
    assert visible_code(nb) == {"lines": 2, "cells": [2]}
    assert reading_minutes(nb) == pytest.approx((3 + 20) / 150)


def test_the_student_edition_removes_solution_cells_and_their_outputs():
    out = nbformat.v4.new_output("stream", name="stdout", text="the answer is 42\n")
    nb = nbformat.v4.new_notebook(
        cells=[
            _cell("markdown", "**Exercise 1.** Why?"),
            _cell("markdown", "Because 42.", [SOLUTION_TAG]),
            _cell("code", "print(42)", [SOLUTION_TAG]),
            _cell("markdown", "**Exercise 2.** How?"),
            _cell("code", "print('shown')"),
            _cell("markdown", "Like so.", [SOLUTION_TAG]),
        ]
    )
    nb.cells[2].outputs = [out]
    assert student_edition(nb) == 2
    texts = [c.source for c in nb.cells]
    assert texts == [
        "**Exercise 1.** Why?",
        STUDENT_NOTE,
        "**Exercise 2.** How?",
        "print('shown')",
        STUDENT_NOTE,
    ]
    assert not any(c.get("outputs") for c in nb.cells)


@pytest.mark.parametrize("source", CHAPTERS, ids=[c.stem for c in CHAPTERS])
def test_each_chapter_is_a_core_path(source):
    shown = visible_code(_read(source))
    assert shown["lines"] <= MAX_VISIBLE_LINES, f"{shown['lines']} visible code lines"
    long = [n for n in shown["cells"] if n > MAX_CELL_LINES]
    assert not long, f"visible cells over {MAX_CELL_LINES} lines: {long}"


@pytest.mark.parametrize("source", CHAPTERS, ids=[c.stem for c in CHAPTERS])
def test_each_chapter_opens_with_objectives_and_times_and_ends_with_findings(source):
    nb = _read(source)
    opening = " ".join(c.source for c in nb.cells[:4])
    assert "Objectives" in opening, "no learning objectives in the first cells"
    assert f'chapter_times("{source.stem}")' in opening, "no measured times in the first cells"
    headings = [
        c.source for c in nb.cells if c.cell_type == "markdown" and "What we found" in c.source
    ]
    assert headings, "no 'What we found'"
    assert chapter_times(source.stem).startswith("**Time:**")


@pytest.mark.parametrize("source", CHAPTERS, ids=[c.stem for c in CHAPTERS])
def test_every_solution_is_a_tagged_cell(source):
    nb = _read(source)
    loose = [
        c.source[:60]
        for c in nb.cells
        if re.search(r"<summary>\s*Solution", c.source)
        and SOLUTION_TAG not in c.metadata.get("tags", [])
    ]
    assert not loose, f"solutions outside cells tagged {SOLUTION_TAG!r}: {loose}"


def test_the_student_edition_keeps_no_solution_text_or_output(tmp_path, capsys):
    from _helpers import run_cli

    code, out, _ = run_cli(["book", "--student", tmp_path], capsys)
    assert code == 0 and "solutions removed" in out
    total = 0
    for source in CHAPTERS:
        book = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
        student = nbformat.read(tmp_path / f"{source.stem}.ipynb", as_version=4)
        solutions = [c for c in book.cells if SOLUTION_TAG in c.metadata.get("tags", [])]
        total += len(solutions)
        kept = {c.source for c in student.cells}
        leaked_outputs = {
            str(o.get("text", o.get("data", ""))) for c in solutions for o in c.get("outputs", [])
        } & {
            str(o.get("text", o.get("data", "")))
            for c in student.cells
            for o in c.get("outputs", [])
        }
        assert not [c.source[:60] for c in solutions if c.source in kept]
        assert not leaked_outputs
        assert not any(SOLUTION_TAG in c.metadata.get("tags", []) for c in student.cells)
    assert total >= 10  # the book has exercises with solutions to remove


@pytest.mark.slow
@pytest.mark.parametrize("source", CHAPTERS, ids=[c.stem for c in CHAPTERS])
def test_the_student_edition_executes_at_smoke(source, tmp_path, monkeypatch):
    from nbclient import NotebookClient

    nb = _read(source)
    solution_code = [
        c for c in nb.cells if c.cell_type == "code" and SOLUTION_TAG in c.metadata.get("tags", [])
    ]
    if not student_edition(nb) or not solution_code:
        pytest.skip("its student edition runs the chapter's own code cells (executed by nbmake)")
    monkeypatch.setenv("PLANCOMM_BUDGET", "smoke")
    NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(source.parent)}}
    ).execute()


def test_the_readme_is_a_front_door():
    from plancomm.paths import repo_root

    root = repo_root()
    text = (root / "README.md").read_text()
    assert len(text.split()) <= 1000, f"{len(text.split())} words"
    assert "jupyter lab" in text and "python -m pytest" in text  # how to open it, how to test it
    for target in re.findall(r"\]\(([^)#]+)\)", text):  # every link and the figure exist
        assert (root / target).exists(), target
    assert "data/figures/headline.png" in text


def _names(source: str, ctx) -> set[str]:
    import ast

    tree = ast.parse(source)
    out = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ctx)}
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out.add(node.name) if ctx is not ast.Load else None
        if isinstance(node, (ast.Import, ast.ImportFrom)) and ctx is not ast.Load:
            out |= {(a.asname or a.name).split(".")[0] for a in node.names}
    return out


def _solution_leaks(cells) -> list:
    """(name, cell) pairs where a cell outside the solutions uses a name that only a solution
    cell before it defines: what would break once the student edition drops the solutions."""
    import ast

    defined, solution_only, needed = set(), set(), []
    for c in cells:
        if c.cell_type != "code":
            continue
        text = "\n".join(line for line in c.source.splitlines() if not line.startswith(("%", "!")))
        stores = _names(text, ast.Store)
        if SOLUTION_TAG in c.metadata.get("tags", []):
            solution_only |= stores - defined
            continue
        defined |= stores
        needed += [(n, c.source[:40]) for n in _names(text, ast.Load) & solution_only - defined]
    return needed


def test_a_name_only_a_solution_defines_is_found():
    cells = [
        _cell("code", "import numpy as np\nx = 1"),
        _cell("code", "answer = np.sqrt(x)", [SOLUTION_TAG]),
        _cell("code", "print(x)"),
        _cell("code", "print(answer)"),
    ]
    assert [n for n, _ in _solution_leaks(cells)] == ["answer"]


@pytest.mark.parametrize("source", CHAPTERS, ids=[c.stem for c in CHAPTERS])
def test_no_cell_of_the_student_edition_needs_a_name_only_a_solution_defines(source):
    needed = _solution_leaks(_read(source).cells)
    assert not needed, f"cells that use names only a solution cell defines: {needed}"
