"""Success and SPL, in one place, with the path-length convention stated once.

Conventions (SAVN's, which ULTRA follows; ``reference/paper_tables.json``):

* ``L`` — the optimal path length of an episode — counts **poses on the shortest path, start
  included**. From a start ``a`` actions away from the nearest success pose, ``L = a + 1``.
  The "L ≥ 5" bucket of Tables 1 and 2 uses this count.
* ``p`` — the agent's path length — counts the **actions it took, Done included**. An optimal
  agent takes ``a`` moves and then Done, so ``p = a + 1 = L`` and its SPL is exactly 1.
* SPL = (1/N) Σ S_i · l_i / max(p_i, l_i) (the paper's footnote), with ``l_i = L_i``.

Everything is reported in percent, as the paper's tables.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

LONG_HORIZON = 5
"""The paper's long-horizon bucket: episodes with L >= 5."""


def path_length_from_actions(num_actions: int) -> int:
    """L from the fewest actions to a success pose (poses on the path, start included)."""
    if num_actions < 0:
        raise ValueError(f"num_actions={num_actions}: a target that cannot be reached has no L")
    return int(num_actions) + 1


def spl_term(success: bool, shortest: int, taken: int) -> float:
    """One episode's S·l/max(p, l)."""
    if shortest <= 0:
        raise ValueError(f"shortest={shortest}: L counts poses and is at least 1")
    if taken < 0:
        raise ValueError(f"taken={taken}: an episode takes at least 0 actions")
    return float(success) * shortest / max(taken, shortest)


def summarize(records: Iterable[Mapping]) -> dict:
    """Success and SPL in percent, on all episodes and on L >= 5.

    Each record needs ``success`` (bool), ``L`` (poses, start included) and ``steps`` (actions
    taken, Done included). Returns ``success_all, spl_all, success_l5, spl_l5, n_all, n_l5``.
    """
    recs = list(records)
    succ = np.array([bool(r["success"]) for r in recs], dtype=float)
    spl = np.array([spl_term(r["success"], int(r["L"]), int(r["steps"])) for r in recs], dtype=float)
    long = np.array([int(r["L"]) >= LONG_HORIZON for r in recs], dtype=bool)

    def pct(x: np.ndarray) -> float:
        return float(100.0 * x.mean()) if x.size else float("nan")

    return {
        "success_all": pct(succ),
        "spl_all": pct(spl),
        "success_l5": pct(succ[long]),
        "spl_l5": pct(spl[long]),
        "n_all": len(recs),
        "n_l5": int(long.sum()),
    }


def summarize_by(records: Iterable[Mapping], key: str) -> dict[str, dict]:
    """:func:`summarize` per value of ``key`` (e.g. ``"category"``)."""
    groups: dict[str, list] = {}
    for r in records:
        groups.setdefault(str(r[key]), []).append(r)
    return {k: summarize(v) for k, v in sorted(groups.items())}
