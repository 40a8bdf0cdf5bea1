"""Budgets of ``ultra-lite reproduce``: ``smoke`` (tests), ``quick`` (``make reproduce``), ``full``
(the committed reference results) and ``long`` (ten times the per-job budgets).

Every budget is per (method, seed) job and the same for every method (fairness):

* pre-training: ``pretrain_frames`` learner frames on the meta-training scenes for every method
  that pre-trains (ULTRA's tasks are sized so that tasks × (W + J) × T × B equals it; the
  generator's own walk, at most ``generator_max_steps`` moves a task, is not counted);
* meta-testing: ``transfer_updates`` A2C updates of T × B frames on the training scenes, a
  validation every ``val_every`` updates on the same fixed validation episodes (the best one is
  kept), the same fixed test episodes, and the learning curve of Figure 3 (reward averaged over
  the same ``curve_tasks`` fixed evaluation tasks, ``curve_points`` times).

Measured (two idle cores, one torch thread per process; session 4, B = 32, T = 10):
``make reproduce`` (``reproduce table1 --profile quick --seeds 1 --workers 2``) took 3 min 49 s
(jobs: Curiosity 159 s, DIAYN 152 s, ULTRA 71 s, A3C 54 s, Random 1 s; each job's ``wall_time_s``
and ``phase_wall_s`` are in its result). ``full`` keeps quick's per-job budgets (97,280 pre-training
frames = 38 Algorithm-1 tasks of (W + J) x T x B = 2,560; 300 meta-testing updates = 96,000
frames) and adds all 1000 test episodes, 200 validation episodes, Table 2, the K sweep and three
seeds: 16 methods x 3 seeds = 48 jobs. ``reproduce all --profile full --workers 2`` took 27 min
24 s on the idle machine (55 job-minutes; session 4, commit 2e36add; 34 min at session 3's
B = 16, T = 20); its output is ``data/results/full``. On this machine these budgets are far below
the paper's: every method is still within noise of Random after them (see the README's Results),
so the tables measure the pipeline more than the methods. ``long`` multiplies both budgets by ten; scale them further on a
bigger machine (``--backend dask``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ultra_lite.algos.a2c import NUM_ENVS, A2CConfig

_T = A2CConfig().rollout_steps
_FPU = NUM_ENVS * _T
"""Frames of one A2C update (B × T = 320) in every profile but smoke."""
QUICK_FRAMES = 384_000
"""quick: pre-training and meta-testing frames a job (150 Algorithm-1 tasks; 1,200 updates)."""
REF_FRAMES = 1_024_000
"""ref: frames a job in each phase (400 tasks; 3,200 updates)."""
FULL_FRAMES = 460_800
"""full: frames a job in each phase (180 tasks; 1,440 updates); long has ten times as many."""


@dataclass(frozen=True)
class Profile:
    name: str
    num_envs: int
    """B envs in pre-training and meta-testing."""
    rollout_steps: int
    """T steps per env per A2C update: an update is T × B frames."""
    pretrain_frames: int
    """Learner frames of pre-training (every method that pre-trains gets the same)."""
    transfer_updates: int
    """Meta-testing A2C updates (the same for every method, Random excepted)."""
    val_every: int
    """Updates between validations (the best validation SPL picks the meta-testing checkpoint)."""
    val_episodes: int
    """Fixed validation episodes per validation (0 = all 400; else an evenly spaced fixed subset)."""
    test_episodes: int
    """Fixed test episodes (0 = all 1000; else an evenly spaced fixed subset, the same for all)."""
    curve_points: int
    """Evaluations of the Figure 3 curve over meta-testing (plus one before the first update)."""
    curve_tasks: int = 10
    """Fixed evaluation tasks the curve's reward is averaged over (the paper's 10)."""
    warmup_updates: int = 4
    """W of Algorithm 1 (ULTRA and its ablations; ``no_meta`` uses W + J updates per task)."""
    joint_updates: int = 4
    """J of Algorithm 1."""
    generator_max_steps: int = 30
    """Step cap of the task generator's walk."""
    image_size: int = 64
    perception: str = "features"
    """What every network reads: "features" (the frozen pretrained encoder's per-pose features) or
    "pixels" (conv encoders learned from RGB: the "learned from pixels" ablation)."""
    eval_envs: int = 32
    """Envs stepping the fixed evaluation episodes."""
    checkpoint_every: int = 50
    """Updates (tasks for Algorithm 1) between checkpoints inside a phase."""
    default_seeds: int = 1
    """Seeds when ``--seeds`` is not given."""

    @property
    def frames_per_update(self) -> int:
        return self.num_envs * self.rollout_steps

    @property
    def pretrain_updates(self) -> int:
        return max(1, self.pretrain_frames // self.frames_per_update)

    @property
    def ultra_tasks(self) -> int:
        """Algorithm 1's tasks in ``pretrain_frames``."""
        return max(1, self.pretrain_updates // (self.warmup_updates + self.joint_updates))

    @property
    def transfer_frames(self) -> int:
        return self.transfer_updates * self.frames_per_update

    def as_dict(self) -> dict:
        d = asdict(self)
        d.update(frames_per_update=self.frames_per_update, pretrain_updates=self.pretrain_updates,
                 ultra_tasks=self.ultra_tasks, transfer_frames=self.transfer_frames)
        return d


PROFILES: dict[str, Profile] = {
    # seconds per job: every code path, not a result (CI)
    "smoke": Profile("smoke", num_envs=4, rollout_steps=8, pretrain_frames=128, transfer_updates=4, val_every=2,
                     val_episodes=4, test_episodes=8, curve_points=2, curve_tasks=4, warmup_updates=1,
                     joint_updates=1, generator_max_steps=6, eval_envs=8, checkpoint_every=2),
    # make reproduce: Table 1 at one seed in at most 15 minutes on two cores (module docstring)
    "quick": Profile("quick", num_envs=NUM_ENVS, rollout_steps=_T, pretrain_frames=QUICK_FRAMES,
                     transfer_updates=QUICK_FRAMES // _FPU, val_every=QUICK_FRAMES // _FPU // 4, val_episodes=100,
                     test_episodes=400, curve_points=16, checkpoint_every=100),
    # about 60 minutes of two workers: Table 1 at five seeds (reproduce table1 --profile ref)
    "ref": Profile("ref", num_envs=NUM_ENVS, rollout_steps=_T, pretrain_frames=REF_FRAMES,
                   transfer_updates=REF_FRAMES // _FPU, val_every=REF_FRAMES // _FPU // 4, val_episodes=200,
                   test_episodes=0, curve_points=16, checkpoint_every=200, default_seeds=5),
    # every table and figure at five seeds in about 150 minutes of two workers (reproduce all --profile full)
    "full": Profile("full", num_envs=NUM_ENVS, rollout_steps=_T, pretrain_frames=FULL_FRAMES,
                    transfer_updates=FULL_FRAMES // _FPU, val_every=FULL_FRAMES // _FPU // 4, val_episodes=200,
                    test_episodes=0, curve_points=16, checkpoint_every=200, default_seeds=5),
    # ten times full's per-job budgets, for Random, A3C and ULTRA
    # (reproduce table1 --methods random,a3c,ultra --profile long)
    "long": Profile("long", num_envs=NUM_ENVS, rollout_steps=_T, pretrain_frames=10 * FULL_FRAMES,
                    transfer_updates=10 * FULL_FRAMES // _FPU, val_every=10 * FULL_FRAMES // _FPU // 4,
                    val_episodes=200, test_episodes=0, curve_points=16, checkpoint_every=500, default_seeds=5),
}
LONG_METHODS = ("random", "a3c", "ultra")
"""The rows the ``long`` profile is meant for (``--methods random,a3c,ultra``)."""


def get_profile(name: str) -> Profile:
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"profile {name!r} is not known; valid profiles: {', '.join(PROFILES)}") from None
