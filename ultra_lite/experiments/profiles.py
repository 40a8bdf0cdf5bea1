"""Budgets of ``ultra-lite reproduce``: ``smoke`` (tests), ``quick`` (``make reproduce``), ``ref2m``
(the committed reference results, ``data/results/ref2m``: every row of Tables 1 and 2, Figure 5's
K sweep and the two "from pixels" rows at 2,048,000 + 2,048,000 frames a job), ``ref`` (the same
rows at 1,433,600 + 1,433,600; results of an earlier commit in git history, commit 956a252), ``full``
(every row and the K sweep at 460,800 + 460,800, what fits a 150-minute budget of two workers),
``long`` (ten times full's per-job budgets, for Random, A3C and ULTRA, ``data/results/long``) and
``low`` (``ref2m``'s pre-training and 15 % of its meta-testing: the low-resource setting,
``data/results/low``).

Every budget is per (method, seed) job and the same for every method (fairness):

* pre-training: ``pretrain_frames`` learner frames on the meta-training scenes for every method
  that pre-trains (ULTRA's tasks are sized so that tasks × (W + J) × T × B equals it; the
  generator's own walk, at most Algorithm 1's ``generator_max_steps`` moves a task, is not counted);
* meta-testing: ``transfer_updates`` A2C updates of T × B frames on the training scenes, a
  validation every ``val_every`` updates on the same fixed validation episodes (the best one is
  kept), the same fixed test episodes, and the learning curve of Figure 3 (reward averaged over
  the same ``curve_tasks`` fixed evaluation tasks, ``curve_points`` times).

Profiles (frames are per job and per phase; "2 workers" = ``--workers 2`` on two cores):

========  ============================  =====  ===========================================  =========
profile   rows (command)                seeds  frames: pre-training + meta-testing a job    estimate
========  ============================  =====  ===========================================  =========
smoke     any (tests)                   1      128 + 128 (B = 4, T = 8)                     seconds
quick     Table 1 (``make reproduce``)  1      256,000 + 256,000; 400 test episodes         4.5 min
                                                                                            (caches
                                                                                            from
                                                                                            empty)
ref       the same rows (``reproduce    5      1,433,600 + 1,433,600; all 1000 test         ≈ 60 min
          table1 --profile ref``)              episodes                                     (Table 1)
ref2m     every row, the K sweep,       5 (3)  2,048,000 + 2,048,000; all 1000 test         57.9 min
          the pixel rows (``reproduce          episodes (``data/results/ref2m``, the        (Table 1)
          table1|table2|fig5|pixels            reference results; 3 seeds for the
          --profile ref2m``)                   pixel rows)
full      Tables 1, 2 and the K sweep   5      460,800 + 460,800; all 1000 test episodes    ≈ 150 min
          (``reproduce all``)
long      Random, A3C, ULTRA            5      4,608,000 + 4,608,000 (ten times full;       60.7 min
          (``reproduce table1 --methods        ``data/results/long``)
          random,a3c,ultra --profile long``)
pixels    "A3C / ULTRA from pixels"     any    the profile's (``reproduce pixels --profile  14.2 min
          (``reproduce pixels``)               full``: full's budgets)                      (3 seeds,
                                                                                            twins too)
low       Random, A3C, ULTRA and any    5      2,048,000 (ref2m's, shareable) + 307,200     ≈ 4 min
          row given (``reproduce               (15 % of ref2m's), 10 validations; all       (shared
          table1 --methods                     1000 test episodes                           pre-
          random,a3c,ultra --profile                                                        training),
          low --pretrained-from                (``data/results/low``)                       ≈ 12 min
          REF2M_OUT``)                                                                      (not)
========  ============================  =====  ===========================================  =========

Measured 2026-12-16 (commit d4f9f51 + this file's, i.e. with the Done fix and J = 12) on the two
shared cores while other processes kept the load average at 3-4 (about one core per job; one
torch thread per process), the committed encoder, caches warm, at a probe budget of 102,400
pre-training + 102,400 meta-testing frames a job (each job's ``wall_time_s`` and ``phase_wall_s``
are in its result): A3C 22 s, ULTRA 21 s (pre-training 11, meta-testing 9: θ frozen is cheaper),
DIAYN 25 s, Curiosity 35 s, ULTRA − meta-RL update 29 s, ULTRA − hierarchical policy 27 s, Random
0.1 s; the two image-goal pre-training baselines far slower: A3C + random generator 307 s
(pre-training 294 s) and A3C + hand-crafted generator 175 s (164 s). Their pre-training draws a random target for every episode and
searches the shortest paths to it (``envs.core.ImageGoalSpec.distances``, a breadth-first search
per reset, 2-6 ms): most of their time. ULTRA − adversarial training and the six other K-sweep
jobs are taken at ULTRA's 21 s. So one seed of the 16 methods costs about 790 s at the probe
budget (Table 1 alone 103 s), and the estimates above scale that linearly in frames; at load 5 the
same jobs took up to twice as long, so they hold to a factor of about two. On a fresh machine
the first jobs also fill the feature cache (the committed encoder: about 4.6 s a scene, 120
scenes) and the success tables (about 150 s for the 60 meta-testing scenes) once.

What was asked of ``full`` (every row of Tables 1 and 2 and the K sweep, 5 seeds, at least
2 M + 2 M frames a job, all 1000 test episodes, within 150 minutes of 2 workers) does not fit:
at 2 M + 2 M the 80 jobs need about 790 s x 20 x 5 ≈ 79,000 worker-seconds, about 11 hours with 2
workers (4.2 hours even without the two image-goal baselines). ``full`` therefore keeps all rows,
5 seeds and all test episodes at 460,800 + 460,800 frames (790 s x 4.5 x 5 / 2 ≈ 148 min), and
``ref`` runs Table 1 (where the test of A3C above Random lies) at 1,433,600 + 1,433,600 for
5 seeds (103 s x 14 x 5 / 2 ≈ 60 min). ``long`` is ten times ``full`` for Random, A3C and ULTRA
(43 s x 45 x 5 / 2 ≈ 80 min; measured 2026-12-18 at commit 817733d: 60.7 min, ``sweeps.jsonl`` of
``data/results/long``). The perception ablation (``reproduce pixels``) has its own output directory and records its own
wall time (``sweeps.jsonl``, shown in ``summary.md``). Measured 2026-12-16 (commit a71c19c, two
workers, short timing runs sharing the cores at times): ``reproduce pixels --methods a3c_pixels,ultra_pixels,a3c,ultra
--profile full --seeds 3`` took 14.2 min; a job of A3C from pixels 127-176 s, of ULTRA from pixels
238-280 s, against 41-58 s and 77-107 s for their twins on the features (each job's
``wall_time_s`` in ``data/results/pixels/jobs/``, in the tree until 2026-12-18 and in git
history since, commit b2b4aa0).

``ref2m`` is ``ref`` at 2,048,000 + 2,048,000 frames a job (400 Algorithm-1 tasks, 6,400 A2C
updates), the "at least 2 M + 2 M" target of every row, everything else equal.
Measured 2026-12-18 with two workers on the two cores, on the reference results of Algorithm 1 as
first written (``sweeps.jsonl`` of ``data/results/ref2m`` at commit 956a252; today's, of commit
1494046, records its own sweeps):
Table 1's 25 jobs 57.9 min on a fresh machine (its first jobs filled the feature and success
caches: DIAYN's and Curiosity's seed 0 took 600 s, their later seeds 340-430 s), Table 2's three
ULTRA ablations (15 jobs) 48.3 min, Table 2's two generator rows 40.6 min for seeds 0 and 1 (4
jobs) and 51.5 min for seeds 2 to 4 (6 jobs; their image-goal pre-training resets nearly every
frame once the policy stops at once, and costs less since 2026-12-18: 120 pre-training updates 26.3
-> 13.1 s for the random generator and 18.2 -> 12.7 s for the hand-crafted one, the same θ tensor
for tensor). The two pixel rows took 48.4 min for three seeds (A3C from pixels 617-711 s a job,
ULTRA from pixels 1056-1199 s; its last 10 minutes shared the cores with the ``long`` sweep). The K
sweep's six other K took 92.6 min for seeds 0 to 2 (18 jobs of 488-837 s; why they were slow is not
established) and 39.2 min for seeds 3 and 4 (12 jobs of 332-442 s with nothing else on the cores,
in line with the 335-395 s of ULTRA's K = 7 jobs in Table 1's sweep: K does not make a job slower).
Every row as run: 378.5 min (6.3 hours) of the two workers, beyond what ``full`` was asked to fit
(150 min).

``low`` is the low-resource setting the paper's fast-adaptation claim is about: ``ref2m``'s
pre-training, every config field equal (so the same θ), then 960 meta-testing updates (307,200
frames, 15 % of ``ref2m``'s 6,400) validated 10 times (every 30,720 frames, against ``ref2m``'s 4
validations 512,000 frames apart), so that the sample-efficiency verdicts of ``experiments.report``
(frames to 50 % and 90 % of A3C's final Success, with their power) read a finer curve; all 1000
test episodes, 5 seeds. It takes the rows it is given (``--methods``; :data:`LOW_METHODS` are
Random, A3C, ULTRA and the hand-written frozen skills, the ceiling of the frozen-option design).
Its pre-training is ``ref2m``'s job for job, so it need not be rerun: ``reproduce ... --profile low
--pretrained-from OUT`` copies each job's finished pre-training from the ``ref2m`` sweep ``OUT``
(``experiments.sharing``: the same method, seed, code fingerprint and pre-training config, or
nothing is copied). Without it, or where ``OUT`` lacks a job's θ (the committed results keep θ for
ULTRA's jobs only, and are by older code once the training code changes), the pre-training is
rerun, which costs what ``ref2m``'s does. Estimated from the committed ``ref2m`` jobs' times
(``phase_wall_s``, commit 40e12dd, two workers on the two cores): A3C's meta-testing took 176-215
s a job for 6,400 updates, so about 26-32 s at 960; ULTRA's 153-174 s (about 23-26 s at 960) after
180-219 s of pre-training; a test phase of all 1000 episodes 1.6-2.7 s, so the six extra
validations of 200 episodes add about 3 s a job; Random 0.1-0.2 s. Five seeds of Random, A3C and
ULTRA, plus a ceiling row taken at ULTRA's meta-testing cost (not measured: it is not run yet):
about 5 x (0.2 + 31 + 27 + 27) ≈ 430 worker-seconds, under 4 minutes of two workers, with the
pre-training shared; about 5 x 200 s more (ULTRA's pre-training; about 12 minutes in all) without.

Scale further on a bigger machine or a cluster (``--backend dask``, ``docs/cluster.md``: the
expected wall time of the reference rerun on N workers); re-measure before trusting the estimates.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ultra_lite.algos.a2c import NUM_ENVS, ROLLOUT_STEPS
from ultra_lite.algos.transfer import TransferConfig
from ultra_lite.algos.ultra import MetaTrainConfig
from ultra_lite.configs import default_of

_T = ROLLOUT_STEPS
_FPU = NUM_ENVS * _T
"""Frames of one A2C update (B × T = 320) in every profile but smoke."""
QUICK_FRAMES = 256_000
"""quick: pre-training and meta-testing frames a job, each (50 Algorithm-1 tasks of
(W + J) x T x B = 5,120 frames; 800 updates)."""
REF_FRAMES = 1_433_600
"""ref: frames a job in each phase (280 tasks; 4,480 updates)."""
REF2M_FRAMES = 2_048_000
"""ref2m: frames a job in each phase (400 tasks; 6,400 updates): the "at least 2 M + 2 M" budget."""
FULL_FRAMES = 460_800
"""full: frames a job in each phase (90 tasks; 1,440 updates); long has ten times as many."""
LOW_UPDATES = 960
"""low: meta-testing A2C updates (307,200 frames, 15 % of ref2m's 6,400 updates)."""
LOW_VALIDATIONS = 10
"""low: validations over meta-testing (every 96 updates = 30,720 frames; ref2m validates 4 times,
every 512,000 frames), the points the sample-efficiency verdicts read."""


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
    curve_tasks: int = default_of(TransferConfig, "curve_tasks")
    """Fixed evaluation tasks the curve's reward is averaged over (the paper's 10)."""
    warmup_updates: int = default_of(MetaTrainConfig, "warmup_updates")
    """W of Algorithm 1 (ULTRA and its ablations; ``no_meta`` uses W + J updates per task)."""
    joint_updates: int = default_of(MetaTrainConfig, "joint_updates")
    """J of Algorithm 1 (``algos.ultra.MetaTrainConfig.joint_updates``: why 4)."""
    image_size: int = default_of(MetaTrainConfig, "image_size")
    perception: str = default_of(MetaTrainConfig, "perception")
    """What every network reads: "features" (the frozen pretrained encoder's per-pose features) or
    "pixels" (conv encoders learned from RGB: the "learned from pixels" ablation)."""
    eval_envs: int = default_of(TransferConfig, "eval_envs")
    """Envs stepping the fixed evaluation episodes."""
    checkpoint_every_updates: int = 50
    """A2C updates between checkpoints inside a phase (Algorithm 1 and ``no_meta``: the whole tasks
    of W + J updates that fit, at least one)."""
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
                     joint_updates=1, eval_envs=8, checkpoint_every_updates=2),
    # make reproduce: Table 1 at one seed in at most 15 minutes on two cores (module docstring)
    "quick": Profile("quick", num_envs=NUM_ENVS, rollout_steps=_T, pretrain_frames=QUICK_FRAMES,
                     transfer_updates=QUICK_FRAMES // _FPU, val_every=QUICK_FRAMES // _FPU // 4, val_episodes=100,
                     test_episodes=400, curve_points=16, checkpoint_every_updates=100),
    # about 60 minutes of two workers: Table 1 at five seeds (reproduce table1 --profile ref)
    "ref": Profile("ref", num_envs=NUM_ENVS, rollout_steps=_T, pretrain_frames=REF_FRAMES,
                   transfer_updates=REF_FRAMES // _FPU, val_every=REF_FRAMES // _FPU // 4, val_episodes=200,
                   test_episodes=0, curve_points=16, checkpoint_every_updates=200, default_seeds=5),
    # ref at 2,048,000 + 2,048,000 frames a job (reproduce table1 --profile ref2m; module docstring)
    "ref2m": Profile("ref2m", num_envs=NUM_ENVS, rollout_steps=_T, pretrain_frames=REF2M_FRAMES,
                     transfer_updates=REF2M_FRAMES // _FPU, val_every=REF2M_FRAMES // _FPU // 4, val_episodes=200,
                     test_episodes=0, curve_points=16, checkpoint_every_updates=200, default_seeds=5),
    # every table and figure at five seeds in about 150 minutes of two workers (reproduce all --profile full)
    "full": Profile("full", num_envs=NUM_ENVS, rollout_steps=_T, pretrain_frames=FULL_FRAMES,
                    transfer_updates=FULL_FRAMES // _FPU, val_every=FULL_FRAMES // _FPU // 4, val_episodes=200,
                    test_episodes=0, curve_points=16, checkpoint_every_updates=200, default_seeds=5),
    # ten times full's per-job budgets, for Random, A3C and ULTRA
    # (reproduce table1 --methods random,a3c,ultra --profile long)
    "long": Profile("long", num_envs=NUM_ENVS, rollout_steps=_T, pretrain_frames=10 * FULL_FRAMES,
                    transfer_updates=10 * FULL_FRAMES // _FPU, val_every=10 * FULL_FRAMES // _FPU // 4,
                    val_episodes=200, test_episodes=0, curve_points=16, checkpoint_every_updates=500, default_seeds=5),
    # ref2m's pre-training (the same configs: shareable, reproduce --pretrained-from), 15 % of its meta-testing
    # (reproduce table1 --methods random,a3c,ultra --profile low; module docstring)
    "low": Profile("low", num_envs=NUM_ENVS, rollout_steps=_T, pretrain_frames=REF2M_FRAMES,
                   transfer_updates=LOW_UPDATES, val_every=LOW_UPDATES // LOW_VALIDATIONS, val_episodes=200,
                   test_episodes=0, curve_points=16, checkpoint_every_updates=200, default_seeds=5),
}
LONG_METHODS = ("random", "a3c", "ultra")
"""The rows the ``long`` profile is meant for (``--methods random,a3c,ultra``)."""
LOW_METHODS = ("random", "a3c", "ultra", "handwritten", "handwritten_blind")
"""The rows the ``low`` profile is meant for (``--methods random,a3c,ultra,handwritten,handwritten_blind``;
the profile takes any other row it is given)."""
LOW_SHARES_PRETRAINING_WITH = "ref2m"
"""The profile whose pre-training ``low``'s is, config for config (tested)."""


def get_profile(name: str) -> Profile:
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"profile {name!r} is not known; valid profiles: {', '.join(PROFILES)}") from None
