import numpy as np
import pytest
import torch

from ultra_lite.perception.encoder import (
    FEATURE_DIM,
    EncoderError,
    PerceptionNet,
    load_encoder,
    read_encoder,
    save_encoder,
)


def _net(seed=0):
    torch.manual_seed(seed)  # test-only: a deterministic random encoder
    return PerceptionNet()


def test_save_read_round_trip_gives_the_same_features(tmp_path):
    net = _net()
    path = save_encoder(net, tmp_path / "enc.pt", {"note": "test"})
    enc = read_encoder(path)
    rgb = np.random.default_rng(0).integers(0, 256, (5, 64, 64, 3), dtype=np.uint8)
    with torch.no_grad():
        want = net.trunk(torch.as_tensor(rgb).permute(0, 3, 1, 2).float() / 255).numpy()
    got = enc.features(rgb)
    assert got.shape == (5, FEATURE_DIM) and got.dtype == np.float32
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)
    assert enc.meta["note"] == "test" and len(enc.fingerprint) == 64
    assert not any(p.requires_grad for p in enc.net.parameters())
    assert load_encoder(path).fingerprint == enc.fingerprint


def test_fingerprint_changes_with_the_weights(tmp_path):
    a = read_encoder(save_encoder(_net(0), tmp_path / "a.pt"))
    b = read_encoder(save_encoder(_net(1), tmp_path / "b.pt"))
    assert a.fingerprint != b.fingerprint


def test_missing_and_corrupt_files_name_the_file_and_the_command(tmp_path):
    with pytest.raises(EncoderError, match=r"missing.*ultra-lite pretrain-encoder"):
        load_encoder(tmp_path / "nope.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a torch file")
    with pytest.raises(EncoderError, match=r"bad\.pt.*ultra-lite pretrain-encoder"):
        read_encoder(bad)
    wrong = tmp_path / "wrong.pt"
    torch.save({"state": {"x": torch.zeros(1)}, "meta": {"arch": {"feature_dim": 256, "channels": [32, 64, 64],
                                                               "image_size": [64, 64]}}}, wrong)
    with pytest.raises(EncoderError, match="architecture"):
        read_encoder(wrong)


def test_features_reject_images_of_another_size(tmp_path):
    enc = read_encoder(save_encoder(_net(), tmp_path / "enc.pt"))
    with pytest.raises(ValueError, match=r"uint8 \(N, 64, 64, 3\)"):
        enc.features(np.zeros((2, 32, 32, 3), dtype=np.uint8))
