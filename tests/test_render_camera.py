"""The raster camera against hand-computed geometry (see ultra_lite/render/camera.py's docstring)."""

import math

import numpy as np
import pytest

from ultra_lite.render.camera import CHUNK, PALETTES, Camera
from ultra_lite.world.lattice import CAMERA_HEIGHT, GRID, LatticePose, PoseError
from ultra_lite.world.scene import Box, Room, Scene

MAGENTA = (255, 0, 255)
WALL_H = 2.5


def square_room(w=4.0, d=4.0, cat="kitchen", furniture=(), objects=(), extra_walls=()):
    outline = ((0.0, 0.0), (w, 0.0), (w, d), (0.0, d))
    walls = tuple((outline[k], outline[(k + 1) % 4]) for k in range(4)) + tuple(extra_walls)
    return Scene("t", cat, 0, WALL_H, (Room(cat, outline),), walls, tuple(furniture), tuple(objects))


def box(bid, center, size, z, color=MAGENTA, kind="table", on=None):
    return Box(bid, kind, center, size, z, color, on)


def pose(x, y, h=0, v=1):
    return LatticePose(round(x / GRID), round(y / GRID), h, v)


def expected_rows(z0, z1, d, H=64, f=32.0, horizon_deg=0.0):
    """Rows covered by a surface spanning heights [z0, z1] at perpendicular distance d."""
    shift = f * math.tan(math.radians(horizon_deg))
    y_top = H / 2 - f * (z1 - CAMERA_HEIGHT) / d - shift
    y_bot = H / 2 - f * (z0 - CAMERA_HEIGHT) / d - shift
    top = min(max(math.ceil(y_top - 0.5), 0), H)
    bot = min(max(math.ceil(y_bot - 0.5), 0), H)
    return top, bot


def is_magenta(img):
    img = img.astype(int)
    return (img[..., 0] > 90) & (img[..., 2] > 90) & (img[..., 1] < 40)


# --------------------------------------------------------------------------- walls


@pytest.mark.parametrize("x", [1.0, 2.0, 2.5, 3.0])
def test_wall_at_known_distance_fills_known_rows(x):
    cam = Camera(square_room())
    d = 4.0 - x
    rgb, depth = cam.render(pose(x, 2.0), depth=True)
    top, bot = expected_rows(0.0, WALL_H, d)
    for c in (31, 32):
        col = depth[:, c]
        wall_rows = np.flatnonzero(np.isclose(col, d, atol=1e-4))
        assert abs(wall_rows.min() - top) <= 1 and abs(wall_rows.max() + 1 - bot) <= 1
        assert len(wall_rows) == pytest.approx(bot - top, abs=1)
        assert np.all(col[:top] < d - 1e-3) and np.all(
            col[bot:] < d - 1e-3
        )  # ceiling above, floor below: nearer
    # colour: wall rows differ from the ceiling just above and the floor just below
    if top > 0:
        assert not np.array_equal(rgb[top - 1, 32], rgb[(top + bot) // 2, 32])
    if bot < 64:
        assert not np.array_equal(rgb[bot, 32], rgb[(top + bot) // 2, 32])


def test_wall_rows_exact_at_two_metres():
    """64x64, fov 90: f = 32; the wall 2 m ahead covers rows 16..55 (the docstring's example)."""
    cam = Camera(square_room())
    assert cam.f == pytest.approx(32.0)
    depth = cam.render_depth(pose(2.0, 2.0))
    rows = np.flatnonzero(np.isclose(depth[:, 20], 2.0, atol=1e-4))
    assert rows.min() == 16 and rows.max() == 55


def test_floor_and_ceiling_depth_follow_row_formula():
    cam = Camera(square_room())
    depth = cam.render_depth(pose(2.0, 2.0))
    f, cy = 32.0, 32.0
    for r in (58, 60, 63):
        assert depth[r, 32] == pytest.approx(f * CAMERA_HEIGHT / (r + 0.5 - cy), rel=1e-5)
    for r in (0, 5, 10):
        assert depth[r, 32] == pytest.approx(f * (WALL_H - CAMERA_HEIGHT) / (cy - r - 0.5), rel=1e-5)


@pytest.mark.parametrize("v,horizon", [(0, -30.0), (2, 30.0)])
def test_look_up_and_down_shift_the_horizon_by_f_tan30(v, horizon):
    cam = Camera(square_room())
    d = 2.0
    base = cam.render_depth(pose(2.0, 2.0, v=1))
    tilted = cam.render_depth(pose(2.0, 2.0, v=v))
    top, bot = expected_rows(0.0, WALL_H, d, horizon_deg=horizon)
    rows = np.flatnonzero(np.isclose(tilted[:, 32], d, atol=1e-4))
    assert abs(rows.min() - top) <= 1 and abs(rows.max() + 1 - bot) <= 1
    # LookDown (+30) moves the picture up by f tan 30 = 18.5 rows (more floor); LookUp moves it down
    shift = 32.0 * math.tan(math.radians(30.0))
    base_bot = np.flatnonzero(np.isclose(base[:, 32], d, atol=1e-4)).max()
    if v == 2:
        assert base_bot - rows.max() == pytest.approx(shift, abs=1)
        assert (tilted[:, 32] < d).sum() > (base[:, 32] < d).sum()  # more floor rows
    else:
        base_top = np.flatnonzero(np.isclose(base[:, 32], d, atol=1e-4)).min()
        assert rows.min() - base_top == pytest.approx(shift, abs=1)


def test_perpendicular_distance_no_fisheye():
    """A wall straight ahead has the same depth in every column (fish-eye corrected)."""
    cam = Camera(square_room())
    depth = cam.render_depth(pose(2.0, 2.0))
    assert np.allclose(depth[32, :], 2.0, atol=1e-4)


# --------------------------------------------------------------------------- boxes


def test_box_straight_ahead_is_in_the_centre_columns_only():
    # box face at x = 2.8, 1.8 m ahead, y in [1.8, 2.2]: columns with |c + 0.5 - 32| <= 32 * 0.2 / 1.8
    scene = square_room(furniture=[box("b", (3.0, 2.0), (0.4, 0.4), (0.0, 1.0))])
    cam = Camera(scene)
    img = cam.render(pose(1.0, 2.0))
    cols = np.flatnonzero(is_magenta(img).any(axis=0))
    assert cols.min() >= 27 and cols.max() <= 36
    assert {30, 31, 32, 33} <= set(cols.tolist())
    rows = np.flatnonzero(is_magenta(img[:, 31:33]).any(axis=1))
    top, bot = expected_rows(0.0, 1.0, 1.8)
    assert rows.max() + 1 == pytest.approx(bot, abs=1)
    # rows above the near face's top are the box top (seen from 1.5 m), up to the far face's top edge
    far_top, _ = expected_rows(0.0, 1.0, 2.2)
    assert rows.min() == pytest.approx(far_top, abs=1)
    assert rows.min() < top
    # turning 90 degrees (north, west, south) moves it out of view
    for h in (2, 4, 6):
        assert not is_magenta(cam.render(pose(1.0, 2.0, h=h))).any()
    # at 45 degrees left (heading 1 = north-east) it is on the right half of the image
    img45 = cam.render(pose(1.0, 2.0, h=1))
    c45 = np.flatnonzero(is_magenta(img45).any(axis=0))
    assert len(c45) and c45.min() > 32


def test_box_colour_comes_from_the_scene():
    color = (30, 200, 40)
    scene = square_room(furniture=[box("b", (3.0, 2.0), (0.4, 0.4), (0.0, 1.0), color=color)])
    img = Camera(scene).render(pose(1.0, 2.0)).astype(float)
    px = img[50, 31]
    ratio = px / np.array(color, float)
    assert np.allclose(ratio, ratio[0], atol=0.05)  # same hue, only shaded


def test_box_behind_a_wall_is_not_drawn():
    inner = (((2.5, 0.5), (2.5, 3.5)),)
    b = box("b", (3.2, 2.0), (0.4, 0.4), (0.0, 1.0))
    seen = Camera(square_room(furniture=[b])).render(pose(1.0, 2.0))
    hidden = Camera(square_room(furniture=[b], extra_walls=inner)).render(pose(1.0, 2.0))
    assert is_magenta(seen).any()
    assert not is_magenta(hidden).any()


def test_low_box_shows_the_wall_above_it():
    # a 0.5 m box 2.2 m ahead (rows 47..53) in front of the wall 3 m ahead (rows 16..47)
    scene = square_room(furniture=[box("b", (3.4, 2.0), (0.4, 0.4), (0.0, 0.5))])
    depth = Camera(scene).render_depth(pose(1.0, 2.0))
    col = depth[:, 32]
    top, bot = expected_rows(0.0, 0.5, 2.2)
    assert (top, bot) == (47, 54)
    assert np.allclose(col[top:bot], 2.2, atol=1e-4)  # the box's near face
    w_top, w_bot = expected_rows(0.0, WALL_H, 3.0)
    far_top, _ = expected_rows(0.0, 0.5, 2.6)  # the box's top surface shows between its faces' top edges
    assert far_top == 44 and np.all((col[far_top:top] > 2.2) & (col[far_top:top] < 2.6))
    assert np.allclose(col[w_top:far_top], 3.0, atol=1e-4)  # the wall above it
    assert w_bot > top  # the wall's bottom is hidden by the box
    assert np.all(col[bot:] < 2.2)  # floor in front of the box


def test_object_on_furniture_shows_above_it():
    table = box("table_0", (3.0, 2.0), (0.8, 0.8), (0.0, 0.75), color=(120, 80, 50))
    obj = box("Bowl_0", (3.0, 2.0), (0.2, 0.2), (0.75, 0.95), kind="Bowl", on="table_0")
    img = Camera(square_room(furniture=[table], objects=[obj])).render(pose(1.0, 2.0))
    m = is_magenta(img[:, 28:36])
    assert m.any()
    table_top, _ = expected_rows(0.0, 0.75, 1.6)  # the table's near face starts here
    assert np.flatnonzero(m.any(axis=1)).max() < table_top


def test_tall_box_hides_what_is_behind_it():
    tall = box("fridge", (2.0, 2.0), (0.6, 0.6), (0.0, 2.0), color=(200, 200, 200))
    behind = box("b", (3.2, 2.0), (0.2, 0.2), (0.0, 1.0))
    img = Camera(square_room(furniture=[tall, behind])).render(pose(1.0, 2.0))
    assert not is_magenta(img).any()


# --------------------------------------------------------------------------- batch, shapes, errors


def _random_poses(scene, n, seed=0):
    from ultra_lite.render.bench import free_lattice_poses

    P = free_lattice_poses(scene)
    return P[np.random.default_rng(seed).integers(0, len(P), n)]


def test_batch_equals_single_renders_exactly():
    scene = square_room(
        furniture=[
            box("t", (1.0, 3.0), (0.8, 0.6), (0.0, 0.75), color=(120, 80, 50)),
            box("f", (3.5, 0.5), (0.6, 0.6), (0.0, 1.8), color=(220, 220, 225)),
        ],
        objects=[box("o", (1.0, 3.0), (0.2, 0.2), (0.75, 1.0), kind="Bowl", on="t")],
    )
    cam = Camera(scene)
    poses = _random_poses(scene, CHUNK + 17)
    batch, dbatch = cam.render_batch(poses, depth=True)
    assert batch.shape == (len(poses), 64, 64, 3) and batch.dtype == np.uint8
    for k in range(0, len(poses), 7):
        single, dsingle = cam.render(LatticePose(*map(int, poses[k])), depth=True)
        np.testing.assert_array_equal(single, batch[k])
        np.testing.assert_array_equal(dsingle, dbatch[k])
    # the tuple form (x, y, heading, horizon) is the same pose
    i, j, h, v = map(int, poses[3])
    np.testing.assert_array_equal(cam.render((i * GRID, j * GRID, h * 45, (-30, 0, 30)[v])), batch[3])
    out = np.empty_like(batch)
    assert cam.render_batch(poses, out=out) is out
    np.testing.assert_array_equal(out, batch)


@pytest.mark.parametrize("w,h", [(32, 32), (64, 64), (128, 128), (48, 33)])
def test_shapes_and_dtypes(w, h):
    cam = Camera(square_room(furniture=[box("b", (3.0, 2.0), (0.4, 0.4), (0.0, 1.0))]), width=w, height=h)
    img = cam.render(pose(1.0, 2.0))
    assert img.shape == (h, w, 3) and img.dtype == np.uint8
    assert cam.render_depth(pose(1.0, 2.0)).shape == (h, w)
    assert cam.render_depth(pose(1.0, 2.0)).dtype == np.float32
    assert cam.render_batch(np.zeros((0, 4), int)).shape == (0, h, w, 3)
    assert is_magenta(img).any()
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20  # textured, shaded: not flat


def test_depth_flag_returns_pair():
    cam = Camera(square_room(), depth=True)
    rgb, depth = cam.render(pose(2.0, 2.0))
    assert rgb.shape == (64, 64, 3) and depth.shape == (64, 64)
    rgbs, depths = cam.render_batch(np.array([[8, 8, 0, 1], [8, 8, 2, 0]]))
    assert rgbs.shape == (2, 64, 64, 3) and depths.shape == (2, 64, 64)


@pytest.mark.parametrize("field", ["width", "height"])
@pytest.mark.parametrize("value", [16, 31, 129, 512, 64.5, "64", True, None])
def test_bad_sizes_are_clear_errors(field, value):
    with pytest.raises(ValueError, match=field):
        Camera(square_room(), **{field: value})


def test_bad_fov_and_poses():
    with pytest.raises(ValueError, match="fov_deg"):
        Camera(square_room(), fov_deg=0)
    cam = Camera(square_room())
    with pytest.raises(ValueError, match="heading"):
        cam.render_batch(np.array([[4, 4, 8, 1]]))
    with pytest.raises(ValueError, match="horizon"):
        cam.render_batch(np.array([[4, 4, 0, 3]]))
    with pytest.raises(ValueError, match=r"\(N, 4\)"):
        cam.render_batch(np.zeros((3, 3), int))
    with pytest.raises(PoseError, match="x="):
        cam.render((1.1, 2.0, 0, 0))
    with pytest.raises(ValueError, match="out"):
        cam.render_batch(np.array([[4, 4, 0, 1]]), out=np.empty((2, 64, 64, 3), np.uint8))


def test_motion_changes_the_image():
    """Every action changes the view (texture and geometry make motion visible)."""
    cam = Camera(square_room(furniture=[box("b", (3.0, 3.0), (0.4, 0.4), (0.0, 1.0))]))
    p = pose(1.5, 2.0)
    a = cam.render(p)
    for q in (LatticePose(p.i + 1, p.j, 0, 1), LatticePose(p.i, p.j, 1, 1), LatticePose(p.i, p.j, 0, 2)):
        assert (np.abs(cam.render(q).astype(int) - a).sum(-1) > 10).mean() > 0.05


# --------------------------------------------------------------------------- palettes


def test_palettes_per_category_and_per_room():
    # a kitchen (x 0..4) and a bathroom (x 4..8) sharing the wall x = 4 with a doorway at y 1.5..2.5
    k_out = ((0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0))
    b_out = ((4.0, 0.0), (8.0, 0.0), (8.0, 4.0), (4.0, 4.0))
    walls = (
        ((0.0, 0.0), (8.0, 0.0)),
        ((8.0, 0.0), (8.0, 4.0)),
        ((8.0, 4.0), (0.0, 4.0)),
        ((0.0, 4.0), (0.0, 0.0)),
        ((4.0, 0.0), (4.0, 1.5)),
        ((4.0, 2.5), (4.0, 4.0)),
    )
    apt = Scene("apt", "apartment", 0, WALL_H, (Room("kitchen", k_out), Room("bathroom", b_out)), walls)
    cam = Camera(apt)

    def closest(rgb, cat_a, cat_b, key):
        ca = np.array(getattr(PALETTES[cat_a], key), float)
        cb = np.array(getattr(PALETTES[cat_b], key), float)
        rgb = rgb.astype(float)

        def hue_dist(c):
            return np.linalg.norm(rgb / rgb.sum() - c / c.sum())

        return hue_dist(ca) < hue_dist(cb)

    # facing the west wall of the kitchen, and the east wall of the bathroom (2 m away)
    k_wall = cam.render(pose(2.0, 3.0, h=4))[30, 32]
    b_wall = cam.render(pose(6.0, 3.0, h=0))[30, 32]
    assert closest(k_wall, "kitchen", "bathroom", "wall")
    assert closest(b_wall, "bathroom", "kitchen", "wall")
    # floors: the mean of the two checker tones
    k_floor = cam.render(pose(2.0, 3.0, h=4, v=2))[60].mean(axis=0)
    b_floor = cam.render(pose(6.0, 3.0, h=0, v=2))[60].mean(axis=0)
    assert not np.allclose(k_floor, b_floor, atol=10)
    # single-room scenes of different categories look different
    imgs = [Camera(square_room(cat=c)).render(pose(2.0, 2.0)) for c in PALETTES]
    means = np.array([im.reshape(-1, 3).mean(axis=0) for im in imgs])
    assert len({tuple(np.round(m)) for m in means}) == len(PALETTES)


# ---------------------------------------------------------------- per-pixel labels
def _recoloured(scene, k, color=(1, 2, 3)):
    import dataclasses

    objects = list(scene.objects)
    objects[k] = dataclasses.replace(objects[k], color=color)
    return dataclasses.replace(scene, objects=type(scene.objects)(objects))


@pytest.mark.parametrize("scene_id", ["kitchen_05", "bathroom_00", "bedroom_02"])
def test_recolouring_an_instance_changes_exactly_its_labelled_pixels(scene_id):
    from ultra_lite.world.graph import pose_graph
    from ultra_lite.world.scene import load_scene

    scene = load_scene(scene_id)
    poses = pose_graph(scene).poses[::7]
    cam = Camera(scene)
    rgb, instance, depth = cam.render_batch(poses, labels=True)
    assert instance.shape == rgb.shape[:3] and depth.shape == rgb.shape[:3]
    assert np.array_equal(rgb, cam.render_batch(poses)), "labels must not change the image"
    nf = len(scene.furniture)
    for k in range(len(scene.objects)):
        mine = instance == nf + k
        changed = (Camera(_recoloured(scene, k)).render_batch(poses) != rgb).any(axis=-1)
        assert np.array_equal(changed, mine), f"object {scene.objects[k].id}"
        assert mine.any(), f"object {scene.objects[k].id} never shows in {len(poses)} poses"


def test_box_class_and_render_labels_agree_with_the_scene():
    from ultra_lite.world.graph import pose_graph
    from ultra_lite.world.scene import ALL_TARGETS, load_scene

    scene = load_scene("kitchen_05")
    cam = Camera(scene)
    nf = len(scene.furniture)
    assert (cam.box_class[:nf] == -1).all()
    assert [ALL_TARGETS[c] for c in cam.box_class[nf:]] == [o.kind for o in scene.objects]
    poses = pose_graph(scene).poses[:50]
    lab, dep = cam.render_labels(poses)
    _, dep2 = cam.render_batch(poses, depth=True)
    assert np.array_equal(dep, dep2)
    assert lab.dtype == np.int16 and lab.min() >= -1 and lab.max() < len(cam.boxes)
