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
# # 9. Table 2: the ablations
#
# Which parts of ULTRA matter? The paper's Table 2 removes one component at a time, and adds two
# stronger baselines that pre-train A3C on the meta-training scenes:
#
# | row | what changes |
# |---|---|
# | A3C + random generator | A3C pre-trained on image goals at random targets (all targets one task), then fine-tuned |
# | A3C + hand-crafted generator | the same, starting near the target and moving the start away over training |
# | ULTRA − hierarchical policy | a flat LSTM actor-critic, updated whole, in Algorithm 1 |
# | ULTRA − meta-RL update | targets as episodes of one task: one persistent policy, no fresh master, no Reptile |
# | ULTRA − adversarial training | random targets instead of the generator's curriculum |
#
# As in notebook 8, the full reproduction is too long for a notebook: we **read the committed
# reference results** (`data/results/ref2m/`: every row of Table 2 at five seeds, 2,048,000 +
# 2,048,000 frames a job) and rerun only the seconds-long smoke profile.
#
# **What the reference run shows, in brief**: the cell after the imports writes it from the result
# files — each ablation's Success, ULTRA minus it on paired seeds, and how many removals cost
# ULTRA anything beyond noise. Read it before the paper's table: here ULTRA is itself below A3C
# (notebook 8), so the question is whether its parts help it at all. The paragraph also reads the
# generator rows' image-goal pre-training: at the commit of the reference results the random
# generator's collapsed to an immediate Done, and the section "The generator rows with a Done
# prior" below sets those rows beside the same rows pre-trained with the kit's fix.

# %%
# %matplotlib inline
import tempfile
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

import ultra_lite  # noqa: F401
from ultra_lite.exercises import budget
from ultra_lite.experiments.methods import run_method
from ultra_lite.experiments.registry import get_method, methods_for
from ultra_lite.experiments.findings import reference_findings
from ultra_lite.experiments.runner import Job, load_results, reference_results_dir, run_sweep
from ultra_lite.stats import mean_ci
from ultra_lite.experiments.tables import HEADERS, METRICS, paper_rows, render_table
from ultra_lite.provenance import setup_torch
from ultra_lite.experiments.tables import plot_table2_costs
from ultra_lite.world.scene import DATA_DIR

setup_torch()
BUDGET = budget()
display(Markdown(reference_findings("table2")))
BUDGET

# %% [markdown]
# ## The registry's rows
#
# Each row is three choices — what to pre-train on the meta-training scenes, which policy, how to
# meta-test — and nothing else differs (same encoder, sizes, budgets, episodes):

# %%
for key in methods_for("table2"):
    spec = get_method(key)
    print(f"{key:<20} {spec.name:<30} pre-train: {spec.pretrain:<11} policy: {spec.policy:<12} "
          f"meta-test: {spec.transfer}")

# %% [markdown]
# ## What each removal costs, in the paper
#
# The cost of removing a component is ULTRA's number minus the ablation's, per metric:

# %%
paper = paper_rows("table2")
ultra = np.array(paper["ULTRA"])
rows = [name for name in paper if name != "ULTRA"]
cost = {name: ultra - np.array(paper[name]) for name in rows}
fig, axes = plt.subplots(1, 4, figsize=(15, 3.2), sharey=True)
for ax, k in zip(axes, range(4)):
    ax.barh(rows, [cost[n][k] for n in rows], color=["tab:gray" if n.startswith("A3C") else "tab:red" for n in rows])
    ax.set_title(f"ULTRA − row: {HEADERS[METRICS[k]]}", fontsize=9)
    ax.axvline(0, color="black", lw=0.8)
fig.suptitle("Table 2 (paper): how many points each row is below ULTRA", y=1.03);

# %% [markdown]
# In the paper every removal costs most on L ≥ 5: the adversarial curriculum most of all (without
# it, ULTRA is barely better than A3C), then the hierarchy and the meta-RL update. Pre-training A3C
# helps little or not at all: the hand-crafted curriculum gains a point or so, the random
# generator's SPL is even below plain A3C's.
#
# ## Critical reading: a row that repeats another
#
# Read the table's numbers against each other before reading anything into them. The row "A3C +
# hand-crafted generator" gives Success 20.57 and SPL 8.04 on *all* episodes — exactly ULTRA's
# Success and SPL on *L ≥ 5*:

# %%
hand = paper["A3C + hand-crafted generator"]
print("A3C + hand-crafted generator, all episodes (Success, SPL):", hand[:2])
print("ULTRA, L ≥ 5 (Success, SPL):                              ", paper["ULTRA"][2:])
print("identical:", hand[:2] == paper["ULTRA"][2:])
a3c = paper["A3C (learn from scratch)"]
print("the row's gain over A3C, all episodes:", [round(h - a, 2) for h, a in zip(hand[:2], a3c[:2])],
      "| on L ≥ 5 (not repeated):", [round(h - a, 2) for h, a in zip(hand[2:], a3c[2:])])

# %% [markdown]
# Two numbers copied into the wrong cell (or two runs that happened to agree to four digits, twice)
# — the first is far likelier. Either way the row's "all episodes" figures cannot be trusted, and
# the larger of its gains over A3C, printed above, rest on a probable typo; only its L ≥ 5 columns
# are evidence. The kit reproduces the row from its own runs and keeps the paper's numbers as
# printed (`data/reference/paper_tables.json`): a reader should flag such a row, not fit to it.
#
# ## The committed reference results

# %%
REF = reference_results_dir()  # data/results/ref2m
committed = load_results(REF) if (REF / "jobs").is_dir() else []
table2 = [r for r in committed if r["method"] in paper]
if table2:
    markdown, _ = render_table("table2", table2)
    display(Markdown(markdown))
    by_seed = {}
    for r in table2:
        by_seed.setdefault(r["method"], {})[r["seed"]] = r["metrics"]
    for name in rows:
        if name in by_seed and "ULTRA" in by_seed:
            seeds = sorted(set(by_seed[name]) & set(by_seed["ULTRA"]))
            parts = []
            for k in METRICS:
                m, h = mean_ci([by_seed["ULTRA"][s][k] - by_seed[name][s][k] for s in seeds])
                parts.append(f"{HEADERS[k]} {m:+.2f} ± {h:.2f}")
            print(f"ULTRA − {name} ({len(seeds)} paired seeds): " + "; ".join(parts))
else:
    print(f"No committed results: {REF.relative_to(DATA_DIR.parent)}/jobs/ does not exist.\n"
          "`ultra-lite reproduce table2 --profile quick` reruns Table 2 at one seed (about 20 minutes).")

# %% [markdown]
# The same costs drawn beside the paper's: `plot_table2_costs` reads whatever
# `data/results/ref2m/` holds when it runs (mean and 95% interval of the paired differences; the
# paper's bars only, if nothing is committed), so the figure follows the results.

# %%
plot_table2_costs()

# %% [markdown]
# ## The generator rows with a Done prior
#
# The paragraph at the top reads each generator row's image-goal pre-training from its job's
# summary. At the commit of the reference results the random generator's collapsed to an immediate
# Done: its targets are random locations, almost never reached, so stopping at once was the best
# return the step cost allowed (notebook 12 does that arithmetic for the entropy bonus). The kit's
# default now holds P(Done) near its prior during these rows' pre-training with a KL penalty
# (`algos.baselines.IMAGE_GOAL_DONE_KL`; meta-testing, which every method shares, keeps none).
# `data/results/ref2m_done_prior` has the two rows with that setting, at the same commit, budget and
# seeds. Does a pre-training that does not collapse change what the row scores after meta-testing?

# %%
from ultra_lite.experiments.findings import pretrain_episodes

PRIOR = REF.parent / "ref2m_done_prior"
prior = load_results(PRIOR) if (PRIOR / "jobs").is_dir() else []


def pretraining_row(label, results, name):
    per_seed = pretrain_episodes(results, name)  # (frames an episode, success %) a seed
    pm, ph = mean_ci([f for f, _ in per_seed])
    sm, sh = mean_ci([s for _, s in per_seed])
    tm, th = mean_ci([r["metrics"]["success_all"] for r in results if r["method"] == name])
    return f"| {label} | {len(per_seed)} | {pm:.2f} ± {ph:.2f} | {sm:.2f} ± {sh:.2f} | {tm:.2f} ± {th:.2f} |"


if prior:
    lines = ["| row | seeds | pre-training: frames an episode | pre-training: success (%) | test Success (All, %) |",
             "|---|---|---|---|---|"]
    for key in ("a3c_random_gen", "a3c_handcrafted_gen"):
        name = get_method(key).name
        lines.append(pretraining_row(f"{name}, as in the reference results", committed, name))
        lines.append(pretraining_row(f"{name}, with the Done prior", prior, name))
    display(Markdown("\n".join(lines)))
else:
    print(f"{PRIOR.relative_to(DATA_DIR.parent)} is not committed: the README's section on it says how it is made")

# %% [markdown]
# The pre-training changes a great deal (episodes dozens of frames long instead of one, and some
# successes); read the last column with its intervals before concluding that the score did.
#
# ## A smoke rerun
#
# Every row at the smoke profile: the whole pipeline of each ablation runs (pre-training with its
# own algorithm, meta-testing, test episodes) in seconds, and the numbers mean nothing.

# %%
keys = methods_for("table2") if not BUDGET.ci else ["ultra", "ultra_no_adv"]
smoke = run_sweep([Job(k, 0, "smoke") for k in keys], run_method, tempfile.mkdtemp(prefix="table2_"), workers=1,
                  progress=False)
markdown, _ = render_table("table2", smoke)
display(Markdown("**smoke profile (plumbing only):**\n\n" + markdown))
for r in smoke:
    print(f"{r['method']:<30} pre-training {r['phase_wall_s']['pretrain']:5.1f} s, meta-testing "
          f"{r['phase_wall_s']['transfer']:5.1f} s, test {r['phase_wall_s']['test']:4.1f} s")

# %% [markdown]
# Seeds matter for ablations more than for anything else: a difference of one or two points is
# within seed noise at this scale. That is why the costs above are computed on **paired** seeds
# (ULTRA and the ablation with the same seed share the seed of every stage and the same episodes)
# with a 95% interval.
#
# ## Summary
#
# * Table 2 removes the hierarchy, the meta-RL update and the adversarial curriculum one at a time,
#   and gives A3C the benefit of pre-training with a random or a hand-crafted generator.
# * The cost of a removal is ULTRA's metric minus the ablation's; in the paper all three removals
#   cost most on long episodes, the curriculum most of all. On the reference run, the paragraph
#   at the top says which removals cost anything beyond noise, and which help.
# * Ablation differences are small against seed noise: compare paired seeds, with intervals.
#
# ## Exercises
#
# **9.1 The cost of each removal.** Write `removal_costs(table, metric)`: for a table like
# `paper_rows("table2")` (name → the four metrics in `METRICS` order), a dict from each row whose
# name starts with `"ULTRA - "` to ULTRA's `metric` minus that row's. *Judged on the paper's Table 2
# and a made-up table.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* A removal's cost is how much the full method loses without that part, on one metric.
#
# <details><summary>Hint 2: the method</summary>
#
# Pick the metric's column, then for every row named "ULTRA - ..." take ULTRA's value minus
# that row's.
#
# <details><summary>Hint 3: the code</summary>
#
# `k = METRICS.index(metric)`; a dict comprehension over the rows whose name starts with
# `"ULTRA - "`: `table["ULTRA"][k] - row[k]`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def removal_costs(table, metric):
    """table: dict name -> four metrics; metric: one of METRICS. Returns dict ablation -> cost."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_removal_costs

check_removal_costs(removal_costs)

# %% [markdown]
# **9.2 Paired seeds.** Write `paired_difference(a, b)`: `a` and `b` map seed → a metric (the same
# seeds may not all be present in both). Return the mean and 95% half-width of `a[s] − b[s]` over
# the seeds present in both, as `(mean, half_width)` — `ultra_lite.stats.mean_ci` may help.
# *Judged on made-up results, including a seed missing from one side.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Pairing compares the two methods seed by seed, so only seeds both have count.
#
# <details><summary>Hint 2: the method</summary>
#
# Keep the common seeds, take one difference per seed, and summarise that one list by its mean
# and 95% half-width (8.2).
#
# <details><summary>Hint 3: the code</summary>
#
# The common seeds are `sorted(set(a) & set(b))`; the differences `a[s] - b[s]` over them are one
# list, and `mean_ci` (or your 8.2) gives its mean and half-width.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def paired_difference(a, b):
    """a, b: dict seed -> float. Returns (mean, half_width) of the paired differences."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_paired_difference

check_paired_difference(paired_difference)

# %% [markdown]
# **9.3 An exact test on paired seeds.** If removing a component changed nothing, each paired
# difference would be as likely positive as negative: flipping the signs of any of them gives an
# equally likely outcome. The **sign-flip (permutation) test** counts, over all $2^n$ ways of
# flipping the signs of the n differences, the fraction whose mean is at least as far from 0 as
# the observed mean: that fraction is the exact two-sided p-value. Write `sign_flip_p(differences)`.
# *Judged against the exact enumeration on 1 to 8 differences; the one-sided p-value is told
# apart.* Then look at what it says about few seeds (below): what is the smallest p-value three
# paired seeds can ever give, and five (the reference run's)?
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Under the null, each seed's difference is as likely to have either sign.
#
# <details><summary>Hint 2: the method</summary>
#
# Enumerate all 2ⁿ sign patterns, count those whose signed sum is at least as far from 0 as the
# observed sum, and divide by 2ⁿ.
#
# <details><summary>Hint 3: the code</summary>
#
# `itertools.product((1, -1), repeat=n)` enumerates the sign patterns. Compare
# `abs(sum(s * d for s, d in zip(signs, differences)))` with the observed `abs(sum(differences))`
# (allow for rounding: `>= observed - 1e-12`), and divide the count by `2 ** n`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def sign_flip_p(differences):
    """differences: paired differences (a list of floats). Returns the exact two-sided p-value."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_sign_flip_p

check_sign_flip_p(sign_flip_p)

# %%
if check_sign_flip_p(sign_flip_p):
    for n in (3, 5, 8):
        print(f"{n} paired seeds, every difference positive: p = {sign_flip_p([1.0] * n):.4f}")

# %% [markdown]
# **9.4 Design an experiment.** Write `min_seeds_sign_flip(alpha)`: before running an ablation, how
# many paired seeds does the exact sign-flip test need to be able to reach p ≤ `alpha` at all?
# Derive the smallest p-value n seeds can give. *Judged by a number, at inputs drawn afresh for the
# grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The smallest p comes when every difference has the same sign: how many of the 2ⁿ
# sign patterns are then as extreme?
#
# <details><summary>Hint 2: the method</summary>
#
# Only the observed pattern and its mirror: p_min = 2 / 2ⁿ. Find the smallest n with 2 / 2ⁿ ≤ alpha.
#
# <details><summary>Hint 3: the code</summary>
#
# `n = 1` / `while 2 / 2 ** n > alpha: n += 1` / `return n`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def min_seeds_sign_flip(alpha):
    """Returns the fewest paired seeds n for which the exact two-sided sign-flip test can reach p ≤ alpha (an int)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_min_seeds_sign_flip

check_min_seeds_sign_flip(min_seeds_sign_flip)
