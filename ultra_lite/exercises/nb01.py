"""Checks for notebook 01 (the environment)."""

from __future__ import annotations

import numpy as np

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.reference import Reference
from ultra_lite.world.lattice import Action, LatticePose

solution = Reference("nb01")


def check_apply_action(apply_action) -> CheckResult:
    """Every action from poses that exercise the heading wrap (h = 0, 7) and both horizon limits."""
    g = Grader("check_apply_action", apply_action, forbid=(solution.apply_action,))
    poses = [LatticePose(4, 5, 0, 1), LatticePose(4, 5, 7, 0), LatticePose(-2, 3, 3, 2), LatticePose(0, 0, 5, 1),
             LatticePose(7, 1, 1, 0), LatticePose(7, 1, 6, 2)]
    with g:
        for pose in poses:
            for a in Action:
                got = g.call(pose, a)
                want = solution.apply_action(pose, a)
                try:
                    got_t = tuple(int(c) for c in got)
                except (TypeError, ValueError):
                    g.fail(f"apply_action({tuple(pose)}, {a.name}) — expected a LatticePose, got {got!r}")
                g.equal(got_t, tuple(want), f"apply_action({tuple(pose)}, Action.{a.name})")
    return g.result()


def check_pose_from_index(pose_from_index) -> CheckResult:
    """Pose indices spread over two scenes' graphs, compared with ``graph.pose_tuple``."""
    from ultra_lite.world.graph import PoseGraph, pose_graph

    g = Grader("check_pose_from_index", pose_from_index,
               forbid=(PoseGraph.pose_tuple, PoseGraph.index, solution.pose_from_index))
    with g:
        for sid in ("kitchen_00", "bedroom_03"):
            graph = pose_graph(sid)
            for idx in np.linspace(0, graph.num_poses - 1, 9).astype(int).tolist() + [25, 50]:
                got = g.call(graph.positions, idx)
                want = graph.pose_tuple(idx)
                try:
                    got_t = tuple(float(c) for c in got)
                except (TypeError, ValueError):
                    g.fail(f"pose_from_index(positions of {sid}, {idx}) — expected a tuple of 4 numbers, got {got!r}")
                g.close(got_t, tuple(float(c) for c in want), f"pose_from_index(positions of {sid}, {idx})")
    return g.result()


def check_run_random_episodes(run_random_episodes, scenes=("kitchen_00", "kitchen_01"), num_episodes: int = 5,
                              seed: int = 7, name: str = "check_run_random_episodes") -> CheckResult:
    """Five episodes of ``UltraLite/ObjectGoal-v1`` in two kitchens, seed 7, against the reference loop
    (the hidden test draws the scenes, the number of episodes and the seed)."""
    import gymnasium as gym

    import ultra_lite  # noqa: F401 - registers the envs

    def make():
        return gym.make("UltraLite/ObjectGoal-v1", scenes=list(scenes))

    g = Grader(name, run_random_episodes, forbid=(solution.run_random_episodes,))
    call = f"run_random_episodes(env of {', '.join(scenes)}, {num_episodes}, seed={seed})"
    with g:
        got = g.call(make(), num_episodes, seed)
        want = solution.run_random_episodes(make(), num_episodes, seed)
        g.true(isinstance(got, list) and len(got) == num_episodes, call,
               f"expected a list of {num_episodes} dicts, got {type(got).__name__} of length "
               f"{len(got) if hasattr(got, '__len__') else '?'}")
        for n, (a, b) in enumerate(zip(got, want)):
            case = f"episode {n} of {call}"
            g.true(isinstance(a, dict) and set(b) <= set(a), case, f"expected a dict with keys {sorted(b)}, got {a!r}")
            g.equal(int(a["steps"]), b["steps"], case + ": steps")
            g.close(float(a["return"]), b["return"], case + ": return")
            g.equal(bool(a["success"]), b["success"], case + ": success")
            g.equal(bool(a["truncated"]), b["truncated"], case + ": truncated")
    return g.result()


def check_turns_to_face(turns_to_face) -> CheckResult:
    """1.4 (derive): the formula at fixed inputs against the reference's."""
    g = Grader("check_turns_to_face", turns_to_face, forbid=(solution.turns_to_face,))
    with g:
        for args in [(0, 0), (0, 1), (0, 4), (0, 7), (3, 6), (6, 1), (7, 2), (5, 5), (2, 7)]:
            case = f"turns_to_face{args}"
            got = g.call(*args)
            g.equal(got if not isinstance(got, bool) else got, solution.turns_to_face(*args), case)
    return g.result()
