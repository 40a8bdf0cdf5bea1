"""Checks for notebook 05 (Reptile)."""

from __future__ import annotations

import torch
from torch import nn

from ultra_lite.algos.reptile import reptile_step
from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.reference import Reference

solution = Reference("nb05")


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
            # The student's function gets the very tensors (no copy), so an update in place shows.
            got = _as_list(g.call(theta, tilde, beta, copy_inputs=False), len(theta), case, g)
            g.true(all(torch.equal(a, b) for a, b in zip(theta, keep)), case,
                   "the input theta was changed in place; return new tensors and leave theta as it was")
            for k, (a, b) in enumerate(zip(got, _via_reptile_step(keep, tilde, beta))):
                g.close(a, b, f"{case}[{k}]")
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


def check_adapt_copy(adapt_copy, width: int = 8, seed: int = 0, x=None, y=None,
                     cases=((1, 0.1), (5, 0.05), (0, 0.1)), name: str = "check_adapt_copy") -> CheckResult:
    """A 1-``width``-1 tanh MLP drawn from ``seed`` adapted on (x, y) (default: sin on 10 points of
    [−2, 2]) for each ``(steps, lr)`` of ``cases``; the hidden test draws all of them."""
    def model():
        gen = torch.Generator().manual_seed(seed)
        net = nn.Sequential(nn.Linear(1, width), nn.Tanh(), nn.Linear(width, 1))
        for p in net.parameters():
            nn.init.normal_(p, std=0.5, generator=gen)
        return net

    x = torch.linspace(-2, 2, 10).unsqueeze(1) if x is None else x
    y = torch.sin(x) if y is None else y
    g = Grader(name, adapt_copy, forbid=(solution.adapt_copy,), forbid_globals=("adapt",))
    with g:
        for steps, lr in cases:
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


def _sine_data(seed: int):
    import math

    gen = torch.Generator().manual_seed(seed)
    A = float(torch.rand(1, generator=gen)) * 4.9 + 0.1
    phase = float(torch.rand(1, generator=gen)) * math.pi
    x_train = torch.rand(10, 1, generator=gen) * 10 - 5
    x_test = torch.rand(10, 1, generator=gen) * 10 - 5
    return x_train, A * torch.sin(x_train + phase), x_test, A * torch.sin(x_test + phase)


def _mlp(seed: int = 0) -> nn.Module:
    gen = torch.Generator().manual_seed(seed)
    net = nn.Sequential(nn.Linear(1, 32), nn.Tanh(), nn.Linear(32, 32), nn.Tanh(), nn.Linear(32, 1))
    for p in net.parameters():
        nn.init.normal_(p, std=0.5, generator=gen)
    return net


def _sgd_adapt(model, x, y, steps, lr):
    """A copy of ``model`` after ``steps`` SGD steps on the squared error (notebook 5's inner learner)."""
    import copy

    model = copy.deepcopy(model)
    opt = torch.optim.SGD(model.parameters(), lr=lr)
    for _ in range(steps):
        opt.zero_grad()
        ((model(x) - y) ** 2).mean().backward()
        opt.step()
    return model


def _grad_at(model, x, y):
    loss = ((model(x) - y) ** 2).mean()
    return [g.detach() for g in torch.autograd.grad(loss, list(model.parameters()))]


def check_fomaml_gradient(fomaml_gradient) -> CheckResult:
    """Three sine tasks and step counts 1, 3, 0, against the reference; two slips named."""
    g = Grader("check_fomaml_gradient", fomaml_gradient, forbid=(solution.fomaml_gradient, solution.adapt_copy),
               forbid_globals=("adapt",))
    with g:
        for seed, steps, lr in ((0, 1, 0.01), (1, 3, 0.02), (2, 0, 0.02), (3, 5, 0.005)):
            model = _mlp(seed)
            before = [p.detach().clone() for p in model.parameters()]
            data = _sine_data(seed)
            case = f"fomaml_gradient(model, sine task {seed}, steps={steps}, lr={lr})"
            got = g.call(model, *data, steps, lr, copy_inputs=False)
            g.true(all(torch.equal(p, b) for p, b in zip(model.parameters(), before)), case,
                   "the model's own parameters changed; adapt a deep copy")
            want = solution.fomaml_gradient(model, *data, steps, lr)
            got = _as_list(got, len(want), case, g)
            if steps and all(torch.allclose(torch.as_tensor(a), b, atol=1e-6) for a, b in zip(got, _grad_at(model, data[2], data[3]))):
                g.fail(f"{case} — this is the test-loss gradient at θ, before adapting; FOMAML takes it at the "
                       "adapted parameters θ̃ (after the inner steps on the training points)")
            if steps and all(torch.allclose(torch.as_tensor(a), b, atol=1e-6) for a, b in zip(
                    got, _grad_at(_sgd_adapt(model, data[0], data[1], steps, lr), data[0], data[1]))):
                g.fail(f"{case} — this is the gradient at θ̃ of the *training* loss; FOMAML uses the test points "
                       "(x_test, y_test) for the outer gradient")
            for k, (a, b) in enumerate(zip(got, want)):
                g.close(torch.as_tensor(a).detach(), b, f"{case}[{k}]", rtol=1e-4, atol=1e-6)
    return g.result()


def fomaml_vs_reptile(fomaml_gradient, iterations: int = 300, inner_steps: int = 5, inner_lr: float = 0.02,
                      beta: float = 0.1, outer_lr: float = 0.001, seed: int = 0, test_tasks: int = 20) -> dict:
    """Meta-train the sine-wave MLP with FOMAML (``fomaml_gradient``, Adam on the meta-gradient)
    and with Reptile (``θ ← θ + β(θ̃ − θ)``) from the same initialisation on the same tasks, then
    adapt each on new waves. Returns ``{"FOMAML": mse_by_steps, "Reptile": ..., "steps": [...]}``."""
    from ultra_lite.algos.reptile import reptile_step

    models = {"FOMAML": _mlp(seed), "Reptile": _mlp(seed)}
    fo_opt = torch.optim.Adam(models["FOMAML"].parameters(), lr=outer_lr)
    re_opt = torch.optim.SGD(models["Reptile"].parameters(), lr=beta)
    for it in range(iterations):
        x_tr, y_tr, x_te, y_te = _sine_data(1000 + seed * 100000 + it)
        grads = fomaml_gradient(models["FOMAML"], x_tr, y_tr, x_te, y_te, inner_steps, inner_lr)
        fo_opt.zero_grad()
        for p, gr in zip(models["FOMAML"].parameters(), grads):
            p.grad = gr.clone()
        fo_opt.step()
        both_x, both_y = torch.cat([x_tr, x_te]), torch.cat([y_tr, y_te])  # Reptile sees the same 20 points
        adapted = _sgd_adapt(models["Reptile"], both_x, both_y, inner_steps, inner_lr)
        reptile_step(models["Reptile"].parameters(), adapted.parameters(), re_opt)
    steps = [0, 1, 4, 16]
    out = {"steps": steps}
    for name, model in models.items():
        errs = []
        for s in steps:
            e = []
            for t in range(test_tasks):
                x_tr, y_tr, x_te, y_te = _sine_data(10**7 + t)
                adapted = _sgd_adapt(model, x_tr, y_tr, s, inner_lr)
                with torch.no_grad():
                    e.append(float(((adapted(x_te) - y_te) ** 2).mean()))
            errs.append(sum(e) / len(e))
        out[name] = errs
    return out


def check_reptile_effective_step(reptile_effective_step) -> CheckResult:
    """5.5 (derive, then run): the formula at fixed inputs against the reference's, then against a run."""
    g = Grader("check_reptile_effective_step", reptile_effective_step, forbid=(solution.reptile_effective_step,))
    with g:
        for args in [(0.1, 1, 1.0), (0.1, 5, 0.5), (0.5, 3, 0.1), (1.0, 1, 0.3), (0.01, 0, 0.5), (0.3, 10, 1.0)]:
            case = f"reptile_effective_step{args}"
            got = g.call(*args)
            g.close(float(got), solution.reptile_effective_step(*args), case, rtol=1e-6, atol=1e-9)
        import torch

        for alpha, k, beta in ((0.1, 5, 0.5), (0.3, 2, 1.0)):  # the run: SGD then Reptile in torch
            theta, c = torch.tensor(2.0), -1.0
            tilde = theta.clone().requires_grad_(True)
            opt = torch.optim.SGD([tilde], lr=alpha)
            for _ in range(k):
                opt.zero_grad()
                (0.5 * (tilde - c) ** 2).backward()
                opt.step()
            new = theta + beta * (tilde.detach() - theta)
            measured = float((new - theta) / (c - theta))
            g.close(float(g.call(alpha, k, beta)), measured, f"your formula against a Reptile step run in torch "
                    f"(alpha={alpha}, k={k}, beta={beta}): measured {measured:.4f}", rtol=1e-5)
    return g.result()
