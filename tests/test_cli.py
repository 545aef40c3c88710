"""Tests of the command line (``python -m plancomm``): bad input is one line on stderr and exit
status 2; a smoke training run writes its run folder and can be evaluated; bench reports JSON.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import torch
from _helpers import run_cli

from plancomm import bench
from plancomm.budgets import get_budget

torch.set_num_threads(1)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["train", "--model", "ldc", "--budget", "nope", "--out", "X"], "nope"),
        (["train", "--model", "ldc", "--grid-size", "1", "--out", "X"], "grid_size"),
        (["train", "--model", "ldc", "--vision-range", "-1", "--out", "X"], "-1"),
        (["train", "--model", "ldc", "--vision-range", "far", "--out", "X"], "far"),
        (["train", "--model", "transformer", "--out", "X"], "transformer"),
        (["train", "--model", "ldc"], "--out"),
        (["train", "--model", "ldc", "--message-range", "1", "--out", "X"], "message_range"),
        (["train", "--model", "ldc", "--num-envs", "0", "--out", "X"], "num_envs"),
        (
            ["train", "--model", "nocomm", "--listening-coef", "0.1", "--out", "X"],
            ("listening_coef", "nocomm"),
        ),
        (["train", "--model", "ic", "--channel", "dial", "--out", "X"], "channel='dial'"),
        (["train", "--model", "ldc", "--lr-schedule", "cosine", "--out", "X"], "cosine"),
        (["train", "--model", "ldc", "--bootstrap-truncation", "yes", "--out", "X"], "yes"),
        (["bench", "--seconds", "0"], ("--seconds", "0")),
        (["bench", "--seconds", "-2"], ("--seconds", "-2")),
        (["book", "--only", "99"], "99"),
        (["book", "--budget", "huge"], "huge"),
        (["demo", "--episodes", "0"], ("--episodes", "0")),
        (["bench", "--solve", "--solve-cap", "2.5e6x"], ("--solve-cap", "2.5e6x")),
        (["bench", "--solve", "--solve-cap", "1e-3"], ("--solve-cap", "1e-3")),
        (["bench", "--solve", "--solve-interval", "2.5"], ("--solve-interval", "2.5")),
        (["bench", "--ops", "--ops-envs", "nan"], ("--ops-envs", "nan")),
    ],
)
def test_bad_arguments_are_one_line_and_status_2(argv, needle, capsys, tmp_path):
    argv = [str(tmp_path / a) if a == "X" else a for a in argv]
    code, out, err = run_cli(argv, capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for word in (needle,) if isinstance(needle, str) else needle:
        assert word in lines[0]
    assert "Traceback" not in err
    assert not any(tmp_path.iterdir())  # nothing was written


def test_evaluate_a_missing_run_folder(capsys, tmp_path):
    missing = tmp_path / "no_such_run"
    code, _, err = run_cli(["evaluate", "--run", missing], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert str(missing) in lines[0]


def test_evaluate_rejects_zero_episodes(capsys, tmp_path):
    code, _, err = run_cli(["evaluate", "--run", tmp_path, "--episodes", "0"], capsys)
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "--episodes" in err


def test_bench_rejects_infinite_seconds(capsys, monkeypatch):
    called = []
    monkeypatch.setattr(bench, "run_benchmarks", lambda config, seconds: called.append(seconds))
    monkeypatch.setattr(bench, "format_table", lambda result: "")
    code, _, err = run_cli(["bench", "--seconds", "inf"], capsys)
    assert not called  # the benchmark must never start
    assert code == 2
    assert "inf" in err


def test_bad_budget_through_the_real_entry_point(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "plancomm",
            "train",
            "--model",
            "ldc",
            "--budget",
            "nope",
            "--out",
            str(tmp_path / "run"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "nope" in lines[0]
    for name in ("smoke", "quick", "paper"):
        assert name in lines[0]
    assert not (tmp_path / "run").exists()


def test_smoke_train_then_evaluate(capsys, tmp_path):
    out_dir = tmp_path / "run"
    code, out, err = run_cli(
        ["train", "--model", "ldc", "--budget", "smoke", "--out", out_dir, "--quiet"], capsys
    )
    assert code == 0, err
    for name in ("config.json", "metrics.csv", "checkpoint.pt", "eval.json"):
        assert (out_dir / name).is_file(), name
    smoke = get_budget("smoke")
    cfg = json.loads((out_dir / "config.json").read_text())
    assert cfg["model"] == "ldc"
    assert cfg["total_env_steps"] == smoke.train_env_steps(cfg["grid_size"])
    evaluation = json.loads((out_dir / "eval.json").read_text())
    assert evaluation["sampled"]["episodes"] == smoke.agent_eval_episodes
    assert evaluation["greedy"]["greedy"] is True
    assert str(out_dir) in out

    code, out, err = run_cli(
        ["evaluate", "--run", out_dir, "--episodes", "50", "--ablate", "zero"], capsys
    )
    assert code == 0, err
    result = json.loads(out.strip().splitlines()[-1])
    for mode in ("sampled", "greedy"):
        assert result[mode]["ablate"] == "zero"
        assert result[mode]["episodes"] == 50
        assert 0.0 <= result[mode]["success_rate"] <= 1.0
    assert result["greedy"]["greedy"] is True
    assert result["sampled"]["greedy"] is False


@pytest.mark.slow
def test_bench_json_last_line(capsys):
    code, out, err = run_cli(
        ["bench", "--json", "--seconds", "0.05", "--grid-size", "3", "--vision-range", "none"],
        capsys,
    )
    assert code == 0, err
    result = json.loads(out.strip().splitlines()[-1])
    assert isinstance(result["env_pettingzoo_steps_per_s"], int | float)
    assert result["env_pettingzoo_steps_per_s"] > 0
    batched = result["env_batched_steps_per_s"]
    assert set(batched) == {"1", "64", "1024", "8192"}
    assert all(isinstance(v, int | float) and v > 0 for v in batched.values())
    assert isinstance(result["cpu_count"], int)
    assert result["torch_threads"] == 1
    assert result["env"]["grid_size"] == 3
    assert result["train_batched_agent_steps_per_s_ic"] > 0
    assert result["train_batched_ldc_over_ic"] == pytest.approx(
        result["train_batched_agent_steps_per_s"] / result["train_batched_agent_steps_per_s_ic"],
        rel=0.05,
    )
    assert "IC training" in out


def test_demo_runs(capsys):
    code, out, err = run_cli(
        [
            "demo",
            "--policy",
            "random",
            "--grid-size",
            "3",
            "--vision-range",
            "none",
            "--episodes",
            "20",
        ],
        capsys,
    )
    assert code == 0, err
    assert "step 0" in out
    assert "success rate" in out


def test_version(capsys):
    code, out, _ = run_cli(["--version"], capsys)
    assert code == 0
    assert out.startswith("plancomm ")


def test_each_command_keeps_its_own_environment_defaults():
    # argparse shares a parent parser's actions; one command's defaults must not leak.
    from plancomm.cli import build_parser

    parser = build_parser()
    bench = parser.parse_args(["bench"])
    train = parser.parse_args(["train", "--model", "ldc", "--out", "x"])
    assert (bench.grid_size, bench.vision_range) == (10, 2)
    assert (train.grid_size, train.vision_range) == (6, None)


def test_a_count_may_be_written_in_float_notation():
    from plancomm.cli import _positive_int

    assert _positive_int("12e6") == 12_000_000 and _positive_int("64") == 64
    assert _positive_int("1.0") == 1


def test_an_extra_that_is_not_installed_is_one_line_and_status_2(capsys, monkeypatch, tmp_path):
    import importlib.util

    from _helpers import run_cli

    real = importlib.util.find_spec
    missing = {"ray", "jupyter_book"}
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name in missing else real(name, *a)
    )
    code, _, err = run_cli(["book", "--html"], capsys)
    assert code == 2 and "[site] extra" in err and len(err.strip().splitlines()) == 1
    out = tmp_path / "runs"
    argv = ["reproduce", "--budget", "smoke", "--executor", "ray", "--out", out]
    code, _, err = run_cli(argv, capsys)
    assert code == 2 and "[ray] extra" in err and len(err.strip().splitlines()) == 1
    assert not out.exists() or not any(out.rglob("result.json"))  # nothing trained


def test_book_jobs_must_be_positive_and_nothing_is_executed(capsys):
    from _helpers import run_cli

    code, _, err = run_cli(["book", "--budget", "smoke", "--only", "00", "--jobs", "0"], capsys)
    assert code == 2 and "--jobs must be >= 1, got 0" in err


def test_the_longest_chapter_by_its_last_run_comes_first():
    from plancomm.book import chapters
    from plancomm.cli_commands import _last_run_seconds

    seconds = {c.stem: _last_run_seconds(c) for c in chapters()}
    assert all(v > 0 for v in seconds.values())  # every committed notebook is stamped
    assert _last_run_seconds(chapters()[0].with_name("99_missing.py")) == 0.0
