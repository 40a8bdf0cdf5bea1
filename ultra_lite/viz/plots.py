"""Learning curves (the paper's Figure 3, :func:`plot_learning_curves`) and the K sweep
(Figure 5, :func:`plot_k_sweep`), mean and 95% interval across seeds (:mod:`ultra_lite.stats`:
no interval for one seed).
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from ultra_lite.stats import mean_ci, mean_ci_along

from .common import _new_figure
from .loaders import load_jobs, split_k_suffix

# --------------------------------------------------------------------------- Figures 3 and 5

def _method_order(methods: Iterable[str]) -> list[str]:
    ms = list(dict.fromkeys(methods))
    # ULTRA variants last so that they sit on top of the baselines.
    return sorted(ms, key=lambda m: (m.lower().startswith("ultra"), m.lower()))


def _base(job) -> str:
    """The method name without a K suffix (``"ULTRA (K=4)"`` -> ``"ULTRA"``)."""
    return str(job.get("method_base") or split_k_suffix(str(job.get("method", "?")))[0])


def _job_K(job) -> int | None:
    k = job.get("K")
    if k is None:
        k = split_k_suffix(str(job.get("method", "")))[1]
    return None if k is None else int(k)


def _jobs_for_curves(jobs: list[dict], K: int | None) -> dict[str, list[dict]]:
    groups: dict[str, list[dict]] = defaultdict(list)
    for j in jobs:
        c = j.get("curve") or {}
        if c.get("iterations") and c.get("reward"):
            groups[_base(j)].append(j)
    out = {}
    for m, js in groups.items():
        ks = {_job_K(j) for j in js} - {None}
        if K is not None:
            js = [j for j in js if _job_K(j) == K] or [j for j in js if _job_K(j) is None]
        elif any(_job_K(j) is None for j in js):
            js = [j for j in js if _job_K(j) is None]  # the main runs; K-sweep runs are Figure 5's
        elif len(ks) > 1:
            keep = 7 if 7 in ks else Counter(_job_K(j) for j in js).most_common(1)[0][0]
            js = [j for j in js if _job_K(j) == keep]
        if js:
            out[m] = js
    return out


def _align_curves(js: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """Seeds' curves on one iteration grid: shared grid as is, else interpolated onto the union
    of their iterations within the range they all cover."""
    its = [np.asarray(j["curve"]["iterations"], dtype=float) for j in js]
    rs = [np.asarray(j["curve"]["reward"], dtype=float) for j in js]
    its_rs = [(i[: len(r)], r[: len(i)]) for i, r in zip(its, rs)]
    if all(len(i) == len(its_rs[0][0]) and np.allclose(i, its_rs[0][0]) for i, _ in its_rs):
        return its_rs[0][0], np.stack([r for _, r in its_rs])
    lo = max(i.min() for i, _ in its_rs)
    hi = min(i.max() for i, _ in its_rs)
    grid = np.unique(np.concatenate([i for i, _ in its_rs]))
    grid = grid[(grid >= lo) & (grid <= hi)]
    if len(grid) == 0:
        grid = its_rs[0][0]
    return grid, np.stack([np.interp(grid, i, r) for i, r in its_rs])


def plot_learning_curves(run_dir_or_jobs, methods: Sequence[str] | None = None, K: int | None = None,
                         labels: Mapping[str, str] | None = None, smooth: int = 1, ax=None) -> Figure:
    """Meta-testing learning curves (the paper's Figure 3): reward vs iteration, one curve per
    method, the mean across seeds with a 95% confidence band (Student t over seeds).

    ``run_dir_or_jobs``: a runner output directory (``DIR/jobs/*.json``) or a list of job dicts.
    ``methods`` selects and orders the methods; ``labels`` renames them. Methods are grouped by
    name without a K suffix (``"ULTRA (K=4)"`` counts as ``"ULTRA"`` at K=4); for a method also
    run in the K sweep the jobs without a K are drawn, or, if all have one, those at ``K``
    (default 7, else the most common K).
    ``smooth`` > 1 applies a trailing moving average of that many points to each seed first.
    """
    jobs = load_jobs(run_dir_or_jobs) if isinstance(run_dir_or_jobs, (str, Path)) else list(run_dir_or_jobs)
    groups = _jobs_for_curves(jobs, K)
    order = [m for m in (methods or _method_order(groups)) if m in groups]
    if not order:
        raise ValueError("plot_learning_curves: no job has a curve")
    if ax is None:
        fig = _new_figure(6.4, 4.0)
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    cmap = colormaps["tab10"]
    for i, m in enumerate(order):
        x, ys = _align_curves(groups[m])
        if smooth > 1:
            kern = np.ones(smooth)
            ys = np.stack([np.convolve(y, kern, mode="full")[: len(y)] / np.minimum(np.arange(1, len(y) + 1), smooth)
                           for y in ys])
        mean, half, n = mean_ci_along(ys)
        col = cmap(i % 10)
        lab = (labels or {}).get(m, m) + f" (n={n})"
        ax.plot(x, mean, color=col, lw=2.0, label=lab, gid="curve")
        if n > 1:
            ax.fill_between(x, mean - half, mean + half, color=col, alpha=0.18, lw=0, gid="band")
    ax.set_xlabel("meta-testing iteration", fontsize=9)
    ax.set_ylabel("reward (mean over evaluation tasks)", fontsize=9)
    ax.set_title("Learning curves: mean ± 95% CI across seeds", fontsize=10)
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=8)
    ax.legend(fontsize=8, loc="best")
    return fig


def plot_k_sweep(run_dir_or_jobs, methods: Sequence[str] | None = None, percent: bool | None = None,
                 labels: Mapping[str, str] | None = None) -> Figure:
    """Success and SPL vs the number of sub-policies K (the paper's Figure 5), mean ± 95% CI.

    Uses the jobs that record ``K`` (``job["K"]`` or ``config["K"]``); a method is drawn when it
    has at least two K values. Solid lines: all episodes; dashed: episodes with L >= 5.
    Metrics recorded as fractions (all <= 1) are shown as percentages (``percent``, default on
    when the values are fractions or already look like percentages, i.e. <= 100).
    """
    jobs = load_jobs(run_dir_or_jobs) if isinstance(run_dir_or_jobs, (str, Path)) else list(run_dir_or_jobs)
    table: dict[str, dict[int, list[dict]]] = defaultdict(lambda: defaultdict(list))
    for j in jobs:
        k = _job_K(j)
        if k is not None and isinstance(j.get("metrics"), Mapping):
            table[_base(j)][k].append(j["metrics"])
    order = [m for m in (methods or _method_order(table)) if m in table and len(table[m]) >= 2]
    if not order:
        raise ValueError("plot_k_sweep: no method has results at two or more values of K")
    vals = [float(v) for m in order for ms in table[m].values() for mt in ms for v in mt.values()
            if isinstance(v, (int, float))]
    fractions = bool(vals) and max(vals) <= 1.0
    if percent is None:
        percent = fractions or max(vals) <= 100.0
    scale = 100.0 if (percent and fractions) else 1.0
    fig = _new_figure(9.0, 3.8)
    axes = [fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)]
    cmap = colormaps["tab10"]
    panels = (("Success", "success_all", "success_l5"), ("SPL", "spl_all", "spl_l5"))
    for ax, (title, key_all, key_l5) in zip(axes, panels):
        for i, m in enumerate(order):
            ks = sorted(table[m])
            col = cmap(i % 10)
            for key, ls, suffix, mk in ((key_all, "-", "all", "o"), (key_l5, "--", "L≥5", "s")):
                pts = [(k, [mt[key] * scale for mt in table[m][k] if mt.get(key) is not None]) for k in ks]
                pts = [(k, v) for k, v in pts if v]
                if not pts:
                    continue
                x = np.array([k for k, _ in pts], dtype=float)
                stats = [mean_ci(v) for _, v in pts]
                y = np.array([float(s[0]) for s in stats])
                e = np.array([float(s[1]) for s in stats])
                lab = f"{(labels or {}).get(m, m)} — {suffix}" if len(order) > 1 else suffix
                ax.errorbar(x, y, yerr=e, color=col, ls=ls, marker=mk, ms=5, capsize=3, lw=1.6, label=lab,
                            gid=f"ksweep:{key}")
        ax.set_xlabel("number of sub-policies K", fontsize=9)
        ax.set_ylabel(f"{title} (%)" if percent else title, fontsize=9)
        ax.set_title(title, fontsize=10)
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=8)
        ax.legend(fontsize=7)
    fig.suptitle("Number of sub-policies (mean ± 95% CI across seeds)", fontsize=11)
    return fig


def plot_paired_differences(rows, null_label: str = "θ_0",
                            panels: Sequence[tuple[str, str]] = (("success", "test Success"), ("spl", "test SPL")),
                            title: str | None = None) -> Figure:
    """Each row's paired differences from a null (``experiments.targets.paired_rows``: one a seed),
    one panel a metric: the seeds as dots, their mean ± 95% CI as a bar, 0 (level with the null)
    as a line. A row whose interval clears 0 differs from the null beyond noise. Controls (rows
    with ``control`` set) are drawn in another colour below the settings."""
    rows = list(rows)
    if not rows:
        raise ValueError("plot_paired_differences: no rows to draw")
    ordered = [r for r in rows if not r.control] + [r for r in rows if r.control]
    fig = _new_figure(11.0, 0.9 + 0.42 * len(ordered))
    axes = [fig.add_subplot(1, len(panels), i + 1) for i in range(len(panels))]
    y = np.arange(len(ordered))[::-1].astype(float)
    for ax, (key, name) in zip(axes, panels):
        ax.axvline(0.0, color="0.3", lw=1.0, zorder=1)
        for yi, r in zip(y, ordered):
            diffs = [d for d in r.diffs.get(key, []) if d is not None]
            if not diffs:
                continue
            col = "#D55E00" if r.control else "#0072B2"
            m, h = mean_ci(diffs)
            ax.scatter(diffs, np.full(len(diffs), yi), s=12, color=col, alpha=0.45, zorder=2, gid=f"paired:{key}:seeds")
            ax.errorbar([m], [yi], xerr=None if np.isnan(h) else [[h], [h]], fmt="o", color=col, ms=5, capsize=3,
                        lw=1.6, zorder=3, gid=f"paired:{key}")
        ax.set_yticks(y)
        ax.set_yticklabels([r.label for r in ordered] if ax is axes[0] else [], fontsize=7)
        ax.set_xlabel(f"{name} minus {null_label}'s, same seed (points)", fontsize=8)
        ax.grid(axis="x", alpha=0.3)
        ax.tick_params(axis="x", labelsize=8)
        ax.set_ylim(-0.7, len(ordered) - 0.3)
    fig.suptitle(title or f"Against {null_label}: seeds (dots), mean ± 95% CI (bars)", fontsize=10)
    return fig
