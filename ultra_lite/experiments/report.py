"""Outputs of a reproduction (tables, figures, summary) and the README's Results section.

Every number written here is computed from the result files (``DIR/jobs/*.json``); the claims
are tests on those numbers, stated plainly whether they hold or not:

==================  ===========================================================================
claim               test on our numbers (means across seeds)
==================  ===========================================================================
``ordering``        Table 1's methods sorted by SPL (All) and by Success (All) in the paper's
                    order (ULTRA > Curiosity > A3C > DIAYN > Random), and ULTRA first on all
                    four metrics
``spl_gain``        ULTRA's relative SPL (All) gain over A3C (learn from scratch) is positive
                    (the paper: +53%); the size is reported beside the paper's
``long_horizon``    that relative gain, in Success and in SPL, is larger on L ≥ 5 than on All
``convergence``     iterations until a curve first reaches 90% of its rise (start to the mean of
                    its last three points), ULTRA against the median of the pre-trained and
                    from-scratch baselines: at most half (the paper: about a third), with ULTRA's
                    final reward at least theirs
``k_curve``         Success and SPL rise from K = 4 to K = 7, and K = 7 has the best SPL of
                    K = 4..10 (the paper: flat success and falling SPL beyond 7)
==================  ===========================================================================

Beside the claims, the **sample efficiency** of each row (the paper's fast adaptation, on Success
rather than on the reward curve): the meta-testing frames each seed needs to reach 50 % and 90 %
of A3C's final Success (the mean of A3C's seeds' last validation), read at the validations of its
meta-testing (``transfer.validation``), with the seeds that reached it, the ratio to A3C's frames,
whether it needs fewer frames beyond noise, and the comparison's power (:func:`efficiency_rows`,
:func:`efficiency_verdict`). A seed that never reaches the threshold is censored, never dropped:
it counts at its budget, and "fewer" is only said when every seed of the row reached it.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import statistics
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ultra_lite.experiments.registry import BEYOND_PAPER, METHODS, PIXEL_ROWS, TABLES
from ultra_lite.experiments.runner import load_results, load_sweeps
from ultra_lite.experiments.tables import HEADERS, METRICS, aggregate, paper_rows, render_table
from ultra_lite.provenance import atomic_write_text
from ultra_lite.stats import censored_values, fmt_ci, mean_ci

START, END = "<!-- results:start -->", "<!-- results:end -->"
FIG3, FIG5 = "fig3_learning_curves.png", "fig5_k_sweep.png"
NOTES = "notes.md"
"""Optional, hand-written: what was tried where a claim does not hold (shown after the claims)."""
TABLE1_ORDER = ("ULTRA", "Curiosity", "A3C (learn from scratch)", "DIAYN", "Random")
"""Table 1's rows, best first, in the paper (the same order by Success and by SPL)."""
ULTRA, A3C = "ULTRA", "A3C (learn from scratch)"
CONVERGENCE_BASELINES = ("A3C (learn from scratch)", "DIAYN", "Curiosity")
PAPER_SPL_GAIN = 100.0 * (11.47 - 7.48) / 7.48


@dataclass
class Claim:
    key: str
    paper: str
    holds: bool | None
    """None: not measurable from these results (rows missing, no curve, ...)."""
    text: str
    established: bool = True
    """False when the numbers point the paper's way but cannot tell it from noise (one seed, or
    overlapping 95% confidence intervals): the verdict is then "not established"."""
    power: str = ""
    """The claim's statistical power: the smallest difference its comparison could have told from
    noise with these seeds (:func:`detectable_difference`); empty when nothing was compared."""

    @property
    def verdict(self) -> str:
        if self.holds and not self.established:
            return "not established (the direction agrees, but within noise)"
        return {True: "holds", False: "does not hold", None: "not measured"}[self.holds]


# --------------------------------------------------------------------------- numbers


def by_method(results: Sequence[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in results:
        out.setdefault(r["method"], []).append(r)
    return out


def means(results: Sequence[dict]) -> dict[str, dict[str, float]]:
    """Method name -> metric -> mean across seeds."""
    return {m: {k: mean_ci([r["metrics"][k] for r in rs])[0] for k in METRICS} for m, rs in by_method(results).items()}


def relative_gain(ours: float, base: float) -> float:
    """100 (ours − base) / base; ±inf when base is 0 and ours is not, NaN when both are."""
    if base == 0:
        return float("nan") if ours == 0 else math.copysign(float("inf"), ours)
    return 100.0 * (ours - base) / base


def fmt_gain(g: float) -> str:
    return "undefined (both 0)" if math.isnan(g) else f"{g:+.0f}%"


def mean_curve(runs: Sequence[dict]) -> tuple[np.ndarray, np.ndarray] | None:
    """Seeds' curves averaged on their common iterations (None without curves)."""
    curves = [r.get("curve") or {} for r in runs]
    curves = [c for c in curves if c.get("iterations") and c.get("reward")]
    if not curves:
        return None
    common = sorted(set.intersection(*[set(c["iterations"]) for c in curves]))
    if not common:
        return None
    ys = [[dict(zip(c["iterations"], c["reward"]))[i] for i in common] for c in curves]
    return np.asarray(common, dtype=float), np.mean(ys, axis=0)


def convergence_iteration(iterations: np.ndarray, reward: np.ndarray, frac: float = 0.9) -> float | None:
    """First iteration where the curve reaches ``frac`` of its rise (start to the mean of its last
    three points); None when it does not rise."""
    final = float(np.mean(reward[-3:]))
    rise = final - float(reward[0])
    if rise <= 0:
        return None
    hit = np.flatnonzero(reward >= reward[0] + frac * rise)
    return float(iterations[hit[0]])


# --------------------------------------------------------------------------- claims


def claim_ordering(m: dict) -> Claim:
    paper = "ULTRA > Curiosity > A3C > DIAYN > Random on Success and SPL (Table 1)"
    rows = [r for r in TABLE1_ORDER if r in m]
    if len(rows) < len(TABLE1_ORDER):
        missing = [r for r in TABLE1_ORDER if r not in m]
        return Claim("ordering", paper, None, f"Table 1 is incomplete here (missing: {', '.join(missing)}).")
    texts, ok = [], True
    for key, label in (("spl_all", "SPL (All)"), ("success_all", "Success (All)")):
        order = sorted(rows, key=lambda r: -m[r][key])
        same = all(m[a][key] > m[b][key] for a, b in zip(TABLE1_ORDER, TABLE1_ORDER[1:]))  # strictly, ties fail
        ok &= same
        chain = f"{order[0]} {m[order[0]][key]:.2f}"
        for a, b in zip(order, order[1:]):
            chain += f" {'>' if m[a][key] > m[b][key] else '='} {b} {m[b][key]:.2f}"
        texts.append(f"by {label}: {chain}" + (" (the paper's order)" if same else " (not the paper's order)"))
    best = all(m[ULTRA][k] > max(m[r][k] for r in rows if r != ULTRA) for k in METRICS)
    texts.append("ULTRA is first on all four metrics" if best else "ULTRA is not first on all four metrics")
    return Claim("ordering", paper, ok and best, "; ".join(texts) + ".")


def claim_spl_gain(m: dict) -> Claim:
    paper = f"ULTRA's SPL (All) is {PAPER_SPL_GAIN:.0f}% higher than A3C's (11.47 vs 7.48)"
    if ULTRA not in m or A3C not in m:
        return Claim("spl_gain", paper, None, "ULTRA or A3C (learn from scratch) was not run.")
    u, a = m[ULTRA]["spl_all"], m[A3C]["spl_all"]
    g = relative_gain(u, a)
    if math.isnan(g):
        return Claim("spl_gain", paper, False, f"both SPLs are 0 ({u:.2f} vs {a:.2f}): no gain.")
    word = "higher" if g > 0 else "lower"
    return Claim("spl_gain", paper, g > 0,
                 f"ULTRA's SPL (All) is {abs(g):.0f}% {word} than A3C's ({u:.2f} vs {a:.2f}; the paper: "
                 f"+{PAPER_SPL_GAIN:.0f}%).")


def claim_long_horizon(m: dict) -> Claim:
    paper = "the gap over A3C is larger on L≥5 (Success 20.57 vs 9.43) than on All (27.74 vs 19.20)"
    if ULTRA not in m or A3C not in m:
        return Claim("long_horizon", paper, None, "ULTRA or A3C (learn from scratch) was not run.")
    parts, ok = [], True
    for label, k_all, k_l5 in (("Success", "success_all", "success_l5"), ("SPL", "spl_all", "spl_l5")):
        g_all = relative_gain(m[ULTRA][k_all], m[A3C][k_all])
        g_l5 = relative_gain(m[ULTRA][k_l5], m[A3C][k_l5])
        larger = not math.isnan(g_l5) and (math.isnan(g_all) or g_l5 > g_all) and g_l5 > 0
        ok &= larger
        parts.append(f"{label}: {fmt_gain(g_l5)} on L≥5 vs {fmt_gain(g_all)} on All")
    return Claim("long_horizon", paper, ok, "ULTRA's relative gain over A3C, " + "; ".join(parts)
                 + (" — larger on L≥5." if ok else " — not larger on L≥5 in both."))


def claim_convergence(results: Sequence[dict]) -> Claim:
    paper = "ULTRA converges in about a third of the baselines' iterations (Figure 3)"
    groups = by_method(results)
    if ULTRA not in groups:
        return Claim("convergence", paper, None, "ULTRA was not run.")
    cu = mean_curve(groups[ULTRA])
    bases = {b: mean_curve(groups[b]) for b in CONVERGENCE_BASELINES if b in groups}
    bases = {b: c for b, c in bases.items() if c is not None}
    if cu is None or not bases:
        return Claim("convergence", paper, None, "no learning curves for ULTRA and the baselines.")
    t_u = convergence_iteration(*cu)
    t_b = {b: convergence_iteration(*c) for b, c in bases.items()}
    desc = ", ".join(f"{b} {'—' if t is None else f'{t:.0f}'}" for b, t in t_b.items())
    if t_u is None:
        return Claim("convergence", paper, False, f"ULTRA's meta-testing reward does not rise (baselines: {desc}).")
    known = [t for t in t_b.values() if t is not None]
    if not known:
        return Claim("convergence", paper, None, f"ULTRA reaches 90% of its rise at iteration {t_u:.0f}; no "
                     f"baseline's curve rises, so there is nothing to compare with.")
    ratio = t_u / statistics.median(known)
    final_u = float(np.mean(cu[1][-3:]))
    final_b = max(float(np.mean(c[1][-3:])) for c in bases.values())
    ok = ratio <= 0.5 and final_u >= final_b
    return Claim("convergence", paper, ok,
                 f"iterations to 90% of the rise: ULTRA {t_u:.0f}, {desc}; ULTRA needs {ratio:.2f} of the baselines' "
                 f"median; final reward ULTRA {final_u:.3f} vs best baseline {final_b:.3f}.")


def k_groups(results: Sequence[dict]) -> dict[int, list[dict]]:
    """ULTRA's test metrics per number of sub-policies K (the K sweep, K = 7 being ULTRA's row)."""
    per_k: dict[int, list[dict]] = {}
    for r in results:
        if r.get("K") is not None and r["method"].split(" (K=")[0] == ULTRA:
            per_k.setdefault(int(r["K"]), []).append(r["metrics"])
    return per_k


def claim_k_curve(results: Sequence[dict]) -> Claim:
    paper = "Success and SPL rise from K=4 to K=7; beyond 7 success is flat and SPL drops (Figure 5)"
    per_k = k_groups(results)
    if not {4, 7} <= set(per_k) or len(per_k) < 3:
        return Claim("k_curve", paper, None, "the K sweep was not run (needs K = 4, 7 and more).")
    s, p = k_curve_means(per_k)
    rise = s[7] > s[4] and p[7] > p[4]
    best = max(p, key=p.get) == 7
    text = ("Success by K: " + ", ".join(f"{k}: {v:.2f}" for k, v in s.items()) + "; SPL by K: "
            + ", ".join(f"{k}: {v:.2f}" for k, v in p.items()) + ". " + k_curve_shape(per_k) + ".")
    return Claim("k_curve", paper, rise and best, text)


def k_curve_means(per_k: dict[int, list[dict]]) -> tuple[dict[int, float], dict[int, float]]:
    """Mean Success (All) and SPL (All) per K, in K order."""
    return ({k: float(np.mean([x["success_all"] for x in v])) for k, v in sorted(per_k.items())},
            {k: float(np.mean([x["spl_all"] for x in v])) for k, v in sorted(per_k.items())})


def k_curve_shape(per_k: dict[int, list[dict]]) -> str:
    """Figure 5's shape in words (K = 4 and 7 needed): whether Success and SPL both rise from K = 4
    to 7, and whether K = 7 has the best SPL."""
    s, p = k_curve_means(per_k)
    top = max(p, key=p.get)
    return (("Both rise from 4 to 7" if s[7] > s[4] and p[7] > p[4] else "They do not both rise from 4 to 7")
            + ("; K = 7 has the best SPL" if top == 7 else f"; the best SPL is at K = {top}, not 7"))


def separated_values(xa: Sequence[float], xb: Sequence[float]) -> tuple[bool, str]:
    """Whether two samples (one value per seed) differ beyond noise: at least two values each and
    95% confidence intervals that do not overlap. Returns the answer and why not."""
    if min(len(xa), len(xb)) < 2:
        return False, f"{min(len(xa), len(xb))} seed(s): no confidence interval"
    ma, ha = mean_ci(xa)
    mb, hb = mean_ci(xb)
    if abs(ma - mb) <= ha + hb:
        return False, f"the 95% intervals overlap ({ma:.2f} ± {ha:.2f} vs {mb:.2f} ± {hb:.2f})"
    return True, ""


def detectable_difference(xa: Sequence[float], xb: Sequence[float]) -> float:
    """The smallest difference of means that :func:`separated_values` could call real with these
    seeds: the two 95% half-widths added (their intervals stop overlapping beyond it). NaN with
    fewer than two values on a side (no interval). It uses the seeds' observed spread, so it is an
    estimate of the power of the comparison, not a property of the method."""
    ha, hb = mean_ci(xa)[1], mean_ci(xb)[1]
    return ha + hb


def _values(results: Sequence[dict], name: str, key: str) -> list[float]:
    return [r["metrics"][key] for r in by_method(results).get(name, [])]


def power_text(results: Sequence[dict], pairs: Sequence[tuple[str, str]], key: str) -> str:
    """"X points on KEY (a vs b, n and m seeds)" for the least and most powerful of ``pairs``."""
    found = []
    for a, b in pairs:
        xa, xb = _values(results, a, key), _values(results, b, key)
        d = detectable_difference(xa, xb)
        if not math.isnan(d):
            found.append((d, a, b, len(xa), len(xb)))
    if not found:
        return ""
    found.sort()
    d, a, b, na, nb = found[0]
    text = f"{d:.2f} points of {HEADERS[key]} ({a} vs {b}, {na} and {nb} seeds)"
    if len(found) > 1:
        d2, a2, b2, na2, nb2 = found[-1]
        text = f"{d:.2f} to {d2:.2f} points of {HEADERS[key]} (from {a} vs {b} to {a2} vs {b2})"
    return text


def separated(results: Sequence[dict], a: str, b: str, key: str) -> tuple[bool, str]:
    """Whether methods ``a`` and ``b`` differ beyond noise on ``key`` (:func:`separated_values`)."""
    return separated_values(_values(results, a, key), _values(results, b, key))


def above_beyond_noise(results: Sequence[dict], a: str, b: str, key: str) -> bool:
    """Whether ``a`` is above ``b`` on ``key`` beyond noise: :func:`separated` and the higher mean."""
    return separated(results, a, b, key)[0] and np.mean(_values(results, a, key)) > np.mean(_values(results, b, key))


def k_curve_noise(results: Sequence[dict]) -> str | None:
    """Why the K curve's shape could be noise (None when it is not): K = 7 against K = 4 on
    Success and SPL, and K = 7's SPL against the next best K's."""
    per_k = k_groups(results)
    vals = {k: {key: [m[key] for m in ms] for key in ("success_all", "spl_all")} for k, ms in per_k.items()}
    runner_up = max((k for k in vals if k != 7), key=lambda k: float(np.mean(vals[k]["spl_all"])))
    checks = [(4, "success_all"), (4, "spl_all"), (runner_up, "spl_all")]
    for k, key in checks:
        ok, why = separated_values(vals[7][key], vals[k][key])
        if not ok:
            return f"K = 7 against K = {k} on {key}: {why}"
    return None


def convergence_per_seed(results: Sequence[dict]) -> tuple[list[float], list[float]]:
    """Each seed's iteration to 90% of its curve's rise (the last iteration when it never rises):
    ULTRA's, and the baselines' pooled."""
    groups = by_method(results)

    def per_seed(name):
        out = []
        for r in groups.get(name, []):
            c = r.get("curve") or {}
            if c.get("iterations") and c.get("reward"):
                t = convergence_iteration(np.asarray(c["iterations"], float), np.asarray(c["reward"], float))
                out.append(float(c["iterations"][-1]) if t is None else t)  # never rises: the last iteration
        return out

    return per_seed(ULTRA), [t for b in CONVERGENCE_BASELINES for t in per_seed(b)]


def convergence_noise(results: Sequence[dict]) -> str | None:
    """Why ULTRA's faster convergence could be noise (None when it is not): each seed's
    iteration to 90% of its rise, ULTRA's against the baselines' (pooled)."""
    ok, why = separated_values(*convergence_per_seed(results))
    return None if ok else f"iterations to 90% of the rise, ULTRA's seeds against the baselines': {why}"


def above_random(results: Sequence[dict]) -> str:
    """Which rows beat the random policy beyond noise (95% intervals apart), on which metrics."""
    groups = by_method(results)
    if "Random" not in groups:
        return "Random was not run."
    found = []
    for name in groups:
        if name == "Random":
            continue
        keys = [k for k in METRICS if above_beyond_noise(results, name, "Random", k)]
        if keys:
            found.append(f"{name} ({', '.join(keys)})")
    if not found:
        return (f"no row's 95% interval lies above the random policy's on any metric ({len(groups) - 1} rows, "
                f"{', '.join(METRICS)}).")
    return "these rows lie above the random policy beyond noise: " + "; ".join(found) + "."


def claims(results: Sequence[dict]) -> list[Claim]:
    """Every claim; one that holds only on means that noise could explain is marked not established."""
    m = means(results)
    out = [claim_ordering(m), claim_spl_gain(m), claim_long_horizon(m), claim_convergence(results),
           claim_k_curve(results)]
    checks = {"ordering": ("success_all", "spl_all"), "spl_gain": ("spl_all",),
              "long_horizon": ("success_l5", "spl_l5")}
    for c in out:
        c.power = claim_power(c.key, results, m)
        if c.holds is False and c.key in ("spl_gain", "long_horizon") and ULTRA in m and A3C in m:
            why = [w for key in checks[c.key] for ok, w in [separated(results, ULTRA, A3C, key)] if not ok]
            if why:  # the paper's direction fails, but the opposite is not shown either
                c.text += f" The difference from A3C is itself within noise: {why[0]}."
        if c.holds and c.key in checks:
            rivals = [r for r in TABLE1_ORDER if r != ULTRA and r in m] if c.key == "ordering" else [A3C]
            why = [w for key in checks[c.key] for r in rivals for ok, w in [separated(results, ULTRA, r, key)] if not ok]
            if why:
                c.established = False
                c.text += f" Not separable from noise: {why[0]}."
        elif c.holds and c.key in ("convergence", "k_curve"):
            why = convergence_noise(results) if c.key == "convergence" else k_curve_noise(results)
            if why:
                c.established = False
                c.text += f" Not separable from noise: {why}."
    return out


def claim_power(key: str, results: Sequence[dict], m: dict) -> str:
    """What the claim's comparison could detect at 95% with these seeds (:func:`detectable_difference`)."""
    if key == "ordering":
        rows = [r for r in TABLE1_ORDER if r in m]
        text = power_text(results, list(zip(rows, rows[1:])), "success_all")
        where = "over the pairs of rows next to each other in the paper's order"
    elif key in ("spl_gain", "long_horizon"):
        metric = "spl_all" if key == "spl_gain" else "success_l5"
        text, where = power_text(results, [(ULTRA, A3C)], metric), ""
    elif key == "k_curve":
        per_k = k_groups(results)
        if not {4, 7} <= set(per_k):
            return ""
        d = detectable_difference([x["spl_all"] for x in per_k[7]], [x["spl_all"] for x in per_k[4]])
        if math.isnan(d):
            return ""
        return f"{d:.2f} points of {HEADERS['spl_all']} (K = 7 vs K = 4, {len(per_k[7])} and {len(per_k[4])} seeds)"
    elif key == "convergence":
        u, b = convergence_per_seed(results)
        d = detectable_difference(u, b)
        if math.isnan(d):
            return ""
        return (f"{d:.0f} iterations to 90% of the rise (ULTRA's {len(u)} seeds vs the baselines' {len(b)}, "
                f"pooled)")
    else:
        return ""
    return f"{text} {where}".strip() if text else ""


def above_random_power(results: Sequence[dict]) -> str:
    """The smallest Success (All) difference from Random that each row's seeds could detect."""
    rows = [n for n in by_method(results) if n != "Random"]
    return power_text(results, [(n, "Random") for n in rows], "success_all") if "Random" in by_method(results) else ""


def _random_power(results: Sequence[dict]) -> str:
    p = above_random_power(results)
    return f" Power: the smallest difference from Random these seeds could detect at 95% is {p}." if p else ""


def _power_sentence(c: Claim) -> str:
    return f" Power: the smallest difference these seeds could detect at 95% is {c.power}." if c.power else ""


def verdict_line(c: Claim) -> str:
    """One claim as a sentence: verdict, the paper's claim, ours, and the comparison's power."""
    return f"{c.key}: {c.verdict}. Paper: {c.paper}. Here: {c.text}{_power_sentence(c)}"


# --------------------------------------------------------------------------- outputs


def tables_present(results: Sequence[dict]) -> list[str]:
    """Tables with at least one row run that is not shared with the other table."""
    names = {r["method"] for r in results}
    t1, t2 = set(paper_rows("table1")), set(paper_rows("table2"))
    out = []
    if names & (t1 - t2) or (names & t1 and not names & (t2 - t1)):
        out.append("table1")
    if names & (t2 - t1):
        out.append("table2")
    return out


ABLATION_TITLE = "Perception ablation (beyond the paper)"
PIXELS = "pixels"
"""The perception ablation's table name (``reproduce pixels``; ``pixels.md`` / ``pixels.csv``)."""


def ablation_rows() -> list[tuple[str, str]]:
    """The ablation table's rows, ``(method label, perception)``: each feature row, then its pixels twin."""
    out = []
    for pix, feat in PIXEL_ROWS.items():
        out += [(feat, "features"), (pix, "pixels")]
    return out


def render_ablation(results: Sequence[dict]) -> tuple[str, str] | None:
    """The perception ablation as markdown and CSV (ours only: the paper has no such rows), or
    None when no pixel row was run. The feature rows are shown when they are in ``results`` too
    (the pixel sweep has its own directory: run it into the full sweep's to see both)."""
    agg = aggregate(results)
    if not any(name in agg for name in PIXEL_ROWS):
        return None
    md = io.StringIO()
    md.write("| Method | perception | seeds | " + " | ".join(HEADERS[k] for k in METRICS) + " |\n")
    md.write("|---|---|---|" + "---|" * len(METRICS) + "\n")
    cs = io.StringIO()
    w = csv.writer(cs)
    w.writerow(["method", "perception", "seeds"] + [f"{k}_{s}" for k in METRICS for s in ("mean", "ci95")])
    for name, perception in ablation_rows():
        ours = agg.get(name)
        n = ours[METRICS[0]][2] if ours else 0
        cells = [fmt_ci(*ours[k][:2]) if ours else "not run" for k in METRICS]
        md.write(f"| {name} | {perception} | {n} | " + " | ".join(cells) + " |\n")
        nums = [x for k in METRICS for x in ((f"{ours[k][0]:.4f}", "" if ours[k][1] != ours[k][1] else
                                              f"{ours[k][1]:.4f}") if ours else ("", ""))]
        w.writerow([name, perception, n] + nums)
    return md.getvalue(), cs.getvalue()


def ablation_only(results: Sequence[dict]) -> bool:
    """Whether ``results`` hold a perception ablation row and nothing but its rows, their feature
    twins and Random (``reproduce pixels`` into its own directory): no test of the paper's claims."""
    names = {r["method"] for r in results}
    allowed = set(PIXEL_ROWS) | set(PIXEL_ROWS.values()) | {"Random"}
    return bool(names & set(PIXEL_ROWS)) and names <= allowed


def ablation_pairs(results: Sequence[dict]) -> list[tuple[str, str]]:
    """The ``(pixel row, feature twin)`` pairs of :data:`PIXEL_ROWS` whose both rows are in ``results``."""
    names = {r["method"] for r in results}
    return [(pix, feat) for pix, feat in PIXEL_ROWS.items() if pix in names and feat in names]


BEYOND_TITLE = "Beyond the paper"
BEYOND = "beyond"
"""The table of the rows beyond the paper (``registry.BEYOND_PAPER``; ``beyond.md`` / ``beyond.csv``)."""
HANDWRITTEN = METHODS["handwritten"].name
HANDWRITTEN_BLIND = METHODS["handwritten_blind"].name
BEYOND_PAIRS = ((HANDWRITTEN, HANDWRITTEN_BLIND),)
"""Pairs of rows beyond the paper judged against each other too: the sighted hand-written skills
against the blind ones (what the read of the walls buys)."""
BEYOND_REFERENCES = (A3C, ULTRA)
"""The paper's rows the beyond-the-paper rows are shown and judged beside (when they ran)."""


def beyond_rows() -> list[str]:
    """The labels of the rows beyond the paper (``registry.BEYOND_PAPER``), in registry order."""
    return [METHODS[k].name for k in BEYOND_PAPER]


def render_beyond(results: Sequence[dict]) -> tuple[str, str] | None:
    """The rows beyond the paper (ours only: the paper has no number for them) as markdown and
    CSV, after A3C and ULTRA when those ran too; None when no such row ran."""
    agg = aggregate(results)
    rows = [n for n in beyond_rows() if n in agg]
    if not rows:
        return None
    shown = [n for n in BEYOND_REFERENCES if n in agg] + rows
    md = io.StringIO()
    md.write("| Method | seeds | " + " | ".join(HEADERS[k] for k in METRICS) + " |\n")
    md.write("|---|---|" + "---|" * len(METRICS) + "\n")
    cs = io.StringIO()
    w = csv.writer(cs)
    w.writerow(["method", "seeds"] + [f"{k}_{s}" for k in METRICS for s in ("mean", "ci95")])
    for name in shown:
        ours = agg[name]
        n = ours[METRICS[0]][2]
        md.write(f"| {name} | {n} | " + " | ".join(fmt_ci(*ours[k][:2]) for k in METRICS) + " |\n")
        w.writerow([name, n] + [x for k in METRICS for x in (f"{ours[k][0]:.4f}",
                                                              "" if ours[k][1] != ours[k][1] else f"{ours[k][1]:.4f}")])
    return md.getvalue(), cs.getvalue()


def beyond_verdicts(results: Sequence[dict], key: str = "success_all") -> list[str]:
    """One line per (row beyond the paper, A3C or ULTRA) pair that ran: which is higher on
    ``key``, whether beyond noise (:func:`separated`: 95% intervals apart), and the comparison's
    power (:func:`detectable_difference`)."""
    names = {r["method"] for r in results}
    return ([pair_verdict(results, ref, row, key) for row in beyond_rows() if row in names
             for ref in BEYOND_REFERENCES if ref in names]
            + [pair_verdict(results, a, b, key) for a, b in BEYOND_PAIRS if a in names and b in names])


def pair_verdict(results: Sequence[dict], a: str, b: str, key: str, label: str | None = None) -> str:
    """One verdict line of ``a`` against ``b`` on ``key``: both means, which is higher, whether
    beyond noise (:func:`separated`: 95% intervals apart), and the comparison's power
    (:func:`detectable_difference`). ``label``: how the line names ``a`` (its name by default)."""
    xa, xb = _values(results, a, key), _values(results, b, key)
    ok, why = separated(results, a, b, key)
    word = "above" if np.mean(xa) > np.mean(xb) else "below"
    d = detectable_difference(xa, xb)
    power = "" if math.isnan(d) else f"; the seeds could tell apart {d:.2f} points of {HEADERS[key]}"
    return (f"**{label or a} vs {b}:** {np.mean(xa):.2f} against {np.mean(xb):.2f} % {HEADERS[key]}, "
            f"{word} it {'beyond noise' if ok else f'within noise ({why})'}{power}.")


def job_frames(result: dict) -> tuple[int, int]:
    """``(pre-training, meta-testing)`` frames of one job: its config's fairness record (the
    profile's budgets), with the pre-training frames the job's summary recorded where it has them
    (``result["pretrain"]["frames"]``): a ``--set`` override of the pre-training's length (fewer
    Algorithm 1 tasks, say) changes what was run, not the profile's budget."""
    f = (result.get("config") or {}).get("fairness") or {}
    pre = int(f.get("pretrain_frames", 0))
    summary = result.get("pretrain")
    ran = summary.get("frames") if isinstance(summary, dict) else None
    if pre and isinstance(ran, int) and ran > 0:
        pre = ran
    return pre, int(f.get("meta_test_frames", 0))


def _frames_text(results: Sequence[dict]) -> str:
    pre, meta = {job_frames(r)[0] for r in results}, {job_frames(r)[1] for r in results}
    return " / ".join(f"{a:,} + {b:,}" for a in sorted(pre) for b in sorted(meta))


@dataclass(frozen=True)
class BudgetChange:
    """One row at two budgets (:func:`budget_changes`)."""

    name: str
    here: list
    there: list
    frames_here: str
    frames_there: str
    separated: bool
    why: str
    paired: tuple[float, float, int]
    """Mean and 95% half-width of here − there over the seeds both ran, and their number."""

    @property
    def moved(self) -> str:
        """"up", "down" (beyond noise) or "level"."""
        if not self.separated:
            return "level"
        return "up" if np.mean(self.here) > np.mean(self.there) else "down"


def budget_changes(results: Sequence[dict], other: Sequence[dict], key: str = "success_all") -> list[BudgetChange]:
    """Each trained row in both ``results`` and ``other`` (the same rows at two budgets), in the
    tables' order. Rows that train nothing (Random) are left out: their numbers cannot move."""
    here, there = by_method(results), by_method(other)
    order = [n for t in ("table1", "table2") for n in paper_rows(t)] + sorted(here)
    out = []
    for name in dict.fromkeys(n for n in order if n in here and n in there):
        if all(job_frames(r) == (0, 0) for r in here[name] + there[name]):
            continue
        xa, xb = _values(results, name, key), _values(other, name, key)
        ok, why = separated_values(xa, xb)
        pa = {r["seed"]: r["metrics"][key] for r in here[name]}
        pb = {r["seed"]: r["metrics"][key] for r in there[name]}
        common = sorted(set(pa) & set(pb))
        m, h = mean_ci([pa[s] - pb[s] for s in common]) if common else (float("nan"), float("nan"))
        out.append(BudgetChange(name, xa, xb, _frames_text(here[name]), _frames_text(there[name]), ok, why,
                                (m, h, len(common))))
    return out


def budget_verdicts(results: Sequence[dict], other: Sequence[dict], key: str = "success_all") -> list[str]:
    """One line per :func:`budget_changes` row (:func:`budget_lines`)."""
    return budget_lines(budget_changes(results, other, key), key)


def budget_lines(changes: Sequence[BudgetChange], key: str = "success_all") -> list[str]:
    """One line per row at two budgets: both means, whether they differ beyond noise
    (:func:`separated_values`), the paired change on the seeds both ran (the same seed starts from
    the same weights at either budget) and the comparison's power."""
    lines = []
    for c in changes:
        m, h, n = c.paired
        paired = f"; paired on {n} seeds {fmt_ci(m, h)} points" if n >= 2 else ""
        d = detectable_difference(c.here, c.there)
        power = "" if math.isnan(d) else f"; the seeds could tell apart {d:.2f} points"
        a, b = np.mean(c.here), np.mean(c.there)
        word = "above" if a > b else "below" if a < b else "level with"
        where = (f"at {c.frames_here} frames against {fmt_ci(*mean_ci(c.there))} % at {c.frames_there}"
                 if c.frames_here != c.frames_there else
                 f"against {fmt_ci(*mean_ci(c.there))} % there, both at {c.frames_here} frames")
        lines.append(f"**{c.name}:** {fmt_ci(*mean_ci(c.here))} % {HEADERS[key]} {where}: {word} it "
                     f"{'beyond noise' if c.separated else f'within noise ({c.why})'}{paired}{power}.")
    return lines


def ablation_verdicts(results: Sequence[dict], key: str = "success_all") -> list[str]:
    """One line per (feature twin, pixel row) pair that ran: which is higher on ``key``, whether
    beyond noise (:func:`separated`: 95% intervals apart), and the comparison's power
    (:func:`detectable_difference`); then which pixel rows are above Random beyond noise."""
    lines = [pair_verdict(results, feat, pix, key, f"{feat} on features") for pix, feat in ablation_pairs(results)]
    xr = _values(results, "Random", key)
    pix_rows = [pix for pix in PIXEL_ROWS if _values(results, pix, key)]
    if xr and pix_rows:
        above = [pix for pix in pix_rows if above_beyond_noise(results, pix, "Random", key)]
        level = [pix for pix in pix_rows if pix not in above]
        text = f"**Random:** {fmt_ci(*mean_ci(xr))} % {HEADERS[key]}; "
        text += f"above it beyond noise: {', '.join(above) if above else 'no pixel row'}"
        text += f"; not above it beyond noise: {', '.join(level)}." if level else "."
        lines.append(text)
    return lines


# --------------------------------------------------------------------------- sample efficiency

EFFICIENCY_LEVELS = (0.5, 0.9)
"""Fractions of A3C's final Success whose frames to reach are compared (:func:`efficiency_rows`)."""
PAPER_ITERATION_RATIO = 1 / 3
"""The paper's fast-adaptation claim: ULTRA converges in "about one-third" of the baselines' iterations."""


def validation_curve(result: dict) -> tuple[np.ndarray, np.ndarray] | None:
    """A job's meta-testing Success curve: ``(frames, Success (All) in percent)`` at each validation
    on the fixed validation episodes (``transfer.validation``: ``update`` and ``success_all``), the
    frames being meta-testing frames (updates × the profile's ``frames_per_update``). None for a job
    that validated nothing (Random, which trains nothing at meta-test)."""
    val = (result.get("transfer") or {}).get("validation") or []
    if not val:
        return None
    fpu = ((result.get("config") or {}).get("profile") or {}).get("frames_per_update")
    where = f"{result.get('method_key', result.get('method', '?'))} seed {result.get('seed', '?')}"
    if not isinstance(fpu, int) or fpu <= 0:
        raise ValueError(f"{where}: config.profile.frames_per_update is {fpu!r}; a positive integer is needed to "
                         "turn its validations' updates into frames")
    for v in val:
        if not isinstance(v.get("update"), int) or not isinstance(v.get("success_all"), (int, float)):
            raise ValueError(f"{where}: a transfer.validation entry without an integer 'update' and a numeric "
                             f"'success_all': {v!r}")
    val = sorted(val, key=lambda v: v["update"])
    return (np.asarray([v["update"] * fpu for v in val], dtype=float),
            np.asarray([v["success_all"] for v in val], dtype=float))


def frames_to_reach(frames: np.ndarray, success: np.ndarray, threshold: float) -> float | None:
    """Frames of the first validation at or above ``threshold`` (an upper bound on when the curve
    crossed it: it crossed between that validation and the one before); None when none is."""
    hit = np.flatnonzero(np.asarray(success) >= threshold)
    return float(frames[hit[0]]) if hit.size else None


def final_success(results: Sequence[dict], name: str = A3C) -> tuple[float, int]:
    """``name``'s final Success: the mean over its seeds of the last validation's Success (All) (the
    same fixed validation episodes as the curves it is a target for), and how many seeds."""
    curves = [c for c in (validation_curve(r) for r in by_method(results).get(name, [])) if c is not None]
    return (float(np.mean([c[1][-1] for c in curves])) if curves else float("nan")), len(curves)


@dataclass(frozen=True)
class FramesToReach:
    """One method's frames to reach ``level`` × the reference's final Success (:func:`efficiency_rows`)."""

    name: str
    level: float
    threshold: float
    """The Success (All) in percent to reach: ``level`` × the reference's final Success."""
    seeds: tuple
    frames: tuple
    """Per seed: meta-testing frames of its first validation at or above ``threshold``; None when
    it never got there (censored: its frames are more than its budget)."""
    budgets: tuple
    """Per seed: the frames of its last validation (what a censored seed is known to exceed)."""
    step: float
    """The largest gap between validations (frames): a frame count is known to within it."""

    @property
    def reached(self) -> int:
        return sum(f is not None for f in self.frames)

    @property
    def values(self) -> list[float]:
        """Frames per seed, a censored seed at its budget (:func:`ultra_lite.stats.censored_values`)."""
        return censored_values(list(self.frames), list(self.budgets))[0]

    @property
    def censored(self) -> int:
        return len(self.frames) - self.reached


def efficiency_rows(results: Sequence[dict], levels: Sequence[float] = EFFICIENCY_LEVELS,
                    reference: str = A3C) -> dict[float, list[FramesToReach]]:
    """Per level: every method with validation curves, in the tables' order, and its frames to reach
    ``level`` × ``reference``'s :func:`final_success` (``reference`` first). Empty without the
    reference's curves, or when its final Success is 0 (nothing to reach a fraction of)."""
    target, _ = final_success(results, reference)
    if math.isnan(target) or target <= 0:
        return {}  # no curve, or nothing to reach a fraction of
    groups = by_method(results)
    order = [reference] + [n for t in ("table1", "table2") for n in paper_rows(t)] + sorted(groups)
    out: dict[float, list[FramesToReach]] = {}
    for level in levels:
        if not 0 < level <= 1:
            raise ValueError(f"level={level}: a fraction of the reference's final Success in (0, 1]")
        rows = []
        for name in dict.fromkeys(n for n in order if n in groups):
            runs = sorted(((r, validation_curve(r)) for r in groups[name]), key=lambda x: x[0].get("seed", 0))
            runs = [(r, c) for r, c in runs if c is not None]
            if not runs:
                continue
            steps = [float(np.max(np.diff(np.concatenate([[0.0], c[0]])))) for _, c in runs]
            rows.append(FramesToReach(
                name, level, level * target, tuple(r.get("seed") for r, _ in runs),
                tuple(frames_to_reach(c[0], c[1], level * target) for _, c in runs),
                tuple(float(c[0][-1]) for _, c in runs), max(steps)))
        out[level] = rows
    return out


def _frames(x: float) -> str:
    return f"{x:,.0f}"


def efficiency_verdict(row: FramesToReach, ref: FramesToReach) -> tuple[str, str]:
    """Whether ``row`` reaches the threshold in fewer frames than ``ref`` beyond noise:
    ``("fewer" | "more" | "within noise", why)``. A censored seed's frames are unknown above its
    budget, so "fewer" needs every seed of ``row`` to have reached it (``ref``'s censored seeds at
    their budget: the smallest they can be), and "more" every seed of ``ref``; beyond noise is
    :func:`separated_values` (95% intervals apart)."""
    xa, xb = row.values, ref.values
    ok, why = separated_values(xa, xb)
    if not ok and min(len(xa), len(xb)) >= 2:
        why = "the 95% intervals overlap"  # the frames are in the table beside; not repeated here
    ma, mb = float(np.mean(xa)), float(np.mean(xb))
    if ok and ma < mb:
        if row.censored:
            return "within noise", (f"{row.censored} of {len(row.frames)} seeds never reached it, so fewer frames "
                                    "cannot be shown")
        return "fewer", ""
    if ok and ma > mb:
        if ref.censored:
            return "within noise", (f"{ref.censored} of {len(ref.frames)} seeds of {ref.name} never reached it, so "
                                    "more frames cannot be shown")
        return "more", ""
    return "within noise", why


def efficiency_ratio(row: FramesToReach, ref: FramesToReach) -> str:
    """``row``'s mean frames over ``ref``'s, with "≥" / "≤" where censored seeds make it a bound."""
    r = float(np.mean(row.values)) / float(np.mean(ref.values))
    if row.censored and ref.censored:
        return f"{r:.2f} (both censored: no bound)"
    return f"{'≥ ' if row.censored else '≤ ' if ref.censored else ''}{r:.2f}"


def efficiency_power(row: FramesToReach, ref: FramesToReach) -> float:
    """The smallest difference in frames the comparison could have told from noise
    (:func:`detectable_difference`), never below the validations' step (nothing finer is seen);
    NaN with fewer than two seeds on a side."""
    d = detectable_difference(row.values, ref.values)
    return d if math.isnan(d) else max(d, row.step, ref.step)


def _frames_cell(row: FramesToReach) -> str:
    m, h = mean_ci(row.values)
    text = _frames(m) if math.isnan(h) else f"{_frames(m)} ± {_frames(h)}"
    return f"≥ {text}" if row.censored else text


def efficiency_tables(results: Sequence[dict], h: str = "###") -> str | None:
    """The sample-efficiency section as markdown (None without A3C's validation curves): the
    target, then a table per level (:data:`EFFICIENCY_LEVELS`) with each method's seeds that
    reached it, its mean frames (95% CI across seeds, censored seeds at their budget), the ratio
    to A3C's, the verdict (:func:`efficiency_verdict`) and its power (:func:`efficiency_power`)."""
    rows = efficiency_rows(results)
    target, n = final_success(results, A3C)
    if not rows:
        return None if math.isnan(target) else (
            f"{h} Sample efficiency: meta-testing frames to reach A3C's final Success\n\nA3C's final Success (the mean "
            f"of its {n} seeds' last validation) is {target:.2f} %: there is no fraction of it to reach.\n")
    no_curve = sorted(n for n in by_method(results) if all(validation_curve(r) is None for r in by_method(results)[n]))
    steps = sorted({_frames(r.step) for rs in rows.values() for r in rs})
    parts = [f"{h} Sample efficiency: meta-testing frames to reach A3C's final Success\n\n"
             f"The paper's fast-adaptation claim: ULTRA converges in about one-third of the baselines' iterations. "
             f"Here, on Success: A3C's final Success is the mean of its {n} seeds' last validation, "
             f"{target:.2f} % on the fixed validation episodes; each seed's frames to reach a fraction of it are the "
             f"meta-testing frames of its first validation at or above it (validations every {' or '.join(steps)} "
             f"frames: a count is known to within that step). A seed that never reached it is censored: counted at "
             f"its budget, so a mean with one is a lower bound (≥) and the ratio a bound; \"fewer beyond noise\" "
             f"needs every seed to have reached it and the 95% intervals apart. Power: the smallest difference "
             f"in frames the seeds could tell from noise (the half-widths added, at least the validation step)."
             + (f" Without a validation curve (they train nothing at meta-test): {', '.join(no_curve)}." if no_curve
                else "") + "\n"]
    for level, rs in rows.items():
        ref = rs[0]
        lines = [f"**{100 * level:.0f} % of A3C's final Success ({ref.threshold:.2f} % Success):**\n",
                 "| Method | seeds reached | frames (mean ± 95% CI) | × A3C's frames | fewer frames than A3C? | "
                 "power (frames) |", "|---|---|---|---|---|---|"]
        for r in rs:
            if r is ref:
                lines.append(f"| {r.name} | {r.reached} of {len(r.frames)} | {_frames_cell(r)} | 1 | (the reference) "
                             f"| |")
                continue
            word, why = efficiency_verdict(r, ref)
            verdict = {"fewer": "fewer, beyond noise", "more": "more, beyond noise"}.get(word, f"within noise ({why})")
            d = efficiency_power(r, ref)
            lines.append(f"| {r.name} | {r.reached} of {len(r.frames)} | {_frames_cell(r)} | "
                         f"{efficiency_ratio(r, ref)} | {verdict} | {'—' if math.isnan(d) else _frames(d)} |")
        parts.append("\n".join(lines) + "\n")
    return "\n".join(parts)


def efficiency_lines(results: Sequence[dict], names: Sequence[str] | None = None) -> list[str]:
    """One sentence per method and level (``names``: only those; default every method but A3C):
    the seeds that reached the threshold, the frames, the ratio to A3C's, the verdict and its power."""
    out = []
    for level, rs in efficiency_rows(results).items():
        ref = rs[0]
        for r in rs[1:]:
            if names is not None and r.name not in names:
                continue
            word, why = efficiency_verdict(r, ref)
            d = efficiency_power(r, ref)
            verdict = ("in fewer frames than A3C beyond noise" if word == "fewer" else
                       "in more frames than A3C beyond noise" if word == "more" else f"not in fewer frames than "
                       f"A3C beyond noise ({why})")
            power = "" if math.isnan(d) else f"; the seeds could tell apart {_frames(d)} frames"
            out.append(f"{r.name}, {100 * level:.0f} % of A3C's final Success ({r.threshold:.2f} %): {r.reached} of "
                       f"{len(r.frames)} seeds reached it, {_frames_cell(r)} frames against A3C's {_frames_cell(ref)} "
                       f"({efficiency_ratio(r, ref)} times; the paper's convergence: about {PAPER_ITERATION_RATIO:.2f}), "
                       f"{verdict}{power}.")
    return out


def adopted_overrides(result: dict) -> bool:
    """Whether a job's ``--set`` overrides all set what today's defaults are for its method,
    profile and seed: settings a later commit adopted, so that the job ran the profile's own
    settings of today (compared on the configs the job would be given, pre-training and
    meta-testing). False for a job without overrides, or of a method or profile the kit no longer
    has."""
    from dataclasses import asdict

    from ultra_lite.experiments.methods import job_configs

    ov = result.get("overrides") or {}
    if not ov:
        return False
    try:
        args = (result["method_key"], result["profile"], int(result.get("seed", 0)))
        plain, given = job_configs(*args), job_configs(*args, overrides=ov)
    except (KeyError, ValueError, TypeError):
        return False
    as_dicts = [[asdict(c) if c is not None else None for c in cfgs] for cfgs in (plain, given)]
    return as_dicts[0] == as_dicts[1]


def overrides_note(results: Sequence[dict]) -> str | None:
    """One sentence naming every ``--set`` override the results were made with (per method, with
    its seeds), and the profiles when they are mixed; None when every job ran the profile's own
    settings under one profile. A table made with overrides must say so wherever it is read.
    Overrides that today's defaults equal (:func:`adopted_overrides`) are named apart: those rows
    are the profile's results."""
    groups: dict = {}
    for r in results:
        ov = r.get("overrides") or {}
        if ov:
            key = (adopted_overrides(r), r.get("method", r.get("method_key", "?")), json.dumps(ov, sort_keys=True))
            groups.setdefault(key, []).append(r.get("seed"))

    def rows(method, seeds):
        return f"{method} (seed{'s' if len(seeds) > 1 else ''} {', '.join(map(str, sorted(seeds)))})"

    def settings(ov):
        return ", ".join(f"{k}={v!r}" for k, v in json.loads(ov).items())

    parts = []
    changed = [f"{rows(method, seeds)}: {settings(ov)}" for (a, method, ov), seeds in sorted(groups.items()) if not a]
    if changed:
        parts.append("**Settings changed with --set** (not the profile's; these rows are not the profile's "
                     "results): " + "; ".join(changed) + ".")
    adopted: dict = {}  # one sentence per set of overrides, naming every row made with it
    for (a, method, ov), seeds in sorted(groups.items()):
        if a:
            adopted.setdefault(ov, []).append(rows(method, seeds))
    for ov, names in adopted.items():
        parts.append(f"**Made with --set {settings(ov)} before these became the defaults** (today's defaults "
                     f"equal them: these rows are the profile's results): {'; '.join(names)}.")
    profiles = sorted({str(r.get("profile", "?")) for r in results})
    if len(profiles) > 1:
        parts.append(f"**Mixed profiles:** the jobs ran under {', '.join(profiles)}; rows of different budgets are "
                     "not comparable.")
    return " ".join(parts) or None


def sweep_times(out_dir: Path) -> str | None:
    """The recorded sweeps' wall time (``runner.load_sweeps``) as one sentence, or None."""
    sweeps = load_sweeps(out_dir)
    if not sweeps:
        return None
    total = sum(float(r.get("wall_s", 0)) for r in sweeps)
    last = sweeps[-1]
    return (f"Sweep wall time: {total / 60:.1f} min over {len(sweeps)} run(s) of the sweep (the last: "
            f"{float(last.get('wall_s', 0)) / 60:.1f} min, {last.get('jobs', '?')} jobs of which "
            f"{last.get('already_done', 0)} were already done, {last.get('workers', '?')} "
            f"worker{'' if last.get('workers') == 1 else 's'}).")


def write_figures(out_dir: Path, results: Sequence[dict]) -> list[Path]:
    from ultra_lite.viz.common import save_figure
    from ultra_lite.viz.plots import plot_k_sweep, plot_learning_curves

    written = []
    names = [METHODS[k].name for k in TABLES["fig3"]]
    if any(r["method"] in names and (r.get("curve") or {}).get("iterations") for r in results):
        fig = plot_learning_curves(out_dir, methods=[n for n in names if any(r["method"] == n for r in results)])
        written.append(save_figure(fig, out_dir / FIG3, close=True))
    try:
        fig = plot_k_sweep(out_dir, methods=[ULTRA])
    except ValueError:
        fig = None  # fewer than two values of K
    if fig is not None:
        written.append(save_figure(fig, out_dir / FIG5, close=True))
    return written


def job_times(results: Sequence[dict]) -> str:
    lines = ["| job | seed | wall time (s) | pre-train (s) | meta-test (s) | test (s) |", "|---|---|---|---|---|---|"]
    for r in sorted(results, key=lambda r: (r.get("method_key", ""), r.get("seed", 0))):
        ph = r.get("phase_wall_s") or {}
        lines.append(f"| {r.get('method_key', r['method'])} | {r.get('seed', '')} | {r.get('wall_time_s', '')} | "
                     f"{ph.get('pretrain', '')} | {ph.get('transfer', '')} | {ph.get('test', '')} |")
    return "\n".join(lines) + "\n"


def results_markdown(out_dir: Path, results: Sequence[dict], link_base: Path | None = None, level: int = 3,
                     against: Path | None = None) -> str:
    """The tables, figures and claims as markdown (figure links relative to ``link_base``). With
    ``against`` (another results directory: the same rows at another budget), each row that both
    ran is compared with its other budget (:func:`budget_verdicts`) before the notes."""
    h = "#" * level
    link_base = link_base or out_dir
    profiles = sorted({r.get("profile", "?") for r in results})
    seeds = sorted({r.get("seed") for r in results})
    commits = sorted({(r.get("provenance") or {}).get("git_commit", "?") for r in results})
    total = sum(float(r.get("wall_time_s", 0)) for r in results)
    only_ablation = ablation_only(results)  # two rows of Table 1 are no test of the paper's claims
    parts = [f"Generated from the result files in `{out_dir}` ({len(results)} jobs; profile "
             f"{', '.join(profiles)}; seeds {', '.join(map(str, seeds))}; commit {', '.join(commits)}; "
             f"{total / 60:.0f} job-minutes in all). Ours: mean ± 95% CI across seeds (Student t; a single seed has "
             "no interval), in percent, on the fixed test episodes"
             + ("." if only_ablation else "; the paper's numbers beside them (AI2-THOR).") + "\n"]
    note = overrides_note(results)
    if note:
        parts.append(note + "\n")
    times = sweep_times(out_dir)
    if times:
        parts.append(times + "\n")
    for t in [] if only_ablation else tables_present(results):
        md, _ = render_table(t, results)
        parts.append(f"{h} {'Table 1' if t == 'table1' else 'Table 2'}\n\n{md}")
    ablation = render_ablation(results)
    if ablation is not None:
        parts.append(f"{h} {ABLATION_TITLE}\n\nOurs only (mean ± 95% CI across seeds, percent, the fixed test "
                     f"episodes): the same budgets, the networks reading RGB through a conv encoder learned by RL "
                     f"instead of the frozen pretrained features.\n\n{ablation[0]}")
    beyond = render_beyond(results)
    if beyond is not None:
        verdicts = beyond_verdicts(results)
        rows = {r["method"] for r in results}
        why = (" Hand-written skills (frozen): the kit's master over seven scripted sub-policies that read the env's "
               "true state (whether MoveAhead is blocked, the camera's horizon), which no learner does: the ceiling "
               "of the frozen-option design." if HANDWRITTEN in rows else "")
        why += (" Hand-written skills, blind (frozen): the same skills with MoveAhead never read as blocked (the "
                "horizon read stays), as a sub-policy that sees only its view's features may walk into a wall."
                if HANDWRITTEN_BLIND in rows else "")
        parts.append(f"{h} {BEYOND_TITLE}\n\nOurs only (the paper has no such rows; mean ± 95% CI across seeds, "
                     f"percent, the fixed test episodes), beside A3C and ULTRA where they ran.{why}\n\n{beyond[0]}"
                     + ("\n" + "\n".join(f"- {line}" for line in verdicts) + "\n" if verdicts else ""))
    if only_ablation:  # only the pairs are judged
        parts.append("\n".join(f"- {line}" for line in ablation_verdicts(results)) + "\n")
    else:
        parts += _figures_and_claims(out_dir, results, link_base, h)
    if against is not None:
        other = load_results(Path(against))
        if not other:
            raise ValueError(f"against={against}: no finished jobs (expected {against}/jobs/*.json)")
        lines = budget_verdicts(results, other)
        parts.append(f"{h} Against `{against}`\n\nThe same rows in that directory, at its budget or, where the "
                     "budgets are equal, with its settings (mean ± 95% CI across seeds, percent, the fixed test "
                     "episodes; beyond noise = intervals apart):\n\n"
                     + ("\n".join(f"- {line}" for line in lines) if lines else "No trained row ran in both.") + "\n")
    from ultra_lite.experiments.skills import skills_section

    skills = None if only_ablation else skills_section(out_dir, level=level)
    if skills:  # skills.json, when the sweep or `ultra-lite skills` wrote one
        parts.append(skills)
    notes = out_dir / NOTES
    if notes.is_file():  # the authors' words on what was tried where a claim fails (no numbers of ours)
        parts.append(f"{h} Notes\n\n{notes.read_text().strip()}\n")
    return "\n".join(parts)


def _figures_and_claims(out_dir: Path, results: Sequence[dict], link_base: Path, h: str) -> list[str]:
    """The figures' links and the verdict on each of the paper's claims, as markdown parts."""
    parts = []
    for name, title in ((FIG3, "Figure 3: meta-testing learning curves"), (FIG5, "Figure 5: number of sub-policies")):
        if (out_dir / name).is_file():
            rel = os.path.relpath(out_dir / name, link_base)
            parts.append(f"{h} {title}\n\n![{title}]({rel})\n")
    lines = [f"{h} Which of the paper's claims hold here\n",
             "Each verdict's power is the smallest difference its comparison could have told from noise "
             "with these seeds: the two 95% half-widths added, since a verdict needs the intervals apart.\n",
             f"- **above Random:** {above_random(results)}{_random_power(results)}"]
    for c in claims(results):
        lines.append(f"- **{c.key}: {c.verdict}.** Paper: {c.paper}. Here: {c.text}{_power_sentence(c)}")
    parts.append("\n".join(lines) + "\n")
    efficiency = efficiency_tables(results, h)
    return parts + ([efficiency] if efficiency else [])


def write_outputs(out_dir: Path, table: str | None = None) -> list[Path]:
    """Tables (md, csv), figures and ``summary.md`` from every finished job in ``out_dir`` (earlier
    sweeps into the same directory included)."""
    out_dir = Path(out_dir)
    results = load_results(out_dir)
    written = []
    tables = [] if ablation_only(results) else [(t, render_table(t, results)) for t in tables_present(results)]
    ablation = render_ablation(results)
    if ablation is not None:
        tables.append((PIXELS, ablation))
    beyond = render_beyond(results)
    if beyond is not None:
        tables.append((BEYOND, beyond))
    for t, (md, csv_text) in tables:
        for ext, text in (("md", md), ("csv", csv_text)):
            atomic_write_text(out_dir / f"{t}.{ext}", text)
            written.append(out_dir / f"{t}.{ext}")
    written += write_figures(out_dir, results)
    summary = f"# Reproduction summary{f' ({table})' if table else ''}\n\n" + results_markdown(out_dir, results, level=2)
    summary += "\n## Jobs\n\n" + job_times(results)
    atomic_write_text(out_dir / "summary.md", summary)
    written.append(out_dir / "summary.md")
    return written


def text_table(table: str, results: Sequence[dict]) -> str:
    """``table`` (``table1`` or ``table2``) as aligned plain text for a terminal: every paper row,
    ours (mean ± 95% CI across seeds) beside the paper's number, metric by metric."""
    agg, rows = aggregate(results), paper_rows(table)
    head = ["Method", "seeds"] + [HEADERS[k] for k in METRICS]
    sub = ["", ""] + ["ours / paper"] * len(METRICS)
    body = []
    for method, paper in rows.items():
        ours = agg.get(method)
        cells = [method, str(ours[METRICS[0]][2]) if ours else "0"]
        for k, p in zip(METRICS, paper):
            cells.append(f"{fmt_ci(*ours[k][:2]) if ours else 'not run'} / {p:.2f}")
        body.append(cells)
    widths = [max(len(r[i]) for r in [head, sub] + body) for i in range(len(head))]

    def line(cells):
        return "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths))).rstrip()

    return "\n".join([line(head), line(sub), "  ".join("-" * w for w in widths)] + [line(r) for r in body])


def console_report(results: Sequence[dict], width: int = 110) -> str:
    """What ``ultra-lite reproduce`` prints when it ends: each table run beside the paper's
    numbers (:func:`text_table`) and the verdict on each of the paper's claims (:func:`claims`)."""
    if not results:
        return "no finished jobs: nothing to report"
    profiles = ", ".join(sorted({str(r.get("profile", "?")) for r in results}))
    note = overrides_note(results)
    parts = [textwrap.fill(note.replace("**", ""), width=width) + "\n"] if note else []
    only_ablation = ablation_only(results)
    rows = by_method(results)
    for t in [] if only_ablation else tables_present(results):
        name = "Table 1" if t == "table1" else "Table 2"
        counts = sorted({len(rows[n]) for n in paper_rows(t) if n in rows})
        seeds = f"{counts[0]}" if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"
        parts.append(f"{name}: ours (profile {profiles}, {seeds} seed{'s' if seeds != '1' else ''} a row; mean ± 95% CI "
                     f"in percent on the fixed test episodes) / the paper's (AI2-THOR)\n\n{text_table(t, results)}\n")
    ablation = render_ablation(results)
    if ablation is not None:
        parts.append(f"{ABLATION_TITLE}: ours (mean ± 95% CI in percent on the fixed test episodes)\n\n"
                     f"{ablation[0]}")
    wrap = textwrap.TextWrapper(width=width, initial_indent="  ", subsequent_indent="      ")
    beyond = render_beyond(results)
    if beyond is not None:
        true_state = "; the hand-written skills read the env's true state" if HANDWRITTEN in rows else ""
        parts.append(f"{BEYOND_TITLE}: ours (mean ± 95% CI in percent on the fixed test episodes{true_state})\n\n"
                     f"{beyond[0]}"
                     + "".join(f"\n{wrap.fill(line.replace('**', ''))}" for line in beyond_verdicts(results)) + "\n")
    if only_ablation:  # the paper's claims need Tables 1 and 2: only the pairs are judged
        parts.append("\n".join(["Each row against its twin:"]
                               + [wrap.fill(line.replace("**", "")) for line in ablation_verdicts(results)]))
        return "\n".join(parts)
    lines = ["The paper's claims here:", wrap.fill(f"above Random: {above_random(results)}{_random_power(results)}")]
    for c in claims(results):
        lines.append(wrap.fill(verdict_line(c)))
    parts.append("\n".join(lines))
    efficiency = efficiency_lines(results)
    if efficiency:
        parts.append("\n".join(["Sample efficiency (meta-testing frames to a fraction of A3C's final Success):"]
                                + [wrap.fill(line) for line in efficiency]))
    return "\n".join(parts)


def readme_section(results_dir: Path, readme: Path, check: bool = False, against: Path | None = None) -> str:
    results = load_results(results_dir)
    if not results:
        raise ValueError(f"{results_dir}: no finished jobs (expected {results_dir}/jobs/*.json)")
    if not check and not (results_dir / FIG3).is_file():  # a check writes nothing
        write_figures(results_dir, results)
    return results_markdown(results_dir, results, link_base=readme.parent, level=3, against=against)


def markers(section: str = "results") -> tuple[str, str]:
    """The README's comment markers around a generated section (``results``: the main one)."""
    if not section.replace("-", "").replace("_", "").isalnum():
        raise ValueError(f"section={section!r}: use letters, digits, '-' or '_'")
    return f"<!-- {section}:start -->", f"<!-- {section}:end -->"


def update_readme(results_dir: Path, readme: Path, check: bool = False, section: str = "results",
                  against: Path | None = None) -> bool:
    """Replace the README's text between the ``section`` markers (:func:`markers`; for the main
    ``results`` section appended under ``## Results`` when the markers are absent) with the
    results section of ``results_dir``. Returns whether the README changed (with ``check``: would
    change)."""
    results_dir, readme = Path(results_dir), Path(readme)
    return replace_section(readme, section, lambda: readme_section(results_dir, readme, check, against), check=check)


def replace_section(readme: Path, section: str, content, check: bool = False) -> bool:
    """Replace the README's text between the ``section`` markers with ``content()`` (a callable,
    called once the markers are found sound). The main ``results`` section is appended under
    ``## Results`` when its markers are absent; any other section needs its markers. Returns
    whether the README changed (with ``check``: would change; nothing is written)."""
    readme = Path(readme)
    if not readme.is_file():
        raise FileNotFoundError(f"{readme}: no such README")
    start, end = markers(section)
    text = readme.read_text()
    for m in (start, end):
        if text.count(m) > 1:
            raise ValueError(f"{readme}: the marker {m} appears {text.count(m)} times; keep one {section} section "
                             "(only one would be rewritten)")
    both = start in text and end in text and text.index(start) < text.index(end)
    if not both and (start in text or end in text):
        raise ValueError(f"{readme}: has only one of the markers {start} / {end}, or them in the wrong order")
    if not both and section != "results":
        raise ValueError(f"{readme}: no markers {start} / {end} to write the section {section!r} between")
    body = f"{start}\n{content()}{end}"
    if both:
        new = text[: text.index(start)] + body + text[text.index(end) + len(end):]
    else:
        new = text.rstrip("\n") + f"\n\n## Results\n\n{body}\n"
    if check or new == text:
        return new != text
    atomic_write_text(readme, new)
    return True
