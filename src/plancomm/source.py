"""The package's real code, quoted in the book: named regions of the source.

A region is the lines between ``# region: NAME`` and the next ``# endregion`` in a module of
the package. A chapter prints a region with :func:`show` instead of copying code or cutting
it out by string markers and line counts, so what the book shows is always the code that runs;
a test checks that every region a chapter names exists.
"""

from __future__ import annotations

import re
import textwrap
from functools import cache
from pathlib import Path

_START = re.compile(r"^\s*# region: ([\w.-]+)\s*$")
_END = re.compile(r"^\s*# endregion\s*$")


def regions(root: Path | None = None) -> dict[str, tuple[str, str]]:
    """Every named region of the package (or of the ``*.py`` files under ``root``): name ->
    (module path relative to the folder, the region's dedented source). A name used twice, a
    region opened inside another, or a region left open, is a ValueError. The package's own
    regions are read once and cached."""
    if root is None:
        return _package_regions()
    return _scan(Path(root))


@cache
def _package_regions() -> dict[str, tuple[str, str]]:
    return _scan(Path(__file__).resolve().parent)


def _scan(root: Path) -> dict[str, tuple[str, str]]:
    found: dict[str, tuple[str, str]] = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        name, lines = None, []
        for number, line in enumerate(path.read_text().splitlines(), 1):
            start = _START.match(line)
            if start:
                if name is not None:
                    raise ValueError(f"{rel}:{number}: region {start[1]!r} opens inside {name!r}")
                name, lines = start[1], []
            elif _END.match(line) and name is not None:
                if name in found:
                    raise ValueError(f"region {name!r} is defined in {found[name][0]} and {rel}")
                found[name] = (rel, textwrap.dedent("\n".join(lines)).strip("\n"))
                name = None
            elif name is not None:
                lines.append(line)
        if name is not None:
            raise ValueError(f"{rel}: region {name!r} has no '# endregion'")
    return found


def region(name: str) -> str:
    """The source of the region called ``name`` (ValueError naming the known regions)."""
    known = regions()
    if name not in known:
        raise ValueError(f"no source region {name!r}: known are {', '.join(sorted(known))}")
    return known[name][1]


def show(name: str) -> None:
    """Print the region called ``name`` under a line saying which module it comes from."""
    text = region(name)
    print(f"# plancomm/{regions()[name][0]}\n{text}")
