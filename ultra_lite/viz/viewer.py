"""A viser 3D viewer for scenes, episodes and generator tasks.

From Python (or a notebook)::

    from ultra_lite.viz.viewer import show
    h = show("kitchen_00", records=episodes, tasks=tasks)   # serves on 127.0.0.1, a free port
    print(h.url)          # open it in a browser
    h.set_time(5)         # move the agent to step 5 of the selected episode
    h.stop()              # shut the server down (also: ``with show(...) as h: ...``)

From the shell: ``ultra-lite view --scene kitchen_00 --run runs/quick/ultra__seed0``.

What it shows:

* the scene extruded to 3D: walls as thin boxes ``wall_height`` high, furniture and objects as
  boxes with their ``z = (base, top)`` and colours, the room floors and a 0.25 m floor grid;
* episode trajectories as thick line segments a few centimetres above the floor, one segment
  per step, coloured by the sub-policy that acted (the colour-blind-safe palette of
  ``viz.common.SUBPOLICY_COLORS``; toggle "sub-policy colours" off for one colour per episode);
  a black ball at the start and a white, black-edged cube at the end; object targets outlined
  in gold, pose targets as a gold ball;
* generator tasks as thinner grey paths whose darkness grows with the task index, with
  their targets (achromatic, so no task shares a sub-policy's colour);
* the agent as a coordinate frame (x = heading) with a camera frustum at ``CAMERA_HEIGHT``,
  pitched by the horizon, showing the egocentric image of the current step (from
  ``record["frames"]`` or :class:`ultra_lite.render.camera.Camera` at ``IMAGE_SIZE`` pixels,
  shown ``IMAGE_UPSCALE`` times larger in the control panel; skipped if neither exists).

The default camera looks down on the scene steeply (``CAMERA_ELEVATION_DEG`` above the floor)
and the walls are drawn half-transparent, so that no wall hides a start or a trajectory.

GUI: an episode dropdown, a step slider, play/pause and speed, and checkboxes for the layers
(evaluation episodes, all episodes or only the selected one, generator tasks, sub-policy
colours, walls).

Notebooks: ``h.show_in_notebook()`` embeds the live server in an IFrame (interactive, the GUI
works, the kernel must keep running); ``h.show_in_notebook(snapshot=True)`` (or
``h.snapshot_html()``) embeds a static, self-contained snapshot of the current 3D scene
(viser's scene serializer) that survives in a saved notebook but has no GUI. The server always
binds 127.0.0.1 unless told otherwise; on a remote machine forward the port
(``ssh -L PORT:127.0.0.1:PORT host``).
"""

from __future__ import annotations

import math
import socket
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import viser
from viser import transforms as vtf

from ultra_lite.world.lattice import CAMERA_HEIGHT, FOV_DEG, GRID
from ultra_lite.world.scene import Box, Scene

from .common import ACTION_NAMES, END_COLOR, START_COLOR, _is_pose, _options, _pose, as_scene, subpolicy_color

__all__ = ["ViewerHandle", "ViewerError", "check_address", "default_camera", "show", "box_node_count"]

MAX_PORT = 65535


class ViewerError(ValueError):
    """A host or port the viewer cannot serve on."""


def check_address(host: str, port: int | None) -> tuple[str, int]:
    """Check that the viewer can serve on ``host:port`` before starting viser; return them.

    ``port`` is an integer in 0..65535 (0 or None: a free port chosen by the OS); ``host`` must
    resolve (``socket.getaddrinfo``) and a socket must bind to it and the port. Raises
    :class:`ViewerError` naming the value. Checked here because viser's server thread, given a
    port out of range or a host that does not resolve, retries in the background and never
    reports ready, so the command hung.
    """
    if port is None:
        port = 0
    if isinstance(port, bool) or not isinstance(port, (int, np.integer)):
        raise ViewerError(f"port={port!r}: expected an integer in 0..{MAX_PORT} (0: any free port)")
    port = int(port)
    if not 0 <= port <= MAX_PORT:
        raise ViewerError(f"port={port}: not in 0..{MAX_PORT} (0: any free port)")
    if not isinstance(host, str) or not host.strip():
        raise ViewerError(f"host={host!r}: expected an interface name or address, e.g. 127.0.0.1 "
                          f"(0.0.0.0 for every interface)")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (socket.gaierror, UnicodeError) as e:
        raise ViewerError(f"host={host!r}: does not resolve ({e})") from None
    family, kind, proto, _, addr = infos[0]
    try:
        with socket.socket(family, kind, proto) as s:
            # as asyncio's server does (SO_REUSEADDR), so that a port in TIME_WAIT is not refused
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind(addr)
    except OSError as e:
        what = f"port={port} on host={host!r}" if port else f"host={host!r}"
        raise ViewerError(f"{what}: cannot bind ({e.strerror or e})") from None
    return host, port

WALL_THICKNESS = 0.06
WALL_COLOR = (205, 205, 210)
FLOOR_RGB = {
    "kitchen": (236, 226, 204),
    "living_room": (230, 218, 200),
    "bedroom": (224, 216, 232),
    "bathroom": (214, 230, 236),
}
PATH_Z = 0.04
TASK_Z = 0.025
PATH_THICKNESS = 0.09
"""Trajectory width in metres (world units): about a third of a lattice cell."""
TASK_THICKNESS = 0.04
TASK_LIGHT, TASK_DARK = (175, 175, 175), (100, 100, 100)
"""The generator tasks' grey ramp (first task light, last dark)."""
START_RADIUS, END_SIZE = 0.2, 0.2
WALL_OPACITY = 0.55
IMAGE_SIZE = 128
"""Side of the egocentric image the viewer renders (pixels; the camera's largest size)."""
IMAGE_UPSCALE = 2
"""Each rendered pixel is shown as an ``IMAGE_UPSCALE``-pixel square (nearest neighbour): a
256-pixel image in the panel and on the frustum, no detail invented."""
CAMERA_ELEVATION_DEG = 68.0
"""Angle of the default camera's line of sight above the floor plane."""
EPISODE_COLORS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
                  (140, 86, 75), (227, 119, 194), (23, 190, 207), (188, 189, 34), (57, 59, 121))


def _hex_rgb(h: str) -> tuple[int, int, int]:
    h = h.lstrip("#")
    return (int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16))


def _yaw_wxyz(heading_deg: float) -> tuple[float, float, float, float]:
    a = math.radians(heading_deg) / 2
    return (math.cos(a), 0.0, 0.0, math.sin(a))


def _camera_wxyz(horizon_deg: float) -> np.ndarray:
    """Camera orientation in the agent's frame (x forward, y left, z up), OpenCV convention
    (+z forward, +x right, +y down); ``horizon`` positive looks down."""
    p = math.radians(horizon_deg)
    fwd = np.array([math.cos(p), 0.0, -math.sin(p)])
    right = np.array([0.0, -1.0, 0.0])
    down = np.cross(fwd, right)
    return vtf.SO3.from_matrix(np.stack([right, down, fwd], axis=1)).wxyz


def _rect_cells(outline) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate a rectilinear polygon: cut it on its own x and y coordinates and keep the
    cells whose centre is inside. Returns (vertices (V, 3), faces (F, 3))."""
    from ultra_lite.world.scene import point_in_polygon

    xs = sorted({p[0] for p in outline})
    ys = sorted({p[1] for p in outline})
    verts, faces = [], []
    for i in range(len(xs) - 1):
        for j in range(len(ys) - 1):
            cx, cy = (xs[i] + xs[i + 1]) / 2, (ys[j] + ys[j + 1]) / 2
            if not point_in_polygon(cx, cy, outline):
                continue
            b = len(verts)
            verts += [(xs[i], ys[j], 0.0), (xs[i + 1], ys[j], 0.0), (xs[i + 1], ys[j + 1], 0.0), (xs[i], ys[j + 1], 0.0)]
            faces += [(b, b + 1, b + 2), (b, b + 2, b + 3)]
    return np.array(verts, dtype=np.float32).reshape(-1, 3), np.array(faces, dtype=np.uint32).reshape(-1, 3)


def _box_edges(b: Box, pad: float = 0.04) -> np.ndarray:
    x0, y0, x1, y1 = b.bounds
    x0, y0, x1, y1 = x0 - pad, y0 - pad, x1 + pad, y1 + pad
    z0, z1 = max(b.z[0] - pad, 0.0), b.z[1] + pad
    c = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    segs = []
    for z in (z0, z1):
        segs += [[(*c[k], z), (*c[(k + 1) % 4], z)] for k in range(4)]
    segs += [[(*c[k], z0), (*c[k], z1)] for k in range(4)]
    return np.array(segs, dtype=np.float32)


def box_node_count(scene: Scene) -> int:
    """The number of box nodes the viewer adds for ``scene``: walls + furniture + objects."""
    return len(scene.walls) + len(scene.furniture) + len(scene.objects)


def _upscale(img: np.ndarray) -> np.ndarray:
    """``img`` (H, W, 3) with each pixel repeated ``IMAGE_UPSCALE`` times along both axes."""
    return np.repeat(np.repeat(img, IMAGE_UPSCALE, axis=0), IMAGE_UPSCALE, axis=1)


def _linear_u8(rgb: np.ndarray) -> np.ndarray:
    """sRGB colours (uint8) to the linear values viser's per-vertex line colours expect.

    viser hands a line's per-vertex colours to three.js as they are, which treats them as linear
    and encodes them to sRGB for the screen: #0072B2 came out as a light cyan. Decoding sRGB here
    first makes the screen show the palette's own colours (a single colour, passed as one tuple,
    is already treated as sRGB)."""
    c = np.asarray(rgb, dtype=np.float64) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return np.round(lin * 255.0).astype(np.uint8)


def _rgb(hex_color: str) -> tuple[int, int, int]:
    return _hex_rgb(hex_color)


def default_camera(scene: Scene) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """``(position, look_at)`` of the viewer's initial camera for ``scene``: from the south,
    ``CAMERA_ELEVATION_DEG`` above the floor, far enough to frame the whole scene, aimed a little
    east of its centre so that the scene clears the control panel."""
    x0, y0, x1, y1 = scene.bounds()
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    span = max(x1 - x0, y1 - y0)
    dist = 1.15 * span + 1.5
    e = math.radians(CAMERA_ELEVATION_DEG)
    cx += 0.12 * span  # the control panel covers the right of the page: the scene sits left of it
    return (cx, cy - dist * math.cos(e), dist * math.sin(e)), (cx, cy, 0.0)


def _label(i: int, r: Mapping) -> str:
    tgt = r.get("target")
    tgt = tgt if isinstance(tgt, str) else ("goal pose" if _is_pose(tgt) else "?")
    ok = "success" if r.get("success") else "failure"
    steps = max(len(r.get("poses") or []) - 1, 0)
    return f"{i}: {tgt}, {steps} steps, {ok}"


@dataclass
class ViewerHandle:
    """A running viewer. ``url``/``port``/``host``; ``server`` is the :class:`viser.ViserServer`.

    ``nodes`` holds the scene handles by layer (``"walls"``, ``"furniture"``, ``"objects"``,
    ``"floor"``, ``"episodes"``, ``"tasks"``); ``agent`` is the agent's frame, ``frustum`` its
    camera; ``gui`` the GUI handles by name.
    """

    server: viser.ViserServer
    scene: Scene
    records: list[dict]
    tasks: list[dict]
    host: str
    port: int
    nodes: dict[str, list] = field(default_factory=dict)
    gui: dict[str, Any] = field(default_factory=dict)
    agent: Any = None
    frustum: Any = None
    episode: int = 0
    t: int = 0
    _camera: Any = None
    _image_cache: dict = field(default_factory=dict)
    _lock: Any = field(default_factory=threading.RLock)
    _playing: threading.Event = field(default_factory=threading.Event)
    _stopped: threading.Event = field(default_factory=threading.Event)
    _player: threading.Thread | None = None

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host  # an IPv6 address is bracketed in a URL
        return f"http://{host}:{self.port}"

    # ------------------------------------------------------------------ time and episodes
    @property
    def record(self) -> dict | None:
        return self.records[self.episode] if self.records else None

    def num_steps(self) -> int:
        """Number of poses of the selected episode (0 without episodes)."""
        r = self.record
        return len(r.get("poses") or []) if r else 0

    def pose_at(self, t: int) -> tuple[float, float, float, float] | None:
        r = self.record
        if not r or not r.get("poses"):
            return None
        t = max(0, min(int(t), len(r["poses"]) - 1))
        return _pose(r["poses"][t])

    def set_time(self, t: int) -> None:
        """Move the agent to pose ``t`` of the selected episode (clamped); updates the slider."""
        with self._lock:
            t = max(0, min(int(t), max(self.num_steps() - 1, 0)))
            self._apply_time(t)
            slider = self.gui.get("time")
            if slider is not None and slider.value != t:
                slider.value = t

    def set_episode(self, i: int) -> None:
        """Select episode ``i``: its trajectory is emphasised and the agent replays it from t=0."""
        if not self.records:
            return
        with self._lock:
            self.episode = max(0, min(int(i), len(self.records) - 1))
            dd = self.gui.get("episode")
            if dd is not None:
                label = dd.options[self.episode]
                if dd.value != label:
                    dd.value = label
            slider = self.gui.get("time")
            if slider is not None:
                slider.max = max(self.num_steps() - 1, 1)
            self._refresh_visibility()
            self.set_time(0)

    def play(self) -> None:
        self._playing.set()
        if "play" in self.gui:
            self.gui["play"].label = "Pause"

    def pause(self) -> None:
        self._playing.clear()
        if "play" in self.gui:
            self.gui["play"].label = "Play"

    def _apply_time(self, t: int) -> None:
        self.t = t
        pose = self.pose_at(t)
        if pose is None or self.agent is None:
            return
        x, y, h, v = pose
        self.agent.position = (x, y, 0.0)
        self.agent.wxyz = _yaw_wxyz(h)
        if self.frustum is not None:
            self.frustum.wxyz = _camera_wxyz(v)
            img = self._image(t)
            if img is not None:
                self.frustum.image = img
                if "image" in self.gui:
                    self.gui["image"].image = img
        info = self.gui.get("info")
        if info is not None:
            r = self.record
            acts = r.get("actions") or []
            opts = _options(r, len(acts))
            act = ACTION_NAMES[acts[t]] if t < len(acts) and 0 <= acts[t] < len(ACTION_NAMES) else "(end)"
            opt = f"sub-policy {opts[t]}" if t < len(opts) and opts[t] >= 0 else "-"
            info.content = (f"**step {t}/{max(self.num_steps() - 1, 0)}** · pose ({x:.2f}, {y:.2f}, "
                            f"{h:.0f}°, {v:+.0f}°)  \nnext action: {act} · {opt}")

    def _image(self, t: int):
        r = self.record
        frames = r.get("frames") if r else None
        if frames is not None and t < len(frames) and frames[t] is not None:
            return _upscale(np.asarray(frames[t], dtype=np.uint8))
        if self._camera is None:
            return None
        key = tuple(r["poses"][t])
        if key not in self._image_cache:
            try:
                self._image_cache[key] = _upscale(np.asarray(self._camera.render(key), dtype=np.uint8))
            except Exception:
                self._image_cache[key] = None
        return self._image_cache[key]

    def _refresh_visibility(self) -> None:
        g = self.gui
        show_eps = g["episodes"].value if "episodes" in g else True
        show_all = g["all_episodes"].value if "all_episodes" in g else True
        colors = g["subpolicy_colors"].value if "subpolicy_colors" in g else True
        for i, ep in enumerate(self.nodes.get("episodes", [])):
            ep["group"].visible = bool(show_eps and (show_all or i == self.episode))
            ep["options"].visible = bool(colors)
            ep["plain"].visible = not colors
        if "tasks_layer" in self.nodes:
            self.nodes["tasks_layer"].visible = bool(g["tasks"].value) if "tasks" in g else True
        if "walls_layer" in self.nodes:
            self.nodes["walls_layer"].visible = bool(g["walls"].value) if "walls" in g else True

    # ------------------------------------------------------------------ notebook and lifecycle
    def snapshot_html(self, dark_mode: bool = False) -> str:
        """A self-contained HTML page with a static snapshot of the current 3D scene."""
        return self.server.get_scene_serializer().as_html(dark_mode=dark_mode)

    def show_in_notebook(self, height: int = 520, snapshot: bool = False):
        """Display in Jupyter: the live server in an IFrame, or (``snapshot=True``) an embedded
        static snapshot that stays in the saved notebook. Returns the IPython display object."""
        from IPython.display import HTML, IFrame, display

        if snapshot:
            import html

            # wrapped in a div, as viser does, so that IPython does not suggest IFrame
            obj = HTML(f'<div style="border:1px solid #ddd"><iframe srcdoc="'
                       f'{html.escape(self.snapshot_html(), quote=True)}" width="100%" height="{height}" '
                       f'style="border:none;display:block"></iframe></div>')
        else:
            obj = IFrame(self.url, width="100%", height=height)
        display(obj)
        return obj

    def stop(self) -> None:
        """Stop playback and the server (the port is closed on return). Idempotent."""
        if self._stopped.is_set():
            return
        self._stopped.set()
        self._playing.clear()
        if self._player is not None:
            self._player.join(timeout=2.0)
        self.server.stop()

    def __enter__(self) -> ViewerHandle:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def _play_loop(self) -> None:
        while not self._stopped.is_set():
            if not self._playing.wait(timeout=0.2):
                continue
            speed = float(self.gui["speed"].value) if "speed" in self.gui else 4.0
            time.sleep(1.0 / max(speed, 0.1))
            if not self._playing.is_set() or self._stopped.is_set():
                continue
            n = self.num_steps()
            if n <= 1:
                self.pause()
                continue
            nxt = self.t + 1
            if nxt >= n:
                loop = self.gui["loop"].value if "loop" in self.gui else False
                if not loop:
                    self.pause()
                    continue
                nxt = 0
            self.set_time(nxt)


# --------------------------------------------------------------------------- building the scene


def _add_scene(server: viser.ViserServer, scene: Scene) -> dict[str, list]:
    s = server.scene
    nodes: dict[str, Any] = {"walls": [], "furniture": [], "objects": [], "floor": []}
    x0, y0, x1, y1 = scene.bounds()
    for k, room in enumerate(scene.rooms):
        v, f = _rect_cells(room.outline)
        if len(f):
            nodes["floor"].append(s.add_mesh_simple(f"/scene/floor/{k}", v, f, color=FLOOR_RGB.get(room.category,
                                                    (225, 225, 225)), side="double", position=(0, 0, -0.005),
                                                    receive_shadow=0.3, cast_shadow=False))
    w, h = x1 - x0 + 1.0, y1 - y0 + 1.0
    nodes["grid"] = s.add_grid("/scene/grid", width=math.ceil(w / GRID) * GRID, height=math.ceil(h / GRID) * GRID,
                               plane="xy", cell_size=GRID, section_size=1.0, position=((x0 + x1) / 2, (y0 + y1) / 2, 0.0),
                               cell_color=(190, 190, 190), section_color=(130, 130, 130), shadow_opacity=0.15)
    nodes["walls_layer"] = s.add_frame("/scene/walls", show_axes=False)
    H = float(scene.wall_height)
    for k, (a, b) in enumerate(scene.walls):
        (ax_, ay), (bx, by) = a, b
        length = math.hypot(bx - ax_, by - ay)
        ang = math.atan2(by - ay, bx - ax_)
        nodes["walls"].append(s.add_box(f"/scene/walls/{k}", color=WALL_COLOR, opacity=WALL_OPACITY,
                                        dimensions=(length + WALL_THICKNESS, WALL_THICKNESS, H),
                                        position=((ax_ + bx) / 2, (ay + by) / 2, H / 2), wxyz=_yaw_wxyz(math.degrees(ang))))
    for layer, boxes in (("furniture", scene.furniture), ("objects", scene.objects)):
        for b in boxes:
            (cx, cy), (bw, bd), (z0, z1) = b.center, b.size, b.z
            nodes[layer].append(s.add_box(f"/scene/{layer}/{b.id}", color=tuple(int(c) for c in b.color),
                                          dimensions=(bw, bd, z1 - z0), position=(cx, cy, (z0 + z1) / 2)))
    return nodes


def _segments(poses: np.ndarray, z: float) -> np.ndarray:
    p = np.column_stack([poses[:, 0], poses[:, 1], np.full(len(poses), z)])
    return np.stack([p[:-1], p[1:]], axis=1).astype(np.float32)


def _add_episodes(server: viser.ViserServer, scene: Scene, records: list[dict]) -> list[dict]:
    s = server.scene
    out = []
    for i, r in enumerate(records):
        poses = np.array([_pose(p) for p in r.get("poses") or []], dtype=float).reshape(-1, 4)
        g = f"/episodes/{i}"
        ep: dict[str, Any] = {"group": s.add_frame(g, show_axes=False)}
        n = max(len(poses) - 1, 0)
        z = PATH_Z + 0.002 * (i % 5)
        segs = _segments(poses, z) if n else np.zeros((1, 2, 3), np.float32)
        if n:
            cols = _linear_u8(np.array([_hex_rgb(subpolicy_color(o)) for o in _options(r, n)], dtype=np.uint8))
            cols = np.repeat(cols[:, None, :], 2, axis=1)
        else:
            cols = np.zeros((1, 2, 3), np.uint8)
        ep["n_segments"] = n
        ep["options"] = s.add_line_segments(f"{g}/path_options", segs, cols, thickness=PATH_THICKNESS)
        ep["plain"] = s.add_line_segments(f"{g}/path_plain", segs, EPISODE_COLORS[i % len(EPISODE_COLORS)],
                                          thickness=PATH_THICKNESS, visible=False)
        if len(poses):
            ep["start"] = s.add_icosphere(f"{g}/start", radius=START_RADIUS, color=_rgb(START_COLOR),
                                          position=(poses[0, 0], poses[0, 1], START_RADIUS))
            ex, ey = poses[-1, 0], poses[-1, 1]
            ep["end"] = s.add_box(f"{g}/end", color=_rgb(END_COLOR), dimensions=(END_SIZE,) * 3,
                                  position=(ex, ey, END_SIZE / 2))
            ep["end_edges"] = s.add_line_segments(
                f"{g}/end_edges", _box_edges(Box(id="end", kind="end", center=(ex, ey), size=(END_SIZE, END_SIZE),
                                                 z=(0.0, END_SIZE), color=(0, 0, 0)), pad=0.005), (0, 0, 0),
                thickness=0.015)
        tgt = r.get("target")
        if isinstance(tgt, str):
            boxes = scene.instances(tgt)
            if boxes:
                edges = np.concatenate([_box_edges(b) for b in boxes])
                ep["target"] = s.add_line_segments(f"{g}/target", edges, (255, 196, 0), thickness=0.02)
        elif _is_pose(tgt):
            tx, ty, th, _ = _pose(tgt)
            ep["target"] = s.add_icosphere(f"{g}/target", radius=0.1, color=(255, 196, 0), position=(tx, ty, 0.1))
            d = np.array([[[tx, ty, 0.1], [tx + 0.35 * math.cos(math.radians(th)),
                                            ty + 0.35 * math.sin(math.radians(th)), 0.1]]], np.float32)
            ep["target_heading"] = s.add_line_segments(f"{g}/target_heading", d, (255, 196, 0), thickness=0.03)
        out.append(ep)
    return out


def _add_tasks(server: viser.ViserServer, tasks: list[dict], max_tasks: int) -> tuple[Any, list]:
    s = server.scene
    layer = s.add_frame("/tasks", show_axes=False)
    tasks = sorted(tasks, key=lambda t: t.get("task_index", 0))
    if max_tasks and len(tasks) > max_tasks:
        idx = np.unique(np.linspace(0, len(tasks) - 1, max_tasks).round().astype(int))
        tasks = [tasks[i] for i in idx]
    if not tasks:
        return layer, []
    lo = min(t.get("task_index", 0) for t in tasks)
    hi = max(max(t.get("task_index", 0) for t in tasks), lo + 1)
    handles = []
    light, dark = np.array(TASK_LIGHT), np.array(TASK_DARK)
    for n, t in enumerate(tasks):
        path = t.get("path") or [t.get("start"), t.get("target")]
        path = [p for p in path if p is not None]
        if len(path) < 2:
            continue
        u = (t.get("task_index", 0) - lo) / (hi - lo)
        col = tuple(int(c) for c in (light + u * (dark - light)))
        poses = np.array([_pose(p) for p in path])
        segs = _segments(poses, TASK_Z)
        handles.append(s.add_line_segments(f"/tasks/{n}/path", segs, col, thickness=TASK_THICKNESS))
        tx, ty, _, _ = _pose(path[-1])
        s.add_icosphere(f"/tasks/{n}/target", radius=0.045, color=col, position=(tx, ty, TASK_Z))
    return layer, handles


def _add_gui(h: ViewerHandle) -> None:
    gui = h.server.gui
    g = h.gui
    gui.configure_theme(control_width="large")  # room for a legible egocentric image
    g["info_title"] = gui.add_markdown(f"**{h.scene.id}** ({h.scene.category}) — {len(h.records)} episodes, "
                                       f"{len(h.tasks)} generator tasks")
    if h.records:
        opts = [_label(i, r) for i, r in enumerate(h.records)]
        g["episode"] = gui.add_dropdown("Episode", opts, initial_value=opts[0])
        g["time"] = gui.add_slider("Step", min=0, max=max(h.num_steps() - 1, 1), step=1, initial_value=0)
        g["play"] = gui.add_button("Play")
        g["speed"] = gui.add_slider("Speed (steps/s)", min=1, max=20, step=1, initial_value=4)
        g["loop"] = gui.add_checkbox("Loop", initial_value=False)
        g["info"] = gui.add_markdown("")

        @g["episode"].on_update
        def _(_evt) -> None:
            label = g["episode"].value
            if label in g["episode"].options:
                i = list(g["episode"].options).index(label)
                if i != h.episode:
                    h.set_episode(i)

        @g["time"].on_update
        def _(_evt) -> None:
            t = int(g["time"].value)
            if t != h.t:
                with h._lock:
                    h._apply_time(max(0, min(t, max(h.num_steps() - 1, 0))))

        @g["play"].on_click
        def _(_evt) -> None:
            if h._playing.is_set():
                h.pause()
            else:
                if h.t >= h.num_steps() - 1:
                    h.set_time(0)
                h.play()

    with gui.add_folder("Layers"):
        g["episodes"] = gui.add_checkbox("Evaluation episodes", initial_value=True)
        g["all_episodes"] = gui.add_checkbox("All episodes (else selected only)", initial_value=True)
        g["subpolicy_colors"] = gui.add_checkbox("Sub-policy colours", initial_value=True)
        g["tasks"] = gui.add_checkbox("Generator tasks", initial_value=True)
        g["walls"] = gui.add_checkbox("Walls", initial_value=True)
    for key in ("episodes", "all_episodes", "subpolicy_colors", "tasks", "walls"):
        g[key].on_update(lambda _evt: h._refresh_visibility())
    if h.frustum is not None and h._image(0) is not None:
        g["image"] = gui.add_image(h._image(0), label="Egocentric view")
    # legend of sub-policy colours actually used
    used = sorted({o for r in h.records for o in _options(r, max(len(r.get("poses") or []) - 1, 0))})
    if used:
        items = " ".join(f'<span style="color:{subpolicy_color(o)}">■</span> {o if o >= 0 else "none"}' for o in used)
        g["legend"] = gui.add_html(f'<div style="font-size:0.85em">sub-policies: {items} · start ● black · '
                                   f'end ■ white{" · generator tasks: grey" if h.tasks else ""}</div>')


def show(scene: Scene | str, records: Sequence[Mapping] | Mapping | None = None,
         tasks: Sequence[Mapping] | None = None, port: int | None = None, host: str = "127.0.0.1",
         image_size: int = IMAGE_SIZE, camera=None, max_tasks: int = 300, verbose: bool = False) -> ViewerHandle:
    """Serve ``scene`` (a Scene or an id) with episode ``records`` and generator ``tasks`` in 3D.

    ``port=None`` (or 0) lets the OS choose a free port (``handle.port``/``handle.url`` tell
    which); a given port must be free. ``host`` defaults to ``127.0.0.1`` (local only); a bad
    host or port raises :class:`ViewerError` before any server starts (:func:`check_address`).
    ``camera``: an object with ``render(pose) -> (H, W, 3) uint8``; by default
    ``render.camera.Camera(scene, image_size, image_size)`` when that module is importable.
    Tasks of other scenes are left out (tasks without a ``"scene"`` are kept); at most
    ``max_tasks`` are drawn, evenly thinned.
    Returns a :class:`ViewerHandle`; call ``.stop()`` (or use it as a context manager).
    """
    host, port = check_address(host, port)
    scene = as_scene(scene)
    if isinstance(records, Mapping):
        records = [records]
    records = [dict(r) for r in (records or []) if r.get("poses")]
    tasks = [dict(t) for t in (tasks or []) if t.get("scene") in (None, scene.id)]
    server = viser.ViserServer(host=host, port=port, verbose=verbose)
    try:
        if port and server.get_port() != port:
            # viser moves on to the next port when one is taken (taken since check_address)
            raise ViewerError(f"port={port} on host={host!r}: taken (viser fell back to {server.get_port()})")
        server.scene.set_up_direction("+z")
        server.initial_camera.position, server.initial_camera.look_at = default_camera(scene)
        h = ViewerHandle(server=server, scene=scene, records=records, tasks=tasks, host=host,
                         port=server.get_port())
        h.nodes.update(_add_scene(server, scene))
        h.nodes["episodes"] = _add_episodes(server, scene, records)
        h.nodes["tasks_layer"], h.nodes["tasks"] = _add_tasks(server, tasks, max_tasks)
        if records:
            if camera is None and not any(r.get("frames") is not None for r in records):
                from .scene_drawing import _default_camera

                camera = _default_camera(scene, image_size)
            h._camera = camera
            h.agent = server.scene.add_frame("/agent", axes_length=0.35, axes_radius=0.02, origin_radius=0.05)
            server.scene.add_icosphere("/agent/body", radius=0.08, color=(250, 250, 250), position=(0, 0, 0.3),
                                       opacity=0.6)  # above and smaller than the start ball, which stays visible
            h.frustum = server.scene.add_camera_frustum("/agent/camera", fov=math.radians(FOV_DEG), aspect=1.0,
                                                        scale=0.45, color=(30, 30, 30),
                                                        position=(0.0, 0.0, CAMERA_HEIGHT))
        _add_gui(h)
        h._refresh_visibility()
        if records:
            h._apply_time(0)
        h._player = threading.Thread(target=h._play_loop, name="ultra-lite-viewer-player", daemon=True)
        h._player.start()
        return h
    except BaseException:
        server.stop()
        raise
