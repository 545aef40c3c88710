"""Intention Communication (Section 5 of the paper): an encoder, the Imagined Trajectory
Generation Module (ITGM) and the Message Generation Network (MGN), one small class each.

    z_t       = ReLU(W_enc [o_t (+) embed(m_{t-1}^(j))] + b_enc)                  (Encoder)
    a~_{t+k}  ~ pi_act(. | z_{t+k})                                               (ITGM)
    z_{t+k+1} = ReLU(W_trans [z_{t+k} (+) embed(a~_{t+k})] + b_trans), k = 0..H-1   (ITGM)
    tau       = <z_{t+1}, ..., z_{t+H}>
    Q, K, V   = tau W_Q, tau W_K, tau W_V;  attention, mean pooling -> v_pooled   (MGN)
    h_1 = ReLU(W_1 v_pooled + b_1),  h_2 = ReLU(W_2 h_1 + b_2)                     (MGN)
    logits^(k) = W_head^(k) h_2 + b_head^(k), k = 1..N_comp                       (MGN)

The real action comes from ``pi_act(. | z_t)``, the same head the rollout reuses. Every layer
has one weight matrix per agent (``AgentLinear``), as in the other models. Inside the model the
activations are *agent-major*, ``(2, N, ...)``: agent first, so each of the ~20 layers of one
forward pass is a single batched matrix product with no transposes (the team-of-two layout
``(N, 2, ...)`` of the other models costs two copies per layer). ``IntentionAgent.forward``
takes and returns the usual ``(N, 2, ...)`` layout.

Decisions where the paper is silent:

* ``pi_act`` is a hidden layer of ``D_hidden`` then a linear layer to the 5 action logits (so
  the action path has the paper's two hidden layers: the encoder and this one); the critic is
  the same shape on ``z_t``.
* Received messages are embedded per component (an ``N_sym x d_embed`` table, ``d_embed = 8``)
  and flattened; at an episode's first step nothing has been received and the embedding input
  is a zero vector.
* The paper's step 7 says the message term's gradient updates ``pi_act``. A sampled (discrete)
  imagined action passes no gradient, so we embed it with the straight-through estimator
  (forward: the sampled one-hot; backward: the softmax), which makes that sentence true.
  ``straight_through=False`` gives the plain, gradient-free reading.
* Imagined actions are sampled while acting and stored, so the update recomputes exactly the
  plan that produced the message.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

from ..names import NUM_ACTIONS, NUM_AGENTS
from .common import AgentLinear, AgentOutput, TeamAgent, sample_categorical


class Encoder(nn.Module):
    """``z_t = ReLU(W_enc [o_t (+) embed(m_{t-1})] + b_enc)``, per agent."""

    def __init__(self, obs_in: int, n_comp: int, n_sym: int, hidden: int, d_embed: int = 8):
        super().__init__()
        self.n_comp, self.n_sym = n_comp, n_sym
        # embed(m): one table per agent, rows = symbols (the same table for every component)
        self.embedding = nn.Parameter(torch.randn(NUM_AGENTS, n_sym, d_embed) / math.sqrt(d_embed))
        self.linear = AgentLinear(obs_in + n_comp * d_embed, hidden)

    def embed(self, received: torch.Tensor) -> torch.Tensor:
        """``received (2, N, N_comp)`` symbols -> ``(2, N, N_comp * d_embed)``; a ``SILENCE``
        token (nothing received yet) embeds as the zero vector. Float bits ``x`` (a gradient
        channel's, two symbols) embed as ``(1 - x) embed(0) + x embed(1)``."""
        if received.is_floating_point():
            on = (received >= 0).to(received.dtype)
            x = received.clamp(0.0, 1.0) * on
            soft = torch.stack((on - x, x), dim=-1)  # (2, N, N_comp, 2): the soft one-hot
            return (
                (soft.flatten(1, 2) @ self.embedding[:, :2]).view(*received.shape, -1).flatten(-2)
            )
        agent = torch.arange(NUM_AGENTS, device=received.device).view(-1, 1, 1)
        rows = self.embedding[agent, received.clamp_min(0)]  # agent i's table, row = symbol
        return (rows * (received >= 0).unsqueeze(-1)).flatten(-2)

    def forward(self, obs_stack: torch.Tensor, received: torch.Tensor) -> torch.Tensor:
        """``(2, N, F*D)``, ``(2, N, N_comp)`` -> ``z_t (2, N, D_hidden)``."""
        return torch.relu(self.linear.major(torch.cat((obs_stack, self.embed(received)), -1)))


class PolicyHead(nn.Module):
    """``pi_act(. | z)``: one hidden layer, then the 5 action logits (shared by the real
    action and every imagined one)."""

    def __init__(self, hidden: int, out: int = NUM_ACTIONS):
        super().__init__()
        self.hidden = AgentLinear(hidden, hidden)
        self.out = AgentLinear(hidden, out)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        """``(2, N, D) -> (2, N, out)``."""
        return self.out.major(torch.relu(self.hidden.major(z)))


class ITGM(nn.Module):
    """The latent rollout: ``H`` imagined steps of ``z_{k+1} = f_trans(z_k, embed(a~_k))``."""

    def __init__(self, hidden: int, horizon: int = 3, d_action: int = 8):
        super().__init__()
        self.horizon = horizon
        self.action_embedding = nn.Parameter(
            torch.randn(NUM_AGENTS, NUM_ACTIONS, d_action) / math.sqrt(d_action)
        )
        self.trans = AgentLinear(hidden + d_action, hidden)

    def forward(
        self,
        z: torch.Tensor,
        policy: PolicyHead,
        imagined: torch.Tensor | None = None,
        generator: torch.Generator | None = None,
        greedy: bool = False,
        straight_through: bool = True,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Roll out from ``z_t (2, N, D)``; returns the plan ``tau (2, N, H, D)`` and the
        imagined actions ``(2, N, H)`` (sampled unless ``imagined`` replays given ones)."""
        plan, actions = [], []
        straight = straight_through and torch.is_grad_enabled()
        agent_index = torch.arange(NUM_AGENTS, device=z.device).view(-1, 1)  # rows' agents
        for k in range(self.horizon):
            logits = policy(z)  # pi_act(. | z_{t+k}): the real action's head
            if imagined is None:
                a = sample_categorical(logits.detach(), generator, greedy)
            else:
                a = imagined[..., k]
            if straight:
                # straight-through: forward the sample's one-hot, backward through softmax
                choice = F.one_hot(a, NUM_ACTIONS).to(z.dtype)  # (2, N, 5)
                probs = torch.softmax(logits, dim=-1)
                choice = choice + (probs - probs.detach())
                a_emb = torch.bmm(choice, self.action_embedding)  # embed(a~_{t+k}), (2, N, E)
            else:  # no gradient to pass: the same rows, looked up (fewer ops while acting)
                a_emb = self.action_embedding[agent_index, a]
            z = torch.relu(self.trans.major(torch.cat((z, a_emb), dim=-1)))  # z_{t+k+1}
            plan.append(z)
            actions.append(a)
        return torch.stack(plan, dim=2), torch.stack(actions, dim=-1)


class MGN(nn.Module):
    """Self-attention over the plan (one head), mean pooling, two hidden layers and
    ``N_comp`` linear heads of ``N_sym`` logits."""

    def __init__(self, hidden: int, n_comp: int = 8, n_sym: int = 8):
        super().__init__()
        self.n_comp, self.n_sym = n_comp, n_sym
        self.qkv = AgentLinear(hidden, 3 * hidden)  # W_Q, W_K, W_V side by side
        self.h1 = AgentLinear(hidden, hidden)
        self.h2 = AgentLinear(hidden, hidden)
        self.heads = AgentLinear(hidden, n_comp * n_sym)  # N_comp heads, stacked
        self.last_attention: torch.Tensor | None = None

    def forward(self, tau: torch.Tensor) -> torch.Tensor:
        """``tau (2, N, H, D)`` -> message logits ``(2, N, N_comp, N_sym)``."""
        q, k, v = self.qkv.major(tau).chunk(3, dim=-1)  # tau W_Q, tau W_K, tau W_V
        scores = q @ k.transpose(-1, -2) / math.sqrt(q.shape[-1])  # (2, N, H, H)
        attention = torch.softmax(scores, dim=-1)  # row i: how plan step i attends over j
        self.last_attention = attention.detach()
        pooled = (attention @ v).mean(dim=2)  # mean pooling over the plan, (2, N, D)
        h = torch.relu(self.h2.major(torch.relu(self.h1.major(pooled))))
        return self.heads.major(h).view(*h.shape[:-1], self.n_comp, self.n_sym)


class IntentionAgent(TeamAgent):
    """The full Intention Communication agent for a team of two."""

    talks = True
    hears_soft_bits = True

    def __init__(
        self,
        obs_dim: int,
        frames: int = 4,
        hidden: int = 64,
        horizon: int = 3,
        message_count: int = 8,
        message_range: int = 8,
        straight_through: bool = True,
    ):
        super().__init__()
        if horizon < 1 or message_count < 1 or message_range < 2:
            raise ValueError(
                f"IntentionAgent needs horizon >= 1, message_count >= 1, message_range >= 2; "
                f"got {horizon}, {message_count}, {message_range}"
            )
        self.obs_dim, self.frames, self.horizon = obs_dim, frames, horizon
        self.message_count, self.message_range = message_count, message_range
        self.straight_through = straight_through
        self.encoder = Encoder(obs_dim * frames, message_count, message_range, hidden)
        self.policy = PolicyHead(hidden)
        self.critic = PolicyHead(hidden, out=1)
        self.itgm = ITGM(hidden, horizon)
        self.mgn = MGN(hidden, message_count, message_range)

    @classmethod
    def from_config(cls, cfg) -> IntentionAgent:
        """Build from a :class:`plancomm.config.Config` (``horizon``, message fields)."""
        return cls(
            cfg.env_config().obs_dim,
            cfg.frames,
            cfg.hidden,
            cfg.horizon,
            cfg.message_count,
            cfg.message_range,
            cfg.straight_through,
        )

    def forward(
        self,
        obs_stack: torch.Tensor,
        received: torch.Tensor,
        replay: torch.Tensor | None = None,
        generator: torch.Generator | None = None,
        greedy: bool = False,
    ) -> AgentOutput:
        """Steps 1-6 of the paper's forward pass: encode, act, imagine, summarise. Takes
        ``(N, 2, ...)`` inputs (and, in ``replay``, imagined actions ``(N, 2, H)`` to reuse)
        and returns ``(N, 2, ...)`` outputs."""
        z = self.encoder(obs_stack.transpose(0, 1), received.transpose(0, 1))
        action_logits = self.policy(z)
        replayed = None if replay is None else replay.transpose(0, 1)
        tau, actions = self.itgm(z, self.policy, replayed, generator, greedy, self.straight_through)
        return AgentOutput(
            action_logits.transpose(0, 1),
            self.critic(z).squeeze(-1).transpose(0, 1),
            self.mgn(tau).transpose(0, 1),
            replay=actions.transpose(0, 1),
        )
