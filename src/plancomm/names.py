"""The project's lists and constants, once, with no torch import (the command line, the registry
and the report read them; the agents, the trainer and the environment import them too)."""

from __future__ import annotations

#: Agents in a team: the paper's N = 2.
NUM_AGENTS = 2
#: The five actions, in the environment's order (``env.core.MOVES`` gives their moves).
ACTION_NAMES = ("stay", "up", "down", "left", "right")
NUM_ACTIONS = len(ACTION_NAMES)

#: The three agents of the paper, in the order every table and figure uses.
MODELS = ("nocomm", "ldc", "ic")
#: Each model's default message space: (K symbols per token, M tokens per step), or None for a
#: model that does not talk. LDC's single bit (Section 4) and Intention Communication's
#: N_comp = 8 components of N_sym = 8 symbols (Table 7).
MESSAGE_SPACE: dict[str, tuple[int, int] | None] = {"nocomm": None, "ldc": (2, 1), "ic": (8, 8)}
#: How messages travel while training (``plancomm.channels``): ``discrete`` symbols learned by
#: the message policy-gradient term (the paper's); ``dial``, DIAL's differentiable channel;
#: ``straight-through``, discrete bits with a gradient. Evaluation always sends symbols.
CHANNELS = ("discrete", "dial", "straight-through")
#: The channels that carry the receiver's gradient to the sender (bits only, rolling scheme).
GRADIENT_CHANNELS = ("dial", "straight-through")
#: The models that can hear a gradient channel's float bits (``TeamAgent.hears_soft_bits``).
SOFT_BIT_MODELS = ("ldc", "ic")
#: How the A2C returns are formed (see ``plancomm.a2c``).
SCHEMES = ("episode", "rolling")
#: Observation coordinates of the environment.
OBS_ENCODINGS = ("relative", "absolute")
#: The symbol of a token not received (an episode's first step): every agent turns it into a
#: zero input, so "nothing heard" is no message at all rather than symbol 0.
SILENCE = -1
#: What a receiver hears in evaluation: the real messages or one of the ablations.
ABLATIONS = ("none", "zero", "one", "shuffle", "random")
#: How an evaluation picks actions and messages: ``sampled`` draws both from the policy (what
#: training does); ``greedy`` takes the argmax of both (and of Intention Communication's
#: imagined actions), which makes a sender's message a function of its input: messages that
#: are constant in practice cannot be tested by an ablation; ``greedy-actions`` takes the
#: argmax action but samples the messages, so an ablation still has something to remove.
EVAL_MODES = ("sampled", "greedy", "greedy-actions")
#: Each mode's (argmax actions, argmax messages).
EVAL_MODE_FLAGS: dict[str, tuple[bool, bool]] = {
    "sampled": (False, False),
    "greedy": (True, True),
    "greedy-actions": (True, False),
}


def talks(model: str) -> bool:
    """Whether ``model`` sends messages (ValueError for an unknown model)."""
    if model not in MESSAGE_SPACE:
        raise ValueError(f"unknown model {model!r}: choose from {', '.join(MODELS)}")
    return MESSAGE_SPACE[model] is not None
