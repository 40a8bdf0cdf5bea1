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
# # 11. The 3D viewer
#
# Top-down maps (notebooks 1–10) show where the agent went; the 3D viewer shows what it was
# like: the room extruded from its JSON, the agent's camera frustum with the egocentric image at
# every step, trajectories coloured by the sub-policy that acted, and the generator's tasks.
# It is a [viser](https://viser.studio) web server that `ultra_lite.viz.show(...)` starts on
# **127.0.0.1** (local only) at a free port; open the URL in a browser, or embed it below.
#
# From a shell the same viewer is `ultra-lite view --scene kitchen_00 --run RUN_DIR`. On a remote
# machine, forward the port: `ssh -L PORT:127.0.0.1:PORT host`.

# %%
# %matplotlib inline
import math  # noqa: F401 - for the exercises

import numpy as np
import torch

import ultra_lite  # noqa: F401
from ultra_lite.agents import GeneratorPolicy
from ultra_lite.algos.task_generator import generator_rollout
from ultra_lite.envs.scene_cache import get_runtime
from ultra_lite.envs.success import success_mask
from ultra_lite.exercises import budget
from ultra_lite.provenance import setup_torch
from ultra_lite.viz import show
from ultra_lite.viz.scene_drawing import plot_trajectories
from ultra_lite.world import Action

setup_torch()
BUDGET = budget()
BUDGET

# %% [markdown]
# ## Something to show
#
# The viewer draws plain dicts: **episode records** `{"scene", "target", "poses", "actions",
# "options", "success"}` (what `algos.transfer.evaluate` returns; `poses` start included, one per
# step) and **generator tasks** `{"task_index", "scene", "start", "target", "path"}`. Without a
# trained agent we make both: shortest-path episodes to three targets, and the walks of a fresh
# task generator.

# %%
SCENE = "kitchen_00"
runtime = get_runtime(SCENE)
graph = runtime.graph
start = graph.index((3.0, 0.5, 90, 0))


def shortest_path_record(graph, start, target):
    path = graph.shortest_path(start, success_mask(graph.scene.id, target))
    actions = [int(np.flatnonzero(graph.next_pose[a] == b)[0]) for a, b in zip(path, path[1:])] + [int(Action.Done)]
    poses = [graph.pose_tuple(k) for k in path] + [graph.pose_tuple(path[-1])]
    return {"scene": graph.scene.id, "target": target, "poses": poses, "actions": actions,
            "options": [-1] * len(actions), "success": True}


records = [shortest_path_record(graph, start, t) for t in ("Microwave", "GarbageCan", "CoffeeMaker")]
mu, gen = GeneratorPolicy(max_steps=20, generator=torch.Generator().manual_seed(0)), torch.Generator().manual_seed(0)
walks = [generator_rollout(mu, runtime, start, gen) for _ in range(BUDGET.pick(default=12, ci=3))]
tasks = [{"task_index": i, "scene": SCENE, "start": list(w.task.start), "target": list(w.task.target),
          "path": [graph.pose_tuple(int(k)) for k in w.pose_indices]} for i, w in enumerate(walks)]
print([len(r["actions"]) for r in records], "steps;", len(tasks), "generator tasks")
plot_trajectories(SCENE, records, color_by="episode")

# %% [markdown]
# ## Start the server
#
# `show(scene, records=..., tasks=...)` returns a `ViewerHandle` at once; the server runs in the
# background until `handle.stop()`. The GUI (in the browser) has an episode dropdown, a step slider,
# play/pause, and toggles for the layers.

# %%
handle = show(SCENE, records=records, tasks=tasks, host="127.0.0.1")
print("viewer at", handle.url, "(bound to", handle.host + ")")

# %% [markdown]
# The handle drives the same state as the GUI: `set_episode(i)`, `set_time(t)`, `play()`,
# `pause()`. In a notebook, `handle.show_in_notebook()` embeds the live page in an IFrame (it works
# while this kernel runs), and `show_in_notebook(snapshot=True)` embeds a static, self-contained
# snapshot of the 3D scene that survives in a saved notebook.
#
# Under the CI budget the notebook only starts and stops the server (no browser is there to look).

# %%
if not BUDGET.ci:
    handle.set_episode(1)
    handle.set_time(4)
    print("agent at step 4 of episode 1:", handle.pose_at(4))
    handle.show_in_notebook(height=480)

# %% [markdown]
# When you are done, stop it (the port is closed when `stop` returns; `with show(...) as h:` does
# this for you):

# %%
handle.stop()
print("stopped:", handle.url)

# %% [markdown]
# ## Summary
#
# * `ultra_lite.viz.show(scene, records, tasks)` serves the scene in 3D on 127.0.0.1, with the
#   episodes, the generator's tasks and the agent's camera at every step; `ultra-lite view` is the
#   same from a shell.
# * The viewer reads the same plain records as every figure: poses (start included), actions,
#   options, success; and tasks with their paths.
# * Always `stop()` the handle (or use it as a context manager).
#
# ## Exercises
#
# **11.1 An episode record.** Write `record_from_actions(graph, start, actions)`: step the pose
# graph from pose index `start` through `actions` (`graph.next_pose`; a Done leaves the pose as it
# is) and return `{"poses": [...], "actions": [...]}` with the public poses
# (`graph.pose_tuple(idx)`), the start included, one more pose than actions. *Judged on walks in two
# scenes, collisions included.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The graph's transition table already says where every action leads.
#
# <details><summary>Hint 2: the method</summary>
#
# Walk a pose index from `start` through `graph.next_pose`, one action at a time, and keep the
# public pose of every index visited, the start's included.
#
# <details><summary>Hint 3: the code</summary>
#
# Keep a pose index `idx = start`; the poses list starts with `graph.pose_tuple(idx)`; for each
# action, `idx = graph.next_pose[idx, a]` and append its pose tuple. Return the actions as ints.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def record_from_actions(graph, start, actions):
    """graph: a PoseGraph; start: a pose index; actions: list of ints. Returns a dict."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_record_from_actions

check_record_from_actions(record_from_actions)

# %% [markdown]
# **11.2 Metres travelled.** Write `path_length_m(record)`: the distance the agent's position moved
# over an episode record, the sum of the straight-line distances between consecutive poses'
# `(x, y)` (rotations and looks add nothing). *Judged on the records above and on made-up ones.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Only the positions matter; turns and looks travel 0 m.
#
# <details><summary>Hint 2: the method</summary>
#
# Sum the straight-line distance between consecutive poses' (x, y).
#
# <details><summary>Hint 3: the code</summary>
#
# Sum `math.hypot(x1 - x0, y1 - y0)` over consecutive poses (`zip(poses, poses[1:])`); a record
# with one pose travelled 0 m.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def path_length_m(record):
    """record: a dict with "poses" [(x, y, heading, horizon), ...]. Returns metres (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_path_length_m

check_path_length_m(path_length_m)

# %% [markdown]
# **11.3 Predict, then run.** Write `metres_ahead(n, heading)`: predict how far `n` collision-free
# `MoveAhead` steps carry the agent at heading `heading` (degrees: 0, 45, …, 315) on the 0.25 m
# lattice; the check walks them with your `record_from_actions`' conventions and `path_length_m`'s
# geometry beside your formula. *Judged by a number, at inputs drawn afresh for the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Along an axis a step is one lattice cell; on a diagonal it crosses a cell's
# diagonal.
#
# <details><summary>Hint 2: the method</summary>
#
# 0.25 m per step at 0°, 90°, 180°, 270°; 0.25·√2 m at the diagonal headings (heading mod 90 = 45).
#
# <details><summary>Hint 3: the code</summary>
#
# `import math` / `step = 0.25 * (math.sqrt(2) if heading % 90 == 45 else 1.0)` / `return n * step`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def metres_ahead(n, heading):
    """n MoveAhead steps without a collision at heading (degrees, a multiple of 45). Returns the metres travelled (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_metres_ahead

check_metres_ahead(metres_ahead)
