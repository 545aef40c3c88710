"""The paper's agents: no communication, LDC (emergent messages) and Intention Communication.

``AGENT_CLASSES`` maps each model name of :data:`plancomm.names.MODELS` to its class: the one
place a model name meets its implementation."""

from .common import AgentLinear, AgentOutput, Evaluation, FrameStack, TeamAgent, Trunk
from .intention import ITGM, MGN, Encoder, IntentionAgent, PolicyHead
from .ldc import LDCAgent
from .nocomm import NoCommAgent

AGENT_CLASSES: dict[str, type[TeamAgent]] = {
    "nocomm": NoCommAgent,
    "ldc": LDCAgent,
    "ic": IntentionAgent,
}

__all__ = [
    "AGENT_CLASSES",
    "ITGM",
    "MGN",
    "AgentLinear",
    "AgentOutput",
    "Encoder",
    "Evaluation",
    "FrameStack",
    "IntentionAgent",
    "LDCAgent",
    "NoCommAgent",
    "PolicyHead",
    "TeamAgent",
    "Trunk",
]
