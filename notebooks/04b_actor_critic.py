# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.6
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 4b. The actor-critic every agent trains with
#
# Every policy in the kit — the generator's learners, ULTRA's master φ and sub-policies θ during
# meta-training, every baseline, every meta-testing master — is trained by one algorithm:
# **advantage actor-critic** (`ultra_lite/algos/a2c.py`). The paper trains with A3C (Mnih et al.,
# 2016), the asynchronous version, following SAVN; the kit steps B environments in lockstep in one
# process and applies one gradient step per batch (A2C). The objective is the same; only the
# asynchrony is gone.
#
# This notebook takes the loss apart: the policy-gradient term and its **advantage**, the
# **critic** and its value loss, **GAE**, the **entropy** term, and the arithmetic of why an
# entropy bonus on the Done action once made agents stop at once. Notebook 4 showed the options;
# the option-level advantage of its exercise 4.4 is GAE at the master's time scale.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np
import torch

import ultra_lite  # noqa: F401
from ultra_lite.agents import FlatLSTMPolicy
from ultra_lite.algos.a2c import A2CConfig, Runner, a2c_loss, apply_gradients, collect_rollout, gae, make_adam
from ultra_lite.algos.done_arithmetic import break_even_success, done_entropy_bias, plan_return
from ultra_lite.envs.batched import BatchedImageGoalEnv
from ultra_lite.envs.tasks import REWARD_STEP, REWARD_SUCCESS
from ultra_lite.exercises import budget
from ultra_lite.provenance import setup_torch

setup_torch()
BUDGET = budget()
BUDGET

# %% [markdown]
# ## The objective
#
# A policy $\pi_\vartheta(a \mid s, g)$ (ϑ: whichever parameters are being trained) should
# maximise the expected discounted return $J = \mathbb{E}\,[\sum_t \gamma^t r_t]$. The
# policy-gradient theorem turns its gradient into an average over the agent's own steps:
#
# $$\nabla J = \mathbb{E}\big[\nabla \log \pi(a_t \mid s_t, g)\; A_t\big],\qquad
#   A_t = \hat R_t - V(s_t, g)$$
#
# where $\hat R_t$ is an estimate of the return from step t and $V$ a **critic**: a learned
# estimate of that return, subtracted as a *baseline*. Subtracting anything that does not depend
# on the action leaves the gradient's expectation unchanged and, when it is close to the return,
# shrinks its variance a great deal. $A_t$, the **advantage**, says how much better the step
# went than the critic expected: positive advantages make the action more likely.
#
# The kit minimises, as means over the T·B steps of a rollout,
#
# $$L = \underbrace{-\log \pi(a_t)\, A_t}_{\text{actor}}
#   \;+\; c_v\, \tfrac12\,\big(\hat R_t - V(s_t)\big)^2 \;-\; c_{\text{ent}}\, H\big[\pi(\cdot \mid s_t)\big]$$
#
# with $A_t$ treated as a constant in the actor term (the critic is trained by its own term only)
# and SAVN's settings: γ, c_v, c_ent and the gradient clip below.

# %%
config = A2CConfig()
print({k: getattr(config, k) for k in ("gamma", "gae_lambda", "entropy_coef", "value_coef", "max_grad_norm",
                                       "rollout_steps")})

# %% [markdown]
# ## Advantages: from one-step TD errors to GAE
#
# Which $\hat R_t$? The **TD error** $\delta_t = r_t + \gamma V(s_{t+1}) - V(s_t)$ uses one real
# reward and then trusts the critic (low variance, biased when V is wrong); the full discounted
# return to the rollout's end, bootstrapped there by $V(s_T)$, trusts the critic only at the end
# (unbiased up to that, high variance). **GAE** (Schulman et al., 2016) interpolates with λ:
#
# $$A_t^{\text{GAE}(\gamma,\lambda)} = \sum_{i \ge 0} (\gamma\lambda)^i\, \delta_{t+i}
#   = \delta_t + \gamma\lambda\, A_{t+1}$$
#
# λ = 0 gives the TD error, λ = 1 the bootstrapped return minus V. An episode's end (`done[t]`)
# cuts both sums: nothing after a Done belongs to this episode. A toy rollout of one env, T = 6,
# with a success (+5) at step 3 and a new episode after it:

# %%
reward = torch.tensor([[REWARD_STEP], [REWARD_STEP], [REWARD_STEP], [REWARD_SUCCESS], [REWARD_STEP], [REWARD_STEP]])
done = torch.tensor([[False], [False], [False], [True], [False], [False]])
value = torch.tensor([[1.0], [1.5], [2.5], [4.0], [0.5], [0.4]])
bootstrap = torch.tensor([0.3])
print("reward:", reward[:, 0].tolist(), "| done:", done[:, 0].tolist())
for lam in (0.0, 0.95, 1.0):
    print(f"λ = {lam:4}: A =", gae(reward, value, done, bootstrap, gamma=0.99, lam=lam)[:, 0].numpy().round(3))

# %% [markdown]
# At λ = 0 each advantage is one TD error; at λ = 1 the advantage of step 0 is the discounted
# sum of the rewards up to the success, minus V(s_0); after the Done at step 3 the advantages
# start again from the bootstrap value. The kit uses SAVN's λ = 1 (`gae_lambda` above): with
# rollouts of T = 10 steps the sum is never longer than 10 terms, which already bounds its
# variance.
#
# The same recursion, written out for λ = 1 and this toy rollout, by hand:

# %%
g, R, manual = 0.99, float(bootstrap[0]), []
for t in reversed(range(6)):
    R = float(reward[t, 0]) + (0.0 if done[t, 0] else g * R)
    manual.append(R - float(value[t, 0]))
print("by hand :", np.round(manual[::-1], 3))
print("gae(λ=1):", gae(reward, value, done, bootstrap, gamma=g, lam=1.0)[:, 0].numpy().round(3))

# %% [markdown]
# ## The critic's target, and why A is detached
#
# The value loss regresses $V(s_t)$ on $\hat R_t = A_t + V(s_t)$ (with V's value, not its
# graph). In the actor term $A_t$ is a constant: if its graph were kept, minimising
# $-\log\pi \cdot A$ would also push V *down* wherever $\log \pi < 0$ (always), a gradient the
# critic must not get. Exercise 2 checks exactly that.

# %% [markdown]
# ## One real update
#
# `collect_rollout` steps B image-goal environments for T steps with a flat LSTM policy and keeps
# every step's log-probability, entropy and value with their autograd graph; `a2c_loss` builds L;
# `apply_gradients` clips and steps Adam. A few updates on one kitchen, the logged parts of L:

# %%
env = BatchedImageGoalEnv(["kitchen_00"], num_envs=8, seed=0, max_steps=50)
policy = FlatLSTMPolicy(goal="image", generator=torch.Generator().manual_seed(0))
opt = make_adam(policy.parameters(), lr=7e-4)
runner, gen = Runner.start(env, policy), torch.Generator().manual_seed(1)
UPDATES = BUDGET.pick(default=60, ci=4)
log = []
for _ in range(UPDATES):
    rollout = collect_rollout(runner, policy, num_steps=config.rollout_steps, generator=gen)
    loss, stats = a2c_loss(rollout, config)
    stats["grad_norm"] = apply_gradients(loss, opt, list(policy.parameters()), config.max_grad_norm)
    log.append(stats)
print({k: round(v, 4) for k, v in log[0].items() if isinstance(v, float)})

# %%
fig, axes = plt.subplots(1, 3, figsize=(12, 2.8))
for ax, key in zip(axes, ("losses/policy", "losses/value", "losses/entropy")):
    ax.plot([s[key] for s in log], lw=1.2)
    ax.set_title(key.split("/")[1]), ax.set_xlabel("update")
fig.tight_layout()
print(f"entropy of the moves at the first update {log[0]['losses/entropy']:.4f}, last {log[-1]['losses/entropy']:.4f}; "
      f"uniform over five moves: ln 5 = {np.log(5):.4f}")

# %% [markdown]
# These curves are of a few hundred frames, nothing more: the actor term hovers around zero
# (advantages are centred by the critic), the value loss moves as the critic fits the step costs
# and the rare success, and the entropy — the moves' entropy only, see below — starts at its
# maximum, the uniform distribution's ln 5 (printed), and falls only as the policy commits. Real training
# takes millions of frames (notebooks 6–8).

# %% [markdown]
# ## The entropy term
#
# $-c_{\text{ent}} H$ rewards uncertainty: it keeps the policy from committing to one action
# before the advantages have said which is right. Its gradient pushes every distribution towards
# uniform. For the five moves that is the intended effect. For **Done** it is not: the kit's
# policies decide Done with a Bernoulli head (the master's, in ULTRA), and a Bernoulli's entropy
# is largest at P(Done) = 1/2. With $p = \sigma(z)$, the bonus's gradient on the logit is
# $c\,p(1-p)\ln\frac{1-p}{p}$, while an advantage A given to Done contributes $A\,p(1-p)$; so
# the bonus acts exactly like adding
#
# $$b(p) = c_{\text{ent}} \ln\frac{1-p}{p}$$
#
# to Done's advantage at every step (`done_arithmetic.done_entropy_bias`): positive for every
# p < 1/2, and larger the rarer Done is.

# %%
step_cost = -REWARD_STEP
for p in (1 / 6, 0.05, 0.02):
    b = done_entropy_bias(p, config.entropy_coef)
    print(f"P(Done) = {p:.3f}: bias {b:+.4f} per step = {b / step_cost:.1f} x the step cost {step_cost}")

# %% [markdown]
# ## The Done-collapse arithmetic in one place
#
# Is exploring worth it? At some pose a Done now succeeds with probability $p_{now}$; the plan
# "k more moves, then Done" has a Done that succeeds with probability q. Each move pays the step
# cost, a failed Done too, a successful Done +5:
#
# $$\text{plan}(k, q) = \sum_{i<k}\gamma^i r_{\text{step}} + \gamma^k\big(q\, r_{\text{succ}} +
#   (1-q)\, r_{\text{step}}\big), \qquad \text{stop} = p_{now}\, r_{\text{succ}} + (1-p_{now})\,
#   r_{\text{step}} + b$$
#
# The **break-even** q at which the two are equal is what exploring must reach before it pays
# (`done_arithmetic.break_even_success`). With the bias b of an entropy bonus on Done, and
# without it:

# %%
ks = np.arange(0, 41)
fig, ax = plt.subplots(figsize=(7, 3.2))
for p, style in ((None, "-"), (1 / 6, "--"), (0.02, ":")):
    bonus = 0.0 if p is None else done_entropy_bias(p, config.entropy_coef)
    q = [break_even_success(int(k), bonus=bonus, gamma=config.gamma) for k in ks]
    ax.plot(ks, q, style, label="no entropy on Done" if p is None else f"entropy on Done, P(Done) = {p:.2f}")
ax.set_xlabel("k, moves before Done"), ax.set_ylabel("break-even success probability q"), ax.legend(fontsize=8)
q10 = {name: break_even_success(10, bonus=b, gamma=config.gamma)
       for name, b in (("none", 0.0), ("p=0.02", done_entropy_bias(0.02, config.entropy_coef)))}
print({k: round(v, 4) for k, v in q10.items()}, "| plan(10, q=0):", round(plan_return(10, 0.0, config.gamma), 4))

# %% [markdown]
# Read the printed numbers: ten moves, then a Done, pay off once that Done succeeds with the
# printed probability; with the bias of P(Done) = 0.02 the bar is higher, by the bias divided by
# $\gamma^{10}(r_{\text{succ}} - r_{\text{step}})$. Where a policy that cannot yet recognise its
# target falls short of the bar, the gradient first teaches it to stop, and a bonus that favours
# stopping at every step makes that lesson stick: training episodes collapse to a
# few steps. Notebook 12 measures how often random moves reach a succeeding Done. The kit
# therefore takes the entropy of the **moves only** (`a2c.py`, "Entropy"; `agents.core.move_entropy`
# for the flat policy), never of Done; P(Done) then moves only with the advantage. Notebook 12
# takes the measured side of this story.

# %% [markdown]
# ## Where the master and the sub-policies come in
#
# For the hierarchical policy (notebook 4) the same loss has three actor terms: the Done head and
# each sub-policy's move get the per-step advantage $A_t$ (the move's gradient routed to the
# sub-policy that acted), and the master's option choice gets the option-level advantage of
# exercise 4.4, GAE over options with $\gamma^{L_k}$ bootstrapping. The critic is the master's;
# the entropy is that of the moves and of the option choice.

# %% [markdown]
# ## Summary
#
# * A2C minimises $-\log\pi \cdot A + c_v \frac12 (\hat R - V)^2 - c_{\text{ent}} H$ over a
#   (T, B) rollout, with A a constant in the actor term.
# * GAE(γ, λ) sums TD errors with weights $(\gamma\lambda)^i$; λ = 0 is the TD error, λ = 1 the
#   bootstrapped return minus V; a Done cuts the sum. The kit uses λ = 1 over T = 10 steps.
# * The entropy bonus on a Bernoulli Done acts like adding $c\ln\frac{1-p}{p}$ to Done's
#   advantage; it raised the bar exploring had to clear, so the kit takes the entropy of the
#   moves only.
#
# ## Exercises
#
# **4b.1 Predict, then run: GAE by hand.** Before you write any code, predict on paper: for the
# toy rollout above at λ = 0, which step has the largest advantage, and is any advantage of a step
# that ends an episode touched by the bootstrap value? Then write `gae_by_hand(reward, value, done,
# bootstrap_value, gamma, lam)` for `(T, B)` float tensors `reward, value`, a `(T, B)` bool `done`
# and a `(B,)` `bootstrap_value`, return the `(T, B)` advantages, and check your prediction against
# its output. *Judged by the advantages, on rollouts drawn afresh for the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* At λ = 0 each advantage is one TD error; the sum over later steps only enters as λ
# grows, and a Done stops it.
#
# <details><summary>Hint 2: the method</summary>
#
# Go backwards in t. Keep the "next value" (the bootstrap at the end) and the running advantage;
# where `done[t]` the next value and the running advantage both count zero.
#
# <details><summary>Hint 3: the code</summary>
#
# `live = ~done[t]`, `delta = r[t] + γ · next_value · live − v[t]`, `A[t] = delta + γ λ · live ·
# A[t+1]`, then `next_value = v[t]`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def gae_by_hand(reward, value, done, bootstrap_value, gamma, lam):
    """(T, B) advantages GAE(gamma, lam); done[t] ends the episode after step t."""
    # YOUR CODE HERE
    raise NotImplementedError

# %%
from ultra_lite.exercises import check_gae_by_hand  # noqa: E402

check_gae_by_hand(gae_by_hand)

# %% [markdown]
# **4b.2 The actor-critic loss.** Write `actor_critic_loss(logp, value, returns, entropy,
# value_coef, entropy_coef)` for `(T, B)` tensors (`logp` and `value` carry a graph): return the
# scalar $L$ above, with $A = \hat R - V$. The check also looks at the gradients: the actor term
# must not train the critic.
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Three terms: the policy gradient, the critic's regression and the entropy bonus; the
# advantage must not train the critic through the actor term.
#
# <details><summary>Hint 2: the method</summary>
#
# The advantage is the return minus the value, detached; the actor term is −mean(log π · A), the
# critic's ½ mean squared error scaled by `value_coef`, the entropy's mean scaled by `entropy_coef`
# and subtracted.
#
# <details><summary>Hint 3: the code</summary>
#
# `adv = (returns - value).detach()`; then `-(logp * adv).mean() + value_coef * 0.5 * ((returns -
# value) ** 2).mean() - entropy_coef * entropy.mean()`. Without `.detach()` the actor term sends a
# gradient into V.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def actor_critic_loss(logp, value, returns, entropy, value_coef, entropy_coef):
    """The scalar A2C loss: actor (A = returns - value, a constant), value and entropy terms."""
    # YOUR CODE HERE
    raise NotImplementedError

# %%
from ultra_lite.exercises import check_actor_critic_loss  # noqa: E402

check_actor_critic_loss(actor_critic_loss)

# %% [markdown]
# **4b.3 Derive, then run.** Suppose every TD error of a rollout is the same number δ: T steps, no
# episode end in them. Derive the first step's GAE advantage $A_0$ in closed form as a function of
# δ, γ, λ and T, and write `gae_constant_delta(delta, gamma, lam, T)`; then check it against
# `gae_by_hand` (or the kit's GAE) on a rollout you build so that every δ_t = δ. What does it
# become as T grows, and what does that say about how far λ < 1 lets the advantage look ahead?
# *Judged by a number, at inputs drawn afresh for the grade; the check also runs the kit's GAE.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* With no Done, $A_0 = \sum_l (\gamma\lambda)^l \delta_l$ over the rollout's steps.
#
# <details><summary>Hint 2: the method</summary>
#
# All the δ_l are equal, so $A_0$ is δ times a finite geometric series in γλ with T terms; treat
# γλ = 1 on its own (T terms of 1).
#
# <details><summary>Hint 3: the code</summary>
#
# `x = gamma * lam` / `return delta * T if x == 1 else delta * (1 - x ** T) / (1 - x)`. As T grows
# it tends to δ / (1 − γλ): the advantage looks about 1 / (1 − γλ) steps ahead.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def gae_constant_delta(delta, gamma, lam, T):
    """T steps, no episode end, every TD error delta. Returns the first step's GAE advantage (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError

# %%
from ultra_lite.exercises import check_gae_constant_delta  # noqa: E402

check_gae_constant_delta(gae_constant_delta)
