"""Whether a committed notebook's outputs still come from today's sources.

A chapter's outputs depend on what it runs, not on how that is written down. So the digest a
notebook is stamped with (:func:`source_digest`) covers three things, each read for behaviour:

* the chapter's code cells, parsed (comments, docstrings and formatting do not count; the
  markdown cells produce no output and do not count either);
* every module of the package the chapter imports, directly or through other modules, also
  parsed without docstrings and comments;
* the data it reads: the committed runs of every experiment whose name the chapter's code
  spells as a string (``"table5"``, ``"control"``), and the summary if it spells
  ``"summary.json"``.

An edit to a docstring keeps every notebook fresh; a changed line of code in a module a chapter
uses, or a new run in a folder it reads, makes that chapter stale and no other.
"""

from __future__ import annotations

import ast
import hashlib
import json
from pathlib import Path

PACKAGE = "plancomm"


def _strip_docstrings(tree: ast.AST) -> ast.AST:
    """``tree`` without the docstring of its module, classes and functions."""
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (
            isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            node.body = body[1:] or [ast.Pass()]
    return tree


def behaviour(source: str) -> str:
    """The code of ``source`` as its syntax tree without docstrings: what runs (comments and
    layout are gone). Text that does not parse (a notebook magic) is kept line by line, without
    comments and blank lines."""
    try:
        return ast.dump(_strip_docstrings(ast.parse(source)), include_attributes=False)
    except SyntaxError:
        lines = (line.split("#", 1)[0].rstrip() for line in source.splitlines())
        return "\n".join(line for line in lines if line)


_EMPTY = ast.dump(ast.Module(body=[], type_ignores=[]), include_attributes=False)


def chapter_code(chapter: Path) -> list[str]:
    """The sources of a chapter's code cells (a ``py:percent`` file), in order."""
    import jupytext

    notebook = jupytext.read(chapter)
    return [cell.source for cell in notebook.cells if cell.cell_type == "code"]


def _module_file(name: str, package_dir: Path) -> Path | None:
    """The file of module ``name`` (``plancomm.a.b``) under ``package_dir``, if there is one."""
    parts = name.split(".")[1:]
    base = package_dir.joinpath(*parts)
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _imported(tree: ast.AST, here: str, is_package: bool) -> set[str]:
    """Names of the package's modules ``tree`` imports (absolute or relative, at any depth);
    ``here`` is the module's own name. ``from m import x`` yields ``m`` and ``m.x``."""
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == PACKAGE}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".") if is_package else here.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                module = ".".join([*base, *([node.module] if node.module else [])])
            else:
                module = node.module or ""
            if module.split(".")[0] != PACKAGE:
                continue
            found.add(module)
            found |= {f"{module}.{a.name}" for a in node.names}
    return found


def modules_used(code: list[str], package_dir: Path) -> list[Path]:
    """Every module file of the package that ``code`` (source texts) imports, directly or
    through the modules it imports, with the packages (``__init__.py``) above each."""
    seen: dict[str, Path] = {}
    todo: list[tuple[str, bool]] = []
    for source in code:
        try:
            tree = ast.parse(source)
        except SyntaxError:
            continue
        todo += [(name, False) for name in _imported(tree, "__main__", False)]
    while todo:
        name, _ = todo.pop()
        parts = name.split(".")
        for k in range(1, len(parts) + 1):  # a module's packages are imported with it
            prefix = ".".join(parts[:k])
            path = _module_file(prefix, package_dir)
            if path is None or prefix in seen:
                continue
            seen[prefix] = path
            tree = ast.parse(path.read_text())
            todo += [(m, False) for m in _imported(tree, prefix, path.name == "__init__.py")]
    return sorted(set(seen.values()))


def data_read(code: list[str], results_dir: Path) -> list[Path]:
    """The data files ``code`` reads: every file of each experiment folder under
    ``results_dir`` whose name it spells as a string, and ``summary.json`` if it spells that."""
    strings: set[str] = set()
    for source in code:
        try:
            tree = ast.parse(source)
        except SyntaxError:
            continue
        strings |= {
            n.value
            for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str)
        }
    files: list[Path] = []
    if not results_dir.is_dir():
        return files
    for folder in sorted(p for p in results_dir.iterdir() if p.is_dir()):
        if folder.name in strings:
            files += sorted(
                p
                for p in folder.rglob("*")
                if p.is_file()
                and not any(part.startswith(".") for part in p.relative_to(results_dir).parts)
            )
    summary = results_dir / "summary.json"
    if any("summary.json" in s for s in strings) and summary.is_file():
        files.append(summary)
    return files


def source_digest(
    chapter: Path, package_dir: Path | None = None, results_dir: Path | None = None
) -> str:
    """SHA-256 of what a chapter's outputs come from: the behaviour of its code cells and of
    every package module it uses, and the bytes of the data it reads."""
    from .paths import data_dir

    package_dir = Path(package_dir or Path(__file__).resolve().parent)
    results_dir = Path(results_dir or data_dir() / "results" / "paper")
    code = chapter_code(Path(chapter))
    h = hashlib.sha256()
    for source in code:  # a cell that runs nothing (only comments) adds nothing
        if behaviour(source) not in (_EMPTY, ""):
            h.update(behaviour(source).encode() + b"\0")
    for path in modules_used(code, package_dir):
        h.update(path.relative_to(package_dir).as_posix().encode() + b"\0")
        h.update(behaviour(path.read_text()).encode() + b"\0")
    for path in data_read(code, results_dir):
        h.update(path.relative_to(results_dir).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()


def stale_chapters(
    book_dir: Path | None = None, package_dir: Path | None = None, results_dir: Path | None = None
) -> list[str]:
    """One line per chapter whose committed notebook does not come from today's sources
    (missing, never stamped, or stamped with another digest), naming the refresh command."""
    from .book import chapters

    problems = []
    for source in chapters(book_dir):
        notebook = source.with_suffix(".ipynb")
        command = f"python -m plancomm book --budget quick --only {source.name[:2]}"
        if not notebook.is_file():
            problems.append(f"{notebook.name}: missing; run `{command}`")
            continue
        stamp = json.loads(notebook.read_text()).get("metadata", {}).get("plancomm", {})
        if stamp.get("source_digest") != source_digest(source, package_dir, results_dir):
            why = (
                "never stamped"
                if not stamp
                else "its code, a module it uses or the data it reads changed since"
            )
            problems.append(f"{notebook.name}: outputs stale ({why}); run `{command}`")
    return problems
