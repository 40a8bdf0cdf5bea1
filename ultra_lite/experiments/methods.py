"""The job function of ``ultra-lite reproduce``: one (method, seed, profile) from pre-training to
the test table.

:func:`run_method` (the runner's ``job_fn``) runs three phases, each resumable in ``run_dir``:

1. **pre-train** on the meta-training scenes, per the method's ``pretrain``
   (``experiments.registry``), with the profile's frame budget; θ is saved as
   ``checkpoints/pretrain_final.pt`` (Algorithm 1 keeps its own log and checkpoints in
   ``run_dir/pretrain/``).
2. **meta-test** (:func:`meta_test`, i.e. ``algos.transfer.train_master``, the same loop as
   ``ultra-lite transfer``): a new master with the word vector as goal, trained by A2C
   on the 20 training scenes (``frozen``: θ fixed; ``finetune``/``scratch``: everything), for
   ``transfer_updates`` updates; validation on the fixed validation episodes every ``val_every``
   updates keeps the best master (by SPL); Figure 3's curve is the reward averaged over
   ``curve_tasks`` fixed evaluation tasks (the first validation episodes, evenly spaced),
   ``curve_points`` times. Checkpointed at every validation (``checkpoints/transfer_*.pt``).
3. **test** (``algos.transfer.evaluate``): the selected policy on the fixed test episodes
   (``test.json``: every episode's record and the summary).

Every method gets the same perception (``Profile.perception``: the frozen pretrained encoder's
features by default; the perception ablation's rows, ``MethodSpec.perception = "pixels"``, learn
from RGB) and network sizes, frame budgets, episodes and hyperparameters; ``job_config`` writes
all of it into the result (and ``run_dir/config.json``), with a ``fairness`` record of what each
method trains at meta-test and at which learning rates.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from dataclasses import asdict
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch

from ultra_lite.agents.policies import make_policy as build_policy
from ultra_lite.agents.policies import policy_spec_for
from ultra_lite.algos.a2c import A2CConfig
from ultra_lite.algos.baselines import NoMetaConfig, RandomPolicy
from ultra_lite.algos.transfer import (
    TransferConfig,
    curve_reward,
    curve_updates,
    evaluate,
    fixed_subset,
    train_master,
)
from ultra_lite.algos.ultra import MetaTrainConfig
from ultra_lite.configs import check_config, default_of, override
from ultra_lite.envs.metrics import summarize, summarize_by
from ultra_lite.envs.scene_cache import word_vectors
from ultra_lite.envs.tasks import EVAL_MAX_STEPS, TRAIN_MAX_STEPS, load_episodes
from ultra_lite.experiments.profiles import Profile, get_profile
from ultra_lite.experiments.registry import DEFAULT_K, MethodSpec, get_method, meta_test_trains
from ultra_lite.provenance import atomic_write_json, setup_torch
from ultra_lite.records import TEST
from ultra_lite.records import job_config as recorded_job_config
from ultra_lite.runs import (
    STREAM_EVAL,
    STREAM_TRANSFER,
    RunDir,
    config_hash,
    load_checkpoint,
    perception_record,
    save_checkpoint,
    seeded,
)

FAIRNESS = (
    "Every method: the same perception (the frozen pretrained encoder's features; the perception ablation's "
    "rows, and a pixels profile, learn the same conv encoder from RGB) and network sizes (hierarchical K = 7 "
    "unless the K sweep; the flat LSTM ablation about the same size), the same pre-training budget in learner "
    "frames on the meta-training scenes (methods that pre-train), the same meta-testing budget (updates x T x B "
    "frames) on the training scenes with the same A2C settings and learning rates (a new master at master_lr; "
    "theta, where meta-testing trains it, at shared_lr: see meta_test_trains), the same validation episodes and "
    "schedule for checkpoint selection, and the same fixed test episodes."
)
TUNING = (
    "Equal tuning effort: none per method. Every method uses one shared set of hyperparameters (the learner's "
    "defaults: SAVN's A3C settings, Algorithm 1's W, J, beta, k, lambda, eta as documented in algos/ultra.py; DIAYN "
    "and ICM settings from their papers, DIAYN's first-order MAML step from Finn et al. 2017's RL experiments: "
    "one inner SGD step of 0.1); nothing was tuned on validation for any method."
)


# --------------------------------------------------------------------------- settings


def job_profile(spec: MethodSpec, prof: Profile) -> Profile:
    """``prof`` as ``spec`` runs it: the same budgets, with the row's own perception when it has
    one (the perception ablation's pixel rows)."""
    if spec.perception is None or spec.perception == prof.perception:
        return prof
    return dataclasses.replace(prof, perception=spec.perception)


def _pretrain_common(prof: Profile, seed: int, K: int, a2c: A2CConfig) -> dict:
    """The profile's share of a pre-training config; ``a2c``: the config class's own A2C settings
    (the generator rows' Done prior) with the profile's rollout length."""
    return dict(seed=seed, updates=prof.pretrain_updates, num_envs=prof.num_envs, image_size=prof.image_size,
                perception=prof.perception, num_options=K, checkpoint_every_updates=prof.checkpoint_every_updates,
                a2c=dataclasses.replace(a2c, rollout_steps=prof.rollout_steps))


def _job_K(spec: MethodSpec) -> int:
    """K of the job's networks (the flat and random rows record the default, which they do not use)."""
    return spec.K if spec.K is not None else DEFAULT_K


def networks_K(spec: MethodSpec, prof: Profile, overrides: dict | None = None) -> int | None:
    """K of the job's hierarchical networks as its pre-training config has it (an override of
    ``SECTION.num_options`` included); ``spec.K`` (None for the flat and random rows) otherwise."""
    if spec.K is None:
        return None
    pre = _configs(spec, prof, 0, overrides)[0]
    return pre.num_options if pre is not None and hasattr(pre, "num_options") else spec.K


def ultra_config(spec: MethodSpec, prof: Profile, seed: int) -> MetaTrainConfig:
    """Algorithm 1's settings for a method that pre-trains with it (ULTRA, its ablations, the K sweep)."""
    prof = job_profile(spec, prof)
    per_task = prof.warmup_updates + prof.joint_updates
    return MetaTrainConfig(
        seed=seed, num_tasks=prof.ultra_tasks, num_envs=prof.num_envs, image_size=prof.image_size,
        perception=prof.perception, policy=spec.ultra_policy, num_options=_job_K(spec),
        warmup_updates=prof.warmup_updates, joint_updates=prof.joint_updates, generator=spec.ultra_generator,
        checkpoint_every_tasks=max(1, prof.checkpoint_every_updates // per_task),
        a2c=A2CConfig(rollout_steps=prof.rollout_steps))


# --------------------------------------------------------------------------- overrides (--set)


def override_sections(spec: MethodSpec) -> dict[str, tuple[str, ...]]:
    """The ``--set`` sections of ``spec``'s job -> the configs they change: its pre-training's
    (``registry.Pretraining.section``: ``ultra``, ``no_meta``, ``diayn``, ...), ``transfer``
    (meta-testing's ``TransferConfig``) and ``a2c`` (the ``A2CConfig`` of every phase)."""
    out = {}
    if spec.pretraining is not None:
        out[spec.pretraining.section] = ("pretrain",)
    out["transfer"] = ("transfer",)
    out["a2c"] = ("pretrain", "transfer") if spec.pretraining is not None else ("transfer",)
    return out


def _apply_overrides(spec: MethodSpec, pre, tr, overrides: dict | None):
    """``(pre, tr)`` with ``overrides`` (``{"ultra.reptile_beta": 1.0, ...}``) applied, and the
    typed values; an override ``spec``'s job has no section for is a ``ValueError``."""
    typed = {}
    sections = override_sections(spec)
    for path, value in (overrides or {}).items():
        section, _, rest = path.partition(".")
        if section not in sections:
            raise ValueError(f"--set {path}={value}: method {spec.key} has no section {section!r}; its sections: "
                             + ", ".join(sections))
        field = rest if section != "a2c" else f"a2c.{rest}"
        for target in sections[section]:
            if target == "pretrain":
                pre, typed[path] = override(pre, field, value, path)
            else:
                tr, typed[path] = override(tr, field, value, path)
    return pre, tr, typed


def _configs(spec: MethodSpec, prof: Profile, seed: int, overrides: dict | None):
    """``(pre-training config or None, meta-testing config, typed overrides)`` of a job."""
    prof = job_profile(spec, prof)
    pre, tr, typed = _apply_overrides(spec, _base_pretrain_config(spec, prof, seed),
                                      _base_transfer_config(spec, prof, seed), overrides)
    if pre is not None:
        check_config(pre)  # Algorithm 1's config checks its ranges here (the others when built)
    return pre, tr, typed


def resolve_overrides(spec: MethodSpec, prof: Profile, overrides: dict | None, seed: int = 0) -> dict:
    """``overrides`` (texts from ``--set``, or values read back from a ``config.json``) checked
    against ``spec``'s configs and typed: ``{"ultra.reptile_beta": 1.0}``. Raises ``ValueError``
    naming the field and the value (an unknown section or field, a value of the wrong type)."""
    pre, tr, typed = _configs(spec, prof, seed, overrides)
    _check_meta_test_fits(spec, pre, tr)  # before any run directory is made
    return dict(sorted(typed.items()))


def overrides_for(spec: MethodSpec, overrides: dict | None) -> dict:
    """The overrides of a sweep that apply to ``spec``'s job (those of its sections)."""
    sections = override_sections(spec)
    return {k: v for k, v in (overrides or {}).items() if k.partition(".")[0] in sections}


def overrides_tag(overrides: dict | None) -> str:
    """A short tag of ``overrides`` for default directory names (``""`` without overrides)."""
    if not overrides:
        return ""
    return "set-" + hashlib.sha256(json.dumps(overrides, sort_keys=True).encode()).hexdigest()[:8]


def sweep_overrides(keys, prof: Profile, overrides: dict | None) -> dict[str, dict]:
    """Method key -> its jobs' typed overrides (:func:`overrides_for`, :func:`resolve_overrides`),
    for a sweep over ``keys``. An override no method of the sweep has a section for, or one a
    method rejects, is a ``ValueError`` naming the field and the value."""
    overrides = dict(overrides or {})
    out = {k: resolve_overrides(get_method(k), prof, overrides_for(get_method(k), overrides)) for k in keys}
    unused = sorted(k for k in overrides if not any(k in o for o in out.values()))
    if unused:
        raise ValueError(f"--set {unused[0]}={overrides[unused[0]]}: no method of this sweep has a section "
                         f"{unused[0].partition('.')[0]!r} (methods: {', '.join(keys)})")
    return out


def job_encoder(spec: MethodSpec, prof: Profile) -> str | None:
    """Fingerprint of the frozen encoder ``spec``'s job reads (``runs.perception_record``: the
    committed one or ``$ULTRA_LITE_ENCODER``; None for a pixels row): part of a sweep job's
    identity (``runner.Job.encoder``)."""
    return perception_record(job_profile(spec, prof).perception)["encoder_fingerprint"]


def check_sweep_overrides(out_dir, jobs, fingerprint: str) -> None:
    """Refuse (``ValueError``, before any work) a sweep into ``out_dir`` whose finished or
    half-finished jobs, made by this code (``fingerprint``), were made with other ``--set``
    overrides than this sweep's: they would be taken as this sweep's results, or resumed."""
    from ultra_lite.experiments.runner import _read_result, result_path

    for job in jobs:
        want = dict(job.overrides)
        res, cfg = result_path(out_dir, job), Path(out_dir) / "runs" / job.key / "config.json"
        found = []
        if res.is_file():
            body = _read_result(res)
            if body.get("fingerprint") == fingerprint:
                found.append((res, body.get("overrides") or {}))
        if cfg.is_file():
            body = RunDir(cfg.parent).read_config()
            job_body = body.get("job") if isinstance(body, dict) else None
            if not isinstance(job_body, dict):
                raise ValueError(f"{cfg}: its 'job' entry is {job_body!r}, not a job's settings (a hand-edited "
                                 "file?); move that run directory away to rerun the job")
            if body.get("fingerprint") == fingerprint:
                found.append((cfg, job_body.get("overrides") or {}))
        for path, had in found:
            if had != want:
                raise ValueError(f"{path}: job {job.key} was made with overrides {had or 'none'}, this sweep has "
                                 f"{want or 'none'}; use another --out (the default directory names the "
                                 "overrides), or the same --set")


# --------------------------------------------------------------------------- configs of a job


def _base_pretrain_config(spec: MethodSpec, prof: Profile, seed: int):
    pre = spec.pretraining
    if pre is None:
        return None
    cfg = _profile_pretrain_config(spec, prof, seed)
    return dataclasses.replace(cfg, **_settings_for(spec, prof)) if spec.settings else cfg


PER_TASK = ("warmup_updates", "joint_updates")
"""Settings of a row that a profile may set too (``Profile.warmup_updates``, ``joint_updates``)."""


def _settings_for(spec: MethodSpec, prof: Profile) -> dict:
    """``spec.settings``, less its W and J where the profile sets its own (the smoke profile's
    W = J = 1): a row's W and J replace Algorithm 1's defaults, not a profile's budget per task,
    so the job's frames stay the profile's."""
    out = dict(spec.settings)
    if any(getattr(prof, f) != default_of(MetaTrainConfig, f) for f in PER_TASK):
        for f in PER_TASK:
            out.pop(f, None)
    return out


def _profile_pretrain_config(spec: MethodSpec, prof: Profile, seed: int):
    pre = spec.pretraining
    if pre.kind == "ultra":
        return ultra_config(spec, prof, seed)
    cls = pre.config_class()
    common = _pretrain_common(prof, seed, _job_K(spec), default_of(cls, "a2c"))
    if issubclass(cls, NoMetaConfig):
        return cls(**common, updates_per_task=prof.warmup_updates + prof.joint_updates)
    return cls(**common)


def pretrain_config(spec: MethodSpec, prof: Profile, seed: int, overrides: dict | None = None):
    """The pre-training settings of ``spec`` (None for methods that do not pre-train): the
    profile's budgets over the config of its pre-training (``registry.PRETRAININGS``), then the
    job's ``overrides``."""
    return _configs(spec, prof, seed, overrides)[0]


def _base_transfer_config(spec: MethodSpec, prof: Profile, seed: int) -> TransferConfig:
    return TransferConfig(
        seed=seed, scenes="train", num_envs=prof.num_envs, updates=prof.transfer_updates,
        freeze_shared=spec.meta_testing.freeze_shared, eval_every=prof.val_every, val_episodes=prof.val_episodes,
        select_metric="spl_all", eval_envs=prof.eval_envs, image_size=prof.image_size, perception=prof.perception,
        curve_points=prof.curve_points, curve_tasks=prof.curve_tasks, a2c=A2CConfig(rollout_steps=prof.rollout_steps))


def transfer_config(spec: MethodSpec, prof: Profile, seed: int, overrides: dict | None = None) -> TransferConfig:
    """Meta-testing's settings (``algos.transfer.train_master``), the same for every method but
    whether θ is frozen (``spec.meta_testing``: frozen for ULTRA and its kin, else trained at
    ``shared_lr``, the same for every method that trains θ), then the job's ``overrides``."""
    return _configs(spec, prof, seed, overrides)[1]


def transfer_settings(spec: MethodSpec, prof: Profile, seed: int, overrides: dict | None = None) -> dict:
    """What the job's config records of meta-testing."""
    return {"frames": prof.transfer_frames, "max_episode_steps": TRAIN_MAX_STEPS, "eval_max_steps": EVAL_MAX_STEPS,
            **asdict(transfer_config(spec, prof, seed, overrides))}


class JobConfigs(NamedTuple):
    pretrain: object
    """The pre-training config (``MetaTrainConfig`` for Algorithm 1, the baselines' own), or None."""
    transfer: TransferConfig
    """Meta-testing's config (``algos.transfer.train_master``)."""


def job_configs(method: str = "ultra", profile: str = "quick", seed: int = 0,
                overrides: dict | None = None) -> JobConfigs:
    """The configs of one job of the sweep, what ``ultra-lite train METHOD --profile P --seed S``
    runs: ``job_configs("ultra", "smoke").pretrain`` is Algorithm 1's smoke config;
    ``overrides`` as ``--set`` gives them (``{"ultra.reptile_beta": "1.0"}``)."""
    spec = get_method(method)
    prof = job_profile(spec, get_profile(profile))
    return JobConfigs(pretrain_config(spec, prof, seed, overrides), transfer_config(spec, prof, seed, overrides))


def job_overrides(run_dir) -> dict:
    """The ``--set`` overrides a job's run directory was made with (``config.json``; {} without)."""
    return dict(recorded_job_config(run_dir).get("overrides") or {})


PROFILE_RENAMES = {"checkpoint_every": "checkpoint_every_updates"}
"""Profile fields renamed since results were recorded (old name -> new; commit ef1d500: the unit in
the name). A run directory written under the old name still matches its profile."""


PROFILE_DROPPED = ("generator_max_steps",)
"""Fields that left the profiles since results were recorded: the generator's step cap is
Algorithm 1's setting (``MetaTrainConfig.generator_max_steps``, recorded in each job's pre-training
config), not a budget; its default changed from 30 to 16 at commit 8bec129."""


def renamed_profile_fields(recorded: dict) -> dict:
    """A recorded profile with its fields under today's names (:data:`PROFILE_RENAMES`), without
    the fields that left the profiles (:data:`PROFILE_DROPPED`)."""
    out = dict(recorded)
    for old, new in PROFILE_RENAMES.items():
        if old in out and new not in out:
            out[new] = out.pop(old)
    for gone in PROFILE_DROPPED:
        out.pop(gone, None)
    return out


def budget_fields(profile: dict) -> dict:
    """A profile's fields as budgets: W and J (Algorithm 1's split of a task's updates, whose
    defaults changed from 4 + 12 to 12 + 4 at commit 5f16974) count as their sum, the updates a
    task (:data:`PER_TASK`), so a job recorded under the old split still reads as its profile."""
    out = dict(profile)
    if all(f in out for f in PER_TASK):
        out["updates_per_task"] = sum(out.pop(f) for f in PER_TASK)
    return out


def job_of(run_dir) -> tuple[MethodSpec, Profile, int]:
    """``(spec, profile, seed)`` of a job's run directory, from its ``config.json``. A directory
    whose recorded budgets are not the profile table's any more is refused, naming the fields."""
    cfg = recorded_job_config(run_dir)
    method, profile = cfg.get("method"), cfg.get("profile")
    missing = [k for k, ok in (("method.key", isinstance(method, dict) and "key" in method),
                               ("profile.name", isinstance(profile, dict) and "name" in profile),
                               ("seed", isinstance(cfg.get("seed"), int))) if not ok]
    if missing:
        raise ValueError(f"{run_dir}: config.json's job settings lack {missing}; not a run directory this code reads")
    spec, name, seed = get_method(method["key"]), profile["name"], cfg["seed"]
    prof = job_profile(spec, get_profile(name))
    now, then = budget_fields(prof.as_dict()), budget_fields(renamed_profile_fields(cfg["profile"]))
    diff = sorted(k for k in set(now) | set(then) if now.get(k) != then.get(k))
    if diff:
        raise ValueError(f"{run_dir}: made with other {name!r} budgets than the profile table's now (differs in "
                         f"{diff}); this code cannot continue or score it as that profile")
    return spec, prof, seed


def split_protocol(prof: Profile, seed: int, split: str) -> tuple[list, int]:
    """``(episodes, sampling seed)`` a job scores ``split`` with: ``val`` as meta-testing's
    checkpoint selection (``algos.transfer.train_master``: the profile's ``val_episodes`` subset,
    the job's seed), ``test`` as phase 3 (the profile's ``test_episodes`` subset, a seed drawn
    from the job's test stream)."""
    if split == "val":
        return fixed_subset(load_episodes("val"), prof.val_episodes), seed
    if split == "test":
        return fixed_subset(load_episodes("test"), prof.test_episodes), int(seeded(seed, STREAM_EVAL, 1)[0].integers(2**31))
    raise ValueError(f"split={split!r}: expected 'val' or 'test'")


def architecture(spec: MethodSpec, prof: Profile, overrides: dict | None = None) -> dict:
    """The meta-testing policy's kind and parameter counts (θ: encoder + sub-policies, or the flat
    policy's trunk; φ: the master, or the flat policy's goal embedding)."""
    if spec.policy == "random":
        return {"policy": "random", "parameters": 0}
    prof = job_profile(spec, prof)
    pol = make_policy(spec, prof, torch.Generator().manual_seed(0), overrides)

    def count(ps):
        return int(sum(p.numel() for p in ps))

    return {"policy": type(pol).__name__, "image_size": prof.image_size, "K": networks_K(spec, prof, overrides),
            "perception": pol.perception,
            "theta_parameters": count(pol.shared_parameters()), "phi_parameters": count(pol.master_parameters()),
            "encoder_parameters": count(pol.theta["encoder"].parameters())}


def fairness_record(spec: MethodSpec, prof: Profile, seed: int, overrides: dict | None = None) -> dict:
    """The job's fairness entry: the shared rules (:data:`FAIRNESS`), what meta-testing trains
    (``registry.meta_test_trains``) at which Adam step sizes, and the job's frame budgets."""
    prof = job_profile(spec, prof)
    cfg = transfer_config(spec, prof, seed, overrides)
    trains = meta_test_trains(spec)
    lr = {"master": cfg.master_lr, "theta": cfg.shared_lr}
    return {"statement": FAIRNESS, "meta_test_trains": trains,
            "meta_test_lr": {k: lr[k] for k in trains},
            "pretrain_frames": 0 if spec.pretrain == "none" else prof.pretrain_frames,
            "meta_test_frames": 0 if spec.transfer == "none" else prof.transfer_frames,
            "perception": prof.perception}


def job_config(spec: MethodSpec, prof: Profile, seed: int, overrides: dict | None = None) -> dict:
    """Everything that defines a job (written to ``run_dir/config.json`` and the result); with
    ``--set`` overrides (typed, :func:`resolve_overrides`) also those, which then are part of the
    job's identity (a run directory made with other overrides is not resumed)."""
    prof = job_profile(spec, prof)
    overrides = resolve_overrides(spec, prof, overrides, seed)
    pre = pretrain_config(spec, prof, seed, overrides)
    out = {"method": spec.as_dict(), "K": networks_K(spec, prof, overrides), "seed": seed, "profile": prof.as_dict(),
           "perception": perception_record(prof.perception), "architecture": architecture(spec, prof, overrides),
           "pretrain": None if pre is None else {"kind": spec.pretrain, "settings": asdict(pre)},
           "transfer": {"mode": spec.transfer, **transfer_settings(spec, prof, seed, overrides)},
           "fairness": fairness_record(spec, prof, seed, overrides), "tuning": TUNING}
    if overrides:
        out["overrides"] = overrides
    return out


def _check_meta_test_fits(spec: MethodSpec, pre, tr) -> None:
    """``ValueError`` when meta-testing's perception or image size contradicts the pre-training's
    networks (θ would not fit the meta-testing policy)."""
    if pre is None:
        return
    for name in ("perception", "image_size"):
        if hasattr(pre, name) and getattr(pre, name) != getattr(tr, name):
            section = spec.pretraining.section
            raise ValueError(f"--set: meta-testing's {name} is {getattr(tr, name)!r} but the pre-training's "
                             f"networks ({section}.{name}) have {getattr(pre, name)!r}; θ would not fit. Set "
                             f"both ({section}.{name} and transfer.{name}) or neither")


HANDWRITTEN_POLICIES = {"handwritten": ("handwritten", {}), "handwritten_blind": ("handwritten", {"reads_walls": False})}
"""``MethodSpec.policy`` of the hand-written rows -> (the policy kind of ``agents.policies``, the
constructor arguments that row sets)."""


def meta_test_policy_spec(spec: MethodSpec, prof: Profile, overrides: dict | None = None) -> dict:
    """The spec (``agents.policies``) of ``spec``'s meta-testing policy (word-vector goal), built
    from the job's own pre-training config, overrides included: its K, N, Done prior, sub-policy
    gain, perception and image size (Algorithm 1's defaults where a pre-training does not set
    them; the profile's without pre-training), so that the θ it pre-trained fits. Meta-testing
    settings that contradict the pre-training's networks (another perception or image size) are
    a ``ValueError`` naming both, before anything runs. The hand-written skills' rows get the same
    master and N over their scripted θ (``agents.skills.HandwrittenSkillsPolicy``; the blind row's
    with ``reads_walls=False``)."""
    prof = job_profile(spec, prof)
    dim = word_vectors()[0].shape[1]
    pre, tr, _ = _configs(spec, prof, 0, overrides)
    _check_meta_test_fits(spec, pre, tr)
    s, perception = tr.image_size, tr.perception
    if spec.policy == "flat":
        return policy_spec_for("flat", goal="vector", goal_dim=dim, height=s, width=s, perception=perception)

    def setting(name):
        return getattr(pre, name) if hasattr(pre, name) else default_of(MetaTrainConfig, name)

    K = pre.num_options if hasattr(pre, "num_options") else _job_K(spec)
    # The hand-written skills' policy (agents.skills) is the same master over scripted θ: the same K, N
    # and Done prior as the hierarchical rows.
    kind, extra = HANDWRITTEN_POLICIES.get(spec.policy, ("hierarchical", {}))
    return policy_spec_for(kind, num_options=K, option_len=setting("option_len"), goal="vector",
                           goal_dim=dim, height=s, width=s, done_prior=setting("done_prior"),
                           sub_init_gain=setting("sub_init_gain"), perception=perception, **extra)


def make_policy(spec: MethodSpec, prof: Profile, generator: torch.Generator, overrides: dict | None = None):
    """The meta-testing policy of ``spec`` (word-vector goal), freshly initialised."""
    if spec.policy == "random":
        return RandomPolicy()
    return build_policy(meta_test_policy_spec(spec, prof, overrides), generator)


# --------------------------------------------------------------------------- phases


def pretrain_phase(spec: MethodSpec, prof: Profile, seed: int, run_dir: Path,
                   overrides: dict | None = None) -> tuple[dict | None, dict]:
    """Phase 1 (module docstring): ``(θ state dict or None, summary)``; skipped when done. Every
    method's pre-training runs through its registry entry's one signature
    (``registry.Pretraining``: ``pretrain(config, run_dir, log)``)."""
    cfg = pretrain_config(spec, prof, seed, overrides)
    if cfg is None:
        return None, {}
    run = RunDir(run_dir)
    final = run.checkpoint("pretrain_final")
    expect = {"kind": "pretrain", **perception_record(cfg.perception), "config_hash": config_hash(cfg)}
    if final.with_suffix(".json").is_file():
        state, meta = load_checkpoint(final, expect)
        return state["theta"], meta["summary"]
    t0 = time.perf_counter()
    theta, summary = spec.pretraining.function()(cfg, run_dir, run.logger("pretrain"))
    summary["wall_s"] = round(time.perf_counter() - t0, 2)
    save_checkpoint(final, {"theta": theta}, {**expect, "summary": summary})
    return theta, summary


def meta_test(policy, spec: MethodSpec, prof: Profile, seed: int, run_dir: Path | None,
              overrides: dict | None = None) -> dict:
    """Phase 2 (module docstring): ``algos.transfer.train_master`` with :func:`transfer_config`.
    Trains ``policy`` in place, leaves the best validation state loaded, and returns the curve,
    the validation history and the frames used."""
    cfg = transfer_config(spec, prof, seed, overrides)
    if not spec.meta_testing.trains_at_all:  # Random: nothing learns; its curve is flat by construction
        at = curve_updates(cfg)
        r = curve_reward(policy, cfg)
        return {"curve": {"iterations": at, "reward": [r] * len(at), "frames": [0] * len(at)},
                "validation": [], "frames": 0, "best_update": 0}
    res = train_master(policy, cfg, run_dir, progress=False)
    val = [{"update": h["updates"], **{k[4:]: v for k, v in h.items() if k.startswith("val/")}} for h in res["history"]]
    train = [h["train/success_rate"] for h in res["history"] if h["train/episodes"]]
    return {"curve": res["curve"], "validation": val, "frames": prof.transfer_frames,
            "best_update": res["best"]["updates"], "train_success_rate": float(np.mean(train)) if train else None}


def score_on_test(policy, prof: Profile, seed: int, cfg: TransferConfig | None = None) -> list[dict]:
    """Phase 3: the profile's fixed test episodes, actions drawn from the job's test stream, on
    meta-testing's evaluation envs (``cfg``: the job's ``TransferConfig``; the profile's without)."""
    test_eps, test_seed = split_protocol(prof, seed, "test")
    envs, size = (prof.eval_envs, prof.image_size) if cfg is None else (cfg.eval_envs, cfg.image_size)
    return evaluate(policy, test_eps, num_envs=envs, seed=test_seed, image_size=size, trace=False)["records"]


# --------------------------------------------------------------------------- the job


def run_method(method_key: str, seed: int, profile: str, run_dir, stop_after: str = "test",
               overrides: dict | None = None) -> dict:
    """The runner's ``job_fn`` and ``ultra-lite train``: pre-train -> meta-test -> test, resumable
    (module docstring). ``stop_after="pretrain"`` ends after phase 1 (``train --no-transfer``) and
    returns ``{"method", "K", "config", "pretrain"}``. ``overrides``: ``--set`` settings
    (``{"ultra.reptile_beta": 1.0}``), recorded in the config and the result."""
    if stop_after not in ("pretrain", "test"):
        raise ValueError(f"stop_after={stop_after!r}: expected 'pretrain' or 'test'")
    spec = get_method(method_key)
    prof = job_profile(spec, get_profile(profile))
    overrides = resolve_overrides(spec, prof, overrides, seed)
    setup_torch(1)
    run_dir = Path(run_dir)
    config = job_config(spec, prof, seed, overrides)
    RunDir(run_dir).init("job", config)
    t0 = time.perf_counter()
    test_file = run_dir / TEST
    if test_file.is_file():
        saved = json.loads(test_file.read_text())
        return saved["result"]

    theta, pre_summary = pretrain_phase(spec, prof, seed, run_dir, overrides)
    extra = {"overrides": overrides} if overrides else {}
    if stop_after == "pretrain":
        return {"method": spec.name, "K": config["K"], "config": config, "pretrain": pre_summary, **extra}
    t_pre = time.perf_counter() - t0
    _, gen = seeded(seed, STREAM_TRANSFER)
    policy = make_policy(spec, prof, gen, overrides)
    if theta is not None:
        policy.theta.load_state_dict(theta)
    transfer = meta_test(policy, spec, prof, seed, run_dir, overrides)
    t_tr = time.perf_counter() - t0 - t_pre
    records = score_on_test(policy, prof, seed, transfer_config(spec, prof, seed, overrides))
    metrics = summarize(records)
    result = {
        "method": spec.name, "K": config["K"], "metrics": metrics, "per_category": summarize_by(records, "category"),
        "curve": transfer["curve"], "config": config,
        "pretrain": pre_summary,
        "transfer": {k: v for k, v in transfer.items() if k != "curve"},
        "phase_wall_s": {"pretrain": round(t_pre, 2), "transfer": round(t_tr, 2),
                         "test": round(time.perf_counter() - t0 - t_pre - t_tr, 2)},
        **extra,
    }
    atomic_write_json(test_file, {"records": records, "result": result})
    return result
