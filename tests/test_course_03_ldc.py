"""Chapter 3 as a course chapter: its budget field, its algorithm boxes and its citations."""

import jupytext

from plancomm.budgets import BUDGETS
from plancomm.paths import repo_root

SOURCE = repo_root() / "book" / "03_ldc.py"


def test_the_emergence_run_is_short_at_smoke_and_as_long_at_paper_as_at_quick():
    steps = {name: b.emergence_env_steps for name, b in BUDGETS.items()}
    assert steps["smoke"] < steps["quick"] == steps["paper"]
    assert all(isinstance(v, int) and v > 0 for v in steps.values())


def test_the_chapter_boxes_ldc_and_the_straight_through_channel():
    nb = jupytext.read(SOURCE)
    boxes = [
        c.source for c in nb.cells if c.cell_type == "markdown" and "**Key equations.**" in c.source
    ]
    assert len(boxes) == 2
    for box in boxes:
        parts = [
            box.index(p) for p in ("**Key equations.**", "**Pseudocode.**", "**Quick facts.**")
        ]
        assert parts == sorted(parts)
    assert "beta" in boxes[0] and "\\beta = 0.1" in boxes[0]
    assert "forward" in boxes[1] and "backward" in boxes[1]


def test_the_chapter_cites_the_work_it_builds_on():
    text = SOURCE.read_text()
    for who in (
        "Foerster et al. 2016",
        "Sukhbaatar et al. 2016",
        "Jaques et al. 2019",
        "Lowe et al. 2019",
        "Lazaridou & Baroni 2020",
    ):
        assert f"[{who}](references.md)" in text, who
    assert "def add_to_legend" not in text and "LEVEL_STYLES" not in text
