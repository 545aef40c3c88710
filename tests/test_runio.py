"""Unit tests of run folders (:mod:`plancomm.runio`): the save/load round trip, atomic writes and
``torch.load(weights_only=True)`` everywhere."""

from __future__ import annotations

import ast
import csv
import json
from pathlib import Path

import pytest
import torch
from _helpers import tiny

from plancomm.a2c import train
from plancomm.agents import LDCAgent
from plancomm.evaluation import evaluate
from plancomm.runio import load_run, save_run

torch.set_num_threads(1)

SRC = Path(__file__).resolve().parents[1] / "src" / "plancomm"


def test_save_and_load_run_round_trip(tmp_path):
    cfg = tiny(
        scheme="rolling",
        grid_size=3,
        max_cycles=10,
        rollout_steps=5,
        message_range=3,
        message_count=2,
        total_env_steps=400,
    )
    result = train(cfg, progress=False)
    evaluation = {"sampled": evaluate(result.agent, cfg, 32, seed=9)}
    run = tmp_path / "run"
    save_run(result, run, evaluation)
    assert sorted(p.name for p in run.iterdir()) == [
        "checkpoint.pt",
        "config.json",
        "eval.json",
        "metrics.csv",
    ]  # atomic writes leave no temporary files behind
    assert json.loads((run / "config.json").read_text()) == cfg.to_dict()
    assert json.loads((run / "eval.json").read_text()) == evaluation
    with (run / "metrics.csv").open() as fh:
        reader = csv.DictReader(fh)
        header = reader.fieldnames
        rows = list(reader)
    for col in (
        "env_steps",
        "episodes",
        "success_rate",
        "mean_return",
        "mean_length",
        "lr",
        "actor_loss",
        "critic_loss",
        "entropy",
        "loss",
        "message_loss",
    ):
        assert col in header
    assert len(rows) == len(result.metrics)
    assert int(rows[-1]["env_steps"]) == result.metrics[-1]["env_steps"]

    agent, loaded_cfg = load_run(run)
    assert loaded_cfg == cfg
    assert isinstance(agent, LDCAgent)
    assert (agent.message_range, agent.message_count) == (3, 2)
    sa, sb = result.agent.state_dict(), agent.state_dict()
    assert sa.keys() == sb.keys()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    for kw in ({"seed": 9}, {"seed": 2, "greedy": True}, {"seed": 2, "ablate": "shuffle"}):
        assert evaluate(agent, loaded_cfg, 32, **kw) == evaluate(result.agent, cfg, 32, **kw)


def test_load_run_needs_a_checkpoint(tmp_path):
    with pytest.raises(ValueError, match=r"checkpoint\.pt"):
        load_run(tmp_path)
    with pytest.raises(ValueError, match="no such run folder"):
        load_run(tmp_path / "missing")


def test_every_torch_load_passes_weights_only_true():
    calls = []
    for path in sorted(SRC.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "load"
                and isinstance(node.func.value, ast.Name)
                and node.func.value.id == "torch"
            ):
                kw = {k.arg: k.value for k in node.keywords}
                ok = (
                    isinstance(kw.get("weights_only"), ast.Constant)
                    and kw["weights_only"].value is True
                )
                calls.append((f"{path.name}:{node.lineno}", ok))
    assert calls, "expected at least the torch.load of load_run"
    assert all(ok for _, ok in calls), calls


def _curve(updates: int) -> list[dict]:
    rows, episodes = [], 0
    for u in range(1, updates + 1):
        finished = u % 3  # 0, 1 or 2 episodes end in an update
        episodes += finished
        rows.append(
            {
                "update": u,
                "env_steps": 64 * u,
                "episodes": episodes,
                "success_rate": float(u > updates // 2) if finished else float("nan"),
                "lr": 1e-3,
                "wall_s": 0.01 * u,
                "loss": float(u),
            }
        )
    return rows


def test_compact_metrics_keeps_a_fixed_number_of_rows_that_add_up():
    from plancomm.runio import compact_metrics

    short = _curve(50)
    assert [r["updates"] for r in compact_metrics(short, 400)] == [1] * 50  # kept as they are
    long = _curve(10_000)
    rows = compact_metrics(long, 400)
    assert len(rows) == 400 and sum(r["updates"] for r in rows) == 10_000
    assert rows[-1]["env_steps"] == long[-1]["env_steps"]  # where the run ended
    assert rows[-1]["episodes"] == long[-1]["episodes"]  # cumulative columns: the last value
    assert rows[0]["loss"] == pytest.approx(sum(r["loss"] for r in long[:25]) / 25)  # a mean
    assert rows[0]["success_rate"] == 0.0 and rows[-1]["success_rate"] == 1.0
    # per-episode columns weigh each update by the episodes it finished: 1 failure + 3
    # successes is 75%, not the 50% of the two updates' plain mean
    two = [
        {"update": 1, "env_steps": 10, "episodes": 1, "success_rate": 0.0, "lr": 1.0},
        {"update": 2, "env_steps": 20, "episodes": 4, "success_rate": 1.0, "lr": 1.0},
    ]
    assert compact_metrics(two, 1)[0]["success_rate"] == pytest.approx(0.75)
    with pytest.raises(ValueError, match="rows must be >= 1, got 0"):
        compact_metrics(long, 0)


def test_a_long_runs_metrics_csv_is_compact_and_reads_back(tmp_path):
    from plancomm.runio import METRICS_ROWS, metrics_csv, read_metrics

    path = tmp_path / "metrics.csv"
    path.write_text(metrics_csv(_curve(5 * METRICS_ROWS)))
    df = read_metrics(path, final_env_steps=64 * 5 * METRICS_ROWS)
    assert len(df) == METRICS_ROWS and int(df["updates"].sum()) == 5 * METRICS_ROWS
