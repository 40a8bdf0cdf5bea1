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
# # 5. Reptile
#
# ULTRA meta-learns the sub-policies with **Reptile** (Nichol et al., 2018), a first-order
# meta-learning algorithm: sample a task, train on it for a few steps from the current
# parameters $\theta$ to get $\tilde\theta$, then move the parameters toward the result,
#
# $$\theta \leftarrow \theta + \beta\,(\tilde\theta - \theta) \qquad \text{(Section 3.5)}$$
#
# Repeated over many tasks, $\theta$ becomes an *initialisation* from which a few gradient steps
# solve a new task. The paper applies it to the sub-policies only, and "treats $(\theta -
# \tilde\theta)$ as a gradient and uses SGD": `reptile_step` writes $\theta - \tilde\theta$ into `.grad`
# and lets `torch.optim.SGD(θ, lr=β)` take the step, which is exactly the update above.
#
# First the classic toy problem (regressing sine waves), then the same update on the
# sub-policies, and why the master is re-initialised for every task.

# %%
# %matplotlib inline
import copy
import math

import matplotlib.pyplot as plt
import numpy as np
import torch
from torch import nn

import ultra_lite  # noqa: F401
from ultra_lite.algos.reptile import reptile_step
from ultra_lite.exercises import budget
from ultra_lite.provenance import setup_torch
from ultra_lite.viz.diagrams import reptile_parameter_space

setup_torch()
BUDGET = budget()
BUDGET

# %% [markdown]
# ## A toy problem: sine waves
#
# Each task is a sine wave $y = A \sin(x + \varphi)$ with a random amplitude $A \in [0.1, 5]$ and
# phase $\varphi \in [0, \pi]$, seen through 10 points. A good initialisation is one from which 8
# steps of SGD on the 10 points fit the whole wave. The learner is a small MLP; the inner learner is
# a **deep copy** (assigning `.parameters` does not copy weights — a classic trap).

# %%
def sine_task(rng):
    A, phase = rng.uniform(0.1, 5.0), rng.uniform(0.0, math.pi)
    return lambda x: A * torch.sin(x + phase)


def mlp(seed=0):
    torch.manual_seed(seed)
    return nn.Sequential(nn.Linear(1, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh(), nn.Linear(64, 1))


def adapt(model, x, y, steps, lr=0.02):
    """A deep copy of model after `steps` full-batch SGD steps on the MSE of (x, y)."""
    model = copy.deepcopy(model)
    opt = torch.optim.SGD(model.parameters(), lr=lr)
    for _ in range(steps):
        opt.zero_grad()
        ((model(x) - y) ** 2).mean().backward()
        opt.step()
    return model


# %% [markdown]
# Meta-training: for every task, adapt a copy for 8 steps and move θ toward it (Reptile); beside
# it, the baseline *joint training* takes the same 8 SGD steps on each task directly.

# %%
ITERATIONS = BUDGET.pick(default=1500, ci=30)
INNER_STEPS, BETA = 8, 0.1
rng = np.random.default_rng(0)
meta_model = mlp()
meta_opt = torch.optim.SGD(meta_model.parameters(), lr=BETA)  # Reptile's step size β
joint_model = mlp()  # the baseline: plain SGD on all tasks mixed ("joint training")
joint_opt = torch.optim.SGD(joint_model.parameters(), lr=0.02)
for it in range(ITERATIONS):
    f = sine_task(rng)
    x = torch.empty(10, 1).uniform_(-5, 5)
    adapted = adapt(meta_model, x, f(x), INNER_STEPS)  # θ̃: a few steps on this task
    reptile_step(meta_model.parameters(), adapted.parameters(), meta_opt)  # θ <- θ + β(θ̃ - θ)
    for _ in range(INNER_STEPS):  # the same number of gradient steps for the baseline
        joint_opt.zero_grad()
        ((joint_model(x) - f(x)) ** 2).mean().backward()
        joint_opt.step()
print(f"{ITERATIONS} tasks, {INNER_STEPS} inner steps each")

# %% [markdown]
# Now a new wave, 10 points, and 0, 1 and 8 SGD steps from each initialisation:

# %%
test_rng = np.random.default_rng(123)
f = sine_task(test_rng)
x = torch.linspace(-5, 5, 10).unsqueeze(1)
xs = torch.linspace(-5, 5, 200).unsqueeze(1)
fig, axes = plt.subplots(1, 3, figsize=(14, 3.4), sharey=True)
for ax, (name, model) in zip(axes, (("random init", mlp(1)), ("joint training", joint_model), ("Reptile", meta_model))):
    ax.plot(xs, f(xs), "k", lw=2, label="the new task")
    ax.scatter(x, f(x), c="k", zorder=5)
    for steps, color in ((0, "tab:gray"), (1, "tab:blue"), (8, "tab:red")):
        adapted = adapt(model, x, f(x), steps)
        with torch.no_grad():
            ax.plot(xs, adapted(xs), color=color, label=f"after {steps} steps")
    ax.set_title(name)
axes[0].legend(fontsize=8);


# %%
def test_mse(model, steps, n=BUDGET.pick(default=50, ci=5)):
    r = np.random.default_rng(7)
    errs = []
    for _ in range(n):
        f = sine_task(r)
        x = torch.tensor(r.uniform(-5, 5, (10, 1)), dtype=torch.float32)
        adapted = adapt(model, x, f(x), steps)
        with torch.no_grad():
            errs.append(float(((adapted(xs) - f(xs)) ** 2).mean()))
    return np.mean(errs)


for name, model in (("random init", mlp(1)), ("joint training", joint_model), ("Reptile", meta_model)):
    print(f"{name:<15} MSE on new waves after 0 / 8 / 32 steps: "
          + " / ".join(f"{test_mse(model, s):.2f}" for s in (0, 8, 32)))

# %% [markdown]
# Joint training fits the stream of waves one after another; it ends up near whichever waves it
# saw last, which is no better a place to start a new one. Reptile's initialisation fits *no* wave
# before adapting (its error at 0 steps is that of a random network) and fits a new one after a
# few steps. That is the point: it is not a solution of any task, it is a good place to start one.
#
# ## Reptile in parameter space
#
# The same story with two parameters and three tasks whose good solutions are long valleys (the
# rings). One Reptile iteration adapts a copy to one task, then moves θ a fraction β of the way.
# Repeated, θ settles where a few adapting steps reach every valley — not where the average loss
# is lowest, which is where joint training goes (the legend measures both losses at both points).

# %%
reptile_parameter_space()

# %% [markdown]
# ## Critical reading: does Reptile use second derivatives?
#
# The paper writes that $(\theta - \tilde\theta)$ "includes important terms from second-and-higher
# derivatives", and later that "the original Reptile algorithm ... computes second-and-higher
# derivatives". The second claim is wrong: Reptile computes **only first derivatives** — the inner
# SGD steps — and that is why it is cheap (Nichol et al. call it first-order). What is true is the
# first claim, read as Nichol et al. mean it: with two or more inner steps, the *difference*
# $\theta - \tilde\theta$ happens to contain a Hessian term, because the second gradient is taken at
# a point the first step moved. For two steps of size α, with $g = \nabla L(\theta)$ and $H$ the Hessian,
#
# $$\theta - \tilde\theta = \alpha g + \alpha \nabla L(\theta - \alpha g) = 2\alpha g - \alpha^2 H g + O(\alpha^3).$$
#
# One inner step gives $\alpha g$: exactly joint training's gradient step, with no second-order
# information at all. We can check the expansion on the sine MLP: compute $Hg$ *once* by double
# backpropagation (which Reptile never does) and compare it with what two first-order steps left behind.

# %%
def flat_grad(model, x, y, create_graph=False):
    loss = ((model(x) - y) ** 2).mean()
    return torch.cat([g.reshape(-1) for g in torch.autograd.grad(loss, list(model.parameters()), create_graph=create_graph)])


f = sine_task(np.random.default_rng(5))
x = torch.linspace(-5, 5, 10).unsqueeze(1)
model = mlp(3)
theta = torch.cat([p.detach().reshape(-1) for p in model.parameters()])
for alpha in (0.01, 0.003):
    tilde = torch.cat([p.detach().reshape(-1) for p in adapt(model, x, f(x), steps=2, lr=alpha).parameters()])
    g = flat_grad(model, x, f(x), create_graph=True)
    Hg = torch.cat([h.reshape(-1) for h in torch.autograd.grad(g, list(model.parameters()), grad_outputs=g.detach())])
    residual = (theta - tilde) - 2 * alpha * g.detach()  # what is not "twice the first gradient"
    print(f"α = {alpha}: |θ − θ̃ − 2αg| = {float(residual.norm()):.3g}, |−α²Hg| = {float((alpha**2 * Hg).norm()):.3g}, "
          f"cosine between them {float(torch.nn.functional.cosine_similarity(residual, -alpha**2 * Hg, dim=0)):.4f}")

# %% [markdown]
# The residual *is* the Hessian term, to within $O(\alpha^3)$ (the cosine is close to 1 and the
# match tightens as α shrinks), yet the only derivatives computed were two first-order gradients.
# So: Reptile's update contains second-order information implicitly; it never computes a second
# derivative. Exercise 5.4 puts it beside FOMAML, the other first-order method.
#
# ## Why ULTRA re-initialises the master
#
# ULTRA's policy has two parts: the shared θ, which Reptile moves, and the task-specific master φ,
# which is *re-initialised for every task* (Section 3.4). At meta-test time a brand-new master is
# trained on top of the frozen θ (with a word vector as its goal, notebook 7). So what θ must be good
# for is: **any freshly initialised master, given a few updates**. Re-initialising φ during
# meta-training trains θ for exactly that situation.
#
# The same experiment on the toy: split the MLP into a *body* (the shared part, moved by Reptile) and
# a linear *head* (the task-specific part). Per task: warm-up the head alone, then a joint period on
# head and body, then Reptile on the body — Algorithm 1 in miniature. Train it twice: once with a
# fresh head for every task, once with the head carried over from task to task. Then test as
# meta-testing does: body **frozen**, a **fresh** head, a few steps on the head alone.

# %%
def body_net(seed=0):
    torch.manual_seed(seed)
    return nn.Sequential(nn.Linear(1, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh())


def fresh_head(gen):
    head = nn.Linear(64, 1)
    nn.init.normal_(head.weight, std=0.1, generator=gen)
    nn.init.zeros_(head.bias)
    return head


def sgd_steps(params, loss_fn, steps, lr=0.02):
    opt = torch.optim.SGD(params, lr=lr)
    for _ in range(steps):
        opt.zero_grad()
        loss_fn().backward()
        opt.step()


# %% [markdown]
# Per task: a fresh (or carried-over) head, a warm-up of the head alone on a copy of the body, a
# joint period on both, and Reptile on the body.

# %%
def meta_train_body(iterations, reinit_head, warmup=8, joint=8, seed=0):
    rng, gen = np.random.default_rng(seed), torch.Generator().manual_seed(seed)
    body, head = body_net(seed), fresh_head(gen)
    meta_opt = torch.optim.SGD(body.parameters(), lr=BETA)
    for _ in range(iterations):
        f = sine_task(rng)
        x = torch.tensor(rng.uniform(-5, 5, (10, 1)), dtype=torch.float32)
        if reinit_head:
            head = fresh_head(gen)  # φ re-initialised (Algorithm 1 does this for every task)
        body_tilde = copy.deepcopy(body)  # θ̃ = θ
        sgd_steps(head.parameters(), lambda: ((head(body_tilde(x).detach()) - f(x)) ** 2).mean(), warmup)
        sgd_steps([*head.parameters(), *body_tilde.parameters()], lambda: ((head(body_tilde(x)) - f(x)) ** 2).mean(), joint)
        reptile_step(body.parameters(), body_tilde.parameters(), meta_opt)  # θ <- θ + β(θ̃ - θ)
    return body


# %% [markdown]
# Meta-testing: the body frozen, a fresh head, a few steps on the head alone.

# %%
def meta_test(body, head_steps=16, n=BUDGET.pick(default=40, ci=4)):
    """Frozen body, fresh head, `head_steps` SGD steps on the head only: mean test MSE."""
    r, gen = np.random.default_rng(123), torch.Generator().manual_seed(99)
    errs = []
    for _ in range(n):
        f = sine_task(r)
        x = torch.tensor(r.uniform(-5, 5, (10, 1)), dtype=torch.float32)
        head = fresh_head(gen)
        with torch.no_grad():
            features = body(x)
        sgd_steps(head.parameters(), lambda: ((head(features) - f(x)) ** 2).mean(), head_steps)
        with torch.no_grad():
            errs.append(float(((head(body(xs)) - f(xs)) ** 2).mean()))
    return float(np.mean(errs))


# %%
ITER_BODY = BUDGET.pick(default=800, ci=20)
results = {"untrained body": meta_test(body_net()),
           "head carried over": meta_test(meta_train_body(ITER_BODY, reinit_head=False)),
           "head re-initialised": meta_test(meta_train_body(ITER_BODY, reinit_head=True))}
plt.figure(figsize=(6, 2.6))
plt.barh(list(results), list(results.values()), color=["tab:gray", "tab:orange", "tab:green"])
plt.xlabel("test MSE: frozen body + fresh head, 16 head steps")
plt.title(f"meta-testing a body trained on {ITER_BODY} tasks", fontsize=10)
print({k: round(v, 3) for k, v in results.items()})

# %% [markdown]
# With the head carried over, head and body co-adapt: the body learns to work with *that* head, and
# a fresh head on top of it at test time is little better off than on an untrained body. With a
# fresh head every task, the body learns features a new head can read quickly. (The default budget
# shows the gap clearly; under `ULTRA_LITE_BUDGET=ci` the runs are too short to mean anything.)
#
# ## Reptile on the sub-policies
#
# In ULTRA, θ is `policy.theta` (the encoder and the K sub-policies) and the meta parameters live in
# a separate copy, `meta_theta`, with their own `SGD(lr=β)` optimizer; the master φ is *not* in it.
# Here is one Algorithm-1 iteration by hand on the toy corridor env (`ultra_lite.envs.toy`: a row
# of six cells drawn as 64×64 images, same interface as the real batched envs, seconds to train),
# with the kit's functions:

# %%
from ultra_lite.agents import HierarchicalPolicy
from ultra_lite.algos.a2c import A2CConfig, Runner, a2c_loss, apply_gradients, collect_rollout
from ultra_lite.envs.toy import ToyCorridorEnv, ToyTask

gen = torch.Generator().manual_seed(0)
policy = HierarchicalPolicy(num_options=3, option_len=2, generator=gen)
meta_theta = copy.deepcopy(policy.theta)  # θ, the meta parameters
meta_optimizer = torch.optim.SGD(meta_theta.parameters(), lr=0.5)  # β = 0.5: one task a step (the kit steps at β = 1 on 4-task means)
env = ToyCorridorEnv(num_envs=8, length=6, max_steps=12)
config = A2CConfig(rollout_steps=8)
W = J = BUDGET.pick(default=6, ci=2)


# %% [markdown]
# One task: a fresh master, the working copy at θ, W warm-up updates of φ, J joint updates of φ
# and θ̃, then Reptile (Algorithm 1, lines 9-19):

# %%
def run_one_task(task):
    env.set_task(task)
    policy.reset_master(gen)  # a fresh φ for this task
    policy.theta.load_state_dict(meta_theta.state_dict())  # the working copy starts at θ
    log = {"phi_start": [p.detach().clone() for p in policy.master_parameters()],
           "theta_start": [p.detach().clone() for p in policy.theta.parameters()]}
    runner = Runner.start(env, policy)
    phi_opt = torch.optim.Adam(policy.master_parameters(), lr=1e-3)
    policy.train_shared = False  # warm-up: φ only (θ runs under no_grad)
    for _ in range(W):
        loss, _ = a2c_loss(collect_rollout(runner, policy, config.rollout_steps, gen), config, policy.num_options)
        apply_gradients(loss, phi_opt, policy.master_parameters(), config.max_grad_norm)
    policy.train_shared = True  # joint period: φ and θ̃
    joint_opt = torch.optim.Adam([{"params": policy.master_parameters()},
                                  {"params": policy.shared_parameters(), "lr": 3e-4}], lr=1e-3)
    for _ in range(J):
        loss, _ = a2c_loss(collect_rollout(runner, policy, config.rollout_steps, gen), config, policy.num_options)
        apply_gradients(loss, joint_opt, list(policy.parameters()), config.max_grad_norm)
    log["theta_before"] = [p.detach().clone() for p in meta_theta.parameters()]
    log["theta_tilde"] = [p.detach().clone() for p in policy.theta.parameters()]
    log["norm"] = reptile_step(meta_theta.parameters(), policy.theta.parameters(), meta_optimizer)  # line 19
    log["theta_after"] = [p.detach().clone() for p in meta_theta.parameters()]
    log["phi_end"] = [p.detach().clone() for p in policy.master_parameters()]
    return log


# %%
task1 = run_one_task(ToyTask(start=0, target=3))
step = torch.cat([(a - b).ravel() for a, b in zip(task1["theta_after"], task1["theta_before"])]).norm()
exact = all(torch.allclose(new, old + 0.5 * (tilde - old), atol=1e-6)
            for new, old, tilde in zip(task1["theta_after"], task1["theta_before"], task1["theta_tilde"]))
print(f"‖θ̃ − θ‖ = {task1['norm']:.4f};  θ moved by {float(step):.4f} (= β·‖θ̃ − θ‖ with β = 0.5)")
print("θ_new == θ + β(θ̃ − θ) exactly:", exact)
in_meta_opt = {id(q) for group in meta_optimizer.param_groups for q in group["params"]}
print("φ is not among Reptile's parameters:", not any(id(p) in in_meta_opt for p in policy.master_parameters()))

# %% [markdown]
# And the master is fresh for every task, while θ carries over. A second task:

# %%
task2 = run_one_task(ToyTask(start=5, target=1))
print("task 2's φ started from new random weights, not where task 1's ended:",
      not any(torch.equal(a, b) for a, b in zip(task2["phi_start"], task1["phi_end"])))
print("task 2's θ̃ started from θ after task 1's Reptile step:",
      all(torch.equal(a, b) for a, b in zip(task2["theta_start"], task1["theta_after"])))

# %% [markdown]
# `ultra_lite.algos.ultra.run_task` is this function with the task generator in front and the
# generator's update behind, and two more differences. φ keeps one Adam through the warm-up and
# the joint period, where this sketch creates a second one (`joint_opt`) at the joint period and so
# restarts φ's moment estimates. And θ̃'s Adam (β1 = 0) is created once per run and keeps its state
# from task to task (as Nichol et al. do), where this sketch makes a fresh one per task.
# Notebook 6 runs it.
#
# ## Summary
#
# * Reptile: train a copy for a few steps on a task, then move the original toward it,
#   $\theta \leftarrow \theta + \beta(\tilde\theta - \theta)$; `reptile_step` applies $\theta - \tilde\theta$ as a
#   gradient, so any torch optimizer (SGD with lr = β here) takes the step.
# * The result is an initialisation, not a solution: no better than random before adapting, much
#   better than random or joint training after a few steps.
# * ULTRA moves only θ (encoder + sub-policies). The master φ is re-initialised for every task so
#   that θ learns to serve *any* fresh master — which is what meta-testing gives it.
#
# ## Exercises
#
# **5.1 The Reptile update.** Write `reptile_update(theta, theta_tilde, beta)`: both arguments are
# lists of tensors of the same shapes; return the list of new tensors $\theta + \beta(\tilde\theta -
# \theta)$ without changing the inputs (and without calling `reptile_step`: the check refuses an
# answer that does). *Judged against `reptile_step` with `SGD(lr=β)`.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Reptile moves θ a fraction β of the way towards the adapted θ̃, parameter by parameter.
#
# <details><summary>Hint 2: the method</summary>
#
# Build new tensors p + β(q − p) for each pair; never change the inputs in place.
#
# <details><summary>Hint 3: the code</summary>
#
# A list comprehension over `zip(theta, theta_tilde)`: `p + beta * (q - p)` makes a new tensor, so
# the inputs stay as they were (`p.add_(...)` would change them).
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def reptile_update(theta, theta_tilde, beta):
    """theta, theta_tilde: lists of tensors. Returns a list of new tensors."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_reptile_update

check_reptile_update(reptile_update)

# %% [markdown]
# **5.2 Batched Reptile.** Nichol et al. also give a batched version: adapt to n tasks from the
# same θ and step toward their average, $\theta \leftarrow \theta + \beta \frac{1}{n}\sum_i
# (\tilde\theta_i - \theta)$. Write `reptile_batched(theta, adapted, beta)` where `adapted` is a list
# of n parameter lists. *Judged on random tensors for n = 1, 2, 5; n = 1 must agree with 5.1.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* With several tasks θ moves towards the mean of their adapted parameters.
#
# <details><summary>Hint 2: the method</summary>
#
# Average, parameter by parameter, the differences θ̃_i − θ over the tasks, then take 5.1's step
# along that average.
#
# <details><summary>Hint 3: the code</summary>
#
# For parameter k, average the n differences `a[k] - theta[k]` over the adapted lists, then take
# the 5.1 step with that average. Your own `reptile_update` from 5.1 may help.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def reptile_batched(theta, adapted, beta):
    """theta: list of tensors; adapted: list of n such lists. Returns a list of new tensors."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_reptile_batched

check_reptile_batched(reptile_batched)

# %% [markdown]
# **5.3 The inner learner.** Write `adapt_copy(model, x, y, steps, lr)`: a *deep copy* of the torch
# module `model` after `steps` full-batch SGD steps (`torch.optim.SGD`, no momentum) on the mean
# squared error of `model(x)` against `y`; `model` itself must not change. Write the loop yourself:
# the check refuses an answer that calls the notebook's `adapt`. *Judged on the copy's parameters
# and on the original's being untouched.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The inner loop must train a copy, so θ itself is untouched until Reptile's step.
#
# <details><summary>Hint 2: the method</summary>
#
# Deep-copy the model, give an SGD optimizer the copy's parameters, and run `steps` plain
# gradient steps of the mean squared error.
#
# <details><summary>Hint 3: the code</summary>
#
# `copy.deepcopy(model)` first; then an `SGD` optimizer over the *copy's* parameters, and `steps`
# times: `zero_grad()`, the loss `((copy(x) - y) ** 2).mean()`, `backward()`, `step()`. With
# `steps=0` the copy equals the model.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def adapt_copy(model, x, y, steps, lr):
    """Returns the adapted copy of model (a torch.nn.Module)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_adapt_copy

check_adapt_copy(adapt_copy)

# %% [markdown]
# **5.4 FOMAML against Reptile.** MAML (Finn et al., 2017) asks for the gradient of the *test* loss
# after adapting, with respect to the initialisation: $\nabla_\theta L_{test}(\tilde\theta(\theta))$,
# which differentiates through the inner steps (second derivatives). Its first-order approximation,
# **FOMAML**, drops that: it uses the gradient of the test loss *at* the adapted parameters,
# $\nabla L_{test}(\tilde\theta)$, as the meta-gradient of θ. Write
# `fomaml_gradient(model, x_train, y_train, x_test, y_test, steps, lr)`: adapt a deep copy of
# `model` for `steps` SGD steps on the MSE of the training points (as in 5.3), then return the
# gradient of the MSE on the test points at the adapted copy, as a list of tensors (one per
# parameter, in `model.parameters()` order). `model` must not change. *Judged on sine tasks for
# 0 to 5 steps; the gradient taken at θ instead of θ̃, or on the training points, is told so.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* First-order MAML evaluates the test gradient at the adapted weights and applies it to θ.
#
# <details><summary>Hint 2: the method</summary>
#
# Adapt a copy with 5.3's loop, compute the test loss with the copy, and take its gradient with
# respect to the copy's parameters, detached.
#
# <details><summary>Hint 3: the code</summary>
#
# Reuse your 5.3 loop on a deep copy. Then `loss = ((adapted(x_test) - y_test) ** 2).mean()` and
# `torch.autograd.grad(loss, list(adapted.parameters()))`: the gradient is taken *at θ̃*, and it is
# used as if it were θ's. Detach the results.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def fomaml_gradient(model, x_train, y_train, x_test, y_test, steps, lr):
    """Returns a list of tensors, one per parameter of model: the first-order MAML meta-gradient."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_fomaml_gradient

check_fomaml_gradient(fomaml_gradient)

# %% [markdown]
# With your `fomaml_gradient`, meta-train the same small MLP twice from one initialisation, on the
# same sine tasks: FOMAML (Adam on your meta-gradient, 5 inner steps on 10 points, test loss on 10
# others) and Reptile (5 inner steps on the same 20 points, then θ ← θ + β(θ̃ − θ)). Then adapt each
# to new waves for 0, 1, 4 and 16 steps. Both are first-order; FOMAML needs a train/test split of
# each task's data, Reptile does not. Which adapts faster here, and does the order hold at every
# step count? (Try other `iterations`, `beta` or `outer_lr`.)

# %%
import matplotlib.pyplot as plt  # noqa: E402 - the Exercises section stands alone

from ultra_lite.exercises.nb05 import fomaml_vs_reptile  # noqa: E402

if check_fomaml_gradient(fomaml_gradient):
    compare = fomaml_vs_reptile(fomaml_gradient, iterations=BUDGET.pick(default=300, ci=5))
    for name in ("FOMAML", "Reptile"):
        plt.plot(compare["steps"], compare[name], "o-", label=name)
        print(f"{name:<8} test MSE after {compare['steps']} steps: {[round(v, 3) for v in compare[name]]}")
    plt.xscale("symlog"); plt.xlabel("adaptation steps on a new wave"); plt.ylabel("test MSE"); plt.legend()
else:
    print("Solve 5.4 first: the comparison runs on your fomaml_gradient.")

# %% [markdown]
# **5.5 Derive, then run.** Write `reptile_effective_step(alpha, k, beta)`: on the one-dimensional
# loss ½(θ − c)², the inner learner takes `k` SGD steps of size `alpha` from θ, then Reptile moves θ
# by β(θ̃ − θ). Derive the fraction of the way from θ to the task's optimum c that θ moves. The
# check also runs the update in torch and compares. *Judged by a number, at inputs drawn afresh for
# the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* One SGD step on ½(θ − c)² multiplies the distance to c by a constant factor.
#
# <details><summary>Hint 2: the method</summary>
#
# θ̃ − c = (1 − α)^k (θ − c), so θ̃ − θ = (1 − (1 − α)^k)(c − θ); Reptile takes β of that.
#
# <details><summary>Hint 3: the code</summary>
#
# `return beta * (1 - (1 - alpha) ** k)`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def reptile_effective_step(alpha, k, beta):
    """Loss ½(θ − c)², k inner SGD steps of size alpha from θ, then one Reptile step of size beta. Returns the fraction of the way from θ to c that θ moves (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_reptile_effective_step

check_reptile_effective_step(reptile_effective_step)
