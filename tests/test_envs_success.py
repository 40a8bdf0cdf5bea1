"""The object-goal success table (ultra_lite.envs.success) against the camera's own renders."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ultra_lite.envs import success as S
from ultra_lite.envs import success_poses
from ultra_lite.render.camera import Camera
from ultra_lite.render.labels import MIN_TARGET_PIXELS
from ultra_lite.world.graph import pose_graph
from ultra_lite.world.lattice import VISIBILITY_DISTANCE, to_lattice
from ultra_lite.world.scene import ALL_TARGETS, load_scene

# The smallest rooms of each category (and two more), so that every pose fits in a few seconds.
SIX_SCENES = ["kitchen_03", "living_room_19", "bedroom_06", "bathroom_24", "bathroom_11", "bedroom_15"]
SMALL = "bathroom_24"


@pytest.mark.parametrize("sid", SIX_SCENES)
def test_table_agrees_with_a_label_render_on_every_pose(sid):
    scene, graph = load_scene(sid), pose_graph(sid)
    table = S.success_table(sid)
    assert table.shape == (graph.num_poses, len(ALL_TARGETS)) and table.dtype == bool
    cam = Camera(scene, width=64, height=64)
    instance, depth = cam.render_labels(graph.poses)
    near = depth <= VISIBILITY_DISTANCE + 1e-6
    want = np.zeros_like(table)
    nf = len(scene.furniture)
    for k, obj in enumerate(scene.objects):  # recount pixels per instance, independently
        count = ((instance == nf + k) & near).sum(axis=(1, 2))
        want[:, ALL_TARGETS.index(obj.kind)] |= count >= MIN_TARGET_PIXELS
    assert np.array_equal(table, want)
    absent = [c for c in ALL_TARGETS if c not in scene.target_classes]
    assert not table[:, [ALL_TARGETS.index(c) for c in absent]].any()
    assert table.any(axis=0)[[ALL_TARGETS.index(c) for c in scene.target_classes]].all()


def test_success_poses_show_the_target_in_the_rgb_image_within_the_distance():
    """Recolour one instance at a time to pure red (no other colour of the scene has both green
    and blue at zero) and count its pixels in the RGB render whose depth is within 1.5 m: a pose
    is a success pose for the class iff some instance shows at least MIN_TARGET_PIXELS of them."""
    scene, graph = load_scene(SMALL), pose_graph(SMALL)
    plain = Camera(scene).render_batch(graph.poses)
    assert not ((plain[..., 1] == 0) & (plain[..., 2] == 0)).any()
    best = np.zeros((graph.num_poses, len(ALL_TARGETS)), dtype=np.int64)
    for k, obj in enumerate(scene.objects):
        objects = list(scene.objects)
        objects[k] = dataclasses.replace(obj, color=(255, 0, 0))
        cam = Camera(dataclasses.replace(scene, objects=tuple(objects)), depth=True)
        rgb, depth = cam.render_batch(graph.poses)
        red = (rgb[..., 0] > 0) & (rgb[..., 1] == 0) & (rgb[..., 2] == 0) & (depth <= VISIBILITY_DISTANCE + 1e-6)
        c = ALL_TARGETS.index(obj.kind)
        best[:, c] = np.maximum(best[:, c], red.sum(axis=(1, 2)))
    table = S.success_table(SMALL)
    assert np.array_equal(table, best >= MIN_TARGET_PIXELS)
    for cls in scene.target_classes:
        poses = success_poses(SMALL, cls)
        assert poses, cls
        idx = [graph.index(to_lattice(p)) for p in poses]
        assert (best[idx, ALL_TARGETS.index(cls)] >= MIN_TARGET_PIXELS).all()


def test_success_poses_mask_and_distance_agree():
    graph = pose_graph(SMALL)
    for cls in load_scene(SMALL).target_classes:
        mask = S.success_mask(SMALL, cls)
        assert not mask.flags.writeable
        poses = success_poses(SMALL, cls)
        assert [graph.index(to_lattice(p)) for p in poses] == list(np.flatnonzero(mask))
        assert all(len(p) == 4 for p in poses)
        d = S.distance_to_success(SMALL, cls)
        assert ((d == 0) == mask).all() and (d >= 0).all()


def test_unknown_or_absent_target_is_a_clear_error():
    absent = next(c for c in ALL_TARGETS if c not in load_scene(SMALL).target_classes)
    with pytest.raises(ValueError, match=f"{absent!r} has no instance in scene 'bathroom_24'"):
        success_poses(SMALL, absent)
    with pytest.raises(ValueError, match="'Sofa' is not a target class"):
        S.success_mask(SMALL, "Sofa")


def test_the_env_judges_done_by_the_same_table():
    import gymnasium as gym

    import ultra_lite  # noqa: F401
    from ultra_lite.envs import OBJECT_GOAL_ID

    env = gym.make(OBJECT_GOAL_ID, scenes=[SMALL]).unwrapped
    graph = pose_graph(SMALL)
    for cls in load_scene(SMALL).target_classes:
        mask = S.success_mask(SMALL, cls)
        assert np.array_equal(env.goals.success[0][cls], mask)
        for g in range(0, graph.num_poses, 97):
            _, info = env.reset(seed=g, options={"pose": graph.pose_tuple(g), "target": cls})
            assert (info["shortest_path_length"] == 1) == bool(mask[g])
            _, r, term, _, info = env.step(5)  # Done at the start
            assert term and info["success"] == bool(mask[g]) and r == (5.0 if mask[g] else -0.01)


def test_disk_cache_is_keyed_atomic_and_recovers_from_a_bad_file(tmp_path, monkeypatch):
    monkeypatch.setenv(S.CACHE_ENV, str(tmp_path))
    S.success_table.cache_clear()
    try:
        table = S.success_table(SMALL)
        (path,) = (tmp_path / "success").glob(f"{SMALL}-*.npz")
        assert not list((tmp_path / "success").glob("*.tmp"))
        S.success_table.cache_clear()
        assert np.array_equal(S.success_table(SMALL), table)  # read back
        # A file under this name with another key inside, or garbage, is recomputed, not reused.
        np.savez(path, key=np.array("another"), bits=np.zeros((1, 1), np.uint8))
        S.success_table.cache_clear()
        assert np.array_equal(S.success_table(SMALL), table)
        path.write_bytes(b"not an npz")
        S.success_table.cache_clear()
        assert np.array_equal(S.success_table(SMALL), table)
        stale = path.with_name(f"{SMALL}-0123.npz")
        stale.write_bytes(b"old")
        path.unlink()
        S.success_table.cache_clear()
        S.success_table(SMALL)
        assert [p.name for p in (tmp_path / "success").iterdir()] == [path.name]  # the stale key is gone
    finally:
        S.success_table.cache_clear()


def test_a_table_another_holder_is_filling_is_waited_for_and_read(tmp_path, monkeypatch):
    import threading

    from ultra_lite.perception.features import fill_lock

    monkeypatch.setenv(S.CACHE_ENV, str(tmp_path))
    S.success_table.cache_clear()
    scene, graph = load_scene(SMALL), pose_graph(SMALL)
    key = S._table_key(scene, graph)
    planted = np.zeros((graph.num_poses, len(ALL_TARGETS)), dtype=bool)
    planted[::3, 0] = True  # no real table looks like this
    got = {}
    try:
        with fill_lock("success", SMALL):
            thread = threading.Thread(target=lambda: got.update(table=S.success_table(SMALL)))
            thread.start()
            thread.join(timeout=0.5)
            assert thread.is_alive(), "success_table did not wait for the scene's lock"
            S._write_cached(S.cache_dir() / f"{SMALL}-{key}.npz", key, planted)
        thread.join(timeout=60)
        assert np.array_equal(got["table"], planted)
    finally:
        S.success_table.cache_clear()
