"""Parts every agent shares: per-agent linear layers, the MLP trunk, frame stacking and the
categorical sampling helpers.

Each of the two agents has its own weights (the paper's LDC agents have "unique weights"). To
run both at once, a layer stores one weight matrix per agent and applies agent ``i``'s matrix to
agent ``i``'s input: inputs are shaped ``(N, 2, features)``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import torch
from torch import nn

NUM_AGENTS = 2


class AgentLinear(nn.Module):
    """``y[:, i] = x[:, i] @ W_i + b_i`` for each agent ``i``: two independent linear layers
    evaluated in one batched matrix product. Initialised like ``nn.Linear``."""

    def __init__(self, in_features: int, out_features: int, num_agents: int = NUM_AGENTS):
        super().__init__()
        self.in_features, self.out_features = in_features, out_features
        bound = 1.0 / math.sqrt(in_features)
        self.weight = nn.Parameter(
            torch.empty(num_agents, in_features, out_features).uniform_(-bound, bound)
        )
        self.bias = nn.Parameter(torch.empty(num_agents, out_features).uniform_(-bound, bound))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``(N, agents, in) -> (N, agents, out)``."""
        return torch.baddbmm(self.bias.unsqueeze(1), x.transpose(0, 1), self.weight).transpose(0, 1)

    def major(self, x: torch.Tensor) -> torch.Tensor:
        """The same layer on agent-major inputs ``(agents, ..., in) -> (agents, ..., out)``: no
        transposes, so a deep model that keeps its activations agent-major pays none."""
        flat = x.reshape(x.shape[0], -1, x.shape[-1])
        y = torch.baddbmm(self.bias.unsqueeze(1), flat, self.weight)
        return y.view(*x.shape[:-1], self.out_features)


class Trunk(nn.Module):
    """The paper's "two hidden layers of 64 with ReLU", one copy per agent."""

    def __init__(self, in_features: int, hidden: int = 64, layers: int = 2):
        super().__init__()
        dims = [in_features] + [hidden] * layers
        self.layers = nn.ModuleList(AgentLinear(a, b) for a, b in itertools.pairwise(dims))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``(N, agents, in) -> (N, agents, hidden)``."""
        for layer in self.layers:
            x = torch.relu(layer(x))
        return x


@dataclass
class AgentOutput:
    """What one forward pass of a team of two agents produces."""

    action_logits: torch.Tensor
    """``(N, 2, 5)``: logits of each agent's action distribution."""
    value: torch.Tensor
    """``(N, 2)``: each agent's critic estimate of the team return."""
    message_logits: torch.Tensor | None = None
    """``(N, 2, M, K)``: logits of each agent's M message tokens (None without messages)."""
    replay: dict[str, torch.Tensor] | None = None
    """Samples drawn inside the forward pass (Intention Communication's imagined actions),
    stored with the transition and passed back so the update recomputes the same output."""


class FrameStack:
    """The last ``frames`` observations of every agent, oldest first, as one flat vector.

    At an episode's start the older frames are zeros ("no observation yet")."""

    def __init__(self, num_envs: int, obs_dim: int, frames: int, device: torch.device):
        self.frames, self.obs_dim = frames, obs_dim
        self.buffer = torch.zeros(num_envs, NUM_AGENTS, frames * obs_dim, device=device)

    def reset(self, obs: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """Start new stacks (where ``mask``) holding only ``obs`` (B, 2, D); returns the stacks."""
        if mask is None:
            self.buffer.zero_()
            self.buffer[:, :, -self.obs_dim :] = obs
        else:
            fresh = torch.zeros_like(self.buffer)
            fresh[:, :, -self.obs_dim :] = obs
            self.buffer = torch.where(mask.view(-1, 1, 1), fresh, self.buffer)
        return self.buffer

    def push(self, obs: torch.Tensor) -> torch.Tensor:
        """Append the newest frame, dropping the oldest; returns the stacks ``(B, 2, F*D)``."""
        self.buffer = torch.cat((self.buffer[:, :, self.obs_dim :], obs), dim=-1)
        return self.buffer


def sample_categorical(
    logits: torch.Tensor, generator: torch.Generator | None = None, greedy: bool = False
) -> torch.Tensor:
    """One sample per row of the last axis of ``logits`` (Gumbel-max), or the argmax."""
    if greedy:
        return logits.argmax(-1)
    u = torch.rand(logits.shape, generator=generator, device=logits.device)
    return (logits - torch.log(-torch.log(u.clamp_min(1e-20)))).argmax(-1)


def log_prob_entropy(
    logits: torch.Tensor, choice: torch.Tensor, via_logsumexp: bool = False
) -> tuple[torch.Tensor, torch.Tensor]:
    """Log-probability of ``choice`` and entropy under the categorical ``logits``.

    ``via_logsumexp`` normalises as ``logits - logsumexp(logits)``: the same function, ~5x
    faster than torch's CPU ``log_softmax`` on many short rows (Intention Communication's
    8 x 8 message logits); off by default so the committed LDC runs stay bit-identical."""
    if via_logsumexp:
        logp_all = logits - logits.logsumexp(-1, keepdim=True)
    else:
        logp_all = torch.log_softmax(logits, dim=-1)
    logp = logp_all.gather(-1, choice.unsqueeze(-1)).squeeze(-1)
    entropy = -(logp_all.exp() * logp_all).sum(-1)
    return logp, entropy
