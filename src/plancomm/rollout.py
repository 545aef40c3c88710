"""Running a policy on the batched core and measuring its episodes.

A *policy* is a callable ``policy(obs, core) -> actions`` taking the observations
``(B, 2, obs_dim)`` and the core (scripted policies read its privileged state) and returning
joint actions ``(B, 2)``. It may have a ``reset(num_envs)`` method, called before the first
step. :func:`run_episodes` plays exactly one episode in each of ``episodes`` copies, so short
episodes are not over-represented (stopping at the first N finished episodes would be biased).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

from .env.core import NUM_ACTIONS, GridConfig, GridCore

Policy = Callable[[torch.Tensor, GridCore], torch.Tensor]


@dataclass
class EpisodeStats:
    """Per-episode outcomes of a batch of episodes (NumPy arrays of length ``episodes``)."""

    success: np.ndarray
    """Whether the episode ended in success."""
    length: np.ndarray
    """Steps taken (the success step, or ``max_cycles`` when truncated)."""
    ret: np.ndarray
    """Undiscounted team return."""

    @property
    def success_rate(self) -> float:
        """Fraction of episodes that succeeded."""
        return float(self.success.mean())

    @property
    def mean_steps_to_success(self) -> float:
        """Average length of the successful episodes (NaN when none succeeded)."""
        return float(self.length[self.success].mean()) if self.success.any() else float("nan")


class RandomPolicy:
    """Uniformly random actions for both agents, from its own seeded generator."""

    def __init__(self, seed: int = 0) -> None:
        self.generator = torch.Generator().manual_seed(seed)

    def __call__(self, obs: torch.Tensor, core: GridCore) -> torch.Tensor:
        """Draw ``(B, 2)`` actions in 0..4."""
        return torch.randint(0, NUM_ACTIONS, (core.num_envs, 2), generator=self.generator).to(
            core.device
        )


@torch.inference_mode()
def run_episodes(
    policy: Policy,
    config: GridConfig,
    episodes: int,
    seed: int = 0,
    device: str = "cpu",
) -> EpisodeStats:
    """Play one episode in each of ``episodes`` copies of the environment and return their
    outcomes. Same policy, config, episodes and seed: the same numbers."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    core = GridCore(config, num_envs=episodes, device=device, seed=seed)
    obs = core.reset()
    if hasattr(policy, "reset"):
        policy.reset(episodes)
    active = torch.ones(episodes, dtype=torch.bool, device=core.device)
    success = torch.zeros(episodes, dtype=torch.bool, device=core.device)
    length = torch.zeros(episodes, dtype=torch.long, device=core.device)
    ret = torch.zeros(episodes, device=core.device)
    for _ in range(config.max_cycles):
        actions = policy(obs, core)
        reward, terminated, truncated = core.step(actions)
        ret += reward * active
        length += active.long()
        success |= terminated & active
        active &= ~(terminated | truncated)
        if not active.any():
            break
        obs = core.observe()
    return EpisodeStats(success.cpu().numpy(), length.cpu().numpy(), ret.cpu().numpy())
