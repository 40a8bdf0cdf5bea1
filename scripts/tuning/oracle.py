"""Headroom of the object-goal task: random moves, Done exactly when the env would call it a success.

    python scripts/tuning/oracle.py      # docs/tuning.md, "Reference points"
"""

import numpy as np

from ultra_lite.envs.batched import BatchedObjectGoalEnv
from ultra_lite.envs.tasks import load_episodes
from ultra_lite.world.lattice import Action

episodes = load_episodes("val")
for cap in (50, 100):
    env = BatchedObjectGoalEnv(num_envs=32, seed=0, max_steps=cap, episodes=episodes)
    env.reset()
    rng = np.random.default_rng(0)
    success, steps = [], []
    while not env.exhausted:
        index = env.episode_index.copy()
        actions = rng.integers(0, 5, env.num_envs)
        for k in range(env.num_envs):
            if env.goals.is_success(env.core.starts[k], int(env.core.pose[k])):
                actions[k] = Action.Done
        _, _, terminated, truncated, info = env.step(actions)
        for k in np.flatnonzero((terminated | truncated) & (index >= 0)):
            success.append(info["success"][k])
            steps.append(info["episode_steps"][k])
    print(cap, "oracle-random-walk success", np.mean(success), "mean steps", np.mean(steps), len(success))
