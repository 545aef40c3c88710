"""The named source regions the book prints (``plancomm.source``): every region a chapter names
exists, each is the real code of its module, and malformed markers are errors."""

from __future__ import annotations

import importlib
import inspect
import re
import textwrap
from pathlib import Path

import pytest

from plancomm import source

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "src" / "plancomm"
#: A chapter's use of a region: ``source.show("name")`` or ``source.region("name")``.
USE = re.compile(r"""\bsource\.(?:show|region)\(\s*["']([^"']+)["']""")


def used_regions() -> dict[str, list[str]]:
    """Region name -> the chapters (``book/NN_*.py``) that name it."""
    used: dict[str, list[str]] = {}
    for chapter in sorted((REPO / "book").glob("[0-9][0-9]_*.py")):
        for name in USE.findall(chapter.read_text()):
            used.setdefault(name, []).append(chapter.name)
    return used


def test_the_chapters_name_regions() -> None:
    assert used_regions(), "no chapter calls source.show or source.region: the regex is stale"


@pytest.mark.parametrize("name", sorted(used_regions()))
def test_every_region_a_chapter_names_exists(name: str) -> None:
    known = source.regions()
    assert name in known, (
        f"{', '.join(used_regions()[name])} show(s) region {name!r}, which no module defines: "
        f"known are {', '.join(sorted(known))}"
    )
    assert source.region(name).strip(), f"region {name!r} is empty"


@pytest.mark.parametrize("name", sorted(source.regions()))
def test_a_region_is_a_contiguous_slice_of_its_module(name: str) -> None:
    rel, text = source.regions()[name]
    module = importlib.import_module("plancomm." + rel.removesuffix(".py").replace("/", "."))
    real = inspect.getsource(module)  # the file the imported module was read from
    lines = real.splitlines()
    marker = [i for i, line in enumerate(lines) if line.strip() == f"# region: {name}"]
    assert len(marker) == 1, f"{rel}: expected one '# region: {name}' marker, found {marker}"
    start = marker[0] + 1
    end = next(i for i in range(start, len(lines)) if lines[i].strip() == "# endregion")
    block = lines[start:end]
    while block and not block[0].strip():
        block.pop(0)
    while block and not block[-1].strip():
        block.pop()
    body = text.splitlines()
    assert len(block) == len(body), f"{rel}: region {name!r} is not the lines of its markers"
    indent = block[0][: len(block[0]) - len(block[0].lstrip())]
    for actual, expected in zip(block, body, strict=True):  # the same lines, re-indented
        wanted = indent + expected if expected else ""
        assert actual.rstrip() == wanted, f"{rel}: {actual!r} is not the region's {expected!r}"
    assert "\n".join(block) in real


def test_the_package_regions_are_cached() -> None:
    assert source.regions() is source.regions()


def test_an_unknown_region_names_the_known_ones() -> None:
    with pytest.raises(ValueError, match="no-such") as err:
        source.region("no-such")
    for name in source.regions():
        assert name in str(err.value)


def test_show_prints_the_module_and_the_code(capsys: pytest.CaptureFixture[str]) -> None:
    name = next(iter(sorted(source.regions())))
    rel, text = source.regions()[name]
    source.show(name)
    assert capsys.readouterr().out == f"# plancomm/{rel}\n{text}\n"


def write(folder: Path, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "mod.py").write_text(textwrap.dedent(text))
    return folder


def test_a_tmp_module_is_read_from_its_root(tmp_path: Path) -> None:
    root = write(
        tmp_path,
        """\
        def f():
            # region: body
            x = 1
            return x
            # endregion
        """,
    )
    assert source.regions(root) == {"body": ("mod.py", "x = 1\nreturn x")}


def test_an_unclosed_region_is_an_error(tmp_path: Path) -> None:
    root = write(
        tmp_path,
        """\
        # region: open
        x = 1
        """,
    )
    with pytest.raises(ValueError, match="'open' has no '# endregion'"):
        source.regions(root)


def test_a_nested_region_is_an_error(tmp_path: Path) -> None:
    root = write(
        tmp_path,
        """\
        # region: outer
        x = 1
        # region: inner
        y = 2
        # endregion
        # endregion
        """,
    )
    with pytest.raises(ValueError, match="'inner' opens inside 'outer'"):
        source.regions(root)


def test_a_name_used_twice_is_an_error(tmp_path: Path) -> None:
    write(tmp_path / "a", "# region: twice\nx = 1\n# endregion\n")
    write(tmp_path / "b", "# region: twice\ny = 2\n# endregion\n")
    with pytest.raises(ValueError, match="'twice' is defined in"):
        source.regions(tmp_path)
