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


def plans_record(
    arm, setting, seed, greedy, solve=None, deadline=None, plateau=None, experiment="plans", lr=3e-3
):
    """A plans run's record made by hand: greedy success ``greedy`` (sampled 1 point less,
    10% with shuffled messages), 1.5 speaker bits, a decoder at 70% against guessing's 10%, and
    the optional solve step, deadline
    success and plateau windows (training success at 60%, 80% and 100% of the run)."""
    import dataclasses

    from plancomm.budgets import get_budget
    from plancomm.experiments import plans_spec

    spec = plans_spec(experiment, arm, setting, seed, get_budget("paper"), lr)
    ev = {
        "greedy/none": {"success_rate": greedy},
        "sampled/none": {"success_rate": greedy - 0.01},
        "greedy/shuffle": {"success_rate": 0.1},
    }
    r = {
        "spec": dataclasses.asdict(spec),
        "env_steps": spec.env_steps,
        "evaluations": ev,
        "solve": {"solve_env_steps": solve, "curve": [[1000, 0.1], [2000, greedy]]},
        "channel": {
            "speaker_bits": [1.0, 2.0],
            "decoded": [0.6, 0.8],
            "decoded_majority": [0.1, 0.1],
            "saturation": 0.9,
            "listening": 0.5,
        },
    }
    if plateau is not None:  # training success 60%, 80% and 100% of the way through
        r["plateau"] = dict(
            zip(("success_at_0.6", "success_before", "success_last"), plateau, strict=True)
        )
    if deadline is not None:
        r["deadline"] = {"max_cycles": 3, "greedy/none": deadline, "greedy/shuffle": 0.2}
    return record(r)
