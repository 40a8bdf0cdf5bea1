"""Hidden tests of notebook 5 (Reptile): random shapes, sizes and step sizes."""

from __future__ import annotations

import torch

from instructor.hidden import Policy, hidden, solution
from instructor.hidden._common import rng, tgen
from ultra_lite.exercises.grading import Grader

NO_LERP = Policy(forbid_c=("lerp", "lerp_"))


def _params(r, n_tensors=None):
    n = n_tensors or int(r.integers(1, 5))
    gen = tgen(r)
    shapes = [tuple(int(d) for d in r.integers(1, 6, size=int(r.integers(1, 4)))) for _ in range(n)]
    return shapes, gen


def _draw(shapes, gen):
    return [torch.randn(s, generator=gen, dtype=torch.float64) for s in shapes]


@hidden("05", "reptile_update", policy=NO_LERP)
def reptile_update(student, seed):
    """θ + β(θ̃ − θ) by its definition, on random parameter lists; θ must not change."""
    r = rng(seed, "reptile_update")
    g = Grader("hidden reptile_update", student)
    with g:
        for c in range(6):
            shapes, gen = _params(r)
            theta, tilde = _draw(shapes, gen), _draw(shapes, gen)
            beta = float(r.uniform(0.05, 1.5))
            keep = [p.clone() for p in theta]
            case = f"random case {c}"
            got = g.call(theta, tilde, beta, copy_inputs=False)
            g.true(all(torch.equal(a, b) for a, b in zip(theta, keep)), case, "theta was changed in place")
            g.true(isinstance(got, (list, tuple)) and len(got) == len(theta), case, "expected a list of tensors")
            want = [p + beta * (q - p) for p, q in zip(keep, tilde)]
            for k, (a, b) in enumerate(zip(got, want)):
                g.close(torch.as_tensor(a), b, f"{case}[{k}]", rtol=1e-6, atol=1e-9)
    return g.result()


@hidden("05", "reptile_batched", policy=NO_LERP)
def reptile_batched(student, seed):
    """θ + β · mean_i(θ̃_i − θ) over a random number of tasks."""
    r = rng(seed, "reptile_batched")
    g = Grader("hidden reptile_batched", student)
    with g:
        for c in range(5):
            shapes, gen = _params(r)
            n = int(r.integers(1, 7))
            theta = _draw(shapes, gen)
            adapted = [_draw(shapes, gen) for _ in range(n)]
            beta = float(r.uniform(0.05, 1.5))
            keep = [p.clone() for p in theta]
            got = g.call(theta, adapted, beta)
            want = [p + beta * sum(a[k] - p for a in adapted) / n for k, p in enumerate(keep)]
            g.true(isinstance(got, (list, tuple)) and len(got) == len(want), f"case {c}", "expected a list of tensors")
            for k, (a, b) in enumerate(zip(got, want)):
                g.close(torch.as_tensor(a), b, f"random case {c} ({n} tasks)[{k}]", rtol=1e-6, atol=1e-9)
    return g.result()


@hidden("05", "fomaml_gradient")
def fomaml_gradient(student, seed):
    """Random small MLPs and regression tasks; the reference's gradient at θ̃ on the test points."""
    r = rng(seed, "fomaml_gradient")
    sol = None
    g = Grader("hidden fomaml_gradient", student)
    with g:
        for c in range(3):
            gen = tgen(r)
            width = int(r.integers(4, 12))
            model = torch.nn.Sequential(torch.nn.Linear(1, width), torch.nn.Tanh(), torch.nn.Linear(width, 1))
            for p in model.parameters():
                torch.nn.init.normal_(p, std=0.5, generator=gen)
            x_tr, x_te = torch.rand(8, 1, generator=gen) * 6 - 3, torch.rand(8, 1, generator=gen) * 6 - 3
            a, ph = float(r.uniform(0.5, 3)), float(r.uniform(0, 3))
            data = (x_tr, a * torch.sin(x_tr + ph), x_te, a * torch.sin(x_te + ph))
            steps, lr = int(r.integers(1, 5)), float(r.uniform(0.005, 0.03))
            before = [p.detach().clone() for p in model.parameters()]
            got = g.call(model, *data, steps, lr)
            sol = sol or solution("05")
            want = sol.fomaml_gradient(model, *data, steps, lr)
            g.true(isinstance(got, (list, tuple)) and len(got) == len(want), f"case {c}", "expected one tensor a parameter")
            g.true(all(torch.equal(p, b) for p, b in zip(model.parameters(), before)), f"case {c}", "the model changed")
            for k, (x, y) in enumerate(zip(got, want)):
                g.close(torch.as_tensor(x).detach(), y, f"random case {c}[{k}]", rtol=1e-4, atol=1e-6)
    return g.result()


@hidden("05", "reptile_effective_step", policy=Policy())
def reptile_effective_step(student, seed):
    """5.5 (derive, then run): random inputs, the reference computed after the answer."""
    r = rng(seed, "reptile_effective_step")
    g = Grader("hidden reptile_effective_step", student)
    with g:
        for c in range(8):
            args = (float(r.uniform(0.001, 1.0)), int(r.integers(0, 30)), float(r.uniform(0.01, 1.5)))
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("05").reptile_effective_step(*args)
            g.close(float(got), want, case, rtol=1e-7, atol=1e-9)
    return g.result()


@hidden("05", "adapt_copy")
def adapt_copy(student, seed):
    """The visible check with a drawn width, initialisation, data set and (steps, lr) cases."""
    from ultra_lite.exercises.nb05 import check_adapt_copy

    r = rng(seed, "adapt_copy")
    gen = tgen(r)
    x = torch.rand(int(r.integers(3, 30)), 1, generator=gen) * 8 - 4
    y = float(r.uniform(0.5, 3)) * torch.sin(x + float(r.uniform(0, 3)))
    cases = tuple((int(r.integers(0, 8)), float(r.uniform(0.005, 0.2))) for _ in range(3))
    return check_adapt_copy(student, width=int(r.integers(2, 24)), seed=int(r.integers(10_000)), x=x, y=y,
                            cases=cases, name="hidden adapt_copy")
