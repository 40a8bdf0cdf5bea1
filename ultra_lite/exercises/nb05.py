"""Checks for notebook 05 (Reptile)."""

from __future__ import annotations

import torch
from torch import nn

from ultra_lite.algos.reptile import reptile_step
from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.solutions import nb05 as solution


def _params(seed: int, shapes=((3, 4), (4,), (2, 2, 2))) -> list[torch.Tensor]:
    gen = torch.Generator().manual_seed(seed)
    return [torch.randn(s, generator=gen) for s in shapes]


def _via_reptile_step(theta, theta_tilde, beta):
    """The library's update: θ − θ̃ as a gradient, one SGD step of size β."""
    meta = [nn.Parameter(p.clone()) for p in theta]
    reptile_step(meta, [q.clone() for q in theta_tilde], torch.optim.SGD(meta, lr=beta))
    return [p.detach() for p in meta]


def _as_list(got, n, case, g):
    if not isinstance(got, (list, tuple)) or len(got) != n:
        g.fail(f"{case} — expected a list of {n} tensors, got {type(got).__name__}"
               + (f" of length {len(got)}" if hasattr(got, "__len__") else ""))
    return list(got)


def check_reptile_update(reptile_update) -> CheckResult:
    g = Grader("check_reptile_update", reptile_update, forbid=(reptile_step, solution.reptile_update))
    with g:
        for seed, beta in ((0, 0.5), (1, 0.1), (2, 1.0), (3, 0.0)):
            theta, tilde = _params(seed), _params(seed + 100)
            keep = [p.clone() for p in theta]
            case = f"reptile_update(theta, theta_tilde, beta={beta})"
            got = _as_list(g.call(theta, tilde, beta), len(theta), case, g)
            for k, (a, b) in enumerate(zip(got, _via_reptile_step(theta, tilde, beta))):
                g.close(a, b, f"{case}[{k}]")
            g.true(all(torch.equal(a, b) for a, b in zip(theta, keep)), case, "the input theta was changed")
    return g.result()


def check_reptile_batched(reptile_batched) -> CheckResult:
    g = Grader("check_reptile_batched", reptile_batched,
               forbid=(reptile_step, solution.reptile_update, solution.reptile_batched))
    with g:
        for n, beta in ((1, 0.5), (2, 0.3), (5, 1.0)):
            theta = _params(10 + n)
            adapted = [_params(50 + 7 * n + i) for i in range(n)]
            case = f"reptile_batched(theta, adapted of {n} tasks, beta={beta})"
            got = _as_list(g.call(theta, adapted, beta), len(theta), case, g)
            want = solution.reptile_batched(theta, adapted, beta)
            if n == 1:
                want = _via_reptile_step(theta, adapted[0], beta)
            for k, (a, b) in enumerate(zip(got, want)):
                g.close(a, b, f"{case}[{k}]")
    return g.result()


def check_adapt_copy(adapt_copy) -> CheckResult:
    def model():
        torch.manual_seed(0)
        return nn.Sequential(nn.Linear(1, 8), nn.Tanh(), nn.Linear(8, 1))

    x = torch.linspace(-2, 2, 10).unsqueeze(1)
    y = torch.sin(x)
    g = Grader("check_adapt_copy", adapt_copy, forbid=(solution.adapt_copy,), forbid_globals=("adapt",))
    with g:
        for steps, lr in ((1, 0.1), (5, 0.05), (0, 0.1)):
            original = model()
            before = [p.detach().clone() for p in original.parameters()]
            case = f"adapt_copy(model, x, y, steps={steps}, lr={lr})"
            got = g.call(original, x, y, steps, lr, copy_inputs=False)
            g.true(isinstance(got, nn.Module), case, f"expected a torch.nn.Module, got {type(got).__name__}")
            g.true(got is not original, case, "returned the model itself; return a deep copy (copy.deepcopy)")
            g.true(all(torch.equal(a, b) for a, b in zip(original.parameters(), before)), case,
                   "the original model's parameters changed; train a copy")
            want = solution.adapt_copy(model(), x, y, steps, lr)
            got_params, want_params = list(got.parameters()), list(want.parameters())
            g.true(len(got_params) == len(want_params), case, "the copy has other parameters than the model")
            for k, (a, b) in enumerate(zip(got_params, want_params)):
                g.close(a.detach(), b.detach(), f"{case}: parameter {k}", rtol=1e-4, atol=1e-6)
    return g.result()
