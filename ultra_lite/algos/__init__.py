"""Algorithms: the batched actor-critic (``a2c``), the task generator and Eq. 3 (``task_generator``),
Reptile (``reptile``), Algorithm 1 (``ultra``), meta-testing and evaluation (``transfer``), the
training benchmark (``bench``) and the baselines' pre-training loops (``baselines``, ``diayn``,
``icm``). The toy corridor env of quick cells and tests is ``envs.toy``."""
