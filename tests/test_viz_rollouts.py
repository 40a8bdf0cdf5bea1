"""Sub-policy rollouts for Figure 4: each θ_k alone from one start, moves only, real transitions."""

import torch

from ultra_lite.agents.hierarchical import HierarchicalPolicy
from ultra_lite.viz.rollouts import central_start, subpolicy_records
from ultra_lite.viz.subpolicies import subpolicy_consistency
from ultra_lite.world.graph import pose_graph
from ultra_lite.world.lattice import Action, apply_action_kinematics, to_lattice


def test_subpolicy_records_follow_the_pose_graph():
    policy = HierarchicalPolicy(3, 4, goal="vector", goal_dim=8, generator=torch.Generator().manual_seed(0))
    scenes = ["kitchen_00", "bathroom_00"]
    recs = subpolicy_records(policy, scenes, steps=6)
    assert sorted(recs) == sorted((k, s) for k in range(3) for s in scenes)
    for (k, sid), rec in recs.items():
        g = pose_graph(sid)
        assert rec["poses"][0] == list(g.pose_tuple(central_start(g)))
        assert len(rec["poses"]) == 7 and len(rec["actions"]) == 6 and rec["options"] == [k] * 6
        assert Action.Done not in rec["actions"]
        for a, p, q in zip(rec["actions"], rec["poses"], rec["poses"][1:]):
            nxt = g.next_pose[g.index(to_lattice(p)), a]
            assert list(g.pose_tuple(nxt)) == q
            if not g.collided[g.index(to_lattice(p)), a]:
                assert to_lattice(q) == apply_action_kinematics(to_lattice(p), a)
    score = subpolicy_consistency(recs)
    assert sorted(score["subpolicies"]) == [0, 1, 2] and 0.0 <= score["mean_consistency"] <= 1.0
