"""Reptile: θ ← θ + β(θ̃ − θ) as an SGD step on θ − θ̃, on the sub-policies only."""

import copy

import torch

from ultra_lite.agents import HierarchicalPolicy
from ultra_lite.algos.reptile import reptile_step
from ultra_lite.provenance import setup_torch

setup_torch()  # one thread, flushed denormals: the speeds the tests' budgets assume


def test_reptile_step_exact():
    theta = [torch.nn.Parameter(torch.tensor([1.0, 2.0])), torch.nn.Parameter(torch.tensor([[0.0, -1.0]]))]
    tilde = [torch.tensor([3.0, 0.0]), torch.tensor([[1.0, 1.0]])]
    opt = torch.optim.SGD(theta, lr=0.25)
    norm = reptile_step(theta, tilde, opt)
    assert torch.allclose(theta[0].data, torch.tensor([1.5, 1.5]))  # 1 + .25*(3-1), 2 + .25*(0-2)
    assert torch.allclose(theta[1].data, torch.tensor([[0.25, -0.5]]))
    assert abs(norm - (4 + 4 + 1 + 4) ** 0.5) < 1e-6
    assert all(p.grad is None for p in theta)


def test_reptile_touches_only_the_subpolicies():
    pol = HierarchicalPolicy(generator=torch.Generator().manual_seed(0))
    meta_theta = copy.deepcopy(pol.theta)
    phi_before = {k: v.clone() for k, v in pol.phi.state_dict().items()}
    with torch.no_grad():  # pretend the joint period moved θ̃ and φ
        for p in pol.parameters():
            p.add_(0.1)
    before = {k: v.clone() for k, v in meta_theta.state_dict().items()}
    reptile_step(meta_theta.parameters(), pol.theta.parameters(), torch.optim.SGD(meta_theta.parameters(), lr=0.5))
    for k, v in meta_theta.state_dict().items():
        assert torch.allclose(v, before[k] + 0.05, atol=1e-6)
    for k, v in pol.phi.state_dict().items():  # φ is not in what Reptile was handed: only moved by our add_
        assert torch.allclose(v, phi_before[k] + 0.1)
