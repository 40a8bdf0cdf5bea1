"""bench_render returns plain numbers with the documented keys."""

import pytest

from ultra_lite.render.bench import bench_render, free_lattice_poses
from ultra_lite.world.scene import Box, Room, Scene


def test_bench_render_keys_and_values():
    outline = ((0.0, 0.0), (2.5, 0.0), (2.5, 2.5), (0.0, 2.5))
    walls = tuple((outline[k], outline[(k + 1) % 4]) for k in range(4))
    table = Box("table_0", "table", (1.8, 1.8), (0.5, 0.5), (0.0, 0.75), (120, 80, 50))
    sc = Scene("b", "bedroom", 0, 2.5, (Room("bedroom", outline),), walls, (table,), ())
    poses = free_lattice_poses(sc)
    assert len(poses) and len(poses) % 24 == 0
    r = bench_render(sc, n=64, batch=32, lookup_batch=16, min_time=0.01)
    for key in (
        "single_renders_per_s",
        "batch_renders_per_s",
        "cached_lookups_per_s",
        "cached_single_lookups_per_s",
        "cache_fill_s",
        "fill_renders_per_s",
        "cache_mb",
    ):
        assert isinstance(r[key], float) and r[key] > 0, key
    assert r["poses"] == len(poses) and r["width"] == 64 and r["batch_size"] == 32
    assert r["clock"] == "process"
    wall = bench_render(sc, n=32, batch=32, lookup_batch=8, min_time=0.0, poses=poses[:48], clock="wall")
    assert wall["poses"] == 48 and wall["clock"] == "wall"
    with pytest.raises(ValueError, match="clock"):
        bench_render(sc, clock="gpu")
