"""Which parts of an Intention Communication agent the message loss trains (book chapter 05):
the message term of the A2C loss, and the norm of its gradient at each parameter the chapter
follows, with the ITGM's straight-through estimator on or off."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch
from torch import nn

from ..a2c import Batch, a2c_terms
from ..agents.common import TeamAgent
from ..config import Config


def message_term(agent: TeamAgent, batch: Batch, cfg: Config) -> torch.Tensor:
    """The message term of the A2C loss on ``batch``, ``-mean(A_t sum_k log pi_msg^(k)(m_t^(k)))``
    with ``A_t = G_t - V(s_t)`` (detached): :func:`plancomm.a2c.a2c_terms`'s own, with its
    gradient, so the gradients measured below are the training loss's."""
    terms, _ = a2c_terms(agent, batch, cfg)
    if "message_loss" not in terms:
        raise ValueError(f"message_term needs an agent that sends messages, got {cfg.model!r}")
    return terms["message_loss"]


@contextlib.contextmanager
def straight_through(agent: nn.Module, on: bool) -> Iterator[nn.Module]:
    """Temporarily switch the ITGM's straight-through estimator on or off (restored after)."""
    if not hasattr(agent, "straight_through"):
        raise ValueError(f"{type(agent).__name__} has no straight_through switch")
    before = agent.straight_through
    agent.straight_through = on
    try:
        yield agent
    finally:
        agent.straight_through = before


#: The parameters the chapter follows, by the paper's names.
GRADIENT_TARGETS = {
    "W_enc (encoder)": "encoder.linear.weight",
    "embed(m) (received-message table)": "encoder.embedding",
    "pi_act hidden layer": "policy.hidden.weight",
    "pi_act output layer": "policy.out.weight",
    "embed(a~) (action table)": "itgm.action_embedding",
    "W_trans (ITGM)": "itgm.trans.weight",
    "W_Q, W_K, W_V (MGN)": "mgn.qkv.weight",
    "W_1 (MGN)": "mgn.h1.weight",
    "W_2 (MGN)": "mgn.h2.weight",
    "W_head (MGN)": "mgn.heads.weight",
    "critic": "critic.out.weight",
}


def message_gradient_norms(
    agent: TeamAgent, batch: Batch, cfg: Config, use_straight_through: bool
) -> dict[str, float]:
    """The norm of the gradient of :func:`message_term` with respect to each parameter of
    :data:`GRADIENT_TARGETS` (0 where no gradient arrives), with the straight-through
    estimator on or off: which parts of the network the message loss trains."""
    params = dict(agent.named_parameters())
    missing = [p for p in GRADIENT_TARGETS.values() if p not in params]
    if missing:
        raise ValueError(f"the agent has no parameters {missing}: is it an IntentionAgent?")
    with straight_through(agent, use_straight_through), torch.enable_grad():
        term = message_term(agent, batch, cfg)
        chosen = [params[p] for p in GRADIENT_TARGETS.values()]
        grads = torch.autograd.grad(term, chosen, allow_unused=True)
    return {
        name: 0.0 if g is None else float(g.norm())
        for name, g in zip(GRADIENT_TARGETS, grads, strict=True)
    }
