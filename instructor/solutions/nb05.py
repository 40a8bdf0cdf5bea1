"""Solutions to notebook 05 (Reptile)."""

from __future__ import annotations

import copy

import torch


def reptile_update(theta, theta_tilde, beta):
    """theta, theta_tilde: lists of tensors. Returns a list of new tensors."""
    return [p + beta * (q - p) for p, q in zip(theta, theta_tilde)]


def reptile_batched(theta, adapted, beta):
    """theta: list of tensors; adapted: list of n such lists. Returns a list of new tensors."""
    n = len(adapted)
    return [p + beta * sum(a[k] - p for a in adapted) / n for k, p in enumerate(theta)]


def adapt_copy(model, x, y, steps, lr):
    """Returns the adapted copy of model (a torch.nn.Module)."""
    model = copy.deepcopy(model)
    opt = torch.optim.SGD(model.parameters(), lr=lr)
    for _ in range(steps):
        opt.zero_grad()
        ((model(x) - y) ** 2).mean().backward()
        opt.step()
    return model


def fomaml_gradient(model, x_train, y_train, x_test, y_test, steps, lr):
    """Returns a list of tensors, one per parameter of model: the first-order MAML meta-gradient."""
    adapted = copy.deepcopy(model)
    opt = torch.optim.SGD(adapted.parameters(), lr=lr)
    for _ in range(steps):
        opt.zero_grad()
        ((adapted(x_train) - y_train) ** 2).mean().backward()
        opt.step()
    loss = ((adapted(x_test) - y_test) ** 2).mean()  # the test loss, at the adapted parameters θ̃
    return [g.detach() for g in torch.autograd.grad(loss, list(adapted.parameters()))]


def reptile_effective_step(alpha, k, beta):
    """Loss ½(θ − c)², k inner SGD steps of size alpha from θ, then one Reptile step of size beta. Returns the fraction of the way from θ to c that θ moves (a float)."""
    return beta * (1 - (1 - alpha) ** k)
