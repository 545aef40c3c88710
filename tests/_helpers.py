"""Helpers shared by the unit tests: small, fast configurations and runners."""

from __future__ import annotations

import torch

from plancomm.cli import main
from plancomm.config import Config, make_agent
from plancomm.rollout import Runner, Transition


def tiny(**kw) -> Config:
    """A small, fast configuration."""
    base = dict(
        model="ldc",
        grid_size=4,
        max_cycles=20,
        num_envs=8,
        total_env_steps=1000,
        frames=2,
        hidden=16,
        eval_episodes=16,
    )
    base.update(kw)
    return Config(**base)


def make_runner(ablate="none", num_envs=16, seed=0, training=False, **kw) -> Runner:
    cfg = tiny(num_envs=num_envs, **kw)
    torch.manual_seed(seed)
    return Runner(make_agent(cfg), cfg, num_envs, seed=seed, ablate=ablate, training=training)


def play(runner: Runner, steps: int, autoreset: bool = False) -> list[Transition]:
    runner.reset()
    return [runner.step(autoreset=autoreset) for _ in range(steps)]


def run_cli(argv, capsys) -> tuple[int, str, str]:
    """``plancomm``'s exit status (argparse errors exit, the others return) and its output."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def record(raw: dict):
    """A typed run record from a hand-written ``result.json`` dict that gives only what a test
    is about (success rates, steps): the other evaluation fields get neutral values."""
    from plancomm.experiments import RunSpec
    from plancomm.records import from_json

    spec = RunSpec(**raw["spec"])
    raw = {"run_id": spec.run_id, "env_steps": spec.env_steps, "evaluations": {}, **raw}
    evaluations = {
        key: {
            "greedy": not key.startswith("sampled"),
            "episodes": 100,
            "mean_return": 0.0,
            "mean_length": 0.0,
            "avg_steps": None,
            **ev,
        }
        for key, ev in raw["evaluations"].items()
    }
    return from_json({"train_wall_s": 1.0, **raw, "evaluations": evaluations})
