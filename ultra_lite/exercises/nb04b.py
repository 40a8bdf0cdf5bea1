"""Checks for notebook 4b (the actor-critic).

``check_gae_by_hand`` compares with :func:`ultra_lite.algos.a2c.gae` on random rollouts (refusing
an answer that calls it, or the reference solution); ``check_actor_critic_loss`` compares the
loss's value *and* its gradients with respect to the log-probabilities, the critic's values and
the entropies with a reference computed here, and names the usual slips.
"""

from __future__ import annotations

import torch

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.reference import Reference

solution = Reference("nb04b")


def _rollout(T: int, B: int, seed: int, p_done: float = 0.2):
    g = torch.Generator().manual_seed(seed)
    reward = torch.where(torch.rand(T, B, generator=g) < 0.1, 5.0, -0.01)
    value = torch.randn(T, B, generator=g)
    done = torch.rand(T, B, generator=g) < p_done
    boot = torch.randn(B, generator=g)
    return reward, value, done, boot


def check_gae_by_hand(gae_by_hand) -> CheckResult:
    from ultra_lite.algos.a2c import gae

    g = Grader("check_gae_by_hand", gae_by_hand, forbid=(gae, solution.gae_by_hand))
    cases = ((6, 1, 0, 0.99, 1.0), (10, 4, 1, 0.99, 0.95), (7, 3, 2, 0.9, 0.0), (12, 5, 3, 0.99, 0.5),
             (1, 2, 4, 0.99, 1.0), (9, 2, 5, 1.0, 1.0))
    with g:
        for T, B, seed, gamma, lam in cases:
            reward, value, done, boot = _rollout(T, B, seed)
            case = f"gae_by_hand(T={T}, B={B}, seed {seed}, gamma={gamma}, lam={lam})"
            got = g.call(reward, value, done, boot, gamma, lam)
            want = gae(reward, value, done, boot, gamma, lam)
            try:
                got_t = torch.as_tensor(got, dtype=torch.float32)
            except (TypeError, ValueError, RuntimeError):
                g.fail(f"{case} — expected a (T, B) tensor, got {type(got).__name__}")
            if got_t.shape == want.shape and not torch.allclose(got_t, want, rtol=1e-4, atol=1e-5):
                no_cut = gae(reward, value, torch.zeros_like(done), boot, gamma, lam)
                if done.any() and torch.allclose(got_t, no_cut, rtol=1e-4, atol=1e-5):
                    g.fail(f"{case} — the advantages run across episode ends: where done[t], the next value "
                           "and the running advantage count zero")
                if lam not in (0.0, 1.0) and torch.allclose(got_t, gae(reward, value, done, boot, gamma, 1.0),
                                                           rtol=1e-4, atol=1e-5):
                    g.fail(f"{case} — this is λ = 1: the running advantage is discounted by γλ, not γ")
            g.close(got_t, want, case, rtol=1e-4, atol=1e-5)
    return g.result()


def _loss_ref(logp, value, returns, entropy, vc, ec):
    adv = (returns - value).detach()
    return -(logp * adv).mean() + vc * 0.5 * ((returns - value) ** 2).mean() - ec * entropy.mean()


def _grads(fn, logp, value, returns, entropy, vc, ec):
    lp, v, h = (x.detach().clone().requires_grad_(True) for x in (logp, value, entropy))
    out = fn(lp, v, returns.detach().clone(), h, vc, ec)
    if not isinstance(out, torch.Tensor) or out.numel() != 1 or not out.requires_grad:
        return out, None
    grads = torch.autograd.grad(out.reshape(()), (lp, v, h), allow_unused=True)
    return out, [torch.zeros_like(x) if gr is None else gr for gr, x in zip(grads, (lp, v, h))]


def check_actor_critic_loss(actor_critic_loss) -> CheckResult:
    g = Grader("check_actor_critic_loss", actor_critic_loss, forbid=(solution.actor_critic_loss,))
    with g:
        for T, B, seed, vc, ec in ((5, 2, 0, 0.5, 0.01), (10, 4, 1, 0.5, 0.01), (3, 3, 2, 1.0, 0.1),
                                   (8, 1, 3, 0.25, 0.0)):
            gen = torch.Generator().manual_seed(seed)
            logp = -torch.rand(T, B, generator=gen) * 2
            value, returns = torch.randn(T, B, generator=gen), torch.randn(T, B, generator=gen)
            entropy = torch.rand(T, B, generator=gen) * 1.6
            case = f"actor_critic_loss(T={T}, B={B}, seed {seed}, value_coef={vc}, entropy_coef={ec})"
            want, want_grads = _grads(_loss_ref, logp, value, returns, entropy, vc, ec)

            def student(lp, v, r, h, vc_, ec_):
                return g.call(lp, v, r, h, vc_, ec_, copy_inputs=False)

            got, got_grads = _grads(student, logp, value, returns, entropy, vc, ec)
            if got_grads is None:
                g.fail(f"{case} — expected a scalar tensor with a graph (computed from the inputs), got "
                       f"{type(got).__name__}")
            g.close(got.detach(), want.detach(), case, rtol=1e-5, atol=1e-6)
            names = ("log-probabilities", "values (the critic)", "entropies")
            for name, gg, wg in zip(names, got_grads, want_grads):
                if not torch.allclose(gg, wg, rtol=1e-4, atol=1e-6):
                    why = ""
                    if name.startswith("values"):
                        why = (": the actor term trains the critic — the advantage must be a constant there "
                               "(.detach() it)")
                    elif name == "entropies" and torch.allclose(gg, -wg, rtol=1e-4, atol=1e-6):
                        why = ": the entropy term has the wrong sign (a bonus: the loss subtracts it)"
                    g.fail(f"{case} — the loss's gradient with respect to the {name} differs from the "
                           f"reference{why}")
                g.cases += 1
    return g.result()


def _constant_delta_rollout(delta: float, gamma: float, T: int, seed: int = 0):
    """A one-env rollout of T steps, no episode end, whose every TD error is ``delta``: random
    values, and rewards r_t = δ − γ·v_{t+1} + v_t (v_T the bootstrap value)."""
    g = torch.Generator().manual_seed(seed)
    v = torch.randn(T + 1, 1, generator=g, dtype=torch.float64)
    reward = delta - gamma * v[1:] + v[:-1]
    return reward, v[:-1], torch.zeros(T, 1, dtype=torch.bool), v[-1]


def check_gae_constant_delta(gae_constant_delta) -> CheckResult:
    """4b.3 (derive, then run): the closed form at fixed inputs against the reference's, then
    against the kit's GAE on rollouts built so that every TD error is δ."""
    from ultra_lite.algos.a2c import gae

    g = Grader("check_gae_constant_delta", gae_constant_delta, forbid=(solution.gae_constant_delta, gae))
    cases = [(1.0, 0.99, 1.0, 10), (0.5, 0.9, 0.0, 5), (-0.2, 0.99, 0.95, 1), (2.0, 1.0, 1.0, 7), (0.1, 0.5, 0.5, 40)]
    with g:
        for args in cases:
            case = f"gae_constant_delta{args}"
            got = g.call(*args)
            g.close(float(got), solution.gae_constant_delta(*args), case, rtol=1e-6, atol=1e-9)
        for n, (delta, gamma, lam, T) in enumerate(cases):
            rollout = _constant_delta_rollout(delta, gamma, T, seed=n)
            a0 = float(gae(*rollout, gamma, lam)[0, 0])
            g.close(float(g.call(delta, gamma, lam, T)), a0, f"gae_constant_delta{(delta, gamma, lam, T)} against "
                    f"algos.a2c.gae's first advantage on a rollout whose every TD error is {delta}", rtol=1e-4, atol=1e-5)
    return g.result()
