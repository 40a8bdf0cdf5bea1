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
# # 8. Table 1: ULTRA against the baselines
#
# The paper's main result (Table 1): on AI2-THOR's 20 test scenes, ULTRA beats a random agent,
# A3C trained from scratch, and two unsupervised pre-training methods — DIAYN (diverse skills)
# and Curiosity (ICM) — on Success and SPL, with the largest gap on the long episodes (L ≥ 5).
# Every method gets the same meta-testing budget: a new master (or the whole policy, for the
# baselines that fine-tune) trained on the 20 training scenes with word-vector goals.
#
# Reproducing the table takes tens of minutes per method and seed, more than a notebook should
# run. This notebook **reads the committed reference results** (`data/results/ref2m/`, written by
# `ultra-lite reproduce table1 --profile ref2m`) and puts them beside the paper's; it reruns only
# what takes seconds.
#
# **What the reference run shows, in brief** (the cell after the imports writes it from the
# result files): every learning method is far above Random, so the task is learnable and the
# table measures methods, not noise; A3C, DIAYN and Curiosity are level with each other; ULTRA is
# above Random and the lowest of the learners, below A3C within noise on Success and beyond it on
# SPL. None of the paper's claims about ULTRA holds here. Beyond the paper, the same θ trained on
# at meta-test reaches A3C's level, and seven hand-written skills, frozen, are above frozen ULTRA:
# the frozen-option design is not what holds ULTRA back, its meta-trained θ is. Most of those
# skills' edge is that they read whether MoveAhead is blocked, which no learner does: the same
# skills blind to the walls ("Hand-written skills, blind (frozen)") score lower on every seed. And
# the null of meta-training: the same meta-testing over the *untrained* θ_0 is not below the
# meta-trained ULTRA (`data/results/ref2m_theta0/notes.md`), and level with the blind skills: here,
# Algorithm 1 gives the frozen θ nothing a random θ lacks.

# %%
# %matplotlib inline
import math  # noqa: F401 - for the exercises
import tempfile
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

import ultra_lite  # noqa: F401
from ultra_lite.exercises import budget
from ultra_lite.experiments.methods import FAIRNESS, run_method
from ultra_lite.experiments.registry import get_method, methods_for
from ultra_lite.experiments.findings import reference_findings
from ultra_lite.experiments.report import claims, relative_gain, verdict_line
from ultra_lite.experiments.runner import Job, budget_results_dir, load_results, reference_results_dir, run_sweep
from ultra_lite.stats import mean_ci
from ultra_lite.experiments.tables import HEADERS, METRICS, paper_rows, render_table
from ultra_lite.provenance import setup_torch
from ultra_lite.viz.plots import plot_learning_curves
from ultra_lite.world.scene import DATA_DIR

setup_torch()
BUDGET = budget()
display(Markdown(reference_findings("table1")))
BUDGET

# %% [markdown]
# ## The paper's numbers
#
# In percent, on the test episodes; "L ≥ 5" keeps the episodes whose shortest path has at least 5
# poses (notebook 2). From `data/reference/paper_tables.json`:

# %%
paper = paper_rows("table1")
lines = ["| Method | " + " | ".join(HEADERS[k] for k in METRICS) + " |", "|---" * (len(METRICS) + 1) + "|"]
lines += [f"| {m} | " + " | ".join(f"{v:.2f}" for v in row) + " |" for m, row in paper.items()]
display(Markdown("\n".join(lines)))
gain = relative_gain(paper["ULTRA"][1], paper["A3C (learn from scratch)"][1])
print(f"ULTRA's relative SPL gain over A3C: {gain:.2f}% (the paper's '53.34%')")
print(f"on L ≥ 5: Success {paper['ULTRA'][2]:.2f} vs {paper['A3C (learn from scratch)'][2]:.2f} "
      f"({relative_gain(paper['ULTRA'][2], paper['A3C (learn from scratch)'][2]):+.0f}% relative)")

# %% [markdown]
# The rows, and what each method pre-trains on the 60 meta-training scenes (the registry,
# `ultra_lite.experiments.registry`, keys them by a CLI-safe name):

# %%
for key in methods_for("table1"):
    spec = get_method(key)
    print(f"{key:<10} {spec.name:<26} pre-train: {spec.pretrain:<6} meta-test: {spec.transfer:<8} {spec.description}")
print("\nFairness:", FAIRNESS)

# %% [markdown]
# **What DIAYN and Curiosity pre-train.** Both learn without any goal or task reward.
#
# * **DIAYN** ("Diversity is all you need", Eysenbach et al., 2019) learns K *skills*, here the
#   K sub-policies θ_z: per episode a skill z ~ Uniform(K) acts alone, and a **discriminator**
#   $q_\psi(z \mid s)$ learns to tell from the state which skill reached it. The skill is rewarded
#   by how well it can be told apart, $r_t = \log q_\psi(z \mid s_{t+1}) - \log p(z)$: a
#   lower bound on the mutual information $I(S; Z)$ between skills and states, so skills are
#   pushed to visit *different* states. The paper's DIAYN row then meta-learns over these skills'
#   tasks with MAML (first-order here; `ultra_lite/algos/diayn.py`).
# * **Curiosity** (ICM, Pathak et al., 2017) rewards the agent for what it cannot yet predict. An
#   inverse model learns features φ(s) that predict the action from $(\phi(s_t), \phi(s_{t+1}))$;
#   a forward model predicts $\phi(s_{t+1})$ from $(\phi(s_t), a_t)$, and its error is the
#   reward, $r^i_t = \eta \cdot \tfrac12 \lVert f(\phi(s_t), a_t) - \phi(s_{t+1}) \rVert^2$
#   (η a scale; ICM's loss weighs the forward against the inverse model by β). States the agent
#   has seen often become predictable and stop paying, so it keeps moving to new ones
#   (`ultra_lite/algos/icm.py`).
#
# Both pre-train the same hierarchical policy ULTRA uses, with the actor-critic of notebook 4b; only
# the reward differs.
#
# **How each baseline is meta-tested** is a choice the paper leaves open for DIAYN and Curiosity:
# it says that ULTRA's sub-policies are fixed and a new master is trained, and that the pre-training
# baselines of Table 2 are fine-tuned, but not what was done with DIAYN's and Curiosity's
# pre-trained parameters. The kit has to pick one, and the pick changes what the comparison means:
# with θ frozen, a method is judged by the features it pre-trained; fine-tuned, by how good a
# starting point they are. The registry's `meta-test` column above is the kit's answer, spelled out
# here:

# %%
TREATMENT = {"frozen": "θ frozen under a new master (as ULTRA's transfer)",
             "finetune": "fine-tuned: a new master, and θ trained with it",
             "scratch": "everything trained from a random initialisation", "none": "no training"}
display(Markdown("\n".join(f"* **{get_method(k).name}** — pre-trained by `{get_method(k).pretrain}`; at meta-test, "
                            f"{TREATMENT.get(get_method(k).transfer, get_method(k).transfer)}."
                            for k in methods_for("table1"))))

# %% [markdown]
# ## The committed reference results
#
# **`data/results/ref2m/`** is Table 1 on the frozen, pretrained features that every agent reads
# (`ultra-lite reproduce table1 --profile ref2m`: five seeds, 2,048,000 pre-training and 2,048,000
# meta-testing frames a job, all 1000 test episodes), Table 2's other rows and Figure 5's K sweep
# at five seeds on the same budget (notebooks 9 and 10), and the two "from pixels" rows at three
# (notebook 12), all made at one commit (`notes.md` there names it and says which sweeps have
# finished). An earlier run of every row, made before the frozen perception (commit 2e36add), when every
# agent learned its encoder from pixels on a far smaller budget, had no method above Random: its
# verdicts were tested on noise (it stays in git history: `git show 2e36add:README.md`).
#
# Each job (method, seed) wrote `jobs/<method>__seed<k>.json`: its test metrics, per-category
# figures, its meta-testing learning curve, its whole config and its provenance (git commit,
# versions, machine). `render_table` puts the mean ± 95% confidence interval across seeds beside
# the paper's number.

# %%
REF = reference_results_dir()  # data/results/ref2m
committed = load_results(REF) if (REF / "jobs").is_dir() else []
table1 = [r for r in committed if r["method"] in paper]
if table1:
    seeds = sorted({r["seed"] for r in table1})
    display(Markdown(f"**Table 1** (`{REF.relative_to(DATA_DIR.parent)}`, profile {table1[0].get('profile', '?')}, "
                     f"seeds {seeds}):\n\n" + render_table("table1", table1)[0]))
    for c in claims(table1):
        print(f"[{c.verdict}] {verdict_line(c)}\n")
else:
    print(f"No committed results: {REF.relative_to(DATA_DIR.parent)}/jobs/ does not exist.\n"
          "Until they are, this notebook shows the paper's numbers and a seconds-long rerun below;\n"
          "`make reproduce` (about 4 minutes) gives Table 1 at the quick profile.")


# %%
def plot_beside_paper(results, table, title):
    rows = paper_rows(table)
    by = {}
    for r in results:
        by.setdefault(r["method"], []).append(r["metrics"])
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.4), sharey=False)
    names = list(rows)
    x = np.arange(len(names))
    for ax, k in zip(axes, METRICS):
        ours = [mean_ci([m[k] for m in by[n]]) if n in by else (np.nan, np.nan) for n in names]
        ax.bar(x - 0.2, [rows[n][METRICS.index(k)] for n in names], 0.4, label="paper", color="tab:gray")
        ax.bar(x + 0.2, [m for m, _ in ours], 0.4, yerr=[0 if np.isnan(h) else h for _, h in ours], capsize=3,
               label="ultra_lite (95% CI)", color="tab:blue")
        ax.set_xticks(x, [n.split(" (")[0] for n in names], rotation=35, ha="right", fontsize=8)
        ax.set_title(HEADERS[k], fontsize=10)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, y=1.02)
    return fig


if table1:
    plot_beside_paper(table1, "table1", "Table 1: the paper (AI2-THOR) beside ultra_lite (64×64 raster rooms)")

# %% [markdown]
# ### The same θ on 15 % of the meta-testing
#
# The paper's headline is fast adaptation. **`data/results/low/`** meta-tests the very θ of the
# reference results on 307,200 frames instead of 2,048,000 (profile `low`: `ultra-lite reproduce
# table1 --methods random,a3c,ultra,handwritten --profile low --pretrained-from OUT`, the same
# seeds; the pre-training is copied, not rerun). If ULTRA's θ were a head start, it would show here
# first. `reference_findings("budget")` compares each row with itself at the two budgets (the same
# seed starts from the same weights at both, so the paired change is shown too).

# %%
LOWER = budget_results_dir()  # data/results/low
display(Markdown(reference_findings("budget")))
lower = [r for r in load_results(LOWER) if r["method"] in paper] if (LOWER / "jobs").is_dir() else []
if lower:
    display(Markdown("**Table 1 on 15 % of the meta-testing frames:**\n\n" + render_table("table1", lower)[0]))

# %% [markdown]
# The paper measures fast adaptation in iterations: "about one-third of the iterations" the
# baselines need. `reference_findings("efficiency", DIR)` reads it off the meta-testing learning
# curves: the frames each row needs to reach 50 % and 90 % of A3C's final Success, each seed at its
# first validation at or above the mark (a seed that never gets there is counted at its budget, so
# the mean becomes a lower bound, "≥"), with the verdict against A3C and its power. The low
# profile validates every 30,720 frames where the reference results validate every 512,000, so its
# curves are the finer ruler:

# %%
if lower:
    display(Markdown(reference_findings("efficiency", LOWER)))
display(Markdown(reference_findings("efficiency")))

# %% [markdown]
# ## A rerun you can afford
#
# `ultra-lite reproduce table1 --profile P` runs one job per (method, seed) through
# `experiments.runner.run_sweep` and `experiments.methods.run_method` (pre-train → meta-test →
# test). The same two functions, here, at the **smoke** profile: every code path, seconds per
# job, numbers that mean nothing (a handful of updates, eight test episodes). The Random row
# needs no training, so it runs at the **quick** profile and its number *is* meaningful.

# %%
out = tempfile.mkdtemp(prefix="table1_")
smoke_keys = methods_for("table1") if not BUDGET.ci else ["random", "ultra"]
jobs = [Job(k, 0, "smoke") for k in smoke_keys]
smoke = run_sweep(jobs, run_method, out, workers=1, progress=False)
markdown, _ = render_table("table1", smoke)
display(Markdown("**smoke profile (plumbing only):**\n\n" + markdown))

# %%
random_quick = run_sweep([Job("random", 0, "quick")], run_method, tempfile.mkdtemp(prefix="random_"), workers=1,
                         progress=False)[0]
m = random_quick["metrics"]
print(f"Random at the quick profile, {m['n_all']} test episodes: Success {m['success_all']:.2f}%  SPL {m['spl_all']:.2f}%  "
      f"| L≥5: Success {m['success_l5']:.2f}%  SPL {m['spl_l5']:.2f}%  (paper: {paper['Random']})")

# %% [markdown]
# Expect our Random near the paper's 8.21%: the task was calibrated so that a uniform random
# walker succeeds on about 7 % of the fixed test episodes (`environment.md`, "Calibration"),
# with about one start in thirteen already seeing its target, as SAVN's random starts allow.
# Levels differ between AI2-THOR and these rooms, so compare the *ordering* and the *gaps*
# between methods, and count a gap only where the seeds' 95 % intervals separate. On the
# reference run every learning method's gap over Random does; among the learners only SPL
# separates ULTRA from the others. Each verdict above states its power: the smallest difference
# its seeds could have told from noise.
#
# ## Figure 3: meta-testing learning curves
#
# The paper's Figure 3 plots the reward averaged over 10 evaluation tasks during meta-testing, and
# claims ULTRA converges in about a third of the baselines' iterations. Each job records that
# curve (`result["curve"]`); `plot_learning_curves` draws the mean and a 95% band across seeds.

# %%
curves = table1 or smoke
plot_learning_curves(curves)

# %% [markdown]
# ## Summary
#
# * Table 1 compares pre-training methods by what a new master achieves on their θ with the same
#   meta-testing budget: Success and SPL, all episodes and L ≥ 5, on fixed test episodes.
# * The numbers to read are the committed reference results (five seeds, mean ± 95% CI); a
#   notebook reruns only the smoke profile, which checks the plumbing, not the claims.
# * On them every learning method is far above Random, and ULTRA is the lowest of the learners
#   (below every baseline on SPL beyond noise): the paper's ordering does not reproduce here, and
#   that is this kit's finding.
# * The claims tested on our numbers (`experiments.report.claims`): the ordering, the relative SPL
#   gain over A3C, the larger gap on L ≥ 5, the faster convergence, the K curve; the fast
#   adaptation is also read as frames to a share of A3C's Success, at two meta-testing budgets.
#
# ## Exercises
#
# **8.1 Relative gain.** Write `relative_gain_percent(ours, base)`: $100\,(\text{ours} -
# \text{base}) / \text{base}$ (base is never 0 here). *Judged on the paper's SPL numbers (the
# "53.34%") and others.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* A relative gain is the difference measured in units of the baseline.
#
# <details><summary>Hint 2: the method</summary>
#
# Divide the gap by the baseline, then scale to percent. Check yourself on the paper: ULTRA's SPL
# 11.47 against A3C's 7.48 is its "53.34%".
#
# <details><summary>Hint 3: the code</summary>
#
# `return 100 * (ours - base) / base`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def relative_gain_percent(ours, base):
    """Returns 100 (ours - base) / base (a float)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_relative_gain_percent

check_relative_gain_percent(relative_gain_percent)

# %% [markdown]
# **8.2 A confidence interval across seeds.** Write `mean_ci95(values)`: the mean of the values and
# the half-width of its 95% confidence interval, $t_{0.975,\,n-1}\, s / \sqrt{n}$ with $s$ the sample
# standard deviation (ddof = 1); for a single value the half-width is `nan`. Use
# `ultra_lite.stats.t975(dof)` for the t quantile. Return `(mean, half_width)`.
# *Judged against `ultra_lite.stats.mean_ci` on 1, 2, 3 and 10 values.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The interval is the mean's standard error times a t quantile; one value has no spread to
# estimate.
#
# <details><summary>Hint 2: the method</summary>
#
# The sample standard deviation divides by n − 1; the standard error is sd / √n; the quantile
# has n − 1 degrees of freedom. With n < 2 the half-width is nan.
#
# <details><summary>Hint 3: the code</summary>
#
# `mean = sum(values) / n`; `sd = math.sqrt(sum((x - mean) ** 2 for x in values) / (n - 1))`;
# `return mean, t975(n - 1) * sd / math.sqrt(n)` (and `(mean, float("nan"))` when `n < 2`).
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def mean_ci95(values):
    """values: a list of floats. Returns (mean, half_width)."""
    from ultra_lite.stats import t975  # noqa: F401

    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_mean_ci95

check_mean_ci95(mean_ci95)

# %% [markdown]
# **8.3 The ordering.** Write `ranking(table, metric)`: the method names of `table` (a dict name →
# list of the four metrics in `METRICS` order, like `paper_rows("table1")`) sorted by `metric`
# (one of `METRICS`), best first. *Judged on the paper's tables and on made-up ones.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Each row holds four numbers; the metric names which one to sort by, and higher is better.
#
# <details><summary>Hint 2: the method</summary>
#
# Find the metric's column in `METRICS`, then sort the names by that column, descending; Python's
# sort is stable, so ties keep the table's order.
#
# <details><summary>Hint 3: the code</summary>
#
# `k = METRICS.index(metric)`, then `return sorted(table, key=lambda name: -table[name][k])`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def ranking(table, metric):
    """table: dict name -> [success_all, spl_all, success_l5, spl_l5]. Returns a list of names."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_ranking

check_ranking(ranking)

# %% [markdown]
# **8.4 Is a gap more than seed noise?** Beside the confidence interval, the usual test between two
# methods' seeds is **Welch's t-test**, which does not assume the two have the same spread. Write
# `welch_t(a, b)` for two lists of per-seed values (at least two each): the statistic
# $t = (\bar a - \bar b) / \sqrt{s_a^2/n_a + s_b^2/n_b}$ ($s^2$ the sample variances, ddof = 1) and its
# Welch–Satterthwaite degrees of freedom
# $\nu = (s_a^2/n_a + s_b^2/n_b)^2 / \big[(s_a^2/n_a)^2/(n_a - 1) + (s_b^2/n_b)^2/(n_b - 1)\big]$. Return
# `(t, dof)`. *Judged on made-up seeds of equal and unequal sizes and spreads; Student's pooled
# variance is told apart.* Then apply it to ULTRA against A3C in the committed results (below): with
# five seeds a side, how large must |t| be for p < 0.05 (`t975(dof)` is the two-sided 5% threshold)?
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* Welch's statistic is the gap of the means over the standard error of that gap, each sample
# keeping its own variance.
#
# <details><summary>Hint 2: the method</summary>
#
# Compute each side's mean and sample variance (ddof = 1), the squared standard error
# se² = s_a²/n_a + s_b²/n_b, then t and ν from the two formulas above.
#
# <details><summary>Hint 3: the code</summary>
#
# `se2 = va / na + vb / nb`; `t = (ma - mb) / math.sqrt(se2)`;
# `dof = se2 ** 2 / ((va / na) ** 2 / (na - 1) + (vb / nb) ** 2 / (nb - 1))`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def welch_t(a, b):
    """a, b: lists of floats (at least two each). Returns (t, dof): Welch's t statistic and its
    Welch–Satterthwaite degrees of freedom."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_welch_t

check_welch_t(welch_t)

# %%
from ultra_lite.experiments.runner import load_results, reference_results_dir  # noqa: E402
from ultra_lite.stats import t975  # noqa: E402

done = (reference_results_dir() / "jobs").is_dir()
per_seed = {}
for r in load_results(reference_results_dir()) if done else []:
    per_seed.setdefault(r["method"], []).append(r["metrics"]["spl_all"])
if check_welch_t(welch_t) and len(per_seed.get("ULTRA", [])) > 1 and len(per_seed.get("A3C (learn from scratch)", [])) > 1:
    t, dof = welch_t(per_seed["ULTRA"], per_seed["A3C (learn from scratch)"])
    print(f"SPL (all), ULTRA against A3C in the committed results: t = {t:+.2f} on {dof:.1f} dof; "
          f"|t| must exceed {t975(max(1, int(dof))):.2f} for p < 0.05 (t975 at the dof rounded down)")
else:
    print("Needs 8.4 solved and committed results with two or more seeds of ULTRA and A3C.")

# %% [markdown]
# **8.5 Design an experiment.** Write `seeds_needed(sd, half_width)`: plan a comparison: with
# results that spread by `sd` across seeds, how many seeds make the 95% interval's half-width at
# most `half_width`? (`t975(dof)` is Student's t quantile; a smaller interval needs more seeds twice
# over: √n and t's tail.) *Judged by a number, at inputs drawn afresh for the grade.*
#
# <details><summary>Hint</summary>
#
# *1, a nudge.* The half-width falls as n grows; try n = 2, 3, … until it is small enough.
#
# <details><summary>Hint 2: the method</summary>
#
# Loop over n from 2 and return the first with t975(n − 1) · sd / √n ≤ half_width.
#
# <details><summary>Hint 3: the code</summary>
#
# `n = 2` / `while t975(n - 1) * sd / math.sqrt(n) > half_width: n += 1` / `return n`.
#
# </details>
# </details>
# </details>

# %% tags=["exercise"]
def seeds_needed(sd, half_width):
    """Seeds whose results spread with standard deviation sd. Returns the fewest seeds n ≥ 2 whose 95% interval half-width t975(n − 1) · sd / √n is at most half_width (an int)."""
    # YOUR CODE HERE
    raise NotImplementedError


# %%
from ultra_lite.exercises import check_seeds_needed

check_seeds_needed(seeds_needed)
