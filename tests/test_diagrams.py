"""The course's diagrams (``ultra_lite.viz.diagrams``): each draws what it says."""

from __future__ import annotations

import numpy as np

from ultra_lite.viz import diagrams


def _gids(fig) -> list[str]:
    return [a.get_gid() for ax in fig.axes for a in [*ax.patches, *ax.lines, *ax.collections] if a.get_gid()]


def test_the_pipeline_shows_theta_trained_then_frozen():
    fig = diagrams.pipeline_figure()
    left, right = fig.axes[:2]
    colour = {ax: [p.get_edgecolor() for p in ax.patches if p.get_gid() == "theta"][0] for ax in (left, right)}
    assert np.allclose(colour[left][:3], diagrams._rgb(diagrams.TRAINED))
    assert np.allclose(colour[right][:3], diagrams._rgb(diagrams.FROZEN))
    assert "generator" in [p.get_gid() for p in left.patches] and "generator" not in [p.get_gid() for p in right.patches]
    assert all("frozen" in [p.get_gid() for p in ax.patches] for ax in (left, right))  # the encoder, both stages


def test_the_timeline_has_one_block_per_update_and_the_paper_line_numbers():
    fig = diagrams.algorithm1_timeline(warmup=3, joint=5)
    gids = _gids(fig)
    assert gids.count("warmup") == 3 and gids.count("joint") == 5 and gids.count("joint_theta") == 5
    text = " ".join(t.get_text() for t in fig.axes[0].texts)
    for label in ("line 19", "line 20", "lines 21-24", "lines 9-12", "lines 14-18"):
        assert label in text


def test_reptile_ends_lower_after_adapting_and_joint_lower_before():
    fig = diagrams.reptile_parameter_space()
    labels = [line.get_label() for line in fig.axes[1].lines if line.get_gid() in ("reptile_trail", "joint_trail")]
    (r0, rk), (j0, jk) = [[float(v) for v in lab.split("loss ")[1].replace(" before,", "").split(" after")[0].split()]
                          for lab in labels]
    assert rk < jk and j0 < r0
