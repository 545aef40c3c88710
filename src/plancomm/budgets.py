"""The three compute budgets of the book, in one table.

``smoke`` is for CI and nbmake (every notebook in about a minute), ``quick`` the classroom
default (minutes per notebook: the live runs show the machinery, and an effect where minutes
allow; the findings come from the committed ``paper``-budget runs) and ``paper`` the full
reproduction. A notebook calls :func:`get_budget`, which reads ``PLANCOMM_BUDGET``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

ENV_VAR = "PLANCOMM_BUDGET"
DEFAULT_BUDGET = "quick"


@dataclass(frozen=True)
class Budget:
    """How much compute one run of a chapter may spend."""

    name: str
    """``smoke``, ``quick`` or ``paper``."""
    summary: str
    """What the budget is for, in a line."""
    eval_episodes: int
    """Episodes to evaluate a fixed policy (random, scripted or trained) per setting."""
    animation_steps: int
    """Longest episode replay drawn as an animation in the book."""
    bench_seconds: float
    """Wall-clock seconds each throughput measurement of ``plancomm bench`` runs for."""
    seeds: int
    """Independent training runs (seeds) per experiment."""
    train_env_steps_small: int
    """Training length, in environment steps, on grids up to 6 x 6."""
    train_env_steps_large: int
    """Training length, in environment steps, on the 10 x 10 and 15 x 15 grids."""
    capacity_env_steps: int
    """Training length of each run of the message-capacity sweep (Table 6)."""
    long_env_steps: int
    """Training length of the long runs beyond Table 5 (10 x 10, rolling scheme)."""
    table5_env_steps: int
    """Training length of every Table 5 run (both grids, every row). At ``paper`` it is chosen
    from learning curves, not fixed at 3M steps (this book's first length; the paper states no
    training length): the corrected learner's curves on 10 x 10 leave the random level after
    about 3M steps and flatten by about 10M (book chapter 06 checks the plateau criterion of
    :func:`plancomm.results.plateau` on every run)."""
    agent_eval_episodes: int
    """Evaluation episodes per trained agent and evaluation condition."""
    plans_scale: float = 1.0
    """The plans-versus-percepts sweep's step caps (set per grid at ``paper``) times this; below
    ``paper`` that sweep trains one seed of each main arm on the smallest forced grid, and its
    learning-rate search is not run (its committed choice is used)."""
    default_experiments: tuple[str, ...] | None = None
    """What ``reproduce`` trains when no ``--only`` is given (None: every experiment). ``quick``
    trains the tables a class can watch in minutes; ``paper`` keeps everything."""
    emergence_env_steps: int = 1_500_000
    """Training length of each arm of chapter 3's live emergence run (forced communication on
    3 x 3, :mod:`plancomm.emergence`): three arms in two processes, about 3 minutes at 1.5M."""

    def train_env_steps(self, grid_size: int) -> int:
        """Training length for a grid of side ``grid_size``."""
        return self.train_env_steps_small if grid_size <= 6 else self.train_env_steps_large


BUDGETS: dict[str, Budget] = {
    "smoke": Budget(
        name="smoke",
        summary="CI and nbmake: every notebook in about a minute, numbers not meaningful",
        eval_episodes=256,
        animation_steps=12,
        bench_seconds=0.2,
        seeds=1,
        train_env_steps_small=20_000,
        train_env_steps_large=20_000,
        capacity_env_steps=10_000,
        long_env_steps=20_000,
        table5_env_steps=20_000,
        agent_eval_episodes=64,
        plans_scale=0.005,
        emergence_env_steps=20_000,
    ),
    "quick": Budget(
        name="quick",
        summary="classroom default: minutes per notebook; live runs show the machinery, the "
        "findings come from the committed paper-budget runs",
        eval_episodes=8192,
        animation_steps=40,
        bench_seconds=1.5,
        seeds=2,
        train_env_steps_small=1_000_000,
        train_env_steps_large=300_000,
        capacity_env_steps=300_000,
        long_env_steps=600_000,
        table5_env_steps=300_000,
        agent_eval_episodes=500,
        plans_scale=0.6,
        default_experiments=("table3", "table4", "table5", "plans"),
        emergence_env_steps=1_500_000,
    ),
    "paper": Budget(
        name="paper",
        summary="the full reproduction: the paper's settings, several seeds",
        eval_episodes=100_000,
        animation_steps=60,
        bench_seconds=3.0,
        seeds=5,
        train_env_steps_small=3_000_000,
        train_env_steps_large=3_000_000,
        capacity_env_steps=500_000,
        long_env_steps=12_000_000,
        table5_env_steps=12_000_000,
        agent_eval_episodes=2000,
        emergence_env_steps=1_500_000,
    ),
}


def get_budget(name: str | None = None) -> Budget:
    """The budget called ``name``; without a name, the one ``PLANCOMM_BUDGET`` names (default
    ``quick``). An unknown name is a ValueError that lists the known ones."""
    if name is None:
        name = os.environ.get(ENV_VAR, DEFAULT_BUDGET).strip() or DEFAULT_BUDGET
    try:
        return BUDGETS[name]
    except KeyError:
        source = f"{ENV_VAR}={name!r}" if name == os.environ.get(ENV_VAR) else repr(name)
        raise ValueError(f"unknown budget {source}: choose one of {', '.join(BUDGETS)}") from None
