"""Checks for notebook 11 (the 3D viewer)."""

from __future__ import annotations

import numpy as np

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.reference import Reference

solution = Reference("nb11")


def _walks(seed: int = 0, scenes=("kitchen_00", "bathroom_02"), lengths=(0, 1, 25)):
    """Random walks: for each scene, a start and random actions of each length, drawn from ``seed``."""
    from ultra_lite.world.graph import pose_graph

    rng = np.random.default_rng(seed)
    out = []
    for sid in scenes:
        graph = pose_graph(sid)
        for n in lengths:
            start = int(rng.integers(graph.num_poses))
            actions = rng.integers(0, 6, n).tolist()
            out.append((sid, graph, start, actions))
    return out


def check_record_from_actions(record_from_actions, walks=None, name: str = "check_record_from_actions") -> CheckResult:
    """Random walks in two scenes against the reference's record; the hidden test draws the walks
    (:func:`_walks` at its own seed, scenes and lengths)."""
    g = Grader(name, record_from_actions, forbid=(solution.record_from_actions,))
    with g:
        for sid, graph, start, actions in (_walks() if walks is None else walks):
            case = f"record_from_actions(graph of {sid}, start={start}, {len(actions)} actions)"
            got = g.call(graph, start, list(actions), copy_inputs=False)
            want = solution.record_from_actions(graph, start, actions)
            g.true(isinstance(got, dict) and "poses" in got and "actions" in got, case,
                   f"expected a dict with 'poses' and 'actions', got {got!r}")
            g.equal(len(got["poses"]), len(want["poses"]), case + ": number of poses (start included)")
            for t, (a, b) in enumerate(zip(got["poses"], want["poses"])):
                try:
                    a = tuple(float(c) for c in a)
                except (TypeError, ValueError):
                    g.fail(f"{case}: pose {t} — expected (x, y, heading, horizon), got {a!r}")
                g.close(a, tuple(float(c) for c in b), f"{case}: pose {t}")
            g.equal([int(a) for a in got["actions"]], want["actions"], case + ": actions")
    return g.result()


def check_path_length_m(path_length_m) -> CheckResult:
    records = [("a straight line of 4 steps east", {"poses": [(0.25 * i, 1.0, 0, 0) for i in range(5)]}),
               ("rotations only", {"poses": [(1.0, 1.0, 45 * i, 0) for i in range(6)]}),
               ("one diagonal step", {"poses": [(1.0, 1.0, 45, 0), (1.25, 1.25, 45, 0)]}),
               ("a start alone", {"poses": [(2.0, 2.0, 0, 0)]})]
    g = Grader("check_path_length_m", path_length_m, forbid=(solution.path_length_m,))
    records += [(f"a random walk in {sid}", solution.record_from_actions(graph, start, actions))
                for sid, graph, start, actions in _walks()[2::3]]
    with g:
        for name, rec in records:
            g.close(g.call(rec), solution.path_length_m(rec), f"path_length_m({name})")
    return g.result()


def check_metres_ahead(metres_ahead) -> CheckResult:
    """11.3 (predict, then run): the formula at fixed inputs against the reference's, then against a run."""
    g = Grader("check_metres_ahead", metres_ahead, forbid=(solution.metres_ahead,))
    with g:
        for args in [(0, 0), (4, 0), (4, 45), (3, 90), (10, 135), (7, 315), (1, 270)]:
            case = f"metres_ahead{args}"
            got = g.call(*args)
            g.close(float(got), solution.metres_ahead(*args), case, rtol=1e-6, atol=1e-9)
        import math

        from ultra_lite.world.lattice import HEADING_STEPS

        for n, h in ((6, 1), (5, 2), (9, 7)):  # the run: n lattice steps along HEADING_STEPS[h], 0.25 m a cell
            i = j = 0
            for _ in range(n):
                i, j = i + HEADING_STEPS[h][0], j + HEADING_STEPS[h][1]
            measured = 0.25 * math.hypot(i, j)
            g.close(float(g.call(n, 45 * h)), measured, f"your prediction against {n} steps walked at {45 * h}°")
    return g.result()
