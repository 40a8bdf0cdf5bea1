"""Checks for notebook 06 (Algorithm 1)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.solutions import nb06 as solution


def check_frames_per_task(frames_per_task) -> CheckResult:
    """The profiles' configs, a modified one, and the frames of a real smoke task."""
    from ultra_lite.algos.ultra import init_meta_learner, run_task
    from ultra_lite.runs import make_config

    g = Grader("check_frames_per_task", frames_per_task, forbid=(run_task, solution.frames_per_task))
    with g:
        configs = {p: make_config(p).meta_train for p in ("smoke", "quick", "full")}
        odd = dataclasses.replace(configs["quick"], warmup_updates=3, joint_updates=7, num_envs=5)
        configs["quick with W=3, J=7, B=5"] = odd
        for name, cfg in configs.items():
            g.equal(g.call(cfg), solution.frames_per_task(cfg), f"frames_per_task({name} config)")
        cfg = dataclasses.replace(configs["smoke"], scenes=["bathroom_00"], num_tasks=1)
        record = run_task(init_meta_learner(cfg), 0)
        g.equal(g.call(cfg), int(record["charts/frames"]), "frames_per_task(smoke config) against a real run_task")
    return g.result()


def _reference_returns(kl, r, k, lam, eta):
    """What ``algos.generator.generator_update`` computes inside (its returns-to-go)."""
    import torch

    n = len(kl) - 1
    reward = eta * torch.as_tensor(kl, dtype=torch.float64).clone()
    reward[:n] -= lam
    reward[-1] += k * (1.0 - r)
    return torch.flip(torch.cumsum(torch.flip(reward, [0]), 0), [0]).numpy()


def check_generator_returns(generator_returns) -> CheckResult:
    from ultra_lite.algos.generator import generator_reward, generator_update

    rng = np.random.default_rng(0)
    g = Grader("check_generator_returns", generator_returns,
               forbid=(generator_reward, generator_update, solution.generator_returns))
    with g:
        for n, r, (k, lam, eta) in ((0, 0.5, (1.0, 0.02, 0.05)), (5, 0.0, (1.0, 0.02, 0.05)),
                                    (12, 0.3, (2.0, 0.1, 1.0)), (30, 1.0, (1.0, 0.02, 0.05))):
            kl = rng.uniform(0, 0.2, n + 1)
            case = f"generator_returns(kl of {n + 1} states, success_rate={r}, k={k}, lam={lam}, eta={eta})"
            got = g.call(kl, r, k, lam, eta)
            g.close(got, _reference_returns(kl, r, k, lam, eta), case)
            g.close(np.asarray(got, dtype=float)[0], generator_reward(r, n, float(kl.sum()), k, lam, eta).total,
                    case + ": the first return against Eq. 3's R_G")
    return g.result()


def check_curriculum_slope(curriculum_slope) -> CheckResult:
    rng = np.random.default_rng(1)
    rising = [{"task": t, "generator/steps": 2 + 0.1 * t + rng.normal(0, 0.5)} for t in range(40)]
    flat = [{"task": t, "generator/steps": 5.0} for t in range(10)]
    shuffled = [rising[i] for i in rng.permutation(len(rising))]
    resumed = [{"task": t, "generator/distance": float(t % 7)} for t in range(100, 130)]
    g = Grader("check_curriculum_slope", curriculum_slope, forbid=(solution.curriculum_slope,))
    with g:
        for name, recs, key in (("a rising log", rising, "generator/steps"), ("a flat log", flat, "generator/steps"),
                                ("the rising log, shuffled", shuffled, "generator/steps"),
                                ("a log starting at task 100", resumed, "generator/distance")):
            g.close(g.call(recs, key), solution.curriculum_slope(recs, key), f"curriculum_slope({name}, {key!r})",
                    atol=1e-8)
    return g.result()
