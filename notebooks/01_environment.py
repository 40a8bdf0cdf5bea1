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
# # 1. The environment
#
# ULTRA (Li et al., CVPR 2020) trains an agent in AI2-THOR, a 3D house simulator. This kit
# replaces AI2-THOR with something a laptop can run a million steps of: single rooms whose
# geometry lives in [pymunk](https://www.pymunk.org), a **lattice of poses** on which the agent
# moves, and a ray-cast **egocentric camera** at 64×64 pixels. The rules (actions, rewards,
# success) are SAVN's, which ULTRA follows.
#
# In this notebook: a scene from above and through the camera; the lattice; the six actions;
# collisions; the two goal types (an image in meta-training, an object class in meta-testing);
# and the Gymnasium API. `environment.md` at the top of the repository is the environment's full
# page.

# %%
# %matplotlib inline
import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np

import ultra_lite  # registers UltraLite/ImageGoal-v1 and UltraLite/ObjectGoal-v1
from ultra_lite.envs.success import success_mask
from ultra_lite.exercises import budget
from ultra_lite.render import Camera, draw_topdown
from ultra_lite.viz.scene_drawing import draw_scene
from ultra_lite.world import GRID, Action, load_scene, pose_graph, split_scenes, to_lattice, from_lattice

BUDGET = budget()  # ULTRA_LITE_BUDGET=ci makes every run in the course seconds long
BUDGET

# %% [markdown]
# ## A scene from above
#
# There are 130 scenes, generated once from a seed and frozen as JSON in `data/scenes/`: 120 single
# rooms — 30 kitchens, 30 living rooms, 30 bedrooms, 30 bathrooms, like the iTHOR rooms the paper
# uses — and 10 multi-room apartments, a split of their own (`apartments`) for long-horizon
# exercises beyond the paper.
# A scene is walls, furniture (boxes that block the agent) and target objects (boxes with a
# class: the things the agent will be asked to find).

# %%
scene = load_scene("kitchen_00")
x0, y0, x1, y1 = scene.bounds()
print(f"{scene.id}: {x1 - x0:.2f} m × {y1 - y0:.2f} m, furniture: {[f.kind for f in scene.furniture]}")
print("target objects:", [(o.kind, o.center) for o in scene.objects])

plt.figure(figsize=(4, 4.5))
plt.imshow(draw_topdown(scene))
plt.title(f"{scene.id} from above (north up)")
plt.axis("off");

# %% [markdown]
# ## The lattice
#
# The agent does not move continuously. Its **pose** is `(x, y, heading, horizon)`:
#
# * `x, y` on a grid of `GRID = 0.25` m,
# * `heading` one of 8 directions, multiples of 45°, counter-clockwise from east,
# * `horizon` the camera's pitch, one of −30° (up), 0°, +30° (down).
#
# Internally a pose is four integers `(i, j, h, v)`: `x = i·GRID`, `h = heading/45`,
# `v = horizon/30 + 1`. `to_lattice` and `from_lattice` convert; an off-lattice pose is an error
# that names the field.

# %%
p = to_lattice((1.25, 2.0, 90, 30))
print(p, "->", from_lattice(p))
try:
    to_lattice((1.3, 2.0, 90, 0))
except ValueError as e:
    print("PoseError:", e)

# %% [markdown]
# Which grid points can the agent stand on? Those where its body (a circle of radius 0.2 m) does
# not touch a wall or furniture, and that are connected to the main free area. The **pose graph**
# enumerates them once per scene: every reachable position × 8 headings × 3 horizons.

# %%
graph = pose_graph(scene)
print(f"{graph.num_positions} reachable positions × 8 headings × 3 horizons = {graph.num_poses} poses")

fig, ax = plt.subplots(figsize=(4, 4.5))
draw_scene(ax, scene, labels=True)  # the same scene drawn in metres, for overlays
ax.scatter(graph.positions[:, 0] * GRID, graph.positions[:, 1] * GRID, s=6, c="tab:blue", zorder=10)
ax.set_title("reachable grid points (0.25 m apart)");

# %% [markdown]
# ## Through the camera
#
# The agent sees an egocentric RGB image: a pinhole camera of 90° field of view at 1.5 m height,
# ray cast against the scene's boxes (walls, furniture and objects have a base and a top
# height). Here is one position seen at every heading, and then at the three horizons.

# %%
camera = Camera(scene, width=64, height=64)
i, j = graph.positions[len(graph.positions) // 2]
fig, axes = plt.subplots(1, 8, figsize=(16, 2.3))
for h, ax in enumerate(axes):
    ax.imshow(camera.render((i * GRID, j * GRID, 45 * h, 0)))
    ax.set_title(f"heading {45 * h}°")
    ax.axis("off")
fig.suptitle(f"one position ({i * GRID:.2f}, {j * GRID:.2f}) at the 8 headings", y=1.05);

# %%
fig, axes = plt.subplots(1, 3, figsize=(6, 2.3))
for ax, v in zip(axes, (-30, 0, 30)):
    ax.imshow(camera.render((i * GRID, j * GRID, 90, v)))
    ax.set_title(f"horizon {v:+d}°")
    ax.axis("off")

# %% [markdown]
# ## The six actions
#
# The paper's six actions are an `IntEnum`:

# %%
for a in Action:
    print(int(a), a.name)

# %% [markdown]
# * **MoveAhead** steps to the neighbouring grid point in the heading's direction (0.25 m, or the
#   diagonal neighbour, 0.354 m, at 45° headings, as on AI2-THOR's 45° grid);
# * **RotateLeft / RotateRight** turn by 45°; **LookUp / LookDown** tilt by 30° and saturate at ±30°;
# * **Done** ends the episode; it is a success only if the goal is reached.
#
# Because poses live on a lattice, the whole environment is a table: `graph.next_pose[idx, a]` is
# the pose index after action `a`. A pose index is `position · 24 + h · 3 + v`.

# %%
start = graph.index((i * GRID, j * GRID, 0, 0))
for a in Action:
    nxt = graph.next_pose[start, a]
    print(f"{a.name:<12} {graph.pose_tuple(start)} -> {graph.pose_tuple(nxt)}")

# %% [markdown]
# ## Collisions
#
# A MoveAhead is legal when a pymunk shape query of the agent's circle finds nothing at the
# destination and along the way. Otherwise the pose stays where it is and the step reports a
# collision (`info["collided"]`). The graph knows every blocked move in advance:
# `graph.collided[idx, Action.MoveAhead]`. Below, each reachable position is coloured by how many
# of its 8 headings are blocked: the walls and the counters light up.

# %%
blocked = graph.collided[:, Action.MoveAhead].reshape(graph.num_positions, 8, 3)[:, :, 0].sum(axis=1)
fig, ax = plt.subplots(figsize=(4.8, 4.5))
draw_scene(ax, scene)
sc = ax.scatter(graph.positions[:, 0] * GRID, graph.positions[:, 1] * GRID, c=blocked, cmap="magma_r", s=40,
                vmin=0, vmax=8, zorder=10)
fig.colorbar(sc, label="blocked headings (of 8)")
ax.set_title("where MoveAhead collides");

# %% [markdown]
# ## The two goal types
#
# ULTRA trains in two stages, with two kinds of goal:
#
# * **Image goal** (meta-training, `UltraLite/ImageGoal-v1`): the goal is the egocentric image `o*`
#   at a target pose `s*`; Done at `s*`'s position and heading is a success. No object labels are
#   needed — this is what makes meta-training *unsupervised*.
# * **Object goal** (meta-testing, `UltraLite/ObjectGoal-v1`): the goal is a class, given as its
#   index and a word vector. Success is judged *in the image*: a Done succeeds when the camera's
#   label render of the pose (at 64×64) shows at least `MIN_TARGET_PIXELS` = 4 pixels of one
#   instance of the class within 1.5 m (AI2-THOR's visibility distance). So whenever a Done is
#   rewarded, the target is in the frame. `ultra_lite.envs.success` holds the table of success
#   poses that the env, the evaluation and the fixed episodes all read.
#
# What the agent observes is set by `observation=`: by default (`"features"`) the frozen encoder's
# features of its view, `obs["features"]` (256 numbers; image goals add `obs["goal_features"]`),
# computed for every pose of a scene once and cached on disk; `"rgb"` gives the images themselves,
# `obs["rgb"]` and `obs["goal_rgb"]` (what we want to look at here); `"both"` gives all.

# %%
env_img = gym.make("UltraLite/ImageGoal-v1", scenes=["kitchen_00"], render_mode="rgb_array", observation="rgb")
obs, info = env_img.reset(seed=3)
fig, axes = plt.subplots(1, 3, figsize=(10, 3.4))
axes[0].imshow(env_img.render()); axes[0].set_title("map (the env's render)")
axes[1].imshow(obs["rgb"]); axes[1].set_title("obs['rgb']: what the agent sees")
axes[2].imshow(obs["goal_rgb"]); axes[2].set_title("obs['goal_rgb']: the view at s*")
for ax in axes:
    ax.axis("off")
print(info)

# %%
env_obj = gym.make("UltraLite/ObjectGoal-v1", scenes=["kitchen_00"], render_mode="rgb_array")
obs, info = env_obj.reset(seed=3, options={"target": "Microwave"})
print(info)
print("goal_class", obs["goal_class"], "goal_vector", obs["goal_vector"].shape, obs["goal_vector"][:4], "...")

# Where does a Done for the microwave succeed? Success poses (any heading/horizon) per position:
visible = success_mask("kitchen_00", "Microwave").reshape(graph.num_positions, 24).sum(axis=1)
fig, axes = plt.subplots(1, 2, figsize=(9, 4.2))
axes[0].imshow(env_obj.render()); axes[0].set_title("the episode's start"); axes[0].axis("off")
draw_scene(axes[1], scene, highlight="Microwave")  # the target's instances outlined in gold
sc = axes[1].scatter(graph.positions[:, 0] * GRID, graph.positions[:, 1] * GRID, c=visible, cmap="viridis", s=40,
                     zorder=10)
axes[1].set_title("poses (of 24) where Done finds a Microwave")
fig.colorbar(sc, ax=axes[1]);

# %% [markdown]
# ## The Gymnasium API
#
# Both envs follow Gymnasium: `reset(seed=...)` returns `(obs, info)`; `step(a)` returns
# `(obs, reward, terminated, truncated, info)`. The reward is SAVN's: **+5** for a successful Done,
# **−0.01** for every other step. `terminated` means Done was issued (right or wrong);
# `truncated` means the registered time limit (50 steps in training) ran out. They are different
# things: a learner bootstraps through a truncation, not through a termination.
#
# A random agent, for the feel of it:

# %%
env = gym.make("UltraLite/ObjectGoal-v1", split="train")
print(env.spec.id, "time limit:", env.spec.max_episode_steps, "steps;", env.action_space)
obs, info = env.reset(seed=0)
ret, steps = 0.0, 0
while True:
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    ret, steps = ret + reward, steps + 1
    if terminated or truncated:
        break
print(f"{info['scene']}, target {info['target']} (L = {info['shortest_path_length']}): "
      f"{steps} steps, return {ret:.2f}, terminated={terminated}, truncated={truncated}, "
      f"success={info.get('success', False)}")

# %% [markdown]
# A random agent issues Done one step in six, so its episodes are short and almost never
# successful. The learner does not use these single envs: `ultra_lite.envs.batched` steps B
# episodes as arrays with the same rules (notebook 4). How fast is the simulator?

# %%
import time

steps = BUDGET.pick(default=5000, ci=500)
env = gym.make("UltraLite/ImageGoal-v1", scenes=split_scenes("meta_train")[:4]).unwrapped
env.reset(seed=0)
rng = np.random.default_rng(0)
t0 = time.perf_counter()
for a in rng.integers(0, 5, size=steps):  # moves only, so that episodes run on
    env.step(int(a))
print(f"{steps / (time.perf_counter() - t0):,.0f} single-env steps/s (features computed once per scene, then looked up)")

# %% [markdown]
# ## Summary
#
# * A scene is a frozen JSON room; pymunk decides which moves are legal; a ray-cast camera gives
#   the 64×64 egocentric view.
# * Poses live on a lattice (0.25 m, 45°, three horizons), so the environment is a transition table
#   `next_pose[pose, action]` over the reachable poses, with collisions known in advance.
# * Six actions, SAVN's rewards (+5 success, −0.01 a step), `terminated` on Done, `truncated` at the
#   time limit.
# * Two goal types: an image (meta-training, no labels) and an object class with its word vector
#   (meta-testing).
#
# ## Exercises
#
# Each exercise is a function to fill in, followed by a check that compares your answer with the
# reference solution and tells you what it expected and what came back. Write the computation
# yourself: a check refuses an answer that calls the function it is compared with (it says which).
# Each exercise has a hint: click **Hint** to open it.
#
# **1.1 The lattice kinematics.** Write `apply_action(pose, action)`: the `LatticePose` an action
# leads to *ignoring collisions*. MoveAhead adds `HEADING_STEPS[h]` to `(i, j)`; RotateLeft adds 1
# to `h` (mod 8), RotateRight subtracts 1; LookUp subtracts 1 from `v`, LookDown adds 1, both
# saturating at 0 and 2; Done changes nothing. *Judged on every action from a set of poses,
# including the wrap-around and saturation cases.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Each action changes one part of the pose (the cell, the heading or the horizon); two
# of the parts live on a circle or an interval, and that is where the edge cases are.
#
# <details><summary>Hint 2: the method</summary>
#
# Unpack the pose and branch on `Action(action)`. The heading is an index modulo 8; the horizon an
# index clamped to 0..2; the cell moves by the heading's step in `HEADING_STEPS`.
#
# <details><summary>Hint 3: the code</summary>
#
# `i, j, h, v = pose`; for MoveAhead `di, dj = HEADING_STEPS[h]` and `i, j = i + di, j + dj`;
# rotations `h = (h ± 1) % 8`; looks `v = max(v - 1, 0)` and `v = min(v + 1, 2)`; return
# `LatticePose(i, j, h, v)`.
#
# </details>
# </details>
# </details>

# %%
from ultra_lite.world.lattice import HEADING_STEPS, LatticePose

HEADING_STEPS  # (di, dj) of MoveAhead for h = 0 (east), 1 (north-east), ..., 7 (south-east)

# %% tags=["exercise"]
def apply_action(pose, action):
    """pose: LatticePose(i, j, h, v); action: an Action (or int). Returns a LatticePose."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_apply_action

check_apply_action(apply_action)

# %% [markdown]
# **1.2 The pose index.** A pose index is `position · 24 + h · 3 + v`, where `positions[k]` is the
# grid cell `(i, j)` of position `k`. Write `pose_from_index(positions, index)` returning the
# public pose `(x, y, heading, horizon)` in metres and degrees, without calling the graph.
# *Judged against `graph.pose_tuple` on poses of two scenes.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The index is a mixed-radix number: 24 = 8 headings × 3 horizons per position.
#
# <details><summary>Hint 2: the method</summary>
#
# Undo the formula with two integer divisions (position, then heading and horizon from the rest),
# then turn indices into units: 0.25 m a cell, 45° a heading step, horizons −30°, 0°, +30°.
#
# <details><summary>Hint 3: the code</summary>
#
# `k, rest = divmod(index, 24)`, `h, v = divmod(rest, 3)`, `i, j = positions[k]`; return
# `(i * 0.25, j * 0.25, 45 * h, (-30, 0, 30)[v])`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def pose_from_index(positions, index):
    """positions: (N, 2) int array of grid cells; index: a pose index. Returns (x, y, heading, horizon)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_pose_from_index

check_pose_from_index(pose_from_index)

# %% [markdown]
# **1.3 The Gymnasium loop.** Write `run_random_episodes(env, num_episodes, seed)`. Call
# `env.reset(seed=seed)` for the first episode and `env.reset()` after that; seed the action space
# once with `env.action_space.seed(seed)` and draw every action with `env.action_space.sample()`.
# An episode ends when it is terminated *or* truncated. Return one dict per episode:
# `{"return": float, "steps": int, "success": bool, "truncated": bool}` (`success` is
# `info.get("success", False)` at the last step). *Judged on an object-goal env against the
# reference loop with the same seed.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Reproducibility comes from seeding each random source exactly once: the env's at
# its first reset, the action space's before the first draw.
#
# <details><summary>Hint 2: the method</summary>
#
# Two loops: one over episodes, one over steps until `terminated or truncated`. Seed the action
# space once, before the first episode; pass `seed=seed` to the first `reset` only. Accumulate the
# reward as a float and read `success` from the last step's `info`.
#
# <details><summary>Hint 3: the code</summary>
#
# `env.action_space.seed(seed)`; for each episode `e`: `obs, info = env.reset(seed=seed if e == 0
# else None)`; then `obs, r, terminated, truncated, info = env.step(env.action_space.sample())`
# until either is true, summing `r` and counting steps; append the dict.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def run_random_episodes(env, num_episodes, seed):
    """Returns a list of num_episodes dicts with keys return, steps, success, truncated."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_run_random_episodes

check_run_random_episodes(run_random_episodes)

# %% [markdown]
# **1.4 Derive.** Write `turns_to_face(h_from, h_to)`: the fewest rotations that turn the camera
# from heading index `h_from` to `h_to` (each `RotateLeft` adds one to the index, each `RotateRight`
# takes one away, modulo 8). Derive it before you code it: no search, a formula. *Judged by a
# number, at inputs drawn afresh for the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* You may turn either way; one of the two ways is never longer than four turns.
#
# <details><summary>Hint 2: the method</summary>
#
# Turning left takes d = (h_to − h_from) mod 8 rotations; turning right takes the rest of the
# circle, 8 − d. Take the shorter.
#
# <details><summary>Hint 3: the code</summary>
#
# `d = (h_to - h_from) % 8`, then `return min(d, 8 - d)`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def turns_to_face(h_from, h_to):
    """h_from, h_to: heading indices 0-7 (45° apart). Returns the fewest Rotate actions (an int)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_turns_to_face

check_turns_to_face(turns_to_face)
