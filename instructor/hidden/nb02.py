"""Hidden tests of notebook 2 (shortest paths and SPL)."""

from __future__ import annotations

from instructor.hidden import hidden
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
