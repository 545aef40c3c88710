"""The device path (``--device``; CUDA checked where work starts) and the time-to-solve
benchmark (``bench --solve``)."""

from __future__ import annotations

import json

import pytest
import torch
from _helpers import run_cli, tiny

from plancomm import bench, bench_solve
from plancomm.a2c import train
from plancomm.config import Config, check_device
from plancomm.rollout import Runner

NO_CUDA = not torch.cuda.is_available()


def test_check_device_names_the_bad_device_and_what_is_allowed():
    assert check_device("cpu") == torch.device("cpu")
    for bad in ("tpu", "cuda:x", "cpu:1", ""):
        with pytest.raises(ValueError, match="device must be 'cpu', 'cuda' or 'cuda:N'"):
            check_device(bad)
    with pytest.raises(ValueError, match="device must be"):
        Config(device="gpu")  # a name that cannot be a device is refused at once
    if NO_CUDA:
        with pytest.raises(ValueError, match=r"device='cuda:0' needs CUDA"):
            check_device("cuda:0")
        cfg = Config(device="cuda")  # a CUDA run's config still reads back here ...
        with pytest.raises(ValueError, match="needs CUDA"):
            train(cfg, progress=False)  # ... but does not train


def test_the_runner_keeps_every_tensor_on_the_configs_device():
    from plancomm.config import make_agent

    cfg = tiny()
    runner = Runner(make_agent(cfg), cfg, 4, seed=0)
    runner.reset()
    t = runner.step(autoreset=True)
    want = torch.device(cfg.device)
    for name in ("stack", "received", "actions", "messages", "value", "reward", "terminated"):
        assert getattr(t, name).device == want, name
    assert runner.core.device == want and runner.generator.device == want


@pytest.mark.skipif(not NO_CUDA, reason="this machine has CUDA")
@pytest.mark.parametrize(
    "argv",
    [
        ["train", "--model", "nocomm", "--device", "cuda", "--out", "{tmp}/r"],
        ["bench", "--device", "cuda", "--seconds", "0.01"],
        ["evaluate", "--run", "{tmp}/r", "--device", "cuda"],
    ],
)
def test_device_cuda_without_cuda_is_one_line_and_status_2(argv, tmp_path, capsys):
    code, _, err = run_cli([a.format(tmp=tmp_path) for a in argv], capsys)
    assert code == 2 and "needs CUDA" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_a_run_made_on_another_device_is_the_same_run(tmp_path):
    from plancomm.budgets import get_budget
    from plancomm.experiments import registry
    from plancomm.runcheck import check_run
    from plancomm.runio import write_json
    from plancomm.sweep import run_one

    budget = get_budget("smoke")
    spec = next(s for s in registry(budget, ["baseline"], 1))
    run_one(spec, budget, tmp_path)
    path = tmp_path / spec.run_id / "config.json"
    data = json.loads(path.read_text())
    write_json(path, data | {"device": "cuda"})
    assert check_run(tmp_path, spec, budget) is not None  # not stale: only where it ran differs
    write_json(path, data | {"lr": 0.5})
    with pytest.raises(ValueError, match=r"made with other settings: lr 0\.5"):
        check_run(tmp_path, spec, budget)


# ---------------------------------------------------------------------------- time to solve
def test_time_to_solve_gives_null_when_the_cap_comes_first():
    r = bench.time_to_solve(
        "nocomm", cap_env_steps=2560, interval=1280, episodes=16, progress=False
    )
    assert r["solve_env_steps"] is None and r["solve_wall_s"] is None
    assert [steps for steps, _ in r["curve"]] == [1280, 2560]  # evaluated at every interval
    assert r["best_greedy_success"] == max(s for _, s in r["curve"]) < bench.SOLVE_TARGET


def test_time_to_solve_stops_at_the_first_evaluation_past_the_target(monkeypatch):
    monkeypatch.setattr(bench_solve, "SOLVE_TARGET", 0.0)  # any policy "solves" it
    r = bench.time_to_solve(
        "nocomm", cap_env_steps=50_000, interval=1280, episodes=16, progress=False
    )
    assert r["solve_env_steps"] == 1280 and len(r["curve"]) == 1  # stopped there
    assert 0 < r["solve_wall_s"] < 60
    with pytest.raises(ValueError, match="model must be one of nocomm, ldc, ic, got 'x'"):
        bench.time_to_solve("x", 10)
    with pytest.raises(ValueError, match="interval must be >= 1, got 0"):
        bench.time_to_solve("ldc", 10, interval=0)


def test_bench_solve_prints_one_json_line_with_the_solve_keys(capsys):
    code, out, _ = run_cli(
        [
            "bench",
            "--solve",
            "--solve-models",
            "nocomm",
            "--solve-cap",
            "1280",
            "--solve-interval",
            "1280",
            "--json",
        ],
        capsys,
    )
    assert code == 0
    result = json.loads(out.strip().splitlines()[-1])
    assert result["solve_env_steps"] == {"nocomm": None} and result["solve_wall_s"] == {
        "nocomm": None
    }
    assert "not solved within 1,280 env steps" in out
    code, _, err = run_cli(["bench", "--solve", "--solve-models", "nocomm,zz"], capsys)
    assert code == 2 and "--solve-models names ['zz']" in err


def test_a_run_trained_elsewhere_loads_onto_the_cpu(tmp_path):
    import dataclasses

    from plancomm.runio import load_run, save_run

    result = train(tiny(), progress=False)
    moved = dataclasses.replace(result, config=dataclasses.replace(result.config, device="cuda"))
    save_run(moved, tmp_path)  # what a GPU run writes: its config names the device it used
    agent, cfg = load_run(tmp_path)
    assert cfg.device == "cpu" and all(p.device.type == "cpu" for p in agent.parameters())


def test_the_forced_3x3_solve_task_uses_the_plans_arms_and_their_searched_rates(monkeypatch):
    from plancomm import plans_registry

    monkeypatch.setattr(plans_registry, "plans_learning_rates", lambda: {("forced", "ldc"): 3e-3})
    setting, fields, target = bench.solve_task("ldc", "forced-3x3")
    assert setting == "3x3 FO forced T20" and target == 0.9
    assert fields == {
        "message_range": 2,
        "message_count": 6,
        "lr": 3e-3,
        "channel": "straight-through",
    }
    with pytest.raises(ValueError, match="needs ic's learning rate"):
        bench.solve_task("ic", "forced-3x3")
    with pytest.raises(ValueError, match="talking models"):
        bench.solve_task("nocomm", "forced-3x3")
    with pytest.raises(ValueError, match="task must be one of"):
        bench.solve_task("ldc", "forced-9x9")
