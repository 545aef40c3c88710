"""Re-executing the book: every ``book/*.py`` chapter is run at a budget and written, with its
outputs, to its paired ``.ipynb`` (``python -m plancomm book``)."""

from __future__ import annotations

import os
import time
from pathlib import Path

from .budgets import ENV_VAR, get_budget
from .paths import repo_root


def chapters(book_dir: Path | None = None) -> list[Path]:
    """The chapter sources, ``book/NN_*.py``, in reading order."""
    book_dir = book_dir or repo_root() / "book"
    return sorted(p for p in book_dir.glob("[0-9][0-9]_*.py"))


def execute_chapter(source: Path, budget: str, timeout: int = 3600) -> float:
    """Execute one chapter at ``budget`` in its own folder and write ``source.ipynb`` with the
    outputs, keeping the jupytext pairing. Returns the wall-clock seconds it took."""
    import jupytext
    from nbclient import NotebookClient

    get_budget(budget)  # validate before spending any time
    notebook = jupytext.read(source)
    notebook.metadata.setdefault("kernelspec", {
        "name": "python3", "display_name": "Python 3", "language": "python",
    })  # fmt: skip
    # The pairing is declared once, in jupytext.toml, not in each notebook's metadata.
    notebook.metadata.get("jupytext", {}).pop("formats", None)
    previous = os.environ.get(ENV_VAR)
    os.environ[ENV_VAR] = budget
    start = time.perf_counter()
    try:
        NotebookClient(
            notebook, timeout=timeout, kernel_name="python3",
            resources={"metadata": {"path": str(source.parent)}},
        ).execute()  # fmt: skip
    finally:
        if previous is None:
            os.environ.pop(ENV_VAR, None)
        else:
            os.environ[ENV_VAR] = previous
    jupytext.write(notebook, source.with_suffix(".ipynb"))
    return time.perf_counter() - start
