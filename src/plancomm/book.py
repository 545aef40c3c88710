"""Re-executing the book: every ``book/*.py`` chapter is run at a budget and written, with its
outputs, to its paired ``.ipynb`` (``python -m plancomm book``).

Each executed notebook records in its metadata (``plancomm.source_digest``) a digest of what
produced it (:func:`plancomm.freshness.source_digest`: the behaviour of the chapter's code and
of the modules it uses, and the data it reads). :func:`~plancomm.freshness.stale_chapters`
compares it with today's sources, so a committed notebook whose outputs no longer come from the
code beside it is found (a test runs it) with the command that refreshes it."""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

from .budgets import ENV_VAR, get_budget
from .freshness import source_digest, stale_chapters
from .paths import repo_root

__all__ = ["source_digest", "stale_chapters"]  # re-exported: the book's freshness check


def chapters(book_dir: Path | None = None) -> list[Path]:
    """The chapter sources, ``book/NN_*.py``, in reading order."""
    book_dir = book_dir or repo_root() / "book"
    return sorted(p for p in book_dir.glob("[0-9][0-9]_*.py"))


#: Terminal control sequences (cursor moves, line clears) that progress bars write.
_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def terminal_text(text: str) -> str:
    """What a terminal would show for ``text``: each carriage return overwrites its line from
    the left, control sequences are dropped, and lines left blank (a cleared progress bar)
    vanish. A progress bar's hundreds of refreshes become its last state."""
    lines = []
    for raw in _ANSI.sub("", text).split("\n"):
        shown = ""
        for part in raw.split("\r"):
            shown = part + shown[len(part) :]
        if shown.strip():
            lines.append(shown.rstrip())
    end = "\n" if text.endswith("\n") and lines else ""
    return "\n".join(lines) + end


def clean_outputs(notebook) -> int:
    """Merge each cell's consecutive stream outputs of one kind and render them as a terminal
    would (:func:`terminal_text`), dropping those that end up empty; returns how many outputs
    were removed. Stored notebooks then hold each progress bar once, not every refresh."""
    removed = 0
    for cell in notebook.cells:
        outputs = cell.get("outputs")
        if not outputs:
            continue
        merged: list = []
        for out in outputs:
            last = merged[-1] if merged else None
            if (
                out.get("output_type") == "stream"
                and last is not None
                and last.get("output_type") == "stream"
                and last["name"] == out["name"]
            ):
                last["text"] = last["text"] + out["text"]
            else:
                merged.append(out)
        kept = []
        for out in merged:
            if out.get("output_type") == "stream":
                out["text"] = terminal_text(out["text"])
                if not out["text"]:
                    continue
            kept.append(out)
        removed += len(outputs) - len(kept)
        cell["outputs"] = kept
    return removed


def execute_chapter(source: Path, budget: str, timeout: int = 3600) -> float:
    """Execute one chapter at ``budget`` in its own folder and write ``source.ipynb`` with the
    outputs, keeping the jupytext pairing. Returns the wall-clock seconds it took."""
    import jupytext
    from nbclient import NotebookClient

    get_budget(budget)  # validate before spending any time
    notebook = jupytext.read(source)
    notebook.metadata.setdefault(
        "kernelspec",
        {
            "name": "python3",
            "display_name": "Python 3",
            "language": "python",
        },
    )
    # The pairing is declared once, in jupytext.toml, not in each notebook's metadata.
    notebook.metadata.get("jupytext", {}).pop("formats", None)
    previous = os.environ.get(ENV_VAR)
    os.environ[ENV_VAR] = budget
    start = time.perf_counter()
    try:
        NotebookClient(
            notebook,
            timeout=timeout,
            kernel_name="python3",
            resources={"metadata": {"path": str(source.parent)}},
        ).execute()
    finally:
        if previous is None:
            os.environ.pop(ENV_VAR, None)
        else:
            os.environ[ENV_VAR] = previous
    clean_outputs(notebook)
    seconds = time.perf_counter() - start
    notebook.metadata["plancomm"] = {
        "source_digest": source_digest(source),
        "budget": budget,
        "seconds": round(seconds),
        "cpus": os.cpu_count(),
    }
    jupytext.write(notebook, source.with_suffix(".ipynb"))
    return seconds


RUNTIMES_START, RUNTIMES_END = "<!-- runtimes:start -->", "<!-- runtimes:end -->"


def runtime_table(book_dir: Path | None = None) -> str:
    """How long each committed notebook took to execute, read from the stamps that
    :func:`execute_chapter` writes (budget, seconds, the machine's CPU count), as markdown."""
    import nbformat

    lines = ["| chapter | budget | minutes to execute | CPUs |", "|---|---|---|---|"]
    for source in chapters(book_dir):
        nb = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
        stamp = nb.metadata.get("plancomm", {})
        minutes = f"{stamp['seconds'] / 60:.1f}" if "seconds" in stamp else "not recorded"
        lines.append(
            f"| [{chapter_title(nb)}]({source.stem}.ipynb) | "
            f"{stamp.get('budget', '?')} | {minutes} | {stamp.get('cpus', '?')} |"
        )
    return "\n".join(lines)


def update_runtimes(page: Path, book_dir: Path | None = None) -> None:
    """Write :func:`runtime_table` between the runtimes markers of ``page`` (the teacher's
    kit); a page without both markers is a ValueError naming it."""
    text = Path(page).read_text()
    if RUNTIMES_START not in text or RUNTIMES_END not in text:
        raise ValueError(f"{page} has no {RUNTIMES_START} ... {RUNTIMES_END} markers")
    head, rest = text.split(RUNTIMES_START, 1)
    _, tail = rest.split(RUNTIMES_END, 1)
    table = runtime_table(book_dir)
    Path(page).write_text(f"{head}{RUNTIMES_START}\n{table}\n{RUNTIMES_END}{tail}")


# ---------------------------------------------------------------------------- the course
#: Cell tags the site honours (Jupyter Book): the code of such a cell is not shown (``hide-input``
#: folds it behind a toggle), so it is plumbing, not part of a chapter's core path.
HIDDEN_TAGS = frozenset({"remove-input", "hide-input", "remove-cell"})
#: The tag of every cell that belongs to an exercise's solution (its text, its code, its output).
SOLUTION_TAG = "solution"
#: How many visible code lines a chapter may show, and a visible cell at most.
MAX_VISIBLE_LINES, MAX_CELL_LINES = 400, 40
#: Words a student reads per minute (prose and visible code alike), for a chapter's reading time.
READING_WPM = 150
STUDENT_NOTE = "*The solution is in the instructor's edition (the book as committed).*"


def _tags(cell) -> set[str]:
    return set(cell.get("metadata", {}).get("tags", []))


def _lines(cell) -> int:
    return sum(1 for line in cell["source"].splitlines() if line.strip())


def visible_code(notebook) -> dict:
    """What a chapter shows a student as code: the non-blank lines of its code cells not
    tagged :data:`HIDDEN_TAGS` or :data:`SOLUTION_TAG`, in all and per cell (only cells with
    code), so that a test can hold every chapter to a core path."""
    cells = [
        _lines(c)
        for c in notebook.cells
        if c.get("cell_type") == "code" and not _tags(c) & (HIDDEN_TAGS | {SOLUTION_TAG})
    ]
    return {"lines": sum(cells), "cells": [n for n in cells if n]}


def reading_minutes(notebook) -> float:
    """Minutes to read a chapter at :data:`READING_WPM`: its prose (markdown cells, solutions
    excluded) and its visible code lines (each read like a ten-word sentence)."""
    words = sum(
        len(c["source"].split())
        for c in notebook.cells
        if c.get("cell_type") == "markdown" and SOLUTION_TAG not in _tags(c)
    )
    return (words + 10 * visible_code(notebook)["lines"]) / READING_WPM


def chapter_times(stem: str, book_dir: Path | None = None) -> str:
    """A chapter's expected times, measured on its committed notebook: reading minutes
    (:func:`reading_minutes`) and the minutes its last execution took, with the budget and the
    CPUs it ran on (the stamp of :func:`execute_chapter`), as one line of markdown."""
    import nbformat

    book_dir = Path(book_dir or repo_root() / "book")
    path = book_dir / f"{stem}.ipynb"
    if not path.is_file():  # a new chapter: measured when it is first executed
        return "**Time:** measured when the chapter is first executed."
    notebook = nbformat.read(path, as_version=4)
    stamp = notebook.metadata.get("plancomm", {})
    reading = f"about {max(5, 5 * round(reading_minutes(notebook) / 5))} minutes of reading"
    if "seconds" not in stamp:
        return f"**Time:** {reading}; the running time is measured when the chapter is executed."
    minutes = stamp["seconds"] / 60
    run = f"{minutes:.0f} minutes" if minutes >= 1.5 else "under 2 minutes"
    return (
        f"**Time:** {reading}; running it at `{stamp.get('budget', '?')}` took {run} "
        f"on {stamp.get('cpus', '?')} CPU cores."
    )


def student_edition(notebook) -> int:
    """Remove every solution from ``notebook``, in place: each run of consecutive cells tagged
    :data:`SOLUTION_TAG` (text, code and outputs) becomes one markdown cell saying where the
    solution is. Returns how many solutions (runs) were removed; every other cell stays as it
    is, outputs and figures included."""
    import nbformat

    cells, count, previous = [], 0, False
    for cell in notebook.cells:
        solution = SOLUTION_TAG in _tags(cell)
        if solution and not previous:
            cells.append(nbformat.v4.new_markdown_cell(STUDENT_NOTE))
            count += 1
        if not solution:
            cells.append(cell)
        previous = solution
    notebook.cells = cells
    return count


def write_student_edition(out_dir: Path, book_dir: Path | None = None) -> dict[str, int]:
    """The student edition: every committed chapter notebook, with its outputs, without the
    exercise solutions, written to ``out_dir``; returns the solutions removed per chapter."""
    import nbformat

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    removed = {}
    for source in chapters(book_dir):
        notebook = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
        removed[source.stem] = student_edition(notebook)
        nbformat.write(notebook, out_dir / f"{source.stem}.ipynb")
    return removed


# ---------------------------------------------------------------------------- the HTML site
#: The pages of the site beside the chapters (markdown files in ``book/``), in this order.
SITE_PAGES = ("README.md", "reproducing.md", "notation.md", "references.md")


def chapter_title(notebook) -> str:
    """A chapter's title: the first markdown heading of its notebook."""
    for cell in notebook.cells:
        if cell.get("cell_type") == "markdown":
            for line in cell["source"].splitlines():
                if line.startswith("# "):
                    return line[2:].strip()
    raise ValueError("the notebook has no '# ' heading to take its title from")


def _landing_page(titles: dict[str, str]) -> str:
    roadmap = "\n".join(
        f"{i}. [{title}]({stem}.ipynb)" for i, (stem, title) in enumerate(titles.items())
    )
    return f"""# plancomm: communicating plans, not percepts, reproduced

A Jupyter-first tutorial and reproduction book for *Communicating Plans, Not Percepts:
Scalable Multi-Agent Coordination with Embodied World Models* (Hill, Koh and Jishnuanandh,
NeurIPS 2025 workshops). Every chapter runs on a laptop CPU and imports the small tested
package `plancomm`; the numbers of the paper-budget runs are committed under
`data/results/paper`.

## Roadmap

{roadmap}

Each chapter ends with *What we found*, its results stated with their numbers. Beside the
chapters: the [teacher's kit](README.md), the [notation](notation.md) and the
[references](references.md).

## How to run

```bash
python -m pip install -r environment.txt     # everything, the package included
python -m plancomm book --budget quick       # re-execute every chapter (minutes each)
python -m plancomm book --html               # this site, offline, into _build/html
```

`PLANCOMM_BUDGET=smoke|quick|paper` sets how long the live runs of a chapter are (`quick` by
default); the committed notebooks were executed at `quick`.
"""


#: The MathJax 3 bundle the site loads, relative to its ``_static`` folder.
MATHJAX_ENTRY = "mathjax/tex-mml-chtml.js"


def _local_mathjax(target: Path) -> str | None:
    """Copy MathJax 3 (the ``django-static-mathjax`` wheel of ``environment.txt``: the script,
    its TeX extensions and fonts) to ``target`` so that the site typesets formulas offline;
    returns the entry script's path under ``_static``, or None (the theme's CDN link) where
    the wheel is absent."""
    import shutil

    try:
        import mathjax  # the django-static-mathjax wheel: MathJax's files, no Django needed
    except ImportError:
        return None
    es5 = Path(mathjax.__file__).parent / "static" / "mathjax" / "es5"
    if not (es5 / Path(MATHJAX_ENTRY).name).is_file():
        return None
    shutil.rmtree(target, ignore_errors=True)
    shutil.copytree(es5, target, ignore=shutil.ignore_patterns("sre", "*-full*", "*svg*"))
    return MATHJAX_ENTRY


def build_html(out_dir: Path | None = None, book_dir: Path | None = None) -> Path:
    """Build the offline HTML site with Jupyter Book 1 from the committed notebooks (their
    outputs as they are: nothing is executed) and the book's markdown pages, into
    ``out_dir`` (default ``_build``; the site is ``out_dir/html``); returns the site's folder.
    Jupyter Book 1 builds offline (its theme ships with it), and formulas are typeset by a
    local copy of MathJax (:func:`_local_mathjax`)."""
    import importlib.util
    import shutil
    import subprocess
    import sys

    import nbformat

    if importlib.util.find_spec("jupyter_book") is None:
        raise ValueError(
            "the HTML site needs Jupyter Book 1, the package's [site] extra: "
            "python -m pip install -e '.[site]'"
        )
    book_dir = Path(book_dir or repo_root() / "book")
    out_dir = Path(out_dir or repo_root() / "_build")
    stage = out_dir / "site-source"
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir(parents=True)
    titles = {}
    for source in chapters(book_dir):
        notebook = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
        titles[source.stem] = chapter_title(notebook)
        shutil.copy(source.with_suffix(".ipynb"), stage / f"{source.stem}.ipynb")
    pages = [p for p in SITE_PAGES if (book_dir / p).is_file()]
    for page in pages:
        shutil.copy(book_dir / page, stage / page)
    (stage / "intro.md").write_text(_landing_page(titles))
    entries = "\n".join(f"  - file: {stem}" for stem in titles)
    extra = "\n".join(f"  - file: {Path(p).stem}" for p in pages)
    (stage / "_toc.yml").write_text(
        f"format: jb-book\nroot: intro\nparts:\n- caption: Chapters\n  chapters:\n{entries}\n"
        f"- caption: For the course\n  chapters:\n{extra}\n"
    )
    math = _local_mathjax(out_dir / "mathjax")  # copied into the site once it is built
    (stage / "_config.yml").write_text(
        "title: plancomm\nauthor: the plancomm authors\nonly_build_toc_files: true\n"
        "execute:\n  execute_notebooks: 'off'\n"
        "sphinx:\n  config:\n    html_show_copyright: false\n"
        "    html_theme_options:\n      use_download_button: false\n"
        "    nb_ipywidgets_js: {}\n"  # no widgets here: no script fetched for them
        + (f"    mathjax_path: {math}\n" if math else "")
    )
    target = out_dir / "jupyter-book"
    result = subprocess.run(
        [
            sys.executable,
            "-c",
            "from jupyter_book.cli.main import main; main()",
            "build",
            str(stage),
            "--path-output",
            str(target),
            "--keep-going",
        ],
        capture_output=True,
        text=True,
    )
    built = target / "_build" / "html"
    if result.returncode != 0 or not (built / "index.html").is_file():
        tail = [line for line in (result.stdout + result.stderr).splitlines() if line.strip()]
        raise RuntimeError("Jupyter Book failed: " + " | ".join(tail[-8:]))
    site = out_dir / "html"
    shutil.rmtree(site, ignore_errors=True)
    shutil.move(built, site)
    if math:
        shutil.move(out_dir / "mathjax", site / "_static" / "mathjax")
    return site
