"""Reptile: θ ← θ + β(θ̃ − θ) as an SGD step on θ − θ̃, on the sub-policies only; the inner
optimizer and the θ diagnostics."""

import copy
import math

import pytest
import torch

from ultra_lite.agents import HierarchicalPolicy
from ultra_lite.algos.reptile import inner_optimizer, relative_change, reptile_step, subpolicy_diagnostics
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


def test_relative_change():
    theta = [torch.tensor([3.0, 0.0]), torch.tensor([[4.0]])]  # ‖θ‖ = 5
    tilde = [torch.tensor([3.0, 1.0]), torch.tensor([[4.0]])]
    assert relative_change(theta, tilde) == pytest.approx(0.2)
    assert relative_change(theta, theta) == 0.0


def test_inner_optimizer_has_no_momentum_and_keeps_its_state():
    p = torch.nn.Parameter(torch.zeros(3))
    opt = inner_optimizer([p], lr=0.1)
    assert opt.param_groups[0]["betas"] == (0.0, 0.999)
    for _ in range(2):
        p.grad = torch.ones(3)
        opt.step()
    assert float(opt.state[p]["step"]) == 2.0


def test_subpolicy_diagnostics_uniform_identical_and_disjoint():
    class Fixed(torch.nn.Module):
        def __init__(self, logits):
            super().__init__()
            self.logits = logits

        def forward(self, x):
            return self.logits.expand(x.shape[0], -1, -1)

    x = torch.zeros(4, 8)
    uniform = subpolicy_diagnostics(Fixed(torch.zeros(1, 3, 5)), x)
    assert uniform["entropy"] == pytest.approx([math.log(5)] * 3, abs=1e-6)
    assert uniform["pairwise_jsd"] == pytest.approx(0.0, abs=1e-7)
    sure = torch.full((1, 2, 5), -1e4)
    sure[0, 0, 0] = sure[0, 1, 1] = 0.0  # two deterministic sub-policies with different moves
    d = subpolicy_diagnostics(Fixed(sure), x)
    assert d["mean_entropy"] == pytest.approx(0.0, abs=1e-6) and d["pairwise_jsd"] == pytest.approx(1.0)
    # the real heads: entropies between 0 and ln 5, JSD in [0, 1]
    pol = HierarchicalPolicy(generator=torch.Generator().manual_seed(0))
    d = subpolicy_diagnostics(pol.theta["subpolicies"], torch.rand(16, 256, generator=torch.Generator().manual_seed(1)))
    assert len(d["entropy"]) == 7 and all(0 <= e <= math.log(5) + 1e-6 for e in d["entropy"])
    assert 0.0 <= d["pairwise_jsd"] <= 1.0
