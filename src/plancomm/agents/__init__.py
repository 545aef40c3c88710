"""The paper's agents: no communication, LDC (emergent messages) and Intention Communication."""

from .common import AgentLinear, AgentOutput, FrameStack, Trunk
from .ldc import LDCAgent
from .nocomm import NoCommAgent

__all__ = ["AgentLinear", "AgentOutput", "FrameStack", "LDCAgent", "NoCommAgent", "Trunk"]
