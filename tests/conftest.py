"""Shared fixtures.

Every test runs against a random-initialised frozen encoder (seeded, so the
same weights every session) and a feature cache of the test runs' own, so no test depends on the
committed encoder weights or writes into the user's cache (``$ULTRA_LITE_ENCODER``,
``$ULTRA_LITE_CACHE``). The cache lives in pytest's cache directory, so later sessions find the
scenes' features already computed (the cache checks its keys: it is never stale)."""

import sys
from pathlib import Path

import pytest

# The instructor's part (reference solutions, hidden tests) is not installed with the package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


FIRST = ("tests/test_viewer_browser.py", "tests/test_viz_run_figures.py::test_figures_of_a_real_sweep",
         "tests/test_experiments_cluster.py", "tests/test_notebooks.py::test_student_notebook_runs_under_ci_budget")
"""The longest tests (``pytest --durations``: the browser test alone 45-120 s), started first, so
that with two workers (``make test``) none of them begins near the end while the other worker
idles. Only the order changes: every test still runs."""


def pytest_collection_modifyitems(items):
    def key(item):
        return min((i for i, prefix in enumerate(FIRST) if item.nodeid.startswith(prefix)), default=len(FIRST))

    items.sort(key=key)  # stable: within a rank the collection order stays


@pytest.fixture(scope="session", autouse=True)
def perception_sandbox(pytestconfig, tmp_path_factory):
    """``{"encoder": path, "cache": dir}``: the test run's random encoder and feature cache."""
    import torch

    from ultra_lite.perception.encoder import PerceptionNet, save_encoder
    from ultra_lite.perception.features import CACHE_ENV, ENCODER_ENV

    cache = getattr(pytestconfig, "cache", None)
    root = cache.mkdir("ultra_lite_perception") if cache is not None else tmp_path_factory.mktemp("perception")
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        net = PerceptionNet()
    path = save_encoder(net, root / "random_encoder.pt", {"note": "random weights, for tests"})
    mp = pytest.MonkeyPatch()
    mp.setenv(ENCODER_ENV, str(path))
    mp.setenv(CACHE_ENV, str(root / "cache"))
    yield {"encoder": path, "cache": root / "cache"}
    mp.undo()


@pytest.fixture(scope="session")
def smoke_sweep(perception_sandbox, tmp_path_factory):
    """A real sweep's output, made once a session: ``ultra-lite reproduce table1 --profile smoke
    --methods ultra`` (seconds). Its job directory is ``runs/ultra__seed0``. Tests read it; a test
    that writes copies it first."""
    from ultra_lite.cli import main

    out = tmp_path_factory.mktemp("smoke_sweep")
    assert main(["reproduce", "table1", "--profile", "smoke", "--methods", "ultra", "--workers", "1",
                 "--no-progress", "--out", str(out)]) == 0
    return out


@pytest.fixture
def viz_scene():
    """The viz tests' hand-made kitchen (``test_viz_data.make_scene()``: no committed scene needed)."""
    from test_viz_data import make_scene

    return make_scene()


def _by_gid(ax, gid: str) -> list:
    return [a for a in ax.get_children() if (a.get_gid() or "") == gid or (a.get_gid() or "").startswith(gid + ":")]


@pytest.fixture
def by_gid():
    """``by_gid(ax, gid)``: the artists of ``ax`` whose gid is ``gid`` or starts with ``gid + ":"``
    (the figures tag every artist that carries data: ``"trajectory"``, ``"curve"``, ``"ksweep:spl_all"``, ...)."""
    return _by_gid
