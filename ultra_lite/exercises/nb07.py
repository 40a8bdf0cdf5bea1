"""Checks for notebook 07 (transfer)."""

from __future__ import annotations

import numpy as np

from ultra_lite.exercises.grading import CheckResult, Grader, describe
from ultra_lite.exercises.reference import Reference

solution = Reference("nb07")


def check_nearest_targets(nearest_targets) -> CheckResult:
    from ultra_lite.envs.scene_cache import word_vectors

    vectors, classes = word_vectors()
    made_up = np.array([[1.0, 0.0], [2.0, 0.1], [0.0, 3.0], [-1.0, 0.0], [1.0, 1.0]])
    names = ["east", "east-ish", "north", "west", "north-east"]
    g = Grader("check_nearest_targets", nearest_targets, forbid=(solution.nearest_targets,))
    with g:
        for vecs, cls, query, k in ((vectors, classes, "Microwave", 3), (vectors, classes, "Pillow", 5),
                                    (vectors, classes, "Sink", 1), (made_up, names, "east", 4)):
            got = g.call(vecs, list(cls), query, k)
            got = list(got) if isinstance(got, (list, tuple, np.ndarray)) else got
            g.equal(got, solution.nearest_targets(vecs, list(cls), query, k),
                    f"nearest_targets({'word vectors' if vecs is vectors else 'made-up 2-d vectors'}, query={query!r}, k={k})")
    return g.result()


def phi_scalars(goal_dim: int, num_options: int, hidden: int) -> int:
    """The scalars of a freshly built word-vector master φ of these sizes (what 7.2 counts)."""
    import torch

    from ultra_lite.agents import HierarchicalPolicy

    policy = HierarchicalPolicy(num_options=num_options, goal="vector", goal_dim=goal_dim, master_hidden=hidden,
                                generator=torch.Generator().manual_seed(0))
    return sum(p.numel() for p in policy.phi.parameters())


def check_master_scalars(master_scalars) -> CheckResult:
    """7.2 (derive): the count at the notebook's sizes and four others, against policies built with them."""
    from ultra_lite.agents import HierarchicalPolicy

    g = Grader("check_master_scalars", master_scalars,
               forbid=(HierarchicalPolicy.__init__, HierarchicalPolicy.master_parameters, phi_scalars,
                       solution.master_scalars))
    with g:
        for args in [(384, 7, 128), (8, 3, 128), (300, 7, 100), (16, 12, 64), (1, 2, 32)]:
            got = g.call(*args)
            g.equal(got, phi_scalars(*args), f"master_scalars(goal_dim={args[0]}, num_options={args[1]}, hidden={args[2]})")
    return g.result()


def check_select_best(select_best) -> CheckResult:
    histories = {
        "rising": [{"updates": 50 * (i + 1), "val/spl_all": s, "val/success_all": 2 * s} for i, s in enumerate((1, 2, 3))],
        "peaked": [{"updates": 50 * (i + 1), "val/spl_all": s, "val/success_all": 10 - s}
                   for i, s in enumerate((1, 5, 2, 4))],
        "a tie (the earliest wins)": [{"updates": 50 * (i + 1), "val/spl_all": s, "val/success_all": s}
                                      for i, s in enumerate((0.5, 3.0, 3.0, 1.0))],
        "one record": [{"updates": 10, "val/spl_all": 0.0, "val/success_all": 0.0}],
    }
    g = Grader("check_select_best", select_best, forbid=(solution.select_best,))
    with g:
        for name, history in histories.items():
            for metric in ("spl_all", "success_all"):
                got = g.call(history, metric)
                want = solution.select_best(history, metric)
                g.equal(got, want, f"select_best({name} history, {metric!r})")
    return g.result()


def _after_transfer(out, state, *args):
    """The success rate and φ of the state meta-testing left."""
    from ultra_lite.exercises.nb06 import _flat

    return float(out), _flat(state.policy.master_parameters())


def check_toy_transfer(toy_transfer, cases=((0, (0, 4), 6), (1, (5, 2), 4)),
                       name: str = "check_toy_transfer") -> CheckResult:
    """Meta-testing in miniature on the toy corridor, against the reference from the same seed: θ
    untouched, the master's goal a word vector, φ after training and the success rate. ``cases``
    are (seed, (start, target), updates); the hidden test draws them."""
    import torch

    from ultra_lite.algos.transfer import train_master
    from ultra_lite.envs.toy import ToyTask
    from ultra_lite.exercises.nb06 import _flat, toy_state

    g = Grader(name, toy_transfer, forbid=(train_master, solution.toy_transfer))
    with g:
        for seed, (start, target), updates in cases:
            task = ToyTask(start=start, target=target)
            case = f"toy_transfer(toy_state({seed}), {task}, updates={updates})"
            ref, mine = toy_state(seed), toy_state(seed)
            for st in (ref, mine):  # a meta-trained θ: the meta parameters differ from the working copy's
                with torch.no_grad():
                    for p in st.meta_theta.parameters():
                        p.mul_(1.1)
            meta_before = _flat(mine.meta_theta.parameters())
            want, phi_ref = solution.derive("toy_transfer", _after_transfer)(ref, task, updates)
            got = g.call(mine, task, updates, copy_inputs=False)
            g.true(isinstance(got, (int, float)) and not isinstance(got, bool), case,
                   f"expected the success rate (a float), got {describe(got)}")
            g.true(torch.equal(_flat(mine.policy.theta.parameters()), meta_before), case,
                   "policy.theta is not the meta-trained θ, unchanged: load state.meta_theta into it, then keep it "
                   "frozen (policy.train_shared = False, and only the master's parameters in the optimizer)")
            g.true(getattr(mine.policy, "goal", None) == "vector", case,
                   "the master's goal is not a word vector: policy.reset_master(state.gen, goal='vector', "
                   "goal_dim=state.env.length)")
            g.true(torch.allclose(_flat(mine.policy.master_parameters()), phi_ref, atol=1e-6), case,
                   "φ after training differs from the reference: reset the master first (from state.gen), then "
                   "Adam (make_adam) at config.master_lr, gradients clipped over the master's parameters")
            g.close(float(got), want, case + ": the success rate")
    return g.result()


def check_expected_best_of_two(expected_best_of_two) -> CheckResult:
    """7.5 (derive, then run): the formula at fixed inputs against the reference's, then against a run."""
    g = Grader("check_expected_best_of_two", expected_best_of_two, forbid=(solution.expected_best_of_two,))
    with g:
        for args in [(0.0, 1.0), (50.0, 2.0), (10.0, 0.0), (-3.0, 5.0)]:
            case = f"expected_best_of_two{args}"
            got = g.call(*args)
            g.close(float(got), solution.expected_best_of_two(*args), case, rtol=1e-6, atol=1e-9)
        import numpy as np

        rng = np.random.default_rng(0)  # the run: 400,000 pairs of validation scores, N(50, 2²)
        x = rng.normal(50.0, 2.0, (400_000, 2)).max(axis=1)
        measured, se = float(x.mean()), float(x.std() / np.sqrt(len(x)))
        got = float(g.call(50.0, 2.0))
        g.true(abs(got - measured) < 4 * se, "expected_best_of_two(50, 2) against 400,000 simulated pairs",
               f"your formula gives {got:.4f}; the simulation measures {measured:.4f} ± {se:.4f}")
    return g.result()
