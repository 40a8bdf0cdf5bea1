"""The observation-free walkers (ultra_lite.envs.walkers) follow the env's semantics, and the
success audit (ultra_lite.envs.success_audit) agrees with the success rule and the geometric test."""

import numpy as np
import pytest

from ultra_lite.envs.batched import BatchedObjectGoalEnv
from ultra_lite.envs.success import success_mask
from ultra_lite.envs.success_audit import (
    class_counts,
    disagreement,
    geometric_mask,
    highlight_target,
    pixel_counts,
)
from ultra_lite.envs.tasks import load_episodes
from ultra_lite.envs.walkers import done_success_after_moves, random_walk
from ultra_lite.render.labels import MIN_TARGET_PIXELS
from ultra_lite.world.graph import pose_graph
from ultra_lite.world.scene import ALL_TARGETS, load_scene
from ultra_lite.world.visibility import visible_instances

SCENE = "kitchen_00"


def _episodes(n=12):
    test = load_episodes("test")
    return [e for e in test if e.scene == test[0].scene][:n]


def test_the_oracle_succeeds_where_it_can_and_the_uniform_walker_matches_the_env():
    eps = _episodes()
    oracle = random_walk(eps, oracle=True, seed=0, max_steps=100)
    # A start that already shows the target: the oracle says Done at once and succeeds.
    for ep, rec in zip(eps, oracle):
        if ep.L == 1:
            assert rec["success"] and rec["steps"] == 1
    uniform = random_walk(eps, seed=3, max_steps=100)
    assert all(r["steps"] <= 100 and (r["spl"] > 0) == r["success"] for r in uniform)
    # Replaying a walk's actions through the real env gives the same outcome: same transitions, same rule.
    ep = eps[0]
    rng = np.random.default_rng(7)
    graph, ok = pose_graph(ep.scene), success_mask(ep.scene, ep.target)
    env = BatchedObjectGoalEnv(num_envs=1, seed=0, max_steps=100, episodes=[ep], observation="rgb")
    env.reset()
    g = graph.index(ep.start)
    for _ in range(30):
        a = int(rng.integers(0, 6))
        g = int(graph.next_pose[g, a])
        _, _, term, _, info = env.step(np.array([a]))
        if term[0]:
            assert bool(info["success"][0]) == bool(ok[g])
            break
        assert int(env.core.pose[0]) == g  # one scene: its pose indices are the env's


def test_done_success_after_moves_starts_at_the_starts_success_share():
    eps = _episodes()
    q = done_success_after_moves(eps, 4, walks=3, seed=0)
    share = np.mean([success_mask(e.scene, e.target)[pose_graph(e.scene).index(e.start)] for e in eps])
    assert q.shape == (5,) and q[0] == pytest.approx(share) and ((q >= 0) & (q <= 1)).all()


def test_pixel_counts_reproduce_the_success_rule_and_the_geometric_mask_the_visibility_test():
    scene = load_scene(SCENE)
    target = scene.target_classes[0]
    counts = pixel_counts(SCENE, target)
    assert ((counts >= MIN_TARGET_PIXELS) == success_mask(SCENE, target)).all()
    assert (class_counts(SCENE, [0, 5])[:, ALL_TARGETS.index(target)] == counts[[0, 5]]).all()
    geo = geometric_mask(SCENE, target)
    graph = pose_graph(SCENE)
    ids = {o.id for o in scene.instances(target)}
    for g in np.concatenate([np.flatnonzero(geo)[:5], [0, 100, 1000]]):
        assert geo[g] == bool(ids & set(visible_instances(scene, graph.pose(int(g)))))
    row = next(r for r in disagreement(SCENE, [target]))
    assert row["geometric"] == int(geo.sum()) and row["image"] == int((counts >= MIN_TARGET_PIXELS).sum())
    assert row["geometric_only"] == int((geo & (counts < MIN_TARGET_PIXELS)).sum())


def test_highlight_paints_only_the_target_and_bad_targets_are_named():
    rgb = np.zeros((1, 2, 2, 3), dtype=np.uint8)
    inst = np.array([[[0, 1], [-1, 1]]], dtype=np.int16)
    box_class = np.array([-1, ALL_TARGETS.index("Bowl")], dtype=np.int16)
    out = highlight_target(rgb, inst, box_class, "Bowl")
    assert (out[0, 0, 1] == (255, 0, 255)).all() and (out[0, 1, 1] == (255, 0, 255)).all()
    assert (out[0, 0, 0] == 0).all() and (out[0, 1, 0] == 0).all() and (rgb == 0).all()
    with pytest.raises(ValueError, match="'Sofa' is not a target class"):
        highlight_target(rgb, inst, box_class, "Sofa")
    missing = next(c for c in ALL_TARGETS if c not in load_scene(SCENE).target_classes)
    with pytest.raises(ValueError, match=f"{missing!r} has no instance in scene 'kitchen_00'"):
        geometric_mask(SCENE, missing)
