"""Shared fixtures: every test runs against a random-initialised frozen encoder and a private
feature cache in a temporary directory, so no test depends on the committed encoder weights or
writes into the user's cache (``$ULTRA_LITE_ENCODER``, ``$ULTRA_LITE_CACHE``)."""

import pytest


@pytest.fixture(scope="session", autouse=True)
def perception_sandbox(tmp_path_factory):
    """``{"encoder": path, "cache": dir}``: the session's random encoder and feature cache."""
    import torch

    from ultra_lite.perception.encoder import PerceptionNet, save_encoder
    from ultra_lite.perception.features import CACHE_ENV, ENCODER_ENV

    root = tmp_path_factory.mktemp("perception")
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        net = PerceptionNet()
    path = save_encoder(net, root / "encoder.pt", {"note": "random weights, for tests"})
    mp = pytest.MonkeyPatch()
    mp.setenv(ENCODER_ENV, str(path))
    mp.setenv(CACHE_ENV, str(root / "cache"))
    yield {"encoder": path, "cache": root / "cache"}
    mp.undo()
