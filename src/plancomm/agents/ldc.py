"""Learned Direct Communication (Section 4 of the paper).

> each agent's policy network outputs both an action and a message:
> pi(a_t^(i), m_t^(i) | o_t^(i), m_{t-1}^(j)) ... a single binary value, m_t^(i) in {0, 1}.
> The network outputs logits for the action (passed through softmax) and message (passed
> through sigmoid). During training, both are sampled.

Generalised to M tokens of K symbols for the capacity study (Table 6). With K = 2 and M = 1 the
message head outputs one logit l and P(m = 1) = sigmoid(l): we store it as the two categorical
logits (0, l), which is exactly that Bernoulli. The received binary message enters the network as
the bit itself; a received K-ary token as a one-hot vector. At an episode's first step nothing
has been received yet (``names.SILENCE``): the input is the all-zero vector (for the single bit
that is the same input as bit 0, as the paper's network has no other way to say "nothing").
"""

from __future__ import annotations

import torch

from ..names import NUM_ACTIONS
from .common import AgentLinear, AgentOutput, TeamAgent, Trunk


def message_features(received: torch.Tensor, message_range: int) -> torch.Tensor:
    """Network input for received messages ``(N, 2, M)`` of symbols in ``0..K-1`` (or
    ``SILENCE``, a zero input): the bit for binary single tokens, else one-hot per token,
    flattened to ``(N, 2, M*K)``; float messages are DIAL's soft bits, read as ``(1 - x, x)``."""
    heard = received >= 0
    if received.is_floating_point():  # DIAL's soft bits x in [0, 1]: the one-hot (1 - x, x)
        on = heard.to(received.dtype)
        x = received.clamp(0.0, 1.0) * on
        if received.shape[-1] == 1 and message_range == 2:
            return x
        return torch.stack((on - x, x), dim=-1).flatten(-2)
    if message_range == 2 and received.shape[-1] == 1:
        return received.clamp_min(0).float()
    onehot = torch.nn.functional.one_hot(received.clamp_min(0), message_range).float()
    return (onehot * heard.unsqueeze(-1)).flatten(-2)


def message_input_dim(message_count: int, message_range: int) -> int:
    """Width of :func:`message_features`."""
    return 1 if (message_range == 2 and message_count == 1) else message_count * message_range


class LDCAgent(TeamAgent):
    """Actor-critics whose input includes the teammate's last message and whose output
    includes a message of ``message_count`` tokens in ``0..message_range-1``."""

    talks = True
    hears_soft_bits = True

    def __init__(
        self,
        obs_dim: int,
        frames: int = 4,
        hidden: int = 64,
        layers: int = 2,
        message_range: int = 2,
        message_count: int = 1,
    ):
        super().__init__()
        if message_range < 2 or message_count < 1:
            raise ValueError(
                f"messages need message_range >= 2 and message_count >= 1, got "
                f"message_range={message_range}, message_count={message_count}"
            )
        self.obs_dim, self.frames = obs_dim, frames
        self.message_range, self.message_count = message_range, message_count
        in_dim = obs_dim * frames + message_input_dim(message_count, message_range)
        self.trunk = Trunk(in_dim, hidden, layers)
        self.actor = AgentLinear(hidden, NUM_ACTIONS)
        self.critic = AgentLinear(hidden, 1)
        self.binary = message_range == 2 and message_count == 1
        out = 1 if self.binary else message_count * message_range
        self.speaker = AgentLinear(hidden, out)

    @classmethod
    def from_config(cls, cfg) -> LDCAgent:
        """Build from a :class:`plancomm.config.Config` (trunk and message fields)."""
        return cls(
            cfg.env_config().obs_dim,
            cfg.frames,
            cfg.hidden,
            cfg.layers,
            cfg.message_range,
            cfg.message_count,
        )

    def forward(self, obs_stack: torch.Tensor, received: torch.Tensor, **_: object) -> AgentOutput:
        """``obs_stack (N, 2, F*D)``, ``received (N, 2, M)`` -> actions, values, messages."""
        x = torch.cat((obs_stack, message_features(received, self.message_range)), dim=-1)
        h = self.trunk(x)
        m = self.speaker(h)
        if self.binary:  # sigmoid(l) = softmax((0, l))[1]
            logits = torch.cat((torch.zeros_like(m), m), dim=-1).unsqueeze(-2)
        else:
            logits = m.view(*m.shape[:-1], self.message_count, self.message_range)
        return AgentOutput(self.actor(h), self.critic(h).squeeze(-1), logits)
