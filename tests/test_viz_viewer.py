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
def viewer():
    scene = make_scene()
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
        assert sum(isinstance(hd, BoxHandle) for hd in registry.values()) == n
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
