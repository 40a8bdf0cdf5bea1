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
# # 3. The task generator and its reward (Eq. 3)
#
# Meta-training in ULTRA needs tasks, and nobody labels them. A second agent, the **task
# generator** $\pi^G_\mu$, makes them up (Section 3.3): it starts at $s_0$, walks, and stops at
# $s_T$; its view $o_T$ there becomes the goal image, and the task for the meta-learner is
# *"from $s_0$, reach the place that looks like $o_T$"*.
#
# What walk should it take? The paper rewards it with
#
# $$R_G = \underbrace{k\,(1 - r)}_{\text{success}} \;-\; \underbrace{\lambda\, n}_{\text{step efficiency}}
# \;+\; \underbrace{\eta \sum_{s_t \in \tau} \sum_{\pi' \in \Pi} D_{KL}\big(\pi'(\cdot|s_t)\,\|\,\pi(\cdot|s_t)\big)}_{\text{diversity}}
# \qquad \text{(Eq. 3)}$$
#
# with $r$ the meta-learner's success rate on the task, $n$ the generator's number of actions,
# and $\Pi$ its last four policies. This notebook takes the three terms one at a time, and then
# trains the generator with different weights $k, \lambda, \eta$ to see what each does to the
# tasks it proposes.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np
import torch

import ultra_lite  # noqa: F401
from ultra_lite.agents import STOP, GeneratorPolicy
from ultra_lite.agents.core import categorical_kl
from ultra_lite.algos.task_generator import (
    PolicyHistory,
    diversity_kl,
    generator_reward,
    generator_rollout,
    generator_update,
)
from ultra_lite.envs.scene_cache import get_runtime
from ultra_lite.exercises import budget
from ultra_lite.provenance import setup_torch
from ultra_lite.algos.ultra import MetaTrainConfig
from ultra_lite.viz.scene_drawing import draw_scene
from ultra_lite.world import GRID

setup_torch()  # one torch thread, flushed denormals (docs/design.md: both matter on this CPU)
BUDGET = budget()
BUDGET

# %% [markdown]
# ## The generator's walk
#
# $\pi^G_\mu$ sees its own 64×64 view and the fraction of its step cap already used (without it, a
# memoryless walker could not learn "walk about n steps, then stop"). Its network scores the five
# movement actions and **Stop**; the walk takes one of those it may (below). A fresh generator,
# near-uniform over the actions its walk may take, stops with probability 1/4 at each step once it
# has left its start, so its first tasks are short: the curriculum starts easy by construction.
#
# Two decisions of the kit where the paper is silent (`MetaTrainConfig`'s docstrings,
# `docs/design.md`, "What makes Algorithm 1 ask for skills"): in Algorithm 1 the walk has **no
# LookUp / LookDown** (image-goal success ignores the horizon, so a look asks nothing of the
# learner), and **Stop is not allowed while the walker stands at its start's position** (a target
# that differs from the start only in heading asks for a turn in place). With every action allowed,
# 16-57 % of the targets sat at the start and gave 87-99 % of all meta-training successes: θ learnt
# to turn and tilt, not to move. `generator_rollout` applies both rules by default (`looks=True,
# stop_at_start=True` give the walk as first written), and Algorithm 1's generator starts with
# P(Stop) = 0.5 (`generator_stop_prior`), so its first tasks are one or two actions away.

# %%
runtime = get_runtime("living_room_00")  # scene + pose graph + camera + image cache
scene, graph = runtime.scene, runtime.graph
i, j = graph.positions[len(graph.positions) // 2]
s0 = graph.index((i * GRID, j * GRID, 0, 0))

mu = GeneratorPolicy(max_steps=30, generator=torch.Generator().manual_seed(0))
print(f"π_μ^G: {sum(p.numel() for p in mu.parameters()):,} parameters; actions 0-4 = moves, {STOP} = Stop; cap {mu.max_steps}")

gen = torch.Generator().manual_seed(0)
walks = [generator_rollout(mu, runtime, s0, gen) for _ in range(20)]
print("steps n of 20 walks:", [w.num_steps for w in walks])
print("the first task:", walks[0].task)


# %%
def draw_walks(ax, walks, title, cmap="Blues"):
    draw_scene(ax, scene)
    colors = plt.get_cmap(cmap)(np.linspace(0.35, 1.0, len(walks)))
    for w, c in zip(walks, colors):
        xy = graph.poses[w.pose_indices, :2] * GRID
        ax.plot(xy[:, 0], xy[:, 1], color=c, lw=1.8, zorder=6)
        ax.scatter(*xy[-1], color=c, edgecolors="black", s=25, zorder=7)
    ax.scatter(i * GRID, j * GRID, s=120, c="tab:green", edgecolors="black", zorder=8)
    ax.set_title(title, fontsize=10)


longest = max(walks, key=lambda w: w.num_steps)
fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), gridspec_kw={"width_ratios": [1.4, 0.7, 0.7]})
draw_walks(axes[0], walks, "20 walks of a fresh generator from s_0 (green)")
axes[1].imshow(runtime.images([longest.pose_indices[0]])[0]); axes[1].set_title("o_0: the view at s_0")
axes[2].imshow(runtime.images([longest.pose_indices[-1]])[0]); axes[2].set_title(f"o_T = o*, the goal ({longest.num_steps} steps)")
axes[1].axis("off"); axes[2].axis("off");

# %% [markdown]
# Each walk records its states, the log-probabilities of its actions (with their autograd graph,
# for REINFORCE) and the task's true difficulty: `distance`, the fewest actions from $s_0$ to
# $s^*$'s position and heading (the image-goal success test). A walk of 12 steps that comes back
# near its start is an easy task; `distance` knows that, `num_steps` does not.

# %%
print([(w.num_steps, w.distance) for w in walks])

# %% [markdown]
# ## Eq. 3, term by term
#
# `generator_reward(success_rate, num_steps, kl, k, lam, eta)` returns the three terms and their
# sum. The kit's defaults (the paper gives none; `MetaTrainConfig` says why each was chosen):

# %%
cfg = MetaTrainConfig()
print(f"k = {cfg.k}, λ = {cfg.lam}, η = {cfg.eta}, |Π| = {cfg.history}, step cap = {cfg.generator_max_steps}")
for r, n, kl in ((1.0, 3, 0.0), (0.2, 3, 0.0), (0.2, 20, 0.0), (0.2, 20, 2.0)):
    terms = generator_reward(r, n, kl, cfg.k, cfg.lam, cfg.eta)
    print(f"r={r:.1f} n={n:2d} KL={kl:.1f}:  k(1-r)={terms.success_term:+.3f}  -λn={terms.step_term:+.3f}  "
          f"ηKL={terms.diversity_term:+.3f}  R_G={terms.total:+.3f}")

# %% [markdown]
# **Success**, $R_f = k(1-r)$ (Eq. 1): the generator is paid for tasks the meta-learner *fails*.
# Alone, it would make impossible tasks.
#
# **Step efficiency**, $-\lambda n$: every action costs. Alone, it would make no task at all. Together
# they ask for *the easiest task the meta-learner cannot yet complete*: one more step is worth
# taking only if it lowers $r$ by more than $\lambda/k$.
#
# Suppose the meta-learner solves tasks up to a distance $c$ (its "reach") and fails beyond, with
# a soft edge: $r(d) = 1/(1 + e^{(d - c)/w})$. If the generator needs about $n = d$ steps for a
# task of distance $d$, its expected reward is $k(1 - r(d)) - \lambda d$. Where is its maximum?

# %%
d = np.arange(0, 31)


def success_curve(d, reach, width=1.5):
    return 1 / (1 + np.exp((d - reach) / width))


fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
for lam in (0.005, 0.02, 0.05):
    R = 1.0 * (1 - success_curve(d, reach=6)) - lam * d
    axes[0].plot(d, R, label=f"λ = {lam}")
    axes[0].scatter(d[R.argmax()], R.max(), zorder=5)
axes[0].plot(d, success_curve(d, reach=6), "k:", label="r(d), reach 6")
axes[0].set_xlabel("task distance d"); axes[0].set_ylabel("k(1 - r) - λd  (k = 1)")
axes[0].set_title("the step cost pulls the best task back to the learner's edge", fontsize=10)
axes[0].legend(fontsize=8)
reaches = np.arange(2, 21)
for lam in (0.005, 0.02, 0.05):
    best = [d[(1 - success_curve(d, c) - lam * d).argmax()] for c in reaches]
    axes[1].plot(reaches, best, marker="o", ms=3, label=f"λ = {lam}")
axes[1].plot(reaches, reaches, "k:", label="d = reach")
axes[1].set_xlabel("the learner's reach c"); axes[1].set_ylabel("best task distance")
axes[1].set_title("as the learner improves, the best task moves out: a curriculum", fontsize=10)
axes[1].legend(fontsize=8);

# %% [markdown]
# **Diversity**, $\eta \sum_{s_t\in\tau}\sum_{\pi'\in\Pi} D_{KL}(\pi'(\cdot|s_t)\,\|\,\pi(\cdot|s_t))$ (Eq. 2):
# on the states of *this* walk, how differently do the last four generators (kept as parameter
# snapshots in `PolicyHistory`) act from the current one? The generator is paid for changing its
# behaviour, which pushes it to explore new directions instead of proposing the same task again.
#
# `diversity_kl` evaluates it state by state. With Π holding the policy itself the KL is zero;
# after a few updates it is not:

# %%
history = PolicyHistory(maxlen=4)
history.append(mu)
walk = walks[0] if walks[0].num_steps > 2 else longest
print("Π = [μ]:            KL per state", diversity_kl(mu, history, walk.images, walk.step_frac).numpy().round(4))
opt = torch.optim.Adam(mu.parameters(), lr=1e-3)
for _ in range(3):  # three updates rewarded by a made-up success rate
    w = generator_rollout(mu, runtime, s0, gen)
    generator_update(mu, opt, w, diversity_kl(mu, history, w.images, w.step_frac), 0.3, cfg.k, cfg.lam, cfg.eta)
    history.append(mu)
kl = diversity_kl(mu, history, walk.images, walk.step_frac)
print(f"after 3 updates:    KL per state {kl.numpy().round(4)}  (|Π| = {len(history)}; the newest snapshot is μ itself)")

# %% [markdown]
# One thing the formula hides: the KL is *summed over the walk's states*, so it also pays for
# length. A large η can outweigh λ and make walks long again. We will see it below.
#
# ## Training the generator: what each weight does
#
# In ULTRA, $r$ comes from the meta-learner actually training on each task (notebook 6). To see the
# generator's side alone, we replace the meta-learner by the soft-edged success curve above with a
# fixed reach of 6 actions, and train $\pi^G_\mu$ with `generator_update` (REINFORCE with a learned
# baseline on Eq. 3, exactly as Algorithm 1 does, line 20) under different weights.

# %%
UPDATES = BUDGET.pick(default=150, ci=6)


def train_generator(k=1.0, lam=0.02, eta=0.05, reach=6.0, updates=UPDATES, seed=0):
    """Train a fresh generator against a simulated learner; returns per-task steps, distance, target."""
    gen = torch.Generator().manual_seed(seed)
    mu = GeneratorPolicy(30, generator=torch.Generator().manual_seed(seed))
    opt = torch.optim.Adam(mu.parameters(), lr=1e-3)
    history = PolicyHistory(4)
    log = {"steps": [], "distance": [], "target": [], "walks": []}
    for _ in range(updates):
        walk = generator_rollout(mu, runtime, s0, gen)  # Algorithm 1, line 5
        r = float(success_curve(walk.distance, reach))  # stand-in for the meta-learner's success rate
        kl = diversity_kl(mu, history, walk.images, walk.step_frac)  # Eq. 2 over τ and Π
        generator_update(mu, opt, walk, kl, r, k, lam, eta)  # Eq. 3 + REINFORCE (line 20)
        history.append(mu)  # lines 21-24
        log["steps"].append(walk.num_steps)
        log["distance"].append(walk.distance)
        log["target"].append(tuple(graph.poses[walk.pose_indices[-1], :2]))
        log["walks"].append(walk)
    return log


# %%
def smooth(x, w=15):
    x = np.asarray(x, dtype=float)
    return np.array([x[max(0, t - w + 1):t + 1].mean() for t in range(len(x))])


sweeps = {
    "λ (step cost)": [dict(lam=lam, eta=0.0) for lam in (0.0, 0.02, 0.1)],
    "k (success scale)": [dict(k=k, lam=0.02, eta=0.0) for k in (0.3, 1.0, 3.0)],
    "η (diversity)": [dict(lam=0.02, eta=eta) for eta in (0.0, 5.0, 20.0)],
}
runs = {name: [(s, train_generator(**s)) for s in settings] for name, settings in sweeps.items()}

# %%
fig, axes = plt.subplots(2, 3, figsize=(14, 6.5), sharex=True)
for col, (name, results) in enumerate(runs.items()):
    for settings, log in results:
        label = ", ".join(f"{key}={val}" for key, val in settings.items())
        axes[0, col].plot(smooth(log["steps"]), label=label)
        axes[1, col].plot(smooth(log["distance"]), label=label)
    axes[0, col].set_title(f"varying {name}", fontsize=10)
    axes[0, col].legend(fontsize=7)
axes[0, 0].set_ylabel("walk length n (moving avg.)")
axes[1, 0].set_ylabel("task distance (moving avg.)")
for ax in axes[1]:
    ax.set_xlabel("generator update (task)")
fig.suptitle("the proposed tasks under different weights of Eq. 3 (simulated learner of reach 6)", y=1.0);

# %% [markdown]
# What to look for (your numbers will differ a little with the seed):
#
# * **λ**: with no step cost the walks grow to the cap (a long walk is never worse); a large λ
#   makes the generator stop at once (n = 0, a trivial task); in between it settles on short walks.
# * **k** scales the success term against the step cost: a larger k makes failure worth more
#   steps, so tasks get longer. Only the ratio λ/k matters, up to the size of the diversity term.
# * **η**: a large η pays per state visited, so it lengthens walks even at λ = 0.02 — and the walks
#   wander (long n, modest distance). A small η barely changes the curves: it is a tie-breaker.
#
# All runs share a seed, so their first tasks are the same; they part as the rewards differ.
#
# **Why λ = 0.02 collapses here although the theory plot puts its best task far out.** The plot
# above shows where the expected reward $k(1 - r(d)) - \lambda d$ is *largest*; a REINFORCE
# generator only climbs its *local* slope from where it is. Well below the learner's reach,
# $1 - r(d)$ is nearly 0, so the first steps earn almost nothing and each costs λ: near d = 0 the
# reward is flat, even falling, before it rises towards the maximum. The numbers, for reach 6 and
# λ = 0.02, and what the λ = 0.02 run above ended with:

# %%
R_002 = 1.0 * (1 - success_curve(d, reach=6)) - 0.02 * d
dip = int(R_002[: R_002.argmax()].argmin())
print(f"R(0) = {R_002[0]:+.3f}; R falls to {R_002[dip]:+.3f} at d = {dip}, then rises to its maximum "
      f"{R_002.max():+.3f} at d = {int(R_002.argmax())}")
lam_runs = dict((s_["lam"], log) for s_, log in runs["λ (step cost)"])
print(f"λ = 0.02 run: mean walk length n over the last 20 tasks {np.mean(lam_runs[0.02]['steps'][-20:]):.2f}")

# %% [markdown]
# A generator whose walks are short sees only that flat, slightly falling stretch: longer walks
# pay off only once they come near the learner's edge, and a policy that mostly stops early rarely
# samples one. So the run settles at the local optimum, walks of under a step on average
# (printed), while the best task of the plot lies many steps out. With η = 0 in this sweep nothing
# else pays for walking; the diversity term, which pays per state visited, and a learner whose
# reach grows (exercises 3.5–3.6) are what can carry the generator across.
#
# The left plot above has a second lesson: with λ = 0.05 the best task drops to d = 0 once the
# learner's reach passes about 14. A task of distance d can never pay more than k − λd, so no task
# beyond k/λ steps is worth proposing, and a generator facing a strong learner gives up. λ must be
# small against k for the curriculum to keep growing.
#
# Does η spread the tasks out? Here are the last tasks of each η run, with the number of distinct
# cells they end in. Against a learner that never changes and in a run this short, expect little
# difference: the per-state sum buys length more than spread. Diversity earns its keep when the
# learner improves and the generator must keep finding new tasks (notebook 6).

# %%
last = BUDGET.pick(default=40, ci=5)
fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
for ax, (settings, log) in zip(axes, runs["η (diversity)"]):
    targets = log["target"][-last:]
    draw_walks(ax, log["walks"][-last:], f"η = {settings['eta']}: last {last} tasks, "
               f"{len(set(targets))} distinct end cells")
fig.tight_layout()

# %% [markdown]
# The sweeps above use this notebook's toy learner. Against the real meta-learner the kit uses
# k = 1, λ = 0.1, η = 1 and a 12-step cap: one more step must lower r by 10 % to pay, which puts
# Eq. 3's optimum at tasks two or three actions away, where a fresh master succeeds a third to a
# tenth of the time. At λ = 0.02 (Algorithm 1 as first written) most tasks had r = 0; the runs
# that led to the choice are in `docs/tuning.md`, "Algorithm 1's curriculum", and notebook 6
# shows the curriculum they give.
#
# ## Summary
#
# * The generator walks from $s_0$ and stops; its final view is the goal image of a new task.
# * Eq. 3 pays it for tasks the learner fails ($k(1-r)$), charges it per step ($\lambda n$), and pays
#   it for acting unlike its last four policies on the states it visits ($\eta\sum\sum D_{KL}$).
# * Success and step cost together ask for the easiest task the learner cannot complete; as the
#   learner improves, that task moves out: the curriculum.
# * The weights set the balance: λ/k sets how far past the learner's edge a task may go; η pays for
#   novelty, and, being summed over states, also for length.
#
# ## Exercises
#
# **3.1 Eq. 3.** Write `eq3_reward(success_rate, num_steps, kl, k, lam, eta)` returning $R_G$ as a
# float, computing it yourself (a check refuses an answer that calls the function it is compared
# with, here `generator_reward`). *Judged against `generator_reward(...).total` on a grid of values.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Eq. 3 is a sum of three terms: one for how hard the task was, one for its length, one for
# how new the walk is.
#
# <details><summary>Hint 2: the method</summary>
#
# Reward failure with k(1 − r), charge λ per walk step, add η times the diversity sum.
#
# <details><summary>Hint 3: the code</summary>
#
# One line: `k * (1 - success_rate) - lam * num_steps + eta * kl`, returned as a `float`. The three
# terms are those of the table printed in "Eq. 3, term by term".
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def eq3_reward(success_rate, num_steps, kl, k, lam, eta):
    """Returns R_G = k (1 - r) - λ n + η · kl (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_eq3_reward

check_eq3_reward(eq3_reward)

# %% [markdown]
# **3.2 The diversity sum.** Write `diversity_term(current_logits, previous_logits)`:
# `current_logits` is a `(T, 6)` tensor of the current policy's logits on the walk's T states,
# `previous_logits` a list of `(T, 6)` tensors, one per policy in Π. Return
# $\sum_t \sum_{\pi'} D_{KL}(\pi'(\cdot|s_t)\,\|\,\pi(\cdot|s_t))$ as a float. Mind the direction:
# the expectation is under the *old* policy π'. (`torch.log_softmax` helps; do not call
# `categorical_kl`.) *Judged on random logits, identical policies (0) and a case where the two
# directions of the KL differ.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The diversity term is a KL divergence per visited state, summed over the states and over Π.
#
# <details><summary>Hint 2: the method</summary>
#
# At each state compare each old policy's action distribution π' with the current one π by
# KL(π'‖π) = Σ_a π'(a)(log π'(a) − log π(a)); work in log-softmax for stability.
#
# <details><summary>Hint 3: the code</summary>
#
# With `log_pi = torch.log_softmax(current_logits, -1)` and, for each old policy,
# `log_old = torch.log_softmax(old, -1)`: KL(π'‖π) at a state is `Σ_a π'(a) (log π'(a) − log π(a))`,
# that is `(log_old.exp() * (log_old - log_pi)).sum(-1)`. Sum it over the T states and over Π (an
# empty Π gives 0), and return a `float`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def diversity_term(current_logits, previous_logits):
    """current_logits: (T, 6) tensor; previous_logits: list of (T, 6) tensors. Returns a float."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_diversity_term

check_diversity_term(diversity_term)

# %% [markdown]
# **3.3 The generator's best task.** Given a learner's success rates `r[d]` on tasks of distance
# `d = 0, 1, ..., D` (an array), and assuming a task of distance d costs d steps, write
# `preferred_distance(r, k, lam)`: the d that maximises $k(1 - r[d]) - \lambda d$ (the smallest
# such d on ties). *Judged on success curves of several shapes, including a learner that solves
# everything and one that solves nothing.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The generator trades the learner's failure rate against the walk's cost at every distance.
#
# <details><summary>Hint 2: the method</summary>
#
# Score every distance d by k(1 − r_d) − λd and take the best; the first maximum breaks ties.
#
# <details><summary>Hint 3: the code</summary>
#
# Build the array `k * (1 - r) - lam * d` with `d = np.arange(len(r))`. `np.argmax` returns the
# *first* maximum, which is the tie rule asked for. Return an `int`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def preferred_distance(r, k, lam):
    """r: (D+1,) success rates by task distance. Returns the best distance (an int)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_preferred_distance

check_preferred_distance(preferred_distance)

# %% [markdown]
# **3.4 The generator's REINFORCE loss.** `generator_update` turns a walk into one scalar loss and
# takes one Adam step on it. Write that loss, `generator_loss(logp, value, entropy, returns,
# entropy_coef, value_coef)`: `returns` are the walk's T returns-to-go $G_t$ (exercise 6.2 computes
# them), `value` the baseline $V(s_t)$ at its T states, `logp` and `entropy` the log-probability and
# entropy of the m ≤ T actions chosen (a walk stopped by the cap chose nothing at its last state):
#
# $$\mathcal{L} = \frac{1}{T}\Big[-\sum_{t<m} \log\pi(a_t|s_t)\,\big(G_t - V(s_t)\big)
# + c_V\,\tfrac12\sum_{t<T}\big(G_t - V(s_t)\big)^2 - c_H \sum_{t<m} H_t\Big]$$
#
# The advantage $G_t - V(s_t)$ in the first term must *not* send gradient into the baseline. Return
# a scalar tensor. *Judged on the loss's value and on its gradients with respect to `logp`, `value`
# and `entropy` on made-up walks, then on a real walk: the gradients your loss sends to π_μ^G's
# parameters must be `generator_update`'s.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Two losses share one backward pass: the policy's, whose advantage must not train the
# baseline, and the baseline's regression.
#
# <details><summary>Hint 2: the method</summary>
#
# The advantage is return minus value with the value detached, over the steps the walk took; the
# policy term is −Σ log μ · A, the baseline's ½Σ(return − value)².
#
# <details><summary>Hint 3: the code</summary>
#
# `T, m = value.shape[0], logp.shape[0]` and `adv = (returns - value.detach())[:m]`. The policy term
# is `-(logp * adv).sum()`, the value term `0.5 * ((returns - value) ** 2).sum()` (there `value` keeps
# its gradient: that is what trains the baseline). The right loss value with a wrong gradient for the
# baseline means a missing `.detach()`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def generator_loss(logp, value, entropy, returns, entropy_coef, value_coef):
    """logp, entropy: (m,) tensors; value, returns: (T,) tensors (m <= T). Returns a scalar tensor."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_generator_loss

check_generator_loss(generator_loss)

# %% [markdown]
# **3.5 An open experiment: a learner that improves.** The sweeps above faced a learner of fixed
# reach 6, so the best task never moved and no curriculum could appear. Give the simulated learner
# a reach that *grows* as it trains: write `learner_reach(task)`, its reach (in actions) after
# `task` tasks. The schedule is yours to choose; the check asks only that it be a number at every
# task of the 150-task run, never fall, start weak (1 to 6 actions), grow by at least 5 actions,
# and stay within the generator's 30-step cap. The cell after the check trains a generator against
# your learner and against one frozen at its starting reach, at two seeds, and plots the task
# distance (about a minute).
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Any learner whose reach grows with the task count will do; start simple.
#
# <details><summary>Hint 2: the method</summary>
#
# Make the reach a function of the task index that rises and then saturates, and run the
# curriculum against it at two or three speeds.
#
# <details><summary>Hint 3: the code</summary>
#
# A straight line that saturates is enough, e.g. `min(2 + 0.1 * task, 20)`. Try a faster and a
# slower one too, and watch what the generator does when the learner outruns it.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def learner_reach(task):
    """task: how many tasks the learner has trained on. Returns its reach in actions (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_learner_reach

check_learner_reach(learner_reach)

# %%
import matplotlib.pyplot as plt  # noqa: E402 - the Exercises section stands alone
import numpy as np  # noqa: E402

from ultra_lite.exercises.nb03 import EXPERIMENT_TASKS, simulate_curriculum  # noqa: E402

EXP_TASKS = BUDGET.pick(default=EXPERIMENT_TASKS, ci=4)
if check_learner_reach(learner_reach):
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.4), sharey=True)
    for ax, seed in zip(axes, (0, 1)):
        for name, reach in (("growing", learner_reach), ("frozen at the start", lambda t: learner_reach(0))):
            log = simulate_curriculum(reach, updates=EXP_TASKS, seed=seed)
            slope = np.polyfit(np.arange(EXP_TASKS), log["distance"], 1)[0]
            smooth10 = np.convolve(log["distance"], np.ones(10) / 10, mode="valid") if EXP_TASKS >= 10 else log["distance"]
            ax.plot(smooth10, label=f"{name}: slope {slope:+.3f} per task")
        ax.plot([learner_reach(t) for t in range(EXP_TASKS)], "k:", label="the growing reach")
        ax.set_title(f"seed {seed}", fontsize=10)
        ax.set_xlabel("task")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("task distance (10-task mean)")
else:
    print("Solve 3.5 first: the experiment runs on your learner_reach.")

# %% [markdown]
# **3.6 Your interpretation.** Say what the experiment shows, in your own words, as the string
# `interpretation()` returns (60 words or more, quoting at least one number from your plot). The
# check is a rubric: it looks for **the trend** (what the task distance did with the growing reach,
# against the frozen one), **the mechanism** (why the generator's tasks follow the learner's
# reach), **the step cost** (what λ, the bound k/λ or the cap does) and **how sure** you are (seeds,
# noise, a run that collapses), and names what is missing. A teacher reads the rest.
#
# <details><summary>Hint</summary>
#
# Compare the two slopes in each legend, and the two seeds with each other. "Eq. 3, term by term"
# says where the best task sits for a learner of reach c: what happens to it when c moves? Did a run
# end proposing distance-0 tasks, and why could that happen?
#
# </details>

# %% tags=["exercise"]
def interpretation():
    """Returns your interpretation of the experiment (a string)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_interpretation

check_interpretation(interpretation)

# %% [markdown]
# **3.7 Derive.** Write `best_distance_linear(D, k, lam)`: the task distance the generator prefers
# under Eq. 3 (η = 0) when the learner's success rate falls linearly with the distance, r(d) = 1 −
# d/D for d = 0 … D. Derive when it picks the farthest task and when the nearest; ties go to the
# nearest (as `argmax` does). *Judged by a number, at inputs drawn afresh for the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Put r(d) into k (1 − r) − λ d: what kind of function of d is left?
#
# <details><summary>Hint 2: the method</summary>
#
# R_G(d) = (k/D − λ) · d is a straight line through 0; its best point on [0, D] is an end, and the
# sign of the slope says which.
#
# <details><summary>Hint 3: the code</summary>
#
# `return int(D) if k / D > lam else 0`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def best_distance_linear(D, k, lam):
    """The generator's best task distance d in 0..D (an int) when the learner's success falls linearly, r(d) = 1 − d / D, and η = 0."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_best_distance_linear

check_best_distance_linear(best_distance_linear)
