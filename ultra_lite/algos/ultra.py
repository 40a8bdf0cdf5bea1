"""ULTRA meta-training: Algorithm 1 of the paper, line by line (algpseudocode numbering).

::

     1  randomly initialise θ, φ, μ
     2  Π ← [ ]
     3  while not converged:                                   (config.num_tasks tasks)
     4-8    s_0 ← start; walk π_μ^G from s_0 to s_T; s* ← s_T, o* ← o_T; SetTask(s_0, s*, o*)
     9-12   warm-up: W rollouts of π_{φ,θ}, each followed by an update of φ only
    13      θ̃ ← θ
    14-18   joint period: J rollouts of π_{φ,θ̃}, each followed by an update of φ and θ̃
    19      θ ← θ + β(θ̃ − θ)                                  (Reptile, sub-policies only)
    20      R_G by Eq. 3 from the success rate r; update π_μ^G
    21-24   Π keeps the last four policies (see below: the *previous* ones)

φ is re-initialised for every task (Section 3.4: "φ is randomly initialized at first"). One
"rollout" is T steps of B envs that all run the task (an A2C batch; the pseudocode's
``collect rollout`` / update pair), so W and J count updates. r is the success rate over every
episode that finished during the task's W + J rollouts.

The inner loop (lines 14-18) follows Reptile (Nichol et al. 2018; ``algos.reptile``): θ̃ steps
with one Adam (β1 = 0) created once per run, whose state carries over from task to task
(``MetaLearnerState.theta_optimizer``, checkpointed), at ``config.shared_lr``; the outer step
(line 19) is SGD at ``config.reptile_beta`` on the pseudo-gradient θ − θ̃.

Π (lines 21-24) holds the four policies that walked the four previous tasks: μ is snapshotted
into Π *before* its update on line 20, so the policy that walks the next task is never in Π.
(Read literally, appending μ after its update makes Π's newest entry the current μ, whose KL
to itself is 0: one of Eq. 3's four diversity terms would always vanish.)

Perception (``config.perception``): "features" (the default) runs the envs with
``observation="features"`` and every network (π_{φ,θ}, π_μ^G) on the frozen pretrained features,
so θ is the sub-policy heads; "pixels" runs them on RGB with conv encoders learned from scratch
(θ then holds the learner's encoder too). Checkpoints record the perception and the frozen
encoder's fingerprint (``runs.perception_record``) and a run refuses another's.

Which tensors are which: ``meta_theta`` is θ; ``policy.theta`` is the working copy (θ during
the warm-up, θ̃ during the joint period, reset to θ after Reptile); ``policy.phi`` is φ.

:func:`meta_train` is the loop with logging, checkpoints and resume; :func:`run_task` is one
iteration, callable from a notebook cell. Per-task log fields (``meta_train.jsonl``):

===========================  =============================================================
``task``                     index i; ``scene``, ``start``, ``target`` the task's poses
``generator/steps``          n, actions the generator executed (the curriculum)
``generator/distance``       fewest actions from s_0 to s* (position and heading)
``learner/success_rate``     r, over the episodes that finished in the joint period (lines 14-18);
                             ``learner/episodes`` how many; ``learner/mean_length`` their mean
                             length; ``learner/warmup_*`` the same of the warm-up (lines 9-12)
``generator/same_position``  the target stands at the start's position (only heading differs)
``reward/*``                 Eq. 3's three terms and R_G
``losses/warmup_*``,         the A2C losses (means over the period)
``losses/joint_*``
``losses/generator_*``       μ's REINFORCE losses
``reptile/step_norm``        ‖θ̃ − θ‖ before the Reptile step
``reptile/relative_change``  ‖θ̃ − θ‖ / ‖θ‖ (θ before the step)
``reptile/outer_step``       θ took its outer step after this task (every ``meta_batch`` tasks);
                             then ``reptile/cosine_previous`` (the step's pseudo-gradient against
                             the previous step's), ``reptile/drift`` ‖θ − θ_0‖,
                             ``reptile/random_walk_drift`` β·√(Σ‖g_i‖²) (what steps of those sizes
                             in independent directions would give) and their ratio
                             ``reptile/drift_ratio`` (:class:`ReptileLog`)
``theta/entropy``            (K,) each sub-policy's mean action entropy (nats; ln 5 = 1.609 is
                             uniform) on the fixed probe frames, after the Reptile step
``theta/mean_entropy``       its mean over the K sub-policies
``theta/pairwise_jsd``       mean over sub-policy pairs of their per-frame Jensen–Shannon
                             divergence (bits) on the probe frames (entropy and divergence are
                             met by an untrained θ too: no evidence of skills)
``theta/action_mix``         (K, 5) each sub-policy's mean move probabilities on the probe frames
``master/option_share``      (K,) share of the master's decisions that chose each option
                             (warm-up and joint period together)
``charts/fps``               frames per second of the task (walk + W + J rollouts + updates)
===========================  =============================================================

The probe frames (:func:`probe_observations`) are ``PROBE_POSES`` poses drawn once, from a
random stream of their own fixed by the seed, from up to ``PROBE_SCENES`` evenly spaced scenes
of the run's meta-training scenes; they are never trained on (they are read only here).
"""

from __future__ import annotations

import copy
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
import torch
from tqdm.auto import tqdm

from ultra_lite.agents import GeneratorPolicy
from ultra_lite.agents.core import observation_mode
from ultra_lite.agents.hierarchical import DONE_INITS, NUM_OPTIONS, OPTION_LEN
from ultra_lite.agents.policies import make_policy, policy_spec_for
from ultra_lite.agents.task_generator import stop_bias_for
from ultra_lite.algos.a2c import (
    NUM_ENVS,
    A2CConfig,
    Episodes,
    Runner,
    a2c_update,
    collect_rollout,
    make_adam,
)
from ultra_lite.algos.reptile import inner_optimizer, relative_change, reptile_step, subpolicy_diagnostics
from ultra_lite.algos.task_generator import (
    PolicyHistory,
    diversity_kl,
    generator_rollout,
    generator_update,
    scene_views,
)
from ultra_lite.configs import (
    COUNT,
    ENVS_RANGE,
    IMAGE_RANGE,
    LEARNING_RATE,
    NONNEG,
    OPTION_LEN_RANGE,
    OPTIONS_RANGE,
    SEED_RANGE,
    STEPS_RANGE,
    Range,
    at_least,
    positive,
)
from ultra_lite.envs.batched import BatchedImageGoalEnv
from ultra_lite.envs.tasks import TRAIN_MAX_STEPS
from ultra_lite.perception.modes import PERCEPTIONS
from ultra_lite.provenance import setup_torch
from ultra_lite.runs import (
    STREAM_INIT,
    STREAM_TASK,
    CheckpointError,
    RunDir,
    config_hash,
    load_checkpoint,
    load_state,
    perception_record,
    save_checkpoint,
    seeded,
)
from ultra_lite.world.lattice import NUM_ACTIONS

MASTER_LR = 3e-3
"""Adam's step for a master that trains over a whole run: meta-testing's new master
(``algos.transfer.TransferConfig``) and every image-goal pre-training loop
(``algos.baselines.PretrainConfig``). 30x SAVN's 1e-4; on short tasks 3e-3 beat 1e-3. Algorithm
1's masters, one fresh for each task's 16 updates, step at ``MetaTrainConfig.master_lr``, a
setting of its own."""


@dataclass
class MetaTrainConfig:
    """Algorithm 1 (ULTRA meta-training). The paper leaves N, W, J, k, λ, η, β and the generator's
    cap unstated; each value's reason is in its docstring."""

    CHOICES: ClassVar[dict] = {"perception": PERCEPTIONS, "policy": ("hierarchical", "flat"),
                               "generator": ("adversarial", "random"), "start": ("scene", "random"),
                               "done_init": DONE_INITS, "success_over": ("joint", "task")}
    """The values a field may take (checked by ``configs.override``)."""
    RANGES: ClassVar[dict] = {
        "seed": SEED_RANGE, "num_tasks": COUNT, "num_envs": ENVS_RANGE, "image_size": IMAGE_RANGE,
        "max_episode_steps": STEPS_RANGE, "num_options": OPTIONS_RANGE, "option_len": OPTION_LEN_RANGE,
        "done_prior": Range(0, 1, open_low=True, open_high=True, what="a probability"),
        "sub_init_gain": positive("a gain"), "warmup_updates": NONNEG, "joint_updates": COUNT,
        "master_lr": LEARNING_RATE, "shared_lr": LEARNING_RATE,
        "reptile_beta": Range(0, 1, open_low=True, what="Reptile's outer step"),
        "generator_max_steps": at_least(1, 1000), "generator_min_turn": Range(0, 180, what="a turn in degrees"),
        "generator_turn_share": Range(0, 1, what="a share of tasks"),
        "collision_penalty": Range(0, 5, what="a reward penalty"),
        "generator_lr": LEARNING_RATE, "k": NONNEG, "lam": NONNEG, "eta": NONNEG, "history": at_least(1, 64), "checkpoint_every_tasks": COUNT,
        "generator_stop_prior": Range(0, 1, open_low=True, open_high=True, what="a probability"),
        "meta_batch": at_least(1, 64)}
    """The range of each numeric field (``configs.Range``; checked by ``configs.override``)."""

    seed: int = 0
    """Seeds every generator of the run (networks, tasks, sampling)."""
    num_tasks: int = 150
    """Tasks the generator proposes (iterations of Algorithm 1's while loop)."""
    scenes: str | list = "meta_train"
    """Split the tasks come from (60 scenes; no object labels are used), or a list of scene ids."""
    num_envs: int = NUM_ENVS
    """B envs, all running the current task: a rollout is (T, B) = (10, 32) = 320 frames."""
    image_size: int = 64
    """Camera resolution (square)."""
    perception: str = "features"
    """What the networks see: "features" (the frozen pretrained encoder's per-pose features; the
    envs run with ``observation="features"``) or "pixels" (a conv encoder learned from the RGB
    image, ``observation="rgb"``: the "learned from pixels" ablation)."""
    max_episode_steps: int = TRAIN_MAX_STEPS
    """Episode cap in meta-training (SAVN's training cap, ``envs.tasks.TRAIN_MAX_STEPS``)."""
    policy: str = "hierarchical"
    """"hierarchical" (ULTRA) or "flat" (the "− hierarchical policy" ablation: Reptile on all but the goal embedding)."""
    num_options: int = NUM_OPTIONS
    """K sub-policies (the paper's default; Figure 5 sweeps 4..10)."""
    option_len: int = OPTION_LEN
    """N primitive steps per option: ~12 master decisions in a 50-step episode; one option can turn
    90° or walk 1 m, a skill-sized chunk on a 0.25 m / 45° lattice."""
    done_prior: float = 1 / NUM_ACTIONS
    """Initial probability of the master's Done head at each step: 1/6, what a uniform flat
    policy over the six actions gives Done (so the hierarchical and flat agents start alike)."""
    done_init: str = "goal_match"
    """How every fresh master's Done head starts (``agents.hierarchical``, "A Done that starts at
    the goal"): "goal_match", logit 500 · (cos(x, g) − 0.995), so that an episode runs on until the
    view matches the goal image; "prior", P(Done) = ``done_prior`` at every step, which ended
    meta-training episodes after 5.5 steps whatever the task (Algorithm 1 as first written). The
    paper is silent on how a fresh master stops."""
    sub_init_gain: float = 2.0
    """Scale of the sub-policies' initial output weights (``agents.hierarchical.SubPolicies``):
    distinct random skills from the start, so that the first masters' choices matter. At 1.0
    (Algorithm 1 as first written) a fresh master chose near uniformly among seven similar
    sub-policies, each received about the same gradient, and every one became a mover. 2.0 is
    chosen with the other settings of run t (``docs/tuning.md``, "Algorithm 1's curriculum"); it
    did not by itself keep turners. Every hierarchical policy starts at this gain. A decision
    where the paper is silent."""
    warmup_updates: int = 12
    """W: warm-up rollouts updating φ only (Algorithm 1, lines 9-12). The warm-up is where a fresh
    master learns which sub-policy serves the task, before its choices route θ̃'s gradients: with
    W = 4 (Algorithm 1 as first written) it still chose near uniformly when the joint period began,
    so every sub-policy was trained towards the same moves. 12 x 320 frames is ~80 episodes; with
    W = 12 more tasks sat at the learner's frontier than with W = 8 (runs r, s)."""
    joint_updates: int = 4
    """J: joint rollouts updating φ and θ̃ (lines 14-18); Reptile's θ̃ − θ is J inner steps. A task
    is W + J = 16 updates (5,120 frames) as before, so 2 M pre-training frames are 400 tasks. With
    one task an outer step J = 12 (first written) was needed for θ to move at all; with 16-task
    meta-batches four inner steps a task gave θ as steady a direction as eight (runs r, s)."""
    master_lr: float = MASTER_LR
    """α for φ (Adam). A master that starts from scratch on every task must adapt in ~16 updates:
    30x SAVN's 1e-4 (on short tasks 3e-3 beat 1e-3). 1e-2 with the settings here kept more
    turners in one seed of two but put fewer tasks at the frontier (25-30 % against 36-38 %, runs
    s and t of ``docs/tuning.md``); meta-testing and the other pre-training loops step at
    :data:`MASTER_LR` whatever this is. At 3e-3 each task's master chooses near evenly among the
    options (the largest option share of a task 0.17-0.18), so the sub-policies grow alike; 1e-2
    with ``a2c.entropy_coef`` 0 decides (0.27-0.29) and its θ meta-tests above the default's on
    SPL on every seed, level with θ_0 (``data/results/ref2m_mlr_ent0``; with the bonus kept
    ``ref2m_mlr``, the same; ``docs/tuning.md``, "A master that decides")."""
    shared_lr: float = 3e-4
    """α for θ̃: the step of the run's one inner-loop Adam (β1 = 0, state kept across tasks, as
    Nichol et al. 2018; ``algos.reptile.inner_optimizer``). On the frozen features (norm ~36) a
    step of 1e-3 drove the sub-policies' entropy from 0.87 to 0.15 nats in 30 tasks; 3e-4 to 0.35
    with the same gain for a fresh master (``scripts/tuning/theta_trend.py``)."""
    reptile_beta: float = 1.0
    """β of θ ← θ + β(θ̃ − θ) (Algorithm 1, line 19), applied as SGD at step β on θ − θ̃, with θ̃ − θ
    the mean over a meta-batch of ``meta_batch`` tasks (Nichol et al. 2018 start β at 1 with
    5-task meta-batches). With one task per step, β = 1 would be sequential fine-tuning (near the
    "− meta-RL update" ablation) and β < 1 is what averages over tasks; Algorithm 1 as first
    written had β = 0.5 and one task a step."""
    generator: str = "adversarial"
    """"adversarial" (π_μ^G, Eq. 3) or "random" (uniform random targets: the "− adversarial
    training" ablation; μ is then not used)."""
    generator_max_steps: int = 12
    """The generator's step cap. A fresh master with W + J = 16 updates reaches targets 1-3 actions
    away (r ≈ 0.75, 0.3, 0.1 at distances 1, 2, 3 over the first 80 tasks) and almost never 5 or
    more; a walk's distance is about half its steps, so 12 leaves room for the curriculum to grow
    with the learner (over 400 tasks of run t the distance rose from 1.9-2.3 to 2.6-2.8 actions).
    At 30 (Algorithm 1 as first written) 81 % of the walks ran to the cap
    (``docs/tuning.md``, "Algorithm 1's curriculum")."""
    generator_looks: bool = False
    """Whether the generator's walk may LookUp / LookDown. Image-goal success ignores the horizon,
    so a look changes nothing the learner must do; with looks, walks were mostly turns and looks
    and ended 0.19-0.66 m from the start (``algos.task_generator``, "Tasks that ask the learner
    to move"). A decision where the paper is silent."""
    generator_stop_prior: float = 0.5
    """A fresh generator's P(Stop) at each state away from the start (among the actions its walk
    may take): 0.5 makes the first tasks about two actions long, so the curriculum starts where a
    learner can succeed and Eq. 3 lengthens it from there (Figure 2). Algorithm 1 as first written:
    1/6, a uniform policy over the six actions."""
    generator_stop_at_start: bool = False
    """Whether the walk may Stop at s_0's position (only the heading differing). False: every
    target is at another position unless the cap ends the walk there; with True, 16-57 % of the
    targets sat at the start and gave 87-99 % of the successes. A decision where the paper is
    silent."""
    generator_turn_at_start: bool = False
    """Whether the walk may Stop at s_0's position once its heading differs from the start's (with
    ``generator_stop_at_start`` False): tasks of turning in place, one RotateLeft or RotateRight
    away at the least, beside the tasks at another position, and never a target equal to the
    start (``generator_stop_at_start`` True allows that: 23-28 % of the tasks over 400 had
    distance 0). Without it the only tasks one action away are a MoveAhead. An opt-in test of a
    cause (``docs/tuning.md``, "Tasks of turning in place"), not a setting of any method; the paper
    is silent. On a ``generator_turn_share`` of 0.35, over the reference budget's five seeds, four
    θs of five kept or made a left and a right turner with the curriculum at the frontier, but only
    64-81 % of the targets were at another position and test Success was level with θ_0's
    (``data/results/ref2m_turn_in_place``)."""
    generator_min_turn: int = 0
    """Degrees (0, 45, 90, 135 or 180) the target's heading must differ from the start's before the
    walk may Stop (``algos.task_generator.allowed_actions``; the cap still ends a walk wherever it
    is): at 90, every task the walk ends asks for two or more turns of the same way. 0 (the
    default) asks for none. An opt-in test of a cause ("Why no turners" in ``docs/tuning.md``),
    not a setting of any method; the paper is silent. At 90, over the reference budget's five
    seeds, every θ kept a left and a right turner (the default's had no right turner), but only
    6-10.5 % of the tasks had r in [0.2, 0.8] (22-46 % at 0, the reference results) and test
    Success did not change beyond noise (``data/results/ref2m_turn90``)."""
    generator_turn_share: float = 1.0
    """The share of tasks on which the turn rules (``generator_min_turn``,
    ``generator_turn_at_start``) hold: each task draws it from its own seeded stream (a draw made
    only when the share is below 1 and a turn rule is on, so every other run draws as before); the
    others follow neither. 1 (the default): every task. An opt-in test of a cause, as those fields:
    tasks of both kinds in one run ask the sub-policies for moving and for turning at once
    (``docs/tuning.md``, "Why no turners"). The paper is silent."""
    collision_penalty: float = 0.0
    """Subtracted from the learner's reward at every MoveAhead the walls refuse, in each task's
    episodes (warm-up and joint periods; ``algos.a2c.collect_rollout``). 0 (the default): the
    reward is SAVN's, success and the step cost only. The frozen features tell a blocked pose from
    a free one (a linear probe's ROC AUC 0.89-0.91 on the validation scenes), and training at
    meta-test makes a head that reads it, but Algorithm 1's heads stay about as blind as θ_0's; a
    penalty gives θ a reason to read it. An opt-in test of a cause ("Is the wall in the features?"
    in ``docs/tuning.md``), not a setting of any method; the paper is silent. At 0.1, over the
    reference budget's five seeds, the heads read the walls more than θ_0's on every seed, four θs
    of five have both turners, but test Success is level with θ_0's
    (``data/results/ref2m_collision``)."""
    generator_lr: float = 1e-3
    """Adam step of μ: one walk per update, so a moderately fast learner."""
    k: float = 1.0
    """k of Eq. 3, the success-rate term's scale; sets the unit of R_G."""
    lam: float = 0.1
    """λ of Eq. 3: one extra step must lower r by 10 % to pay. Eq. 3's optimum for the generator is
    where r falls by λ/k a step; a walk's distance grows about one action per two steps and r falls
    by 0.1-0.5 an action near the frontier here, so λ = 0.06-0.1 puts the optimum at distances 2-3
    (r 0.1-0.3, the "easiest task it cannot complete"). At λ = 0.02 (Algorithm 1 as first written) the
    optimum lay in r = 0's tail: 57 % of tasks had r = 0. Tried over 50-94 tasks: 0.06 and 0.1 put
    26-34 % of the tasks in r ∈ [0.2, 0.8] with 7-19 % at r = 0, 0.15 shortened the walks to one
    action; over 400 tasks with the settings here, 0.1 put 36-38 % in [0.2, 0.8] and 24-25 % at
    r = 0 (``docs/tuning.md``, "Algorithm 1's curriculum")."""
    eta: float = 1.0
    """η of Eq. 3, set so that the diversity term is of the step term's order but below it. With Π
    the four previous policies, a walk's KL sum measured ~0.01 nats per state (0.02-0.25 a walk;
    median |λn| / KL sum 1.3-3.4 over three 30-task runs, ``scripts/tuning/theta_trend.py``).
    Both terms grow with the walk's length n: at η = 2 the diversity term (0.16-0.50) exceeded
    the step term (0.08-0.36), paid more than λ for each extra step, and the walks grew from 4
    to 18 steps in 30 tasks while r fell to 0.01. η = 1 gives about half the step term, so an
    extra step still costs ~λ/2. Before commit e096233 η = 0.05 left it at a few per cent of it."""
    history: int = 4
    """|Π|: the last four policies (Section 3.3)."""
    success_over: str = "joint"
    """Which episodes r (Eq. 3's success rate, line 20) is taken over: "joint", those that finished
    in the joint period (lines 14-18), the learner the task trained; "task", every episode of the
    task's W + J rollouts, the warm-up's fresh master's included (Algorithm 1 as first written)."""
    meta_batch: int = 16
    """Tasks per Reptile outer step (line 19): each task of a meta-batch adapts θ̃ from the same θ,
    and θ takes one step along the mean of their θ̃ − θ (Nichol et al. 2018's batched Reptile; a
    shorter last batch is stepped too). One task a step (Algorithm 1 as written) left θ a random
    walk: consecutive steps' cosine 0.00 ± 0.01 and θ's drift 1.0-1.1 times the random-walk
    prediction. Over 400 tasks, two seeds each: 4 tasks a step gave a cosine of 0.01 and a drift
    1.1 times it, 8 tasks 0.05-0.07 and 1.4-1.5, 16 tasks 0.10-0.13 and 1.8-1.9 (the sub-policies'
    action mixes 2.3-2.6 times) (``docs/tuning.md``, "Algorithm 1's curriculum")."""
    start: str = "scene"
    """Where walks start: "scene" = one fixed start per scene (e_i.start_state; Figure 2 draws
    tasks from one start) or "random" = a new random start per task."""
    checkpoint_every_tasks: int = 25
    """Tasks between checkpoints (a resumed run restarts at the last one)."""
    a2c: A2CConfig = field(default_factory=A2CConfig)
    """Actor-critic settings shared by warm-up and joint period (meta-testing has its own). Its
    entropy bonus (0.01) pushes every sub-policy towards the uniform mix in every task alike, a
    push Reptile's average keeps; at 0 the frozen θ meta-tests level with θ_0 where the default's
    is below it on SPL (``data/results/ref2m_ent0``)."""



TIMING_KEYS = ("charts/fps", "time/task_s", "time/elapsed_s")
"""Log fields that depend on the machine's speed (everything else is fixed by seed and profile)."""

STREAM_PROBE = 11
"""The probe frames' random stream (``runs.seeded``; runs.py's streams are 0-3, the baselines' 10)."""
PROBE_SCENES = 8
"""Scenes the probe frames come from (evenly spaced over the run's scenes; all if fewer)."""
PROBE_POSES = 256
"""Probe frames in all (split evenly over the probe scenes)."""


def learner_spec(config: MetaTrainConfig) -> dict:
    """The spec (``agents.policies``) of the meta-learner π_{φ,θ} for image goals: hierarchical,
    or flat for the ablation."""
    s = config.image_size
    if config.policy == "hierarchical":
        return policy_spec_for("hierarchical", num_options=config.num_options, option_len=config.option_len,
                               goal="image", height=s, width=s, done_prior=config.done_prior,
                               sub_init_gain=config.sub_init_gain, perception=config.perception,
                               done_init=config.done_init)
    if config.policy == "flat":
        return policy_spec_for("flat", goal="image", height=s, width=s, perception=config.perception,
                               done_init=config.done_init)
    raise ValueError(f"policy={config.policy!r}: expected 'hierarchical' or 'flat'")


def make_generator(config, generator: torch.Generator) -> GeneratorPolicy:
    """π_μ^G of a config with Algorithm 1's generator fields (``MetaTrainConfig``, the "− meta-RL"
    baseline's ``NoMetaConfig``): its cap, perception and first P(Stop) over the walk's actions."""
    allowed = 6 if config.generator_looks else 4
    return GeneratorPolicy(config.generator_max_steps, config.image_size, config.image_size, generator=generator,
                           perception=config.perception,
                           stop_bias=stop_bias_for(config.generator_stop_prior, allowed))


def make_learner(config: MetaTrainConfig, generator: torch.Generator):
    """The meta-learner π_{φ,θ} (:func:`learner_spec`), initialised from ``generator``."""
    return make_policy(learner_spec(config), generator)


@dataclass
class ReptileLog:
    """What line 19 carries between tasks: the meta-batch's summed θ̃ − θ (``config.meta_batch``
    tasks per outer step), and the record of the outer steps' direction. θ's drift from θ_0 is set
    against what a random walk of the same steps would give, β·√(Σ‖g_i‖²) (the steps' own norms
    added in quadrature): a drift near that is a random walk, one well above it a direction
    (log fields ``reptile/*``, :func:`run_task`)."""

    theta_start: list
    """θ_0, the meta parameters before the first outer step (tensors, ``meta_theta``'s order)."""
    pending: list | None = None
    """Σ (θ̃ − θ) over the tasks of the meta-batch so far (None: none yet)."""
    pending_count: int = 0
    previous: torch.Tensor | None = None
    """The previous outer step's pseudo-gradient θ − mean θ̃, flattened."""
    step_sq_sum: float = 0.0
    """Σ ‖θ_i − θ_{i−1}‖² over the outer steps so far."""
    outer_steps: int = 0

    @classmethod
    def start(cls, meta_theta: torch.nn.Module) -> ReptileLog:
        return cls([p.detach().clone() for p in meta_theta.parameters()])

    def state_dict(self) -> dict:
        return {"theta_start": self.theta_start, "pending": self.pending, "pending_count": self.pending_count,
                "previous": self.previous, "step_sq_sum": self.step_sq_sum, "outer_steps": self.outer_steps}

    def load_state_dict(self, state: dict) -> None:
        for k, v in state.items():
            setattr(self, k, v)


def _flat(tensors) -> torch.Tensor:
    return torch.cat([t.reshape(-1) for t in tensors])


def reptile_outer(ms: MetaLearnerState, delta: list, last: bool = False) -> dict:
    """Line 19 over a meta-batch: add this task's θ̃ − θ (``delta``) to the batch; when it holds
    ``config.meta_batch`` tasks, or this is the run's last task (``last``: a shorter final batch
    is stepped too, not dropped), step θ along their mean (an SGD step at β on the pseudo-gradient
    θ − mean θ̃, ``algos.reptile.reptile_step``) and log the step's direction. Returns the log
    fields (``reptile/outer_step`` and, at an outer step, ``reptile/cosine_previous``,
    ``reptile/drift``, ``reptile/random_walk_drift``, ``reptile/drift_ratio``)."""
    log = ms.reptile
    log.pending = delta if log.pending is None else [a + b for a, b in zip(log.pending, delta)]
    log.pending_count += 1
    if log.pending_count < ms.config.meta_batch and not last:
        return {"reptile/outer_step": False}
    params = list(ms.meta_theta.parameters())
    mean = [d / log.pending_count for d in log.pending]
    before = [p.detach().clone() for p in params]
    reptile_step(params, [p.detach() + m for p, m in zip(params, mean)], ms.meta_optimizer)
    g = -_flat(mean)
    out = {"reptile/outer_step": True}
    if log.previous is not None:
        out["reptile/cosine_previous"] = float(torch.nn.functional.cosine_similarity(g, log.previous, dim=0))
    log.step_sq_sum += float(_flat([p.detach() - b for p, b in zip(params, before)]).pow(2).sum())
    log.previous, log.pending, log.pending_count = g, None, 0
    log.outer_steps += 1
    drift = float(_flat([p.detach() - t for p, t in zip(params, log.theta_start)]).norm())
    walk = log.step_sq_sum ** 0.5
    out.update({"reptile/drift": drift, "reptile/random_walk_drift": walk,
                "reptile/drift_ratio": drift / walk if walk > 0 else 0.0})
    return out


@dataclass
class MetaLearnerState:
    """Everything Algorithm 1 carries from one task to the next (and what a checkpoint holds)."""

    config: MetaTrainConfig
    env: BatchedImageGoalEnv
    policy: torch.nn.Module
    """π_{φ,θ}: ``policy.theta`` the working copy of θ, ``policy.phi`` = φ."""
    meta_theta: torch.nn.Module
    """θ, the meta parameters Reptile moves."""
    meta_optimizer: torch.optim.Optimizer
    """SGD(θ, lr=β): applies the Reptile pseudo-gradient (line 19)."""
    theta_optimizer: torch.optim.Optimizer
    """θ̃'s inner-loop Adam (β1 = 0) over ``policy.theta``, its state kept across tasks (lines 14-18)."""
    mu: GeneratorPolicy
    """π_μ^G."""
    mu_optimizer: torch.optim.Optimizer
    history: PolicyHistory
    """Π: the generator policies that walked the previous four tasks."""
    probe: dict | None = None
    """The fixed probe observations (:func:`probe_observations`) the θ diagnostics are taken on."""
    starts: dict = field(default_factory=dict)
    """scene id -> fixed start pose index (``config.start == "scene"``)."""
    tasks_done: int = 0
    reptile: ReptileLog | None = None
    """The meta-batch being gathered and the outer steps' direction record (:class:`ReptileLog`)."""


def probe_observations(table, seed: int, num_poses: int = PROBE_POSES, num_scenes: int = PROBE_SCENES) -> dict:
    """A fixed set of observations from the meta-training scenes of ``table`` (an env's
    ``SceneTable``) for the θ diagnostics: ``num_poses`` reachable poses (any heading and
    horizon) spread evenly over up to ``num_scenes`` evenly spaced scenes, drawn from the
    ``(seed, STREAM_PROBE)`` stream. Returns the table's observation dict of those poses."""
    rng, _ = seeded(seed, STREAM_PROBE)
    n = len(table.scene_ids)
    scenes = np.unique(np.linspace(0, n - 1, min(n, num_scenes)).round().astype(int))
    per = np.diff(np.linspace(0, num_poses, len(scenes) + 1).round().astype(int))
    g = [table.to_global(int(s), rng.choice(len(table.runtimes[s].graph.poses), size=int(k), replace=False))
         for s, k in zip(scenes, per) if k > 0]
    return table.observe(np.concatenate(g))


def theta_diagnostics(policy, probe: dict) -> dict:
    """The sub-policies' entropies and pairwise divergence on the probe frames (log fields
    ``theta/*``); empty for a policy without sub-policies (the flat ablation)."""
    if probe is None or "subpolicies" not in getattr(policy, "theta", {}):
        return {}
    enc = policy.theta["encoder"]
    with torch.no_grad():
        d = subpolicy_diagnostics(policy.theta["subpolicies"], enc.encode(probe[enc.obs_key]))
    return {"theta/entropy": d["entropy"], "theta/mean_entropy": d["mean_entropy"],
            "theta/pairwise_jsd": d["pairwise_jsd"], "theta/action_mix": d["action_mix"]}


def init_meta_learner(config: MetaTrainConfig) -> MetaLearnerState:
    """Algorithm 1, lines 1-2: randomly initialise θ, φ, μ; Π ← [ ]."""
    rng, gen = seeded(config.seed, STREAM_INIT)
    policy = make_learner(config, gen)  # validates config.perception before any env is built
    env = BatchedImageGoalEnv(config.scenes, config.num_envs, seed=config.seed,
                              max_steps=config.max_episode_steps, width=config.image_size, height=config.image_size,
                              observation=observation_mode(config.perception))
    meta_theta = copy.deepcopy(policy.theta)
    mu = make_generator(config, gen)
    starts = {}
    for sid, rt in zip(env.table.scene_ids, env.table.runtimes):
        level = np.flatnonzero(rt.graph.poses[:, 3] == 1)  # horizon 0: episodes start looking ahead
        starts[sid] = int(level[rng.integers(len(level))])
    return MetaLearnerState(
        config=config, env=env, policy=policy, meta_theta=meta_theta,
        meta_optimizer=torch.optim.SGD(meta_theta.parameters(), lr=config.reptile_beta),
        theta_optimizer=inner_optimizer(policy.shared_parameters(), lr=config.shared_lr),
        mu=mu, mu_optimizer=make_adam(mu.parameters(), lr=config.generator_lr),
        history=PolicyHistory(config.history), starts=starts,
        probe=probe_observations(env.table, config.seed), reptile=ReptileLog.start(meta_theta),
    )


def _mean_stats(all_stats: list[dict], prefix: str) -> dict:
    out = {}
    for key in ("losses/policy", "losses/option", "losses/value", "losses/entropy"):
        vals = [s[key] for s in all_stats if key in s]
        if vals:
            out[f"losses/{prefix}_{key.split('/')[1]}"] = float(np.mean(vals))
    return out


def task_turn_rules(cfg: MetaTrainConfig, rng: np.random.Generator) -> tuple[int, bool]:
    """``(min_turn, turn_at_start)`` for this task's walk: ``generator_min_turn`` and
    ``generator_turn_at_start`` on a ``generator_turn_share`` of the tasks, (0, False) on the
    others; drawn from the task's ``rng`` only where the share is strictly below 1 and a turn rule
    is on (so no other run's draws move)."""
    rules = (cfg.generator_min_turn, cfg.generator_turn_at_start)
    if any(rules) and cfg.generator_turn_share < 1:
        return rules if rng.random() < cfg.generator_turn_share else (0, False)
    return rules


def run_task(ms: MetaLearnerState, task_index: int) -> dict:
    """One iteration of Algorithm 1's while loop (lines 4-24) for task ``task_index``; returns
    its log record. All draws come from generators seeded by (seed, task_index)."""
    cfg, env, policy = ms.config, ms.env, ms.policy
    rng, gen = seeded(cfg.seed, STREAM_TASK, task_index)
    t0 = time.perf_counter()
    scene_idx = int(rng.integers(len(env.table.scene_ids)))
    scene_id, runtime = env.table.scene_ids[scene_idx], env.table.runtimes[scene_idx]

    # Algorithm 1, line 4: s_0 <- e_i.start_state
    if cfg.start == "scene":
        s0 = ms.starts[scene_id]
    else:
        level = np.flatnonzero(runtime.graph.poses[:, 3] == 1)
        s0 = int(level[rng.integers(len(level))])
    # Lines 5-8: walk π_μ^G from s_0; s* <- s_T, o* <- o_T; SetTask(s_0, s*, o*)
    if cfg.generator == "adversarial":
        min_turn, turn_at_start = task_turn_rules(cfg, rng)
        walk = generator_rollout(ms.mu, runtime, s0, gen, views=scene_views(env.table, scene_idx, cfg.perception),
                                 looks=cfg.generator_looks, stop_at_start=cfg.generator_stop_at_start,
                                 min_turn=min_turn, turn_at_start=turn_at_start)
        task = walk.task
        gen_steps, distance = walk.num_steps, walk.distance
    elif cfg.generator == "random":
        walk = None
        task = env.goals.sample_task(rng, scene_idx)
        start = env.goals.start_from_task(task)
        gen_steps, distance = 0, start.L - 1
    else:
        raise ValueError(f"generator={cfg.generator!r}: expected 'adversarial' or 'random'")
    env.set_task(task)

    # Section 3.4: φ is randomly initialised for every task; the working copy starts at θ.
    policy.reset_master(gen)
    policy.theta.load_state_dict(ms.meta_theta.state_dict())
    runner = Runner.start(env, policy)
    warm_episodes, episodes = Episodes(), Episodes()  # r is the joint period's (line 20)
    frames = 0
    K = getattr(policy, "num_options", 0)
    decisions = torch.zeros(max(K, 1), dtype=torch.int64)

    def count_decisions(rollout):
        if K:
            decisions.add_(torch.bincount(rollout.option[rollout.decision], minlength=K))

    # Lines 9-12: warm-up period, W rollouts; φ <- φ + α∇_φ J (θ fixed: run under no_grad)
    policy.train_shared = False
    phi_opt = make_adam(policy.master_parameters(), lr=cfg.master_lr)
    warm_stats = []
    for _w in range(cfg.warmup_updates):
        rollout = collect_rollout(runner, policy, cfg.a2c.rollout_steps, gen, cfg.collision_penalty)  # line 10
        stats = a2c_update(policy, phi_opt, rollout, cfg.a2c, policy.master_parameters(), num_options=K)  # line 11
        warm_episodes.extend(rollout.episodes)
        frames += rollout.num_frames
        count_decisions(rollout)
        warm_stats.append(stats)

    # Line 13: θ̃ = θ (policy.theta already holds θ: the warm-up did not touch it)
    policy.train_shared = True
    # Lines 14-18: joint period, J rollouts; φ and θ̃ both take a step on each. θ̃'s Adam is the
    # run's one inner-loop optimizer (its state carries over from earlier tasks: Nichol et al. 2018).
    joint_stats = []
    for _j in range(cfg.joint_updates):
        rollout = collect_rollout(runner, policy, cfg.a2c.rollout_steps, gen, cfg.collision_penalty)  # line 15
        stats = a2c_update(policy, [phi_opt, ms.theta_optimizer], rollout, cfg.a2c, list(policy.parameters()),
                           num_options=K)  # lines 16-17
        episodes.extend(rollout.episodes)
        frames += rollout.num_frames
        count_decisions(rollout)
        joint_stats.append(stats)

    # Line 19: θ <- θ + β(θ̃ − θ), an SGD step on the pseudo-gradient θ − θ̃ (sub-policies only);
    # with config.meta_batch > 1 along the mean θ̃ − θ of that many tasks (ReptileLog)
    rel_change = relative_change(ms.meta_theta.parameters(), policy.theta.parameters())
    delta = [q.detach() - p.detach() for p, q in zip(ms.meta_theta.parameters(), policy.theta.parameters())]
    step_norm = float(_flat(delta).norm())
    reptile_record = reptile_outer(ms, delta, last=task_index == cfg.num_tasks - 1)
    policy.theta.load_state_dict(ms.meta_theta.state_dict())

    # Line 20: evaluate R_G (Eq. 3) from the success rate r and update π_μ^G. r is over the episodes
    # that finished in the joint period: the learner the task trained, not the warm-up's fresh master.
    if cfg.success_over == "task":  # as first written: the warm-up's episodes count too
        joint, episodes = episodes, Episodes()
        episodes.extend(warm_episodes)
        episodes.extend(joint)
    r = episodes.success_rate()
    record = {
        "task": task_index, "scene": scene_id, "start": list(task.start), "target": list(task.target),
        "generator/steps": gen_steps, "generator/distance": distance,
        "generator/same_position": bool(tuple(task.start[:2]) == tuple(task.target[:2])),
        "learner/success_rate": r, "learner/episodes": episodes.count,
        "learner/mean_length": float(np.mean(episodes.length)) if episodes.length else 0.0,
        "learner/warmup_success_rate": warm_episodes.success_rate(), "learner/warmup_episodes": warm_episodes.count,
    }
    if walk is not None and cfg.generator_min_turn:
        record["generator/min_turn"] = min_turn
    if walk is not None and cfg.generator_turn_at_start:
        record["generator/turn_at_start"] = turn_at_start
    if walk is not None:
        # Eq. 2 over τ and Π: Π holds the policies of the four previous tasks, ms.mu walked this one
        kl = diversity_kl(ms.mu, ms.history, walk.images, walk.step_frac, walk.allowed)
        # Lines 21-24: if len(Π) == 4: Π.pop(0); Π.append(μ), with μ snapshotted *before* its
        # update, so that the policy walking the next task is not in Π (module docstring).
        ms.history.append(ms.mu)
        record.update(generator_update(ms.mu, ms.mu_optimizer, walk, kl, r, cfg.k, cfg.lam, cfg.eta))
    record.update(_mean_stats(warm_stats, "warmup"))
    record.update(_mean_stats(joint_stats, "joint"))
    if K:
        record["charts/subpolicy_steps"] = np.sum([s["charts/subpolicy_steps"] for s in joint_stats + warm_stats],
                                                  axis=0).tolist()
    if K:
        total = int(decisions.sum())
        record["master/option_share"] = (decisions.double() / max(total, 1)).tolist()
    record.update(theta_diagnostics(policy, ms.probe))
    dt = time.perf_counter() - t0
    record["reptile/step_norm"] = step_norm
    record["reptile/relative_change"] = rel_change
    record.update(reptile_record)
    record["charts/frames"] = frames
    record["charts/fps"] = frames / dt
    record["time/task_s"] = dt
    ms.tasks_done = task_index + 1
    return record


# --------------------------------------------------------------------------- checkpoints


def checkpoint_state(ms: MetaLearnerState) -> dict:
    return {
        "meta_theta": ms.meta_theta.state_dict(),
        "meta_optimizer": ms.meta_optimizer.state_dict(),
        "theta_optimizer": ms.theta_optimizer.state_dict(),
        "mu": ms.mu.state_dict(),
        "mu_optimizer": ms.mu_optimizer.state_dict(),
        "history": ms.history.state_dicts(),
        "starts": dict(ms.starts),
        "tasks_done": ms.tasks_done,
        "reptile": ms.reptile.state_dict(),
    }


def save_meta_checkpoint(ms: MetaLearnerState, path) -> Path:
    meta = {"kind": "meta_train", "config_hash": config_hash(ms.config), "config": asdict(ms.config),
            "tasks_done": ms.tasks_done, **perception_record(ms.config.perception)}
    return save_checkpoint(path, checkpoint_state(ms), meta)


def restore_meta_learner(ms: MetaLearnerState, path) -> None:
    """Load a meta-training checkpoint into ``ms`` (same config required)."""
    state, _ = load_checkpoint(path, {"kind": "meta_train", **perception_record(ms.config.perception),
                                      "config_hash": config_hash(ms.config)})
    load_state(ms.meta_theta, state["meta_theta"], "θ (the sub-policies, and with pixels the encoder)", path)
    ms.policy.theta.load_state_dict(ms.meta_theta.state_dict())
    load_state(ms.mu, state["mu"], "the generator μ", path)
    ms.meta_optimizer.load_state_dict(state["meta_optimizer"])
    if "theta_optimizer" not in state:
        raise CheckpointError(f"{path}: no inner-loop optimizer state (a checkpoint from before commit e096233's "
                              "persistent θ̃ optimizer); start the run again in a new directory")
    ms.theta_optimizer.load_state_dict(state["theta_optimizer"])
    ms.mu_optimizer.load_state_dict(state["mu_optimizer"])
    ms.history.load_state_dicts(ms.mu, state["history"])
    ms.starts = dict(state["starts"])
    ms.tasks_done = int(state["tasks_done"])
    ms.reptile.load_state_dict(state["reptile"])


def load_meta_theta(path, policy) -> dict:
    """Load θ of a meta-training checkpoint into ``policy.theta``; returns the sidecar. The
    checkpoint must have been made with ``policy``'s perception (and the same frozen encoder)."""
    state, meta = load_checkpoint(path, {"kind": "meta_train", **perception_record(policy.perception)})
    load_state(policy.theta, state["meta_theta"], "θ (the sub-policies, and with pixels the encoder)", path)
    return meta


# --------------------------------------------------------------------------- the loop


def meta_train(config: MetaTrainConfig, out: str | Path | None = None, *, stop_after: int | None = None,
               progress: bool = True) -> MetaLearnerState:
    """Run Algorithm 1 for ``config.num_tasks`` tasks.

    With ``out`` the run is logged to ``out/meta_train.jsonl``, checkpointed every
    ``config.checkpoint_every_tasks`` tasks (and at the end) and resumed from its last checkpoint if
    the directory already holds one. ``stop_after`` ends the call after that many tasks in total
    (an interruption on purpose, for tests and notebooks). Returns the final state (θ is
    ``state.meta_theta``; ``RunDir(out).latest("meta_train")`` names the last checkpoint).
    """
    setup_torch()
    ms = init_meta_learner(config)  # Algorithm 1, lines 1-2
    run = RunDir(out) if out is not None else None
    if run is not None:
        run.init("meta_train", config)
        latest = run.latest("meta_train")
        if latest is not None:
            restore_meta_learner(ms, latest)
        run.truncate_log("meta_train", ms.tasks_done)
    end = config.num_tasks if stop_after is None else min(config.num_tasks, stop_after)
    bar = tqdm(range(ms.tasks_done, end), desc="meta-train", disable=not progress, initial=ms.tasks_done,
               total=config.num_tasks, dynamic_ncols=True)
    recent = []
    t_start = time.perf_counter()
    for i in bar:  # Algorithm 1, line 3: while not converged
        record = run_task(ms, i)
        record["time/elapsed_s"] = time.perf_counter() - t_start
        recent = (recent + [record])[-20:]
        bar.set_postfix({
            "gen_steps": f"{np.mean([x['generator/steps'] for x in recent]):.1f}",
            "dist": f"{np.mean([x['generator/distance'] for x in recent]):.1f}",
            "r": f"{np.mean([x['learner/success_rate'] for x in recent]):.2f}",
            "R_G": f"{np.mean([x.get('reward/total', 0.0) for x in recent]):.2f}",
            "fps": f"{record['charts/fps']:.0f}",
        })
        if run is not None:
            run.log("meta_train", record)
            if ms.tasks_done % config.checkpoint_every_tasks == 0 or ms.tasks_done == end:
                save_meta_checkpoint(ms, run.checkpoint(f"meta_train_{ms.tasks_done:06d}"))
    return ms


def pretrain(config: MetaTrainConfig, run_dir, log=None) -> tuple[dict, dict]:
    """Algorithm 1 as a method's pre-training (``experiments.registry.Pretraining``): meta-trains
    into ``run_dir/pretrain/`` (its own per-task log ``meta_train.jsonl`` and checkpoints; ``log``
    is not used) and returns ``(θ state dict, summary)``: frames, tasks, and the success rate r
    and the generator's steps over the last fifth of the tasks."""
    out = Path(run_dir) / "pretrain"
    ms = meta_train(config, out=out, progress=False)
    recs = RunDir(out).read_log("meta_train")
    tail = recs[-max(1, len(recs) // 5):]
    summary = {"frames": sum(r.get("charts/frames", 0) for r in recs), "tasks": len(recs),
               "success_rate_final": float(np.mean([r["learner/success_rate"] for r in tail])) if tail else None,
               "generator_steps_final": float(np.mean([r["generator/steps"] for r in tail])) if tail else None}
    return ms.meta_theta.state_dict(), summary



# --------------------------------------------------------------------------- what a run did

FRONTIER = (0.2, 0.8)
"""A task is at the learner's frontier when its success rate r lies in this range (Figure 2's
"easiest task it cannot yet complete")."""


def _thirds(values) -> tuple[float, float]:
    v = np.asarray(values, dtype=float)
    k = max(1, len(v) // 3)
    return float(v[:k].mean()), float(v[-k:].mean())


def halves_at_distance(r, dist, distance: int) -> tuple[np.ndarray, np.ndarray]:
    """The r of the tasks ``distance`` actions away, in the first and in the second half of a run's
    tasks (``r`` and ``dist``: one value a task, in task order)."""
    r, dist = np.asarray(r, dtype=float), np.asarray(dist)
    half = len(r) // 2
    return r[:half][dist[:half] == distance], r[half:][dist[half:] == distance]


def meta_training_stats(records: list[dict]) -> dict:
    """What a meta-training log (``meta_train.jsonl``'s records, :func:`run_task`) says about the
    curriculum, the learner's episodes and Reptile:

    - ``frontier_share``: tasks with r in :data:`FRONTIER`; ``zero_share``: tasks with r = 0;
      ``mean_r``;
    - ``near_r_first_half`` / ``near_r_second_half``: the mean r of the tasks one action away
      (``generator/distance`` = 1) in the first and second half of the run, and ``near_r_gain``,
      the second less the first: whether the learner θ gives a task's fresh master gets better at
      the tasks it can do at all. The frontier and r = 0 shares are passed by a θ that never moves
      (θ held at θ_0, ``reptile_beta`` ≈ 0) on some seeds and so are no evidence that θ learns;
      ``near_r_gain`` told the two apart on all five seeds of the reference results
      (``docs/tuning.md``, "What a θ that never moves passes"). None where a half has no such task;
    - ``other_position_share``: targets at another position than the start;
    - ``turn_task_share``, ``turn_task_r`` and ``other_task_r`` (runs with ``generator_min_turn``
      or ``generator_turn_at_start`` only): the share of tasks whose walk followed the turn rules
      (:func:`task_turn_rules`), and the mean r of those and of the others;
    - ``distance_first_third`` / ``distance_last_third``: the proposed distance (actions) early and
      late, and ``distance_trend``: the least-squares slope of distance against the task index,
      per 100 tasks;
    - ``episode_length``: the learner's mean episode length (joint period) against
      ``mean_distance``, and ``reach_share``: tasks whose mean episode is at least as long as the
      task's distance (an episode shorter than the distance cannot reach the target);
    - Eq. 3's mean terms;
    - Reptile: ``cosine_previous`` (mean, 10th and 90th percentiles over outer steps) and the last
      outer step's ``drift``, ``random_walk_drift`` and ``drift_ratio`` (in θ's parameters);
      ``mix_drift`` and ``mix_drift_ratio``, the same in what the sub-policies do (their probe
      action mixes, ``theta/action_mix``, from the first task's to the last's, against the
      per-task changes added in quadrature), and ``move_ahead_last``, each sub-policy's
      P(MoveAhead) on the probe frames at the end;
    - the options: ``option_share_max``, the mean over tasks of the largest share of a task's
      master decisions one option took (``master/option_share``; 1/K for a master that never
      prefers one, 1 for one that always takes the same), and ``jsd_first`` / ``jsd_last``, the
      sub-policies' mean pairwise JSD on the probe frames (``theta/pairwise_jsd``, bits) after the
      first task and the last: a fall is the sub-policies growing alike.
    """
    if not records:
        raise ValueError("meta_training_stats: no records (an empty meta_train.jsonl?)")
    r = np.array([x["learner/success_rate"] for x in records], dtype=float)
    dist = np.array([x["generator/distance"] for x in records], dtype=float)
    length = np.array([x.get("learner/mean_length", 0.0) for x in records], dtype=float)
    idx = np.arange(len(records), dtype=float)
    out = {
        "tasks": len(records),
        "mean_r": float(r.mean()),
        "frontier_share": float(((r >= FRONTIER[0]) & (r <= FRONTIER[1])).mean()),
        "zero_share": float((r == 0).mean()),
        "mean_distance": float(dist.mean()),
        "distance_trend": float(np.polyfit(idx, dist, 1)[0] * 100) if len(records) > 1 else 0.0,
        "episode_length": float(length.mean()),
        "reach_share": float((length >= dist).mean()),
        "generator_steps": float(np.mean([x["generator/steps"] for x in records])),
    }
    out["distance_first_third"], out["distance_last_third"] = _thirds(dist)
    near = halves_at_distance(r, dist, 1)
    out["near_r_first_half"], out["near_r_second_half"] = (float(v.mean()) if len(v) else None for v in near)
    out["near_r_gain"] = (None if None in (out["near_r_first_half"], out["near_r_second_half"])
                          else out["near_r_second_half"] - out["near_r_first_half"])
    if {"generator/min_turn", "generator/turn_at_start"} & set(records[0]):
        turn = np.array([bool(x.get("generator/min_turn") or x.get("generator/turn_at_start")) for x in records])
        out["turn_task_share"] = float(turn.mean())
        out["turn_task_r"], out["other_task_r"] = (float(r[m].mean()) if m.any() else None for m in (turn, ~turn))
    same = [x["generator/same_position"] for x in records if "generator/same_position" in x]
    if same:
        out["other_position_share"] = float(1 - np.mean(same))
    for term in ("success_term", "step_term", "diversity_term", "total"):
        vals = [x[f"reward/{term}"] for x in records if f"reward/{term}" in x]
        if vals:
            out[f"reward_{term}"] = float(np.mean(vals))
    cos = [x["reptile/cosine_previous"] for x in records if "reptile/cosine_previous" in x]
    if cos:
        out["cosine_previous"] = float(np.mean(cos))
        out["cosine_previous_p10"], out["cosine_previous_p90"] = (float(v) for v in np.percentile(cos, [10, 90]))
    mixes = [np.asarray(x["theta/action_mix"], dtype=float) for x in records if "theta/action_mix" in x]
    if len(mixes) > 2:
        steps = np.diff(np.stack(mixes), axis=0)
        walk = float(np.sqrt((steps ** 2).sum()))
        out["mix_drift"] = float(np.linalg.norm(mixes[-1] - mixes[0]))
        out["mix_drift_ratio"] = out["mix_drift"] / walk if walk > 0 else 0.0
        out["move_ahead_last"] = [round(float(p), 3) for p in mixes[-1][:, 0]]
    shares = [max(x["master/option_share"]) for x in records if x.get("master/option_share")]
    if shares:
        out["option_share_max"] = float(np.mean(shares))
    jsd = [x["theta/pairwise_jsd"] for x in records if "theta/pairwise_jsd" in x]
    if jsd:
        out["jsd_first"], out["jsd_last"] = float(jsd[0]), float(jsd[-1])
    outer = [x for x in records if "reptile/drift" in x]
    if outer:
        for k in ("drift", "random_walk_drift", "drift_ratio"):
            out[k] = float(outer[-1][f"reptile/{k}"])
    return out
