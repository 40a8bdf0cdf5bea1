"""The supervised probe (ultra_lite.algos.perception_probe): labelled frames, both probes, the AUC."""

import numpy as np
import pytest

from ultra_lite.algos.perception_probe import encoder_head_scores, probe_frames, success_auc, train_probe
from ultra_lite.perception.encoder import read_encoder


@pytest.fixture(scope="module")
def frames():
    return probe_frames(["kitchen_00", "bedroom_00"], 24, seed=0), probe_frames(["kitchen_01"], 24, seed=1)


def test_frames_carry_the_success_label_of_their_scene(frames):
    train, _ = frames
    assert len(train) == 48 and train.rgb.shape == (48, 64, 64, 3) and train.success.any()
    assert not (train.success & ~train.holds[train.scene]).any()  # a class its scene lacks never succeeds


def test_success_auc_is_one_for_the_labels_and_a_half_for_a_constant(frames):
    _, val = frames
    assert success_auc(val.success.astype(float), val) == pytest.approx(1.0)
    assert success_auc(np.zeros(val.success.shape), val) == pytest.approx(0.5)


@pytest.mark.parametrize("perception", ["features", "pixels"])
def test_both_probes_train_and_are_seeded(frames, perception_sandbox, perception):
    encoder = read_encoder(perception_sandbox["encoder"])
    train, val = frames
    a = train_probe(perception, train, val, encoder, steps=4, batch=8, eval_every=2, seed=3)
    b = train_probe(perception, train, val, encoder, steps=4, batch=8, eval_every=2, seed=3)
    assert [s for s, _ in a["curve"]] == [2, 4] and a["curve"] == b["curve"] and 0.0 <= a["auc"] <= 1.0
    assert encoder_head_scores(encoder, val.rgb).shape == val.success.shape


def test_bad_probe_is_named(frames):
    train, val = frames
    with pytest.raises(ValueError, match="'resnet' is not one of"):
        train_probe("resnet", train, val)
    with pytest.raises(ValueError, match="needs the frozen encoder"):
        train_probe("features", train, val)
