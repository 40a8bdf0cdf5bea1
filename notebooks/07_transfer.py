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
# # 7. Transfer to object-goal navigation
#
# Meta-training never saw an object label. Meta-testing (Section 3.6) is where labels arrive:
# *"we fix the learned sub-policies from meta-training process, and employ A3C to train a new
# master policy on a few new scenes. The inputs of the master policy are the egocentric
# observation of current state and the word embedding of the target object."* Then the agent is
# evaluated on unseen scenes.
#
# So: θ (the sub-policies; the perception encoder is frozen everywhere) frozen; a **new** master φ
# whose goal is a **word vector** (notebook 4's pipeline figure, right panel);
# A2C on the 20 training scenes with SAVN's rewards; the checkpoint chosen on the validation
# episodes; the numbers reported on the test episodes.
#
# **What the reference run shows, in brief** (the cell after the imports writes it from the
# committed result files): meta-testing over ULTRA's frozen θ learns — every seed ends far above
# Random — but it ends below A3C, which trains the whole policy from scratch, and the same θ
# trained on at meta-test (a row beyond the paper) does better than frozen. Freezing θ, as the
# paper prescribes, costs ULTRA here.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np
import torch

import ultra_lite  # noqa: F401
from ultra_lite.algos.transfer import evaluate, load_committed_theta, train_master
from ultra_lite.algos.ultra import make_learner, meta_train
from ultra_lite.envs.scene_cache import word_vectors
from ultra_lite.exercises import budget
from ultra_lite.provenance import setup_torch
from ultra_lite.experiments.methods import job_configs
from ultra_lite.algos.transfer import TransferConfig
from ultra_lite.runs import load_checkpoint, seeded
from ultra_lite.viz.scene_drawing import plot_episode_strip, plot_trajectories
from ultra_lite.world import split_scenes
from ultra_lite.experiments.findings import reference_findings
from ultra_lite.experiments.runner import reference_results_dir
from ultra_lite.world.scene import DATA_DIR
from IPython.display import Markdown, display

setup_torch()
BUDGET = budget()
display(Markdown(reference_findings("transfer")))
BUDGET

# %% [markdown]
# ## Word vectors
#
# The target is named to the master by a fixed embedding of its class name: 384-dimensional unit
# vectors from all-MiniLM-L6-v2, computed once by `scripts/make_embeddings.py` and frozen in
# `data/embeddings/targets.json`. The paper says only that the master reads "the word embedding
# of the target object"; that it was GloVe is an **inference** — GloVe is what SAVN, whose protocol
# ULTRA follows, uses — not something the paper states. Any fixed embedding plays the same role.
# Similar names get similar vectors, which is all the master can exploit:

# %%
vectors, classes = word_vectors()
print(vectors.shape, "unit norm:", np.allclose(np.linalg.norm(vectors, axis=1), 1.0, atol=1e-5))
similarity = vectors @ vectors.T  # cosine similarity of unit vectors
plt.figure(figsize=(7, 6))
plt.imshow(similarity, cmap="viridis")
plt.xticks(range(len(classes)), classes, rotation=90, fontsize=8)
plt.yticks(range(len(classes)), classes, fontsize=8)
plt.colorbar(label="cosine similarity")
plt.title("the 18 target classes' word vectors");

# %% [markdown]
# ## The θ to transfer
#
# Meta-testing starts from a meta-trained θ. The committed reference results hold each seed's θ
# after its 400 tasks of Algorithm 1 (`data/results/ref2m/runs/ultra__seed0/checkpoints/`; this
# notebook loads seed 0's: its test Success is the first of the seeds listed above); if they are not there, we meta-train a few tasks
# here (far too few to learn much — this notebook is about the mechanics; notebook 8 has the numbers).

# %%
meta_config = job_configs("ultra", BUDGET.pick(default="quick", ci="smoke")).pretrain
policy = make_learner(meta_config, seeded(0, 0)[1])
reference = load_committed_theta(policy, reference_results_dir())
if reference:
    print("θ from the committed reference run:", reference.relative_to(DATA_DIR))
else:
    meta_config.num_tasks = BUDGET.pick(default=12, ci=2)
    meta_config.scenes = split_scenes("meta_train")[::6]  # ten meta-training scenes
    ms = meta_train(meta_config, progress=False)
    policy.theta.load_state_dict(ms.meta_theta.state_dict())
    print(f"no committed reference θ that fits (data/results/ref2m/**/ultra__seed0/**/pretrain_final.pt): meta-trained "
          f"{meta_config.num_tasks} tasks here instead")

# %% [markdown]
# ## Training the new master
#
# `train_master(policy, TransferConfig)` replaces the master with a fresh one whose goal is the word
# vector (`policy.reset_master(generator, goal="vector", goal_dim=384)`), freezes θ
# (`train_shared = False`: the encoder and sub-policies run under `no_grad`, and only φ is in the
# optimizer), trains with A2C on the training scenes, validates every `eval_every` updates on the
# fixed validation episodes and keeps the best checkpoint by validation SPL.

# %%
transfer_config = TransferConfig(
    updates=BUDGET.pick(default=80, ci=4), eval_every=BUDGET.pick(default=40, ci=2),
    val_episodes=BUDGET.pick(default=40, ci=8), num_envs=BUDGET.pick(default=32, ci=4), eval_envs=16)
print(transfer_config)
result = train_master(policy, transfer_config, progress=False)
policy = result["policy"]  # holds the best validation weights
for h in result["history"]:
    print(f"after {h['updates']:4d} updates: training success {100 * h['train/success_rate']:5.1f}% | "
          f"validation Success {h['val/success_all']:5.1f}%  SPL {h['val/spl_all']:5.2f}%")
frozen = all(not p.requires_grad or p.grad is None for p in policy.shared_parameters())
print("θ received no gradient:", frozen, "| best by validation SPL:", result["best"]["updates"], "updates")

# %% [markdown]
# ## Evaluation on the test episodes
#
# `evaluate(policy, "test")` plays every fixed test episode once (cap 100 steps) and returns the
# per-episode records, the paper's summary (Success and SPL in percent, all and L ≥ 5) and the same
# per room category. The records carry the poses, actions and the sub-policy in control at each
# step, so they can be drawn.

# %%
test = evaluate(policy, "test", limit=BUDGET.pick(default=200, ci=16))
print("test:", {k: round(v, 2) if isinstance(v, float) else v for k, v in test["summary"].items()})
cats = list(test["by_category"])
fig, ax = plt.subplots(figsize=(7, 2.8))
ax.bar(np.arange(len(cats)) - 0.2, [test["by_category"][c]["success_all"] for c in cats], 0.4, label="Success")
ax.bar(np.arange(len(cats)) + 0.2, [test["by_category"][c]["spl_all"] for c in cats], 0.4, label="SPL")
ax.set_xticks(range(len(cats)), cats)
ax.set_ylabel("%")
ax.legend()
ax.set_title("per room category (test subset)", fontsize=10);

# %%
records = test["records"]
episode = max(records, key=lambda r: (r["success"], min(r["steps"], 30)))  # a success if there is one
others = [r for r in records if r["scene"] == episode["scene"] and r is not episode][:3]
plot_trajectories(episode["scene"], [episode] + others, color_by="option")

# %%
plot_episode_strip(episode["scene"], episode, n_frames=8)

# %% [markdown]
# A master trained for a few dozen updates here, even over the committed θ, is far short of the
# reference run's 6,400 meta-testing updates (the `ref2m` profile's `transfer_updates`); do not
# read anything into these numbers. The
# comparison the paper makes — ULTRA's θ against DIAYN's, Curiosity's, and against learning from
# scratch, all with the same meta-testing budget — is Table 1, in notebook 8, and its first lines
# above: on the reference run, the frozen θ is no head start over learning from scratch.
#
# ## Summary
#
# * Meta-testing keeps θ frozen and learns a new master whose goal is the target's word vector; only
#   the master is in the optimizer.
# * The best master is chosen on the fixed validation episodes; the reported numbers come from the
#   fixed test episodes, overall, on L ≥ 5 and per room category.
# * `evaluate` returns per-episode records with poses, actions and options, which the figures and the
#   viewer draw.
#
# ## Exercises
#
# **7.1 Nearest targets.** Write `nearest_targets(vectors, classes, query, k)`: the `k` classes whose
# word vectors are most similar (cosine) to the vector of class `query`, most similar first,
# `query` itself excluded. `vectors` is `(C, D)` (not necessarily unit norm), `classes` the names in
# row order. *Judged on the kit's word vectors and on made-up ones.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Cosine similarity ignores the vectors' lengths; a plain dot product does not.
#
# <details><summary>Hint 2: the method</summary>
#
# Normalise every row to unit length, score every class by its dot product with the query, sort
# from most similar, and leave out the query itself.
#
# <details><summary>Hint 3: the code</summary>
#
# Normalise the rows (`v / np.linalg.norm(v, axis=1, keepdims=True)`); the cosine similarities to the
# query are then one matrix-vector product. Sort by decreasing similarity (`np.argsort(-sim,
# kind="stable")`), drop the query's own row, keep k names.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def nearest_targets(vectors, classes, query, k):
    """Returns a list of k class names, most similar first."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_nearest_targets

check_nearest_targets(nearest_targets)

# %% [markdown]
# **7.2 What meta-testing trains, counted (derive).** With θ frozen, meta-testing trains the master
# φ alone: the layers the cell below prints. Derive how many numbers that is, and write
# `master_scalars(goal_dim, num_options, hidden)`: the count of φ's scalars for word-vector goals of
# `goal_dim` numbers, K = `num_options` options and an LSTM of `hidden` units (the policy's
# `master_hidden`; the features stay 256 and the goal and view embeddings 64 wide). A `Linear(a, b)`
# holds a·b + b numbers, a `LayerNorm(n)` 2n, an `LSTMCell(i, h)` 4h·(i + h) + 8h. Before you
# count, decide which of the printed sizes move with `goal_dim`, with K and with `hidden`, and which
# do not (the LSTM's input of 134 is one of them). The cell after the check puts your count beside
# θ's: the share of the network ULTRA adapts at meta-test. *Judged for the grade at sizes drawn
# afresh, against a policy built with them.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Go layer by layer through `print(policy.phi)`. Only the goal's first Linear reads
# `goal_dim`; only the heads' width reads K (they emit the K option logits and two more numbers).
#
# <details><summary>Hint 2: the method</summary>
#
# The LSTM's input is the two 64-wide embeddings and a one-hot of the 6 actions (134, whatever K
# is); its hidden size is `hidden`, and the heads read `hidden` numbers and emit K + 2.
#
# <details><summary>Hint 3: the code</summary>
#
# `goal = goal_dim * 64 + 64 + 2 * 64 + 64 * 64 + 64`, `view = 256 * 64 + 64 + 2 * 64`,
# `lstm = 4 * hidden * (134 + hidden) + 8 * hidden`, `heads = (num_options + 2) * (hidden + 1)`;
# return their sum.
#
# </details>
# </details>
# </details>

# %%
from ultra_lite.agents import HierarchicalPolicy

shown = HierarchicalPolicy(num_options=7, goal="vector", goal_dim=384, generator=torch.Generator().manual_seed(0))
print(shown.phi)  # the meta-test master of the reference runs: 384-number word vectors, K = 7, 128 LSTM units

# %% tags=["exercise"]
def master_scalars(goal_dim, num_options, hidden):
    """goal_dim, num_options (K), hidden: ints. Returns the number of φ's scalars (an int)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_master_scalars

check_master_scalars(master_scalars)

# %%
theta_scalars = sum(p.numel() for p in shown.theta.parameters())
try:
    phi_count = master_scalars(384, 7, 128)
    print(f"φ, trained at meta-test: {phi_count:,} scalars; θ, frozen: {theta_scalars:,} "
          f"({100 * phi_count / (phi_count + theta_scalars):.0f} % of the network adapts)")
except NotImplementedError:
    print(f"θ, frozen: {theta_scalars:,} scalars; solve 7.2 to set φ's count beside it")

# %% [markdown]
# **7.3 Checkpoint selection.** Write `select_best(history, metric)`: from a list of validation
# records (dicts as in `result["history"]`, each with `"updates"` and `"val/<metric>"`), return the
# record with the highest `val/<metric>`, the earliest on ties. *Judged on made-up histories
# including ties.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Keep the best record seen so far; think about what a tie should do.
#
# <details><summary>Hint 2: the method</summary>
#
# One pass over the history, replacing the best only on a strictly higher validation value, so
# the earliest wins ties.
#
# <details><summary>Hint 3: the code</summary>
#
# One pass over the history, keeping the best record so far; replace it only on a *strictly* higher
# `record[f"val/{metric}"]`, so that the earliest wins a tie.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def select_best(history, metric):
    """history: list of dicts; metric: e.g. "spl_all". Returns the chosen dict."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_select_best

check_select_best(select_best)

# %% [markdown]
# **7.4 Meta-testing in miniature.** Write the transfer stage yourself, on notebook 6's toy
# corridor (whose goal comes as a one-hot "word vector" of the target cell): `toy_transfer(state,
# task, updates)` with `state = toy_state(seed)` from `ultra_lite.exercises.nb06`, its
# `meta_theta` standing for the meta-trained θ. Set the task; load θ into the working copy
# (`policy.theta.load_state_dict(state.meta_theta.state_dict())`); give the policy a **new master
# for word-vector goals**, `policy.reset_master(state.gen, goal="vector", goal_dim=state.env.length)`;
# freeze θ (`policy.train_shared = False`); then `updates` A2C updates of the master alone — Adam
# (`make_adam`) at `config.master_lr` over `policy.master_parameters()`, each on a
# `collect_rollout(runner, policy, config.a2c.rollout_steps, state.gen)`, gradients clipped to
# `config.a2c.max_grad_norm` — and return the success rate over the episodes that ended.
# *Judged against the reference from the same seed: θ bit for bit unchanged, the master's goal a
# word vector, φ after training, and the success rate.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Meta-testing is a warm-up without a joint period: only the new master trains.
#
# <details><summary>Hint 2: the method</summary>
#
# Set the task, load the meta-trained θ, and run `updates` A2C updates of the master alone,
# drawing everything from `state.gen`; return the success rate.
#
# <details><summary>Hint 3: the code</summary>
#
# It is notebook 6's warm-up period with a master of another goal type, run for `updates`
# updates, and nothing after it. Everything random comes from `state.gen`, in the order above.
# `from ultra_lite.algos.a2c import Episodes, Runner, a2c_loss, collect_rollout, make_adam`.
#
# </details>
# </details>
# </details>

# %%
import torch  # noqa: E402 - the Exercises section stands alone

from ultra_lite.algos.a2c import Episodes, Runner, a2c_loss, collect_rollout, make_adam  # noqa: E402, F401
from ultra_lite.envs.toy import ToyTask  # noqa: E402, F401
from ultra_lite.exercises.nb06 import toy_state  # noqa: E402, F401


# %% tags=["exercise"]
def toy_transfer(state, task, updates):
    """state: toy_state(seed) (notebook 6); task: a ToyTask; updates: int. Returns the success rate."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_toy_transfer

check_toy_transfer(toy_transfer)

# %% [markdown]
# **7.5 Derive, then run.** Write `expected_best_of_two(mu, sigma)`: why a checkpoint chosen on
# validation looks better there than it is: two checkpoints of the same true quality have
# independent validation scores N(μ, σ²); derive the expected score of the one you pick (the
# larger). The check runs a seeded simulation beside your formula. *Judged by a number, at inputs
# drawn afresh for the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* max(X, Y) = (X + Y)/2 + |X − Y|/2.
#
# <details><summary>Hint 2: the method</summary>
#
# X − Y is N(0, 2σ²), and E|Z| = s·√(2/π) for Z ~ N(0, s²): so E max = μ + ½ · σ√2 · √(2/π).
#
# <details><summary>Hint 3: the code</summary>
#
# `return mu + sigma / math.sqrt(math.pi)`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def expected_best_of_two(mu, sigma):
    """Two checkpoints whose validation scores are independent N(mu, sigma²). Returns the expected validation score of the better one (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_expected_best_of_two

check_expected_best_of_two(expected_best_of_two)
