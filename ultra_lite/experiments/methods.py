"""The job function of ``ultra-lite reproduce``: one (method, seed, profile) from pre-training to
the test table.

:func:`run_method` (the runner's ``job_fn``) runs three phases, each resumable in ``run_dir``:

1. **pre-train** on the meta-training scenes, per the method's ``pretrain``
   (``experiments.registry``), with the profile's frame budget; θ is saved as
   ``checkpoints/pretrain_final.pt`` (Algorithm 1 keeps its own log and checkpoints in
   ``run_dir/pretrain/``).
2. **meta-test** (:func:`meta_test`): a new master with the word vector as goal, trained by A2C
   on the 20 training scenes (``frozen``: θ fixed; ``finetune``/``scratch``: everything), for
   ``transfer_updates`` updates; validation on the fixed validation episodes every ``val_every``
   updates keeps the best master (by SPL); Figure 3's curve is the reward averaged over
   ``curve_tasks`` fixed evaluation tasks (the first validation episodes, evenly spaced),
   ``curve_points`` times. Checkpointed at every validation (``checkpoints/transfer_*.pt``).
3. **test** (:func:`evaluate_episodes`): the selected policy on the fixed test episodes
   (``test.json``: every episode's record and the summary).

Every method gets the same encoder and network sizes, frame budgets, episodes and
hyperparameters; ``job_config`` writes all of it into the result (and ``run_dir/config.json``).
"""

from __future__ import annotations

import copy
import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch

from ultra_lite.agents import FlatLSTMPolicy, HierarchicalPolicy
from ultra_lite.algos.a2c import A2CConfig, Episodes, Runner, collect_rollout
from ultra_lite.algos.baselines import (
    CurriculumConfig,
    NoMetaConfig,
    PretrainConfig,
    RandomPolicy,
    a2c_update,
    pretrain_image_goal,
    pretrain_no_meta,
)
from ultra_lite.algos.diayn import DIAYNConfig, pretrain_diayn
from ultra_lite.algos.icm import ICMConfig, pretrain_icm
from ultra_lite.algos.ultra import meta_train
from ultra_lite.envs.batched import BatchedObjectGoalEnv
from ultra_lite.envs.metrics import summarize, summarize_by
from ultra_lite.envs.runtime import word_vectors
from ultra_lite.envs.tasks import EVAL_MAX_STEPS, TRAIN_MAX_STEPS, load_episodes
from ultra_lite.experiments.profiles import Profile, get_profile
from ultra_lite.experiments.registry import MethodSpec, get_method
from ultra_lite.provenance import atomic_write_json, setup_torch
from ultra_lite.runs import (
    STREAM_EVAL,
    STREAM_TRANSFER,
    MetaTrainConfig,
    RunDir,
    config_hash,
    load_checkpoint,
    save_checkpoint,
    seeded,
)

FAIRNESS = (
    "Every method: the same conv encoder and network sizes (hierarchical K = 7 unless the K sweep; the flat "
    "LSTM ablation about the same size), the same pre-training budget in learner frames on the meta-training "
    "scenes (methods that pre-train), the same meta-testing budget (updates x T x B frames) on the training "
    "scenes with the same A2C settings and learning rates, the same validation episodes and schedule for "
    "checkpoint selection, and the same fixed test episodes."
)
TUNING = (
    "Equal tuning effort: none per method. Every method uses one shared set of hyperparameters (the learner's "
    "defaults: SAVN's A3C settings, Algorithm 1's W, J, beta, k, lambda, eta as documented in runs.py; DIAYN "
    "and ICM settings from their papers); nothing was tuned on validation for any method."
)


# --------------------------------------------------------------------------- settings


def _pretrain_common(prof: Profile, seed: int, K: int) -> dict:
    return dict(seed=seed, updates=prof.pretrain_updates, num_envs=prof.num_envs, image_size=prof.image_size,
                num_options=K, checkpoint_every=prof.checkpoint_every, a2c=A2CConfig(rollout_steps=prof.rollout_steps))


def ultra_config(spec: MethodSpec, prof: Profile, seed: int) -> MetaTrainConfig:
    """Algorithm 1's settings for a method that pre-trains with it (ULTRA, its ablations, the K sweep)."""
    per_task = prof.warmup_updates + prof.joint_updates
    return MetaTrainConfig(
        seed=seed, num_tasks=prof.ultra_tasks, num_envs=prof.num_envs, image_size=prof.image_size,
        policy=spec.ultra_policy, num_options=spec.K or 7, warmup_updates=prof.warmup_updates,
        joint_updates=prof.joint_updates, generator=spec.ultra_generator,
        generator_max_steps=prof.generator_max_steps, checkpoint_every=max(1, prof.checkpoint_every // per_task),
        a2c=A2CConfig(rollout_steps=prof.rollout_steps))


def pretrain_config(spec: MethodSpec, prof: Profile, seed: int):
    """The pre-training settings of ``spec`` (None for methods that do not pre-train)."""
    K = spec.K or 7
    common = _pretrain_common(prof, seed, K)
    return {
        "none": lambda: None,
        "ultra": lambda: ultra_config(spec, prof, seed),
        "no_meta": lambda: NoMetaConfig(**common, updates_per_task=prof.warmup_updates + prof.joint_updates,
                                        generator_max_steps=prof.generator_max_steps),
        "random_gen": lambda: PretrainConfig(**common),
        "handcrafted": lambda: CurriculumConfig(**common),
        "diayn": lambda: DIAYNConfig(**common),
        "icm": lambda: ICMConfig(**common),
    }[spec.pretrain]()


def transfer_settings(prof: Profile) -> dict:
    ultra = MetaTrainConfig()
    return {"updates": prof.transfer_updates, "num_envs": prof.num_envs, "frames": prof.transfer_frames,
            "master_lr": ultra.master_lr, "shared_lr": ultra.shared_lr, "max_episode_steps": TRAIN_MAX_STEPS,
            "eval_max_steps": EVAL_MAX_STEPS, "select_metric": "spl_all", "a2c": asdict(A2CConfig(
                rollout_steps=prof.rollout_steps))}


def architecture(spec: MethodSpec, prof: Profile) -> dict:
    """The meta-testing policy's kind and parameter counts (θ: encoder + sub-policies, or the flat
    policy's trunk; φ: the master, or the flat policy's goal embedding)."""
    if spec.policy == "random":
        return {"policy": "random", "parameters": 0}
    pol = make_policy(spec, prof, torch.Generator().manual_seed(0))

    def count(ps):
        return int(sum(p.numel() for p in ps))

    return {"policy": type(pol).__name__, "image_size": prof.image_size, "K": spec.K,
            "theta_parameters": count(pol.shared_parameters()), "phi_parameters": count(pol.master_parameters()),
            "encoder_parameters": count(pol.theta["encoder"].parameters())}


def job_config(spec: MethodSpec, prof: Profile, seed: int) -> dict:
    """Everything that defines a job (written to ``run_dir/config.json`` and the result)."""
    pre = pretrain_config(spec, prof, seed)
    return {"method": spec.as_dict(), "K": spec.K, "seed": seed, "profile": prof.as_dict(),
            "architecture": architecture(spec, prof),
            "pretrain": None if pre is None else {"kind": spec.pretrain, "settings": asdict(pre)},
            "transfer": {"mode": spec.transfer, **transfer_settings(prof)},
            "fairness": FAIRNESS, "tuning": TUNING}


def fixed_subset(episodes: list, n: int) -> list:
    """``n`` evenly spaced episodes (all when ``n`` is 0 or too large): the same for every method."""
    if n <= 0 or n >= len(episodes):
        return list(episodes)
    idx = np.linspace(0, len(episodes) - 1, n).round().astype(int)
    return [episodes[i] for i in idx]


def make_policy(spec: MethodSpec, prof: Profile, generator: torch.Generator):
    """The meta-testing policy of ``spec`` (word-vector goal), freshly initialised."""
    dim = word_vectors()[0].shape[1]
    s = prof.image_size
    if spec.policy == "random":
        return RandomPolicy()
    if spec.policy == "flat":
        return FlatLSTMPolicy(goal="vector", goal_dim=dim, height=s, width=s, generator=generator)
    ultra = MetaTrainConfig()
    return HierarchicalPolicy(spec.K or 7, ultra.option_len, goal="vector", goal_dim=dim, height=s, width=s,
                              done_prior=ultra.done_prior, sub_init_gain=ultra.sub_init_gain, generator=generator)


# --------------------------------------------------------------------------- evaluation


@torch.no_grad()
def evaluate_episodes(policy, episodes: list, seed: int, num_envs: int = 32, image_size: int = 64) -> list[dict]:
    """Run ``policy`` once on each fixed episode (cap ``EVAL_MAX_STEPS``); one record per episode,
    in order: ``scene, category, target, L, success, steps, reward``. Actions are sampled from
    a generator seeded by ``seed`` (the same draws for the same policy)."""
    if not episodes:
        return []
    env = BatchedObjectGoalEnv(num_envs=min(num_envs, len(episodes)), seed=seed, max_steps=EVAL_MAX_STEPS,
                               episodes=episodes, width=image_size, height=image_size)
    gen = torch.Generator().manual_seed(int(seed))
    shared = getattr(policy, "train_shared", False)
    policy.train_shared = False
    obs = env.reset()
    B = env.num_envs
    first = torch.ones(B, dtype=torch.bool)
    state = policy.initial_state(B)
    ret = np.zeros(B)
    records: list[dict | None] = [None] * len(episodes)
    while not env.exhausted:
        out, state = policy.act(obs, state, first, gen)
        obs, reward, terminated, truncated, info = env.step(out.action.numpy())
        ret += reward
        done = terminated | truncated
        for k in np.flatnonzero(done):
            i = int(info["episode_index"][k])
            if i >= 0:
                e = episodes[i]
                records[i] = {"scene": e.scene, "category": e.category, "target": e.target, "L": e.L,
                              "success": bool(info["success"][k]), "steps": int(info["episode_steps"][k]),
                              "reward": float(ret[k])}
        ret[done] = 0.0
        first = torch.from_numpy(done.copy())
    policy.train_shared = shared
    return records


def mean_reward(records: list[dict]) -> float:
    return float(np.mean([r["reward"] for r in records]))


# --------------------------------------------------------------------------- phases


def pretrain_phase(spec: MethodSpec, prof: Profile, seed: int, run_dir: Path) -> tuple[dict | None, dict]:
    """Phase 1 (module docstring): ``(θ state dict or None, summary)``; skipped when done."""
    cfg = pretrain_config(spec, prof, seed)
    if cfg is None:
        return None, {}
    run = RunDir(run_dir)
    final = run.checkpoint("pretrain_final")
    expect = {"kind": "pretrain", "config_hash": config_hash(cfg)}
    if final.with_suffix(".json").is_file():
        state, meta = load_checkpoint(final, expect)
        return state["theta"], meta["summary"]
    log_path = run_dir / "pretrain.jsonl"

    def log(record):
        with open(log_path, "a") as f:
            f.write(json.dumps(record) + "\n")

    t0 = time.perf_counter()
    if spec.pretrain == "ultra":
        ms = meta_train(cfg, out=run_dir / "pretrain", progress=False)
        theta = ms.meta_theta.state_dict()
        recs = RunDir(run_dir / "pretrain").read_log("meta_train")
        tail = recs[-max(1, len(recs) // 5):]
        summary = {"frames": sum(r.get("charts/frames", 0) for r in recs), "tasks": len(recs),
                   "success_rate_final": float(np.mean([r["learner/success_rate"] for r in tail])) if tail else None,
                   "generator_steps_final": float(np.mean([r["generator/steps"] for r in tail])) if tail else None}
    elif spec.pretrain == "no_meta":
        theta, summary = pretrain_no_meta(cfg, run_dir)
    elif spec.pretrain in ("random_gen", "handcrafted"):
        theta, summary = pretrain_image_goal(cfg, curriculum=spec.pretrain == "handcrafted", run_dir=run_dir)
    elif spec.pretrain == "diayn":
        theta, summary = pretrain_diayn(cfg, run_dir, log=log)
    elif spec.pretrain == "icm":
        theta, summary = pretrain_icm(cfg, run_dir, log=log)
    else:
        raise ValueError(f"pretrain={spec.pretrain!r}: unknown pre-training")
    summary["wall_s"] = round(time.perf_counter() - t0, 2)
    save_checkpoint(final, {"theta": theta}, {**expect, "summary": summary})
    return theta, summary


def _curve_at(prof: Profile) -> list[int]:
    """Updates before which the curve is evaluated (0 = before meta-testing), plus the end."""
    return sorted({int(x) for x in np.linspace(0, prof.transfer_updates, prof.curve_points + 1).round()})


def meta_test(policy, spec: MethodSpec, prof: Profile, seed: int, run_dir: Path | None) -> dict:
    """Phase 2 (module docstring). Trains ``policy`` in place, leaves the best validation state
    loaded, and returns the curve, the validation history and the frames used."""
    curve_eps = fixed_subset(load_episodes("val"), prof.curve_tasks)
    val_eps = fixed_subset(load_episodes("val"), prof.val_episodes)
    eval_seed = int(seeded(seed, STREAM_EVAL)[0].integers(2**31))
    s = prof.image_size
    curve_at = _curve_at(prof)

    def curve_point() -> float:
        return mean_reward(evaluate_episodes(policy, curve_eps, eval_seed, prof.eval_envs, s))

    if spec.transfer == "none":  # Random: nothing learns; its curve is flat by construction
        r = curve_point()
        return {"curve": {"iterations": curve_at, "reward": [r] * len(curve_at), "frames": [0] * len(curve_at)},
                "validation": [], "frames": 0, "best_update": 0}

    tr = transfer_settings(prof)
    frozen = spec.transfer == "frozen"
    policy.train_shared = not frozen
    groups = [{"params": policy.master_parameters(), "lr": tr["master_lr"]}]
    if not frozen:
        groups.append({"params": policy.shared_parameters(), "lr": tr["shared_lr"]})
    opt = torch.optim.Adam(groups)
    a2c = A2CConfig(rollout_steps=prof.rollout_steps)
    env = BatchedObjectGoalEnv("train", prof.num_envs, seed=seed, max_steps=TRAIN_MAX_STEPS, width=s, height=s)

    run = RunDir(run_dir) if run_dir is not None else None
    expect = {"kind": "transfer", "config_hash": config_hash({"spec": spec.as_dict(), **tr, "seed": seed})}
    done, curve, val_hist, best = 0, {"iterations": [], "reward": [], "frames": []}, [], None
    latest = run.latest("transfer") if run is not None else None
    if latest is not None:
        state, _ = load_checkpoint(latest, expect)
        policy.load_state_dict(state["policy"])
        opt.load_state_dict(state["optimizer"])
        done, curve, val_hist = int(state["updates_done"]), state["curve"], state["validation"]
        best = {"score": state["best_score"], "update": state["best_update"], "state": state["best_policy"]}

    runner = Runner.start(env, policy)
    episodes = Episodes()
    for u in range(done, prof.transfer_updates + 1):
        if u in curve_at and u not in curve["iterations"]:
            curve["iterations"].append(u)
            curve["reward"].append(curve_point())
            curve["frames"].append(u * prof.frames_per_update)
        if u == prof.transfer_updates:
            break
        _, g = seeded(seed, STREAM_TRANSFER, u)
        rollout = collect_rollout(runner, policy, prof.rollout_steps, g)
        a2c_update(policy, opt, rollout, a2c)
        episodes.extend(rollout.episodes)
        n = u + 1
        if n % prof.val_every == 0 or n == prof.transfer_updates:
            summ = summarize(evaluate_episodes(policy, val_eps, eval_seed, prof.eval_envs, s))
            val_hist.append({"update": n, **summ})
            score = summ["spl_all"]
            if best is None or score > best["score"]:
                best = {"score": score, "update": n, "state": copy.deepcopy(policy.state_dict())}
            if run is not None:
                old = sorted(run.checkpoints.glob("transfer_*.pt")) if run.checkpoints.exists() else []
                path = save_checkpoint(run.checkpoint(f"transfer_{n:06d}"), {
                    "policy": policy.state_dict(), "optimizer": opt.state_dict(), "updates_done": n,
                    "curve": curve, "validation": val_hist, "best_score": best["score"],
                    "best_update": best["update"], "best_policy": best["state"]}, {**expect, "updates_done": n})
                for p in old:
                    if p != path:
                        p.unlink(missing_ok=True)
                        p.with_suffix(".json").unlink(missing_ok=True)
    policy.load_state_dict(best["state"])
    policy.train_shared = False
    return {"curve": curve, "validation": val_hist, "frames": prof.transfer_frames, "best_update": best["update"],
            "train_success_rate": episodes.success_rate() if episodes.count else None}


# --------------------------------------------------------------------------- the job


def run_method(method_key: str, seed: int, profile: str, run_dir) -> dict:
    """The runner's ``job_fn``: pre-train -> meta-test -> test, resumable (module docstring)."""
    spec, prof = get_method(method_key), get_profile(profile)
    setup_torch(1)
    run_dir = Path(run_dir)
    config = job_config(spec, prof, seed)
    RunDir(run_dir).init("job", config)
    t0 = time.perf_counter()
    test_file = run_dir / "test.json"
    if test_file.is_file():
        saved = json.loads(test_file.read_text())
        return saved["result"]

    theta, pre_summary = pretrain_phase(spec, prof, seed, run_dir)
    t_pre = time.perf_counter() - t0
    _, gen = seeded(seed, STREAM_TRANSFER)
    policy = make_policy(spec, prof, gen)
    if theta is not None:
        policy.theta.load_state_dict(theta)
    transfer = meta_test(policy, spec, prof, seed, run_dir)
    t_tr = time.perf_counter() - t0 - t_pre
    test_eps = fixed_subset(load_episodes("test"), prof.test_episodes)
    eval_seed = int(seeded(seed, STREAM_EVAL, 1)[0].integers(2**31))
    records = evaluate_episodes(policy, test_eps, eval_seed, prof.eval_envs, prof.image_size)
    metrics = summarize(records)
    result = {
        "method": spec.name, "K": spec.K, "metrics": metrics, "per_category": summarize_by(records, "category"),
        "curve": transfer["curve"], "config": config,
        "pretrain": pre_summary,
        "transfer": {k: v for k, v in transfer.items() if k != "curve"},
        "phase_wall_s": {"pretrain": round(t_pre, 2), "transfer": round(t_tr, 2),
                         "test": round(time.perf_counter() - t0 - t_pre - t_tr, 2)},
    }
    atomic_write_json(test_file, {"records": records, "result": result})
    return result
