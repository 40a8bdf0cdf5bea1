"""Figures draw under Agg and their artists reflect the data; the consistency metric; the CLI."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from test_viz_data import make_record, make_scene, make_tasks, write_run

from ultra_lite.viz.common import save_figure, subpolicy_color
from ultra_lite.viz.loaders import load_jobs
from ultra_lite.viz.plots import plot_k_sweep, plot_learning_curves
from ultra_lite.viz.scene_drawing import draw_scene, plot_curriculum, plot_episode_strip, plot_trajectories
from ultra_lite.viz.subpolicies import plot_action_distributions, plot_subpolicy_grid, subpolicy_consistency


def test_draw_scene_patches_match_the_scene(by_gid, viz_scene):
    fig = Figure()
    ax = fig.add_subplot()
    art = draw_scene(ax, viz_scene, highlight="Toaster")
    assert len(art["floor"]) == len(viz_scene.rooms)
    assert len(art["walls"][0].get_segments()) == len(viz_scene.walls)
    assert len(by_gid(ax, "furniture")) == len(viz_scene.furniture)
    assert len(by_gid(ax, "object")) == len(viz_scene.objects)
    assert len(by_gid(ax, "highlight")) == len(viz_scene.instances("Toaster")) == 2


def test_trajectory_segments_equal_steps_and_are_coloured_by_option(by_gid, viz_scene, tmp_path):
    rec = make_record()
    fig = plot_trajectories(viz_scene, rec)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    (lc,) = by_gid(ax, "trajectory")
    assert len(lc.get_segments()) == len(rec["actions"]) == len(rec["poses"]) - 1
    want = np.array([to_rgba(subpolicy_color(o)) for o in rec["options"]])
    np.testing.assert_allclose(lc.get_colors(), want)
    # segment t goes from pose t to pose t + 1
    for t, seg in enumerate(lc.get_segments()):
        np.testing.assert_allclose(seg, [rec["poses"][t][:2], rec["poses"][t + 1][:2]])
    assert len(by_gid(ax, "start")) == 1 and len(by_gid(ax, "end")) == 1
    assert len(by_gid(ax, "highlight")) == 2  # both Toasters outlined
    assert fig._repr_png_().startswith(b"\x89PNG")  # how a notebook shows it
    path = save_figure(fig, tmp_path / "sub" / "traj")
    assert path.suffix == ".png" and path.stat().st_size > 1000


def test_several_records_and_pose_targets(by_gid, viz_scene):
    recs = [make_record(), make_record(start=(2.0, 2.0, 180, 0), actions=[0, 0, 0], options=[-1, -1, -1],
                                       target=[1.25, 2.0, 180, 0], success=False)]
    fig = plot_trajectories(viz_scene, recs, color_by="episode")
    ax = fig.axes[0]
    segs = [len(c.get_segments()) for c in by_gid(ax, "trajectory")]
    assert segs == [8, 3]
    assert len(by_gid(ax, "target")) == 1  # the pose target's star
    assert "1/2 success" in ax.get_title()


def test_curriculum_one_start_darker_with_index(by_gid):
    scenes = [make_scene(f"kitchen_t{i}") for i in range(3)]
    tasks = [t for s in scenes for t in make_tasks(s.id, n=6)]
    fig = plot_curriculum(tasks, scenes=scenes)
    maps = [ax for ax in fig.axes if by_gid(ax, "task")]
    assert len(maps) == 3
    for ax in maps:
        lines = by_gid(ax, "task")
        assert len(lines) == 6  # the task from another start is left out
        lum = [np.mean(to_rgba(ln.get_color())[:3]) for ln in lines]
        assert all(a > b for a, b in zip(lum, lum[1:])), "later tasks must be darker"
        assert len(by_gid(ax, "start")) == 1
    # without same_start every task is drawn
    fig = plot_curriculum(tasks, scenes=scenes[:1], same_start=False)
    assert len(by_gid(fig.axes[0], "task")) == 7


def _subpolicy_records(scenes):
    # sub-policy 0 goes straight, 1 turns right, 2 turns left then goes
    beh = {0: [0] * 8, 1: [2] * 8, 2: [1, 0] * 4}
    return {(k, s.id): make_record(s.id, actions=a, options=[k] * len(a), target=None)
            for k, a in beh.items() for s in scenes}


def test_subpolicy_grid_rows_columns_and_segments(by_gid):
    scenes = [make_scene(f"kitchen_t{i}") for i in range(3)]
    recs = _subpolicy_records(scenes)
    fig = plot_subpolicy_grid(recs, scenes=scenes)
    cells = [ax for ax in fig.axes if by_gid(ax, "trajectory")]
    assert len(cells) == 3 * 3
    for ax in cells:
        (lc,) = by_gid(ax, "trajectory")
        assert len(lc.get_segments()) == 8
    # row k is drawn in sub-policy k's colour
    (lc,) = by_gid(fig.axes[3], "trajectory")
    np.testing.assert_allclose(lc.get_colors()[0], to_rgba(subpolicy_color(1)))
    assert "consistency 1.00" in fig.axes[0].get_ylabel()


def test_consistency_identical_is_one_and_different_is_lower():
    scenes = [make_scene(f"kitchen_t{i}") for i in range(3)]
    res = subpolicy_consistency(_subpolicy_records(scenes))
    assert set(res["subpolicies"]) == {0, 1, 2}
    for k in (0, 1, 2):
        assert res["subpolicies"][k]["action_consistency"] == pytest.approx(1.0)
        assert res["subpolicies"][k]["n_scenes"] == 3
    # weighted by displacement: straight ahead 2 m keeps 1, turning on the spot gets 0, and
    # turn-and-go (a tight circle) lands in between
    r = res["subpolicies"]
    assert r[0]["displacement"] == pytest.approx(1.0) and r[0]["consistency"] == pytest.approx(1.0)
    assert r[1]["displacement"] == 0.0 and r[1]["consistency"] == 0.0
    assert 0.0 < r[2]["consistency"] < 1.0
    assert res["mean_consistency"] == pytest.approx(np.mean([r[k]["consistency"] for k in (0, 1, 2)]))
    np.testing.assert_allclose(res["subpolicies"][2]["distributions"]["kitchen_t0"], [0.5, 0.5, 0, 0, 0, 0])

    mixed = {(0, "a"): {"actions": [0, 0, 0, 0]}, (0, "b"): {"actions": [0, 0, 1, 1]},   # partly different
             (1, "a"): {"actions": [1, 1]}, (1, "b"): {"actions": [2, 2]}}                  # disjoint
    r = subpolicy_consistency(mixed)["subpolicies"]
    assert 0.0 < r[0]["action_consistency"] < 1.0
    assert r[1]["action_consistency"] == pytest.approx(0.0)
    assert math.isnan(r[0]["displacement"]) and math.isnan(r[0]["consistency"])  # no poses: no displacement
    # one scene only: undefined
    assert math.isnan(subpolicy_consistency({(0, "a"): {"actions": [0]}})["subpolicies"][0]["consistency"])


@pytest.mark.parametrize("noop", ["look_up_at_the_limit", "turn_in_place"])
def test_a_no_op_sub_policy_cannot_score_high(noop):
    """Figure 4 as committed before 2026-12-16 had a sub-policy scoring 1.00 by pressing LookUp at its
    limit: the same action in every scene, and nothing happens. Weighted by displacement it scores 0,
    beside a walker that scores 1 on the same scenes."""
    scenes = [make_scene(f"kitchen_t{i}") for i in range(3)]
    acts = {"look_up_at_the_limit": [3] * 12, "turn_in_place": [1] * 12}[noop]
    recs = {}
    for s in scenes:
        recs[(0, s.id)] = make_record(s.id, actions=acts, options=[0] * 12, target=None)
        recs[(1, s.id)] = make_record(s.id, actions=[0] * 12, options=[1] * 12, target=None)
    assert recs[(0, scenes[0].id)]["poses"][-1][:2] == recs[(0, scenes[0].id)]["poses"][0][:2]
    r = subpolicy_consistency(recs)["subpolicies"]
    assert r[0]["action_consistency"] == pytest.approx(1.0)  # what the old score said
    assert r[0]["consistency"] == 0.0 and r[0]["displacement"] == 0.0
    assert r[1]["consistency"] == pytest.approx(1.0)
    fig = plot_subpolicy_grid(recs, scenes=scenes)
    assert "consistency 0.00" in fig.axes[0].get_ylabel()


def test_consistency_from_episode_records_uses_options():
    eps = [{"scene": "a", "actions": [0, 0, 2, 2, 5], "options": [0, 0, 1, 1, -1]},
           {"scene": "b", "actions": [0, 2, 0, 2], "options": [0, 1, 0, 1]}]
    r = subpolicy_consistency(eps)["subpolicies"]
    assert set(r) == {0, 1}  # option -1 ignored
    assert r[0]["action_consistency"] == pytest.approx(1.0) and r[1]["action_consistency"] == pytest.approx(1.0)
    # with poses: each stretch of an option is scored by its own net displacement
    walk = make_record("a", start=(1.0, 1.0, 0, 0), actions=[0, 0, 0, 0, 1, 1, 1, 1], options=[0] * 4 + [1] * 4)
    walk2 = make_record("b", start=(2.0, 1.0, 0, 0), actions=[0, 0, 0, 0, 2, 2, 2, 2], options=[0] * 4 + [1] * 4)
    r = subpolicy_consistency([walk, walk2])["subpolicies"]
    assert r[0]["displacement"] == pytest.approx(1.0) and r[0]["consistency"] == pytest.approx(1.0)
    assert r[1]["displacement"] == 0.0 and r[1]["consistency"] == 0.0


def test_action_distribution_bars():
    scenes = [make_scene(f"kitchen_t{i}") for i in range(2)]
    recs = _subpolicy_records(scenes)
    fig = plot_action_distributions(recs)
    bars = [p for ax in fig.axes for p in ax.patches]
    assert len(bars) == 3 * 2 * 6  # sub-policies x scenes x actions
    assert len(fig.axes) == 3


def test_learning_curves_one_curve_per_method_with_bands(by_gid, tmp_path):
    run = write_run(tmp_path / "run")
    fig = plot_learning_curves(run)
    ax = fig.axes[0]
    curves = by_gid(ax, "curve")
    assert [c.get_label().split(" (")[0] for c in curves] == ["a3c", "ULTRA"]
    assert len(by_gid(ax, "band")) == 2
    # ULTRA's curve is the mean of its three K-less seeds (the K-sweep jobs are not mixed in)
    want = np.mean([[1 + 0.1 * t + 0.05 * s for t in range(5)] for s in range(3)], axis=0)
    np.testing.assert_allclose(curves[1].get_ydata(), want)
    assert "n=3" in curves[1].get_label()
    # single seed: a curve without a band
    fig = plot_learning_curves([j for j in load_jobs(run) if j["seed"] == 0 and "K" not in j])
    assert len(by_gid(fig.axes[0], "curve")) == 2 and not by_gid(fig.axes[0], "band")


def test_learning_curves_misaligned_iterations(by_gid):
    jobs = [{"method": "m", "seed": 0, "curve": {"iterations": [0, 10, 20], "reward": [0, 1, 2]}},
            {"method": "m", "seed": 1, "curve": {"iterations": [0, 5, 20, 30], "reward": [0, 1, 4, 6]}}]
    fig = plot_learning_curves(jobs)
    (c,) = by_gid(fig.axes[0], "curve")
    np.testing.assert_allclose(c.get_xdata(), [0, 5, 10, 20])


def test_learning_curve_of_one_seed_has_no_band(by_gid):
    """One seed gives no interval (ultra_lite.stats: NaN half width), so no band is drawn."""
    fig = plot_learning_curves([{"method": "m", "seed": 0, "curve": {"iterations": [0, 10], "reward": [0.0, 1.0]}}])
    assert by_gid(fig.axes[0], "curve") and not by_gid(fig.axes[0], "band")

def test_k_sweep_error_bars(tmp_path):
    run = write_run(tmp_path / "run")
    fig = plot_k_sweep(run)
    assert len(fig.axes) == 2
    ax_s, ax_p = fig.axes
    assert len(ax_s.containers) == 2 and len(ax_p.containers) == 2  # all / L>=5 for the one swept method
    line = ax_s.containers[0].lines[0]
    np.testing.assert_allclose(line.get_xdata(), [4, 5, 6, 7])
    np.testing.assert_allclose(line.get_ydata(), [100 * (0.3 + 0.02 * k + 0.005) for k in (4, 5, 6, 7)])
    assert "%" in ax_s.get_ylabel()
    with pytest.raises(ValueError):
        plot_k_sweep([j for j in load_jobs(run) if "K" not in j])


def test_episode_strip_frames_beside_map(by_gid, viz_scene):
    rec = make_record(frames=True)
    fig = plot_episode_strip(viz_scene, rec, n_frames=6)
    frames = [ax for ax in fig.axes if by_gid(ax, "frame")]
    assert len(frames) == 6
    assert frames[0].get_title().startswith("1: t=0 MoveAhead")
    maps = [ax for ax in fig.axes if by_gid(ax, "trajectory")]
    assert len(maps) == 1 and len(by_gid(maps[0], "trajectory")[0].get_segments()) == len(rec["actions"])


def test_episode_strip_renders_with_a_camera_object(by_gid, viz_scene):
    class Cam:
        calls = 0

        def render(self, pose):
            Cam.calls += 1
            return np.zeros((8, 8, 3), np.uint8)

    rec = make_record()
    fig = plot_episode_strip(viz_scene, rec, camera=Cam(), steps=[0, 3, 8])
    assert Cam.calls == 3 and len([ax for ax in fig.axes if by_gid(ax, "frame")]) == 3
