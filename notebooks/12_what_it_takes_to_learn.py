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
# # 12. What it takes to learn
#
# In an earlier configuration of the kit — an entropy bonus on Done, an encoder learnt from pixels,
# a geometric success test — no method rose above the random policy (the "pixel-era" results, kept
# in the repository's git history). With the changes this notebook measures, every learning method
# rose far above it (the reference results, `data/results/ref2m`, notebook 8). This notebook is
# about that turn, told from measurements:
#
# 1. **The Done collapse**: an entropy bonus on the Done head plus a small step cost made
#    "stop at once" the best reply to an untrained policy.
# 2. **Frozen features versus pixels**: what an encoder learnt from pixels knows, against the
#    frozen pretrained one, and what agents trained by reward reach with each (the perception
#    ablation's committed rows).
# 3. **The oracle random walker**: how much a walker that only *recognises* its target would score,
#    beside the committed Random row.
# 4. **The success-test bug**: a geometric visibility test that rewarded Dones on frames that did not
#    show the target, and the picture that exposed it.
# 5. **θ diagnostics in meta-training**: do the meta-trained sub-policies learn anything?
#
# Every number below is computed in a cell, from committed files or a small live run.

# %%
# %matplotlib inline
import json
import math  # noqa: F401 - for the exercises

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

import ultra_lite  # noqa: F401
from ultra_lite.envs.tasks import REWARD_STEP, REWARD_SUCCESS, load_episodes
from ultra_lite.exercises import budget
from ultra_lite.experiments.runner import reference_results_dir
from ultra_lite.provenance import setup_torch
from ultra_lite.viz.common import SUBPOLICY_COLORS
from ultra_lite.world.scene import DATA_DIR

setup_torch()
BUDGET = budget()
REF = reference_results_dir()  # data/results/ref2m: Tables 1 and 2 on the frozen features (notebook 8)
BUDGET

# %% [markdown]
# ## 1. The Done collapse, in arithmetic
#
# The reward (`ultra_lite.envs.tasks`): every step costs `REWARD_STEP`, a failed Done too; a
# successful Done pays `REWARD_SUCCESS` instead. In the earlier configuration the loss also carried
# an entropy bonus on the master's **Bernoulli Done head**, with the same coefficient as every other
# entropy term (`A2CConfig().entropy_coef`). With $p = \sigma(z)$ the probability of Done, the
# bonus's gradient is $c\,p(1-p)\ln\frac{1-p}{p}$, and the policy gradient of an advantage $A$ on
# Done is, in expectation, $A\,p(1-p)$: so the bonus acts exactly like adding
# $c\ln\frac{1-p}{p}$ to **Done's advantage at every step** (`algos.done_arithmetic`):

# %%
from ultra_lite.algos.a2c import A2CConfig
from ultra_lite.algos.done_arithmetic import break_even_success, done_entropy_bias

COEF, GAMMA = A2CConfig().entropy_coef, A2CConfig().gamma
print(f"REWARD_STEP = {REWARD_STEP}, REWARD_SUCCESS = {REWARD_SUCCESS}, entropy coefficient c = {COEF}, γ = {GAMMA}")
for p in (1 / 6, 0.05, 0.02):
    b = done_entropy_bias(p, COEF)
    print(f"P(Done) = {p:.3f}: bias on Done's advantage {b:+.4f} = {b / abs(REWARD_STEP):.1f}× the step cost")

# %% [markdown]
# Is that much? Compare two plans at a pose where a Done now succeeds with probability $p_0$:
# stop now, or make $k$ more moves and then Done, succeeding with probability $q$. Exploring pays
# only if $q$ exceeds a **break-even** $q^*(k)$ (exercise 12.2 derives it). What does an untrained
# walker's $q$ look like? From starts of the fixed test episodes, the probability that a Done
# succeeds after $k$ uniformly random moves (`envs.walkers.done_success_after_moves`, on the pose
# graph and the success table, no rendering):

# %%
from ultra_lite.envs.walkers import done_success_after_moves, random_walk

TEST = load_episodes("test")
scenes = sorted({e.scene for e in TEST})[: BUDGET.pick(default=20, ci=2)]
SUBSET = [e for e in TEST if e.scene in scenes][:: BUDGET.pick(default=4, ci=10)]
K_MAX = 30
q_walk = done_success_after_moves(SUBSET, K_MAX, walks=BUDGET.pick(default=16, ci=4), seed=0)
print(f"{len(SUBSET)} test starts in {len(scenes)} scenes; P(Done succeeds) after k random moves:",
      q_walk[[0, 1, 5, 10, 30]].round(3), "(k = 0, 1, 5, 10, 30)")

# %%
ks = np.arange(K_MAX + 1)
fig, ax = plt.subplots(figsize=(8, 3.6))
ax.plot(ks, q_walk, "k.-", label="random walker: P(Done succeeds) after k moves")
for p, style in ((None, "-"), (1 / 6, "--"), (0.02, ":")):
    bonus = 0.0 if p is None else done_entropy_bias(p, COEF)
    q_star = [break_even_success(int(k), bonus, GAMMA, p_now=q_walk[0]) for k in ks]
    ax.plot(ks, q_star, style, color="tab:red",
            label="break-even, no bonus" if p is None else f"break-even, bonus at P(Done) = {p:.2f} ({bonus:+.3f})")
ax.set_xlabel("k, moves before Done"); ax.set_ylabel("success probability of the Done")
ax.set_ylim(0, None); ax.legend(fontsize=8); ax.set_title("Exploring pays only above the red line");

# %%
gap0 = break_even_success(1, 0.0, GAMMA, q_walk[0]) - q_walk[0]
gapb = break_even_success(1, done_entropy_bias(0.02, COEF), GAMMA, q_walk[0]) - q_walk[0]
display(Markdown(
    f"A random walker's chance that a Done succeeds does not rise as it walks ({q_walk[0]:.3f} at k = 0, "
    f"{q_walk[1:].mean():.3f} on average over k = 1–{K_MAX}): moving does not, by itself, bring the "
    f"target into view. The break-even line rises with every move's cost. So against an untrained "
    f"policy, stopping now is the better plan at every k, and the gradient says so. One more move "
    f"must raise the Done's success probability by {gap0:.4f} to pay without the bonus, and by "
    f"{gapb:.4f} with the bonus at P(Done) = 0.02: **{gapb / gap0:.1f}× the bar**, which a policy that has "
    f"not yet learnt to recognise its target cannot clear. With that bonus the training episodes were measured "
    f"collapsing to 2–5 steps (`ultra_lite/algos/a2c.py`, \"Entropy\"); the kit takes no entropy of Done."))

# %% [markdown]
# ## 2. Frozen features versus pixels
#
# Recognising the target is the other half. The frozen encoder was pretrained with labels on a
# world of its own (`ultra-lite pretrain-encoder`); its metrics are committed in
# `data/perception/metrics.json`, with the ROC AUC of its own success head ("would a Done here
# succeed for class c?") on every pose of the unseen validation scenes:

# %%
metrics = json.loads((DATA_DIR / "perception" / "metrics.json").read_text())
val, hold = metrics["val"], metrics["holdout_pretrain"]
print(f"val scenes ({len(val['scenes'])}, {val['frames']:,} frames): success AUC mean {val['success_auc_mean']:.3f}, "
      f"presence AUC {val['presence_auc_mean']:.3f}; pretraining hold-out: {hold['holdout_success_auc_mean']:.3f}")
names = sorted(val["success_auc"], key=val["success_auc"].get)
fig, ax = plt.subplots(figsize=(10, 2.8))
ax.bar(names, [val["success_auc"][n] for n in names], color="tab:blue")
ax.axhline(0.5, color="grey", ls=":", label="chance")
ax.set_ylim(0.4, 1.0); ax.set_ylabel("val ROC AUC"); ax.legend(fontsize=8)
ax.tick_params(axis="x", rotation=45, labelsize=8); ax.set_title("The frozen encoder's success head, per class");

# %% [markdown]
# Against pixels: the same labelled frames feed two probes trained alike — a linear head on the
# frozen features, and the same head on a conv encoder learnt from the images with it (the agent's
# `perception="pixels"` encoder, `ConvEncoder`). This is the pixel encoder's *best* case: a label at
# every frame, where an RL agent gets a rare reward after a Done (`algos.perception_probe`). Training
# frames from training scenes, scored on validation scenes:

# %%
from ultra_lite.perception.encoder import load_encoder
from ultra_lite.algos.perception_probe import encoder_head_scores, probe_frames, success_auc, train_probe
from ultra_lite.world.splits import split_scenes

per_scene, steps = BUDGET.pick(default=250, ci=40), BUDGET.pick(default=400, ci=20)
train_frames = probe_frames(split_scenes("train")[:: BUDGET.pick(default=2, ci=10)], per_scene, seed=0)
val_frames = probe_frames(split_scenes("val")[:: BUDGET.pick(default=4, ci=10)], per_scene, seed=1)
encoder = load_encoder()
probes = {p: train_probe(p, train_frames, val_frames, encoder, steps=steps, eval_every=max(1, steps // 8))
          for p in ("features", "pixels")}
head_auc = success_auc(encoder_head_scores(encoder, val_frames.rgb), val_frames)
print(f"{len(train_frames)} training frames, {len(val_frames)} validation frames; the encoder's own head: AUC {head_auc:.3f}")

# %%
fig, ax = plt.subplots(figsize=(7, 3.4))
for p, r in probes.items():
    s, a = zip(*r["curve"])
    ax.plot(s, a, "o-", label=f"{p}: head on {'frozen features' if p == 'features' else 'a conv net learnt here'} "
            f"({r['parameters']:,} parameters trained)")
ax.axhline(head_auc, color="tab:green", ls="--", label="the frozen encoder's own success head (no training here)")
ax.axhline(0.5, color="grey", ls=":")
ax.set_xlabel("probe training steps (64 frames each)"); ax.set_ylabel("val ROC AUC"); ax.legend(fontsize=7);

# %% [markdown]
# And from a sparse reward? The pixel-era results (`data/results/full` of an earlier revision, no
# longer in the tree and read here from git history) are what agents that learnt their encoder
# from pixels, by reward alone, reached. The task changed since (the success rule of
# section 4, the calibrated starts), so read each learner against the Random of its own era:

# %%
from ultra_lite.experiments.runner import load_results
from ultra_lite.stats import mean_ci

PIXEL_ERA = "2e36add"  # the git revision whose data/results/full holds the pixel-era results


def pixel_era_results(commit=PIXEL_ERA, keys=("random", "a3c", "ultra")):
    """The job files of data/results/full at `commit`, from git (none without git or the history)."""
    import json
    import subprocess

    git = ["git", "-C", str(DATA_DIR.parent)]
    try:
        names = subprocess.run(git + ["ls-tree", "--name-only", commit, "data/results/full/jobs/"],
                               capture_output=True, text=True, check=True).stdout.split()
        names = [n for n in names if n.rsplit("/", 1)[-1].split("__seed")[0] in keys]
        return [json.loads(subprocess.run(git + ["show", f"{commit}:{n}"], capture_output=True, text=True,
                                          check=True).stdout) for n in names]
    except (OSError, subprocess.CalledProcessError, json.JSONDecodeError):
        return []


# %%
era = pixel_era_results()
for key in ("random", "a3c", "ultra"):
    vals = [r["metrics"]["success_all"] for r in era if r["method_key"] == key]
    if vals:
        m, h = mean_ci(vals)
        print(f"pixel era, {key:<7} Success {m:5.2f} ± {h:.2f} % ({len(vals)} seeds)")
if not era:
    print(f"no git history here: `git show {PIXEL_ERA}:data/results/full/summary.md` in a clone has the pixel-era tables")

# %% [markdown]
# On today's task the same question has a direct answer: the perception ablation trains A3C and
# ULTRA twice at one budget and on the same seeds, once on the frozen features and once learning a
# conv encoder from RGB by reward alone, at the reference results' 2,048,000 + 2,048,000 frames a
# job (`data/results/ref2m`, beside Tables 1 and 2; earlier runs of it, by earlier code, are in
# git history: `data/results/ref2m` and `data/results/ref` at commit 956a252). The paragraph below
# is written from the result files (`reference_findings("pixels")`):

# %%
from ultra_lite.experiments.findings import reference_findings

display(Markdown(
    f"With {probes['pixels']['steps']} steps of supervision the pixel probe reaches AUC {probes['pixels']['auc']:.3f}, "
    f"the frozen-feature probe {probes['features']['auc']:.3f}.\n\n" + reference_findings("pixels", REF)))

# %% [markdown]
# ## 3. The oracle random walker versus the Random row
#
# Two walkers that never plan, run on the same subset of the fixed test episodes
# (`envs.walkers.random_walk`): the **uniform** one draws each of the six actions (Done included)
# with equal probability, as the Random row does; the **oracle** one moves at random and says Done
# exactly when a Done would succeed. The oracle's score is what recognition alone would buy. Beside
# them, the committed Random row (`data/results/ref2m/jobs/random__seed*.json`, 1000 episodes a seed):

# %%
from ultra_lite.envs.metrics import summarize

walks = {"uniform (live)": summarize(random_walk(SUBSET, seed=0)),
         "oracle Done (live)": summarize(random_walk(SUBSET, oracle=True, seed=0))}
ref_random = [r for r in load_results(REF) if r["method_key"] == "random"]
ref_a3c = [r for r in load_results(REF) if r["method_key"] == "a3c"]
keys = ("success_all", "spl_all", "success_l5", "spl_l5")
committed_random = {k: mean_ci([r["metrics"][k] for r in ref_random]) for k in keys}
committed_a3c = {k: mean_ci([r["metrics"][k] for r in ref_a3c]) for k in keys}
print(f"live: {len(SUBSET)} episodes; committed Random: seeds {sorted(r['seed'] for r in ref_random)}")
for name, s in walks.items():
    print(f"{name:<20}", "  ".join(f"{k} {s[k]:6.2f}" for k in keys))
print(f"{'Random row (ref2m)':<20}", "  ".join(f"{k} {m:6.2f}±{h:.2f}" for k, (m, h) in committed_random.items()))

# %%
fig, ax = plt.subplots(figsize=(9, 3.2))
x, w = np.arange(len(keys)), 0.2
ax.bar(x - 1.5 * w, [committed_random[k][0] for k in keys], w, yerr=[committed_random[k][1] for k in keys],
       capsize=3, label="Random row, committed (95% CI)", color="tab:gray")
ax.bar(x - 0.5 * w, [walks["uniform (live)"][k] for k in keys], w, label="uniform walker, live", color="tab:blue")
ax.bar(x + 0.5 * w, [walks["oracle Done (live)"][k] for k in keys], w, label="oracle Done, live", color="tab:orange")
ax.bar(x + 1.5 * w, [committed_a3c[k][0] for k in keys], w, yerr=[committed_a3c[k][1] for k in keys], capsize=3,
       label="A3C, committed (95% CI)", color="tab:green")
ax.set_xticks(x, ["Success", "SPL", "Success L≥5", "SPL L≥5"]); ax.set_ylabel("%"); ax.legend(fontsize=8);

# %%
a3c = [r["metrics"]["success_all"] for r in ref_a3c]
display(Markdown(
    f"The live uniform walker ({walks['uniform (live)']['success_all']:.1f} % on {len(SUBSET)} episodes) sits "
    f"where the committed Random row does ({committed_random['success_all'][0]:.2f} ± "
    f"{committed_random['success_all'][1]:.2f} %). A perfect Done on random moves reaches "
    f"{walks['oracle Done (live)']['success_all']:.1f} %: recognition alone is worth "
    f"{walks['oracle Done (live)']['success_all'] / max(walks['uniform (live)']['success_all'], 1e-9):.0f}× Random, "
    f"and the committed A3C ({np.mean(a3c):.1f} % over {len(a3c)} seeds) is "
    f"{'above' if np.mean(a3c) > walks['oracle Done (live)']['success_all'] else 'below'} it, so it "
    f"{'also moves with purpose' if np.mean(a3c) > walks['oracle Done (live)']['success_all'] else 'has not learnt more than to recognise'}."))

# %% [markdown]
# ## 4. The success-test bug, and how it was found
#
# Before the image-space rule, a Done succeeded when the **geometric** test of
# `ultra_lite.world.visibility` passed: a few sample points of the target's footprint within
# 1.5 m, inside the 90° field of view, not occluded. It never looks at a pixel. The rule now
# (`ultra_lite.envs.success`) counts the target's pixels within 1.5 m in the 64×64 label render:
# at least `MIN_TARGET_PIXELS`. Rendering poses with the target's pixels **recoloured**
# (`envs.success_audit.highlight_target`) showed the difference. One scene, every pose, both tests:

# %%
from ultra_lite.envs.success import success_mask
from ultra_lite.envs.success_audit import class_counts, disagreement, geometric_mask, highlight_target
from ultra_lite.render.camera import Camera
from ultra_lite.render.labels import MIN_TARGET_PIXELS
from ultra_lite.world.graph import pose_graph
from ultra_lite.world.scene import ALL_TARGETS

AUDIT = ["kitchen_00", "living_room_03"][: BUDGET.pick(default=2, ci=1)]
audit = {sid: disagreement(sid) for sid in AUDIT}
for sid, rows in audit.items():
    print(f"{sid} ({rows[0]['poses']} poses): per class, poses the geometric test accepts / the image rule accepts / "
          "only the geometric / only the image")
    for r in rows:
        print(f"  {r['target']:<12} {r['geometric']:5d} {r['image']:5d} {r['geometric_only']:5d} {r['image_only']:5d}")

# %%
labels = [f"{sid}: {r['target']}" for sid, rows in audit.items() for r in rows]
flat = [r for rows in audit.values() for r in rows]
fig, ax = plt.subplots(figsize=(max(6, 0.9 * len(flat)), 3.2))
x = np.arange(len(flat))
ax.bar(x - 0.2, [r["geometric_only"] for r in flat], 0.4, color="tab:red", label="geometric test only: rewarded, not in view")
ax.bar(x + 0.2, [r["image_only"] for r in flat], 0.4, color="tab:blue", label="image rule only: in view, not rewarded")
ax.set_xticks(x, labels, fontsize=7, rotation=35, ha="right"); ax.set_ylabel("poses"); ax.legend(fontsize=8)
ax.set_title("Where the old and the new success test disagree (every reachable pose)", fontsize=10);

# %%
sid = AUDIT[-1]
target = max(audit[sid], key=lambda r: r["geometric_only"])["target"]
graph = pose_graph(sid)
counts = class_counts(sid)[:, ALL_TARGETS.index(target)]
geo = geometric_mask(sid, target)
assert ((counts >= MIN_TARGET_PIXELS) == success_mask(sid, target)).all()  # the env's own rule, pose for pose
fooled = np.flatnonzero(geo & (counts < MIN_TARGET_PIXELS))  # the geometric test says visible, the frame disagrees
fair = np.flatnonzero(geo & (counts >= MIN_TARGET_PIXELS))
camera = Camera(graph.scene, width=64, height=64)
_, inst_f, _ = camera.render_batch(graph.poses[fooled], labels=True)
in_frame = (np.append(camera.box_class, -1)[inst_f] == ALL_TARGETS.index(target)).sum(axis=(1, 2))
picks = ([int(fooled[np.argmin(in_frame)])] if len(fooled) else []) + [int(fair[np.argmax(counts[fair])])]
rgb, inst, _ = camera.render_batch(graph.poses[picks], labels=True)
shown = highlight_target(rgb, inst, camera.box_class, target)
seen = (np.append(camera.box_class, -1)[inst] == ALL_TARGETS.index(target)).sum(axis=(1, 2))
fig, axes = plt.subplots(1, 2 * len(picks), figsize=(3 * 2 * len(picks), 3.2))
for j, g in enumerate(picks):
    axes[2 * j].imshow(rgb[j]); axes[2 * j + 1].imshow(shown[j])
    axes[2 * j].set_title(f"{sid}, pose {g}:\nthe geometric test says visible", fontsize=8)
    axes[2 * j + 1].set_title(f"{target} in magenta: {seen[j]} px in frame,\n{counts[g]} within 1.5 m "
                              f"(a Done needs {MIN_TARGET_PIXELS})", fontsize=8)
for a in axes:
    a.axis("off")

# %%
tot = {k: sum(r[k] for rows in audit.values() for r in rows) for k in ("geometric", "geometric_only", "image_only")}
display(Markdown(
    f"Over {len(AUDIT)} scene(s) and every class in them, the geometric test accepts {tot['geometric']} "
    f"(pose, class) pairs; **{tot['geometric_only']} of them ({100 * tot['geometric_only'] / max(tot['geometric'], 1):.0f} %) "
    f"show fewer than {MIN_TARGET_PIXELS} target pixels within 1.5 m**: a Done rewarded on a frame that does not "
    f"show the target near enough, which no encoder can learn to recognise. And it refuses {tot['image_only']} pairs "
    f"whose frame holds at least {MIN_TARGET_PIXELS} target pixels within 1.5 m. Reward and observation disagreed; "
    f"with the image rule they agree by construction."))

# %% [markdown]
# ## 5. θ diagnostics in meta-training
#
# The kit asks that ULTRA's θ *learn* in meta-training, and each task logs
# `reptile/relative_change` (‖θ̃ − θ‖ / ‖θ‖, how far the task's inner loop moved θ),
# `theta/entropy` (each sub-policy's action entropy on fixed held-out frames, ln 5 = uniform),
# `theta/pairwise_jsd` (how different the sub-policies are) and `master/option_share`. Targets:
# mean entropy ≤ 0.8·ln 5 and mean pairwise JSD ≥ 0.1. In the earlier configuration (a pixel-era
# run) θ's tensors ended only 5–10 % from their initial values and the sub-policies' entropies were
# 1.59–1.61 nats: uniform. The committed ULTRA runs' logs:

# %%
logs = {}
for path in sorted(REF.glob("runs/ultra__seed*/pretrain/meta_train.jsonl")):
    seed = int(path.parts[-3].split("seed")[1])
    logs[seed] = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
print({s: len(v) for s, v in logs.items()}, "tasks per seed; keys logged:",
      sorted(k for k in next(iter(logs.values()))[0] if k.startswith(("theta/", "reptile/", "master/"))))

# %%
ENT_TARGET, JSD_TARGET = 0.8 * math.log(5), 0.1
panels = (("theta/mean_entropy", "mean sub-policy entropy (nats; met by an untrained θ too)", ENT_TARGET),
          ("theta/pairwise_jsd", "mean pairwise JSD (bits; met by an untrained θ too)", JSD_TARGET),
          ("reptile/relative_change", "‖θ̃ − θ‖ / ‖θ‖ per task", None))
fig, axes = plt.subplots(1, 3, figsize=(15, 3.4))
for ax, (key, label, target_line) in zip(axes, panels):
    for seed, rows in logs.items():
        y = np.convolve([r[key] for r in rows], np.ones(10) / 10, mode="valid")  # running mean over 10 tasks
        ax.plot(np.arange(len(y)) + 9, y, lw=1, label=f"seed {seed}")
    if target_line is not None:
        ax.axhline(target_line, color="k", ls="--", lw=1, label="target")
    ax.set_xlabel("meta-training task"); ax.set_title(label + " (running mean of 10)", fontsize=9)
axes[0].axhline(math.log(5), color="grey", ls=":", lw=1, label="uniform (ln 5)")
axes[2].set_yscale("log"); axes[0].legend(fontsize=7);

# %%
fig, axes = plt.subplots(1, len(logs), figsize=(3 * len(logs), 2.8), sharey=True)
for ax, (seed, rows) in zip(np.atleast_1d(axes), logs.items()):
    share = np.array([r["master/option_share"] for r in rows])
    ax.stackplot(np.arange(len(rows)), share.T, lw=0, colors=SUBPOLICY_COLORS[: share.shape[1]])
    ax.set_title(f"seed {seed}: option usage", fontsize=9); ax.set_xlabel("task")
np.atleast_1d(axes)[0].set_ylabel("share of the master's choices");

# %%
from ultra_lite.agents import HierarchicalPolicy  # noqa: E402
from ultra_lite.algos.reptile import subpolicy_diagnostics  # noqa: E402
import torch  # noqa: E402

run_config = json.loads((REF / "runs/ultra__seed0/pretrain/config.json").read_text())["meta_train"]
K, N = run_config["num_options"], run_config["option_len"]
frames_x = torch.from_numpy(encoder.features(val_frames.rgb))  # section 2's validation frames
untrained = []
for init in range(5):  # five untrained θ, as each seed's meta-training starts
    fresh = HierarchicalPolicy(num_options=K, option_len=N, goal="image", generator=torch.Generator().manual_seed(init))
    with torch.no_grad():
        untrained.append(subpolicy_diagnostics(fresh.theta["subpolicies"], fresh.theta["encoder"].encode(frames_x)))
ent0 = [d["mean_entropy"] for d in untrained]
jsd0 = [d["pairwise_jsd"] for d in untrained]
print(f"untrained θ, K = {K}: mean entropy {min(ent0):.2f}–{max(ent0):.2f} nats, pairwise JSD {min(jsd0):.2f}–{max(jsd0):.2f} bits")

# %%
last = {s: rows[-1] for s, rows in logs.items()}
moved = {s: float(np.mean([r["reptile/relative_change"] for r in rows[-20:]])) for s, rows in logs.items()}
lines = [f"| seed | mean entropy (last task) | JSD (last task) | entropy ≤ {ENT_TARGET:.2f}¹ | JSD ≥ {JSD_TARGET}¹ | "
         "relative change, last 20 tasks | largest option share (last) |", "|---|---|---|---|---|---|---|"]
for s, r in last.items():
    lines.append(f"| {s} | {r['theta/mean_entropy']:.2f} | {r['theta/pairwise_jsd']:.2f} | "
                 f"{'yes' if r['theta/mean_entropy'] <= ENT_TARGET else 'no'} | "
                 f"{'yes' if r['theta/pairwise_jsd'] >= JSD_TARGET else 'no'} | {moved[s]:.2%} a task | "
                 f"{max(r['master/option_share']):.2f} |")
display(Markdown("\n".join(lines) + "\n\n¹ met by an untrained θ too (below; `ultra-lite skills` counts the skills "
                 "themselves: notebook 10)"))

# %%
ok = [s for s, r in last.items() if r["theta/mean_entropy"] <= ENT_TARGET and r["theta/pairwise_jsd"] >= JSD_TARGET]
first = {s: rows[0]["theta/mean_entropy"] for s, rows in logs.items()}
rc_end = moved
beta = run_config["reptile_beta"]
low = min(rc_end, key=rc_end.get)

# %%
from ultra_lite.experiments.skills import SKILLS_JSON, load_skill_report  # noqa: E402

report = load_skill_report(REF) if (REF / SKILLS_JSON).is_file() else None
seed0 = next((e for e in report["jobs"] if e["job"] == "ultra__seed0" and e["theta"] and e["theta_0"]), None) if report else None
movers = (f"seed 0's θ has {seed0['theta']['counts']['mover']} movers of {len(seed0['theta']['subpolicies'])} and "
          f"{seed0['theta']['counts']['left_turner'] + seed0['theta']['counts']['right_turner']} turners, its untrained "
          f"θ_0 {seed0['theta_0']['counts']['mover']} movers and "
          f"{seed0['theta_0']['counts']['left_turner'] + seed0['theta_0']['counts']['right_turner']} turners"
          if seed0 else "no skill report is committed")
display(Markdown(
    f"**{len(ok)} of {len(last)} seeds meet both targets at the last task** ({', '.join(map(str, ok)) or 'none'}). "
    f"But an untrained θ {'already meets them' if max(ent0) <= ENT_TARGET and min(jsd0) >= JSD_TARGET else 'is at'} "
    f"({min(ent0):.2f}–{max(ent0):.2f} nats, JSD {min(jsd0):.2f}–"
    f"{max(jsd0):.2f}: the sub-policy heads' output weights start large on purpose, notebook 4), and after the "
    f"first task the seeds are at {min(first.values()):.2f}–{max(first.values()):.2f} nats: these targets say "
    f"less than they seem. Per task, the inner loop moves θ by {min(rc_end.values()):.2%}–"
    f"{max(rc_end.values()):.2%} of its norm (mean over the last 20 tasks; least: seed {low}), and Reptile "
    f"(β = {beta}) keeps {beta:.0%} of that; how far θ ends from its start is not logged (the steps' directions "
    f"are not), so the pixel-era run's \"5–10 % from the initial value\" has no counterpart here. "
    f"Low entropy is not usefulness either: the two numbers cannot tell a sub-policy that walks from one that "
    f"spins on the spot; the skill report can ({movers}; `skills.md`, notebook 10), and the "
    f"master spreads its choices almost evenly (largest share at the last task "
    f"{min(max(r['master/option_share']) for r in last.values()):.2f}–{max(max(r['master/option_share']) for r in last.values()):.2f}, "
    f"uniform is {1 / len(next(iter(last.values()))['master/option_share']):.2f})."))

# %% [markdown]
# ## Summary
#
# * An entropy bonus on a Bernoulli Done head is a standing bias to stop, c·ln((1−p)/p) on Done's
#   advantage, several times the step cost. A walker that cannot yet recognise its target gains
#   nothing by moving, so no number of moves clears the break-even, and episodes collapse. The kit
#   now takes no entropy of Done.
# * Recognition is the bottleneck: the frozen pretrained encoder separates "a Done would succeed
#   here" from the rest on unseen scenes; in the probe above, an encoder learnt from pixels with the same
#   labels stays far behind, and the perception ablation above measures what that costs an agent
#   trained by reward.
# * A random walker with a perfect Done scores several times Random: most of the task is seeing.
# * The old geometric success test rewarded Dones on frames without the target; rendering the target
#   recoloured showed it, and the image-space rule makes reward and observation agree.
# * In the reference runs, the logged θ diagnostics meet the kit's entropy and diversity targets — but so does
#   an untrained θ, so the targets cannot tell a learnt θ from a fresh one; read the logs beside the
#   pictures of notebook 10.
#
# ## Exercises
#
# **12.1 The bias on Done.** Write `done_bias(p_done, coef)`: what an entropy bonus of weight
# `coef` on a Bernoulli Done head adds to Done's advantage at a step where P(Done) = `p_done`.
# *Judged against the gradient of coef·H(σ(z)) computed by autograd, at six (p, coef) pairs; a
# flipped sign is told so.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The entropy bonus pushes Done's logit like an advantage would; find the advantage it is worth.
#
# <details><summary>Hint 2: the method</summary>
#
# Differentiate the Bernoulli entropy with respect to the logit and divide by what an advantage
# A contributes to the same logit, A·p(1 − p).
#
# <details><summary>Hint 3: the code</summary>
#
# Differentiate $H(p) = -p\ln p - (1-p)\ln(1-p)$ with respect to the logit $z$ ($dp/dz = p(1-p)$),
# and compare with the policy gradient of an advantage on Done, $A\,p(1-p)$. What is left is
# `coef * math.log((1 - p_done) / p_done)`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def done_bias(p_done, coef):
    """What an entropy bonus of weight coef on a Bernoulli Done head adds to Done's advantage
    at a step where P(Done) = p_done. Returns a float."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_done_bias

check_done_bias(done_bias)

# %% [markdown]
# **12.2 Derive: when does exploring pay?** A Done now succeeds with probability `p_now` (it pays
# `REWARD_SUCCESS`, else `REWARD_STEP`), and the gradient adds `bonus` to Done's advantage. The
# other plan makes `k` moves (each pays `REWARD_STEP`) and then says Done, succeeding with
# probability q. At discount `gamma`, write `break_even(k, bonus, gamma, p_now)`: the q at which the
# two plans are worth the same (it may exceed 1: then no q pays), using the notebook's
# `REWARD_STEP` and `REWARD_SUCCESS` and not calling `algos.done_arithmetic`. *Judged on eight
# (k, bonus, γ, p_now) cases against a reference computed in the check; forgetting the discount or
# a failed Done's step cost is told so.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Write what each plan is worth in expectation; q appears in only one of them, and
# only linearly. Check your result: with k = 0 and no bonus, q = p_now.
#
# <details><summary>Hint 2: the method</summary>
#
# Stopping now is worth `p_now * S + (1 - p_now) * c + bonus` (S, c the two rewards). The plan is
# worth $\sum_{i<k}\gamma^i c + \gamma^k\,(qS + (1-q)c)$: the moves, then a Done k steps later. Set
# them equal and solve for q.
#
# <details><summary>Hint 3: the code</summary>
#
# `moves = sum(gamma**i for i in range(k)) * REWARD_STEP`, `now = p_now * REWARD_SUCCESS + (1 - p_now)
# * REWARD_STEP + bonus`, then `return (now - moves - gamma**k * REWARD_STEP) / (gamma**k *
# (REWARD_SUCCESS - REWARD_STEP))`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def break_even(k, bonus, gamma, p_now):
    """The success probability q that a Done after k more moves needs for "k moves, then Done" to
    be worth as much as Done now (which succeeds with probability p_now and whose advantage the
    gradient raises by bonus), at discount gamma. Returns a float (it may exceed 1)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_break_even

check_break_even(break_even)

# %% [markdown]
# **12.3 Where the two tests disagree.** Write `disagreeing(geometric, counts, min_pixels)`:
# `geometric` is a `(P,)` bool array (the geometric test, per pose), `counts` a `(P,)` int array
# (the target's pixels within 1.5 m). Return `(geometric_only, image_only)`: the number of poses
# only the geometric test accepts, and the number only the image rule (`counts >= min_pixels`)
# accepts, as ints. *Judged on random poses, some exactly at the threshold.* Then the cell after
# it applies your answer to the scene of section 4.
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Each test gives a boolean per pose; disagreement is one true where the other is false.
#
# <details><summary>Hint 2: the method</summary>
#
# Turn the pixel counts into the image test's booleans, then count each kind of disagreement
# separately.
#
# <details><summary>Hint 3: the code</summary>
#
# `image = counts >= min_pixels`; then `(geometric & ~image).sum()` and `(image & ~geometric).sum()`,
# each wrapped in `int(...)`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def disagreeing(geometric, counts, min_pixels):
    """geometric: (P,) bool, the geometric test; counts: (P,) int, target pixels within 1.5 m.
    Returns (geometric_only, image_only): how many poses only the geometric test accepts, and how
    many only the image rule (counts >= min_pixels) accepts, as ints."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_disagreeing

check_disagreeing(disagreeing)

# %%
from ultra_lite.envs.success_audit import geometric_mask, pixel_counts  # noqa: E402
from ultra_lite.render.labels import MIN_TARGET_PIXELS  # noqa: E402

if check_disagreeing(disagreeing):
    for cls in ("Bowl", "Microwave")[: BUDGET.pick(default=2, ci=1)]:
        print("kitchen_00,", cls, "(geometric only, image only):",
              disagreeing(geometric_mask("kitchen_00", cls), pixel_counts("kitchen_00", cls), MIN_TARGET_PIXELS))
else:
    print("Solve 12.3 first.")
