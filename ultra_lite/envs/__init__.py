"""Gymnasium envs (image goal, object goal), the batched env, tasks, metrics, the success table, the
per-scene cache (``scene_cache``) and a toy corridor env for quick cells and tests (``toy``)."""

from ultra_lite.envs.tasks import (
    EVAL_MAX_STEPS,
    REWARD_STEP,
    REWARD_SUCCESS,
    TRAIN_MAX_STEPS,
    ImageGoalTask,
    ObjectGoalEpisode,
    load_episodes,
)

IMAGE_GOAL_ID = "UltraLite/ImageGoal-v1"
OBJECT_GOAL_ID = "UltraLite/ObjectGoal-v1"


def success_poses(scene_id: str, target: str) -> list[tuple[float, float, int, int]]:
    """The ``(x, y, heading, horizon)`` poses of a scene where an object-goal Done for ``target``
    succeeds (:func:`ultra_lite.envs.success.success_poses`; imported on first call, so that
    ``import ultra_lite`` stays light)."""
    from ultra_lite.envs.success import success_poses as poses

    return poses(scene_id, target)


def register_envs() -> None:
    """Register both envs with Gymnasium (idempotent). Caps live here, not in the envs; above the
    time limit, ``EpisodeEndGuard`` refuses a step after the episode's end until ``reset()``."""
    import gymnasium as gym
    from gymnasium.envs.registration import WrapperSpec

    guard = WrapperSpec("EpisodeEndGuard", "ultra_lite.envs.nav_env:EpisodeEndGuard", {})
    for env_id, entry in ((IMAGE_GOAL_ID, "ImageGoalEnv"), (OBJECT_GOAL_ID, "ObjectGoalEnv")):
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=f"ultra_lite.envs.nav_env:{entry}", max_episode_steps=TRAIN_MAX_STEPS,
                         additional_wrappers=(guard,))


__all__ = [
    "EVAL_MAX_STEPS", "IMAGE_GOAL_ID", "OBJECT_GOAL_ID", "REWARD_STEP", "REWARD_SUCCESS", "TRAIN_MAX_STEPS",
    "ImageGoalTask", "ObjectGoalEpisode", "load_episodes", "register_envs", "success_poses",
]
