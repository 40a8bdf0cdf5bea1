"""ultra_lite: a notebook-first kit for ULTRA (Li et al., CVPR 2020) on a laptop CPU.

``import ultra_lite`` registers ``UltraLite/ImageGoal-v1`` and ``UltraLite/ObjectGoal-v1``.
"""

__version__ = "0.1.0"

from ultra_lite.envs import register_envs as _register_envs  # noqa: E402

_register_envs()
