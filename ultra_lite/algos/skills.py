"""What each sub-policy of a θ does when it runs alone: the skill report's measurement (the
paper's Figure 4 as numbers).

A sub-policy sees the observation only (the frozen features of the pose), never the goal, so it
can be run on its own: from a pose, draw a move from its softmax, step the pose lattice, repeat.
:class:`SkillProbe` fixes, once, the poses every θ is measured on, all drawn from a random stream
of its own (``seeded(SKILL_SEED, STREAM_SKILLS, ...)``), the same for every run and seed:

* **probe poses**: ``probes_per_scene`` reachable poses (any heading and horizon) of each scene;
  a sub-policy's *action mix* is its softmax averaged over them (its expected share of each of
  the five moves: MoveAhead, RotateLeft, RotateRight, LookUp, LookDown);
* **level starts**: ``starts_per_scene`` poses at horizon 0 (how episodes start) of each scene.
  Every sub-policy is run alone from every start, for N steps (the option length, what one option
  runs under the master) and for ``long_steps`` (40) steps, all K sub-policies and all starts in
  one batch. Per sub-policy and horizon: the mean *displacement* (metres, straight line from the
  start to where the run ended), the mean signed *net rotation* (degrees, +45 a RotateLeft, −45 a
  RotateRight, counter-clockwise positive), the *blocked-move share* (of its MoveAhead attempts,
  the share the lattice refused: a wall or furniture ahead), the share of starts it *never left*
  (no step changed the position), and the share that *ended off level* (camera at ±30°).

The default scenes are the 60 meta-test scenes (splits ``train``, ``val`` and ``test``): where
the skills are used. Actions are drawn from a torch generator seeded the same way for every θ, so
a θ's report does not depend on which θ were measured before it.

Classes (:func:`classify`; a sub-policy may have several, e.g. a forward-left arc is a mover and
a left turner):

* **mover**: P(MoveAhead) ≥ :data:`MOVER_P_MOVE` on the probe poses *and* mean
  ``long_steps``-step displacement ≥ :data:`MOVER_DISPLACEMENT_M`;
* **left / right turner**: mean signed net rotation over N steps ≥ +:data:`TURNER_DEG` (left) or
  ≤ −:data:`TURNER_DEG` (right); with N = 4 a pure turner rotates 180°, a uniform policy 0;
* **looker**: P(LookUp) + P(LookDown) ≥ :data:`LOOKER_P_LOOK` on the probe poses *and* its
  N-step runs end with the camera off level on at least :data:`LOOKER_OFF_LEVEL` of the starts
  (looks saturate at ±30°, so a looker is one that leaves the level view and stays off it; one
  that alternates LookUp and LookDown returns to level and is not counted; a uniform policy,
  P(look) = 0.4, is not a looker).

The entropies and the pairwise Jensen–Shannon divergence of :func:`~ultra_lite.algos.reptile.subpolicy_diagnostics`
are reported beside them on the same probe poses; an untrained θ meets their targets too, so they
are no evidence of skills (the classes above are).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
from torch.nn import functional as F

from ultra_lite.agents.core import MOVE_ACTIONS, NUM_MOVES
from ultra_lite.algos.reptile import subpolicy_diagnostics
from ultra_lite.envs.scene_cache import SceneTable
from ultra_lite.runs import seeded
from ultra_lite.world.lattice import GRID, HEADING_STEP_DEG, Action

SKILL_SEED = 0
"""Seed of the report's own random streams (probe poses, starts, the sub-policies' draws)."""
STREAM_SKILLS = 11
"""Stream key of those draws (``seeded(SKILL_SEED, STREAM_SKILLS, i)``)."""
SKILL_SCENES = ("train", "val", "test")
"""The meta-test scenes (60): the splits whose scenes meta-testing trains, validates and tests on."""
STARTS_PER_SCENE = 40
"""Level starts per scene (60 scenes: 2,400 starts)."""
PROBES_PER_SCENE = 20
"""Probe poses per scene (60 scenes: 1,200 poses)."""
LONG_STEPS = 40
"""Steps of the long run alone."""

MOVER_P_MOVE = 0.3
MOVER_DISPLACEMENT_M = 0.5
TURNER_DEG = 60.0
LOOKER_P_LOOK = 0.5
LOOKER_OFF_LEVEL = 0.75
THRESHOLDS = {"mover_p_move": MOVER_P_MOVE, "mover_displacement_m": MOVER_DISPLACEMENT_M,
              "turner_deg": TURNER_DEG, "looker_p_look": LOOKER_P_LOOK, "looker_off_level": LOOKER_OFF_LEVEL}
"""Every threshold of :func:`classify`, as the report records them."""

MOVE_NAMES = tuple(Action(int(a)).name for a in MOVE_ACTIONS)
LEVEL = 1
"""Horizon index of the level view (``world.lattice``: v = 1 is 0°)."""


def scene_list(scenes) -> list[str]:
    """Split names and/or scene ids (a string with commas, or a sequence) -> scene ids, in order,
    without repeats."""
    from ultra_lite.world.splits import SPLIT_NAMES, split_scenes

    items = [s.strip() for s in scenes.split(",")] if isinstance(scenes, str) else [str(s) for s in scenes]
    out: list[str] = []
    for item in items:
        if not item:
            continue
        for sid in (split_scenes(item) if item in SPLIT_NAMES else [item]):
            if sid not in out:
                out.append(sid)
    if not out:
        raise ValueError(f"scenes={scenes!r}: no scene (expected split names such as 'test' or scene ids)")
    return out


class SkillProbe:
    """The fixed poses every θ is measured on (module docstring) and the batched runs alone.

    ``scenes``: split names or scene ids (default: the meta-test scenes); ``encoder``: the frozen
    encoder (None: the kit's, as the envs resolve it)."""

    def __init__(self, scenes=SKILL_SCENES, starts_per_scene: int = STARTS_PER_SCENE,
                 probes_per_scene: int = PROBES_PER_SCENE, long_steps: int = LONG_STEPS, seed: int = SKILL_SEED,
                 encoder=None):
        for name, v in (("starts_per_scene", starts_per_scene), ("probes_per_scene", probes_per_scene),
                        ("long_steps", long_steps)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name}={v!r}: must be an integer of at least 1")
        self.scene_ids = scene_list(scenes)
        self.starts_per_scene, self.probes_per_scene = int(starts_per_scene), int(probes_per_scene)
        self.long_steps, self.seed = int(long_steps), int(seed)
        self.table = SceneTable(self.scene_ids, observation="features", encoder=encoder)
        rng, _ = seeded(self.seed, STREAM_SKILLS, 0)
        starts, probes = [], []
        for s, rt in enumerate(self.table.runtimes):
            poses = rt.graph.poses
            level = np.flatnonzero(poses[:, 3] == LEVEL)
            starts.append(self.table.to_global(s, rng.choice(level, size=self.starts_per_scene,
                                                             replace=len(level) < self.starts_per_scene)))
            probes.append(self.table.to_global(s, rng.choice(len(poses), size=self.probes_per_scene,
                                                             replace=len(poses) < self.probes_per_scene)))
        self.starts = np.concatenate(starts)
        self.probes = np.concatenate(probes)
        all_poses = np.concatenate([rt.graph.poses for rt in self.table.runtimes])
        self.position_m = all_poses[:, :2].astype(np.float64) * GRID
        self.horizon = all_poses[:, 3].astype(np.int64)
        self._probe_x: torch.Tensor | None = None
        self._features: np.ndarray | None = None

    def settings(self) -> dict:
        """What fixes the probe (recorded in the report)."""
        return {"scenes": list(self.scene_ids), "starts_per_scene": self.starts_per_scene,
                "probes_per_scene": self.probes_per_scene, "starts": int(len(self.starts)),
                "probe_poses": int(len(self.probes)), "long_steps": self.long_steps, "seed": self.seed,
                "stream": STREAM_SKILLS}

    def probe_features(self) -> torch.Tensor:
        """``(probe poses, F)`` their frozen features."""
        if self._probe_x is None:
            self._probe_x = torch.from_numpy(self.features()[self.probes])
        return self._probe_x

    def features(self) -> np.ndarray:
        """``(poses of every scene, F)`` float32: the frozen features of every pose under the
        table's global index, gathered once (a run's batch spans all the scenes)."""
        if self._features is None:
            self._features = self.table.features(np.arange(self.table.num_poses))
        return self._features

    @torch.no_grad()
    def measure(self, subpolicies, option_len: int, sample_seed: int = 0) -> dict:
        """Every sub-policy of ``subpolicies`` (an ``agents.hierarchical.SubPolicies``) measured
        and classified -> ``{"subpolicies": [one dict per k], "counts": {...}, "diagnostics": {...}}``.

        ``option_len``: N, the short run's length. ``sample_seed``: the draws' stream (every θ
        measured with the same value gets the same draws for the same logits)."""
        if option_len < 1:
            raise ValueError(f"option_len={option_len!r}: must be at least 1")
        x = self.probe_features()
        probs = torch.softmax(subpolicies(x), -1)  # (P, K, 5)
        mix = probs.mean(0).numpy()  # (K, 5)
        diag = subpolicy_diagnostics(subpolicies, x)
        short, long = self.run_alone(subpolicies, (int(option_len), self.long_steps), sample_seed)
        subs = []
        for k in range(subpolicies.num_options):
            rec = {"k": k, "action_mix": {n: float(mix[k, i]) for i, n in enumerate(MOVE_NAMES)},
                   "entropy_nats": float(diag["entropy"][k]),
                   f"steps_{int(option_len)}": {m: finite_or_none(float(v[k])) for m, v in short.items()},
                   f"steps_{self.long_steps}": {m: finite_or_none(float(v[k])) for m, v in long.items()}}
            rec["classes"] = classify(rec["action_mix"], rec[f"steps_{int(option_len)}"],
                                      rec[f"steps_{self.long_steps}"])
            subs.append(rec)
        return {"option_len": int(option_len), "long_steps": self.long_steps, "subpolicies": subs,
                "counts": class_counts(subs),
                "diagnostics": {"mean_entropy_nats": diag["mean_entropy"], "pairwise_jsd_bits": diag["pairwise_jsd"]}}

    def run_alone(self, subpolicies, horizons: Sequence[int], sample_seed: int = 0) -> list[dict]:
        """Each of the K sub-policies run alone from every start, all at once; the statistics
        (module docstring) after each of ``horizons`` steps -> one dict per horizon of ``(K,)``
        arrays: ``displacement_m``, ``net_rotation_deg``, ``blocked_move_share`` (NaN where no
        MoveAhead was tried), ``never_left_share``, ``off_level_share``, ``move_ahead_share``
        (of the steps taken)."""
        K, S = subpolicies.num_options, len(self.starts)
        _, gen = seeded(self.seed, STREAM_SKILLS, 1, int(sample_seed))
        cdf = HeadCache(subpolicies, self.features())
        g = np.tile(self.starts, (K, 1))  # (K, S) global pose index of each run
        start_pos = self.position_m[g]
        rot = np.zeros((K, S), dtype=np.int64)
        tried = np.zeros((K, S), dtype=np.int64)
        blocked = np.zeros((K, S), dtype=np.int64)
        left = np.zeros((K, S), dtype=bool)
        out: dict[int, dict] = {}
        last = max(horizons)
        moves = np.asarray(MOVE_ACTIONS, dtype=np.int64)
        for t in range(1, last + 1):
            u = torch.rand((K, S, 1), generator=gen).numpy()
            a = np.minimum((cdf.cdf(g) < u).sum(-1), len(moves) - 1)  # inverse-CDF draw from each head's softmax
            action = moves[a]
            rot += (action == Action.RotateLeft).astype(np.int64) - (action == Action.RotateRight)
            ahead = action == Action.MoveAhead
            tried += ahead
            blocked += self.table.collided[g, action]
            g = self.table.next_pose[g, action]
            left |= np.any(self.position_m[g] != start_pos, axis=-1)
            if t in horizons:
                disp = np.linalg.norm(self.position_m[g] - start_pos, axis=-1)
                n_tried = tried.sum(1)
                out[t] = {
                    "displacement_m": disp.mean(1),
                    "net_rotation_deg": rot.mean(1) * HEADING_STEP_DEG,
                    "blocked_move_share": np.where(n_tried > 0, blocked.sum(1) / np.maximum(n_tried, 1), np.nan),
                    "never_left_share": (~left).mean(1),
                    "off_level_share": (self.horizon[g] != LEVEL).mean(1),
                    "move_ahead_share": tried.sum(1) / (S * t),
                }
        return [out[int(h)] for h in horizons]


class HeadCache:
    """Each sub-policy's move distribution at the poses its runs visit, computed once a (head,
    pose) pair: a head's output depends on the pose's features only, and runs alone revisit poses
    (all K start at the same poses; a turner or a looker visits at most 24 poses a start)."""

    def __init__(self, subpolicies, features: np.ndarray):
        self.sub, self.features = subpolicies, features
        K, P = subpolicies.num_options, len(features)
        self.P = P
        self.done = np.zeros(K * P, dtype=bool)  # index k * P + pose
        self.values = np.zeros((K * P, NUM_MOVES), dtype=np.float32)

    @torch.no_grad()
    def _fill(self, k: int, rows: np.ndarray) -> None:
        sp, H = self.sub, self.sub.hidden
        x = torch.from_numpy(np.take(self.features, rows, axis=0))
        hidden = F.relu(torch.addmm(sp.b1[k * H:(k + 1) * H], x, sp.w1[:, k * H:(k + 1) * H]))
        logits = torch.addmm(sp.b2[k], hidden, sp.w2[k])
        self.values[k * self.P + rows] = torch.softmax(logits, -1).cumsum(-1).numpy()
        self.done[k * self.P + rows] = True

    def cdf(self, g: np.ndarray) -> np.ndarray:
        """``g (K, S)`` global pose indices (row k: head k's runs) -> ``(K, S, 5)`` the cumulative
        move probabilities of head k at each."""
        flat = g + (np.arange(g.shape[0]) * self.P)[:, None]
        need = flat[~self.done[flat]]
        if len(need):
            need = np.unique(need)
            heads = need // self.P
            for k in np.unique(heads):
                self._fill(int(k), need[heads == k] - k * self.P)
        return np.take(self.values, flat, axis=0)


def classify(action_mix: dict, short: dict, long: dict) -> list[str]:
    """The classes (module docstring) of one sub-policy from its action mix on the probe poses and
    its N-step (``short``) and long runs' statistics -> a sorted subset of ``["left_turner",
    "looker", "mover", "right_turner"]`` (empty: none)."""
    out = []
    if action_mix["MoveAhead"] >= MOVER_P_MOVE and long["displacement_m"] >= MOVER_DISPLACEMENT_M:
        out.append("mover")
    if short["net_rotation_deg"] >= TURNER_DEG:
        out.append("left_turner")
    if short["net_rotation_deg"] <= -TURNER_DEG:
        out.append("right_turner")
    if (action_mix["LookUp"] + action_mix["LookDown"] >= LOOKER_P_LOOK
            and short["off_level_share"] >= LOOKER_OFF_LEVEL):
        out.append("looker")
    return sorted(out)


CLASSES = ("mover", "left_turner", "right_turner", "looker")


def class_counts(subs: list[dict]) -> dict:
    """How many sub-policies of a θ are in each class (and in none)."""
    counts = {c: sum(c in s["classes"] for s in subs) for c in CLASSES}
    counts["none"] = sum(not s["classes"] for s in subs)
    return counts


def summary_line(measured: dict) -> str:
    """One line of a θ's counts, e.g. ``2 movers, 1 left, 1 right, 0 lookers (of 7)``."""
    c = measured["counts"]
    return (f"{c['mover']} movers, {c['left_turner']} left, {c['right_turner']} right, {c['looker']} lookers "
            f"(of {len(measured['subpolicies'])})")


def finite_or_none(v: float):
    """``v`` for JSON: None where it is NaN."""
    return None if isinstance(v, float) and math.isnan(v) else v
