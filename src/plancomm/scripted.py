"""Scripted reference policies that read the true state: yardsticks for the learned agents."""

from __future__ import annotations

import torch

from .env.core import GridCore


def _step_towards(pos: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """The action that moves ``pos`` one cell along a shortest path to ``target`` (rows first),
    or 0 (stay) when already there. Shapes ``(..., 2)`` -> ``(...)``."""
    d = target - pos
    dr, dc = d[..., 0], d[..., 1]
    action = torch.zeros(dr.shape, dtype=torch.long, device=pos.device)
    action = torch.where(dc > 0, 4, action)
    action = torch.where(dc < 0, 3, action)
    action = torch.where(dr > 0, 2, action)
    action = torch.where(dr < 0, 1, action)
    return action


def optimal_assignment(agents: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
    """For each copy, whether agent 0 should take goal 1 (and agent 1 goal 0).

    Picks the assignment with the smaller makespan (the later of the two arrival times, in
    Manhattan distance), ties broken by the smaller total distance. ``(B, 2, 2)`` inputs.
    """
    dist = (agents.unsqueeze(2) - goals.unsqueeze(1)).abs().sum(-1)  # (B, agent, goal)
    straight = torch.stack((dist[:, 0, 0], dist[:, 1, 1]), dim=1)
    crossed = torch.stack((dist[:, 0, 1], dist[:, 1, 0]), dim=1)
    key_s = straight.amax(1) * 1000 + straight.sum(1)
    key_c = crossed.amax(1) * 1000 + crossed.sum(1)
    return key_c < key_s


def optimal_steps(agents: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
    """The fewest steps in which two agents can occupy both goals: the smaller makespan."""
    dist = (agents.unsqueeze(2) - goals.unsqueeze(1)).abs().sum(-1)
    straight = torch.maximum(dist[:, 0, 0], dist[:, 1, 1])
    crossed = torch.maximum(dist[:, 0, 1], dist[:, 1, 0])
    return torch.minimum(straight, crossed)


class OraclePolicy:
    """Sees everything and coordinates perfectly: both agents head straight for the goals of
    the optimal assignment. Its episode length is the shortest possible, so its success rate
    and steps bound every learned policy from above."""

    def __call__(self, obs: torch.Tensor, core: GridCore) -> torch.Tensor:
        """Joint actions ``(B, 2)`` from the true state."""
        agents, goals = core.agents, core.goals
        if core.config.forced_communication:
            crossed = torch.zeros(core.num_envs, dtype=torch.bool, device=core.device)
        else:
            crossed = optimal_assignment(agents, goals)
        target0 = torch.where(crossed.unsqueeze(1), goals[:, 1], goals[:, 0])
        target1 = torch.where(crossed.unsqueeze(1), goals[:, 0], goals[:, 1])
        return _step_towards(agents, torch.stack((target0, target1), dim=1))
