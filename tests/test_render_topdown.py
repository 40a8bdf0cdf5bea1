"""The top-down map: colours at expected pixels, the agent, a path coloured by option, a highlight."""

import numpy as np
import pytest

from ultra_lite.render.topdown import OPTION_COLORS, draw_topdown, world_to_pixel
from ultra_lite.world.lattice import LatticePose
from ultra_lite.world.scene import Box, Room, Scene

BOX_COLOR = (10, 200, 220)
OBJ_COLOR = (240, 20, 160)


def scene():
    outline = ((0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0))
    walls = tuple((outline[k], outline[(k + 1) % 4]) for k in range(4))
    sofa = Box("sofa_0", "sofa", (1.0, 2.2), (1.2, 0.8), (0.0, 0.8), BOX_COLOR)
    obj = Box("Laptop_0", "Laptop", (3.2, 0.8), (0.4, 0.4), (0.0, 0.5), OBJ_COLOR)
    return Scene("td", "living_room", 0, 2.5, (Room("living_room", outline),), walls, (sofa,), (obj,))


def at(img, tf, x, y):
    r, c = tf.pixel(x, y)
    return tuple(int(v) for v in img[r, c])


def test_shape_colours_and_walls():
    sc = scene()
    img = draw_topdown(sc, size=200)
    assert img.shape == (200, 200, 3) and img.dtype == np.uint8
    tf = world_to_pixel(sc, 200)
    assert at(img, tf, 1.0, 2.2) == BOX_COLOR
    assert at(img, tf, 3.2, 0.8) == OBJ_COLOR
    floor = np.array(at(img, tf, 2.0, 1.5))
    assert np.abs(floor - np.array(BOX_COLOR)).sum() > 60
    wall = np.array(at(img, tf, 0.0, 1.5))
    assert wall.sum() < 150  # walls are dark
    corner = np.array(img[1, 1])
    assert corner.sum() < 200  # outside the room: dark background
    # the transform round-trips and keeps the scene inside the image
    c, r = tf(4.0, 0.0)
    x, y = tf.inverse(c, r)
    assert (x, y) == pytest.approx((4.0, 0.0))
    assert 0 < c < 200 and 0 < r < 200


def test_agent_path_options_and_highlight():
    sc = scene()
    tf = world_to_pixel(sc, 256)
    plain = draw_topdown(sc, size=256)
    p = LatticePose(8, 4, 2, 1)  # (2.0, 1.0) facing north
    img = draw_topdown(sc, size=256, pose=p)
    assert at(img, tf, 2.0, 1.0) != at(plain, tf, 2.0, 1.0)
    assert at(img, tf, 2.0 + 0.12, 1.0) == (230, 60, 40)  # the disc (the heading tick is white)
    assert at(img, tf, 2.0, 1.0 + 0.27) == (255, 255, 255)  # the tick points north, beyond the disc
    # a path in metres, one option per step
    path = [(0.5, 0.5), (1.5, 0.5), (1.5, 1.5)]
    img = draw_topdown(sc, size=256, path=path, options=[2, 5])
    assert at(img, tf, 1.0, 0.5) == OPTION_COLORS[2]
    assert at(img, tf, 1.5, 1.0) == OPTION_COLORS[5]
    # the same path as lattice poses and as an integer (N, 4) array
    lp = [LatticePose(2, 2, 0, 1), LatticePose(6, 2, 0, 1), LatticePose(6, 6, 2, 1)]
    np.testing.assert_array_equal(draw_topdown(sc, 256, path=lp, options=[2, 5, 5]), img)
    np.testing.assert_array_equal(draw_topdown(sc, 256, path=np.array(lp), options=[2, 5]), img)
    # highlight: a gold ring just outside the object
    img = draw_topdown(sc, size=256, highlight={"Laptop_0"})
    ring = np.array(at(img, tf, 3.2, 0.8 + 0.2 + 0.06))
    assert ring[0] > 200 and ring[1] > 150 and ring[2] < 80
    assert at(img, tf, 3.2, 0.8) == OBJ_COLOR


def test_bad_inputs():
    sc = scene()
    with pytest.raises(ValueError, match="size"):
        draw_topdown(sc, size=4)
    with pytest.raises(ValueError, match="highlight"):
        draw_topdown(sc, highlight={"Nope_0"})
    with pytest.raises(ValueError, match="options"):
        draw_topdown(sc, path=[(0.5, 0.5), (1.0, 0.5), (1.5, 0.5)], options=[1])
    with pytest.raises(ValueError, match="path"):
        draw_topdown(sc, path=[(0.5,)])
    with pytest.raises(ValueError, match="pose"):
        draw_topdown(sc, pose="here")
