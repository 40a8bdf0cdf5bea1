"""Algorithm 1's settings against the kit's targets for it, one line a job and one a setting.

The kit asks these things of ULTRA's meta-training (``docs/design.md``, "What makes Algorithm 1
ask for skills"; the thresholds are :data:`SKILL_TARGET` and ``experiments.findings``' ``FRONTIER_TARGET``,
``ZERO_TARGET``, ``DRIFT_TARGET``, and :data:`OTHER_POSITION_TARGET`):

- **skills**: the meta-trained θ has at least two movers and a left and a right turner by the
  skill report (``skills.json``, ``ultra-lite skills``);
- **curriculum**: at least 30 % of a run's tasks with the learner's r in [0.2, 0.8], at most 25 %
  with r = 0, and a proposed distance that rises over the run (``algos.ultra.meta_training_stats``
  of the job's ``meta_train.jsonl``: ``frontier_share``, ``zero_share``, ``distance_trend`` > 0);
- **tasks that ask to move**: at least 80 % of the targets at another position than the start;
- **drift**: Reptile moves θ at least twice as far from θ_0 as a random walk of the same steps;
- **transfer**: the frozen θ not below the hand-written skills beyond noise at meta-test.

Each target is set beside its null, as the kit's standards ask: the untrained θ_0 of the same seed
(its skill counts, from the same ``skills.json``, and its test Success, from a results directory
of the same meta-testing over θ_0, ``data/results/ref2m_theta0``). An untrained θ_0 meets the
skill target on some seeds, so a θ that meets it is evidence of learning only where θ_0 did not;
the curriculum's shares are met by a θ held at θ_0 on some seeds too (``docs/tuning.md``, "What a
θ that never moves passes"), the one-action tasks' gain in r (``near_r_gain``) is what tells them
apart, and it is printed beside them.

    ultra-lite targets data/results/ref2m data/results/ref2m_collision ...
    ultra-lite targets DIR ... --readme README.md --section targets [--check]
    ultra-lite targets DIR ... --null THETA0_DIR --plot FILE.png [--control DIR]

:func:`settings_rows` reads the files, :func:`targets_markdown` writes the two tables,
:func:`paired_rows` gives each setting's (and each control's) seed-by-seed differences from the
null, which ``viz.plots.plot_paired_differences`` draws.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ultra_lite.experiments.findings import DRIFT_TARGET, FRONTIER_TARGET, ZERO_TARGET, shown_path
from ultra_lite.experiments.report import adopted_overrides, detectable_difference, separated_values
from ultra_lite.experiments.runner import load_results
from ultra_lite.experiments.skills import SKILLS_JSON, load_skill_report
from ultra_lite.records import job_dir, read_tasks
from ultra_lite.stats import fmt_ci, mean_ci

__all__ = ["ALGORITHM1_ROWS", "SKILL_TARGET", "OTHER_POSITION_TARGET", "JobTargets", "Setting", "settings_rows",
           "targets_markdown", "skills_met", "curriculum_met", "judged", "Paired", "paired_rows", "control_metrics"]

ALGORITHM1_ROWS = ("ultra_first", "ultra")
"""The rows whose θ Algorithm 1 meta-trains at K = 7 on the frozen features, in the order shown:
"ULTRA (Algorithm 1 as first written)" and "ULTRA"."""
SKILL_TARGET = {"mover": 2, "left_turner": 1, "right_turner": 1}
"""The least count of each skill class (``algos.skills``) a meta-trained θ must have: the paper's
Figure 4, "goes straight, turns right, turns left"."""
OTHER_POSITION_TARGET = 0.80
"""The least share of meta-training targets at another position than the start."""
MIN_TASKS = 30
"""Fewer tasks than this in a job's log (the θ_0 null runs one) give no curriculum to judge."""
HANDWRITTEN = "handwritten"
"""The row key of "Hand-written skills (frozen)", the ceiling of the frozen-option design."""


def judged(stats: dict | None) -> dict | None:
    """``stats`` (``meta_training_stats``) when its log is long enough to judge (:data:`MIN_TASKS`), else None."""
    return stats if stats and stats["tasks"] >= MIN_TASKS else None


def skills_met(counts: dict | None) -> bool | None:
    """Whether skill counts (``skills.json``'s ``counts``) meet :data:`SKILL_TARGET`; None: none."""
    if not counts:
        return None
    return all(counts.get(k, 0) >= n for k, n in SKILL_TARGET.items())


def curriculum_met(stats: dict | None) -> bool | None:
    """Whether ``meta_training_stats`` meet the curriculum targets (frontier share, r = 0 share,
    a rising distance); None where the log is too short to judge (:data:`MIN_TASKS`)."""
    stats = judged(stats)
    if stats is None:
        return None
    return (stats["frontier_share"] >= FRONTIER_TARGET and stats["zero_share"] <= ZERO_TARGET
            and stats["distance_trend"] > 0)


@dataclass
class JobTargets:
    """One Algorithm 1 job's figures against the targets."""

    seed: int
    success: float
    """Test Success (All), percent."""
    counts: dict | None
    """The meta-trained θ's skill counts (None: no skill report entry)."""
    counts_theta_0: dict | None
    """Its untrained θ_0's."""
    stats: dict | None
    """``algos.ultra.meta_training_stats`` of its log (None: no log)."""
    null_success: float | None = None
    """Test Success of the same seed's meta-testing over θ_0 (None: no null results)."""
    spl: float | None = None
    """Test SPL (All), percent."""
    null_spl: float | None = None
    """The same seed's SPL over θ_0."""

    @property
    def skills(self) -> bool | None:
        return skills_met(self.counts)

    @property
    def skills_theta_0(self) -> bool | None:
        return skills_met(self.counts_theta_0)

    @property
    def curriculum(self) -> bool | None:
        return curriculum_met(self.stats)

    @property
    def elsewhere(self) -> bool | None:
        stats = judged(self.stats)
        return None if stats is None else stats["other_position_share"] >= OTHER_POSITION_TARGET


@dataclass
class Setting:
    """One row key of one results directory: its jobs and what it was run with."""

    directory: Path
    key: str
    name: str
    overrides: dict
    jobs: list[JobTargets] = field(default_factory=list)
    is_null: bool = False
    """Whether this is the θ_0 null itself (the directory passed as ``null``)."""
    adopted: bool = False
    """Whether the overrides are today's defaults (``report.adopted_overrides``, every job):
    settings adopted after the jobs ran, so that the row is today's method."""

    @property
    def label(self) -> str:
        text = self.name
        if self.overrides:
            text += ", " + ", ".join(f"{k.split('.', 1)[-1]}={v}" for k, v in self.overrides.items())
            text += " (today's defaults)" if self.adopted else ""
        return f"θ_0, the null ({text})" if self.is_null else text


def _skill_entries(directory: Path) -> dict[str, dict]:
    if not (directory / SKILLS_JSON).is_file():
        return {}
    return {e["job"]: e for e in load_skill_report(directory)["jobs"]}


def _counts(entry: dict | None, which: str) -> dict | None:
    part = (entry or {}).get(which)
    return part.get("counts") if isinstance(part, dict) else None


def settings_rows(directories: Sequence[Path], null: Path | None = None,
                  keys: Sequence[str] = ALGORITHM1_ROWS) -> list[Setting]:
    """The Algorithm 1 rows (``keys``) of each results directory, one :class:`Setting` a (directory,
    key) with jobs, each job with its skill counts, meta-training stats and test Success, and the
    same seed's Success in ``null`` (the meta-testing over θ_0, its row "ULTRA") where given."""
    from ultra_lite.algos.ultra import meta_training_stats

    null_metrics = {}
    if null is not None:
        null_metrics = {r["seed"]: r["metrics"] for r in load_results(Path(null)) if r["method_key"] == "ultra"}
        if not null_metrics:
            raise ValueError(f"{null}: no finished ULTRA job to be the θ_0 null (expected {null}/jobs/ultra__seed*.json)")
    out = []
    for directory in map(Path, directories):
        results = load_results(directory)
        if not results:
            raise ValueError(f"{directory}: no finished jobs (expected {directory}/jobs/*.json)")
        skills = _skill_entries(directory)
        if not any(r["method_key"] in keys for r in results):
            raise ValueError(f"no job of the rows {', '.join(keys)} in {directory} (its rows: "
                             f"{', '.join(sorted({r['method_key'] for r in results}))})")
        for key in keys:
            rows = sorted((r for r in results if r["method_key"] == key), key=lambda r: r["seed"])
            if not rows:
                continue
            setting = Setting(directory, key, rows[0]["method"], dict(rows[0].get("overrides") or {}),
                              is_null=null is not None and directory.resolve() == Path(null).resolve(),
                              adopted=all(map(adopted_overrides, rows)))
            for r in rows:
                log = read_tasks(job_dir(directory, key, r["seed"]))
                entry = skills.get(f"{key}__seed{r['seed']}")
                setting.jobs.append(JobTargets(
                    seed=r["seed"], success=float(r["metrics"]["success_all"]),
                    counts=_counts(entry, "theta"), counts_theta_0=_counts(entry, "theta_0"),
                    stats=meta_training_stats(list(log)) if log else None,
                    null_success=null_metrics.get(r["seed"], {}).get("success_all"),
                    spl=r["metrics"].get("spl_all"), null_spl=null_metrics.get(r["seed"], {}).get("spl_all")))
            out.append(setting)
    if not out:
        raise ValueError("no results directory given")
    return out


def _mark(ok: bool | None) -> str:
    return "–" if ok is None else ("yes" if ok else "no")


def _skill_text(counts: dict | None) -> str:
    return "–" if not counts else f"{counts['mover']}, {counts['left_turner']}, {counts['right_turner']}"


def _met(jobs: Sequence[JobTargets], attr: str) -> str:
    marks = [getattr(j, attr) for j in jobs]
    judged = [m for m in marks if m is not None]
    return "–" if not judged else f"{sum(judged)} of {len(judged)}"


def _both(jobs: Sequence[JobTargets]) -> str:
    judged = [j for j in jobs if j.skills is not None and j.curriculum is not None]
    return "–" if not judged else f"{sum(j.skills and j.curriculum for j in judged)} of {len(judged)}"


def _null_text(setting: Setting, ours: str = "success", theirs: str = "null_success") -> str:
    """The paired difference of ``ours`` (a :class:`JobTargets` field) against the null's, over
    the seeds with both, with the seeds it is higher on."""
    if setting.is_null:
        return "(the null)"
    pairs = [(getattr(j, ours), getattr(j, theirs)) for j in setting.jobs]
    diffs = [a - b for a, b in pairs if a is not None and b is not None]
    if not diffs:
        return "–"
    m, h = mean_ci(diffs)
    higher = f"higher on {sum(d > 0 for d in diffs)} of {len(diffs)}"
    if math.isnan(h):
        return f"{m:+.2f} (one seed)"
    return f"{m:+.2f} ± {h:.2f} ({'beyond' if abs(m) > h else 'within'} noise; {higher})"


def _ceiling_text(jobs: Sequence[JobTargets], ceiling: Sequence[float]) -> str:
    xs = [j.success for j in jobs]
    if not ceiling:
        return "–"
    ok, _ = separated_values(xs, ceiling)
    word = "above" if np.mean(xs) > np.mean(ceiling) else "below"
    d = detectable_difference(xs, ceiling)
    power = "" if math.isnan(d) else f"; power {d:.2f}"
    return f"{word}, {'beyond' if ok else 'within'} noise{power}"


def targets_markdown(settings: Sequence[Setting], ceiling: Path | None = None) -> str:
    """The summary table (one line a setting) and the job table (one line a job) of ``settings``;
    ``ceiling``: the results directory whose "Hand-written skills (frozen)" row the transfer
    target compares with."""
    hand = []
    if ceiling is not None:
        hand = [r["metrics"]["success_all"] for r in load_results(Path(ceiling)) if r["method_key"] == HANDWRITTEN]
        if not hand:
            raise ValueError(f"{ceiling}: no finished job of the row {HANDWRITTEN!r} to compare with")
    hand_text = (f"Hand-written skills (frozen): {fmt_ci(*mean_ci(hand))} % in `{shown_path(Path(ceiling))}`" if hand
                 else "no hand-written row given")
    lines = [
        f"Targets: **skills**, at least {SKILL_TARGET['mover']} movers and a left and a right turner in the "
        "meta-trained θ (`skills.json`; θ_0's beside it, the null: an untrained θ meets it on some seeds); "
        f"**curriculum**, r in [0.2, 0.8] on at least {100 * FRONTIER_TARGET:.0f} % of the tasks, r = 0 on at most "
        f"{100 * ZERO_TARGET:.0f} %, and the proposed distance rising (its least-squares trend over the run above 0); "
        f"**elsewhere**, at least {100 * OTHER_POSITION_TARGET:.0f} % of the targets at another position than the "
        f"start; **drift**, θ at least {DRIFT_TARGET:.0f} times as far from θ_0 as a random walk of the same steps; "
        f"**transfer**, test Success not below the hand-written skills beyond noise ({hand_text}). \"Against θ_0\": "
        "the paired difference of test Success (and of SPL) from the same meta-testing over the same seed's "
        "untrained θ_0, and the seeds on which it is higher. A setting is named by the `--set` overrides its jobs "
        "ran with, over the defaults of the code that ran them (each job's `provenance`).",
        "",
        "| setting | results | seeds | skills met (θ_0's) | curriculum met | both | elsewhere met | drift met | "
        "test Success | against θ_0 | SPL against θ_0 | against the hand-written skills |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in settings:
        drift = [st["drift_ratio"] >= DRIFT_TARGET for st in (judged(j.stats) for j in s.jobs)
                 if st and "drift_ratio" in st]
        lines.append(
            f"| {s.label} | `{shown_path(s.directory)}` | {len(s.jobs)} | {_met(s.jobs, 'skills')} "
            f"({_met(s.jobs, 'skills_theta_0')}) | {_met(s.jobs, 'curriculum')} | {_both(s.jobs)} | "
            f"{_met(s.jobs, 'elsewhere')} | {f'{sum(drift)} of {len(drift)}' if drift else '–'} | "
            f"{fmt_ci(*mean_ci([j.success for j in s.jobs]))} | {_null_text(s)} | {_null_text(s, 'spl', 'null_spl')} | "
            f"{_ceiling_text(s.jobs, hand)} |")
    lines += [
        "",
        "Job by job (movers, left, right turners of θ and of its θ_0; the curriculum's figures; the one-action "
        "tasks' r from the run's first half to its second, the sign that θ learns, which a θ held at θ_0 does not "
        "show):",
        "",
        "| setting | seed | θ's skills | θ_0's | r in [0.2, 0.8] | r = 0 | distance trend (actions / 100 tasks) "
        "| curriculum | elsewhere | one-action r | drift / random walk | test Success | θ_0's |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in settings:
        for j in s.jobs:
            st = judged(j.stats)
            near = ("–" if st is None or st.get("near_r_gain") is None
                    else f"{st['near_r_first_half']:.2f} → {st['near_r_second_half']:.2f}")
            lines.append(
                f"| {s.label} | {j.seed} | {_skill_text(j.counts)} ({_mark(j.skills)}) | "
                f"{_skill_text(j.counts_theta_0)} ({_mark(j.skills_theta_0)}) | "
                + (f"{100 * st['frontier_share']:.1f} % | {100 * st['zero_share']:.1f} % | {st['distance_trend']:+.2f} | "
                   f"{_mark(j.curriculum)} | {100 * st['other_position_share']:.1f} % | {near} | "
                   f"{st['drift_ratio']:.2f} | " if st else f"– ({j.stats['tasks'] if j.stats else 0} tasks) | – | – | – | – | – | – | ")
                + f"{j.success:.1f} | {'–' if j.null_success is None else f'{j.null_success:.1f}'} |")
    return "\n".join(lines) + "\n"


PAIRED_METRICS = (("success", "success_all"), ("spl", "spl_all"))
"""The metrics :func:`paired_rows` pairs: a :class:`JobTargets` field (its null's is ``null_`` +
the name) and the results' metric key."""


@dataclass
class Paired:
    """One setting's (or control's) paired differences from the null, seed by seed, in points."""

    label: str
    seeds: list[int]
    diffs: dict[str, list[float]]
    """``"success"`` and ``"spl"``: this row's value minus the null's, one per seed of ``seeds``."""
    control: bool = False
    """A control (a frozen θ that was not meta-trained), not a setting of Algorithm 1."""


def control_metrics(directory: Path) -> tuple[str, dict[int, dict]]:
    """A control's label and test metrics by seed: the ``seed*/result.json`` files of a frozen-θ
    run (``scripts/tuning/frozen_learned_skills.py``: the sub-policies another row learned, frozen
    under a fresh master and meta-tested as ULTRA's θ is)."""
    directory = Path(directory)
    files = sorted(directory.glob("seed*/result.json"))
    if not files:
        raise ValueError(f"--control {directory}: no seed*/result.json (a run of "
                         "scripts/tuning/frozen_learned_skills.py)")
    metrics, sources = {}, set()
    for f in files:
        try:
            r = json.loads(f.read_text())
            metrics[int(r["seed"])] = r["metrics"]
            sources.add(str(r.get("theta_from", directory.name)))
        except (ValueError, KeyError, TypeError) as e:
            raise ValueError(f"--control {f}: not a frozen-θ result ({type(e).__name__}: {e})") from None
    from ultra_lite.experiments.registry import METHODS

    keys = sorted(src.replace(" (meta-tested)", "") for src in sources)
    names = ", ".join(METHODS[k].name if k in METHODS else k for k in keys)
    return f"θ of {names}, frozen (a control)", metrics


def paired_rows(settings: Sequence[Setting], null: Path, controls: Sequence[Path] = ()) -> list[Paired]:
    """Each trained setting's test Success and SPL minus the same seed's over θ_0 (the null's
    figures its jobs carry: ``settings_rows(..., null=null)``), then each control's minus the
    same seed's in ``null``. The null itself is left out; a seed the null lacks is skipped."""
    out = []
    for s in settings:
        if s.is_null:
            continue
        jobs = [j for j in s.jobs if j.null_success is not None]
        out.append(Paired(s.label, [j.seed for j in jobs], {
            name: [float(getattr(j, name)) - float(getattr(j, "null_" + name)) for j in jobs]
            for name, _ in PAIRED_METRICS}))
    if controls:
        null_metrics = {r["seed"]: r["metrics"] for r in load_results(Path(null)) if r["method_key"] == "ultra"}
        if not null_metrics:
            raise ValueError(f"{null}: no finished ULTRA job to be the θ_0 null (expected {null}/jobs/ultra__seed*.json)")
        for directory in controls:
            label, metrics = control_metrics(directory)
            seeds = sorted(k for k in metrics if k in null_metrics)
            out.append(Paired(label, seeds, {
                name: [float(metrics[k][key]) - float(null_metrics[k][key]) for k in seeds]
                for name, key in PAIRED_METRICS}, control=True))
    return out
