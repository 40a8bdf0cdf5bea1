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
# # 4. Options: the master and the sub-policies
#
# ULTRA's meta-learner is a **shared hierarchical policy** (Section 3.4), after MLSH (Frans et
# al., 2018): a master policy $\phi$ chooses one of $K$ sub-policies $\theta_1, \dots, \theta_K$,
# and the chosen sub-policy then acts for $N$ primitive steps before the master chooses again.
#
# * $\phi$ is **task-specific**: it sees the observation and the goal, and is learnt from scratch
#   for every task.
# * $\theta$ is **shared**: the sub-policies see only the observation, so they can only learn
#   task-agnostic *skills* (go straight, turn, bypass an obstacle...). These are the "meta-skills"
#   that transfer.
#
# This notebook builds the policy, runs it, and follows the data: which steps the master decides,
# what its reward is, and which sub-policy each step's gradient goes to.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np
import torch
from matplotlib.colors import ListedColormap

import ultra_lite  # noqa: F401
from ultra_lite.agents import HierarchicalPolicy
from ultra_lite.algos.a2c import A2CConfig, Runner, a2c_loss, collect_rollout, option_rewards, route_to_subpolicies
from ultra_lite.envs.batched import BatchedImageGoalEnv
from ultra_lite.exercises import budget
from ultra_lite.provenance import setup_torch
from ultra_lite.viz.diagrams import pipeline_figure
from ultra_lite.viz.common import SUBPOLICY_COLORS
from ultra_lite.viz.scene_drawing import plot_trajectories
from ultra_lite.world import Action

setup_torch()
BUDGET = budget()
BUDGET

# %% [markdown]
# ## Who owns which parameters
#
# `HierarchicalPolicy(num_options=K, option_len=N, goal="image")` holds both parts:
#
# * `policy.theta` — θ: the K sub-policy heads, on the frozen pretrained features of the 64×64 view
#   (`theta["encoder"]` has no parameters: the features come with the observation). With
#   `perception="pixels"` θ also holds a convolutional encoder learned from the image: it belongs to
#   θ because φ is re-initialised for every task, and a master that had to learn to see from scratch
#   in a few updates could not.
# * `policy.phi` — φ: the goal embedding, an LSTM over [features, goal], and three heads: the
#   option head (which sub-policy), the **Done head**, and the critic $V(s_t, g)$.
#
# The whole pipeline, in the style of the paper's Figure 1: what each stage trains, re-initialises
# or freezes. The perception encoder is pretrained once and frozen everywhere (an inference: the
# paper does not say what features its agents read; SAVN, whose protocol it follows, feeds frozen
# ImageNet ResNet features, and docs/design.md explains the kit's stand-in).

# %%
pipeline_figure()

# %% [markdown]
# The paper does not say who issues Done when the sub-policies cannot see the goal. Here the
# **master** does: its Done head fires (a Bernoulli) at *every* primitive step, and the sub-policies
# act over the five movement actions only. Done only at option boundaries would make "stop at
# exactly this pose" impossible whenever the path length is not a multiple of N.

# %%
K, N = 7, 4
policy = HierarchicalPolicy(num_options=K, option_len=N, goal="image", generator=torch.Generator().manual_seed(0))
count = lambda params: sum(p.numel() for p in params)  # noqa: E731
print(f"θ: encoder {count(policy.theta['encoder'].parameters()):,} + sub-policies "
      f"{count(policy.theta['subpolicies'].parameters()):,} = {count(policy.shared_parameters()):,} parameters")
print(f"φ: master {count(policy.master_parameters()):,} parameters")
print(policy.phi)

# %% [markdown]
# Each sub-policy is a small two-layer head over the encoder's features; all K of them are one
# matrix product (`SubPolicies`): `theta["subpolicies"](x)` gives every head's logits over the
# five moves, shape `(B, K, 5)`. Untrained, each head is already a different random function of the
# image: its output weights start large on purpose (`SubPolicies`' docstring), so that the first
# masters have distinct skills to choose between. One env's view, all seven heads:

# %%
env = BatchedImageGoalEnv(["kitchen_00"], num_envs=8, seed=0, max_steps=50)
env.set_task(env.goals.sample_task(np.random.default_rng(0), 0))  # every env runs one task
obs = env.reset()
with torch.no_grad():
    x = policy.theta["encoder"].encode(obs["features"])  # the frozen features of each env's view
    probs = torch.softmax(policy.theta["subpolicies"](x), dim=-1)
print("features", tuple(x.shape), "-> sub-policy move probabilities", tuple(probs.shape))
print(probs[0].numpy().round(3))

# %% [markdown]
# ## N-step execution
#
# `policy.act(obs, state, first, generator)` does one primitive step for B envs. The master picks
# an option where an episode starts (`first`) or where the current option has run N steps; in
# between, the option is carried in the recurrent state. The master's LSTM still reads every frame
# (its Done head and critic are per step). `collect_rollout` takes T such steps, drawing each
# step's choices without an autograd graph (`policy.act_step`), then recomputes the whole
# rollout's log-probabilities and values with graph in one batched pass (`policy.step_terms`:
# the same numbers, cheaper on one CPU thread), and keeps everything as `(T, B)` tensors:

# %%
T = BUDGET.pick(default=48, ci=16)
runner = Runner.start(env, policy)
rollout = collect_rollout(runner, policy, num_steps=T, generator=torch.Generator().manual_seed(1))
print({k: tuple(getattr(rollout, k).shape) for k in ("option", "decision", "sub_acted", "done", "reward")})

# %%
fig, ax = plt.subplots(figsize=(12, 3.2))
cmap = ListedColormap(SUBPOLICY_COLORS[:K])
ax.imshow(rollout.option.T.numpy(), cmap=cmap, vmin=-0.5, vmax=K - 0.5, aspect="auto", interpolation="nearest")
tt, bb = np.nonzero(rollout.decision.numpy())
ax.scatter(tt, bb, marker="|", s=120, c="black", label="master decides")
tt, bb = np.nonzero(rollout.done.numpy())
ax.scatter(tt, bb, marker="x", s=40, c="white", label="episode ends")
ax.set_xlabel("primitive step t"); ax.set_ylabel("env b")
ax.set_title(f"which sub-policy acts (colour), when the master decides (|), N = {N}")
ax.legend(loc="upper right", fontsize=8, framealpha=0.9);

# %% [markdown]
# Each colour run is N = 4 steps long unless an episode ends first (a Done or the 50-step cap):
# then the new episode's first step is a decision. Untrained, the master says Done about one step in
# six, so episodes are short.
#
# Here is one episode on the map, each step coloured by the sub-policy that chose it (grey: the
# master's Done). So that it runs long enough to show a few options, this policy's Done head starts
# at a probability of 2% instead of the default `done_prior = 1/6` (what a uniform policy over the
# six actions would give Done). We step one env by hand to record its poses:

# %%
walker = HierarchicalPolicy(num_options=K, option_len=N, done_prior=0.02, generator=torch.Generator().manual_seed(0))
one = BatchedImageGoalEnv(["kitchen_00"], num_envs=1, seed=0, max_steps=50)
one.set_task(env.task)
obs, state, first = one.reset(), walker.initial_state(1), torch.ones(1, dtype=torch.bool)
gen = torch.Generator().manual_seed(3)
record = {"scene": "kitchen_00", "target": env.task.target, "poses": [one.poses[0]], "actions": [], "options": []}
for _ in range(50):
    out, state = walker.act(obs, state, first, gen)
    obs, reward, terminated, truncated, info = one.step(out.action.numpy())
    a = int(out.action[0])
    record["actions"].append(a)
    record["options"].append(int(out.option[0]) if a != Action.Done else -1)
    record["poses"].append(one.poses[0] if not (terminated[0] or truncated[0]) else record["poses"][-1])
    first = torch.from_numpy(terminated | truncated)
    if first[0]:
        record["success"] = bool(info["success"][0])
        break
print(len(record["actions"]), "steps:", [Action(a).name for a in record["actions"]])
plot_trajectories("kitchen_00", record, color_by="option")

# %% [markdown]
# ## The master's reward is the sum over its option
#
# The master acts on a slower clock: one decision, then N steps of a sub-policy. Its reward for a
# decision at step $t_k$ is what the option earned over its $L_k$ steps,
# $R_k = \sum_{i < L_k} \gamma^i r_{t_k+i}$, and its next value is $\gamma^{L_k} V(s_{t_k+L_k})$: a
# semi-MDP. `option_rewards` computes both, non-zero at decision steps only:

# %%
R, discount = option_rewards(rollout.reward, rollout.decision, rollout.done, gamma=1.0)
b = 0
print("reward  ", rollout.reward[:, b].numpy().round(2)[:20])
print("decision", rollout.decision[:, b].int().numpy()[:20])
print("R_k     ", R[:, b].numpy().round(2)[:20])

# %% [markdown]
# ## Routing each step's data to its sub-policy
#
# A step's move was chosen by exactly one sub-policy (or by none, when the master said Done), so
# its policy-gradient term must train *that* head only. `route_to_subpolicies(option, sub_acted, K)`
# is the pure function that says which: a `(T, B, K)` mask with one True per step where a
# sub-policy acted.

# %%
route = route_to_subpolicies(rollout.option, rollout.sub_acted, K)
print("route", tuple(route.shape), "| steps per sub-policy:", route.sum(dim=(0, 1)).tolist(),
      "| steps with the master's Done:", int((~rollout.sub_acted).sum()))
assert (route.sum(-1) == rollout.sub_acted.long()).all()  # one sub-policy per step, none on Done

# %% [markdown]
# The actor-critic loss (notebook 4b takes it apart; `ultra_lite/algos/a2c.py`) uses the mask: per-step
# advantages train the Done head and the acting sub-policy, option-level advantages train the
# option head. With `num_options=K` it also logs each sub-policy's share:

# %%
loss, stats = a2c_loss(rollout, A2CConfig(), num_options=K)
print("steps routed to each sub-policy:", stats["charts/subpolicy_steps"])
print("each sub-policy's policy loss:  ", np.round(stats["losses/subpolicy"], 4).tolist())
loss.backward()
grads = policy.theta["subpolicies"].w2.grad.abs().sum(dim=(1, 2))
print("|gradient| reaching each head:  ", [round(float(v), 4) for v in grads])

# %% [markdown]
# Over 8 envs × 48 steps every head acted somewhere. On a rollout of one env and 6 steps only one
# or two options ran, and only their heads receive a gradient — the others' is exactly zero
# (their entropy bonus too is counted only where they acted):

# %%
policy.zero_grad()
small = collect_rollout(Runner.start(one, policy), policy, num_steps=6, generator=torch.Generator().manual_seed(5))
a2c_loss(small, A2CConfig(), num_options=K)[0].backward()
print("options in control:", small.option[:, 0].tolist(), "| a sub-policy acted:", small.sub_acted[:, 0].int().tolist())
print("|gradient| per head:", [round(float(v), 4) for v in policy.theta["subpolicies"].w2.grad.abs().sum(dim=(1, 2))])

# %% [markdown]
# ## Summary
#
# * φ (master: goal, LSTM, option/Done/value heads) is task-specific; θ (encoder + K sub-policy
#   heads) is shared and sees no goal.
# * The master picks an option at episode starts and every N steps; the option acts for N steps
#   unless the episode ends. The master issues Done, at any step.
# * The master's reward is the sum of its option's rewards (a semi-MDP); each step's gradient goes
#   to the sub-policy that chose the step.
#
# ## Exercises
#
# **4.1 When does the master decide?** Write `decision_mask(first, option_len)`: `first` is a
# `(T, B)` bool tensor, True where the observation at step t starts an episode (`first[0]` is all
# True). The master decides at t when `first[t]`, or when the option in control has already run
# `option_len` steps. Return the `(T, B)` bool mask. *Judged on random episode boundaries, and
# against the `decision` of a real rollout.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The master decides at an episode's first step and whenever the running option has run N steps.
#
# <details><summary>Hint 2: the method</summary>
#
# Walk forward in t with a per-env counter of the current option's steps; a decision resets it to
# 1, any other step adds 1.
#
# <details><summary>Hint 3: the code</summary>
#
# Walk forward in t, keeping for each env a counter of the steps the current option has run:
# `decision[t] = first[t] | (count >= option_len)`, then `count = 1` where the master decided and
# `count + 1` elsewhere (`torch.where`). Look at the figure above: every coloured run is N long.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def decision_mask(first, option_len):
    """first: (T, B) bool tensor (first[0] all True). Returns (T, B) bool: the master decides."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_decision_mask

check_decision_mask(decision_mask)

# %% [markdown]
# **4.2 Routing.** Write `route(option, sub_acted, num_options)`: from `option` (`(T, B)` int64,
# the sub-policy in control) and `sub_acted` (`(T, B)` bool, a sub-policy chose the action),
# return the `(T, B, K)` bool mask that is True at `[t, b, k]` iff sub-policy k chose the action
# at step t of env b, without calling `route_to_subpolicies` (the check refuses an answer that
# does). *Judged against `route_to_subpolicies` on random inputs.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Each step's action came from one sub-policy, the option then running, unless the master pressed Done.
#
# <details><summary>Hint 2: the method</summary>
#
# Compare the option index with every k by broadcasting to (T, B, K), then mask out the steps
# the sub-policies did not act.
#
# <details><summary>Hint 3: the code</summary>
#
# Compare `option.unsqueeze(-1)` (shape `(T, B, 1)`) with `torch.arange(num_options)` (shape `(K,)`):
# broadcasting gives `(T, B, K)`. Then `&` with `sub_acted.unsqueeze(-1)` removes the Done steps.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def route(option, sub_acted, num_options):
    """option: (T, B) int64; sub_acted: (T, B) bool. Returns a (T, B, K) bool tensor."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_route

check_route(route)

# %% [markdown]
# **4.3 The option's return.** Write `option_return(reward, decision, done)` for γ = 1: at each
# decision step t, the sum of the rewards from t until the option ends — before the next decision,
# after a step that ends the episode (`done[t]`), or at the end of the rollout — and 0 at every
# other step. All inputs are `(T, B)`; return a `(T, B)` float tensor, computed yourself (not with
# `option_rewards`). *Judged against `option_rewards(..., gamma=1.0)`.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* An option's return is the sum of the rewards from its decision to its last step.
#
# <details><summary>Hint 2: the method</summary>
#
# Go backwards in t with a running sum per env, restarting it where an option ends (a Done, the
# next decision, the rollout's end), and keep it only at decision steps.
#
# <details><summary>Hint 3: the code</summary>
#
# Go backwards in t with a running sum per env. The option running at t ends after t when
# `done[t]`, or when the master decides at t + 1 (or t is the rollout's last step): there the running
# sum restarts at `reward[t]`; elsewhere it is `reward[t] + running`. Write it out at decision steps
# only (`torch.where(decision[t], running, 0)`).
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def option_return(reward, decision, done):
    """reward: (T, B) float; decision, done: (T, B) bool. Returns (T, B) float."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_option_return

check_option_return(option_return)

# %% [markdown]
# **4.4 The option-level advantage, with γ < 1.** The option head is trained on the master's own
# advantage, at its own clock. An option chosen at $t_k$ that runs $L_k$ steps earns
# $R_k = \sum_{i<L_k} \gamma^i r_{t_k+i}$ and hands over to the state $s_{t_k+L_k}$, which is
# $L_k$ steps later, so its one-step semi-MDP advantage is
#
# $$A_k = R_k + \gamma^{L_k}\, V(s_{t_k+L_k}) - V(s_{t_k})$$
#
# with nothing to bootstrap when the option's last step ended the episode, and
# $V(s_{t_k+L_k})$ = `bootstrap_value` when the option is cut by the rollout's end. Write
# `option_advantage(reward, value, done, decision, bootstrap_value, gamma)`: `(T, B)` inputs but
# `bootstrap_value` `(B,)`; return the `(T, B)` advantages, 0 at steps where the master does not
# decide. Do not call `option_rewards` or `option_advantages`. *Judged against `option_advantages`
# at λ = 0 on random rollouts at γ = 0.99, 0.9, 0.5 and 1, and on a real rollout; an answer that
# forgets to discount inside the option, or bootstraps with γ instead of γ^{L_k}, is told so.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* With γ < 1 the option's return is discounted inside the option and bootstraps from the value
# where it ends.
#
# <details><summary>Hint 2: the method</summary>
#
# Extend 4.3's backward loop with the discount to the option's end and whether that end closed the
# episode; the advantage at a decision step is the return plus the discounted next value (none if
# the episode ended) minus the value there.
#
# <details><summary>Hint 3: the code</summary>
#
# Extend your 4.3 backwards loop with two more running quantities per env: the discount to the
# option's end (`gamma` at the option's last step, `gamma * disc` before it) and whether that last
# step ended the episode. Also carry `next_v`: at the option's last step t it is `value[t + 1]` (or
# `bootstrap_value` at t = T − 1). At a decision step the advantage is
# `ret + (0 if ended else disc) * next_v - value[t]`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def option_advantage(reward, value, done, decision, bootstrap_value, gamma):
    """reward, value: (T, B) float; done, decision: (T, B) bool; bootstrap_value: (B,).
    Returns (T, B): A_k = R_k + γ^{L_k} V(s_{t_k + L_k}) − V(s_{t_k}) at decision steps, 0 elsewhere."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_option_advantage

check_option_advantage(option_advantage)

# %% [markdown]
# **4.5 Derive.** Write `decisions_in_episode(T, N)`: how many times the master policy φ decides in
# an episode of `T` steps when every option runs `N` steps and nothing ends the episode early (its
# first step is a decision). *Judged by a number, at inputs drawn afresh for the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Decisions fall on steps 0, N, 2N, …: count them below T.
#
# <details><summary>Hint 2: the method</summary>
#
# The decision steps are the multiples of N in [0, T): there are ⌈T / N⌉ of them.
#
# <details><summary>Hint 3: the code</summary>
#
# `return -(-T // N)` (integer ceiling division) or `math.ceil(T / N)`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def decisions_in_episode(T, N):
    """An episode of T steps with no Done before its end, options of N steps. Returns how many times the master decides (an int)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_decisions_in_episode

check_decisions_in_episode(decisions_in_episode)
