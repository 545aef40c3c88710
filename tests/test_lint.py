"""The code is formatted by ``ruff format`` and passes ``ruff check``: the package, the tests and
the chapters alike (what the formatter decides, nobody argues with)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TARGETS = ["src", "tests", "conftest.py", *sorted(str(p) for p in (ROOT / "book").glob("*.py"))]


@pytest.mark.parametrize("command", [["format", "--check"], ["check"]], ids=["format", "check"])
def test_ruff(command):
    proc = subprocess.run(
        [sys.executable, "-m", "ruff", *command, *TARGETS], cwd=ROOT, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_no_formatter_escapes_in_the_chapters():
    marked = [p.name for p in (ROOT / "book").glob("*.py") if "fmt: skip" in p.read_text()]
    assert not marked, f"chapters with '# fmt: skip' (students see them): {marked}"


#: The most lines a package module may have: one job per module, readable in a sitting (the
#: aim is about 400; the two largest, ``a2c`` and ``rollout``, are algorithms read top to
#: bottom and sit just above it).
MAX_MODULE_LINES = 430


def test_no_package_module_grows_past_the_limit():
    sizes = {
        str(p.relative_to(ROOT / "src")): len(p.read_text().splitlines())
        for p in (ROOT / "src" / "plancomm").rglob("*.py")
    }
    over = {name: n for name, n in sizes.items() if n > MAX_MODULE_LINES}
    assert not over, f"modules over {MAX_MODULE_LINES} lines (split them by job): {over}"
