"""The paper's agents: no communication, LDC (emergent messages) and Intention Communication."""

from .common import AgentLinear, AgentOutput, FrameStack, Trunk
from .intention import ITGM, MGN, Encoder, IntentionAgent, PolicyHead
from .ldc import LDCAgent
from .nocomm import NoCommAgent

__all__ = [
    "ITGM",
    "MGN",
    "AgentLinear",
    "AgentOutput",
    "Encoder",
    "FrameStack",
    "IntentionAgent",
    "LDCAgent",
    "NoCommAgent",
    "PolicyHead",
    "Trunk",
]
