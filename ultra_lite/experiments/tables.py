"""Tables 1 and 2 side by side with the paper's numbers (``data/reference/paper_tables.json``), and
Table 2's costs (each row's points below ULTRA over paired seeds) as numbers and as a figure."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path

from ultra_lite.stats import fmt_ci, mean_ci
from ultra_lite.world.scene import DATA_DIR

PAPER_FILE = DATA_DIR / "reference" / "paper_tables.json"
METRICS = ("success_all", "spl_all", "success_l5", "spl_l5")
HEADERS = {"success_all": "Success (All)", "spl_all": "SPL (All)", "success_l5": "Success (L≥5)", "spl_l5": "SPL (L≥5)"}


@lru_cache(maxsize=1)
def paper_tables() -> dict:
    return json.loads(PAPER_FILE.read_text())


def paper_rows(table: str) -> dict[str, list[float]]:
    """The paper's rows of ``table1`` or ``table2``: method name → the four percentages."""
    tabs = paper_tables()
    if table not in ("table1", "table2"):
        raise ValueError(f"table={table!r}: expected 'table1' or 'table2'")
    return tabs[table]


def aggregate(results: Sequence[Mapping]) -> dict[str, dict[str, tuple[float, float, int]]]:
    """Per method, per metric: (mean, 95% CI half width, number of seeds)."""
    by: dict[str, list[Mapping]] = {}
    for r in results:
        by.setdefault(r["method"], []).append(r["metrics"])
    out = {}
    for method, ms in by.items():
        out[method] = {}
        for k in METRICS:
            m, h = mean_ci([x[k] for x in ms])
            out[method][k] = (m, h, len(ms))
    return out


def render_table(table: str, results: Sequence[Mapping]) -> tuple[str, str]:
    """Markdown and CSV of a table: every paper row, ours (mean ± 95% CI) next to the paper's."""
    agg = aggregate(results)
    rows = paper_rows(table)
    md = io.StringIO()
    cols = " | ".join(f"{HEADERS[k]} ours | paper" for k in METRICS)
    md.write(f"| Method | seeds | {cols} |\n")
    md.write("|---|---|" + "---|---|" * len(METRICS) + "\n")
    cs = io.StringIO()
    w = csv.writer(cs)
    w.writerow(["method", "seeds"] + [f"{k}_{s}" for k in METRICS for s in ("mean", "ci95", "paper")])
    for method, paper in rows.items():
        ours = agg.get(method)
        n = ours[METRICS[0]][2] if ours else 0
        cells = []
        csv_cells = []
        for k, p in zip(METRICS, paper):
            if ours:
                m, h, _ = ours[k]
                cells.append(f"{fmt_ci(m, h)} | {p:.2f}")
                csv_cells += [f"{m:.4f}", "" if h != h else f"{h:.4f}", p]
            else:
                cells.append(f"not run | {p:.2f}")
                csv_cells += ["", "", p]
        md.write(f"| {method} | {n} | " + " | ".join(cells) + " |\n")
        w.writerow([method, n] + csv_cells)
    return md.getvalue(), cs.getvalue()


# --------------------------------------------------------------------------- Table 2's costs, as numbers and as a figure


def table2_costs(results: Sequence[dict], paper: dict | None = None) -> dict:
    """``{row: {metric: (mean, half_width, n)}}``: ULTRA's metric minus each Table 2 row's, over
    paired seeds (ULTRA and the row at the same seed), mean and 95% half-width."""
    names = list(paper or paper_rows("table2"))
    by = {}
    for r in results:
        by.setdefault(r["method"], {})[r["seed"]] = r["metrics"]
    out = {}
    for name in names:
        if name == "ULTRA" or name not in by or "ULTRA" not in by:
            continue
        seeds = sorted(set(by[name]) & set(by["ULTRA"]))
        if not seeds:
            continue
        out[name] = {}
        for k in METRICS:
            m, h = mean_ci([by["ULTRA"][s][k] - by[name][s][k] for s in seeds])
            out[name][k] = (float(m), float(h), len(seeds))
    return out


def plot_table2_costs(results_dir: str | Path | None = None, results: Sequence[dict] | None = None):
    """How many points each Table 2 row is below ULTRA, the paper's beside ours (mean and 95%
    interval over paired seeds), drawn from whatever ``results_dir`` (default
    ``data/results/ref2m``) holds — so it redraws when the results change."""
    import numpy as np

    from ultra_lite.experiments.runner import load_results, reference_results_dir
    from ultra_lite.viz.common import NotebookFigure

    if results is None:
        root = Path(results_dir) if results_dir is not None else reference_results_dir()
        results = load_results(root) if (root / "jobs").is_dir() else []
    paper = paper_rows("table2")
    ours = table2_costs(results, paper)
    rows = [n for n in paper if n != "ULTRA"]
    fig = NotebookFigure(figsize=(15, 3.6), dpi=100, layout="constrained")
    axes = fig.subplots(1, len(METRICS), sharey=True)
    y = np.arange(len(rows))
    for ax, k in zip(axes, METRICS):
        i = METRICS.index(k)
        ax.barh(y + 0.2, [paper["ULTRA"][i] - paper[n][i] for n in rows], 0.4, color="tab:gray", label="paper",
                gid="paper_cost")
        means = [ours[n][k][0] if n in ours else np.nan for n in rows]
        errs = [ours[n][k][1] if n in ours and np.isfinite(ours[n][k][1]) else 0.0 for n in rows]
        ax.barh(y - 0.2, means, 0.4, xerr=errs, capsize=3, color="tab:red", label="ultra_lite (95% CI, paired seeds)",
                gid="our_cost")
        ax.axvline(0, color="black", lw=0.8)
        ax.set_title(f"ULTRA − row: {HEADERS[k]}", fontsize=9)
    axes[0].set_yticks(y, rows, fontsize=8)
    axes[0].invert_yaxis()
    axes[0].legend(fontsize=7.5, loc="best")
    n = sorted({v[METRICS[0]][2] for v in ours.values()})
    note = f"{n[-1]} paired seeds" if n else "no committed results yet: the paper's bars only"
    fig.suptitle(f"Table 2: points below ULTRA (positive: removing the part costs), {note}", fontsize=10)
    return fig
