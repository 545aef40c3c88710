"""Tests of the compute budgets (:mod:`plancomm.budgets`) and of the paper's numbers as data
(:mod:`plancomm.paper`), checked against the paper's printed tables
(``shared/paper/communicating-plans-not-percepts.tex``)."""

from __future__ import annotations

import dataclasses
from collections import defaultdict

import pytest

from plancomm import paper
from plancomm.budgets import BUDGETS, ENV_VAR, get_budget

ORDER = ("smoke", "quick", "paper")


# ---------------------------------------------------------------------------- budgets
def test_get_budget_reads_the_environment(monkeypatch):
    monkeypatch.setenv(ENV_VAR, "paper")
    assert get_budget().name == "paper"
    monkeypatch.setenv(ENV_VAR, "smoke")
    assert get_budget().name == "smoke"
    assert get_budget("quick").name == "quick"  # an explicit name wins
    monkeypatch.delenv(ENV_VAR)
    assert get_budget().name == "quick"  # the default
    monkeypatch.setenv(ENV_VAR, "")
    assert get_budget().name == "quick"
    assert ENV_VAR == "PLANCOMM_BUDGET"


def test_unknown_budget_lists_the_known_ones(monkeypatch):
    with pytest.raises(ValueError, match="huge") as info:
        get_budget("huge")
    for name in ORDER:
        assert name in str(info.value)
    monkeypatch.setenv(ENV_VAR, "nope")
    with pytest.raises(ValueError, match="PLANCOMM_BUDGET") as info:
        get_budget()
    assert "nope" in str(info.value)
    assert "smoke" in str(info.value)


def test_budgets_grow_from_smoke_to_paper():
    assert set(BUDGETS) == set(ORDER)
    smoke, quick, full = (get_budget(n) for n in ORDER)
    for b, name in zip((smoke, quick, full), ORDER, strict=True):
        assert b.name == name
    for grid in (3, 6, 10, 15):
        assert smoke.train_env_steps(grid) <= quick.train_env_steps(grid)
        assert quick.train_env_steps(grid) <= full.train_env_steps(grid)
    # every count of steps, seeds or episodes grows (fields added later are covered too)
    sized = [
        f.name
        for f in dataclasses.fields(smoke)
        if any(w in f.name for w in ("steps", "seeds", "episodes"))
    ]
    assert {"seeds", "eval_episodes", "train_env_steps_small", "train_env_steps_large"} <= set(
        sized
    )
    for name in sized:
        a, b, c = (getattr(x, name) for x in (smoke, quick, full))
        assert 0 < a <= b <= c, name
    assert full.seeds >= 3  # several seeds for the paper budget


def test_train_env_steps_by_grid_size():
    quick = get_budget("quick")
    assert quick.train_env_steps(6) == quick.train_env_steps_small
    assert quick.train_env_steps(10) == quick.train_env_steps_large
    assert quick.train_env_steps(15) == quick.train_env_steps_large


# ---------------------------------------------------------------------------- the paper
def test_numbers_cover_tables_1_to_6():
    tables = {n.table for n in paper.numbers()}
    assert tables == {"1", "2", "3", "4", "5", "6"}
    for t in tables:
        sub = paper.numbers(t)
        assert sub
        assert all(n.table == t for n in sub)
    assert len(paper.numbers()) == sum(len(paper.numbers(t)) for t in tables)


@pytest.mark.parametrize("bad", ["9", "7", "0", "table 1"])
def test_numbers_of_an_unknown_table(bad):
    with pytest.raises(ValueError, match="table"):
        paper.numbers(bad)


@pytest.mark.parametrize("table", ["1", "2"])
def test_conditional_tables_sum_to_one_per_message(table):
    rows = defaultdict(list)
    for n in paper.numbers(table):
        assert n.metric == "p_action_given_message"
        message = n.condition.split(",")[0]  # "agent 1 receives 0"
        rows[message].append(n.value)
    assert len(rows) == 2  # messages 0 and 1
    for message, values in rows.items():
        assert len(values) == 5  # one per action
        assert sum(values) == pytest.approx(1.0, abs=1e-3), message
        assert all(0 <= v <= 1 for v in values)


def test_table1_values_quoted_in_the_text():
    # "Agent 1 is almost three times more likely to move `Up` when receiving message `0`
    # (13.54%) compared to message `1` (4.53%)."
    up = {
        n.condition.split(",")[0]: n.value
        for n in paper.numbers("1")
        if n.condition.endswith("action up")
    }
    assert sorted(up.values()) == pytest.approx([0.0453, 0.1354])
    assert paper.ACTIONS_IN_PAPER_ORDER == ("stay", "left", "right", "up", "down")
    first = [n.value for n in paper.numbers("2")][:5]  # agent 2, message 0, paper's columns
    assert first == pytest.approx([0.1304, 0.2161, 0.3808, 0.2283, 0.0444])


def test_table5_is_the_papers_table():
    t5 = paper.table5()
    assert len(t5) == 6
    expected = {
        ("10x10", "nocomm"): 0.0,
        ("10x10", "ldc"): 0.308,
        ("10x10", "ic"): 0.999,
        ("15x15", "nocomm"): 0.0,
        ("15x15", "ldc"): 0.122,
        ("15x15", "ic"): 0.965,
    }
    got = {(setting.split()[0], model): v for (setting, model), v in t5.items()}
    assert got == pytest.approx(expected)
    assert all("vision 2" in setting for setting, _ in t5)  # Section 6: vision_range 2


def test_tables_3_and_4():
    t3 = {(n.metric, n.condition): n.value for n in paper.numbers("3")}
    assert t3 == pytest.approx(
        {
            ("success_rate", "messages"): 0.894,
            ("avg_steps", "messages"): 4.39,
            ("success_rate", "ablated (0)"): 0.886,
            ("avg_steps", "ablated (0)"): 4.43,
        }
    )
    t4 = {n.condition: n.value for n in paper.numbers("4")}
    assert t4 == pytest.approx({"messages": 0.3189, "ablated (0)": 0.3026})
    assert all("vision 3" in n.setting for n in paper.numbers("4"))


def test_table6_only_one_bit_converged():
    converged = paper.TABLE_6_CONVERGED
    assert converged[(2, 1)] is True
    assert sum(converged.values()) == 1
    assert {k for k, _ in converged} == {2, 3, 5, 10, 100}
    assert len(paper.numbers("6")) == len(converged)


def test_table7_hyperparameters():
    hp = paper.HYPERPARAMETERS
    assert hp["lr_initial"] == 1e-3
    assert hp["lr_final"] == 1e-4  # as printed; the text's clip is 1e-5
    assert (hp["gamma"], hp["critic_coef"], hp["message_coef"]) == (0.99, 0.5, 0.1)
    assert (hp["max_episode_length"], hp["frame_stack"]) == (200, 4)
    assert (hp["hidden_dim"], hp["hidden_layers"]) == (64, 2)
    assert (hp["itgm_horizon"], hp["attention_heads"]) == (3, 1)
    assert (hp["message_components"], hp["symbol_vocabulary"]) == (8, 8)
    assert hp["optimizer"] == "Adam"
