"""Multiply-adds of one forward pass, per agent and environment step, measured on the models.

One acting step of a team runs each agent's network once. We build the model a
:class:`~plancomm.config.Config` describes, run that forward pass on a batch of inputs under
``torch.no_grad`` (as in acting) and count the multiply-adds of every matrix product it
executes with torch's ``FlopCounterMode``: every ``AgentLinear`` applied, Intention
Communication's ``H`` imagined steps (the policy head and the transition layer each time) and
the MGN's attention products included. Element-wise work (activations, softmax, sampling) is
not counted; it is small beside the products and is not multiply-adds.
"""

from __future__ import annotations

from .config import Config


def forward_macs(cfg: Config, batch: int = 4) -> float:
    """Multiply-adds per agent and step of one acting forward pass of ``cfg``'s model,
    measured on ``batch`` environments (the count does not depend on the batch)."""
    import torch
    from torch.utils.flop_counter import FlopCounterMode

    from .config import make_agent
    from .names import NUM_AGENTS

    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise ValueError(f"batch must be an int >= 1, got {batch!r}")
    agent = make_agent(cfg)
    obs = torch.zeros(batch, NUM_AGENTS, cfg.env_config().obs_dim * cfg.frames)
    heard = agent.silence(batch)  # the shape of what is heard; silence costs the same products
    with torch.no_grad(), FlopCounterMode(display=False) as counter:
        agent(obs, heard)
    return counter.get_total_flops() / 2 / (batch * NUM_AGENTS)  # a multiply-add is 2 flops


def macs_per_model(configs: dict[str, Config], batch: int = 4) -> dict[str, float]:
    """:func:`forward_macs` of each named config, e.g. one per model on the same grid."""
    if not configs:
        raise ValueError("configs is empty: name at least one Config")
    return {name: forward_macs(cfg, batch) for name, cfg in configs.items()}
