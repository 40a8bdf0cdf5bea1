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
# # 10. The sub-policies: how many, and what they do
#
# Two figures of the paper look inside the hierarchy:
#
# * **Figure 5** sweeps the number of sub-policies K from 4 to 10: success and SPL rise up to K = 7;
#   beyond it success is flat and SPL drops. Too few skills cannot express the behaviour; too many
#   split the meta-training experience and make the master's choice harder.
# * **Figure 4** runs each sub-policy alone from the same start in different scenes: each behaves
#   consistently ("go straight and bypass obstacles", "turn right", "turn left"). That consistency
#   is what makes them *skills* a new master can compose.
#
# The K sweep is seven ULTRA runs per seed: we read it from the committed reference results. For
# Figure 4 we need one θ: the committed one if it is there, else a short meta-training here.
#
# **What the reference run shows, in brief** (the cell after the imports writes it from the result
# files, and the Figure 4 cells measure it live): the committed θ of every seed has walking skills
# — four to six of its seven sub-policies move ahead and end half a metre or more from their start —
# but almost no turning: one left turner in five seeds and no right turner, where the untrained θ_0
# had both in most seeds. Half of the paper's Figure 4 ("goes straight") is there, the other half
# ("turns right", "turns left") is not. The same θ, trained on at meta-test with object goals,
# gains both turners in every seed: the section "What meta-testing makes of the same θ" below.

# %%
# %matplotlib inline
import numpy as np
from IPython.display import Markdown, display

import ultra_lite  # noqa: F401
from ultra_lite.algos.ultra import make_learner, meta_train
from ultra_lite.envs.scene_cache import get_runtime
from ultra_lite.exercises import budget
from ultra_lite.experiments.methods import job_configs, run_method
from ultra_lite.experiments.findings import reference_findings
from ultra_lite.experiments.runner import Job, load_results, reference_results_dir, run_sweep
from ultra_lite.provenance import setup_torch
from ultra_lite.algos.transfer import load_committed_theta
from ultra_lite.runs import seeded
from ultra_lite.viz.common import ACTION_NAMES
from ultra_lite.viz.plots import plot_k_sweep
from ultra_lite.viz.subpolicies import plot_action_distributions, plot_subpolicy_grid, subpolicy_consistency
from ultra_lite.viz.rollouts import subpolicy_records
from ultra_lite.world import split_scenes
from ultra_lite.world.scene import DATA_DIR

setup_torch()
BUDGET = budget()
display(Markdown(reference_findings("subpolicies")))
BUDGET

# %% [markdown]
# ## Figure 5: the K sweep
#
# `ultra-lite reproduce fig5` runs ULTRA with K = 4, 5, …, 10 (the K = 7 point is the main ULTRA
# run), at the reference run's budget. `plot_k_sweep` draws success and SPL against K, mean
# ± 95% CI across seeds, solid for all episodes and dashed for L ≥ 5.

# %%
import tempfile

REF = reference_results_dir()  # data/results/ref2m
committed = load_results(REF) if (REF / "jobs").is_dir() else []
# ULTRA's row (K = 7) and its K-sweep rows, "ULTRA (K=4)" and the rest: not the ablations, not "ULTRA from pixels"
sweep = [r for r in committed if r.get("K") is not None and r["method"].split(" (K=")[0] == "ULTRA"]
if len({r["K"] for r in sweep}) >= 2:
    display(plot_k_sweep(sweep))
else:
    print(f"No K sweep in the committed results ({REF.relative_to(DATA_DIR.parent)}/jobs/ "
          f"{'has none' if committed else 'is not there yet'}).\n"
          "Below: the sweep's plumbing at the smoke profile (numbers that mean nothing).")
    keys = ["ultra_k4", "ultra", "ultra_k10"] if not BUDGET.ci else ["ultra_k4", "ultra"]
    smoke = run_sweep([Job(k, 0, "smoke") for k in keys], run_method, tempfile.mkdtemp(prefix="fig5_"), workers=1,
                      progress=False)
    display(plot_k_sweep(smoke))

# %% [markdown]
# The paper's claim, from `data/reference/paper_tables.json`: *"success and SPL rise from K=4 to K=7
# sub-policies; beyond 7 success is flat and SPL drops"*. `experiments.report.claims` tests it on our
# numbers (notebook 8 prints the verdicts).
#
# ## A θ to look at

# %%
meta_config = job_configs("ultra", BUDGET.pick(default="quick", ci="smoke")).pretrain
policy = make_learner(meta_config, seeded(0, 0)[1])
reference = load_committed_theta(policy, REF)
if reference:
    print("θ from the committed reference run:", reference.relative_to(DATA_DIR))
else:
    meta_config.num_tasks = BUDGET.pick(default=20, ci=2)
    meta_config.scenes = split_scenes("meta_train")[::6]
    policy.theta.load_state_dict(meta_train(meta_config, progress=False).meta_theta.state_dict())
    print(f"no committed reference θ that fits (data/results/ref2m/**/ultra__seed0/**/pretrain_final.pt): meta-trained "
          f"{meta_config.num_tasks} tasks here (barely trained)")


# %% [markdown]
# ## Figure 4: each sub-policy alone
#
# A sub-policy sees only the camera image and picks one of the five moves. Running sub-policy k
# alone (`ultra_lite.viz.rollouts.subpolicy_records`) means: at every step, encode the view with
# θ's encoder, take sub-policy k's most probable move (deterministic, so a record shows the skill
# rather than sampling noise), step the pose graph. Every run starts from the same place in each
# scene — the reachable point nearest the room's centre, facing east (`central_start`) — here in
# four test scenes the meta-learner has never seen, one per room category.

# %%
scenes = [next(s for s in split_scenes("test") if s.startswith(cat)) for cat in ("kitchen", "living_room", "bedroom", "bathroom")]
records = subpolicy_records(policy, scenes, steps=BUDGET.pick(default=16, ci=6))  # {(k, scene): record}
print(len(records), "records; sub-policy 0 in", scenes[0], "chose", [ACTION_NAMES[a] for a in records[0, scenes[0]]["actions"]])
plot_subpolicy_grid(records)

# %% [markdown]
# "Consistent behaviour" as a number (`subpolicy_consistency`): for each sub-policy, the
# distribution of the moves it chose in each scene, compared across scenes with the Jensen–Shannon
# divergence (in bits); the *action consistency* is 1 − the mean divergence over scene pairs — 1
# when the sub-policy does the same thing everywhere. A sub-policy that does nothing would score 1
# too (a LookUp at its limit changes nothing, so the same view brings the same move; spinning on
# the spot is the same move in every room), so the score the figures print, `consistency`, is the
# action consistency times a *displacement* factor: how far the run got from its start, as a
# fraction of one metre (`DISPLACEMENT_REF_M`, capped at 1), averaged over the scenes. A skill
# scores high only if it is the same in every room and goes somewhere.

# %%
result = subpolicy_consistency(records)
for k, v in result["subpolicies"].items():
    favourite = ACTION_NAMES[int(np.argmax(sum(v["counts"].values())))]
    print(f"sub-policy {k}: consistency {v['consistency']:.2f} (actions {v['action_consistency']:.2f}, "
          f"displacement {v['displacement']:.2f}), mostly {favourite}")
print(f"mean consistency {result['mean_consistency']:.2f}")
moving = [k for k, v in result["subpolicies"].items() if v["displacement"] >= 0.5]
print(f"{len(moving)} of {len(result['subpolicies'])} sub-policies get at least half a metre from their start "
      f"(mean over the scenes){': ' + ', '.join(map(str, moving)) if moving else ''}")
plot_action_distributions(result)

# %% [markdown]
# Read the scores with the maps beside them. With a barely trained θ each sub-policy is a random
# but distinct function of the image (the heads start with large random output weights, so that
# the first masters have different skills to choose between), and a sub-policy that looks down and
# stays there, or spins on the spot, has an action consistency near 1 and a displacement near 0:
# its consistency is near 0. A skill worth the name is consistent *and* goes somewhere. The
# paper's Figure 4 shows that picture: a few clear behaviours ("go straight and bypass
# obstacles", "turn right"), each the same in every room. The committed θ, when it is loaded
# above, is a test of that claim on this kit, not an illustration of it: the line printed after
# the scores counts the sub-policies that go anywhere at all. As first written, Algorithm 1 taught
# θ to look around rather than walk; it walks now, because its tasks ask the learner to move (no
# target at the start's position, no looks in the generator's walk) and a fresh master's Done
# waits for the goal (`docs/design.md`). Why it still does not turn is measured
# (`docs/tuning.md`, "Why no turners"): each task's new master chooses between the sub-policies almost evenly
# over its 16 updates, so every sub-policy receives about the same gradient and all drift towards
# what successful episodes do most, moving ahead; and the generator's two- or three-action walks
# ask for little turning.
#
# ## Figure 4 as numbers: the skill report
#
# Four scenes and one start each show a θ's behaviour; they cannot count its skills. The skill
# report (`ultra-lite skills DIR`, `ultra_lite.experiments.skills`; the sweep writes `skills.json`
# and `skills.md` into its results directory when it ends) runs **every** sub-policy alone,
# sampling its moves, from fixed level starts of the 60 meta-test scenes (40 a scene), for N = 4
# steps (one option) and for 40, and reads its action mix on fixed probe poses. It calls a
# sub-policy a **mover** if P(MoveAhead) ≥ 0.3 on the probe poses *and* its 40-step runs end at
# least 0.5 m from their start on average; a **left** (**right**) **turner** if its 4-step runs
# turn it +60° (−60°) or more on average; a **looker** if P(LookUp) + P(LookDown) ≥ 0.5 and its
# 4-step runs end with the camera off level on ≥ 75 % of the starts. Beside each θ it measures the
# same for **θ_0**, the run's untrained θ rebuilt from its seed and config: what meta-training
# started from. The committed report of the reference results:

# %%
from ultra_lite.algos.skills import SkillProbe
from ultra_lite.experiments.skills import DIAGNOSTICS_NOTE, load_skill_report, subpolicy_table, summary_table
from ultra_lite.runs import STREAM_INIT

if (REF / "skills.json").is_file():
    skills = load_skill_report(REF)
    shown = [e["job"] for e in skills["jobs"] if e["method"] in ("ultra", "a3c")]  # every row's: skills.md
    display(Markdown(summary_table(skills, jobs=shown) + f"\n¹ {DIAGNOSTICS_NOTE}."))
    seed0 = next((e for e in skills["jobs"] if e["job"] == "ultra__seed0" and e["theta"]), None)
    if seed0:
        display(Markdown("**ULTRA seed 0, θ** (each sub-policy: action mix on the probe poses, then its runs alone)\n\n"
                         + subpolicy_table(seed0["theta"])))
else:
    print(f"no skill report in {REF.relative_to(DATA_DIR.parent)} (`ultra-lite skills {REF}` writes it)")

# %% [markdown]
# The same measurement, live, on the θ loaded above and on θ_0 for its seed (the untrained heads
# that `make_learner` draws from the run's seed), on fewer starts so that it takes seconds. Compare
# the two tables: whatever meta-training did to the heads shows as the difference.

# %%
probe = SkillProbe(BUDGET.pick(default="test", ci=scenes), starts_per_scene=BUDGET.pick(default=20, ci=3),
                   probes_per_scene=BUDGET.pick(default=10, ci=3))
theta_0 = make_learner(meta_config, seeded(0, STREAM_INIT)[1]).theta["subpolicies"]
for label, heads in (("θ (above)", policy.theta["subpolicies"]), ("θ_0 (untrained)", theta_0)):
    live = probe.measure(heads, policy.option_len)
    c = live["counts"]
    display(Markdown(f"**{label}**: {c['mover']} movers, {c['left_turner']} left and {c['right_turner']} right "
                     f"turners, {c['looker']} lookers of {len(live['subpolicies'])}; mean entropy "
                     f"{live['diagnostics']['mean_entropy_nats']:.2f} nats, pairwise JSD "
                     f"{live['diagnostics']['pairwise_jsd_bits']:.2f} bits ({DIAGNOSTICS_NOTE})\n\n"
                     + subpolicy_table(live)))

# %% [markdown]
# ## What meta-testing makes of the same θ
#
# The row "ULTRA, θ fine-tuned at meta-test" (beyond the paper) starts from the very θ of the row
# "ULTRA" (the same seed and config: the same meta-training) and trains it on during meta-testing,
# under one master for all 6,400 updates, with word-vector goals. The skill report measures the θ
# that meta-test ends with too (**θ after meta-test**). Set the two side by side:

# %%
if (REF / "skills.json").is_file():
    fine = [e for e in skills["jobs"] if e["method"] == "ultra_finetune" and e.get("theta_tested")]
    if fine:
        display(Markdown(summary_table(skills, jobs=[e["job"] for e in fine])))
        for e in fine:
            before, after = e["theta"]["counts"], e["theta_tested"]["counts"]
            print(f"{e['job']}: movers, left, right turners {before['mover']}, {before['left_turner']}, "
                  f"{before['right_turner']} -> {after['mover']}, {after['left_turner']}, {after['right_turner']}")
    else:
        print("the committed skill report has no θ after meta-test (`ultra-lite skills` on the sweep's own directory "
              "measures it where transfer_best.pt is kept)")

# %% [markdown]
# Meta-testing searches for an object the agent cannot yet see: it turns on the spot to look
# around, then walks. One master trained throughout learns which sub-policy does which, and the
# sub-policies it calls for turning become turners. So the architecture and the sub-policies'
# capacity can hold Figure 4's skills; Algorithm 1's meta-training, as run here, does not make the
# turning half of them. Asked for turns (every task's target faces 90° or more away from the start:
# `generator_min_turn=90`, off by default; `data/results/ref2m_turn90/notes.md`), it keeps a left
# and a right turner in every seed, but its curriculum leaves the learner's frontier and the test
# Success does not change beyond noise: turners alone are not what the frozen θ lacks here.
# Given tasks of turning in place on a third of its tasks (one RotateLeft or RotateRight can be a
# whole task: `generator_turn_at_start`, off by default; `data/results/ref2m_turn_in_place/notes.md`),
# it keeps and makes turners in four seeds of five with its curriculum at the frontier: the tasks a
# fresh master can solve decide which skills survive. That θ too transfers no better than θ_0,
# nor does one meta-trained with twice the updates a task, whose learner reaches two actions
# (`data/results/ref2m_w24/notes.md`). Nor does one meta-trained with a penalty for walking into
# walls (`collision_penalty`, off by default; `data/results/ref2m_collision/notes.md`), whose
# sub-policies move less where MoveAhead is blocked than θ_0's, with both turners on four seeds of
# five: the walls are in the frozen features, and A3C's θ, trained at meta-test, has one head a
# seed that reads them well.
#
# Algorithm 1's log keeps two numbers about θ at every task, the sub-policies' mean action entropy
# and their mean pairwise Jensen–Shannon divergence on fixed frames (`theta/mean_entropy`,
# `theta/pairwise_jsd`), with targets of ≤ 0.8·ln 5 nats and ≥ 0.1 bits. They are **met by an
# untrained θ too** (every θ_0 row of the committed report meets both), so they are no evidence of
# skills; the classes are.
#
# ## Summary
#
# * Figure 5: the number of sub-policies is a trade-off; the paper finds K = 7 best, and the kit
#   uses K = 7 by default (the paragraph at the top says what the reference run's sweep shows,
#   if it has one).
# * The committed θ's sub-policies, run alone, mostly walk: the "go straight" skills of the paper's
#   Figure 4, without its turning ones. Trained on at meta-test, the same θ gains both turners.
# * Figure 4: a sub-policy run alone shows its skill; consistency across scenes is measured with
#   the Jensen–Shannon divergence between its action distributions.
# * The skill report counts the skills: movers, left and right turners and lookers of every θ,
#   beside its untrained θ_0. The entropy and JSD diagnostics of θ are met by an untrained θ too.
#
# ## Exercises
#
# **10.1 An action distribution.** Write `action_distribution(actions, num_actions)`: the fraction
# of `actions` (a list of ints) equal to each of `0 .. num_actions − 1`, as a numpy array summing to
# 1. *Judged on made-up action lists, Done included.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* A distribution over actions is each action's count over the total.
#
# <details><summary>Hint 2: the method</summary>
#
# Count every action index, unused ones included, and divide by the number of actions taken.
#
# <details><summary>Hint 3: the code</summary>
#
# `np.bincount(np.asarray(actions), minlength=num_actions)` counts each action; divide by the total
# (as floats).
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def action_distribution(actions, num_actions):
    """actions: list of ints. Returns a (num_actions,) float array summing to 1."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_action_distribution

check_action_distribution(action_distribution)

# %% [markdown]
# **10.2 The Jensen–Shannon divergence.** Write `jensen_shannon(p, q)` in **bits**: with
# $m = (p + q)/2$, $\mathrm{JSD} = \tfrac12 D_{KL}(p\|m) + \tfrac12 D_{KL}(q\|m)$, where terms with
# zero probability contribute 0. It is 0 for identical distributions and 1 for disjoint ones.
# *Judged against the kit's implementation on identical, disjoint and random distributions.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* JSD compares each distribution with their average, so it never divides by zero.
#
# <details><summary>Hint 2: the method</summary>
#
# Form the mixture m = (p + q)/2, take the two KL divergences to it in bits (skipping zero
# entries of the first argument), and average them.
#
# <details><summary>Hint 3: the code</summary>
#
# `m = (p + q) / 2`; a KL in bits is `sum(a * log2(a / b))` over the entries where `a > 0` (those
# terms where a = 0 are 0; m > 0 wherever p or q is). Average the two KLs.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def jensen_shannon(p, q):
    """p, q: probability vectors (numpy arrays). Returns the JSD in bits (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_jensen_shannon

check_jensen_shannon(jensen_shannon)

# %% [markdown]
# **10.3 Consistency.** Write `consistency(distributions)`: `distributions` maps a scene to one
# sub-policy's action distribution in that scene; return 1 − the mean JSD (bits) over all pairs of
# scenes (`nan` with fewer than two scenes). *Judged against `subpolicy_consistency`'s
# `action_consistency`.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Consistency is one minus how much a sub-policy's behaviour differs between scenes.
#
# <details><summary>Hint 2: the method</summary>
#
# Average 10.2's JSD over every unordered pair of scenes and subtract it from 1; with a single
# scene there is no pair.
#
# <details><summary>Hint 3: the code</summary>
#
# List the scenes, form every unordered pair (`i < j`), take your `jensen_shannon` of each pair's
# distributions, and return `1 - mean`. No pair (one scene): `float("nan")`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def consistency(distributions):
    """distributions: dict scene -> probability vector. Returns a float in [0, 1] (or nan)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_consistency

check_consistency(consistency)

# %% [markdown]
# **10.4 Run a sub-policy alone.** Write Figure 4's rollout yourself: `run_subpolicy(policy, k,
# scene, steps)` runs sub-policy k of `policy` (a `HierarchicalPolicy`) with no master, from the
# scene's `central_start(graph)` pose, for `steps` steps, and returns the actions it took. At each
# step: the frozen features of the current pose (`SceneTable([scene]).observe(np.array([idx]))`,
# then `policy.theta["encoder"].encode(obs[encoder.obs_key])`), sub-policy k's logits over the five
# moves (`policy.theta["subpolicies"](x)[0, k]`), its most probable move mapped to an action with
# `MOVE_ACTIONS`, and the pose graph's `next_pose` for the new pose. *Judged against
# `subpolicy_records` for every sub-policy of a random θ in two scenes (the check refuses an answer
# that calls it).*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* A sub-policy sees only the view's features: no master, no goal.
#
# <details><summary>Hint 2: the method</summary>
#
# From the scene's central start, repeat: observe, encode, take the sub-policy's most likely move,
# step the pose graph.
#
# <details><summary>Hint 3: the code</summary>
#
# `graph = get_runtime(scene).graph`, `idx = central_start(graph)`. Inside `torch.no_grad()`, loop
# `steps` times: observe, encode, `move = int(logits.argmax())`, `a = int(MOVE_ACTIONS[move])`,
# append `a`, `idx = int(graph.next_pose[idx, a])`. The imports are in the cell below.
#
# </details>
# </details>
# </details>

# %%
import torch  # noqa: E402, F401 - the Exercises section stands alone

from ultra_lite.agents.core import MOVE_ACTIONS  # noqa: E402, F401
from ultra_lite.envs.scene_cache import SceneTable  # noqa: E402, F401
from ultra_lite.viz.rollouts import central_start  # noqa: E402, F401


# %% tags=["exercise"]
def run_subpolicy(policy, k, scene, steps):
    """policy: a HierarchicalPolicy; k: a sub-policy; scene: a scene id. Returns the list of actions."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_run_subpolicy

check_run_subpolicy(run_subpolicy)

# %% [markdown]
# **10.5 Derive.** Write `jsd_point_vs_uniform(A)`: how far apart, in the consistency measure's
# units, are a sub-policy that always takes one action and one that is uniform over `A` actions?
# Derive JSD(δ, U_A) in bits in closed form (then compare with your `jensen_shannon` on a few A).
# *Judged by a number, at inputs drawn afresh for the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The mixture m is (1 + 1/A)/2 on the chosen action and 1/(2A) on each other one.
#
# <details><summary>Hint 2: the method</summary>
#
# KL(δ ‖ m) = log₂(2A/(A + 1)); KL(U ‖ m) = (1/A) log₂(2/(A + 1)) + (A − 1)/A; the JSD is half their
# sum.
#
# <details><summary>Hint 3: the code</summary>
#
# `import math` / `kl_d = math.log2(2 * A / (A + 1))` / `kl_u = math.log2(2 / (A + 1)) / A + (A - 1)
# / A` / `return 0.5 * (kl_d + kl_u)`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def jsd_point_vs_uniform(A):
    """Returns the Jensen–Shannon divergence in bits between a sub-policy that always takes one action and the uniform distribution over A actions (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_jsd_point_vs_uniform

check_jsd_point_vs_uniform(jsd_point_vs_uniform)
