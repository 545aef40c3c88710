"""Parts every agent shares: the :class:`TeamAgent` interface (what an agent can do, asked by
the trainer, the runner and the report instead of checking which model it is), per-agent linear
layers, the MLP trunk, frame stacking and the categorical sampling helpers.

Each of the two agents has its own weights (the paper's LDC agents have "unique weights"). To
run both at once, a layer stores one weight matrix per agent and applies agent ``i``'s matrix to
agent ``i``'s input: inputs are shaped ``(N, 2, features)``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import NamedTuple

import torch
from torch import nn

from ..names import NUM_AGENTS, SILENCE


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
        if x.dim() == 3:  # (agents, N, in): one batched product, no reshapes (fewer ops)
            return torch.baddbmm(self.bias.unsqueeze(1), x, self.weight)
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
    """``(N, 2, NUM_ACTIONS)``: logits of each agent's action distribution."""
    value: torch.Tensor
    """``(N, 2)``: each agent's critic estimate of the team return."""
    message_logits: torch.Tensor | None = None
    """``(N, 2, M, K)``: logits of each agent's M message tokens (None without messages)."""
    replay: torch.Tensor | None = None
    """Samples drawn inside the forward pass (Intention Communication's imagined actions),
    stored with the transition and passed back so the update recomputes the same output."""


class Evaluation(NamedTuple):
    """An agent's verdict on stored actions and messages (what the A2C loss needs)."""

    action_logits: torch.Tensor
    """``(N, 2, NUM_ACTIONS)``: the action distribution's logits."""
    message_logits: torch.Tensor | None
    """``(N, 2, M, K)``: the message distribution's logits (None without messages)."""
    log_prob: torch.Tensor
    """``(N, 2)``: log pi(a_t) of the stored actions."""
    entropy: torch.Tensor
    """``(N, 2)``: entropy of the action distribution."""
    value: torch.Tensor
    """``(N, 2)``: the critic's V(s_t), with its gradient."""
    message_log_prob: torch.Tensor | None
    """``(N, 2)``: sum over tokens of log pi_msg(m_t^k); None for an agent that does not talk."""
    message_entropy: torch.Tensor | None
    """``(N, 2, M)``: entropy of each token's distribution; None without messages."""


class TeamAgent(nn.Module):
    """The interface every agent of the book implements: a team of two that maps stacked
    observations and received messages to action (and message) distributions. The trainer,
    the runner and the report ask it what it can do (``talks``, ``message_range``,
    ``message_count``, :meth:`evaluate_actions`), never which model it is."""

    talks: bool = False
    """Whether the agent sends messages."""
    message_range: int = 0
    """K, symbols per message token (0 for an agent that does not talk)."""
    message_count: int = 0
    """M, tokens per message (0 for an agent that does not talk)."""
    hears_soft_bits: bool = False
    """Whether it can hear DIAL's soft bits (float messages in [0, 1]) as well as symbols."""

    @classmethod
    def from_config(cls, cfg) -> TeamAgent:
        """Build the agent that ``cfg`` (a :class:`plancomm.config.Config`) describes."""
        raise NotImplementedError

    def silence(self, num_envs: int, device: torch.device | str = "cpu") -> torch.Tensor:
        """What each agent hears before any message was sent: ``SILENCE`` in every token,
        ``(num_envs, 2, max(M, 1))``, which the agents read as a zero input (an agent that does
        not talk ignores it)."""
        return torch.full(
            (num_envs, NUM_AGENTS, max(self.message_count, 1)),
            SILENCE,
            dtype=torch.long,
            device=device,
        )

    def evaluate_actions(
        self,
        obs_stack: torch.Tensor,
        received: torch.Tensor,
        actions: torch.Tensor,
        messages: torch.Tensor | None = None,
        replay: torch.Tensor | None = None,
    ) -> Evaluation:
        """Recompute the forward pass on stored inputs (and internal samples ``replay``) and
        score the stored ``actions`` and ``messages``: the terms of the A2C loss."""
        out = self(obs_stack, received, replay=replay)
        logp, entropy = log_prob_entropy(out.action_logits, actions)
        if out.message_logits is None:
            return Evaluation(out.action_logits, None, logp, entropy, out.value, None, None)
        m_logp, m_entropy = log_prob_entropy(out.message_logits, messages)
        return Evaluation(
            out.action_logits,
            out.message_logits,
            logp,
            entropy,
            out.value,
            m_logp.sum(-1),
            m_entropy,
        )


class MessageDecoder(nn.Module):
    """The grounding ingredient's decoder (Lin et al. 2021): from a sender's message
    distribution ``(N, 2, M*K)`` back to its newest observation frame ``(N, 2, obs_dim)``, one
    hidden layer per agent."""

    def __init__(self, message_dim: int, hidden: int, obs_dim: int) -> None:
        super().__init__()
        self.hidden = AgentLinear(message_dim, hidden)
        self.out = AgentLinear(hidden, obs_dim)

    def forward(self, message_probs: torch.Tensor) -> torch.Tensor:
        """``(N, 2, M*K) -> (N, 2, obs_dim)``."""
        return self.out(torch.relu(self.hidden(message_probs)))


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
    logits: torch.Tensor, choice: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Log-probability of ``choice`` and entropy under the categorical ``logits``.

    Normalised as ``logits - logsumexp(logits)``: the same function as ``log_softmax``, and
    ~5x faster on CPU for many short rows (Intention Communication's 8 x 8 message logits)."""
    logp_all = logits - logits.logsumexp(-1, keepdim=True)
    logp = logp_all.gather(-1, choice.unsqueeze(-1)).squeeze(-1)
    entropy = -(logp_all.exp() * logp_all).sum(-1)
    return logp, entropy
