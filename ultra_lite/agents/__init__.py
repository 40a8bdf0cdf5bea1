"""Networks: the conv encoder, the shared hierarchical policy (master φ + sub-policies θ), a flat
LSTM actor-critic, and the task generator's policy μ."""

from ultra_lite.agents.core import ConvEncoder, images_to_tensor
from ultra_lite.agents.flat import FlatLSTMPolicy
from ultra_lite.agents.generator import STOP, GeneratorPolicy
from ultra_lite.agents.hierarchical import HierarchicalPolicy, MasterPolicy, PolicyOutput, SubPolicies

__all__ = [
    "STOP",
    "ConvEncoder",
    "FlatLSTMPolicy",
    "GeneratorPolicy",
    "HierarchicalPolicy",
    "MasterPolicy",
    "PolicyOutput",
    "SubPolicies",
    "images_to_tensor",
]
