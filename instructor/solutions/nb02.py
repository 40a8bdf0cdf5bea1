"""Solutions to notebook 02 (shortest paths, Success and SPL)."""

from __future__ import annotations

from collections import deque

import numpy as np


def bfs_distances(next_pose, start):
    """next_pose: (P, 6) int array; start: a pose index. Returns (P,) int distances, -1 if unreachable."""
    dist = np.full(len(next_pose), -1, dtype=np.int64)
    dist[start] = 0
    queue = deque([int(start)])
    while queue:
        u = queue.popleft()
        for w in next_pose[u]:
            if dist[w] < 0:
                dist[w] = dist[u] + 1
                queue.append(int(w))
    return dist


def spl_percent(records):
    """records: list of dicts with success, L, steps. Returns SPL in percent (a float)."""
    terms = [float(r["success"]) * r["L"] / max(r["steps"], r["L"]) for r in records]
    return 100.0 * float(np.mean(terms))


def episode_L(next_pose, start, success):
    """next_pose: (P, 6) int array; start: a pose index; success: (P,) bool mask. Returns L (an int), -1 if unreachable."""
    dist = np.full(len(next_pose), -1, dtype=np.int64)
    dist[start] = 0
    queue = deque([int(start)])
    while queue:
        u = queue.popleft()
        if success[u]:
            return int(dist[u]) + 1
        for w in next_pose[u]:
            if dist[w] < 0:
                dist[w] = dist[u] + 1
                queue.append(int(w))
    return -1


def spl_of_detour_agent(success_rate, detour):
    """An agent that succeeds on a fraction success_rate of the episodes and always walks detour × L steps. Returns its SPL in percent (a float)."""
    return 100.0 * success_rate / max(detour, 1.0)
