"""The sub-policies (the paper's Figure 4): :func:`plot_subpolicy_grid`,
:func:`plot_action_distributions`, and :func:`subpolicy_consistency`, which makes "consistent
behaviour" a number.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping

import numpy as np
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure

from ultra_lite.world.lattice import GRID, NUM_ACTIONS
from ultra_lite.world.scene import Scene

from .common import ACTION_NAMES, _new_figure, _options, _poses, _scene_id, as_scene, subpolicy_color
from .scene_drawing import _style_map_axes, draw_scene, draw_trajectory

DISPLACEMENT_REF_M = 4 * GRID
"""Net distance (metres) a sub-policy's run must carry the agent for its displacement factor to
reach 1 in :func:`subpolicy_consistency`: four lattice cells, what an option of N = 4 steps
covers walking straight ahead."""

# --------------------------------------------------------------------------- Figure 4: sub-policies


def _grid_keys(records: Mapping) -> tuple[list[int], list[str]]:
    ks = sorted({int(k) for k, _ in records})
    ss = sorted({_scene_id(s) for _, s in records})
    return ks, ss


def plot_subpolicy_grid(records: Mapping, scenes=None, consistency: bool = True) -> Figure:
    """Each sub-policy run alone (the paper's Figure 4): rows = sub-policies, columns = scenes.

    ``records``: ``{(k, scene_id): record}``, the record of sub-policy ``k`` run alone for a
    fixed number of steps from a start in that scene. ``scenes``: optional Scene objects (or a
    mapping id -> Scene) to avoid loading them. With ``consistency`` each row is labelled with
    :func:`subpolicy_consistency`'s score.
    """
    if not records:
        raise ValueError("plot_subpolicy_grid: no records")
    ks, ss = _grid_keys(records)
    lookup: dict[str, Scene] = {}
    if isinstance(scenes, Mapping):
        lookup = {str(k): v for k, v in scenes.items()}
    elif scenes is not None:
        lookup = {s.id: s for s in scenes if isinstance(s, Scene)}
    by_key = {(int(k), _scene_id(s)): r for (k, s), r in records.items()}
    scores = subpolicy_consistency(records)["subpolicies"] if consistency else {}
    fig = _new_figure(2.6 * len(ss) + 0.6, 2.5 * len(ks) + 0.5)
    gs = fig.add_gridspec(len(ks), len(ss))
    for r, k in enumerate(ks):
        for c, sid in enumerate(ss):
            ax = fig.add_subplot(gs[r, c])
            scene = lookup.get(sid) or as_scene(sid)
            draw_scene(ax, scene, margin=0.15)
            rec = by_key.get((k, sid))
            if rec is not None:
                rec = dict(rec)
                n = max(len(rec.get("poses") or []) - 1, 0)
                rec["options"] = [k] * n
                draw_trajectory(ax, rec, color_by="option", lw=2.2)
            _style_map_axes(ax, ticks=False)
            if r == 0:
                ax.set_title(sid, fontsize=9)
            if c == 0:
                label = f"sub-policy {k}"
                if k in scores and not math.isnan(scores[k]["consistency"]):
                    label += f"\nconsistency {scores[k]['consistency']:.2f}"
                ax.set_ylabel(label, fontsize=9, color=subpolicy_color(k))
    fig.suptitle("Each sub-policy run alone from the same start in different scenes", fontsize=11)
    return fig


def _action_counts(actions: Iterable[int], num_actions: int) -> np.ndarray:
    c = np.zeros(num_actions, dtype=float)
    for a in actions:
        a = int(a)
        if 0 <= a < num_actions:
            c[a] += 1
    return c


def _jsd(p: np.ndarray, q: np.ndarray) -> float:
    """Jensen–Shannon divergence in bits (0 = identical, 1 = disjoint supports)."""
    m = 0.5 * (p + q)

    def kl(a, b):
        nz = a > 0
        return float(np.sum(a[nz] * np.log2(a[nz] / b[nz])))

    return 0.5 * kl(p, m) + 0.5 * kl(q, m)


def _net_displacement(poses: np.ndarray) -> float:
    """Straight-line distance (metres) between the first and the last position of ``poses``."""
    if len(poses) < 2:
        return 0.0
    return float(np.hypot(*(poses[-1, :2] - poses[0, :2])))


def _displacement_factor(poses: np.ndarray) -> float:
    """min(1, net displacement / :data:`DISPLACEMENT_REF_M`): 0 for a run that ends where it
    started (a LookUp at its limit, turning on the spot), 1 for one that got a metre away."""
    return min(1.0, _net_displacement(poses) / DISPLACEMENT_REF_M)


def _option_segments(rec: Mapping) -> list[tuple[int, int, int]]:
    """``(option, first step, end step)`` of each maximal run of steps of one option (option -1
    excluded) of an episode record."""
    acts = rec.get("actions") or []
    opts = _options(rec, len(acts))
    out, t = [], 0
    while t < len(opts):
        u = t
        while u < len(opts) and opts[u] == opts[t]:
            u += 1
        if opts[t] >= 0:
            out.append((opts[t], t, u))
        t = u
    return out


def subpolicy_consistency(records, num_actions: int = NUM_ACTIONS) -> dict:
    """How consistently each sub-policy behaves across scenes *and goes somewhere*, in [0, 1].

    For each sub-policy ``k`` and scene ``s``, ``P_k,s`` is the distribution of the primitive
    actions ``k`` chose in ``s`` (normalised counts over the action set), and::

        action_consistency_k = 1 - mean over scene pairs (s, s') of JSD(P_k,s || P_k,s')
        displacement_k       = mean over scenes s of min(1, d_k,s / DISPLACEMENT_REF_M)
        consistency_k        = action_consistency_k * displacement_k

    with the Jensen–Shannon divergence in bits (so the first lies in [0, 1]) and ``d_k,s`` the
    net distance in metres between where ``k``'s run in ``s`` started and ended (for episode
    records: of each of ``k``'s stretches of control, averaged weighted by their steps).
    ``action_consistency`` alone measures *what* a sub-policy does; it rates a no-op as
    perfectly consistent (pressing LookUp at its limit, or turning on the spot, is the same
    action in every scene). Weighting it by displacement gives such a sub-policy 0, and a skill
    scores high only if it is the same in every room and carries the agent at least
    ``DISPLACEMENT_REF_M`` away. Fewer than two scenes with actions give NaN for both; records
    without poses give a NaN ``displacement`` and ``consistency``.

    ``records`` is either ``{(k, scene): record}`` (each sub-policy run alone: every action of the
    record counts for ``k``) or a list of ordinary episode records, whose steps are attributed to
    ``record["options"][t]`` (steps with option -1 are ignored).

    Returns ``{"subpolicies": {k: {"distributions": {scene: array}, "counts": {scene: array},
    "consistency": float, "action_consistency": float, "displacement": float, "mean_jsd": float,
    "n_scenes": int}}, "mean_consistency": float, "action_names": [...]}``; ``mean_consistency``
    averages the non-NaN (displacement-weighted) scores.
    """
    counts: dict[int, dict[str, np.ndarray]] = defaultdict(dict)
    moved: dict[int, dict[str, list]] = defaultdict(lambda: defaultdict(list))  # k -> scene -> [(factor, steps)]
    no_poses: set[int] = set()

    def add(k, sid, acts):
        c = _action_counts(acts, num_actions)
        prev = counts[k].get(sid)
        counts[k][sid] = c if prev is None else prev + c

    def add_moves(k, sid, poses, steps):
        if len(poses) != steps + 1:
            no_poses.add(k)
        else:
            moved[k][sid].append((_displacement_factor(poses), steps))

    if isinstance(records, Mapping):
        for (k, s), rec in records.items():
            acts = rec.get("actions") or []
            add(int(k), _scene_id(s), acts)
            add_moves(int(k), _scene_id(s), _poses(rec), len(acts))
    else:
        for rec in records:
            acts = rec.get("actions") or []
            poses = _poses(rec)
            for o, a, b in _option_segments(rec):
                add(o, str(rec.get("scene")), acts[a:b])
                add_moves(o, str(rec.get("scene")), poses[a:b + 1] if len(poses) == len(acts) + 1 else poses[:0], b - a)
    out: dict[int, dict] = {}
    for k in sorted(counts):
        cs = {s: c for s, c in sorted(counts[k].items()) if c.sum() > 0}
        dists = {s: c / c.sum() for s, c in cs.items()}
        names = list(dists)
        pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
        if pairs:
            mean_jsd = float(np.mean([_jsd(dists[a], dists[b]) for a, b in pairs]))
            action_score = 1.0 - mean_jsd
        else:
            mean_jsd, action_score = float("nan"), float("nan")
        per_scene = [np.average([f for f, _ in moved[k][s]], weights=[max(n, 1) for _, n in moved[k][s]])
                     for s in names if moved[k].get(s)]
        disp = float(np.mean(per_scene)) if per_scene and k not in no_poses else float("nan")
        out[k] = {"distributions": dists, "counts": cs, "consistency": action_score * disp,
                  "action_consistency": action_score, "displacement": disp, "mean_jsd": mean_jsd,
                  "n_scenes": len(dists)}
    valid = [v["consistency"] for v in out.values() if not math.isnan(v["consistency"])]
    return {
        "subpolicies": out,
        "mean_consistency": float(np.mean(valid)) if valid else float("nan"),
        "action_names": list(ACTION_NAMES[:num_actions]),
    }


def plot_action_distributions(records_or_result, num_actions: int = NUM_ACTIONS) -> Figure:
    """Per sub-policy, its primitive-action distribution in each scene (grouped bars), titled
    with its consistency score. Accepts what :func:`subpolicy_consistency` accepts, or its result.
    """
    res = records_or_result
    if not (isinstance(res, Mapping) and "subpolicies" in res):
        res = subpolicy_consistency(records_or_result, num_actions=num_actions)
    subs = res["subpolicies"]
    if not subs:
        raise ValueError("plot_action_distributions: no sub-policy actions")
    names = res["action_names"]
    ks = sorted(subs)
    ncol = min(4, len(ks))
    nrow = math.ceil(len(ks) / ncol)
    fig = _new_figure(3.3 * ncol, 2.6 * nrow + 0.6)
    scenes_all = sorted({s for k in ks for s in subs[k]["distributions"]})
    shades = {s: i for i, s in enumerate(scenes_all)}
    for i, k in enumerate(ks):
        ax = fig.add_subplot(nrow, ncol, i + 1)
        dists = subs[k]["distributions"]
        m = max(len(dists), 1)
        width = 0.8 / m
        base = np.array(to_rgb(subpolicy_color(k)))
        for j, (s, p) in enumerate(dists.items()):
            f = 0.45 + 0.55 * (shades[s] / max(len(scenes_all) - 1, 1))
            col = tuple(1 - f * (1 - base))
            x = np.arange(len(names)) - 0.4 + width * (j + 0.5)
            ax.bar(x, p, width=width, color=col, edgecolor="black", linewidth=0.3, label=s, gid="bar")
        score = subs[k]["consistency"]
        ax.set_title(f"sub-policy {k}: consistency {score:.2f}" if not math.isnan(score)
                     else f"sub-policy {k}", fontsize=9, color=subpolicy_color(k))
        ax.set_xticks(np.arange(len(names)))
        ax.set_xticklabels([n.replace("Rotate", "Rot").replace("Move", "Mv") for n in names], fontsize=7,
                           rotation=30)
        ax.set_ylim(0, 1.0)
        ax.tick_params(axis="y", labelsize=7)
        if i % ncol == 0:
            ax.set_ylabel("fraction of steps", fontsize=8)
        if i == 0 and len(scenes_all) <= 8:
            ax.legend(fontsize=6, title="scene", title_fontsize=6)
    mc = res["mean_consistency"]
    fig.suptitle("Primitive actions of each sub-policy across scenes"
                 + (f" (mean consistency {mc:.2f})" if not math.isnan(mc) else ""), fontsize=11)
    return fig
