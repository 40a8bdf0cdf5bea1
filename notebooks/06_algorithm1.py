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
# Notebooks 3–5 built the parts; Algorithm 1 of the paper puts them in one loop:
#
# ```text
#  1  randomly initialise θ, φ, μ
#  2  Π ← [ ]
#  3  while not converged:
#  4-8    s_0 ← e_i.start_state; walk π_μ^G from s_0 to s_T; s* ← s_T, o* ← o_T; SetTask(s_0, s*, o*)
#  9-12   warm-up: W rollouts of π_{φ,θ}, each followed by an update of φ only
# 13      θ̃ ← θ
# 14-18   joint period: J rollouts of π_{φ,θ̃}, each followed by an update of φ and θ̃
# 20      θ ← θ + β(θ̃ − θ)                         (Reptile, sub-policies only)
# 22      R_G by Eq. 3 from the success rate r; update π_μ^G
# 23-26   Π.append(μ), keeping the last four
# ```
#
# `ultra_lite.algos.ultra` follows it line by line: `init_meta_learner(config)` is lines 1–2,
# `run_task(state, i)` is one pass of the loop (lines 4–26), and `meta_train(config, out)` is the
# loop with logging, checkpoints and resume. Here we run a short meta-training and watch the
# generator's curriculum as it happens.

# %%
# %matplotlib inline
import tempfile
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", message="IProgress not found")  # tqdm without ipywidgets

import numpy as np
from IPython.display import display

import ultra_lite  # noqa: F401
from ultra_lite.algos.ultra import init_meta_learner, meta_train, run_task
from ultra_lite.exercises import budget
from ultra_lite.provenance import setup_torch
from ultra_lite.runs import RunDir, make_config
from ultra_lite.viz.figures import NotebookFigure, plot_curriculum
from ultra_lite.world import split_scenes
from ultra_lite.experiments.runner import reference_results_dir
from ultra_lite.world.scene import DATA_DIR

setup_torch()
BUDGET = budget()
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
config = make_config(BUDGET.pick(default="quick", ci="smoke")).meta_train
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
# ## One task, step by step
#
# `init_meta_learner` builds everything Algorithm 1 carries from task to task: the batched
# image-goal env, the policy π_{φ,θ} (its `theta` is the working copy), the meta parameters θ
# (`meta_theta`) with Reptile's `SGD(lr=β)`, the generator μ with its optimizer, Π, and one fixed
# start pose per scene (`e_i.start_state`).

# %%
state = init_meta_learner(config)  # Algorithm 1, lines 1-2
record = run_task(state, 0)  # lines 4-26, once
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
# What a run this short shows: the first generator stops early (1/6 a step), so the first tasks
# are a few steps long; tasks whose goal is the start itself (distance 0) are solved by an
# immediate Done, and they pay the generator little; longer tasks are mostly failed at first,
# and pay it close to k. The rising trend of the curriculum takes more tasks than fit in a
# notebook (the `quick` profile runs 150, `full` more) — see the committed run below.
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
# `run_task`'s record), checkpoints every `checkpoint_every` tasks, and resumes from the last
# checkpoint when called again on the same directory. `stop_after` interrupts it on purpose:

# %%
short = make_config("smoke").meta_train
short.scenes, short.num_tasks, short.checkpoint_every = config.scenes, 4, 2
with tempfile.TemporaryDirectory() as tmp:
    meta_train(short, out=tmp, stop_after=2, progress=False)  # interrupted after 2 tasks
    state2 = meta_train(short, out=tmp, progress=False)  # resumes at task 2 and finishes
    log = RunDir(tmp).read_log("meta_train")
    print(f"{len(log)} tasks logged, {state2.tasks_done} done; checkpoints:",
          sorted(p.name for p in Path(tmp, "checkpoints").glob("*.pt")))

# %% [markdown]
# ## The committed reference run
#
# A curriculum needs hundreds of tasks: more than a notebook should run. The kit's reference
# results (`ultra-lite reproduce all --profile full`, committed under `data/results/full/`) keep
# each ULTRA job's meta-training log; this cell reads one if it is there.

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
    print(f"The full reference results {state_of} (data/results/full/**/meta_train.jsonl).\n"
          "`ultra-lite train ultra --profile quick --no-transfer --out runs/ultra_quick` meta-trains 150 tasks\n"
          "(a few minutes on two cores); RunDir('runs/ultra_quick').read_log('meta_train') then gives a longer curriculum.")

# %% [markdown]
# ## Summary
#
# * Algorithm 1 per task: the generator proposes (s_0, s*, o*); a fresh master warms up on θ; a
#   joint period trains master and a copy θ̃; Reptile moves θ toward θ̃; Eq. 3 rewards the
#   generator with the learner's success rate; Π keeps its last four policies.
# * `run_task` is one iteration and returns a log record; `meta_train` is the loop, logged,
#   checkpointed and resumable.
# * The generator starts with short tasks by construction, and lengthens them only while the
#   learner keeps up; in a notebook-sized run the trend is faint — the reference run shows it.
#
# ## Exercises
#
# **6.1 What a task costs.** Write `frames_per_task(config)`: the number of environment frames the
# meta-learner consumes on one task of Algorithm 1 (the warm-up and joint rollouts; the
# generator's walk is not counted), from a `MetaTrainConfig`. *Judged against the formula on
# several configs and against the `charts/frames` of a real `run_task`.*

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

# %% tags=["exercise"]
def curriculum_slope(records, key):
    """records: list of dicts with "task" and key. Returns the slope (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_curriculum_slope

check_curriculum_slope(curriculum_slope)
