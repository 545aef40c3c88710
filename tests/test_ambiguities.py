"""The ambiguity log: every entry names a setting that exists, keys are unique, and the
chapters it points to exist."""

import dataclasses
import importlib
import re

import pytest

from plancomm import paths
from plancomm.ambiguities import AMBIGUITIES, by_key
from plancomm.config import Config
from plancomm.env.core import GridConfig


def _resolves(setting: str) -> bool:
    """Whether ``Config.field``, ``GridConfig.field`` or ``module[.sub].NAME`` exists."""
    head, _, tail = setting.partition(".")
    name = tail.split("(")[0].split("[")[0]
    if head in ("Config", "GridConfig"):
        cls = Config if head == "Config" else GridConfig
        return name in {f.name for f in dataclasses.fields(cls)}
    module, _, attr = f"{head}.{name}".rpartition(".")
    return hasattr(importlib.import_module(f"plancomm.{module}"), attr)


@pytest.mark.parametrize("entry", AMBIGUITIES, ids=lambda a: a.key)
def test_every_setting_exists(entry):
    assert _resolves(entry.setting), entry.setting


def test_resolver_rejects_a_made_up_setting():
    assert not _resolves("Config.no_such_field")
    assert not _resolves("experiments.NO_SUCH_NAME")


def test_keys_are_unique_and_chapters_exist():
    keys = [a.key for a in AMBIGUITIES]
    assert len(keys) == len(set(keys))
    chapters = {p.name[:2] for p in (paths.repo_root() / "book").glob("*.py")}
    for a in AMBIGUITIES:
        assert a.chapter in chapters, (a.key, a.chapter)
        assert a.reading and a.paper and a.effect


def test_by_key():
    assert by_key("goal-order shuffle").setting == "GridConfig.shuffle_goals"
    with pytest.raises(ValueError, match="unknown ambiguity 'nope'"):
        by_key("nope")


@pytest.mark.parametrize(
    ("key", "setting"),
    [
        ("time-outs", "Config.bootstrap_truncation"),
        ("schedule horizon", "Config.lr_schedule"),
        ("nothing received", "names.SILENCE"),
        ("greedy messages", "names.EVAL_MODES"),
        ("plan order", "agents.intention.MGN"),
    ],
)
def test_the_learner_and_message_readings_are_logged(key, setting):
    assert by_key(key).setting == setting


def test_a_measured_effect_names_a_chapter_that_exists():
    chapters = {p.name[:2] for p in (paths.repo_root() / "book").glob("*.py")}
    for a in AMBIGUITIES:
        for cited in re.findall(r"chapters? (\d\d)", a.effect):
            assert cited in chapters, (a.key, cited)


def test_effects_rest_on_the_book_not_on_side_experiments():
    for a in AMBIGUITIES:
        text = f"{a.effect} {a.reading}".lower()
        assert "probe" not in text and "issue" not in text, a.key


def test_measured_effects_are_read_from_the_committed_runs():
    """The numbers of a measured effect come from the committed runs, not from the source."""
    from plancomm.results import evaluations_frame, load_results, paper_results_dir

    runs = load_results(paper_results_dir(), "timelimits")
    if not runs:
        pytest.skip("the timelimits runs are not committed in this checkout")
    ev = evaluations_frame(runs)
    both = [
        r.run_id
        for r in runs
        if dict(r.spec.settings) == {"bootstrap_truncation": True, "lr_schedule": "constant"}
    ]
    sampled = ev[ev["run_id"].isin(both) & (ev["mode"] == "sampled") & (ev["ablate"] == "none")]
    expected = f"both {sampled['success_rate'].mean():.1%} / "
    assert expected in by_key("time-outs").effect
    package = paths.repo_root() / "src" / "plancomm"
    for module in ("ambiguities.py", "ambiguity_effects.py"):
        assert f"{sampled['success_rate'].mean():.1%}" not in (package / module).read_text()
