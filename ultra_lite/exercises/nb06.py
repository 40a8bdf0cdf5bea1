"""Checks for notebook 06 (Algorithm 1)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ultra_lite.exercises.grading import CheckResult, Grader, describe
from ultra_lite.exercises.reference import Reference

solution = Reference("nb06")


def check_frames_per_task(frames_per_task, odd=((3, 7, 5, None),), scene: str = "bathroom_00",
                          name: str = "check_frames_per_task") -> CheckResult:
    """The profiles' configs, modified ones (``odd``: (W, J, B, rollout steps or None)), and the
    frames of a real smoke task in ``scene``; the hidden test draws ``odd`` and ``scene``."""
    from ultra_lite.algos.ultra import init_meta_learner, run_task
    from ultra_lite.experiments.methods import job_configs

    g = Grader(name, frames_per_task, forbid=(run_task, solution.frames_per_task))
    with g:
        configs = {p: job_configs("ultra", p).pretrain for p in ("smoke", "quick", "full")}
        for W, J, B, steps in odd:
            a2c = configs["quick"].a2c if steps is None else dataclasses.replace(configs["quick"].a2c, rollout_steps=steps)
            label = f"quick with W={W}, J={J}, B={B}" + ("" if steps is None else f", rollout_steps={steps}")
            configs[label] = dataclasses.replace(configs["quick"], warmup_updates=W, joint_updates=J, num_envs=B, a2c=a2c)
        for label, cfg in configs.items():
            g.equal(g.call(cfg), solution.frames_per_task(cfg), f"frames_per_task({label} config)")
        cfg = dataclasses.replace(configs["smoke"], scenes=[scene], num_tasks=1)
        record = run_task(init_meta_learner(cfg), 0)
        g.equal(g.call(cfg), int(record["charts/frames"]), "frames_per_task(smoke config) against a real run_task")
    return g.result()


def _reference_returns(kl, r, k, lam, eta):
    """What ``algos.task_generator.generator_update`` computes inside (its returns-to-go)."""
    import torch

    n = len(kl) - 1
    reward = eta * torch.as_tensor(kl, dtype=torch.float64).clone()
    reward[:n] -= lam
    reward[-1] += k * (1.0 - r)
    return torch.flip(torch.cumsum(torch.flip(reward, [0]), 0), [0]).numpy()


def check_generator_returns(generator_returns) -> CheckResult:
    from ultra_lite.algos.task_generator import generator_reward, generator_update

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


# --------------------------------------------------------------------------- 6.4 one task on the toy corridor


@dataclasses.dataclass
class ToyConfig:
    """The settings of :func:`toy_state`'s meta-learner (the names of ``MetaTrainConfig``'s fields)."""

    warmup_updates: int = 3
    joint_updates: int = 3
    master_lr: float = 1e-3
    shared_lr: float = 3e-4
    reptile_beta: float = 0.5
    a2c: object = None


def toy_state(seed: int = 0):
    """Everything Algorithm 1 carries from task to task, for a K = 3 hierarchical policy on the toy
    corridor (``envs.toy``: 8 corridors of 6 cells, cap 12 steps): ``config`` (a :class:`ToyConfig`),
    ``env``, ``policy`` (π_{φ,θ}; ``policy.theta`` is the working copy), ``meta_theta`` (θ) with
    ``meta_optimizer`` (SGD, lr = β), ``theta_optimizer`` (θ̃'s Adam, the run's one inner-loop
    optimizer: ``algos.reptile.inner_optimizer``, its state kept from task to task, as ``run_task``'s),
    and ``gen``, the one torch.Generator every draw comes from."""
    import copy
    from types import SimpleNamespace

    import torch

    from ultra_lite.agents import HierarchicalPolicy
    from ultra_lite.algos.a2c import A2CConfig
    from ultra_lite.algos.reptile import inner_optimizer
    from ultra_lite.envs.toy import ToyCorridorEnv

    config = ToyConfig(a2c=A2CConfig(rollout_steps=8))
    gen = torch.Generator().manual_seed(seed)
    policy = HierarchicalPolicy(num_options=3, option_len=2, generator=gen)
    meta_theta = copy.deepcopy(policy.theta)
    return SimpleNamespace(config=config, env=ToyCorridorEnv(num_envs=8, length=6, seed=seed, max_steps=12),
                           policy=policy, meta_theta=meta_theta, gen=gen,
                           meta_optimizer=torch.optim.SGD(meta_theta.parameters(), lr=config.reptile_beta),
                           theta_optimizer=inner_optimizer(policy.shared_parameters(), config.shared_lr))


def _flat(params):
    import torch

    return torch.cat([p.detach().reshape(-1) for p in params])


def _after_task(out, state, *args):
    """What a check compares after a task: the success rate, θ and φ of the state it left."""
    return ({"success_rate": float(out["success_rate"])}, _flat(state.meta_theta.parameters()),
            _flat(state.policy.master_parameters()))


def check_toy_run_task(toy_run_task, seed: int = 0, tasks=((0, 3), (5, 1)),
                       name: str = "check_toy_run_task") -> CheckResult:
    """Tasks in a row (``(start, target)`` pairs) from ``toy_state(seed)``, the student's against
    the reference: θ after each task (the meta parameters, exactly), φ, and the success rate; the
    usual slips named. The hidden test draws the seed and the tasks."""
    import torch

    from ultra_lite.algos.ultra import run_task
    from ultra_lite.envs.toy import ToyTask

    g = Grader(name, toy_run_task, forbid=(run_task, solution.toy_run_task))
    with g:
        ref, mine = toy_state(seed), toy_state(seed)
        for n, task in enumerate(ToyTask(start=a, target=b) for a, b in tasks):
            case = f"toy_run_task(toy_state({seed}), {task}) as task {n + 1} of {len(tasks)}"
            theta_before = _flat(mine.meta_theta.parameters())
            want, theta_ref, phi_ref = solution.derive("toy_run_task", _after_task)(ref, task)
            got = g.call(mine, task, copy_inputs=False)
            g.true(isinstance(got, dict) and "success_rate" in got, case,
                   f"expected a dict with 'success_rate' (and 'step_norm'), got {describe(got)}")
            theta = _flat(mine.meta_theta.parameters())
            tilde = _flat(mine.policy.theta.parameters())
            if torch.equal(theta, theta_before):
                g.fail(f"{case} — state.meta_theta did not move: line 19's Reptile step is missing "
                       "(reptile_step(meta θ, θ̃, state.meta_optimizer))")
            phi_ok = torch.allclose(_flat(mine.policy.master_parameters()), phi_ref, atol=1e-6)
            if not torch.allclose(theta, theta_ref, atol=1e-6):
                if torch.allclose(theta, tilde) and not torch.allclose(theta_before, tilde):
                    g.fail(f"{case} — θ now equals θ̃: that is β = 1 (θ ← θ̃); Reptile moves θ by β of the way, "
                           "with state.meta_optimizer")
                where = ("φ matches the reference, so look at the joint period's θ̃ updates and the Reptile step"
                         if phi_ok else
                         "φ differs too: re-initialise φ with policy.reset_master(state.gen) and load θ into "
                         "policy.theta before anything else, then check the warm-up (φ only, policy.train_shared = "
                         "False) and the joint period (φ and θ̃, θ̃ stepped by state.theta_optimizer), their "
                         "learning rates and gradient clipping")
                g.fail(f"{case} — θ after the task differs from the reference "
                       f"(|Δ| = {float((theta - theta_ref).abs().max()):.3g}); {where}")
            g.true(phi_ok, case, "θ matches but φ does not: φ's optimizer is Adam (make_adam) at config.master_lr, "
                   "new for each task and kept from the warm-up through the joint period")
            g.close(float(got["success_rate"]), want["success_rate"], case + ": success_rate (over every episode "
                    "that ended in the W + J rollouts)")
    return g.result()


def check_indifferent_success(indifferent_success) -> CheckResult:
    """6.5 (derive): the formula at fixed inputs against the reference's."""
    g = Grader("check_indifferent_success", indifferent_success, forbid=(solution.indifferent_success,))
    with g:
        for args in [(10, 1.0, 0.02), (25, 1.0, 0.02), (50, 1.0, 0.02), (10, 2.0, 0.1), (0, 1.0, 0.5)]:
            case = f"indifferent_success{args}"
            got = g.call(*args)
            g.close(float(got), solution.indifferent_success(*args), case, rtol=1e-6, atol=1e-9)
    return g.result()
