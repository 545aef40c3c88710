"""Tests of the acting-cost profile (``bench.acting_ops``, ``bench --ops``): exact operator counts
that repeat call after call, ordered as the models' forward passes are, and a command line that
prints them (one JSON line with ``--json``) and rejects bad values in one line with status 2."""

from __future__ import annotations

import json

import pytest
import torch
from _helpers import run_cli

from plancomm import bench, rollout
from plancomm.agents import common

torch.set_num_threads(1)

SMALL = {"num_envs": 4, "grid_size": 4, "vision_range": 1, "steps": 3}
COUNTS = ("ops_per_step_acting", "ops_per_step_env", "ops_per_update", "ops_per_update_returns")


@pytest.fixture(scope="module")
def counted() -> dict[str, dict]:
    return {m: bench.acting_ops(m, **SMALL) for m in bench.OPS_MODELS}


def test_counts_are_positive_integers_and_add_up(counted):
    for model, r in counted.items():
        assert r["model"] == model
        for key in COUNTS:
            assert isinstance(r[key], int) and not isinstance(r[key], bool), (model, key)
            assert r[key] > 0, (model, key)
        assert r["ops_per_step_env"] < r["ops_per_step_acting"]
        assert sum(r["parts"].values()) == r["ops_per_step_acting"]
        assert r["parts"]["env"] == r["ops_per_step_env"]
        assert sum(r["update_parts"].values()) == r["ops_per_update"]
        assert {"loss forward", "backward", "adam"} <= set(r["update_parts"])
        assert r["ops_per_step_acting_mean"] >= r["ops_per_step_acting"]
        assert 1 <= len(r["top_ops"]) <= 10
        assert all(isinstance(n, int) and n > 0 for _, n in r["top_ops"])
        assert [n for _, n in r["top_ops"]] == sorted((n for _, n in r["top_ops"]), reverse=True)
        assert all(op.startswith("aten::") for op, _ in r["top_ops"])
    # the measurement leaves the runner's sampler as it found it
    assert rollout.sample_categorical is common.sample_categorical


def test_the_same_seed_gives_the_same_counts(counted):
    assert bench.acting_ops("ic", **SMALL) == counted["ic"]
    assert bench.acting_ops("nocomm", **SMALL) == counted["nocomm"]


def test_counts_do_not_depend_on_the_batch():
    a = bench.acting_ops("ldc", **{**SMALL, "num_envs": 2})
    b = bench.acting_ops("ldc", **{**SMALL, "num_envs": 7})
    assert all(a[key] == b[key] for key in COUNTS)


def test_intention_communication_costs_most_and_no_comm_least(counted):
    acting = {m: r["ops_per_step_acting"] for m, r in counted.items()}
    assert acting["ic"] > acting["ldc"] >= acting["nocomm"]
    update = {m: r["ops_per_update"] for m, r in counted.items()}
    assert update["ic"] > update["ldc"] >= update["nocomm"]
    assert len({r["ops_per_step_env"] for r in counted.values()}) == 1  # one environment
    parts = counted["ic"]["parts"]
    assert {"forward.encoder", "forward.itgm", "forward.mgn", "sampling"} <= set(parts)


def test_bad_arguments_of_acting_ops():
    with pytest.raises(ValueError, match="model must be one of"):
        bench.acting_ops("transformer")
    with pytest.raises(ValueError, match="steps must be an int >= 1, got 0"):
        bench.acting_ops("ldc", steps=0)
    with pytest.raises(ValueError, match="num_envs"):
        bench.acting_ops("ldc", num_envs=0)


def test_bench_ops_json_prints_the_keys(capsys):
    code, out, err = run_cli(
        [
            "bench",
            "--ops",
            "--json",
            "--ops-envs",
            "4",
            "--ops-steps",
            "2",
            "--grid-size",
            "4",
            "--vision-range",
            "1",
        ],
        capsys,
    )
    assert code == 0, err
    lines = out.strip().splitlines()
    assert [line.split()[0] for line in lines[2:-1]] == list(bench.OPS_MODELS)  # a row each
    result = json.loads(lines[-1])
    for key in ("ops_per_step_acting", "ops_per_step_env", "ops_per_update"):
        assert set(result[key]) == set(bench.OPS_MODELS)
        assert all(isinstance(v, int) and v > 0 for v in result[key].values())
    assert result["ops"]["ic"]["num_envs"] == 4 and result["ops"]["ic"]["grid_size"] == 4
    assert result["ops"]["ic"]["top_ops"][0][1] > 0


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--ops-models", "ldc,zz"], "--ops-models names ['zz']"),
        (["--ops-models", ","], "--ops-models names no model"),
        (["--ops-envs", "0"], "--ops-envs"),
        (["--ops-steps", "x"], "--ops-steps"),
        (["--solve"], "--ops and --solve"),
        (["--grid-size", "1"], "grid_size"),
    ],
)
def test_bench_ops_bad_values_are_one_line_and_status_2(argv, needle, capsys):
    code, out, err = run_cli(["bench", "--ops", *argv], capsys)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1, err
    assert needle in err and "Traceback" not in err
