"""Networks: the perceptions (frozen pretrained features, or the conv encoder on pixels), the
shared hierarchical policy (master φ + sub-policies θ), the hand-written skills' policy (the
ceiling row beyond the paper: it reads the env's true state), a flat LSTM actor-critic, and the
task generator's policy μ."""

from ultra_lite.agents.core import (
    FEATURE_DIM,
    PERCEPTIONS,
    ConvEncoder,
    FrozenFeatures,
    PolicyOutput,
    images_to_tensor,
)
from ultra_lite.agents.flat import FlatLSTMPolicy
from ultra_lite.agents.hierarchical import HierarchicalPolicy, MasterPolicy, SubPolicies
from ultra_lite.agents.skills import HandwrittenSkillsPolicy, ScriptedSkills
from ultra_lite.agents.task_generator import STOP, GeneratorPolicy

__all__ = [
    "STOP",
    "FEATURE_DIM",
    "PERCEPTIONS",
    "ConvEncoder",
    "FlatLSTMPolicy",
    "FrozenFeatures",
    "GeneratorPolicy",
    "HandwrittenSkillsPolicy",
    "HierarchicalPolicy",
    "MasterPolicy",
    "PolicyOutput",
    "ScriptedSkills",
    "SubPolicies",
    "images_to_tensor",
]
