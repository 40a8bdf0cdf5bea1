"""What the committed reference run shows, in plain words, for the notebooks that read it.

Notebooks 6–10 and 12 open with a paragraph on what the reference results (``data/results/ref2m``,
:func:`~ultra_lite.experiments.runner.reference_results_dir`) show about their topic and how sure
that is. The paragraph is written here, from the result files, so that every number in it is the
files' and the words follow when the results change::

    from ultra_lite.experiments.findings import reference_findings
    print(reference_findings("table1"))

Topics: ``algorithm1`` (notebook 6), ``transfer`` (7), ``table1`` (8), ``table2`` (9),
``subpolicies`` (10), ``pixels`` (notebook 12: the two "from pixels" rows beside their twins on
the features), ``budget`` (notebook 8: each row against the same θ meta-tested on 15 % of the frames,
:func:`~ultra_lite.experiments.runner.budget_results_dir`) and
``efficiency`` (the paper's fast-adaptation claim: each row's meta-testing frames to reach 50 % and
90 % of A3C's final Success, :func:`~ultra_lite.experiments.report.efficiency_rows`). "Beyond noise"
means what the claim verdicts mean (:func:`~ultra_lite.experiments.report.separated_values`): 95%
intervals across seeds that do not overlap. Table 2's paired differences (the same seed for ULTRA
and the ablation) are shown beside, with their own 95% intervals.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ultra_lite.experiments.report import (
    A3C,
    ULTRA,
    ablation_pairs,
    above_beyond_noise,
    above_random,
    budget_changes,
    budget_lines,
    by_method,
    claims,
    efficiency_lines,
    efficiency_rows,
    efficiency_verdict,
    final_success,
    k_curve_shape,
    k_groups,
    separated,
    separated_values,
)
from ultra_lite.experiments.runner import budget_results_dir, load_results, reference_results_dir
from ultra_lite.experiments.skills import SKILLS_JSON, load_skill_report, skills_sentences
from ultra_lite.experiments.tables import paper_rows
from ultra_lite.records import job_dirs, read_tasks
from ultra_lite.stats import fmt_ci, mean_ci
from ultra_lite.world.scene import DATA_DIR

__all__ = ["TOPICS", "reference_findings", "curriculum_change", "paired_difference", "shown_path"]

ENTROPY_TARGET = 0.8 * math.log(5)
"""The kit's target for a meta-trained θ: mean sub-policy action entropy at most 0.8·ln 5 nats."""
JSD_TARGET = 0.1
"""The kit's target for the mean pairwise Jensen–Shannon divergence between sub-policies."""
WINDOW = 20
"""Tasks at the start and the end of meta-training compared by :func:`curriculum_change`."""


def _success(results: Sequence[dict], name: str) -> list[float]:
    return [r["metrics"]["success_all"] for r in by_method(results).get(name, [])]


def _row(results: Sequence[dict], name: str) -> str:
    xs = _success(results, name)
    return f"{fmt_ci(*mean_ci(xs))} % ({len(xs)} seed{'s' if len(xs) != 1 else ''})" if xs else "not run"


def paired_difference(results: Sequence[dict], a: str, b: str, key: str = "success_all") -> tuple[float, float, int]:
    """Mean and 95% half-width of ``a − b`` on ``key`` over the seeds both ran; and their number."""
    rows = by_method(results)
    xa = {r["seed"]: r["metrics"][key] for r in rows.get(a, [])}
    xb = {r["seed"]: r["metrics"][key] for r in rows.get(b, [])}
    common = sorted(set(xa) & set(xb))
    m, h = mean_ci([xa[s] - xb[s] for s in common])
    return m, h, len(common)


def _meta_logs(root: Path, method_key: str = "ultra") -> list[list[dict]]:
    """Algorithm 1's per-task logs of ``method_key``'s jobs (``records.read_tasks``), by seed."""
    dirs = [d for d in job_dirs(root) if d.name.split("__seed")[0] == method_key]
    return [log for log in map(read_tasks, dirs) if log]


def curriculum_change(log: Sequence[dict], key: str, window: int = WINDOW) -> float:
    """Mean of ``key`` over the last ``window`` tasks minus its mean over the first ``window``."""
    xs = [float(r[key]) for r in log if key in r]
    if len(xs) < 2 * window:
        return float("nan")
    return float(np.mean(xs[-window:]) - np.mean(xs[:window]))


def _change_text(changes: Sequence[float], unit: str) -> str:
    m, h = mean_ci(changes)
    if math.isnan(h):
        return f"{m:+.2f} {unit} (one seed: no interval)"
    sure = "beyond noise" if abs(m) > h else "within noise"
    return f"{m:+.2f} ± {h:.2f} {unit} ({sure})"


def shown_path(path: Path) -> Path:
    """``path`` as the reader of the repository sees it (``data/results/...``), else as given."""
    try:
        return path.resolve().relative_to(DATA_DIR.parent.resolve())
    except ValueError:
        return path


def _header(results: Sequence[dict], root: Path) -> str:
    profiles = ", ".join(sorted({str(r.get("profile", "?")) for r in results}))
    return (f"*Read from `{shown_path(root)}` ({len(results)} jobs, profile {profiles}; mean ± 95% interval across seeds; "
            f"Success in percent on the fixed test episodes).*")


def _algorithm1(results: Sequence[dict], root: Path) -> str:
    logs = _meta_logs(root)
    if not logs:
        return "The reference results hold no ULTRA meta-training log."
    tasks = sorted({len(log) for log in logs})
    dist = [curriculum_change(log, "generator/distance") for log in logs]
    r = [curriculum_change(log, "learner/success_rate") for log in logs]
    ent = [float(log[-1]["theta/mean_entropy"]) for log in logs if "theta/mean_entropy" in log[-1]]
    jsd = [float(log[-1]["theta/pairwise_jsd"]) for log in logs if "theta/pairwise_jsd" in log[-1]]
    text = (f"Each of the {len(logs)} reference ULTRA jobs ran {' or '.join(map(str, tasks))} tasks of Algorithm 1. "
            f"From the first {WINDOW} tasks to the last {WINDOW}, the generator's proposed distance changed by "
            f"{_change_text(dist, 'actions')} and the learner's success rate r by "
            f"{_change_text([100 * x for x in r], 'points')}. ")
    (md, hd), (mr, hr) = mean_ci(dist), mean_ci(r)
    if all(abs(x) <= 0.5 for x in dist if not math.isnan(x)):
        text += "So the curriculum did not grow: the generator kept proposing tasks about as long as at the start. "
    elif md > hd and mr < -hr:
        text += ("The tasks grew longer while the learner succeeded less often: the generator moved ahead of the "
                 "learner rather than with it, the opposite of a curriculum the learner keeps up with. ")
    elif md > hd:
        text += "The tasks grew longer while the learner kept up: a curriculum, as Section 3.3 intends. "
    text += _frontier_text(logs)
    if ent and jsd:
        text += (f"At the last task, the sub-policies' mean action entropy was {fmt_ci(*mean_ci(ent))} nats "
                 f"(target ≤ {ENTROPY_TARGET:.2f}) and their mean pairwise Jensen–Shannon divergence "
                 f"{fmt_ci(*mean_ci(jsd), digits=3)} (target ≥ {JSD_TARGET}), targets met by an untrained θ too "
                 "(notebook 12; the θ_0 rows of `skills.md`), so they say little about what θ learned.")
    return text


FRONTIER_TARGET = 0.30
"""A curriculum at the learner's frontier (Figure 2's claim; ``docs/tuning.md``): at least this
share of a run's tasks with the learner's r in [0.2, 0.8] (``algos.ultra.FRONTIER``) ..."""
ZERO_TARGET = 0.25
"""... at most this share with r = 0, and a proposed distance that rises over the run."""
DRIFT_TARGET = 2.0
"""A Reptile step with a direction: θ's drift from θ_0 at least this many times what a random walk
of the same steps predicts (a random walk gives 1 by construction)."""


def _frontier_text(logs: Sequence[Sequence[dict]]) -> str:
    """Each job's curriculum and Reptile numbers (``algos.ultra.meta_training_stats``) against the
    kit's targets, one value a seed."""
    from ultra_lite.algos.ultra import meta_training_stats

    stats = [meta_training_stats(list(log)) for log in logs]
    n = len(stats)

    def seeds(key, scale=1.0, fmt="{:.0f}"):
        return ", ".join(fmt.format(scale * st[key]) for st in stats)

    front = sum(st["frontier_share"] >= FRONTIER_TARGET for st in stats)
    zero = sum(st["zero_share"] <= ZERO_TARGET for st in stats)
    rising = sum(st["distance_trend"] > 0 for st in stats)
    text = (f"Over each job's tasks (seeds in order), r lay in [0.2, 0.8] on {seeds('frontier_share', 100)} % of them (the kit's target "
            f"≥ {100 * FRONTIER_TARGET:.0f} %: met in {front} of {n}) and r = 0 on {seeds('zero_share', 100)} % (target "
            f"≤ {100 * ZERO_TARGET:.0f} %: met in {zero} of {n}); the proposed distance's trend was "
            f"{seeds('distance_trend', fmt='{:+.2f}')} actions per 100 tasks (positive in {rising} of {n}). ")
    near = [st for st in stats if st.get("near_r_gain") is not None]
    if near:
        pairs = ", ".join(f"{st['near_r_first_half']:.2f} → {st['near_r_second_half']:.2f}" for st in near)
        up = sum(st["near_r_gain"] > 0 for st in near)
        text += (f"On the tasks one action away, r went from the run's first half to its second {pairs} "
                 f"(up in {up} of {len(near)}). ")
    drift = [st for st in stats if "drift_ratio" in st]
    if drift:
        met = sum(st["drift_ratio"] >= DRIFT_TARGET for st in drift)
        ratios = ", ".join(f"{st['drift_ratio']:.2f}" for st in drift)
        text += (f"Reptile moved θ {ratios} times as far from "
                 f"θ_0 as a random walk of the same steps would (target ≥ {DRIFT_TARGET:.0f}: met in {met} of "
                 f"{len(drift)}). ")
    text += ("A θ held at θ_0 meets the frontier and r = 0 targets on some seeds, and one that barely moves has a "
             "drift ratio above 2 (`docs/tuning.md`, \"What a θ that never moves passes\"): those numbers say where "
             "the tasks sit, not that θ learns; the rise of r on the one-action tasks, which the held θ_0 did not "
             "show, is the sign that it does. ")
    return text


def _percent(x: float) -> str:
    """A share in percent to two decimals; a share above 0 that would print as 0.00 prints as "< 0.01"."""
    return "< 0.01" if 0 < x < 0.005 else f"{x:.2f}"


def _transfer(results: Sequence[dict], root: Path) -> str:
    if ULTRA not in by_method(results):
        return "The reference results hold no ULTRA row."
    xs = _success(results, ULTRA)
    per_seed = ", ".join(f"{x:.1f}" for x in xs)
    text = (f"Meta-testing trains a new master over the frozen θ. On the reference run ULTRA reaches {_row(results, ULTRA)} "
            f"(seeds: {per_seed}), A3C trained whole from scratch {_row(results, A3C)}, Random "
            f"{_row(results, 'Random')}. ")
    ok, why = separated(results, ULTRA, A3C, "success_all")
    if A3C in by_method(results):
        word = "below" if np.mean(xs) < np.mean(_success(results, A3C)) else "above"
        text += (f"ULTRA is {word} A3C {'beyond noise' if ok else f'within noise ({why})'}. ")
    text += (f"ULTRA's seeds span {min(xs):.1f}-{max(xs):.1f} %: the θ this notebook loads (seed 0's) is one draw "
             "among them. ")
    fine = "ULTRA, θ fine-tuned at meta-test"
    if fine in by_method(results):
        ok, why = separated(results, fine, ULTRA, "success_all")
        above = np.mean(_success(results, fine)) > np.mean(xs)
        text += (f"Trained on at meta-test instead of frozen (the row beyond the paper \"{fine}\"), the same θ "
                 f"reaches {_row(results, fine)}: {'above' if above else 'below'} frozen ULTRA "
                 f"{'beyond noise' if ok else f'within noise ({why})'}.")
    return text


def _table1(results: Sequence[dict], root: Path) -> str:
    names = [n for n in paper_rows("table1") if n in by_method(results)]
    rows = "; ".join(f"{n} {_row(results, n)}" for n in names)
    verdicts = ", ".join(f"{c.key}: {c.verdict}" for c in claims(results))
    return (f"Table 1: {rows}. Against Random, {above_random(results)} "
            f"The paper's claims: {verdicts} (the verdicts, with each one's power, are printed below).")


def _table2(results: Sequence[dict], root: Path) -> str:
    groups = by_method(results)
    rows = [n for n in paper_rows("table2") if n in groups and n not in (ULTRA, A3C)]
    if not rows or ULTRA not in groups:
        return "Table 2's ablation rows are not in the reference results."
    parts, above, below = [], [], []
    for n in rows:
        m, h, k = paired_difference(results, ULTRA, n)
        parts.append(f"{n} {_row(results, n)} (ULTRA − it on {k} paired seeds: {fmt_ci(m, h)} points)")
        if above_beyond_noise(results, ULTRA, n, "success_all"):
            above.append(n)
        elif above_beyond_noise(results, n, ULTRA, "success_all"):
            below.append(n)
    removals = [n for n in rows if n.startswith("ULTRA -")]
    text = "Table 2: " + "; ".join(parts) + ". "
    text += (f"ULTRA ({_row(results, ULTRA)}) is above {len(above)} and below {len(below)} of these {len(rows)} rows "
             f"beyond noise (95% intervals across seeds apart, the rule of the claim verdicts; the paired "
             f"differences' intervals are wider, with {k} pairs)")
    text += f"; below: {', '.join(below)}." if below else "."
    if removals and all(n in below for n in removals):
        text += (" Every removal of one of ULTRA's parts *raises* its Success here: the opposite of the paper's "
                 "Table 2.")
    a3c_rows = [n for n in rows if n.startswith("A3C")]
    level = [n for n in a3c_rows if not separated(results, n, A3C, "success_all")[0]]
    if a3c_rows and len(level) == len(a3c_rows):
        text += " Pre-training A3C with either generator leaves it level with A3C from scratch (within noise)."
    return text + _pretrain_episodes(results, a3c_rows)


def pretrain_episodes(results: Sequence[dict], name: str) -> list[tuple[float, float]]:
    """Each of ``name``'s seeds' frames per pre-training episode and pre-training success rate
    (percent), from its job's ``pretrain`` summary (seeds without one are left out)."""
    return [(p["frames"] / p["episodes"], 100 * p["success_rate"])
            for p in (r.get("pretrain") or {} for r in by_method(results).get(name, []))
            if p.get("episodes") and "success_rate" in p]


def pretrain_episode_length(results: Sequence[dict], name: str) -> tuple[float, float] | None:
    """:func:`pretrain_episodes` averaged over the seeds; None without such summaries."""
    rows = pretrain_episodes(results, name)
    if not rows:
        return None
    return float(np.mean([f for f, _ in rows])), float(np.mean([s for _, s in rows]))


def _pretrain_episodes(results: Sequence[dict], names: Sequence[str]) -> str:
    found = {n: pretrain_episode_length(results, n) for n in names}
    found = {n: v for n, v in found.items() if v is not None}
    if not found:
        return ""
    text = " Their image-goal pre-training, read from the jobs' summaries: " + "; ".join(
        f"{n} {steps:.2f} frames an episode, {_percent(succ)} % of episodes successful" for n, (steps, succ) in found.items())
    if all(steps < 2 for steps, _ in found.values()):
        text += (". Most pre-training episodes ended at their first step: with targets the untrained policy "
                 "almost never reaches, an immediate Done is the best reply to the step cost (notebook 12's "
                 "Done-collapse arithmetic), so these rows fine-tune a policy that learned to stop")
    return text + "."


def _k_shape(per_k: dict) -> str:
    """Where Success peaks and bottoms over K, each against K = 7's by the kit's noise rule."""
    succ = {k: [m["success_all"] for m in v] for k, v in per_k.items()}
    if 7 not in succ:
        return ""
    by_mean = sorted(succ, key=lambda k: float(np.mean(succ[k])))
    ends = [(what, k) for what, k in (("lowest", by_mean[0]), ("highest", by_mean[-1])) if k != 7]
    if not ends:
        return ""
    parts = []
    for what, k in ends:
        apart, _ = separated_values(succ[k], succ[7])
        parts.append(f"{what} at K = {k} ({'beyond' if apart else 'within'} noise of K = 7)")
    return "Success is " + " and ".join(parts) + ". "


def _subpolicies(results: Sequence[dict], root: Path) -> str:
    per_k = k_groups(results)
    if len(per_k) >= 3:
        text = ("The K sweep (Success by K): "
                + "; ".join(f"K = {k}: {fmt_ci(*mean_ci([m['success_all'] for m in v]))} ({len(v)} seeds)"
                            for k, v in sorted(per_k.items())) + ". ")
        c = {c.key: c for c in claims(results)}["k_curve"]
        why = k_curve_shape(per_k) if c.holds is not None else ""
        text += f"Figure 5's claim: {c.verdict}" + (f" ({why[:1].lower() + why[1:]})" if why else "") + ". "
        text += _k_shape(per_k)
    else:
        text = (f"`{shown_path(root)}` holds no K sweep (Figure 5 needs ULTRA at K = 4, 7 and more), so Figure 5 "
                "cannot be read here. ")
    text += ("Figure 4 below runs seed 0's committed θ: whether its sub-policies are skills a master can compose "
             "is measured there, by a consistency weighted by how far each one moves.")
    if (root / SKILLS_JSON).is_file():
        text += " The skill report (`skills.md`, Figure 4 as numbers): " + skills_sentences(load_skill_report(root))
    return text


def _pixels(results: Sequence[dict], root: Path) -> str:
    pairs = ablation_pairs(results)
    if not pairs:
        return "The perception ablation's rows and their twins on the frozen features are not both in these results."
    parts = []
    for pix, feat in pairs:
        m, h, k = paired_difference(results, feat, pix)
        ok, why = separated(results, feat, pix, "success_all")
        word = "above" if np.mean(_success(results, feat)) > np.mean(_success(results, pix)) else "below"
        parts.append(f"{feat} on the frozen features {_row(results, feat)} against {pix} {_row(results, pix)}: "
                     f"{word} it {'beyond noise' if ok else f'within noise ({why})'} (features − pixels on {k} "
                     f"paired seeds: {fmt_ci(m, h)} points)")
    text = "The perception ablation, every row at the same budget: " + "; ".join(parts) + ". "
    if "Random" in by_method(results):
        clear = [pix for pix, _ in pairs if above_beyond_noise(results, pix, "Random", "success_all")]
        rest = [pix for pix, _ in pairs if pix not in clear]
        text += f"Random: {_row(results, 'Random')}; "
        text += (f"above it beyond noise: {', '.join(clear) if clear else 'no row learnt from pixels'}"
                 + (f"; not beyond noise: {', '.join(rest)}. " if rest else ". "))
    return text + ("Only the perception differs between a row and its twin: the same networks, budget and seeds, "
                   "reading the frozen pretrained features or learning a conv encoder from RGB by reward alone.")


def _budget(results: Sequence[dict], root: Path) -> str:
    low = budget_results_dir()
    other = load_results(low) if (low / "jobs").is_dir() else []
    changes = budget_changes(results, other)
    lines = budget_lines(changes)
    if not lines:
        return f"No trained row of `{shown_path(root)}` is also in the lower-budget results (`{shown_path(low)}`)."
    up = [c.name for c in changes if c.moved == "up"]
    down = [c.name for c in changes if c.moved == "down"]
    text = (f"Each row against itself at the lower budget (`{shown_path(low)}`):\n\n"
            + "\n".join(f"- {line}" for line in lines) + "\n\n"
            f"Beyond noise, {len(up)} of {len(lines)} rows rose with the budget{' (' + ', '.join(up) + ')' if up else ''} "
            f"and {len(down)} fell{' (' + ', '.join(down) + ')' if down else ''}. ")
    groups = by_method(results)
    if A3C in groups and "Random" in groups:
        ok = above_beyond_noise(results, A3C, "Random", "success_all")
        text += (f"At this budget A3C {_row(results, A3C)} is {'above' if ok else 'not above'} Random "
                 f"{_row(results, 'Random')} beyond noise.")
    return text


def _efficiency(results: Sequence[dict], root: Path) -> str:
    rows = efficiency_rows(results)
    if not rows:
        return "These results hold no validation curve of A3C (learn from scratch): no row's frames can be set beside its."
    target, n = final_success(results)
    faster = {level: [r.name for r in rs[1:] if efficiency_verdict(r, rs[0])[0] == "fewer"] for level, rs in rows.items()}
    slower = {level: [r.name for r in rs[1:] if efficiency_verdict(r, rs[0])[0] == "more"] for level, rs in rows.items()}
    text = (f"The paper's fast adaptation, measured on Success: A3C's final Success is {target:.2f} % (the mean of its "
            f"{n} seeds' last validation). ")
    names = [ULTRA] if ULTRA in by_method(results) else []
    lines = efficiency_lines(results, names)
    if lines:
        text += " ".join(lines) + " "
    for level in rows:
        text += (f"At {100 * level:.0f} %: {len(faster[level])} of {len(rows[level]) - 1} other rows reach it in fewer "
                 f"frames than A3C beyond noise{' (' + ', '.join(faster[level]) + ')' if faster[level] else ''}, "
                 f"{len(slower[level])} in more. ")
    return text + "Frames are counted at the validations, so a row is known to within the validation step."


TOPICS: dict[str, Callable[[Sequence[dict], Path], str]] = {
    "algorithm1": _algorithm1, "transfer": _transfer, "table1": _table1, "table2": _table2,
    "subpolicies": _subpolicies, "pixels": _pixels, "budget": _budget, "efficiency": _efficiency,
}


def reference_findings(topic: str, results_dir: Path | str | None = None) -> str:
    """A short markdown paragraph: what the reference results show about ``topic`` (module docstring)."""
    if topic not in TOPICS:
        raise ValueError(f"topic {topic!r} is not known; valid topics: {', '.join(TOPICS)}")
    root = Path(results_dir) if results_dir is not None else reference_results_dir()
    results = load_results(root) if (root / "jobs").is_dir() else []
    if not results:
        how = f"ultra-lite reproduce {'pixels --profile ref2m --seeds 0,1,2' if topic == 'pixels' else 'all --profile ref2m'}"
        return f"*No committed results in `{root}`: run `{how}` to make them.*"
    return _header(results, root) + "\n\n" + TOPICS[topic](results, root)
