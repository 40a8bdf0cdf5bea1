"""Budgets of ``ultra-lite reproduce``: ``smoke`` (tests), ``quick`` (``make reproduce``), ``ref``
(Table 1 at 2 M + 2 M frames in about an hour), ``full`` (the committed reference results) and
``long`` (ten times full's per-job budgets, for Random, A3C and ULTRA).

Every budget is per (method, seed) job and the same for every method (fairness):

* pre-training: ``pretrain_frames`` learner frames on the meta-training scenes for every method
  that pre-trains (ULTRA's tasks are sized so that tasks × (W + J) × T × B equals it; the
  generator's own walk, at most ``generator_max_steps`` moves a task, is not counted);
* meta-testing: ``transfer_updates`` A2C updates of T × B frames on the training scenes, a
  validation every ``val_every`` updates on the same fixed validation episodes (the best one is
  kept), the same fixed test episodes, and the learning curve of Figure 3 (reward averaged over
  the same ``curve_tasks`` fixed evaluation tasks, ``curve_points`` times).

Profiles (frames are per job and per phase; "2 workers" = ``--workers 2`` on two cores):

========  ============================  =====  ===========================================  =========
profile   rows (command)                seeds  frames: pre-training + meta-testing a job    estimate
========  ============================  =====  ===========================================  =========
smoke     any (tests)                   1      128 + 128 (B = 4, T = 8)                     seconds
quick     Table 1 (``make reproduce``)  1      512,000 + 512,000; 400 test episodes         ≈ 8 min
ref       Table 1 (``reproduce table1   5      2,048,000 + 2,048,000; all 1000 test         ≈ 60 min
          --profile ref``)                     episodes
full      Tables 1, 2 and the K sweep   5      409,600 + 409,600; all 1000 test episodes    ≈ 150 min
          (``reproduce all``)
long      Random, A3C, ULTRA            5      4,096,000 + 4,096,000 (ten times full)       ≈ 50 min
          (``reproduce table1 --methods
          random,a3c,ultra --profile long``)
pixels    "A3C / ULTRA from pixels"     any    the profile's (``reproduce pixels --profile  see below
          (``reproduce pixels``)               full``: full's budgets, its own directory)
========  ============================  =====  ===========================================  =========

Measured 2026-12-16 on the two shared cores while other processes kept the load average at 2-4
(so about one core per job; one torch thread per process), frozen features from a random-weight
encoder (the cost does not depend on the weights), with quick's earlier budgets (97,280
pre-training + 96,000 meta-testing frames), caches warm; each job's ``wall_time_s`` and
``phase_wall_s`` are in its result: A3C 11 s, ULTRA 18 s (pre-training 8, meta-testing 9), DIAYN
17 s, Curiosity 21 s, ULTRA − hierarchical policy 30 s, ULTRA − meta-RL update 23 s, Random 0.1 s,
and the two image-goal pre-training baselines far slower: A3C + random generator 273 s (pre-training
254 s) and A3C + hand-crafted generator 334 s (292 s). Their pre-training draws a random target for
every episode and searches the shortest paths to it (``envs.core.ImageGoalSpec.distances``, a
breadth-first search per reset, ~2-6 ms); with today's episodes of about six steps that search is
most of their time. Earlier in the afternoon, at load 5, the same A3C and ULTRA jobs took 2x as
long (25 s and 36 s), so these estimates hold only to a factor of about two.

What the issue asked of ``full`` (every row of Tables 1 and 2 and the K sweep, 5 seeds, at least
2 M + 2 M frames a job, 1000 test episodes, within 150 minutes of 2 workers) does not fit: by
the figures above (ULTRA − adversarial training and the K sweep's six jobs taken at ULTRA's 18 s)
one seed of those 16 methods costs about 850 s at the 97 k-frame budgets, 21
times that at 2 M + 2 M, so 5 seeds need about 88,000 worker-seconds (about 12 hours with 2
workers; still 3.5 hours without the two image-goal baselines). ``full`` therefore keeps all rows
and 5 seeds at 409,600 + 409,600 frames (≈ 850 s x 4.2 x 5 / 2 workers ≈ 150 min), and ``ref``
runs Table 1 (where the issue's A3C-above-Random test lies) at the full 2 M + 2 M for 5 seeds:
Table 1 costs about 66 s a seed at the 97 k budgets, so ≈ 66 x 21 x 5 / 2 ≈ 58 min. ``long`` is
ten times ``full`` for Random, A3C and ULTRA (≈ 29 s x 42 x 5 / 2 ≈ 50 min). quick: ≈ 66 s x 5.3
/ 2 ≈ 3 min of jobs plus, on a fresh machine, the one-off feature and success-table caches (about
2.5 minutes each for the 120 scenes). The perception ablation (``reproduce pixels``) has its own
output directory and records its own wall time (``sweeps.jsonl``, shown in ``summary.md``).

Scale further on a bigger machine (``--backend dask``). Once the episodes stop collapsing to a
step or two (the Done bias), image-goal resets, and so their path searches, become rarer, and
evaluation episodes longer: re-measure before trusting the estimates.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ultra_lite.algos.a2c import NUM_ENVS, A2CConfig

_T = A2CConfig().rollout_steps
_FPU = NUM_ENVS * _T
"""Frames of one A2C update (B × T = 320) in every profile but smoke."""
QUICK_FRAMES = 512_000
"""quick: pre-training and meta-testing frames a job, each (100 Algorithm-1 tasks of
(W + J) x T x B = 5,120 frames; 1,600 updates)."""
REF_FRAMES = 2_048_000
"""ref: frames a job in each phase (400 tasks; 6,400 updates): the issue's 2 M + 2 M."""
FULL_FRAMES = 409_600
"""full: frames a job in each phase (80 tasks; 1,280 updates); long has ten times as many."""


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
    joint_updates: int = 12
    """J of Algorithm 1 (``runs.MetaTrainConfig.joint_updates``: why 12)."""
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
