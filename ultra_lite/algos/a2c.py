"""Synchronous batched advantage actor-critic (A2C) — the two-core stand-in for the paper's A3C.

The paper (and SAVN, whose settings it follows) trains with *asynchronous* A3C: many worker
processes, each with its own env, applying gradients to shared weights. On a two-core laptop the
honest equivalent is the synchronous version: one process steps B envs in lockstep, collects a
rollout of T steps ``(T, B)``, and applies one gradient step to the whole batch. The objective
is A3C's (policy gradient with a learned baseline, entropy bonus, value loss); only the
asynchrony is gone. Wherever a result is labelled "A3C" in this kit, it is this algorithm.

One update is three public steps a notebook can call one cell at a time::

    rollout = collect_rollout(runner, policy, num_steps=10, generator=g)  # (T, B) tensors
    loss, stats = a2c_loss(rollout, config)                               # Eq.: see below
    apply_gradients(loss, optimizer, params, config.max_grad_norm)

and the last two are the kit's one update step, :func:`a2c_update`, which every training loop
calls on its collected rollout.

Loss (means over the T·B steps)::

    A_t      = GAE(γ, λ) of the per-step critic V(s_t, g)          -> Done head, sub-policy moves
    A^opt_k  = GAE over options: R_k = Σ_{i<L_k} γ^i r (the option's reward, summed over its
               L_k steps), next value γ^{L_k} V(s_{t_k + L_k})      -> the master's option choice
    loss     = -(logp_step · A + logp_option · A^opt) - c_ent · (H_step + H_option)
               + c_v · ½ (V - (A + V))²

Entropy (since commit e096233; CHANGELOG.md): ``H_step`` is the entropy of the *moves* only: the five moves of the
sub-policy in control (hierarchical policy), or the five moves given no Done (flat policy,
``agents.core.move_entropy``); ``H_option`` is the master's option choice. No entropy is taken of
Done. A Bernoulli Done head's entropy pushes P(Done) towards 0.5 (its gradient acts like adding
``c_ent · ln((1 − p)/p)`` to Done's advantage at every step, 1.6–4x the step cost at p = 1/6 to
0.02) and the six-way softmax's entropy towards 1/6 (an episode of about six steps); either is a
standing bias to stop, and training episodes collapsed to 2–5 steps. Without it P(Done) moves
only with the advantage (``agents.hierarchical``, "No entropy bonus on the Done head").

Storage (``Rollout`` fields, all ``(T, B)`` unless noted):

=====================  =======  ====================================================
field                  dtype    meaning
=====================  =======  ====================================================
``reward``             float    env reward r_t
``done``               bool     the step ended its episode (Done or cap)
``success``            bool     Done succeeded at this step
``value``              float    V(s_t, g) (with graph)
``logp_step``          float    log-prob of the per-step choices (with graph)
``logp_option``        float    log π_φ(o | s, g) at decision steps, else 0
``entropy_*``          float    entropies of the same
``option``             int64    sub-policy in control (-1: flat policy)
``decision``           bool     the master chose a new option at this step
``sub_acted``          bool     a sub-policy chose the primitive action
``logp_sub``           float    log π_θ_o(a_t | s_t) where ``sub_acted``
``bootstrap_value``    (B,)     V(s_T, g) of the observation after the last step
=====================  =======  ====================================================

A truncated episode (the step cap) is treated as terminal: with same-step autoreset its last
observation is gone, and at a 50-step cap with -0.01 a step the bias is negligible (SAVN does
the same).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import torch

from ultra_lite.configs import NONNEG, UNIT, Range, at_least, check_config, positive

NUM_ENVS = 32
"""B: envs stepped together in every training loop of the kit (pre-training, Algorithm 1,
meta-testing, the baselines); with T = :data:`ROLLOUT_STEPS` an update is 320 frames."""
ROLLOUT_STEPS = 10
"""T: the default of :attr:`A2CConfig.rollout_steps` (why 10: its docstring); with B = :data:`NUM_ENVS`
the (T, B) of every training profile but smoke (``experiments.profiles``)."""


@dataclass
class A2CConfig:
    """Actor-critic settings (SAVN's A3C defaults where they apply; paper_tables.json)."""

    RANGES: ClassVar[dict] = {
        "gamma": Range(0, 1, open_low=True, what="a discount"), "gae_lambda": UNIT, "entropy_coef": NONNEG,
        "value_coef": NONNEG, "max_grad_norm": positive("a norm"), "done_kl_coef": NONNEG,
        "rollout_steps": at_least(1, 1000, "steps a rollout")}
    """The values each numeric field may take (``configs.Range``; checked by ``--set`` and when built)."""

    def __post_init__(self):
        check_config(self)

    gamma: float = 0.99
    """Discount (SAVN 0.99)."""
    gae_lambda: float = 1.0
    """GAE λ (SAVN's gae_tau = 1.0: plain n-step returns)."""
    entropy_coef: float = 0.01
    """Entropy bonus (SAVN 0.01)."""
    value_coef: float = 0.5
    """Value-loss weight (SAVN 0.5)."""
    max_grad_norm: float = 10.0
    """Gradient-norm clip. SAVN's 100 never binds; 10 only catches the rare huge first updates."""
    done_kl_coef: float = 0.0
    """Weight of KL(π(Done|s) ‖ Bernoulli(done_prior)) per step (0 = off). With +5 for success
    and −0.01 a step, a policy that rarely succeeds earns more by stopping at once than by
    exploring, so the Done probability runs away to ~1/3 within ~100 updates, before any
    target detector is learned (docs/tuning.md); this keeps Done near its prior unless the
    advantage of stopping in a state is large (a success)."""
    rollout_steps: int = ROLLOUT_STEPS
    """T: steps per env per update. SAVN uses 50 with one env per worker; with B = 32 envs
    (:data:`NUM_ENVS`) a batch of 320 frames per update is already larger, and shorter rollouts
    update more often. Until commit 2e36add the kit used B = 16, T = 20 (the same 320 frames); B = 32
    halves each frame's share of the per-step cost (Python, op dispatch, the master's LSTM step),
    which is what brings joint training to the 3k frames/s target on one core (docs/tuning.md,
    "Throughput"). The cost: 10, not 20, steps of lookahead before a rollout bootstraps from V,
    and the master's LSTM is back-propagated through 10 steps."""


# --------------------------------------------------------------------------- collecting


@dataclass
class Runner:
    """An env with its current observation and the policy's recurrent state, carried across
    rollouts (so that episodes run on through rollout boundaries)."""

    env: object
    obs: dict
    first: torch.Tensor
    """(B,) bool: ``obs`` starts an episode."""
    state: object
    ep_return: np.ndarray = field(default=None)
    ep_length: np.ndarray = field(default=None)

    @classmethod
    def start(cls, env, policy, obs: dict | None = None) -> Runner:
        """Reset ``env`` (unless ``obs`` is given) and start a fresh policy state."""
        obs = env.reset() if obs is None else obs
        B = env.num_envs
        return cls(env, obs, torch.ones(B, dtype=torch.bool), policy.initial_state(B),
                   np.zeros(B, dtype=np.float64), np.zeros(B, dtype=np.int64))


@dataclass
class Episodes:
    """Episodes that finished during a rollout (one entry each)."""

    success: list = field(default_factory=list)
    length: list = field(default_factory=list)
    ret: list = field(default_factory=list)
    L: list = field(default_factory=list)

    def extend(self, other: Episodes) -> None:
        for k in ("success", "length", "ret", "L"):
            getattr(self, k).extend(getattr(other, k))

    @property
    def count(self) -> int:
        return len(self.success)

    def success_rate(self) -> float:
        return float(np.mean(self.success)) if self.success else 0.0


@dataclass
class Rollout:
    """T steps of B envs (module docstring: the table of fields)."""

    reward: torch.Tensor
    done: torch.Tensor
    success: torch.Tensor
    value: torch.Tensor
    logp_step: torch.Tensor
    entropy_step: torch.Tensor
    logp_option: torch.Tensor
    entropy_option: torch.Tensor
    option: torch.Tensor
    decision: torch.Tensor
    sub_acted: torch.Tensor
    logp_sub: torch.Tensor
    bootstrap_value: torch.Tensor
    episodes: Episodes
    done_kl: torch.Tensor | None = None
    """(T, B) KL of the Done probability against the policy's prior (with graph), or None."""

    @property
    def num_frames(self) -> int:
        return self.reward.numel()


_STACKED = ("value", "logp_step", "entropy_step", "logp_option", "entropy_option", "option", "decision",
            "sub_acted", "logp_sub")


def collect_rollout(runner: Runner, policy, num_steps: int, generator: torch.Generator,
                    collision_penalty: float = 0.0) -> Rollout:
    """Step ``runner.env`` for ``num_steps`` with ``policy``; the rollout's log-probabilities,
    entropies and values carry the autograd graph that :func:`a2c_loss` back-propagates.
    ``collision_penalty`` is subtracted from the reward of every step whose MoveAhead the walls
    refused (``info["collided"]``; 0, the default, leaves the env's reward as it is).

    A policy with ``act_step`` / ``step_terms`` (the kit's two) draws every step's action without
    graph and keeps the step's inputs; ``step_terms`` then recomputes the whole rollout with graph
    in one batched pass (every layer but the LSTM's recurrence on all T·B rows at once; the same
    numbers as a per-step pass, tested). On one CPU thread the batched forward and its one
    backward cost less than T small graphs' backward (``docs/tuning.md``, "Throughput on the
    frozen features"). Any other policy's ``act`` returns an ``agents.core.PolicyOutput`` with
    graph per step, and those are stacked."""
    runner.state = runner.state.detach()  # truncated BPTT: gradients stop at the rollout start
    env = runner.env
    batched = hasattr(policy, "act_step")
    outs: list = []
    rewards, dones, successes = [], [], []
    episodes = Episodes()
    for _ in range(num_steps):
        if batched:
            out, runner.state = policy.act_step(runner.obs, runner.state, runner.first, generator)
        else:
            out, runner.state = policy.act(runner.obs, runner.state, runner.first, generator)
        runner.obs, reward, terminated, truncated, info = env.step(out.action.numpy())
        if collision_penalty:
            reward = reward - np.float32(collision_penalty) * info["collided"].astype(np.float32)
        done = terminated | truncated
        runner.ep_return += reward
        runner.ep_length += 1
        for k in np.flatnonzero(done):
            episodes.success.append(bool(info["success"][k]))
            episodes.length.append(int(runner.ep_length[k]))
            episodes.ret.append(float(runner.ep_return[k]))
            episodes.L.append(int(info["shortest_path_length"][k]))
        runner.ep_return[done] = 0.0
        runner.ep_length[done] = 0
        runner.first = torch.from_numpy(done.copy())  # the next obs starts a new episode (critical!)
        outs.append(out)
        rewards.append(torch.from_numpy(np.asarray(reward, dtype=np.float32)))
        dones.append(runner.first)
        successes.append(torch.from_numpy(np.asarray(info["success"], dtype=bool)))
    bootstrap = policy.value(runner.obs, runner.state, runner.first)
    if batched:
        stacked = policy.step_terms(outs)
    else:
        stacked = {k: torch.stack([getattr(o, k) for o in outs]) for k in _STACKED}
        if all(getattr(o, "done_kl", None) is not None for o in outs):
            stacked["done_kl"] = torch.stack([o.done_kl for o in outs])
    return Rollout(reward=torch.stack(rewards), done=torch.stack(dones), success=torch.stack(successes),
                   bootstrap_value=bootstrap.detach(), episodes=episodes, **stacked)


# --------------------------------------------------------------------------- advantages


def _np(x: torch.Tensor) -> np.ndarray:
    """A detached CPU tensor's numpy view (no copy). The advantage recursions below run in numpy:
    they are T sequential steps of a few elementwise ops on (B,) vectors, where each torch op's
    dispatch (a few µs) costs more than the arithmetic; the same float32 arithmetic in numpy
    takes a fifth of the time."""
    return x.detach().numpy()


def gae(reward: torch.Tensor, value: torch.Tensor, done: torch.Tensor, bootstrap_value: torch.Tensor,
        gamma: float, lam: float) -> torch.Tensor:
    """Generalised advantage estimates ``(T, B)`` from ``reward, value, done (T, B)`` and
    ``bootstrap_value (B,)``; ``done[t]`` cuts the return after step t."""
    r, v, boot = _np(reward), _np(value), _np(bootstrap_value)
    gamma, lam = np.float32(gamma), np.float32(lam)
    live = ~_np(done)
    adv = np.zeros_like(r)
    last = np.zeros_like(boot)
    next_value = boot
    for t in reversed(range(r.shape[0])):
        delta = r[t] + gamma * next_value * live[t] - v[t]
        last = delta + gamma * lam * live[t] * last
        adv[t] = last
        next_value = v[t]
    return torch.from_numpy(adv)


def option_rewards(reward: torch.Tensor, decision: torch.Tensor, done: torch.Tensor, gamma: float):
    """The master's reward: the sum of an option's rewards (discounted within the option).

    ``reward, decision, done (T, B)`` -> ``R, discount (T, B)``, non-zero only at decision steps
    t_k: ``R = Σ_{i<L} γ^i r_{t_k+i}`` over the option's L steps inside the rollout, and
    ``discount = γ^L`` (0 when the option's last step ended the episode). An option still running
    at the rollout's end is cut there. With ``gamma=1`` R is the plain sum.
    """
    R, disc = _option_rewards(_np(reward), _np(decision), _np(done), np.float32(gamma))
    return torch.from_numpy(R), torch.from_numpy(disc)


def _option_rewards(r: np.ndarray, dec: np.ndarray, done: np.ndarray, gamma: np.float32):
    T = r.shape[0]
    R, disc = np.zeros_like(r), np.zeros_like(r)
    acc_r = np.zeros_like(r[0])
    acc_d = np.ones_like(r[0])
    for t in reversed(range(T)):
        ends_here = done[t] | dec[t + 1] if t + 1 < T else np.ones_like(done[t])  # the option's last step
        acc_r = np.where(ends_here, r[t], r[t] + gamma * acc_r)
        acc_d = np.where(done[t], np.float32(0), np.where(ends_here, gamma, gamma * acc_d))
        R[t] = np.where(dec[t], acc_r, np.float32(0))
        disc[t] = np.where(dec[t], acc_d, np.float32(0))
    return R, disc


def option_advantages(reward, value, done, decision, bootstrap_value, gamma: float, lam: float) -> torch.Tensor:
    """GAE at the master's time scale ``(T, B)``, non-zero at decision steps only:
    ``A_k = R_k + γ^{L_k} V(s_{t_{k+1}}) - V(s_{t_k}) + λ γ^{L_k} A_{k+1}`` (semi-MDP TD errors of
    :func:`option_rewards`). The option cut at the rollout's end bootstraps from ``bootstrap_value``."""
    r, v, done, dec = _np(reward), _np(value), _np(done), _np(decision)
    T, lam = r.shape[0], np.float32(lam)
    R, disc = _option_rewards(r, dec, done, np.float32(gamma))
    adv = np.zeros_like(r)
    next_v, next_a = _np(bootstrap_value).copy(), np.zeros_like(r[0])
    for t in reversed(range(T)):
        if t + 1 < T:
            boundary = dec[t + 1] & ~done[t]
            next_v = np.where(boundary, v[t + 1], next_v)
            next_a = np.where(boundary, adv[t + 1], next_a)
        a = R[t] + disc[t] * next_v - v[t] + lam * disc[t] * next_a
        adv[t] = np.where(dec[t], a, np.float32(0))
    return torch.from_numpy(adv)


def route_to_subpolicies(option: torch.Tensor, sub_acted: torch.Tensor, num_options: int) -> torch.Tensor:
    """Which sub-policy produced each step: ``option, sub_acted (T, B)`` -> ``(T, B, K)`` bool,
    True at ``[t, b, k]`` iff sub-policy k chose the primitive action at step t of env b."""
    k = torch.arange(num_options)
    return (option.unsqueeze(-1) == k) & sub_acted.unsqueeze(-1)


# --------------------------------------------------------------------------- loss and update


def a2c_loss(rollout: Rollout, config: A2CConfig, num_options: int = 0) -> tuple[torch.Tensor, dict]:
    """The actor-critic loss of one rollout (module docstring) and its logged parts.

    ``num_options > 0`` also logs each sub-policy's policy loss and step count (routing).
    """
    r = rollout
    adv = gae(r.reward, r.value, r.done, r.bootstrap_value, config.gamma, config.gae_lambda)
    if r.decision.any():
        adv_opt = option_advantages(r.reward, r.value, r.done, r.decision, r.bootstrap_value, config.gamma,
                                    config.gae_lambda)
    else:  # a flat policy: no options, no option advantages
        adv_opt = torch.zeros_like(r.reward)
    n = r.reward.numel()
    returns = adv + r.value.detach()
    # Per-step choices: the Done head (φ; a flat policy's whole action) and the move of the
    # sub-policy that acted (θ_o), which is routed to that sub-policy.
    loss_step = -((r.logp_step - r.logp_sub) * adv).sum() / n
    loss_sub = torch.zeros(())
    stats = {}
    if num_options:
        route = route_to_subpolicies(r.option, r.sub_acted, num_options).float()  # (T, B, K)
        per_sub = -(route * (r.logp_sub * adv).unsqueeze(-1)).sum((0, 1)) / n  # (K,)
        loss_sub = per_sub.sum()
        stats["losses/subpolicy"] = per_sub.detach().tolist()
        stats["charts/subpolicy_steps"] = route.sum((0, 1)).long().tolist()
    else:
        loss_sub = -(r.logp_sub * adv).sum() / n
    loss_option = -(r.logp_option * adv_opt).sum() / n
    loss_policy = loss_step + loss_sub + loss_option
    entropy = (r.entropy_step.sum() + r.entropy_option.sum()) / n
    loss_value = 0.5 * ((returns - r.value) ** 2).mean()
    loss = loss_policy - config.entropy_coef * entropy + config.value_coef * loss_value
    if config.done_kl_coef and r.done_kl is not None:
        done_kl = r.done_kl.mean()
        loss = loss + config.done_kl_coef * done_kl
        stats["losses/done_kl"] = float(done_kl.detach())
    stats.update({
        "losses/policy": float(loss_policy.detach()),
        "losses/option": float(loss_option.detach()),
        "losses/value": float(loss_value.detach()),
        "losses/entropy": float(entropy.detach()),
        "losses/total": float(loss.detach()),
        "charts/mean_reward": float(r.reward.mean()),
        "charts/decisions": int(r.decision.sum()),
    })
    return loss, stats


def make_adam(params, lr: float = 1e-3, **kwargs) -> torch.optim.Adam:
    """``torch.optim.Adam`` with its fused kernel (``fused=True``: one pass over every parameter
    instead of a dozen small ops per tensor; the same update up to float rounding). On one CPU
    thread the step of the hierarchical policy's 0.37M parameters drops from ~3.8 to ~1 ms, a
    large share of an update on frozen features. ``params``: tensors or param groups."""
    return torch.optim.Adam(params, lr=lr, fused=True, **kwargs)


def apply_gradients(loss: torch.Tensor, optimizer, params=None, max_grad_norm: float | None = None) -> float | None:
    """The kit's one gradient step: zero the gradients of ``optimizer`` (one, or a list stepped
    together: φ's and θ̃'s in Algorithm 1's joint period), backward, clip the gradient norm of
    ``params`` to ``max_grad_norm`` (None: no clipping), step each optimizer. Returns the norm
    before clipping (None without clipping)."""
    optimizers = [optimizer] if isinstance(optimizer, torch.optim.Optimizer) else list(optimizer)
    for opt in optimizers:
        opt.zero_grad(set_to_none=True)
    loss.backward()
    norm = None if max_grad_norm is None else float(torch.nn.utils.clip_grad_norm_(params, max_grad_norm))
    for opt in optimizers:
        opt.step()
    return norm


def a2c_update(policy, optimizer, rollout: Rollout, config: A2CConfig, params=None,
               num_options: int | None = None) -> dict:
    """The kit's one A2C update step on a collected ``rollout``: :func:`a2c_loss`, then
    :func:`apply_gradients` (zero, backward, clip the norm of ``params`` to
    ``config.max_grad_norm``, step ``optimizer``: one, or a list stepped together). ``params``
    default to every parameter the optimizers step; ``num_options`` to ``policy.num_options``
    (0 for a flat policy). Every training loop updates through it (meta-testing, the baselines,
    ICM); returns the logged losses."""
    K = getattr(policy, "num_options", 0) if num_options is None else num_options
    loss, stats = a2c_loss(rollout, config, K)
    if params is None:
        optimizers = [optimizer] if isinstance(optimizer, torch.optim.Optimizer) else list(optimizer)
        params = [p for opt in optimizers for g in opt.param_groups for p in g["params"]]
    apply_gradients(loss, optimizer, params, config.max_grad_norm)
    return stats
