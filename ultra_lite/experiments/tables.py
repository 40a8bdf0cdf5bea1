"""Tables 1 and 2 side by side with the paper's numbers (``data/reference/paper_tables.json``)."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from functools import lru_cache

from ultra_lite.experiments.stats import fmt_ci, mean_ci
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
