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
# # 2. Shortest paths, Success and SPL
#
# How good is a navigation agent? The paper reports two numbers (Section 4.1), on all test
# episodes and on the long ones (L ≥ 5):
#
# * **Success**: the fraction of episodes ended by a Done at the goal;
# * **SPL**, Success weighted by Path Length (Anderson et al., 2018):
#
# $$\text{SPL} = \frac{1}{N}\sum_{i=1}^{N} S_i \,\frac{l_i}{\max(p_i, l_i)}$$
#
# with $S_i$ the success of episode $i$, $l_i$ its *shortest* path length and $p_i$ the length of
# the path the agent took. An agent that succeeds by the shortest path scores 1; one that succeeds
# after a detour twice as long scores ½; a failure scores 0.
#
# SPL needs $l_i$, so we need exact shortest paths. On a lattice they are a breadth-first search.

# %%
# %matplotlib inline
from collections import Counter, deque  # deque: for exercise 2.1

import matplotlib.pyplot as plt
import numpy as np

import ultra_lite  # noqa: F401 - registers the envs
from ultra_lite.envs.batched import BatchedObjectGoalEnv
from ultra_lite.envs.metrics import LONG_HORIZON, path_length_from_actions, spl_term, summarize, summarize_by
from ultra_lite.envs.success import success_mask
from ultra_lite.envs.tasks import EVAL_MAX_STEPS, load_episodes
from ultra_lite.exercises import budget
from ultra_lite.experiments.tables import paper_rows
from ultra_lite.viz.scene_drawing import draw_scene, plot_trajectories
from ultra_lite.world import GRID, Action, load_scene, pose_graph

BUDGET = budget()
BUDGET

# %% [markdown]
# ## Breadth-first search on the pose graph
#
# Every action costs one step, so the fewest actions from a pose to every other pose is a
# breadth-first search over the transition table `next_pose[pose, action]` (notebook 1).
# `graph.bfs_from(start)` does it from one pose; `graph.distance_to(mask)` does it *backwards* from
# a set of goal poses (a multi-source search on the reversed graph), which is what we need for
# object goals: the goal is "any pose where a Done succeeds", here for a Microwave — a pose whose
# 64×64 label render shows at least 4 pixels of a microwave within 1.5 m
# (`ultra_lite.envs.success.success_mask`, the table the env itself judges Done by).

# %%
scene = load_scene("kitchen_00")
graph = pose_graph(scene)
start = graph.index((3.0, 0.5, 90, 0))
dist_from_start = graph.bfs_from(start)  # (P,) actions from the start to each pose
to_microwave = graph.distance_to(success_mask("kitchen_00", "Microwave"))  # (P,) actions to a success pose

fig, axes = plt.subplots(1, 2, figsize=(10, 4.4))
for ax, d, title in ((axes[0], dist_from_start, "actions from the start (best heading)"),
                     (axes[1], to_microwave, "actions until a Done finds a Microwave")):
    per_position = d.reshape(graph.num_positions, 24).min(axis=1)  # best over heading and horizon
    draw_scene(ax, scene, highlight="Microwave" if ax is axes[1] else None)
    sc = ax.scatter(graph.positions[:, 0] * GRID, graph.positions[:, 1] * GRID, c=per_position, s=40,
                    cmap="viridis_r", zorder=10)
    fig.colorbar(sc, ax=ax)
    ax.set_title(title, fontsize=10)
axes[0].scatter([3.0], [0.5], marker="*", s=300, c="red", zorder=11);

# %% [markdown]
# `graph.shortest_path(start, goal)` follows the distances back down to zero and returns the pose
# indices along one shortest path (ties broken by the lowest action number, so it is
# deterministic). Here is the path from the red star to a view of the microwave, drawn from an
# *episode record*, the plain dict every figure of the kit draws:

# %%
path = graph.shortest_path(start, success_mask("kitchen_00", "Microwave"))
actions = [int(np.flatnonzero(graph.next_pose[a] == b)[0]) for a, b in zip(path, path[1:])] + [int(Action.Done)]
record = {"scene": scene.id, "target": "Microwave", "poses": [graph.pose_tuple(k) for k in path] + [graph.pose_tuple(path[-1])],
          "actions": actions, "success": True}
print(f"{len(path) - 1} actions, then Done:", [Action(a).name for a in actions])
plot_trajectories(scene, record, color_by="time")

# %% [markdown]
# ## What L counts
#
# Papers disagree on what "path length" counts. We use SAVN's convention, which ULTRA follows,
# and keep it in one module (`ultra_lite/envs/metrics.py`):
#
# * **L counts the poses on the shortest path, start included.** From a start `a` actions away
#   from the nearest success pose, `L = a + 1`.
# * The agent's path length **p counts the actions it took, Done included.** An optimal agent takes
#   `a` moves and then Done: `p = a + 1 = L`, so its SPL is exactly 1.

# %%
a = int(to_microwave[start])
L = path_length_from_actions(a)
print(f"a = {a} actions to a success pose, so L = {L}; the optimal agent takes p = {len(actions)} actions (Done included)")
print("optimal:          S·l/max(p, l) =", spl_term(True, L, len(actions)))
print("detour of 8 more: S·l/max(p, l) =", round(spl_term(True, L, len(actions) + 8), 3))
print("failure:          S·l/max(p, l) =", spl_term(False, L, len(actions)))

# %% [markdown]
# The envs report L at reset (`info["shortest_path_length"]`), and the simulator's own demo walks
# it: `ultra_lite.envs.demo.shortest_path_actions(env)` (also `ultra-lite demo` in a shell).

# %%
import gymnasium as gym

from ultra_lite.envs.demo import shortest_path_actions

env = gym.make("UltraLite/ObjectGoal-v1", scenes=["kitchen_00"]).unwrapped
obs, info = env.reset(seed=0)
walk = shortest_path_actions(env)
for act in walk:
    obs, reward, terminated, truncated, step_info = env.step(act)
rec = {"success": step_info["success"], "L": info["shortest_path_length"], "steps": len(walk)}
print(info["target"], rec, "->", summarize([rec]))

# %% [markdown]
# ## The fixed evaluation episodes
#
# Every method in the tables must be scored on *the same* episodes, or the comparison is noise.
# They are frozen in `data/episodes/`: 400 validation episodes (100 per room category) for
# choosing checkpoints and settings, and 1000 test episodes (250 per category, as SAVN) for the
# reported numbers. Each has a scene, a start pose (looking straight ahead, drawn uniformly over
# the reachable poses as SAVN's `randomize_state` does, so about one start in thirteen already
# sees its target: L = 1), a target class and its L. `python -m ultra_lite.envs.episodes --check` proves they
# regenerate byte for byte from their seed.

# %%
episodes = {split: load_episodes(split) for split in ("val", "test")}
for split, eps in episodes.items():
    long = sum(e.L >= LONG_HORIZON for e in eps)
    print(f"{split}: {len(eps)} episodes in {len({e.scene for e in eps})} scenes, "
          f"{dict(Counter(e.category for e in eps))}, L ≥ 5: {long} ({100 * long / len(eps):.0f}%)")
print(episodes["test"][0])

fig, axes = plt.subplots(1, 2, figsize=(11, 3.4))
test = episodes["test"]
axes[0].hist([e.L for e in test], bins=np.arange(1, max(e.L for e in test) + 2) - 0.5, color="tab:blue")
axes[0].axvline(LONG_HORIZON - 0.5, color="red", ls="--", label="L ≥ 5")
axes[0].set_xlabel("L (poses on the shortest path)"); axes[0].set_ylabel("test episodes"); axes[0].legend()
counts = Counter(e.target for e in test)
axes[1].barh(list(counts), list(counts.values()), color="tab:orange")
axes[1].set_xlabel("test episodes"); axes[1].set_title("targets", fontsize=10)
fig.tight_layout()

# %% [markdown]
# ## Why L ≥ 5 matters
#
# A short episode can be solved by luck: if the target is two steps away, an agent that turns at
# random and says Done may be right. The paper's own Random row makes the point:

# %%
paper = paper_rows("table1")
print("paper, Random:  Success all %.2f, SPL all %.2f | Success L≥5 %.2f, SPL L≥5 %.2f" % tuple(paper["Random"]))
print("paper, ULTRA:   Success all %.2f, SPL all %.2f | Success L≥5 %.2f, SPL L≥5 %.2f" % tuple(paper["ULTRA"]))

# %% [markdown]
# Let us score a random agent on the validation episodes with the batched env (B episodes
# stepped as arrays; `episodes=` makes it play each fixed episode once, in order). The evaluation
# cap is 100 steps (`EVAL_MAX_STEPS`). The batched env resets an env the moment its episode ends,
# so the `info` of a step describes the episode that *just ended* (its L, its steps, its
# `episode_index`).

# %%
def evaluate_random(episodes, num_envs=32, seed=0):
    env = BatchedObjectGoalEnv(episodes=episodes, num_envs=num_envs, max_steps=EVAL_MAX_STEPS)
    env.reset()
    rng = np.random.default_rng(seed)
    records = {}
    while not env.exhausted:
        obs, reward, terminated, truncated, info = env.step(rng.integers(0, 6, size=num_envs))
        for k in np.flatnonzero(terminated | truncated):
            i = int(info["episode_index"][k])
            if i >= 0:  # -1: an env idling after the episodes ran out
                records[i] = {"success": bool(info["success"][k]), "L": int(info["shortest_path_length"][k]),
                              "steps": int(info["episode_steps"][k]), "category": episodes[i].category}
    return [records[i] for i in sorted(records)]


val = episodes["val"][:: BUDGET.pick(default=1, ci=4)]
random_records = evaluate_random(val)
print(f"random agent on {len(random_records)} validation episodes:", summarize(random_records))

# %%
by_L = {}
for r in random_records:
    by_L.setdefault(min(r["L"], 16), []).append(r["success"])
Ls = sorted(by_L)
plt.figure(figsize=(6, 3))
plt.bar(Ls, [100 * np.mean(by_L[k]) for k in Ls], color=["tab:red" if k < LONG_HORIZON else "tab:blue" for k in Ls])
plt.xlabel("L (16 = 16 or more)"); plt.ylabel("random agent's success (%)")
plt.title("a random agent only succeeds when the target is close");

# %% [markdown]
# The random agent's few successes are all short episodes. A method that looks good on "all"
# but not on L ≥ 5 has learnt little about *navigating*; ULTRA's claim (Table 1) is that its gap
# over the baselines is largest on L ≥ 5. Per-category figures come from `summarize_by`:

# %%
for cat, s in summarize_by(random_records, "category").items():
    print(f"{cat:<12} success {s['success_all']:5.1f}%  SPL {s['spl_all']:5.2f}%  ({s['n_all']} episodes, {s['n_l5']} with L ≥ 5)")

# %% [markdown]
# ## Summary
#
# * Shortest paths are a breadth-first search on the pose graph; `distance_to` searches backwards
#   from every success pose at once.
# * L counts poses on the shortest path, start included (L = a + 1); p counts actions, Done
#   included; an optimal agent has p = L and SPL 1. Both conventions live in `envs/metrics.py`.
# * Success and SPL are reported in percent on all episodes and on L ≥ 5, on fixed validation
#   (400) and test (1000) episodes shared by every method.
# * Short episodes flatter an agent: a random one succeeds almost only when L < 5.
#
# ## Exercises
#
# **2.1 Breadth-first search.** Write `bfs_distances(next_pose, start)`: the fewest actions from
# pose `start` to every pose, given the transition table `next_pose` (shape `(P, 6)`), as a
# `(P,)` integer array with −1 for unreachable poses. Use a queue (`collections.deque`) or
# frontier arrays; do not call the graph's methods. *Judged against `graph.bfs_from` from
# several starts in two scenes.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Breadth-first search reaches poses in order of their distance, so the first time a pose is
# reached is its shortest.
#
# <details><summary>Hint 2: the method</summary>
#
# Keep a distance array at −1 (unvisited) and a FIFO queue seeded with the start at 0; each pose
# popped gives its unvisited successors its distance plus one and queues them.
#
# <details><summary>Hint 3: the code</summary>
#
# Start with `dist = np.full(len(next_pose), -1)`, `dist[start] = 0` and a queue holding `start`.
# Pop a pose `u`; every `w` in `next_pose[u]` with `dist[w] < 0` gets `dist[u] + 1` and joins the
# queue. (A collision leaves the pose where it is: `w == u`, already visited.)
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def bfs_distances(next_pose, start):
    """next_pose: (P, 6) int array; start: a pose index. Returns (P,) int distances, -1 if unreachable."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_bfs_distances

check_bfs_distances(bfs_distances)

# %% [markdown]
# **2.2 SPL.** Write `spl_percent(records)`: the SPL in percent of a list of episode records, each a
# dict with `success` (bool), `L` (the shortest path, in poses) and `steps` (the actions taken,
# Done included), computed from the formula (a check refuses an answer that calls `summarize` or
# `spl_term`). *Judged against `summarize(records)["spl_all"]` on hand-made and random records,
# including detours and failures.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* SPL weights each success by how close its path was to the shortest; a failure counts 0.
#
# <details><summary>Hint 2: the method</summary>
#
# Average S · L / max(P, L) over the episodes and scale to percent; the max keeps a lucky path
# shorter than L at 1.
#
# <details><summary>Hint 3: the code</summary>
#
# Each record contributes `S · L / max(steps, L)` (0 for a failure); SPL is their mean, times 100.
# `max(steps, L)` keeps a lucky path shorter than L at 1.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def spl_percent(records):
    """records: list of dicts with success, L, steps. Returns SPL in percent (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_spl_percent

check_spl_percent(spl_percent)

# %% [markdown]
# **2.3 The L of an episode, from the table alone.** Write `episode_L(next_pose, start, success)`:
# the L of an episode that starts at pose index `start`, where `success` is a `(P,)` boolean mask
# of the poses at which Done succeeds (an object-goal episode has many: every pose that sees the
# target close enough). Follow SAVN's convention: L counts the *poses* of a shortest path, the start
# included. Return −1 when no success pose can be reached (as 2.1 marks unreachable poses). Work from `next_pose` only (no
# graph methods, and no other function of this notebook: the grade runs your function alone).
# Before you write it, decide: what is L when the agent already stands at a success pose, and does
# it matter which of several success poses you search towards? *Judged against the L frozen in
# the fixed validation episodes here, and for the grade on random tables and masks (several
# success poses, starts on one, none reachable).*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* L is the length of the shortest path to the *nearest* success pose, in poses, not
# actions; a start on a success pose is a path of one pose.
#
# <details><summary>Hint 2: the method</summary>
#
# A breadth-first search from `start` (exercise 2.1's) visits poses in order of their distance:
# the first success pose it reaches is a nearest one, so it can stop there and return that
# distance plus one. If the queue empties first, nothing is reachable: −1.
#
# <details><summary>Hint 3: the code</summary>
#
# `dist = np.full(len(next_pose), -1)`, `dist[start] = 0`, `queue = deque([start])`; pop `u`,
# `if success[u]: return int(dist[u]) + 1`; every `w` in `next_pose[u]` with `dist[w] < 0` gets
# `dist[u] + 1` and joins the queue; after the loop `return -1`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def episode_L(next_pose, start, success):
    """next_pose: (P, 6) int array; start: a pose index; success: (P,) bool mask. Returns L (an int), -1 if unreachable."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_episode_L

check_episode_L(episode_L)

# %% [markdown]
# **2.4 Predict, then run.** Write `spl_of_detour_agent(success_rate, detour)`: predict the SPL of
# an agent that succeeds on a fraction `success_rate` of the episodes and whose every path is
# `detour` times the shortest (`detour` may be below 1: a lucky path). Write the prediction as a
# formula; the check then runs the kit's `summarize` on episodes made that way and puts your
# prediction beside the measurement. *Judged by a number, at inputs drawn afresh for the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Each episode adds S · L / max(P, L) to the average; here P is known in terms of L.
#
# <details><summary>Hint 2: the method</summary>
#
# With P = detour · L, a success adds L / max(detour · L, L) = 1 / max(detour, 1), whatever L is; a
# failure adds 0.
#
# <details><summary>Hint 3: the code</summary>
#
# `return 100.0 * success_rate / max(detour, 1.0)`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def spl_of_detour_agent(success_rate, detour):
    """An agent that succeeds on a fraction success_rate of the episodes and always walks detour × L steps. Returns its SPL in percent (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_spl_of_detour_agent

check_spl_of_detour_agent(spl_of_detour_agent)
