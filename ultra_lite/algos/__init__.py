"""Algorithms: the batched actor-critic (``a2c``), the task generator and Eq. 3 (``generator``),
Reptile (``reptile``), Algorithm 1 (``ultra``), meta-testing and evaluation (``transfer``), the
training benchmark (``bench``), a toy env for quick cells and tests (``toy``), and the baselines'
pre-training loops (``baselines``, ``diayn``, ``icm``)."""
