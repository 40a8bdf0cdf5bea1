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
# # 6. Algorithm 1: ULTRA meta-training
#
# Notebooks 3–5 built the parts; Algorithm 1 of the paper puts them in one loop. Numbered as
# LaTeX's `algpseudocode` numbers the paper's listing (every statement, `end for`, `end if` and
# `end while` included, one line each):
#
# ```text
#  1  randomly initialise θ, φ, μ
#  2  Π ← [ ]
#  3  while not converged do
#  4      s_0 ← e_i.start_state
#  5      collect rollout τ_i^G(s_0, ..., s_T) using π_μ^G
#  6      s* ← s_T
#  7      o* ← o_T
#  8      set task τ_i = SetTask(s_0, s*, o*)
#  9      for w = 0, 1, ..., W (warm-up period) do
# 10          collect rollout τ_i^w using π_{φ_i,θ}
# 11          φ_i ← φ_i + α ∇_φ J(τ_i^w, π_{φ_i,θ})
# 12      end for
# 13      θ̃ = θ
# 14      for j = 0, 1, ..., J (joint update period) do
# 15          collect rollout τ_i^j using π_{φ_i,θ̃}
# 16          φ_i ← φ_i + α ∇_φ J(τ_i^j, π_{φ_i,θ̃})
# 17          θ̃ ← θ̃ + α ∇_θ J(τ_i^j, π_{φ_i,θ̃})
# 18      end for
# 19      θ ← θ + β(θ̃ − θ)                              (Reptile, sub-policies only)
# 20      evaluate R_G as Eq. 3 and update π_μ^G
# 21      if len(Π) == 4 then
# 22          Π.pop(0)
# 23      end if
# 24      Π.append(μ)
# 25  end while
# ```
#
# (The loops as printed run W + 1 and J + 1 times; the kit reads them as W and J updates.)
#
# **An ordering the listing leaves open: Π before μ's update.** Lines 20–24 update μ, then
# append "μ" to Π. Read literally, the μ appended is the updated one, the policy that will walk
# the next task; Eq. 2 would then compare that policy with itself, a KL of 0, and one of the four
# diversity terms would always vanish. The kit snapshots μ into Π *before* line 20's update, so Π
# holds the four policies that walked the four previous tasks and never the one walking the
# current task (an inference; `ultra_lite.algos.ultra`'s module docstring).
# `ultra_lite.algos.ultra` follows the listing: `init_meta_learner(config)` is lines 1–2,
# `run_task(state, i)` is one pass of the loop (lines 4–24), and `meta_train(config, out)` is the
# loop with logging, checkpoints and resume. Here we run a short meta-training and watch the
# generator's curriculum as it happens.
#
# **What the reference run shows, in brief** (the next cell writes it from the committed result
# files): each reference ULTRA job ran 400 tasks of Algorithm 1 with the settings below. The
# generator's tasks stay short (two or three actions) and lengthen only slowly; in three seeds of
# five a third or more of the tasks sit at the learner's frontier (r between 0.2 and 0.8), in the
# other two fewer, with more tasks the learner never solves. Reptile's steps have some direction
# (θ drifts further than a random walk of the same steps would) but less than twice as far. Both
# kinds of number are met by a θ that never moves on some seeds (θ held at θ_0), so neither shows
# that θ learns; what does is the learner's r on the tasks one action away, which rises over every
# reference run and not over the held θ_0's. The
# paragraph gives each seed's numbers against the kit's targets; `docs/tuning.md` logs how the
# settings were chosen, and the row "ULTRA (Algorithm 1 as first written)" keeps the old ones, whose
# generator ran ahead of its learner.

# %%
# %matplotlib inline
import tempfile
from pathlib import Path

import numpy as np
from IPython.display import Markdown, display

import ultra_lite  # noqa: F401
from ultra_lite.algos.ultra import init_meta_learner, meta_train, run_task
from ultra_lite.exercises import budget
from ultra_lite.provenance import setup_torch
from ultra_lite.experiments.methods import job_configs
from ultra_lite.runs import RunDir
from ultra_lite.viz.diagrams import algorithm1_timeline
from ultra_lite.viz.common import NotebookFigure
from ultra_lite.viz.scene_drawing import plot_curriculum
from ultra_lite.world import split_scenes
from ultra_lite.experiments.findings import reference_findings
from ultra_lite.experiments.runner import reference_results_dir
from ultra_lite.world.scene import DATA_DIR

setup_torch()
BUDGET = budget()
display(Markdown(reference_findings("algorithm1")))
BUDGET

# %% [markdown]
# ## The settings
#
# The paper leaves N, W, J, k, λ, η, β and the generator's cap unstated. The kit's choices live in
# one dataclass, `MetaTrainConfig`, with the reason for each value in its docstring; profiles
# (`smoke`, `quick`, `full`) scale the budget. We start from `quick` and make it short: three
# meta-training scenes (so that each scene's fixed start gets several tasks, as in the paper's
# Figure 2) and a few dozen tasks. No object labels are used anywhere in meta-training.

# %%
config = job_configs("ultra", BUDGET.pick(default="quick", ci="smoke")).pretrain
meta_scenes = split_scenes("meta_train")
config.scenes = [meta_scenes[0], meta_scenes[20], meta_scenes[40]]  # a bathroom, a bedroom, a kitchen
config.num_tasks = BUDGET.pick(default=50, ci=4)
print(f"scenes {config.scenes}")
print(f"K = {config.num_options} sub-policies, N = {config.option_len} steps per option, "
      f"W = {config.warmup_updates} warm-up and J = {config.joint_updates} joint updates per task")
print(f"a rollout is T × B = {config.a2c.rollout_steps} × {config.num_envs} frames; "
      f"β = {config.reptile_beta}; Eq. 3: k = {config.k}, λ = {config.lam}, η = {config.eta}; "
      f"generator cap {config.generator_max_steps} steps")

# %% [markdown]
# One pass of the loop against time, at these settings: who is updated when. The warm-up trains
# only the fresh master; the joint period trains it and the working copy θ̃; θ itself moves once,
# at line 19; the generator learns once, at line 20, from the learner's success rate over the
# task's W + J rollouts.

# %%
algorithm1_timeline(config.warmup_updates, config.joint_updates, config.a2c.rollout_steps, config.num_envs)

# %% [markdown]
# ## One task, step by step
#
# `init_meta_learner` builds everything Algorithm 1 carries from task to task: the batched
# image-goal env, the policy π_{φ,θ} (its `theta` is the working copy), the meta parameters θ
# (`meta_theta`) with Reptile's `SGD(lr=β)`, the generator μ with its optimizer, Π, and one fixed
# start pose per scene (`e_i.start_state`).

# %%
state = init_meta_learner(config)  # Algorithm 1, lines 1-2
record = run_task(state, 0)  # lines 4-24, once
for key in ("scene", "start", "target", "generator/steps", "generator/distance", "learner/success_rate",
            "learner/episodes", "reward/success_term", "reward/step_term", "reward/diversity_term", "reward/total",
            "reptile/step_norm", "charts/frames", "charts/fps"):
    value = record.get(key)
    print(f"{key:<24} {value:.4g}" if isinstance(value, float) else f"{key:<24} {value}")

# %% [markdown]
# Read it against the pseudocode: the generator walked `generator/steps` actions (its task is
# `generator/distance` actions away from the start); the learner's success rate over every episode
# of the task's W + J rollouts is `r`; Eq. 3's three terms and their sum are the generator's
# reward; `reptile/step_norm` is ‖θ̃ − θ‖ before the Reptile step moved θ by β of it.
#
# ## The curriculum, live
#
# Now the loop (this is `meta_train` without its logging and checkpoints). The figure updates every
# few tasks: the generator's walk length and the task's distance, the learner's success rate, and
# the three terms of R_G.

# %%
def draw(fig, records):
    fig.clear()
    axes = fig.subplots(1, 3)
    t = [r["task"] for r in records]
    axes[0].plot(t, [r["generator/steps"] for r in records], ".-", label="generator steps n")
    axes[0].plot(t, [r["generator/distance"] for r in records], ".-", label="task distance")
    axes[0].set_title("the tasks the generator proposes", fontsize=10)
    axes[1].plot(t, [r["learner/success_rate"] for r in records], ".-", color="tab:green")
    axes[1].set_ylim(-0.02, 1.02)
    axes[1].set_title("the learner's success rate r", fontsize=10)
    for key, label in (("reward/success_term", "k(1 - r)"), ("reward/step_term", "-λn"),
                       ("reward/diversity_term", "η KL"), ("reward/total", "R_G")):
        axes[2].plot(t, [r.get(key, 0.0) for r in records], ".-", label=label, lw=2 if key == "reward/total" else 1)
    axes[2].set_title("Eq. 3, term by term", fontsize=10)
    axes[0].legend(fontsize=8)
    axes[2].legend(fontsize=8)
    for ax in axes:
        ax.set_xlabel("task")
        ax.grid(alpha=0.3)


# %%
records = [record]
fig = NotebookFigure(figsize=(14, 3.6), layout="constrained")
handle = display(fig, display_id=True)
for i in range(1, config.num_tasks):
    records.append(run_task(state, i))
    if i % 5 == 0 or i == config.num_tasks - 1:
        draw(fig, records)
        handle.update(fig)
print(f"{len(records)} tasks, {sum(r['charts/frames'] for r in records):,} learner frames, "
      f"{np.mean([r['time/task_s'] for r in records]):.2f} s a task")

# %% [markdown]
# What a run this short shows: the first generator stops early (P(Stop) = 0.5 once it has left
# its start's position), so the first tasks are one or two actions away; every fresh master's Done
# starts at the goal match (logit 500 · (cos(x, g) − 0.995)), so its episodes run on until the view
# matches the goal image, and the tasks one action away are solved most of the time; longer tasks
# are mostly failed at first, and pay the generator close to k. θ takes its Reptile step every
# `config.meta_batch` = 16 tasks (a shorter last batch too), along the mean of their θ̃ − θ (`reptile/outer_step` in the log). Any trend of the curriculum takes more tasks than fit in a notebook
# (the `quick` profile runs 50, `ref2m` 400) — see the committed run below.
#
# The same tasks on the map, in the style of the paper's Figure 2: from each scene's fixed start,
# every task's path from s_0 to s*, darker for later tasks (the path is drawn as the straight line
# start → target; the generator's exact walk is in the log of `meta_train` runs).

# %%
def as_tasks(records):
    return [{"task_index": r["task"], "scene": r["scene"], "start": r["start"], "target": r["target"],
             "path": [r["start"], r["target"]]} for r in records]


plot_curriculum(as_tasks(records), scenes=config.scenes)

# %% [markdown]
# ## `meta_train`: the same loop, logged and resumable
#
# `meta_train(config, out=DIR)` writes `DIR/meta_train.jsonl` (one line per task, the fields of
# `run_task`'s record), checkpoints every `checkpoint_every_tasks` tasks, and resumes from the last
# checkpoint when called again on the same directory. `stop_after` interrupts it on purpose:

# %%
short = job_configs("ultra", "smoke").pretrain
short.scenes, short.num_tasks, short.checkpoint_every_tasks = config.scenes, 4, 2
with tempfile.TemporaryDirectory() as tmp:
    meta_train(short, out=tmp, stop_after=2, progress=False)  # interrupted after 2 tasks
    state2 = meta_train(short, out=tmp, progress=False)  # resumes at task 2 and finishes
    log = RunDir(tmp).read_log("meta_train")
    print(f"{len(log)} tasks logged, {state2.tasks_done} done; checkpoints:",
          sorted(p.name for p in Path(tmp, "checkpoints").glob("*.pt")))

# %% [markdown]
# ## The committed reference run
#
# A trend in the curriculum needs hundreds of tasks: more than a notebook should run. The kit's
# reference results (`ultra-lite reproduce table1 --profile ref2m`, committed under
# `data/results/ref2m/`) keep each ULTRA job's meta-training log; this cell reads seed 0's. Read the
# two curves together: the generator's distance and the learner's success rate r over the 400
# tasks. Eq. 3 pays the generator for the learner's *failures* (the k(1 − r) term, notebook 3) and
# λ charges it for every step it walks, so what keeps the tasks at the edge of what the learner can
# do is the balance of k and λ against the generator's cap, all three left unstated by the paper.

# %%
logs = sorted(reference_results_dir().glob("**/meta_train.jsonl"))
if logs:
    full = RunDir(logs[0].parent).read_log("meta_train")
    print(f"{logs[0].relative_to(DATA_DIR)}: {len(full)} tasks")
    fig = NotebookFigure(figsize=(14, 3.6), layout="constrained")
    draw(fig, full)
    display(fig)
    display(plot_curriculum(as_tasks(full), max_scenes=3))
else:
    state_of = "hold no meta-training log" if reference_results_dir().is_dir() else "are not committed yet"
    print(f"The reference results {state_of} (data/results/ref2m/**/meta_train.jsonl).\n"
          "`ultra-lite train ultra --profile quick --no-transfer --out runs/ultra_quick` meta-trains 50 tasks\n"
          "(a few minutes on two cores); RunDir('runs/ultra_quick/pretrain').read_log('meta_train') then gives a longer "
          "curriculum.")

# %% [markdown]
# ### Every setting tried, against the kit's targets
#
# The reference run is one setting of Algorithm 1. The kit committed others at the same budget
# (tasks that ask for a turn, tasks of turning in place, twice the updates a task, a penalty for
# walking into walls, the last two together, no entropy bonus, a master that decides, with more
# joint updates, with tasks of turning in place) and the null
# of them all: the same meta-testing over the untrained θ_0. This cell judges each job by what the kit asks of meta-training (two movers
# and both turners in θ; a curriculum at the frontier with a rising distance; targets elsewhere;
# Reptile's drift) and sets the test Success and SPL beside θ_0's (`ultra-lite targets`,
# `experiments/targets.py`). Read the θ_0 column first: an untrained θ meets the skill target on
# some seeds, so a setting that meets it there has shown nothing.

# %%
from ultra_lite.experiments.targets import settings_rows, targets_markdown

committed = ["ref2m", "ref2m_turn90", "ref2m_turn_in_place", "ref2m_w24", "ref2m_collision", "ref2m_w24_collision",
             "ref2m_ent0", "ref2m_mlr", "ref2m_mlr_ent0", "ref2m_mlr_ent0_w8", "ref2m_mlr_ent0_turn25",
             "ref2m_mlr_turn25", "ref2m_theta0"]
found = [reference_results_dir().parent / d for d in committed if (reference_results_dir().parent / d / "jobs").is_dir()]
null = reference_results_dir().parent / "ref2m_theta0"
if found:
    rows = settings_rows(found, null=null if null in found else None)
    display(Markdown(targets_markdown(rows, ceiling=reference_results_dir() if reference_results_dir() in found else None)))
else:
    print("No committed results of Algorithm 1's settings (data/results/ref2m*/jobs).")


# %% [markdown]
# ## Summary
#
# * Algorithm 1 per task: the generator proposes (s_0, s*, o*); a fresh master warms up on θ; a
#   joint period trains master and a copy θ̃; Reptile moves θ toward θ̃; Eq. 3 rewards the
#   generator with the learner's success rate; Π keeps its last four policies.
# * `run_task` is one iteration and returns a log record; `meta_train` is the loop, logged,
#   checkpointed and resumable.
# * The generator starts with short tasks by construction. In the reference run its tasks stay
#   near the learner's frontier in most seeds and lengthen slowly; as first written they outran
#   the learner. In a notebook-sized run no trend shows.
# * No committed setting meets the skill and curriculum targets on every seed, and only one is
#   above the untrained θ_0 at meta-test beyond noise (on SPL, below): the table above, and the
#   README's "Algorithm 1's settings against the kit's targets". Skills A3C learned on the object-goal task, frozen the
#   same way, are above θ_0 on SPL on every seed (`docs/tuning.md`, "Skills learned on the task
#   itself, frozen"): the comparison can see skills; Algorithm 1's θ has none it can see.
# * Why the reference θ is worse than θ_0: each task's fresh master chooses near evenly among the
#   options, so every sub-policy is trained towards the same moves and they grow alike. A master
#   that decides (a faster step, no entropy bonus) keeps them apart and removes that harm, and is
#   still only level with θ_0 (`docs/tuning.md`, "A master that decides").
# * With tasks of turning in place on a quarter of the tasks as well, the decided master's θ is
#   the one setting above θ_0 beyond noise, on SPL only, by about a point and a half over ten
#   seeds (confirmed on seeds 5-9, chosen before they ran): a quarter of what skills learned on
#   the task itself give (`docs/tuning.md`, "A decided master with tasks of turning in place").
#
# ## Exercises
#
# **6.1 What a task costs.** Write `frames_per_task(config)`: the number of environment frames the
# meta-learner consumes on one task of Algorithm 1 (the warm-up and joint rollouts; the
# generator's walk is not counted), from a `MetaTrainConfig`. *Judged against the formula on
# several configs and against the `charts/frames` of a real `run_task`.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* A task is a fixed number of rollouts, and a rollout a fixed number of frames.
#
# <details><summary>Hint 2: the method</summary>
#
# Multiply the rollouts a task runs (warm-up and joint) by the steps of a rollout and the envs
# that run in parallel.
#
# <details><summary>Hint 3: the code</summary>
#
# Count rollouts, then frames per rollout. There are `warmup_updates + joint_updates` rollouts per
# task (the kit's reading of lines 9-18), each `a2c.rollout_steps` steps of `num_envs` envs.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def frames_per_task(config):
    """config: a MetaTrainConfig. Returns the learner's frames on one task (an int)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_frames_per_task

check_frames_per_task(frames_per_task)

# %% [markdown]
# **6.2 Spreading R_G over the walk.** REINFORCE needs a reward per state. `generator_update` gives
# the walk's n + 1 states: −λ for each of the first n (one per action executed), η·KL_t at every
# state t, and k(1 − r) at the last; so the rewards sum to R_G. Write
# `generator_returns(kl_per_state, success_rate, k, lam, eta)` returning the undiscounted
# returns-to-go, a length-(n + 1) array (`kl_per_state` has n + 1 entries). *Judged against the
# reference on random walks; the first return must equal Eq. 3's R_G.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* REINFORCE wants a reward at every state whose sum over the walk is R_G.
#
# <details><summary>Hint 2: the method</summary>
#
# Give each state its diversity share, charge λ on every step but the last, put the success term
# on the last state, then take returns-to-go.
#
# <details><summary>Hint 3: the code</summary>
#
# Build the per-state rewards first: `eta * kl`, minus `lam` on all but the last entry, plus
# `k * (1 - r)` on the last. The returns-to-go are a reversed cumulative sum:
# `np.cumsum(reward[::-1])[::-1]`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def generator_returns(kl_per_state, success_rate, k, lam, eta):
    """kl_per_state: (n+1,) array. Returns the (n+1,) returns-to-go (a numpy array)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_generator_returns

check_generator_returns(generator_returns)

# %% [markdown]
# **6.3 Is the curriculum growing?** Write `curriculum_slope(records, key)`: the least-squares
# slope of `record[key]` against `record["task"]` over a list of `run_task` records (in units per
# task). *Judged against a straight-line fit on made-up and real logs.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* A trend is the slope of a straight line fitted through the points.
#
# <details><summary>Hint 2: the method</summary>
#
# Fit a least-squares line of the value against the task index (in whatever order the records
# come) and return its slope.
#
# <details><summary>Hint 3: the code</summary>
#
# `np.polyfit(tasks, values, 1)[0]` is the slope of the least-squares line; the records may come in
# any order and need not start at task 0.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def curriculum_slope(records, key):
    """records: list of dicts with "task" and key. Returns the slope (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_curriculum_slope

check_curriculum_slope(curriculum_slope)

# %% [markdown]
# **6.4 One task of Algorithm 1, end to end.** Write lines 9-19 for one task yourself, on the toy
# corridor so that it runs in a second: `toy_run_task(state, task)`, where `state =
# toy_state(seed)` (below) holds what Algorithm 1 carries from task to task — `state.policy`
# (π_{φ,θ}; `policy.theta` is the working copy), `state.meta_theta` (θ) with
# `state.meta_optimizer` (SGD, lr = β), `state.theta_optimizer` (θ̃'s Adam, created once per run
# and kept from task to task, as Nichol et al. do), `state.env`, `state.config` and `state.gen`, the
# one `torch.Generator` every draw must come from. Following `run_task` (`ultra_lite/algos/ultra.py`):
#
# 1. `state.env.set_task(task)`; a fresh master, `policy.reset_master(state.gen)`; the working copy
#    at θ, `policy.theta.load_state_dict(state.meta_theta.state_dict())`; a `Runner.start(env, policy)`;
# 2. warm-up (lines 9-12): `policy.train_shared = False`, φ's optimizer
#    `make_adam(policy.master_parameters(), lr=config.master_lr)`, and `config.warmup_updates` times:
#    `collect_rollout(runner, policy, config.a2c.rollout_steps, state.gen)`, `a2c_loss(rollout,
#    config.a2c, policy.num_options)`, backward, gradients clipped to `config.a2c.max_grad_norm`
#    over the parameters being trained, a step;
# 3. joint period (lines 13-18): `policy.train_shared = True`, then `config.joint_updates` updates
#    of φ (its optimizer carries on) and θ̃ (with `state.theta_optimizer`), clipped over all of
#    `policy.parameters()`;
# 4. Reptile (line 19): `reptile_step(state.meta_theta.parameters(), policy.theta.parameters(),
#    state.meta_optimizer)`.
#
# Return `{"success_rate": ..., "step_norm": ...}`, the success rate over every episode that ended
# in the W + J rollouts (an `Episodes()` that each `rollout.episodes` extends) and what
# `reptile_step` returned. *Judged on two tasks in a row against the reference from the same seed:
# θ after each task (exactly), φ, and the success rate; a missing Reptile step, β = 1 (θ ← θ̃), a
# master not re-initialised and a wrong optimizer are told apart.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* It is notebook 5's task loop with Algorithm 1's optimizers and bookkeeping.
#
# <details><summary>Hint 2: the method</summary>
#
# A fresh φ optimizer per task and the run's θ̃ optimizer; W updates of φ alone, J of both,
# every draw from `state.gen` in the order above; then the episodes' success rate.
#
# <details><summary>Hint 3: the code</summary>
#
# Notebook 5's `run_one_task` is most of it: what differs is the optimizers (φ's `make_adam` per
# task, θ̃'s `state.theta_optimizer` for the whole run), the clipping, the episodes and the return
# value. Draw every random number from `state.gen`, in the order above, or the rollouts will differ
# from the reference's. `from ultra_lite.algos.a2c import Episodes, Runner, a2c_loss,
# collect_rollout, make_adam` and `from ultra_lite.algos.reptile import reptile_step` are all you need.
#
# </details>
# </details>
# </details>

# %%
import torch  # noqa: E402 - the Exercises section stands alone

from ultra_lite.algos.a2c import Episodes, Runner, a2c_loss, collect_rollout, make_adam  # noqa: E402, F401
from ultra_lite.algos.reptile import reptile_step  # noqa: E402, F401
from ultra_lite.envs.toy import ToyTask  # noqa: E402
from ultra_lite.exercises.nb06 import toy_state  # noqa: E402

toy = toy_state(seed=0)
print(toy.config)


# %% tags=["exercise"]
def toy_run_task(state, task):
    """state: the toy meta-learner (see toy_state); task: a ToyTask. Returns a dict."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_toy_run_task

check_toy_run_task(toy_run_task)

# %% [markdown]
# Once it passes, run a few dozen random tasks with it and look at the learner's success rate by
# how far the target is from the start (distance 0: an immediate Done succeeds). Is a far task
# solved more often late in the run than early? What would you need to run to tell?

# %%
if check_toy_run_task(toy_run_task):
    toy = toy_state(seed=1)
    tasks = np.random.default_rng(0).integers(0, 6, size=(BUDGET.pick(default=40, ci=3), 2))
    rates = [toy_run_task(toy, ToyTask(start=int(s), target=int(t)))["success_rate"] for s, t in tasks]
    for d in sorted(set(np.abs(tasks[:, 0] - tasks[:, 1]).tolist())):
        at = [(n, round(r, 2)) for n, ((s, t), r) in enumerate(zip(tasks, rates)) if abs(s - t) == d]
        print(f"distance {d}: (task, success rate) {at}")

# %% [markdown]
# **6.5 Derive.** Write `indifferent_success(n, k, lam)`: the learner's success rate at which a task
# of `n` steps stops paying the task generator: R_G = k(1 − r) − λ n = 0 (η = 0). Above it the
# generator loses by proposing that task, which is what pushes Algorithm 1's curriculum outward.
# *Judged by a number, at inputs drawn afresh for the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Set Eq. 3 (without the diversity term) to zero and solve for r.
#
# <details><summary>Hint 2: the method</summary>
#
# k (1 − r) = λ n, so r = 1 − λ n / k.
#
# <details><summary>Hint 3: the code</summary>
#
# `return 1.0 - lam * n / k`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def indifferent_success(n, k, lam):
    """Returns the learner's success rate r at which a task of n steps earns the generator R_G = 0 under Eq. 3 with η = 0 (a float; it may be negative)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_indifferent_success

check_indifferent_success(indifferent_success)
