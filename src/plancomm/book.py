"""Re-executing the book: every ``book/*.py`` chapter is run at a budget and written, with its
outputs, to its paired ``.ipynb`` (``python -m plancomm book``).

Each executed notebook records in its metadata (``plancomm.source_digest``) a digest of what
produced it: the chapter's source and every module of the package. :func:`stale_chapters`
compares it with today's sources, so a committed notebook whose outputs no longer come from the
code beside it is found (a test runs it) with the command that refreshes it."""

from __future__ import annotations

import hashlib
import os
import re
import time
from pathlib import Path

from .budgets import ENV_VAR, get_budget
from .paths import repo_root


def chapters(book_dir: Path | None = None) -> list[Path]:
    """The chapter sources, ``book/NN_*.py``, in reading order."""
    book_dir = book_dir or repo_root() / "book"
    return sorted(p for p in book_dir.glob("[0-9][0-9]_*.py"))


def source_digest(chapter: Path, package_dir: Path | None = None) -> str:
    """SHA-256 of a chapter's source and of every ``.py`` file of the package (path and
    bytes, in sorted order): what a notebook's outputs come from."""
    package_dir = package_dir or Path(__file__).resolve().parent
    h = hashlib.sha256()
    h.update(Path(chapter).read_bytes())
    for path in sorted(package_dir.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        h.update(path.relative_to(package_dir).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()


def stale_chapters(book_dir: Path | None = None, package_dir: Path | None = None) -> list[str]:
    """One line per chapter whose committed notebook does not come from today's sources
    (missing, never stamped, or stamped with another digest), naming the refresh command."""
    import json

    problems = []
    for source in chapters(book_dir):
        notebook = source.with_suffix(".ipynb")
        command = f"python -m plancomm book --budget quick --only {source.name[:2]}"
        if not notebook.is_file():
            problems.append(f"{notebook.name}: missing; run `{command}`")
            continue
        stamp = json.loads(notebook.read_text()).get("metadata", {}).get("plancomm", {})
        if stamp.get("source_digest") != source_digest(source, package_dir):
            why = "never stamped" if not stamp else "its chapter or the package changed since"
            problems.append(f"{notebook.name}: outputs stale ({why}); run `{command}`")
    return problems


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
            shown = part + shown[len(part):]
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
            if (out.get("output_type") == "stream" and last is not None
                    and last.get("output_type") == "stream" and last["name"] == out["name"]):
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
    clean_outputs(notebook)
    notebook.metadata["plancomm"] = {"source_digest": source_digest(source), "budget": budget}
    jupytext.write(notebook, source.with_suffix(".ipynb"))
    return time.perf_counter() - start
