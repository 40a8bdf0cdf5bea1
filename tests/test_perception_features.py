"""The per-pose feature cache: same features as the encoder, one file per scene, keyed and checked."""

from pathlib import Path

import numpy as np
import pytest
import torch

from ultra_lite.perception import features as F
from ultra_lite.perception.encoder import FrozenEncoder, PerceptionNet, load_encoder, save_encoder
from ultra_lite.render.camera import Camera
from ultra_lite.world.graph import pose_graph
from ultra_lite.world.scene import load_scene

SCENE = "bathroom_00"


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    """A private, empty cache directory and an empty in-process cache."""
    monkeypatch.setenv(F.CACHE_ENV, str(tmp_path / "cache"))
    F.clear_memory_cache()
    yield tmp_path / "cache"
    F.clear_memory_cache()


def _other_encoder(tmp_path, seed=1) -> FrozenEncoder:
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        net = PerceptionNet()
    return load_encoder(save_encoder(net, tmp_path / f"enc{seed}.pt"))


def test_features_match_the_encoder_and_come_back_from_disk(cache):
    scene = load_scene(SCENE)
    poses = pose_graph(scene).poses
    info = {}
    feats = F.scene_features(scene, info=info)
    assert info["source"] == "computed" and info["why"] == "not on disk"
    assert info["render_s"] > 0 and info["encode_s"] > 0
    assert feats.shape == (len(poses), F.default_encoder().feature_dim) and feats.dtype == np.float32
    assert not feats.flags.writeable
    ref = F.default_encoder().features(Camera(scene).render_batch(poses[::97]))
    np.testing.assert_allclose(feats[::97], ref, rtol=2e-3, atol=1e-4)
    np.testing.assert_array_equal(feats, feats.astype(np.float16))  # float16 values, as on disk
    files = list((cache / "features").iterdir())
    assert [p.name for p in files] == [f"{SCENE}-{info['key'][:16]}.ulf"]
    assert files[0].stat().st_size < 0.51 * feats.nbytes + 4096  # float16 on disk: 2 bytes a number
    again = {}
    assert F.scene_features(scene, info=again) is feats and again["source"] == "memory"
    F.clear_memory_cache()
    disk = {}
    np.testing.assert_array_equal(F.scene_features(scene, info=disk), feats)
    assert disk["source"] == "disk"


def test_another_encoder_or_image_size_is_never_reused(cache, tmp_path):
    scene = load_scene(SCENE)
    a = F.scene_features(scene)
    other = _other_encoder(tmp_path)
    info = {}
    b = F.scene_features(scene, encoder=other, info=info)
    assert info["source"] == "computed" and not np.array_equal(a, b)
    # The old scene file was replaced: one version per scene on disk.
    assert len(list((cache / "features").iterdir())) == 1
    # A file renamed to the name of another key is refused by the key stored inside it.
    F.clear_memory_cache()
    key_a = F.feature_key(scene, pose_graph(scene).poses, F.default_encoder(), 64, 64, Camera(scene).fov_deg)
    F.cache_path(SCENE, info["key"]).rename(F.cache_path(SCENE, key_a))
    info = {}
    np.testing.assert_array_equal(F.scene_features(scene, info=info), a)
    assert info["source"] == "computed" and info["why"].startswith("stale")
    # The image size is part of the key; a size the encoder was not trained on is refused.
    with pytest.raises(ValueError, match="32x32.*64x64"):
        F.scene_features(scene, camera=Camera(scene, width=32, height=32))
    big = PerceptionNet(image_size=(32, 32))
    enc32 = load_encoder(save_encoder(big, tmp_path / "enc32.pt"))
    k32 = F.feature_key(scene, pose_graph(scene).poses, enc32, 32, 32, 90.0)
    assert k32 != F.feature_key(scene, pose_graph(scene).poses, enc32, 64, 64, 90.0)


@pytest.mark.parametrize("damage", ["truncate", "flip", "garbage", "empty"])
def test_a_corrupt_file_is_recomputed(cache, damage):
    scene = load_scene(SCENE)
    info = {}
    good = np.array(F.scene_features(scene, info=info))
    path = F.cache_path(SCENE, info["key"])
    raw = bytearray(path.read_bytes())
    if damage == "truncate":
        raw = raw[: len(raw) - 10]
    elif damage == "flip":
        raw[-5] ^= 0xFF
    elif damage == "garbage":
        raw[:40] = b"x" * 40
    else:
        raw = b""
    path.write_bytes(bytes(raw))
    F.clear_memory_cache()
    info = {}
    np.testing.assert_array_equal(F.scene_features(scene, info=info), good)
    assert info["source"] == "computed" and info["why"] != "not on disk"
    F.clear_memory_cache()
    info = {}
    F.scene_features(scene, info=info)
    assert info["source"] == "disk"  # rewritten whole


def test_an_unwritable_cache_costs_time_not_correctness(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv(F.CACHE_ENV, str(blocker))
    F.clear_memory_cache()
    info = {}
    feats = F.scene_features(load_scene(SCENE), info=info)
    assert info["source"] == "computed" and "write_error" in info and len(feats) > 0
    F.clear_memory_cache()


def test_a_process_that_needs_a_scene_being_filled_waits_and_reads_it(cache):
    """While another holder fills a scene (here: this thread, holding the scene's lock and then
    writing a file of its own making), scene_features waits for it and serves that file: it does
    not compute the scene a second time. Without the lock it would compute (source "computed")."""
    import threading

    scene = load_scene(SCENE)
    poses = pose_graph(scene).poses
    enc = F.default_encoder()
    key = F.feature_key(scene, poses, enc, enc.image_size[1], enc.image_size[0], F.FOV_DEG)
    planted = np.full((len(poses), enc.feature_dim), 0.5, dtype=np.float16)
    got: dict = {}

    def reader():
        got["feats"] = F.scene_features(scene, info=got)

    with F.fill_lock("features", SCENE):
        assert F.being_filled("features", SCENE)  # another open of the lock file sees it held
        assert list(F.in_fill_order("features", ["kitchen_00", SCENE, "bedroom_00"])) == [
            "kitchen_00", "bedroom_00", SCENE]  # the scene being filled comes last
        thread = threading.Thread(target=reader)
        thread.start()
        thread.join(timeout=0.5)
        assert thread.is_alive(), "scene_features did not wait for the scene's lock"
        F._write(F.cache_path(SCENE, key), key, planted, {"scene": SCENE})
    thread.join(timeout=60)
    assert got["source"] == "disk"
    np.testing.assert_array_equal(got["feats"], planted.astype(np.float32))
    assert not F.being_filled("features", SCENE)
    assert list(F.in_fill_order("features", ["a", "b"])) == ["a", "b"]


def test_without_a_writable_cache_no_lock_is_taken_and_nothing_waits(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv(F.CACHE_ENV, str(blocker))
    with F.fill_lock("features", SCENE), F.fill_lock("features", SCENE):  # no lock: no self-deadlock
        assert not F.being_filled("features", SCENE)


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(F.CACHE_ENV, str(tmp_path / "a"))
    assert F.cache_dir() == tmp_path / "a"
    monkeypatch.delenv(F.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert F.cache_dir() == tmp_path / "xdg" / "ultra_lite"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert F.cache_dir() == tmp_path / "home" / ".cache" / "ultra_lite"


def test_observation_mode_and_encoder_errors(tmp_path, monkeypatch):
    from ultra_lite.envs.batched import BatchedObjectGoalEnv
    from ultra_lite.envs.scene_cache import SceneTable
    from ultra_lite.perception.encoder import EncoderError

    for bad in ("pixels", "RGB", None, 3):
        with pytest.raises(ValueError, match=f"observation={bad!r}.*'features', 'rgb', 'both'"):
            SceneTable([SCENE], observation=bad)
    with pytest.raises(ValueError, match="observation='pixels'"):
        BatchedObjectGoalEnv([SCENE], num_envs=1, observation="pixels")
    monkeypatch.setenv(F.ENCODER_ENV, str(tmp_path / "missing.pt"))
    with pytest.raises(EncoderError, match="missing.pt.*ultra-lite pretrain-encoder"):
        BatchedObjectGoalEnv([SCENE], num_envs=1)
    BatchedObjectGoalEnv([SCENE], num_envs=1, observation="rgb")  # needs no encoder
    with pytest.raises(ValueError, match="encoder=3"):
        F.resolve_encoder(3)
    rgb_only = SceneTable([SCENE], observation="rgb")
    with pytest.raises(ValueError, match="observation='rgb'.*pass observation='features'"):
        rgb_only.features(np.array([0]))


def test_default_encoder_is_the_committed_one_without_the_variable(monkeypatch):
    from ultra_lite.perception.encoder import ENCODER_PATH

    monkeypatch.delenv(F.ENCODER_ENV)
    if not ENCODER_PATH.is_file():
        pytest.skip(f"{ENCODER_PATH} not committed yet")
    assert F.default_encoder().path == ENCODER_PATH


def test_table_features_agree_in_every_mode():
    from ultra_lite.envs.scene_cache import SceneTable

    g = np.array([0, 5, 77, 5])
    feats = SceneTable([SCENE], observation="features").features(g)
    both = SceneTable([SCENE], observation="both")
    np.testing.assert_array_equal(both.features(g), feats)
    assert feats.dtype == np.float32 and feats.shape == (4, F.default_encoder().feature_dim)
    np.testing.assert_array_equal(both.feature(77), feats[2])


def test_two_threads_give_the_same_features(cache, monkeypatch):
    """A first use on two threads (two cameras, or one render function and a second thread that
    only encodes) gives the features of one thread, bit for bit."""
    scene = load_scene(SCENE)
    info = {}
    serial = np.array(F.scene_features(scene, use_disk=False, threads=1, info=info))
    assert info["threads"] == 1 and len(serial) > 2 * F.CHUNK
    poses, cam = pose_graph(scene).poses, Camera(scene)
    for kw in ({}, {"render": lambda a, b: cam.render_batch(poses[a:b])}):
        F.clear_memory_cache()
        info = {}
        two = F.scene_features(scene, use_disk=False, threads=2, info=info, **kw)
        assert info["threads"] == 2
        np.testing.assert_array_equal(two, serial)
    monkeypatch.setenv(F.THREADS_ENV, "1")
    assert F.feature_threads() == 1
    monkeypatch.setenv(F.THREADS_ENV, "four")
    with pytest.raises(ValueError, match="ULTRA_LITE_FEATURE_THREADS='four'"):
        F.feature_threads()
    with pytest.raises(ValueError, match="threads=3"):
        F.scene_features(scene, use_disk=False, threads=3)


def test_an_error_in_a_first_use_thread_reaches_the_caller(cache):
    scene = load_scene(SCENE)
    poses = pose_graph(scene).poses
    cam = Camera(scene)

    def render(a, b):
        if a >= F.CHUNK:
            raise RuntimeError(f"render of poses {a}:{b} failed")
        return cam.render_batch(poses[a:b])

    with pytest.raises(RuntimeError, match="render of poses 1024"):
        F.scene_features(scene, use_disk=False, threads=2, render=render)
    assert not list(Path(F.cache_dir()).rglob("*.ulf"))  # nothing half-written
