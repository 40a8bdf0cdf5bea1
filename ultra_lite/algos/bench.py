"""``ultra-lite bench train``: how fast the learner trains on this machine.

Measured on the object-goal env at 64x64 (four training scenes, one per room category, their
per-pose feature (or image) tables filled first: the steady state of a run, which fills them once
per scene) with the hierarchical policy, B envs, T-step rollouts (by default the training
profiles' B = 32, T = 10), one torch thread per process. ``perception="features"`` (the default)
times the learner on the frozen pretrained features (``observation="features"``);
``perception="pixels"`` the conv encoder learned from RGB (the kit's learner before commit 7d68bf0):

* **end-to-end** frames/s: env steps + forward + loss + backward + optimizer step — what a
  training run gets;
* **learner-only** frames/s: the same updates on observations collected beforehand (no env in
  the loop), i.e. the ceiling the env could let the learner reach;
* their **ratio** (how much the env costs), and
* **two worker processes** running end-to-end at once: their summed frames/s against one.

Two update modes: ``joint`` trains every parameter (meta-training's joint period, the A3C
baselines: the expensive case); ``master`` freezes θ (warm-up, meta-testing: no encoder backward).
Targets on the two-core laptop: end-to-end >= 25k frames/s per process on features (3k on
pixels), >= 70% of learner-only, two processes >= 1.7x one.

Each figure is the median frames/s of five timed windows of ten updates (``--quick``: three of
four), taken one after another in one training run after two warm-up updates.
"""

from __future__ import annotations

import multiprocessing as mp
import queue
import time

import numpy as np
import torch

from ultra_lite.agents import HierarchicalPolicy
from ultra_lite.algos.a2c import (
    NUM_ENVS,
    A2CConfig,
    Runner,
    a2c_loss,
    apply_gradients,
    collect_rollout,
    make_adam,
)
from ultra_lite.perception.modes import check_perception, observation_mode
from ultra_lite.provenance import setup_torch

TARGETS_BY_PERCEPTION = {
    "features": {"e2e_fps_per_process": 25000.0, "e2e_over_learner": 0.70, "two_process_speedup": 1.7},
    "pixels": {"e2e_fps_per_process": 3000.0, "e2e_over_learner": 0.70, "two_process_speedup": 1.7},
}
TARGETS = TARGETS_BY_PERCEPTION["features"]
T_STEPS = A2CConfig().rollout_steps
"""T of every training profile (the bench times what training runs: B = ``NUM_ENVS``, this T)."""


class _ReplayEnv:
    """Replays pre-collected steps with the batched env's interface (learner-only timing)."""

    def __init__(self, steps: list, first_obs: dict, num_envs: int):
        self.steps, self.first_obs, self.num_envs, self.t = steps, first_obs, num_envs, 0

    def reset(self, seed=None):
        self.t = 0
        return self.first_obs

    def step(self, actions):
        out = self.steps[self.t % len(self.steps)]
        self.t += 1
        return out


def bench_scenes() -> list[str]:
    """One training scene per room category (the first of each in the split)."""
    from ultra_lite.world.splits import split_scenes

    scenes = split_scenes("train")
    return [next(s for s in scenes if s.startswith(c)) for c in ("kitchen", "living_room", "bedroom", "bathroom")]


def _setup(num_envs: int, seed: int, mode: str, perception: str = "features"):
    from ultra_lite.envs.batched import BatchedObjectGoalEnv
    from ultra_lite.envs.scene_cache import word_vectors

    setup_torch(1)
    env = BatchedObjectGoalEnv(bench_scenes(), num_envs, seed=seed, observation=observation_mode(perception))
    for s in range(len(env.table.scene_ids)):  # every scene's features (or images) once: time the steady state
        env.table.prepare(s)
    policy = HierarchicalPolicy(goal="vector", goal_dim=int(word_vectors()[0].shape[1]),
                                generator=torch.Generator().manual_seed(seed), perception=perception)
    policy.train_shared = mode == "joint"
    params = list(policy.parameters()) if mode == "joint" else policy.master_parameters()
    return env, policy, params


def _train(env, policy, params, updates: int, rollout_steps: int, seed: int, windows: int = 1) -> float:
    """Run ``updates`` A2C updates in ``windows`` equal timed windows (one training run: the
    optimizer and the envs carry on from window to window); returns the median window's frames/s.
    A median of several short windows is what a shared machine's brief stalls cannot move (one
    window of 30 updates spread by ±15 % between runs; docs/tuning.md)."""
    cfg = A2CConfig(rollout_steps=rollout_steps)
    gen = torch.Generator().manual_seed(seed)
    opt = make_adam(params, lr=1e-4)
    runner = Runner.start(env, policy)
    windows = max(1, min(windows, updates))
    fps = []
    for w in range(windows):
        n = updates // windows + (1 if w < updates % windows else 0)
        frames, t0 = 0, time.perf_counter()
        for _ in range(n):
            rollout = collect_rollout(runner, policy, cfg.rollout_steps, gen)
            loss, _ = a2c_loss(rollout, cfg, policy.num_options)
            apply_gradients(loss, opt, params, cfg.max_grad_norm)
            frames += rollout.num_frames
        fps.append(frames / (time.perf_counter() - t0))
    return float(np.median(fps))


def end_to_end(num_envs: int = NUM_ENVS, updates: int = 50, rollout_steps: int = T_STEPS, mode: str = "joint",
               seed: int = 0, barrier=None, windows: int = 5, perception: str = "features") -> float:
    """End-to-end training frames/s in this process; with ``barrier``, the timed window starts
    once every party has set up and warmed up (:func:`two_processes`)."""
    env, policy, params = _setup(num_envs, seed, mode, perception)
    _train(env, policy, params, 2, rollout_steps, seed)  # warm-up: allocator, caches
    if barrier is not None:
        barrier.wait()
    return _train(env, policy, params, updates, rollout_steps, seed, windows)


def learner_only(num_envs: int = NUM_ENVS, updates: int = 50, rollout_steps: int = T_STEPS, mode: str = "joint",
                 seed: int = 0, windows: int = 5, perception: str = "features") -> float:
    """The same updates on pre-collected observations (no env stepping in the loop)."""
    env, policy, params = _setup(num_envs, seed, mode, perception)
    obs = env.reset()
    rng = np.random.default_rng(seed)
    steps = [env.step(rng.integers(0, 6, num_envs)) for _ in range(rollout_steps * 4)]
    replay = _ReplayEnv(steps, obs, num_envs)
    _train(replay, policy, params, 2, rollout_steps, seed)
    return _train(replay, policy, params, updates, rollout_steps, seed, windows)


def _worker(kwargs, barrier, results) -> None:
    # Both processes time the same windows (not one's training against the other's set-up).
    results.put((kwargs["seed"], end_to_end(**kwargs, barrier=barrier)))


def two_processes(num_envs: int = NUM_ENVS, updates: int = 50, rollout_steps: int = T_STEPS, mode: str = "joint",
                  windows: int = 5, perception: str = "features") -> list[float]:
    """End-to-end frames/s of two worker processes training at the same time (one each). Each
    sets up and warms up on its own; a barrier then starts both timed windows together."""
    ctx = mp.get_context("spawn")
    barrier, results = ctx.Barrier(2), ctx.Queue()
    kw = dict(num_envs=num_envs, updates=updates, rollout_steps=rollout_steps, mode=mode, windows=windows,
              perception=perception)
    procs = [ctx.Process(target=_worker, args=({**kw, "seed": s}, barrier, results)) for s in (0, 1)]
    for q in procs:
        q.start()
    out: dict[int, float] = {}
    try:
        while len(out) < len(procs):
            try:
                seed, fps = results.get(timeout=5)
                out[seed] = fps
            except queue.Empty:
                dead = [q for q in procs if not q.is_alive() and q.exitcode != 0]
                if dead:
                    raise RuntimeError(f"bench worker exited with code {dead[0].exitcode}") from None
    finally:
        for q in procs:
            q.join(timeout=60)
            if q.is_alive():
                q.terminate()
    return [out[s] for s in (0, 1)]


def bench_train(quick: bool = False, num_envs: int = NUM_ENVS, rollout_steps: int = T_STEPS, modes=("joint", "master"),
                perception: str = "features") -> dict:
    """All the figures (module docstring) as a dict: per mode ``e2e_fps``, ``learner_fps``,
    ``e2e_over_learner``, ``two_process_fps`` (each worker), ``two_process_speedup``, plus
    ``targets`` (``perception``'s) and ``settings`` (with ``perception``)."""
    check_perception(perception)
    updates, windows = (12, 3) if quick else (50, 5)
    out = {"settings": {"num_envs": num_envs, "rollout_steps": rollout_steps, "updates": updates, "windows": windows,
                        "image": "64x64", "perception": perception,
                        "env": f"BatchedObjectGoalEnv({bench_scenes()}, observation={observation_mode(perception)!r})",
                        "policy": "HierarchicalPolicy K=7"},
           "targets": TARGETS_BY_PERCEPTION[perception]}
    for mode in modes:
        e2e = end_to_end(num_envs, updates, rollout_steps, mode, windows=windows, perception=perception)
        learner = learner_only(num_envs, updates, rollout_steps, mode, windows=windows, perception=perception)
        two = two_processes(num_envs, updates, rollout_steps, mode, windows=windows, perception=perception)
        out[mode] = {
            "e2e_fps": e2e, "learner_fps": learner, "e2e_over_learner": e2e / learner,
            "two_process_fps": two, "two_process_speedup": sum(two) / e2e,
        }
    return out


def format_report(res: dict) -> str:
    """The figures as a few lines of text, with the targets."""
    t = res["targets"]
    st = res["settings"]
    windows = f", median of {st['windows']} windows" if st.get("windows", 1) > 1 else ""
    perception = f", perception={st['perception']}" if "perception" in st else ""
    lines = [f"train bench ({st['policy']}, B={st['num_envs']}, T={st['rollout_steps']}, {st['image']}{perception}, "
             f"one thread per process{windows})"]
    for mode in ("joint", "master"):
        if mode not in res:
            continue
        r = res[mode]
        ok = lambda v, target: "ok" if v >= target else "BELOW TARGET"  # noqa: E731
        lines += [
            f"  [{mode}] end-to-end {r['e2e_fps']:,.0f} frames/s ({ok(r['e2e_fps'], t['e2e_fps_per_process'])} "
            f">= {t['e2e_fps_per_process']:,.0f})",
            f"  [{mode}] learner-only {r['learner_fps']:,.0f} frames/s; end-to-end/learner "
            f"{100 * r['e2e_over_learner']:.0f}% ({ok(r['e2e_over_learner'], t['e2e_over_learner'])} "
            f">= {100 * t['e2e_over_learner']:.0f}%)",
            f"  [{mode}] two processes {' + '.join(f'{v:,.0f}' for v in r['two_process_fps'])} = "
            f"{r['two_process_speedup']:.2f}x one ({ok(r['two_process_speedup'], t['two_process_speedup'])} "
            f">= {t['two_process_speedup']}x)",
        ]
    return "\n".join(lines)
