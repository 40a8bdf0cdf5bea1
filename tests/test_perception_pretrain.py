import json

import numpy as np
import pytest
import torch

from ultra_lite.cli import main as cli_main
from ultra_lite.perception import pretrain as P
from ultra_lite.perception.encoder import FEATURE_DIM, EncoderError, read_encoder
from ultra_lite.render.camera import Camera
from ultra_lite.render.labels import class_success
from ultra_lite.world import CATEGORIES, PoseGraph, load_scene, scene_ids
from ultra_lite.world.scene_generator import scene_seed
from ultra_lite.world.splits import SPLIT_NAMES, split_scenes

TINY = dict(scenes=4, frames=96, epochs=2, batch=16, val_poses_per_scene=12, holdout_frames=32)


def test_the_pretraining_world_shares_no_seed_or_scene_with_any_split():
    specs = P.pretrain_specs(P.MAX_SCENES)
    seeds = [scene_seed(c, k) for c, k in specs]
    assert len(set(seeds)) == len(seeds)  # no two pretraining scenes share a seed
    committed = {load_scene(s).seed for s in scene_ids()}
    assert len(committed) == 130  # every committed scene, apartments included
    assert committed.isdisjoint(seeds)
    in_splits = {s for name in SPLIT_NAMES for s in split_scenes(name)}
    ids = {f"{c}_{k:02d}" for c, k in specs}
    assert in_splits and in_splits.isdisjoint(ids) and set(scene_ids()).isdisjoint(ids)
    # the same number of rooms per category, in any prefix that is a multiple of 4
    for n in (4, 200):
        cats = [c for c, _ in P.pretrain_specs(n)]
        assert all(cats.count(c) == n // 4 for c in CATEGORIES)
    scene = P.pretrain_scene(*specs[0])
    assert scene.seed == seeds[0] and scene.seed not in committed
    with pytest.raises(P.PretrainError, match="index=3"):
        P.pretrain_scene("kitchen", 3)


def test_frame_labels_follow_the_instance_render():
    scene = P.pretrain_scene(*P.pretrain_specs(1)[0])
    graph, cam = PoseGraph(scene), Camera(scene)
    idx = P.sample_poses(graph, 64, np.random.default_rng(0))
    rgb, inst, dep = cam.render_batch(graph.poses[idx], labels=True)
    presence, success, depth = P.frame_labels(inst, dep, cam.box_class)
    assert presence.shape == (64, len(P.ALL_TARGETS), 4, 4) and depth.shape == (64, 8, 8)
    np.testing.assert_array_equal(success, class_success(inst, dep, cam.box_class))
    cls = np.append(cam.box_class.astype(int), -1)[inst]
    for n in range(0, 64, 7):
        for c in range(len(P.ALL_TARGETS)):
            want = (cls[n] == c).reshape(4, 16, 4, 16).any(axis=(1, 3))
            np.testing.assert_array_equal(presence[n, c], want)
    np.testing.assert_allclose(depth[3, 1, 2], np.log(dep[3, 8:16, 16:24]).mean(), rtol=1e-5)
    same = P.render_frames(scene, idx, graph, cam)
    np.testing.assert_array_equal(same[0], rgb)


def test_pose_sampling_is_seeded_and_puts_half_near_objects():
    scene = P.pretrain_scene(*P.pretrain_specs(2)[1])
    graph = PoseGraph(scene)
    a = P.sample_poses(graph, 200, np.random.default_rng(5))
    b = P.sample_poses(graph, 200, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    assert a.min() >= 0 and a.max() < graph.num_poses and len(a) == 200
    pos = graph.positions[a[:100] // 24] * 0.25  # the first half: the near frames
    centers = np.array([o.center for o in scene.objects])
    nearest = np.hypot(pos[:, None, 0] - centers[None, :, 0], pos[:, None, 1] - centers[None, :, 1]).min(1)
    assert (nearest <= P.NEAR_DISTANCE + 1e-9).mean() > 0.9
    assert len(set(graph.poses[a][:, 2])) == 8 and len(set(graph.poses[a][:, 3])) == 3


def test_roc_auc_counts_ties_half_and_matches_pairs():
    rng = np.random.default_rng(0)
    s, y = rng.integers(0, 5, 300).astype(float), rng.random(300) < 0.3
    pairs = (s[y][:, None] > s[~y][None]).mean() + 0.5 * (s[y][:, None] == s[~y][None]).mean()
    assert P.roc_auc(s, y) == pytest.approx(pairs)
    assert np.isnan(P.roc_auc(s, np.zeros(300, bool)))


def test_a_tiny_net_beats_chance_on_its_own_frames():
    cfg = P.PretrainConfig(scenes=4, frames=480, epochs=12, batch=32, lr=3e-3, channels=(8, 16, 16)).check()
    fs = P.build_frames(P.pretrain_specs(4), cfg.frames, 0)
    assert fs.success.any() and len(fs) == 480
    net = P.train_net(fs, cfg, net=P.PerceptionNet(channels=cfg.channels))
    m = P.score_frames(net, fs)
    assert m["presence_auc_mean"] > 0.7 and m["success_auc_mean"] > 0.65, m  # chance: 0.5
    # the same seed gives the same weights (every draw from the run's torch.Generator)
    again = P.train_net(fs, P.PretrainConfig(**{**cfg.__dict__, "epochs": 1}), net=P.PerceptionNet(channels=cfg.channels))
    twice = P.train_net(fs, P.PretrainConfig(**{**cfg.__dict__, "epochs": 1}), net=P.PerceptionNet(channels=cfg.channels))
    for p, q in zip(again.parameters(), twice.parameters()):
        assert torch.equal(p, q)


def test_tiny_pretraining_run_writes_every_file_with_provenance(tmp_path):
    out = tmp_path / "perception"
    metrics = P.pretrain_encoder(out, P.PretrainConfig(**TINY, seed=3), show_progress=False, echo=lambda s: None)
    assert sorted(p.name for p in out.iterdir()) == ["config.json", "encoder.pt", "metrics.json", "train_log.jsonl"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp dir left
    enc = read_encoder(out / "encoder.pt")
    assert enc.features(np.zeros((2, 64, 64, 3), np.uint8)).shape == (2, FEATURE_DIM)
    meta = enc.meta
    assert meta["config"]["seed"] == 3 and meta["config"]["scenes"] == 4
    assert meta["provenance"]["git_commit"] and "torch" in meta["provenance"]["versions"]
    assert meta["world"]["generator_commit"] and meta["world"]["first_index"] == P.PRETRAIN_FIRST_INDEX
    assert meta["arch"]["channels"] == list(P.PretrainConfig().channels)
    config = json.loads((out / "config.json").read_text())
    assert config["config"] == meta["config"] and config["world"] == meta["world"]
    log = [json.loads(line) for line in (out / "train_log.jsonl").read_text().splitlines()]
    assert [r["epoch"] for r in log] == [1, 2] and "holdout_success_auc_mean" in log[-1]
    saved = json.loads((out / "metrics.json").read_text())
    assert saved["val"]["scenes"] == split_scenes("val") and saved["val"]["frames"] == 12 * 20
    assert saved["val"]["success_auc_mean"] == metrics["val"]["success_auc_mean"] == meta["val_success_auc_mean"]
    assert set(saved["val"]["success_auc"]) <= set(P.ALL_TARGETS)
    assert 0 < saved["train_data"]["success_positive_rate"] < 1
    assert saved["provenance"]["git_commit"] == meta["provenance"]["git_commit"]


def test_a_failed_run_leaves_the_old_files_untouched(tmp_path, monkeypatch):
    out = tmp_path / "perception"
    out.mkdir()
    (out / "encoder.pt").write_bytes(b"old weights")

    def boom(*a, **k):
        raise RuntimeError("stopped while scoring")

    monkeypatch.setattr(P, "evaluate_split", boom)
    with pytest.raises(RuntimeError, match="scoring"):
        P.pretrain_encoder(out, P.PretrainConfig(**TINY), show_progress=False, echo=lambda s: None)
    assert [p.name for p in out.iterdir()] == ["encoder.pt"] and (out / "encoder.pt").read_bytes() == b"old weights"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["perception"]


def test_bad_settings_name_the_field_and_value(capsys):
    with pytest.raises(P.PretrainError, match=r"scenes=6.*multiple of 4"):
        P.PretrainConfig(scenes=6).check()
    with pytest.raises(P.PretrainError, match=r"frames=3"):
        P.PretrainConfig(scenes=4, frames=3).check()
    with pytest.raises(P.PretrainError, match=r"near_share=1.5"):
        P.PretrainConfig(near_share=1.5).check()
    assert cli_main(["pretrain-encoder", "--scenes", "10", "--quiet"]) == 2
    assert "scenes=10" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli_main(["pretrain-encoder", "--epochs", "0"])
    assert "--epochs='0'" in capsys.readouterr().err


def test_truncated_weights_name_the_file_and_the_rebuild_command(tmp_path):
    out = tmp_path / "p"
    P.pretrain_encoder(out, P.PretrainConfig(**{**TINY, "epochs": 1}), show_progress=False, echo=lambda s: None)
    raw = (out / "encoder.pt").read_bytes()
    (out / "encoder.pt").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(EncoderError, match=r"encoder\.pt.*ultra-lite pretrain-encoder"):
        read_encoder(out / "encoder.pt")
    (out / "encoder.pt").unlink()
    with pytest.raises(EncoderError, match=r"encoder\.pt: encoder weights missing.*ultra-lite pretrain-encoder"):
        read_encoder(out / "encoder.pt")
