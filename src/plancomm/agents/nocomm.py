"""The baseline that does not communicate: frame stack -> two hidden layers -> actor, critic.

The paper: "The actor and critic are separate neural networks with shared initial layers." We
read the two hidden layers as the shared initial layers and the actor and critic as separate
linear heads on them (per agent; the agents share nothing).
"""

from __future__ import annotations

import torch

from ..names import NUM_ACTIONS
from .common import AgentLinear, AgentOutput, TeamAgent, Trunk


class NoCommAgent(TeamAgent):
    """Two independent actor-critics that see only their own stacked observations."""

    def __init__(self, obs_dim: int, frames: int = 4, hidden: int = 64, layers: int = 2):
        super().__init__()
        self.obs_dim, self.frames = obs_dim, frames
        self.trunk = Trunk(obs_dim * frames, hidden, layers)
        self.actor = AgentLinear(hidden, NUM_ACTIONS)
        self.critic = AgentLinear(hidden, 1)

    @classmethod
    def from_config(cls, cfg) -> NoCommAgent:
        """Build from a :class:`plancomm.config.Config` (``frames``, ``hidden``, ``layers``)."""
        return cls(cfg.env_config().obs_dim, cfg.frames, cfg.hidden, cfg.layers)

    def forward(
        self, obs_stack: torch.Tensor, received: torch.Tensor | None = None, **_: object
    ) -> AgentOutput:
        """``obs_stack (N, 2, F*D)`` -> action logits and values (``received`` is ignored)."""
        h = self.trunk(obs_stack)
        return AgentOutput(self.actor(h), self.critic(h).squeeze(-1))
