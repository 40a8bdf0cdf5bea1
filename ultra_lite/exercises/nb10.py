"""Checks for notebook 10 (the sub-policies)."""

from __future__ import annotations

import math

import numpy as np

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.reference import Reference

solution = Reference("nb10")


def check_action_distribution(action_distribution) -> CheckResult:
    from ultra_lite.viz.subpolicies import _action_counts

    rng = np.random.default_rng(0)
    cases = [("[0, 0, 1, 4]", [0, 0, 1, 4], 5), ("one action only", [2] * 9, 5), ("six actions, Done included",
             [0, 1, 2, 3, 4, 5, 5], 6), ("200 random moves", rng.integers(0, 5, 200).tolist(), 5)]
    g = Grader("check_action_distribution", action_distribution,
               forbid=(_action_counts, solution.action_distribution))
    with g:
        for name, actions, n in cases:
            want = _action_counts(actions, n)
            g.close(g.call(list(actions), n), want / want.sum(), f"action_distribution({name}, num_actions={n})")
    return g.result()


def check_jensen_shannon(jensen_shannon) -> CheckResult:
    from ultra_lite.viz.subpolicies import _jsd

    rng = np.random.default_rng(1)
    cases = [("identical", np.array([0.5, 0.5, 0.0]), np.array([0.5, 0.5, 0.0])),
             ("disjoint", np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.5, 0.5])),
             ("with zeros", np.array([0.7, 0.3, 0.0, 0.0, 0.0]), np.array([0.2, 0.2, 0.2, 0.2, 0.2]))]
    for n in range(3):
        p, q = rng.dirichlet(np.ones(5)), rng.dirichlet(np.ones(5))
        cases.append((f"random pair {n}", p, q))
    g = Grader("check_jensen_shannon", jensen_shannon, forbid=(_jsd, solution.jensen_shannon))
    with g:
        for name, p, q in cases:
            g.close(g.call(p, q), _jsd(p, q), f"jensen_shannon({name}: p={np.round(p, 3).tolist()}, "
                                               f"q={np.round(q, 3).tolist()})", atol=1e-7)
    return g.result()


def check_consistency(consistency) -> CheckResult:
    from ultra_lite.viz.subpolicies import subpolicy_consistency

    rng = np.random.default_rng(2)
    records = {}
    for s, skew in (("kitchen", 0.0), ("bedroom", 0.3), ("bathroom", 0.9)):
        p = np.array([0.6 - 0.5 * skew, 0.2, 0.1 + 0.5 * skew, 0.05, 0.05])
        records[(0, s)] = {"actions": rng.choice(5, size=40, p=p / p.sum()).tolist()}
        records[(1, s)] = {"actions": [2] * 20}
    records[(2, "kitchen")] = {"actions": [0, 1]}
    result = subpolicy_consistency(records, num_actions=5)["subpolicies"]
    g = Grader("check_consistency", consistency, forbid=(subpolicy_consistency, solution.consistency))
    with g:
        for k, name in ((0, "a sub-policy that drifts between scenes"), (1, "a sub-policy that always turns right"),
                        (2, "a sub-policy seen in one scene")):
            dists = result[k]["distributions"]
            got = g.call(dict(dists))
            want = result[k]["action_consistency"]  # 1 − mean JSD (the records carry no poses)
            if math.isnan(want):
                g.true(isinstance(got, float) and math.isnan(got), f"consistency({name})",
                       f"with one scene there is no pair to compare: expected nan, got {got!r}")
            else:
                g.close(got, want, f"consistency({name})", atol=1e-7)
    return g.result()


def check_run_subpolicy(run_subpolicy, seed: int = 0, num_options: int = 4, scenes=("kitchen_00", "bathroom_02"),
                        steps: int = 8, name: str = "check_run_subpolicy") -> CheckResult:
    """Every sub-policy of a random θ (drawn from ``seed``) in two scenes, against
    ``subpolicy_records``' actions; the hidden test draws the seed, K, the scenes and the steps."""
    import torch

    from ultra_lite.agents import HierarchicalPolicy
    from ultra_lite.viz.rollouts import subpolicy_records

    policy = HierarchicalPolicy(num_options=num_options, generator=torch.Generator().manual_seed(seed))
    g = Grader(name, run_subpolicy, forbid=(subpolicy_records, solution.run_subpolicy))
    with g:
        want = subpolicy_records(policy, list(scenes), steps=steps)
        for scene in scenes:
            for k in range(num_options):
                case = f"run_subpolicy(policy, k={k}, scene={scene!r}, steps={steps})"
                got = g.call(policy, k, scene, steps, copy_inputs=False)
                got = [int(a) for a in got] if isinstance(got, (list, tuple)) else got
                g.equal(got, want[(k, scene)]["actions"], case)
    return g.result()


def check_jsd_point_vs_uniform(jsd_point_vs_uniform) -> CheckResult:
    """10.5 (derive): the formula at fixed inputs against the reference's."""
    g = Grader("check_jsd_point_vs_uniform", jsd_point_vs_uniform, forbid=(solution.jsd_point_vs_uniform,))
    with g:
        for args in [(1,), (2,), (4,), (6,), (20,)]:
            case = f"jsd_point_vs_uniform{args}"
            got = g.call(*args)
            g.close(float(got), solution.jsd_point_vs_uniform(*args), case, rtol=1e-6, atol=1e-9)
    return g.result()
