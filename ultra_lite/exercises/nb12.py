"""Checks for notebook 12 (what it takes to learn).

Each check computes its reference here, from the rewards of :mod:`ultra_lite.envs.tasks`, and
refuses an answer that calls the library's function (:mod:`ultra_lite.algos.done_arithmetic`,
:mod:`ultra_lite.envs.success_audit`) or the reference solution.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.reference import Reference

solution = Reference("nb12")


def _entropy_gradient_bias(p: float, coef: float) -> float:
    """The bias read off autograd: d/dz [coef H(sigmoid(z))] divided by p (1 - p)."""
    z = torch.tensor(math.log(p / (1 - p)), dtype=torch.float64, requires_grad=True)
    q = torch.sigmoid(z)
    h = -(q * torch.log(q) + (1 - q) * torch.log(1 - q))
    (coef * h).backward()
    return float(z.grad) / (p * (1 - p))


def check_done_bias(done_bias) -> CheckResult:
    from ultra_lite.algos.done_arithmetic import done_entropy_bias

    g = Grader("check_done_bias", done_bias, forbid=(done_entropy_bias, solution.done_bias))
    with g:
        for p, coef in ((1 / 6, 0.01), (0.02, 0.01), (0.5, 0.01), (0.3, 0.05), (0.9, 0.01), (0.001, 0.002)):
            case = f"done_bias(p_done={p:.4g}, coef={coef})"
            got = g.call(p, coef)
            want = _entropy_gradient_bias(p, coef)
            try:
                got_f = float(got)
            except (TypeError, ValueError):
                g.fail(f"{case} — expected a number, got {got!r}")
            if not math.isclose(got_f, want, rel_tol=1e-6, abs_tol=1e-9):
                if math.isclose(got_f, -want, rel_tol=1e-6, abs_tol=1e-9) and want != 0:
                    g.fail(f"{case} — the sign is flipped: below p = 1/2 the entropy's gradient pushes Done up, "
                           "so the bias is positive there (ln((1 - p)/p), not ln(p/(1 - p)))")
                if math.isclose(got_f * coef, want, rel_tol=1e-6, abs_tol=1e-9):
                    g.fail(f"{case} — multiply by the coefficient: the bonus is coef · H")
            g.close(got_f, want, case, rtol=1e-6, atol=1e-9)
    return g.result()


def _break_even_ref(k, bonus, gamma, p_now, step, success, done_costs=True, discount=True):
    gam = gamma if discount else 1.0
    moves = step * sum(gam**i for i in range(k))
    fail = step if done_costs else 0.0
    stop = p_now * success + (1 - p_now) * fail + bonus
    return (stop - moves - gam**k * fail) / (gam**k * (success - fail))


def check_break_even(break_even) -> CheckResult:
    from ultra_lite.algos.done_arithmetic import break_even_success, plan_return
    from ultra_lite.envs.tasks import REWARD_STEP, REWARD_SUCCESS

    g = Grader("check_break_even", break_even, forbid=(break_even_success, plan_return, solution.break_even))
    cases = ((5, 0.0, 0.99, 0.0), (5, 0.016, 0.99, 0.0), (10, 0.039, 0.99, 0.08), (1, 0.0, 1.0, 0.0),
             (20, 0.016, 0.9, 0.05), (0, 0.02, 0.99, 0.1), (30, 0.0, 0.99, 0.5), (3, -0.01, 0.95, 0.2))
    with g:
        for k, bonus, gamma, p_now in cases:
            case = f"break_even(k={k}, bonus={bonus}, gamma={gamma}, p_now={p_now})"
            got = g.call(k, bonus, gamma, p_now)
            want = _break_even_ref(k, bonus, gamma, p_now, REWARD_STEP, REWARD_SUCCESS)
            try:
                got_f = float(got)
            except (TypeError, ValueError):
                g.fail(f"{case} — expected a number, got {got!r}")
            if not math.isclose(got_f, want, rel_tol=1e-6, abs_tol=1e-9):
                slips = (
                    (dict(discount=False), "this is the answer for gamma = 1: discount the moves' costs "
                     "(Σ_{i<k} γ^i) and the final Done's return (γ^k)"),
                    (dict(done_costs=False), "a failed Done pays the step cost too (REWARD_STEP), both for the "
                     "Done now and for the Done after the k moves"),
                )
                for kw, why in slips:
                    if gamma < 1 or "discount" not in kw:
                        alt = _break_even_ref(k, bonus, gamma, p_now, REWARD_STEP, REWARD_SUCCESS, **kw)
                        if not math.isclose(alt, want) and math.isclose(got_f, alt, rel_tol=1e-6, abs_tol=1e-9):
                            g.fail(f"{case} — expected {want:.6g}, got {got_f:.6g}: {why}")
                if bonus and math.isclose(got_f, _break_even_ref(k, 0.0, gamma, p_now, REWARD_STEP, REWARD_SUCCESS),
                                          rel_tol=1e-6, abs_tol=1e-9):
                    g.fail(f"{case} — expected {want:.6g}, got {got_f:.6g}: the bonus is added to stopping now "
                           "(Done's advantage), so it raises the bar exploring must clear")
            g.close(got_f, want, case, rtol=1e-6, atol=1e-9)
    return g.result()


def check_disagreeing(disagreeing) -> CheckResult:
    from ultra_lite.envs.success_audit import disagreement

    g = Grader("check_disagreeing", disagreeing, forbid=(disagreement, solution.disagreeing))
    with g:
        for n, seed, m in ((50, 0, 4), (400, 1, 4), (7, 2, 1), (300, 3, 10)):
            rng = np.random.default_rng(seed)
            geometric = rng.random(n) < 0.3
            counts = np.where(rng.random(n) < 0.4, rng.integers(0, 3 * m + 1, n), 0).astype(np.int32)
            counts[: min(3, n)] = m  # exactly at the threshold: the image rule accepts it
            image = counts >= m
            want = (int((geometric & ~image).sum()), int((image & ~geometric).sum()))
            case = f"disagreeing({n} poses, {int(geometric.sum())} geometric, min_pixels={m})"
            got = g.call(geometric, counts, m)
            try:
                got_t = tuple(int(v) for v in got)
            except (TypeError, ValueError):
                g.fail(f"{case} — expected a pair of ints (geometric_only, image_only), got {got!r}")
            strict = counts > m
            if got_t != want and got_t == (int((geometric & ~strict).sum()), int((strict & ~geometric).sum())):
                g.fail(f"{case} — expected {want}, got {got_t}: a Done succeeds with at least min_pixels "
                       "pixels (>=, not >)")
            if got_t != want and got_t == want[::-1]:
                g.fail(f"{case} — expected {want}, got {got_t}: the pair is swapped "
                       "(first the poses only the geometric test accepts)")
            g.equal(got_t, want, case)
    return g.result()
