"""ultra_lite: a notebook-first kit for ULTRA (Li et al., CVPR 2020) on a laptop CPU."""

__version__ = "0.1.0"
