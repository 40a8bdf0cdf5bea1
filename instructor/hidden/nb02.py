"""Hidden tests of notebook 2 (shortest paths and SPL)."""

from __future__ import annotations

import numpy as np

from instructor.hidden import Policy, hidden, solution
from instructor.hidden._common import as_float, rng
from ultra_lite.exercises.grading import Grader


@hidden("02", "spl_percent")
def spl_percent(student, seed):
    """100 · mean(S · L / max(P, L)) over random records, lucky short paths included."""
    r = rng(seed, "spl_percent")
    g = Grader("hidden spl_percent", student)
    with g:
        for c in range(6):
            recs = [{"success": bool(r.random() < 0.5), "L": int(r.integers(1, 25)), "steps": int(r.integers(1, 120))}
                    for _ in range(int(r.integers(1, 60)))]
            want = 100.0 * sum(float(x["success"]) * x["L"] / max(x["steps"], x["L"]) for x in recs) / len(recs)
            got = as_float(g, g.call([dict(x) for x in recs]), f"case {c}")
            g.close(got, want, f"random records {c} ({len(recs)} episodes)")
    return g.result()


@hidden("02", "spl_of_detour_agent", policy=Policy())
def spl_of_detour_agent(student, seed):
    """2.4 (predict, then run): random inputs, the reference computed after the answer."""
    r = rng(seed, "spl_of_detour_agent")
    g = Grader("hidden spl_of_detour_agent", student)
    with g:
        for c in range(8):
            args = (float(r.uniform(0, 1)), float(r.uniform(0.3, 5)))
            case = f"random case {c} {args}"
            got = g.call(*args)
            want = solution("02").spl_of_detour_agent(*args)
            g.close(float(got), want, case, rtol=1e-7, atol=1e-9)
    return g.result()


def random_table(r):
    """A random transition table (P, 6) with self-loops (30 % of the moves) and poses never entered
    from below (those at and above a random ``reach``), and a random start."""
    P = int(r.integers(2, 300))
    reach = int(r.integers(1, P + 1))
    nxt = np.where(r.random((P, 6)) < 0.3, np.arange(P)[:, None], r.integers(0, reach, size=(P, 6)))
    return nxt, int(r.integers(P))


@hidden("02", "bfs_distances")
def bfs_distances(student, seed):
    """Random transition tables (self-loops, unreachable poses), random starts."""
    r = rng(seed, "bfs_distances")
    g = Grader("hidden bfs_distances", student)
    with g:
        for c in range(6):
            nxt, start = random_table(r)
            P = len(nxt)
            got = g.call(nxt.copy(), start)
            g.equal(np.asarray(got, dtype=np.int64), solution("02").bfs_distances(nxt, start), f"random table {c} ({P} poses)")
    return g.result()


@hidden("02", "episode_L")
def episode_L(student, seed):
    """Random transition tables and success masks: several success poses, starts on one, none
    reachable; the reference computed after the answer."""
    r = rng(seed, "episode_L")
    g = Grader("hidden episode_L", student)
    with g:
        for c in range(10):
            nxt, start = random_table(r)
            P = len(nxt)
            mask = np.zeros(P, dtype=bool)
            mask[r.integers(0, P, size=int(r.integers(0, 6)))] = True
            if c == 0:
                mask[start] = True  # a start on a success pose
            got = g.call(nxt.copy(), start, mask.copy())
            want = solution("02").episode_L(nxt, start, mask)
            got = int(got) if isinstance(got, (int, np.integer)) else got
            g.equal(got, want, f"random table {c} ({P} poses, {int(mask.sum())} success poses, start {start})")
    return g.result()
