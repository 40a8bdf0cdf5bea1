"""Hidden tests of notebook 4b (the actor-critic)."""

from __future__ import annotations

import torch

from instructor.hidden import Policy, hidden, solution
from instructor.hidden._common import rng, tgen
from ultra_lite.exercises.grading import Grader

NO_KIT = Policy(refuse=("algos/a2c.py:gae", "algos/a2c.py:a2c_loss"))
"""Neither exercise may call the kit's own GAE or A2C loss."""


@hidden("04b", "gae_by_hand", policy=NO_KIT)
def gae_by_hand(student, seed):
    """Random rollouts of random shape, γ and λ, episodes ending anywhere; the reference after."""
    r = rng(seed, "gae_by_hand")
    g = Grader("hidden gae_by_hand", student)
    with g:
        for c in range(6):
            T, B = int(r.integers(1, 20)), int(r.integers(1, 9))
            gen = tgen(r)
            reward = torch.randn(T, B, generator=gen)
            value = torch.randn(T, B, generator=gen)
            done = torch.rand(T, B, generator=gen) < float(r.uniform(0, 0.5))
            boot = torch.randn(B, generator=gen)
            gamma, lam = float(r.uniform(0.8, 1.0)), float(r.uniform(0.0, 1.0))
            args = (reward.clone(), value.clone(), done.clone(), boot.clone(), gamma, lam)
            got = g.call(*args)
            want = solution("04b").gae_by_hand(reward, value, done, boot, gamma, lam)
            g.close(torch.as_tensor(got, dtype=torch.float32), want, f"random rollout {c} ({T}x{B}, γ={gamma:.3f}, "
                    f"λ={lam:.3f})", rtol=1e-4, atol=1e-5)
    return g.result()


@hidden("04b", "actor_critic_loss", policy=NO_KIT)
def actor_critic_loss(student, seed):
    """The loss's value and its gradients in logp, value and entropy on random inputs."""
    r = rng(seed, "actor_critic_loss")
    g = Grader("hidden actor_critic_loss", student)
    with g:
        for c in range(5):
            T, B = int(r.integers(1, 12)), int(r.integers(1, 7))
            gen = tgen(r)
            base = [torch.randn(T, B, generator=gen) for _ in range(4)]
            coefs = (float(r.uniform(0.1, 1.0)), float(r.uniform(0.0, 0.1)))

            def run(fn, base=base, coefs=coefs):
                logp, value, returns, entropy = (x.clone().requires_grad_(k != 2) for k, x in enumerate(base))
                loss = fn(logp, value, returns, entropy, *coefs)
                loss.backward()
                return float(loss.detach()), [x.grad for x in (logp, value, entropy)]

            got, grads = run(lambda *a: g.call(*a, copy_inputs=False))
            want, want_grads = run(solution("04b").actor_critic_loss)
            g.close(got, want, f"random case {c} ({T}x{B})", rtol=1e-5, atol=1e-6)
            for name, a, b in zip(("logp", "value", "entropy"), grads, want_grads):
                g.close(a if a is not None else torch.zeros_like(b), b, f"random case {c}: the gradient in {name}",
                        rtol=1e-5, atol=1e-6)
    return g.result()


@hidden("04b", "gae_constant_delta", policy=Policy())
def gae_constant_delta(student, seed):
    """4b.3 (derive, then run): random δ, γ, λ (γλ = 1 included) and T, the reference after."""
    r = rng(seed, "gae_constant_delta")
    g = Grader("hidden gae_constant_delta", student)
    with g:
        for c in range(8):
            gamma, lam = (1.0, 1.0) if c == 0 else (float(r.uniform(0.3, 1.0)), float(r.uniform(0.0, 1.0)))
            args = (float(r.normal(0, 2)), gamma, lam, int(r.integers(1, 60)))
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("04b").gae_constant_delta(*args)
            g.close(float(got), want, case, rtol=1e-6, atol=1e-9)
    return g.result()
