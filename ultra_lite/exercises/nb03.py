"""Checks for notebook 03 (the task generator and Eq. 3)."""

from __future__ import annotations

import itertools

import numpy as np
import torch

from ultra_lite.exercises.grading import CheckResult, Grader, describe
from ultra_lite.exercises.reference import Reference

solution = Reference("nb03")


def check_eq3_reward(eq3_reward) -> CheckResult:
    """A grid of (r, n, kl, k, λ, η), against ``algos.task_generator.generator_reward``."""
    from ultra_lite.algos.task_generator import generator_reward

    g = Grader("check_eq3_reward", eq3_reward, forbid=(generator_reward, solution.eq3_reward))
    with g:
        for r, n, kl, (k, lam, eta) in itertools.product((0.0, 0.25, 1.0), (0, 7), (0.0, 1.3),
                                                         ((1.0, 0.02, 0.05), (2.5, 0.1, 1.0))):
            got = g.call(r, n, kl, k, lam, eta)
            g.close(got, generator_reward(r, n, kl, k, lam, eta).total,
                    f"eq3_reward(success_rate={r}, num_steps={n}, kl={kl}, k={k}, lam={lam}, eta={eta})")
    return g.result()


def check_diversity_term(diversity_term) -> CheckResult:
    """Random logits, identical policies, an empty Π, and an asymmetric pair (KL's direction)."""
    from ultra_lite.agents.core import categorical_kl
    from ultra_lite.algos.task_generator import diversity_kl

    gen = torch.Generator().manual_seed(0)
    cur = torch.randn(7, 6, generator=gen)
    olds = [torch.randn(7, 6, generator=gen) for _ in range(3)]
    peaked = torch.tensor([[6.0, 0, 0, 0, 0, 0]] * 4)
    flat = torch.zeros(4, 6)
    cases = [
        ("random logits, |Π| = 3", cur, olds),
        ("Π holds the current policy itself", cur, [cur.clone()]),
        ("empty Π", cur, []),
        ("current peaked, old uniform (the two directions differ)", peaked, [flat]),
        ("current uniform, old peaked", flat, [peaked]),
    ]
    g = Grader("check_diversity_term", diversity_term, forbid=(categorical_kl, diversity_kl, solution.diversity_term))
    with g:
        for name, c, ps in cases:
            want = sum(float(categorical_kl(p, c).sum()) for p in ps)
            assert abs(want - solution.diversity_term(c, ps)) < 1e-5
            got = g.call(c, ps)
            g.close(float(got) if isinstance(got, torch.Tensor) else got, want, f"diversity_term({name})", rtol=1e-4)
    return g.result()


def check_preferred_distance(preferred_distance) -> CheckResult:
    """Soft-edged learners of several reaches, a perfect learner, a hopeless one, a tie."""
    d = np.arange(31)
    curves = {f"reach {c}": 1 / (1 + np.exp((d - c) / 1.5)) for c in (3, 8, 15)}
    curves["solves everything"] = np.ones(31)
    curves["solves nothing"] = np.zeros(31)
    curves["a tie between d=2 and d=4"] = np.array([1.0, 1.0, 0.5, 0.5, 0.0] + [0.0] * 5)
    g = Grader("check_preferred_distance", preferred_distance, forbid=(solution.preferred_distance,))
    with g:
        for name, r in curves.items():
            for k, lam in ((1.0, 0.02), (1.0, 0.25), (3.0, 0.05)):
                if name.startswith("a tie") and (k, lam) != (1.0, 0.25):
                    continue
                got = g.call(r, k, lam)
                g.equal(got, solution.preferred_distance(r, k, lam),
                        f"preferred_distance(r: {name}, k={k}, lam={lam})")
    return g.result()


# --------------------------------------------------------------------------- 3.4 the REINFORCE loss


def _loss_inputs(m: int, T: int, seed: int):
    gen = torch.Generator().manual_seed(seed)
    logp = (-torch.rand(m, generator=gen) * 2).requires_grad_()
    value = torch.randn(T, generator=gen).requires_grad_()
    entropy = torch.rand(m, generator=gen).requires_grad_()
    returns = torch.randn(T, generator=gen)
    return logp, value, entropy, returns


def _grads(loss, leaves):
    return torch.autograd.grad(loss, leaves, allow_unused=True)


def _loss_and_grads(loss, logp, value, entropy, *rest):
    """A loss's value and the gradients it sends to (logp, value, entropy), as recordable tensors."""
    grads = _grads(loss, [logp, value, entropy])
    return loss.detach(), [torch.zeros_like(x) if gr is None else gr for gr, x in zip(grads, (logp, value, entropy))]


LOSS_CASES = ((4, 5, 0, (0.01, 0.5)), (6, 6, 1, (0.01, 0.5)), (1, 2, 2, (0.1, 1.0)), (9, 10, 3, (0.0, 0.0)))
"""The visible check's made-up walks: (actions chosen m, states T, seed, (entropy_coef, value_coef))."""


def check_generator_loss(generator_loss, cases=LOSS_CASES, walk=None, name: str = "check_generator_loss") -> CheckResult:
    """Made-up walks (with and without a capped last state), then a real walk against the gradients
    ``generator_update`` sends to π_μ^G. The hidden test draws ``cases`` and ``walk`` (see
    :func:`_real_walk_case`)."""
    from ultra_lite.algos.task_generator import generator_update

    g = Grader(name, generator_loss, forbid=(generator_update, solution.generator_loss))
    with g:
        for m, T, seed, (ec, vc) in cases:
            case = f"generator_loss(walk of {T} states, {m} actions chosen, entropy_coef={ec}, value_coef={vc})"
            leaves = _loss_inputs(m, T, seed)
            want, want_g = solution.derive("generator_loss", _loss_and_grads)(*leaves, ec, vc)
            got = g.call(*leaves, ec, vc, copy_inputs=False)
            g.true(isinstance(got, torch.Tensor) and got.dim() == 0, case,
                   f"expected a scalar tensor (so that it can be backpropagated), got {describe(got)}")
            g.true(got.requires_grad, case, "the loss carries no gradient: build it from the tensors, not floats")
            if abs(float(got.detach()) - float(want.detach())) > 1e-5 and abs(float(got.detach()) - T * float(want.detach())) < 1e-4:
                g.fail(f"{case} — expected {float(want.detach()):.6g}, got {float(got.detach()):.6g} = T × the expected: divide the "
                       "sum by T, the walk's number of states")
            g.close(float(got.detach()), float(want.detach()), case + ": the loss")
            got_g = _grads(got, leaves[:3])
            for name, a, b, why in zip(("log π(a_t|s_t)", "the baseline V(s_t)", "the entropy"), got_g, want_g, (
                    "the policy term is −Σ_t log π(a_t|s_t)·(G_t − V(s_t)), with G_t the return-to-go",
                    "the policy term must not train the baseline: use value.detach() in the advantage, and "
                    "train V by value_coef · ½ Σ_t (G_t − V(s_t))²",
                    "the entropy bonus is −entropy_coef · Σ_t H_t")):
                a = torch.zeros_like(b) if a is None else a
                if not torch.allclose(a, b, atol=1e-6, rtol=1e-4):
                    g.fail(f"{case} — the loss's value is right but its gradient with respect to {name} is not "
                           f"(expected {describe(b)}, got {describe(a)}): {why}")
            g.cases += 1
        _real_walk_case(g, generator_loss, **(walk or {}))
    return g.result()


def _real_walk_case(g: Grader, generator_loss, scene: str = "living_room_00", seed: int = 4, k: float = 1.0,
                    lam: float = 0.02, eta: float = 0.05, r: float = 0.25) -> None:
    """The gradients of the student's loss on a real walk, against generator_update's (π_μ^G, the
    walk and the previous policy drawn from ``seed``, ``seed + 1`` and ``seed + 2``)."""
    from ultra_lite.agents import GeneratorPolicy
    from ultra_lite.algos.task_generator import (
        PolicyHistory,
        diversity_kl,
        generator_rollout,
        generator_update,
    )
    from ultra_lite.envs.scene_cache import get_runtime

    runtime = get_runtime(scene)

    def walk():
        mu = GeneratorPolicy(30, generator=torch.Generator().manual_seed(seed))
        w = generator_rollout(mu, runtime, 0, torch.Generator().manual_seed(seed + 1))
        history = PolicyHistory(4)
        history.append(GeneratorPolicy(30, generator=torch.Generator().manual_seed(seed + 2)))
        return mu, w, diversity_kl(mu, history, w.images, w.step_frac).detach()

    mu, w, kl = walk()
    generator_update(mu, torch.optim.SGD(mu.parameters(), lr=0.0), w, kl, r, k, lam, eta, max_grad_norm=1e9)
    want = [p.grad.clone() for p in mu.parameters()]
    mu2, w2, kl2 = walk()
    reward = eta * kl2.clone()
    reward[:w2.num_steps] -= lam
    reward[-1] += k * (1.0 - r)
    returns = torch.flip(torch.cumsum(torch.flip(reward, [0]), 0), [0])
    case = f"generator_loss on a real walk of {w2.num_steps} steps (gradients against generator_update's)"
    got = g.call(w2.logp, w2.value, w2.entropy, returns, 0.01, 0.5, copy_inputs=False)
    grads = torch.autograd.grad(got, list(mu2.parameters()), allow_unused=True)
    same = all(torch.allclose(torch.zeros_like(b) if a is None else a, b, atol=1e-6, rtol=1e-4)
               for a, b in zip(grads, want))
    g.true(same, case, "the gradients your loss sends to π_μ^G's parameters differ from generator_update's")


# --------------------------------------------------------------------------- 3.5-3.6 the open experiment

EXPERIMENT_TASKS = 150
"""Tasks of the open experiment (3.5): the reach schedule is judged over this many."""


def simulate_curriculum(reach_at, updates: int = EXPERIMENT_TASKS, seed: int = 0, k: float = 1.0,
                        lam: float = 0.02, eta: float = 0.0, scene: str = "living_room_00") -> dict:
    """Notebook 3's experiment with a learner whose reach changes: a fresh π_μ^G trained by
    REINFORCE on Eq. 3 against the soft-edged success curve ``r(d) = 1 / (1 + e^{(d − c)/1.5})`` with
    ``c = reach_at(task)``. Returns ``{"distance", "steps", "reach"}`` lists, one entry per task."""
    import numpy as np

    from ultra_lite.agents import GeneratorPolicy
    from ultra_lite.algos.task_generator import (
        PolicyHistory,
        diversity_kl,
        generator_rollout,
        generator_update,
    )
    from ultra_lite.envs.scene_cache import get_runtime
    from ultra_lite.world import GRID

    runtime = get_runtime(scene)
    graph = runtime.graph
    i, j = graph.positions[len(graph.positions) // 2]
    s0 = graph.index((i * GRID, j * GRID, 0, 0))  # notebook 3's start
    gen = torch.Generator().manual_seed(seed)
    mu = GeneratorPolicy(30, generator=torch.Generator().manual_seed(seed))
    opt = torch.optim.Adam(mu.parameters(), lr=1e-3)
    history = PolicyHistory(4)
    log = {"distance": [], "steps": [], "reach": []}
    for t in range(updates):
        walk = generator_rollout(mu, runtime, s0, gen)
        reach = float(reach_at(t))
        r = float(1 / (1 + np.exp((walk.distance - reach) / 1.5)))
        generator_update(mu, opt, walk, diversity_kl(mu, history, walk.images, walk.step_frac), r, k, lam, eta)
        history.append(mu)
        log["distance"].append(walk.distance)
        log["steps"].append(walk.num_steps)
        log["reach"].append(reach)
    return log


def check_learner_reach(learner_reach) -> CheckResult:
    """The schedule over the experiment's tasks: numbers, never falling, a weak start, real growth."""
    import math

    g = Grader("check_learner_reach", learner_reach, forbid=(solution.learner_reach,))
    with g:
        reach = []
        for t in range(EXPERIMENT_TASKS):
            got = g.call(t)
            g.true(isinstance(got, (int, float)) and not isinstance(got, bool) and math.isfinite(got),
                   f"learner_reach({t})", f"expected a finite number of actions, got {describe(got)}")
            reach.append(float(got))
        g.true(all(b >= a - 1e-9 for a, b in zip(reach, reach[1:])), "learner_reach(0 .. 149)",
               "the reach falls somewhere; a learner that trains should not get worse in this experiment")
        g.true(1.0 <= reach[0] <= 6.0, "learner_reach(0)",
               f"a fresh learner should be weak: expected a reach of 1 to 6 actions, got {reach[0]:.3g}")
        g.true(reach[-1] - reach[0] >= 5.0, f"learner_reach({EXPERIMENT_TASKS - 1}) − learner_reach(0)",
               f"the reach grows by {reach[-1] - reach[0]:.3g} actions over the run; make it grow by at least 5, "
               "or no curriculum has room to appear")
        g.true(reach[-1] <= 30.0, f"learner_reach({EXPERIMENT_TASKS - 1})",
               f"a reach of {reach[-1]:.3g} is beyond the generator's 30-step cap")
    return g.result()


RUBRIC = (
    ("the trend: what the task distance did with the growing reach, against the fixed one",
     ("rise", "rose", "grow", "grew", "increase", "longer", "farther", "further", "upward", "slope")),
    ("the mechanism: why the generator's tasks follow the learner's reach",
     ("reach", "edge", "fail", "success rate", "k(1")),
    ("the step cost: what λ (or k/λ, or the cap) does to the tasks",
     ("λ", "lambda", "step cost", "cap", "k/")),
    ("how sure: noise, seeds, or how one run could mislead",
     ("seed", "noise", "noisy", "variance", "one run", "stochastic", "collapse", "uncertain")),
)
"""The interpretation's rubric: each item and words that show it is addressed (any one will do)."""


def check_interpretation(interpretation) -> CheckResult:
    """The rubric: at least 60 words, a number, and every item of :data:`RUBRIC` addressed."""
    import re

    g = Grader("check_interpretation", interpretation, forbid=(solution.interpretation,))
    with g:
        text = g.call()
        g.true(isinstance(text, str), "interpretation()", f"expected your text as a string, got {describe(text)}")
        words = len(text.split())
        g.true(words >= 60, "interpretation()", f"{words} words; write at least 60 (what you saw, why, how sure)")
        g.true(bool(re.search(r"\d", text)), "interpretation()",
               "quote at least one number from your run (a slope, a distance, a reach)")
        low = text.lower()
        missing = [item for item, cues in RUBRIC if not any(c.lower() in low for c in cues)]
        g.true(not missing, "interpretation()", "not yet addressed: " + "; ".join(missing))
    return g.result()


def check_best_distance_linear(best_distance_linear) -> CheckResult:
    """3.7 (derive): the formula at fixed inputs against the reference's."""
    g = Grader("check_best_distance_linear", best_distance_linear, forbid=(solution.best_distance_linear,))
    with g:
        for args in [(10, 1.0, 0.02), (10, 1.0, 0.2), (30, 1.0, 0.02), (30, 1.0, 0.05), (5, 2.0, 0.1), (20, 0.5, 0.01)]:
            case = f"best_distance_linear{args}"
            got = g.call(*args)
            g.equal(got if not isinstance(got, bool) else got, solution.best_distance_linear(*args), case)
    return g.result()
