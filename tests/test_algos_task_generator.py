"""The task generator: Eq. 3, the KL diversity term, Π, the walk and its update."""

import copy

import numpy as np
import pytest
import torch

from ultra_lite.agents import STOP, GeneratorPolicy
from ultra_lite.agents.core import FEATURE_DIM, images_to_tensor
from ultra_lite.algos.task_generator import (
    PolicyHistory,
    diversity_kl,
    generator_reward,
    generator_rollout,
    generator_update,
    scene_views,
)
from ultra_lite.envs.scene_cache import SceneTable, get_runtime
from ultra_lite.provenance import setup_torch

setup_torch()  # one thread, flushed denormals: the speeds the tests' budgets assume


def test_eq3_by_hand():
    out = generator_reward(success_rate=0.25, num_steps=10, kl=2.0, k=4.0, lam=0.1, eta=0.5)
    assert out.success_term == pytest.approx(3.0)  # 4 * (1 - 0.25)
    assert out.step_term == pytest.approx(-1.0)  # -0.1 * 10
    assert out.diversity_term == pytest.approx(1.0)  # 0.5 * 2
    assert out.total == pytest.approx(3.0)
    assert generator_reward(1.0, 0, 0.0, 1.0, 0.02, 0.05).total == 0.0
    with pytest.raises(ValueError):
        generator_reward(1.5, 0, 0.0, 1.0, 0.0, 0.0)


def test_kl_zero_for_identical_positive_otherwise():
    mu = GeneratorPolicy(max_steps=5, generator=torch.Generator().manual_seed(0))
    x = torch.rand(6, FEATURE_DIM, generator=torch.Generator().manual_seed(1))
    frac = torch.linspace(0, 1, 6)
    assert diversity_kl(mu, [], x, frac).abs().max() == 0
    same = [copy.deepcopy(mu), copy.deepcopy(mu)]
    assert diversity_kl(mu, same, x, frac).abs().max() < 1e-6
    other = GeneratorPolicy(max_steps=5, generator=torch.Generator().manual_seed(2))
    with torch.no_grad():
        other.policy_head.weight.mul_(100)
    kl = diversity_kl(mu, same + [other], x, frac)
    assert kl.shape == (6,) and (kl > 0).all()


def test_history_keeps_last_four():
    h = PolicyHistory(4)
    mus = [GeneratorPolicy(max_steps=3, generator=torch.Generator().manual_seed(i)) for i in range(6)]
    for m in mus:
        h.append(m)
    assert len(h) == 4
    w = [p.policy_head.weight for p in h.policies]
    assert all(torch.equal(a, m.policy_head.weight) for a, m in zip(w, mus[2:]))
    assert all(not p.requires_grad for p in h.policies[0].parameters())


def test_walk_gives_a_consistent_task_and_update_moves_mu():
    rt = get_runtime("kitchen_00")
    mu = GeneratorPolicy(max_steps=6, generator=torch.Generator().manual_seed(0))
    start = int(np.flatnonzero(rt.graph.poses[:, 3] == 1)[0])
    walk = generator_rollout(mu, rt, start, torch.Generator().manual_seed(3))
    assert walk.num_steps <= 6
    assert walk.task.start == rt.graph.pose_tuple(start)
    assert walk.task.target == rt.graph.pose_tuple(int(walk.pose_indices[-1]))
    for s, a, s2 in zip(walk.pose_indices[:-1], walk.actions, walk.pose_indices[1:]):
        assert a != STOP and rt.graph.next_pose[s, a] == s2
    assert walk.images.shape[0] == walk.value.shape[0] == walk.num_steps + 1
    assert 0 <= walk.distance <= walk.num_steps
    before = copy.deepcopy(mu.state_dict())
    opt = torch.optim.Adam(mu.parameters(), lr=1e-3)
    stats = generator_update(mu, opt, walk, torch.zeros(walk.num_steps + 1), 0.5, 1.0, 0.02, 0.05)
    assert stats["reward/total"] == pytest.approx(0.5 - 0.02 * walk.num_steps)
    assert any(not torch.equal(before[k], v) for k, v in mu.state_dict().items())


def test_walk_respects_the_cap():
    rt = get_runtime("kitchen_00")
    mu = GeneratorPolicy(max_steps=4, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():  # never choose Stop
        mu.policy_head.bias[STOP] = -1e4
    walk = generator_rollout(mu, rt, 0, torch.Generator().manual_seed(0))
    assert walk.num_steps == 4 and len(walk.actions) == 4 and walk.logp.shape == (4,)


@pytest.mark.parametrize("perception", ["features", "pixels"])
def test_walk_sees_its_perception_of_each_pose(perception):
    """A features generator walks on the frozen features of its poses (the table's), a pixels one
    on their images; the views the env's table serves (``scene_views``) are the default ones."""
    rt = get_runtime("kitchen_00")
    mu = GeneratorPolicy(max_steps=5, perception=perception, generator=torch.Generator().manual_seed(0))
    walk = generator_rollout(mu, rt, 0, torch.Generator().manual_seed(1))
    table = SceneTable(["kitchen_00"], observation="features" if perception == "features" else "rgb")
    if perception == "features":
        expected = torch.from_numpy(table.features(walk.pose_indices))
    else:
        expected = images_to_tensor(rt.images(walk.pose_indices))
    assert torch.equal(walk.images, expected)
    again = generator_rollout(mu, rt, 0, torch.Generator().manual_seed(1), views=scene_views(table, 0, perception))
    assert torch.equal(again.images, walk.images) and np.array_equal(again.pose_indices, walk.pose_indices)


def test_previous_policy_in_history_gives_a_positive_kl_after_an_update():
    """Π holds the μ that walked, snapshotted before its update (Algorithm 1, lines 21-24, as
    ``algos.ultra`` does it): the next walk's KL to it is positive, where appending after the
    update would give exactly 0."""
    rt = get_runtime("kitchen_00")
    mu = GeneratorPolicy(max_steps=6, generator=torch.Generator().manual_seed(0))
    opt = torch.optim.Adam(mu.parameters(), lr=1e-2)
    walk = generator_rollout(mu, rt, 0, torch.Generator().manual_seed(3))
    before, after = PolicyHistory(4), PolicyHistory(4)
    before.append(mu)
    generator_update(mu, opt, walk, torch.zeros(walk.num_steps + 1), 0.0, 1.0, 0.02, 1.0)
    after.append(mu)
    nxt = generator_rollout(mu, rt, 0, torch.Generator().manual_seed(4))
    assert float(diversity_kl(mu, before, nxt.images, nxt.step_frac).sum()) > 1e-6
    assert float(diversity_kl(mu, after, nxt.images, nxt.step_frac).abs().sum()) < 1e-9
