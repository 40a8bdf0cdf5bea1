"""PoseImageCache: identical images to the camera, lazy filling, the memory bound."""

import numpy as np
import pytest

from ultra_lite.render.bench import free_lattice_poses
from ultra_lite.render.cache import PoseImageCache
from ultra_lite.render.camera import Camera
from ultra_lite.world.scene import Box, Room, Scene


def small_scene():
    outline = ((0.0, 0.0), (3.0, 0.0), (3.0, 2.5), (0.0, 2.5))
    walls = tuple((outline[k], outline[(k + 1) % 4]) for k in range(4))
    table = Box("table_0", "table", (2.2, 1.5), (0.6, 0.6), (0.0, 0.75), (120, 80, 50))
    bowl = Box("Bowl_0", "Bowl", (2.2, 1.5), (0.2, 0.2), (0.75, 0.9), (230, 30, 30), "table_0")
    return Scene("s", "kitchen", 0, 2.5, (Room("kitchen", outline),), walls, (table,), (bowl,))


@pytest.fixture(scope="module")
def setup():
    scene = small_scene()
    cam = Camera(scene, width=32, height=32)
    poses = free_lattice_poses(scene)
    return cam, poses


def test_dense_cache_matches_camera_and_fills_lazily(setup):
    cam, poses = setup
    cache = PoseImageCache(cam, poses)
    assert not cache.bounded and cache.num_filled == 0
    idx = np.array([5, 3, 5, 17, 0])
    imgs = cache.get(idx)
    np.testing.assert_array_equal(imgs, cam.render_batch(poses[idx]))
    assert cache.num_filled == 4 and cache.misses == 4
    again = cache.get(idx)
    np.testing.assert_array_equal(again, imgs)
    assert cache.misses == 4 and cache.hits == len(idx)
    out = np.empty_like(imgs)
    assert cache.get(idx, out=out) is out
    np.testing.assert_array_equal(out, imgs)
    assert cache.fill_all() == len(poses) - 4
    assert cache.num_filled == len(poses)
    np.testing.assert_array_equal(cache.get(np.arange(len(poses))), cam.render_batch(poses))
    assert cache.nbytes >= len(poses) * 32 * 32 * 3
    assert cache.get(np.array([], dtype=int)).shape == (0, 32, 32, 3)


def test_bounded_cache_respects_its_bound_and_stays_correct(setup):
    cam, poses = setup
    img_bytes = 32 * 32 * 3
    cache = PoseImageCache(cam, poses, max_bytes=10 * img_bytes)
    assert cache.bounded and cache.capacity == 10
    assert cache._store.nbytes <= 10 * img_bytes
    rng = np.random.default_rng(0)
    ref = cam.render_batch(poses)
    for _ in range(20):
        idx = rng.integers(0, len(poses), size=rng.integers(1, 9))
        np.testing.assert_array_equal(cache.get(idx), ref[idx])
        assert cache.num_filled <= 10
    # more distinct poses than the capacity in one request: rendered directly, still right
    big = np.arange(25)
    np.testing.assert_array_equal(cache.get(big), ref[big])
    assert cache.num_filled <= 10
    # the most recently used poses are kept
    cache.get(np.array([1, 2, 3]))
    hits = cache.hits
    cache.get(np.array([1, 2, 3]))
    assert cache.hits == hits + 3
    assert cache.fill_all() <= 10 and cache.num_filled == 10
    assert cache.nbytes < 11 * img_bytes + 64 * len(poses)


def test_index_of_and_errors(setup):
    cam, poses = setup
    cache = PoseImageCache(cam, poses)
    np.testing.assert_array_equal(cache.index_of(poses[[4, 2, 9]]), [4, 2, 9])
    with pytest.raises(KeyError, match="not one of"):
        cache.index_of(np.array([[999, 999, 0, 1]]))
    with pytest.raises(IndexError, match="outside"):
        cache.get(np.array([len(poses)]))
    with pytest.raises(IndexError, match="outside"):
        cache.get(np.array([-1]))
    with pytest.raises(ValueError, match="1-D integer"):
        cache.get(np.array([1.5]))
    with pytest.raises(ValueError, match="max_bytes"):
        PoseImageCache(cam, poses, max_bytes=100)
    with pytest.raises(ValueError, match="heading"):
        PoseImageCache(cam, np.array([[1, 1, 9, 0]]))


def test_get_one_matches_get():
    from ultra_lite.render.cache import PoseImageCache
    from ultra_lite.render.camera import Camera
    from ultra_lite.world.graph import pose_graph
    from ultra_lite.world.scene import load_scene

    scene = load_scene("bathroom_00")
    graph = pose_graph(scene)
    cache = PoseImageCache(Camera(scene), graph.poses)
    first = cache.get_one(5)  # a miss: rendered through get()
    again = cache.get_one(5)  # a hit: the fast path
    assert np.array_equal(first, again) and np.array_equal(again, cache.get([5])[0])
    again[:] = 0
    assert cache.get_one(5).any()  # a copy, not a view into the store


def test_rgb_table_renders_a_scene_in_one_batch_on_first_use(monkeypatch):
    """In "rgb" mode a scene's first look-up renders all its poses in batches, never a pose alone."""
    from ultra_lite.envs.scene_cache import SceneTable, get_runtime

    get_runtime.cache_clear()
    table = SceneTable(["bathroom_00"], observation="rgb")
    cam = table.runtimes[0].camera
    sizes = []
    real = cam.render_batch
    monkeypatch.setattr(cam, "render_batch", lambda poses, **kw: sizes.append(len(poses)) or real(poses, **kw))
    cache = table.runtimes[0].cache
    assert cache.num_filled == 0  # nothing before the scene's first use
    one = table.image(3)
    assert cache.num_filled == len(cache.poses) and sum(sizes) == len(cache.poses)
    assert min(sizes) > 1 or len(sizes) == 1
    np.testing.assert_array_equal(one, real(cache.poses[3:4])[0])
    table.images(np.array([7, 9, 3]))
    table.image(11)
    assert sum(sizes) == len(cache.poses)  # later look-ups render nothing
    get_runtime.cache_clear()
