"""The viser viewer: binds 127.0.0.1 on a free port, answers HTTP, holds the scene, follows the
time slider, and stops cleanly."""

from __future__ import annotations

import socket
import time

import numpy as np
import pytest
import requests
from test_viz_data import make_record, make_scene, make_tasks

viser = pytest.importorskip("viser")

from viser._scene_handles import BoxHandle  # noqa: E402

from ultra_lite.viz.viewer import box_node_count, show  # noqa: E402


def port_open(host: str, port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex((host, port)) == 0


class FakeCamera:
    def __init__(self):
        self.poses = []

    def render(self, pose):
        self.poses.append(tuple(pose))
        return np.full((12, 12, 3), 7 * len(self.poses) % 255, np.uint8)


@pytest.fixture
def viewer(viz_scene):
    scene = viz_scene
    recs = [make_record(), make_record(start=(2.0, 2.0, 180, 0), actions=[0, 1, 1, 0, 3], options=[4, 4, 5, 5, -1],
                                       target=[1.75, 2.25, 90, -30], success=False)]
    cam = FakeCamera()
    h = show(scene, records=recs, tasks=make_tasks(scene.id) + make_tasks("other_scene"), camera=cam)
    h._test_camera = cam
    yield h
    h.stop()


def test_serves_on_localhost_free_port_and_answers_http(viewer):
    assert viewer.host == "127.0.0.1" and viewer.server.get_host() == "127.0.0.1"
    assert viewer.port == viewer.server.get_port() > 0
    assert viewer.url == f"http://127.0.0.1:{viewer.port}"
    r = requests.get(viewer.url, timeout=10)
    assert r.status_code == 200 and "<html" in r.text.lower()
    r.close()
    time.sleep(0.2)  # let the server finish the HTTP exchange before the fixture stops it


def test_scene_nodes(viewer):
    scene = viewer.scene
    n = box_node_count(scene)
    assert n == len(scene.walls) + len(scene.furniture) + len(scene.objects) == 9
    assert [len(viewer.nodes[k]) for k in ("walls", "furniture", "objects")] == [4, 2, 3]
    registry = getattr(viewer.server.scene, "_handle_from_node_name", None)
    if registry is not None:  # viser's own node table agrees
        boxes = {name for name, hd in registry.items() if isinstance(hd, BoxHandle)}
        ends = {name for name in boxes if name.startswith("/episodes/") and name.endswith("/end")}
        assert len(ends) == len(viewer.records)  # each episode's end marker is a cube
        assert len(boxes - ends) == n
    # a box has its footprint, height and colour
    counter = viewer.nodes["furniture"][0]
    np.testing.assert_allclose(counter.dimensions, (0.6, 1.6, 0.9))
    np.testing.assert_allclose(counter.position, (3.6, 1.5, 0.45))
    wall = viewer.nodes["walls"][0]
    assert wall.dimensions[2] == pytest.approx(scene.wall_height)
    # trajectories: one segment per step; only this scene's tasks
    eps = viewer.nodes["episodes"]
    assert [e["n_segments"] for e in eps] == [8, 5]
    assert eps[0]["options"].points.shape == (8, 2, 3)
    assert len(viewer.nodes["tasks"]) == 7
    assert viewer.frustum is not None and viewer.agent is not None
    # markers and paths: thick trajectories, no marker or task in a sub-policy's colour
    from ultra_lite.viz import viewer as vw
    from ultra_lite.viz.common import END_COLOR, START_COLOR, SUBPOLICY_COLORS

    palette = {vw._hex_rgb(c) for c in SUBPOLICY_COLORS}
    assert vw._hex_rgb(START_COLOR) not in palette and vw._hex_rgb(END_COLOR) not in palette
    assert len(palette) == len(SUBPOLICY_COLORS)
    assert eps[0]["options"].thickness == vw.PATH_THICKNESS > 2 * vw.TASK_THICKNESS
    for task in viewer.nodes["tasks"]:
        r, g, b = (int(c) for c in np.asarray(task.colors).reshape(-1, 3)[0])
        assert r == g == b, "generator tasks are drawn in greys"
    np.testing.assert_allclose(eps[0]["start"].position[:2], make_record()["poses"][0][:2])


def test_time_slider_moves_the_agent(viewer):
    rec = viewer.records[0]
    slider = viewer.gui["time"]
    assert slider.max == len(rec["poses"]) - 1
    for t in (3, 7, 0):
        slider.value = t  # what a browser's slider does
        x, y, h, v = rec["poses"][t]
        np.testing.assert_allclose(viewer.agent.position, (x, y, 0.0), atol=1e-6)
        yaw = 2 * np.arctan2(viewer.agent.wxyz[3], viewer.agent.wxyz[0])
        assert np.isclose(np.cos(yaw), np.cos(np.radians(h))) and np.isclose(np.sin(yaw), np.sin(np.radians(h)))
    rendered = viewer._test_camera.poses
    assert tuple(rec["poses"][3]) in rendered and tuple(rec["poses"][7]) in rendered
    assert viewer.frustum.image is viewer._image(0)  # the current step's egocentric image
    # set_time from Python also moves the slider; clamped at the end
    viewer.set_time(99)
    assert viewer.t == slider.value == len(rec["poses"]) - 1
    np.testing.assert_allclose(viewer.agent.position[:2], rec["poses"][-1][:2])


def test_episode_dropdown_and_layers(viewer):
    viewer.gui["episode"].value = viewer.gui["episode"].options[1]
    assert viewer.episode == 1 and viewer.t == 0
    rec = viewer.records[1]
    assert viewer.gui["time"].max == len(rec["poses"]) - 1
    viewer.gui["time"].value = 2  # pose after [0, 1]: heading 180 + 45
    np.testing.assert_allclose(viewer.agent.position, (rec["poses"][2][0], rec["poses"][2][1], 0.0))
    eps = viewer.nodes["episodes"]
    viewer.gui["all_episodes"].value = False
    assert eps[1]["group"].visible and not eps[0]["group"].visible
    viewer.gui["subpolicy_colors"].value = False
    assert eps[1]["plain"].visible and not eps[1]["options"].visible
    viewer.gui["tasks"].value = False
    assert not viewer.nodes["tasks_layer"].visible
    viewer.gui["episodes"].value = False
    assert not eps[1]["group"].visible


def test_play_advances_time(viewer):
    viewer.gui["speed"].value = 20
    viewer.play()
    deadline = time.time() + 3.0
    while viewer.t < 2 and time.time() < deadline:
        time.sleep(0.05)
    viewer.pause()
    assert viewer.t >= 2
    assert viewer.gui["play"].label == "Play"


def test_stops_cleanly_and_snapshot():
    scene = make_scene()
    h = show(scene, records=[make_record()], port=None)
    html = h.snapshot_html()
    assert "__VISER_EMBED_DATA__" in html
    pytest.importorskip("IPython")
    assert "srcdoc" in h.show_in_notebook(snapshot=True).data  # static snapshot, kept in the notebook
    assert h.show_in_notebook().src == h.url  # the live server in an IFrame
    port = h.port
    assert port_open("127.0.0.1", port)
    h.stop()
    assert not port_open("127.0.0.1", port)
    h.stop()  # idempotent
    assert not h._player.is_alive()


def test_scene_only_without_records_or_camera():
    with show(make_scene(), port=None) as h:
        assert h.agent is None and "time" not in h.gui
        assert len(h.nodes["walls"]) == 4
        h.set_time(3)  # harmless without episodes
    assert not port_open("127.0.0.1", h.port)


# --------------------------------------------------------------------------- bad host and port
# viser, given a port out of range or a host that does not resolve, never reports ready and the
# command hung: both are checked before any server starts.


@pytest.fixture
def busy_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield s.getsockname()[1]


@pytest.mark.parametrize(
    "host, port, message",
    [
        ("127.0.0.1", 70000, r"port=70000: not in 0\.\.65535"),
        ("127.0.0.1", -1, r"port=-1: not in 0\.\.65535"),
        ("127.0.0.1", True, r"port=True: expected an integer"),
        ("127.0.0.1", "8080", r"port='8080': expected an integer"),
        ("127.0.0.1", 8.5, r"port=8\.5: expected an integer"),
        ("bogus.invalid", 0, r"host='bogus\.invalid': does not resolve"),
        ("", 0, r"host='': expected an interface name or address"),
        (None, 0, r"host=None: expected an interface name or address"),
        ("192.0.2.1", 0, r"host='192\.0\.2\.1': cannot bind"),  # TEST-NET-1: no interface has it
    ],
)
def test_check_address_names_the_bad_value(host, port, message):
    from ultra_lite.viz.viewer import ViewerError, check_address

    with pytest.raises(ViewerError, match=message):
        check_address(host, port)


def test_check_address_accepts_a_free_or_any_port(busy_port):
    from ultra_lite.viz.viewer import ViewerError, check_address

    assert check_address("127.0.0.1", None) == ("127.0.0.1", 0)
    assert check_address("localhost", 0) == ("localhost", 0)
    with pytest.raises(ViewerError, match=rf"port={busy_port} on host='127\.0\.0\.1': cannot bind"):
        check_address("127.0.0.1", busy_port)


def test_show_refuses_before_starting_a_server(monkeypatch, busy_port):
    from ultra_lite.viz import viewer as V

    def no_server(*a, **k):
        raise AssertionError("a server was started")

    monkeypatch.setattr(V.viser, "ViserServer", no_server)
    for kw in ({"port": 70000}, {"port": busy_port}, {"host": "bogus.invalid"}):
        with pytest.raises(V.ViewerError):
            show(make_scene(), **kw)


def _view_parser():
    import argparse

    from ultra_lite.cli.viz import register

    p = argparse.ArgumentParser(prog="ultra-lite")
    register(p.add_subparsers(dest="command"))
    return p


@pytest.mark.parametrize(
    "port, message", [("70000", "70000 is not in 0..65535"), ("-1", "-1 is not in 0..65535"),
                      ("eighty", "'eighty' is not an integer port")]
)
def test_view_port_checked_by_argparse(capsys, port, message):
    with pytest.raises(SystemExit) as e:
        _view_parser().parse_args(["view", "--scene", "kitchen_00", "--port", port])
    assert e.value.code == 2
    assert f"argument --port: {message}" in capsys.readouterr().err


def test_view_bad_host_or_busy_port_is_one_line(monkeypatch, capsys, busy_port):
    from ultra_lite.viz import viewer as V

    monkeypatch.setattr(V, "show", lambda *a, **k: pytest.fail("show was called"))
    for argv, message in (
        (["--host", "bogus.invalid"], "view: host='bogus.invalid': does not resolve"),
        (["--port", str(busy_port)], f"view: port={busy_port} on host='127.0.0.1': cannot bind"),
    ):
        args = _view_parser().parse_args(["view", "--scene", "kitchen_00", *argv])
        assert args.func(args) == 2
        err = capsys.readouterr().err
        assert err.startswith(message) and err.count("\n") == 1
