"""Checks for notebook 02 (shortest paths, Success and SPL). The expected answers come from the
library itself (``PoseGraph.bfs_from``, ``metrics.summarize``, the frozen episodes); the reference
solutions in ``solutions/nb02.py`` agree with them (``tests/test_exercises.py``)."""

from __future__ import annotations

import numpy as np

from ultra_lite.exercises.grading import CheckResult, Grader
from ultra_lite.exercises.reference import Reference

solution = Reference("nb02")


def check_bfs_distances(bfs_distances) -> CheckResult:
    """Three starts in each of two scenes, against ``PoseGraph.bfs_from``."""
    from ultra_lite.world.graph import PoseGraph, pose_graph

    g = Grader("check_bfs_distances", bfs_distances,
               forbid=(PoseGraph.bfs_from, PoseGraph.distance_to, PoseGraph.shortest_path, solution.bfs_distances))
    with g:
        for sid in ("kitchen_00", "bathroom_02"):
            graph = pose_graph(sid)
            for start in (0, graph.num_poses // 2, graph.num_poses - 1):
                got = g.call(graph.next_pose, start)
                g.equal(got, graph.bfs_from(start).astype(np.int64),
                        f"bfs_distances(next_pose of {sid}, start={start})")
    return g.result()


def check_spl_percent(spl_percent) -> CheckResult:
    """Hand-made records (optimal, detour, failure, a path shorter than L) and 200 random ones."""
    from ultra_lite.envs.metrics import spl_term, summarize, summarize_by

    rng = np.random.default_rng(0)
    random_records = [{"success": bool(rng.random() < 0.4), "L": int(rng.integers(1, 20)),
                       "steps": int(rng.integers(1, 101))} for _ in range(200)]
    cases = [
        ("one optimal episode", [{"success": True, "L": 6, "steps": 6}]),
        ("a detour twice as long", [{"success": True, "L": 6, "steps": 12}]),
        ("optimal, detour, failure", [{"success": True, "L": 3, "steps": 3}, {"success": True, "L": 6, "steps": 12},
                                      {"success": False, "L": 8, "steps": 100}]),
        ("a lucky path shorter than L (SPL stays at most 1)", [{"success": True, "L": 5, "steps": 3}]),
        ("200 random records", random_records),
    ]
    g = Grader("check_spl_percent", spl_percent, forbid=(summarize, summarize_by, spl_term, solution.spl_percent))
    with g:
        for name, recs in cases:
            got = g.call(recs)
            g.close(got, summarize(recs)["spl_all"], f"spl_percent({name})")
    return g.result()


def check_episode_L(episode_L) -> CheckResult:
    """The first 40 fixed validation episodes (ten scenes), against their frozen L, from each
    scene's transition table and the target's success mask; then a start on a success pose (L = 1)
    and a mask no start can reach (−1)."""
    from ultra_lite.envs.success import success_mask
    from ultra_lite.envs.tasks import load_episodes
    from ultra_lite.world.graph import PoseGraph, pose_graph

    g = Grader("check_episode_L", episode_L, forbid=(load_episodes, PoseGraph.bfs_from, PoseGraph.distance_to,
                                                     PoseGraph.steps_to, PoseGraph.shortest_path, solution.episode_L))
    with g:
        for ep in load_episodes("val")[::10][:40]:
            graph = pose_graph(ep.scene)
            mask = success_mask(ep.scene, ep.target)
            got = g.call(graph.next_pose, graph.index(ep.start), mask.copy())
            g.equal(got, ep.L, f"episode_L(next_pose of {ep.scene}, start={ep.start}, success poses of {ep.target!r})")
        nxt = np.array([[1, 0, 0, 0, 0, 0], [2, 1, 0, 1, 1, 1], [2, 2, 2, 2, 2, 2], [3, 3, 3, 3, 3, 3]])
        g.equal(g.call(nxt, 1, np.array([False, True, False, False])), 1, "a start on a success pose")
        g.equal(g.call(nxt, 0, np.array([False, False, False, True])), -1, "a success pose no path reaches")
        g.equal(g.call(nxt, 0, np.array([False, False, True, True])), 3, "the reachable one of two success poses")
    return g.result()


def check_spl_of_detour_agent(spl_of_detour_agent) -> CheckResult:
    """2.4 (predict, then run): the formula at fixed inputs against the reference's, then against a run."""
    g = Grader("check_spl_of_detour_agent", spl_of_detour_agent, forbid=(solution.spl_of_detour_agent,))
    with g:
        for args in [(1.0, 1.0), (0.5, 2.0), (0.35, 1.5), (0.8, 0.5), (0.0, 3.0), (0.25, 4.0)]:
            case = f"spl_of_detour_agent{args}"
            got = g.call(*args)
            g.close(float(got), solution.spl_of_detour_agent(*args), case, rtol=1e-6, atol=1e-9)
        from ultra_lite.envs.metrics import summarize

        for s, detour in ((0.35, 1.5), (0.8, 0.5), (0.5, 4.0)):  # the run: episodes made that way, SPL by the kit
            lengths = [2 * (1 + i % 10) for i in range(200)]
            records = [{"success": i < round(200 * s), "L": L, "steps": round(detour * L)} for i, L in enumerate(lengths)]
            got = g.call(s, detour)
            g.close(float(got), summarize(records)["spl_all"], f"your prediction against summarize() on 200 episodes "
                    f"(success {s}, paths {detour} × L)")
    return g.result()
