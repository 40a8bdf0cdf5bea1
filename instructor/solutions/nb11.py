"""Solutions to notebook 11 (the 3D viewer)."""

from __future__ import annotations

import math


def record_from_actions(graph, start, actions):
    """graph: a PoseGraph; start: a pose index; actions: list of ints. Returns a dict."""
    idx = int(start)
    poses = [graph.pose_tuple(idx)]
    for a in actions:
        idx = int(graph.next_pose[idx, a])
        poses.append(graph.pose_tuple(idx))
    return {"poses": poses, "actions": [int(a) for a in actions]}


def path_length_m(record):
    """record: a dict with "poses" [(x, y, heading, horizon), ...]. Returns metres (a float)."""
    poses = record["poses"]
    return float(sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(poses, poses[1:])))


def metres_ahead(n, heading):
    """n MoveAhead steps without a collision at heading (degrees, a multiple of 45). Returns the metres travelled (a float)."""
    import math

    step = 0.25 * (math.sqrt(2) if heading % 90 == 45 else 1.0)
    return n * step
