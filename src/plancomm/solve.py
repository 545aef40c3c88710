"""Time to solve: watch a training run's greedy success and, once it reaches a target, let it
train a little longer and stop.

:class:`SolveWatch` is a callback for :func:`plancomm.a2c.train` (``on_update``): every
``interval`` env steps it evaluates greedy success (greedy actions and messages) on a fixed set
of episodes and records the curve; the first check at or above ``target`` marks the run solved,
and training stops once the run has trained ``extend`` times the steps it took (``extend=1``:
at once; ``None``: never early). The evaluations are timed apart from training.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field


@dataclass
class SolveWatch:
    """Greedy success every ``interval`` env steps, and the step at which it first reached
    ``target``; stops training at ``extend`` times that step."""

    cfg: object
    """The run's :class:`~plancomm.config.Config` (what the evaluation episodes play)."""
    target: float
    """Greedy success that counts as solved."""
    interval: int
    """Env steps between checks."""
    episodes: int
    """Evaluation episodes per check."""
    extend: float | None = None
    """Stop at ``extend`` times the solving step (>= 1); None trains to the end."""
    curve: list[tuple[int, float]] = field(default_factory=list)
    solved_at: int | None = None
    solved_wall_s: float | None = None
    eval_s: float = 0.0
    _next: int = 0

    def __post_init__(self) -> None:
        if not 0.0 <= self.target <= 1.0:
            raise ValueError(f"target must be a success rate in [0, 1], got {self.target!r}")
        for name in ("interval", "episodes"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an int >= 1, got {value!r}")
        if self.extend is not None and self.extend < 1:
            raise ValueError(f"extend must be None or >= 1, got {self.extend!r}")
        self._next = self.interval

    def __call__(self, row: dict, agent) -> bool:
        """``on_update``: check greedy success when due; True stops training."""
        from .evaluation import evaluate

        steps = int(row["env_steps"])
        if self.solved_at is not None and self.extend is not None:
            if steps >= self.extend * self.solved_at:
                return True
        if steps < self._next and steps < self.cfg.total_env_steps:
            return False
        while self._next <= steps:
            self._next += self.interval
        trained_s = row["wall_s"] - self.eval_s  # the row's clock ran through earlier checks
        start = time.perf_counter()
        success = float(evaluate(agent, self.cfg, self.episodes, greedy=True)["success_rate"])
        self.eval_s += time.perf_counter() - start
        self.curve.append((steps, success))
        if self.solved_at is None and success >= self.target:
            self.solved_at, self.solved_wall_s = steps, trained_s
            return self.extend is not None and self.extend <= 1
        return False

    def record(self) -> dict:
        """The JSON-ready outcome: target, checks, the solving step (None if never) and the
        greedy-success curve."""
        return {
            "target": self.target,
            "interval": self.interval,
            "episodes": self.episodes,
            "extend": self.extend,
            "solve_env_steps": self.solved_at,
            "solve_wall_s": None if self.solved_wall_s is None else round(self.solved_wall_s, 3),
            "eval_wall_s": round(self.eval_s, 3),
            "best_greedy_success": max((s for _, s in self.curve), default=None),
            "curve": [[s, g] for s, g in self.curve],
        }
