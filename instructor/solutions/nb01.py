"""Solutions to notebook 01 (the environment)."""

from __future__ import annotations

from ultra_lite.world.lattice import HEADING_STEPS, Action, LatticePose


def apply_action(pose, action):
    """pose: LatticePose(i, j, h, v); action: an Action (or int). Returns a LatticePose."""
    i, j, h, v = pose
    a = Action(action)
    if a == Action.MoveAhead:
        di, dj = HEADING_STEPS[h]
        return LatticePose(i + di, j + dj, h, v)
    if a == Action.RotateLeft:
        return LatticePose(i, j, (h + 1) % 8, v)
    if a == Action.RotateRight:
        return LatticePose(i, j, (h - 1) % 8, v)
    if a == Action.LookUp:
        return LatticePose(i, j, h, max(v - 1, 0))
    if a == Action.LookDown:
        return LatticePose(i, j, h, min(v + 1, 2))
    return LatticePose(i, j, h, v)


def pose_from_index(positions, index):
    """positions: (N, 2) int array of grid cells; index: a pose index. Returns (x, y, heading, horizon)."""
    k, rest = divmod(int(index), 24)
    h, v = divmod(rest, 3)
    i, j = positions[k]
    return (int(i) * 0.25, int(j) * 0.25, 45 * h, (-30, 0, 30)[v])


def run_random_episodes(env, num_episodes, seed):
    """Returns a list of num_episodes dicts with keys return, steps, success, truncated."""
    env.action_space.seed(seed)
    episodes = []
    for n in range(num_episodes):
        obs, info = env.reset(seed=seed) if n == 0 else env.reset()
        ret, steps = 0.0, 0
        while True:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            ret += float(reward)
            steps += 1
            if terminated or truncated:
                break
        episodes.append({"return": ret, "steps": steps, "success": bool(info.get("success", False)),
                         "truncated": bool(truncated)})
    return episodes


def turns_to_face(h_from, h_to):
    """h_from, h_to: heading indices 0-7 (45° apart). Returns the fewest Rotate actions (an int)."""
    d = (int(h_to) - int(h_from)) % 8
    return min(d, 8 - d)
