"""How messages travel while a team trains: the paper's discrete symbols, or bits that carry
the receiver's gradient back to the sender.

``discrete`` symbols are learned by the message policy-gradient term (the paper's); the two
gradient channels send bits (two-symbol tokens) and differentiate through them:

* ``dial``, DIAL's discretise/regularise unit (Foerster et al. 2016): a bit is sent as
  ``sigmoid(l + N(0, sigma^2))``; the noise pushes the code to saturate, so that it survives
  being rounded to 0 or 1 when evaluated (sigma = 0 sends soft bits, a continuous channel);
* ``straight-through``: a bit is drawn with ``P(1) = sigmoid(l)`` and sent as exactly 0 or 1,
  with the gradient of ``sigmoid(l + logistic noise)`` (the straight-through Gumbel-softmax
  estimator for two symbols): discrete while training, and trained by the receiver's loss.

Evaluation always sends discrete symbols.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

from .names import CHANNELS, GRADIENT_CHANNELS

if TYPE_CHECKING:  # the config imports the names this module re-exports, not this module
    from .config import Config

__all__ = ["CHANNELS", "GRADIENT_CHANNELS", "channel_bits", "dial_bits", "straight_through_bits"]


def dial_bits(
    logits: torch.Tensor,
    sigma: float,
    generator: torch.Generator | None = None,
    noise: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """DIAL's discretise/regularise unit while training: each bit's logit ``l`` (the two-symbol
    logits' difference) is sent as ``sigmoid(l + noise)``, ``noise ~ N(0, sigma^2)`` (drawn
    unless given, e.g. replayed in the update). Returns ``(noise, soft bits)``, ``(N, 2, M)``."""
    diff = logits[..., 1] - logits[..., 0]
    if noise is None:
        noise = sigma * torch.randn(diff.shape, generator=generator, device=diff.device)
    return noise, torch.sigmoid(diff + noise)


def straight_through_bits(
    logits: torch.Tensor,
    generator: torch.Generator | None = None,
    noise: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """The straight-through channel: each bit is ``1[l + n > 0]`` with logistic noise ``n``
    (so P(1) = sigmoid(l), the message policy's own draw), sent as exactly 0 or 1, with the
    gradient of ``sigmoid(l + n)`` (the Gumbel-softmax relaxation of that draw). Returns
    ``(noise, bits)``, ``(N, 2, M)``."""
    diff = logits[..., 1] - logits[..., 0]
    if noise is None:
        u = torch.rand(diff.shape, generator=generator, device=diff.device).clamp(1e-7, 1 - 1e-7)
        noise = torch.log(u) - torch.log1p(-u)  # logistic: the difference of two Gumbels
    soft = torch.sigmoid(diff + noise)
    hard = (diff + noise > 0).to(soft.dtype)
    return noise, hard + (soft - soft.detach())


def channel_bits(
    logits: torch.Tensor,
    cfg: Config,
    generator: torch.Generator | None = None,
    noise: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """What ``cfg.channel`` (``dial`` or ``straight-through``) sends for these logits while
    training: ``(noise, float bits)``; the noise is stored so the update replays the bits."""
    if cfg.channel == "dial":
        return dial_bits(logits, cfg.channel_noise, generator, noise)
    if cfg.channel == "straight-through":
        return straight_through_bits(logits, generator, noise)
    raise ValueError(
        f"channel {cfg.channel!r} sends symbols, not float bits: one of "
        f"{', '.join(GRADIENT_CHANNELS)} has float bits"
    )
