"""Can a learner read the walls from the frozen features? A linear probe for "MoveAhead is blocked".

    python scripts/tuning/blocked_probe.py

The hand-written skills read whether MoveAhead is blocked at the pose from the env's true state
(``SceneTable.privileged``); every learned sub-policy sees only the frozen encoder's features of
its view. This fits a logistic regression (full batch, L-BFGS, a small L2 penalty) from the
features of every pose of the meta-testing training scenes to that flag, and scores it on the
validation scenes: accuracy against the majority class, and ROC AUC (the chance that a blocked
pose scores above a free one; ``perception.pretrain.roc_auc``). Level poses only (horizon 0: where
the skills spend every option's start) and all poses. A high AUC means the fact is in the
features, so a sub-policy could learn "forward unless blocked"; a low one, that the sighted
skills' edge is out of every learner's reach. A second probe with a two-layer MLP (128 hidden) bounds what a nonlinear read could get;
the null, the linear probe fitted to the training labels shuffled, must score an AUC near 0.5.
Seeded (torch's seed 0 for the probes' initial weights, numpy's generator 0 for the shuffle); one
thread.
"""

from __future__ import annotations

import json

import numpy as np
import torch

from ultra_lite.envs.scene_cache import SceneTable
from ultra_lite.perception.pretrain import roc_auc
from ultra_lite.world import split_scenes

L2 = 1e-3


def data(split: str):
    table = SceneTable(split_scenes(split))
    g = np.arange(table.num_poses)
    x = torch.as_tensor(table.features(g), dtype=torch.float32)
    p = table.privileged(g)
    return x, torch.as_tensor(p["privileged_blocked"], dtype=torch.float32), p["privileged_horizon"] == 0


def fit(model: torch.nn.Module, x: torch.Tensor, y: torch.Tensor, steps: int) -> torch.nn.Module:
    opt = torch.optim.LBFGS(model.parameters(), max_iter=steps, line_search_fn="strong_wolfe")
    loss_fn = torch.nn.BCEWithLogitsLoss()

    def closure():
        opt.zero_grad()
        loss = loss_fn(model(x).squeeze(-1), y) + L2 * sum((w ** 2).sum() for w in model.parameters())
        loss.backward()
        return loss

    opt.step(closure)
    return model


def main() -> None:
    torch.set_num_threads(1)
    torch.manual_seed(0)  # the probes' initial weights only
    (xt, yt, lt), (xv, yv, lv) = data("train"), data("val")
    mu, sd = xt.mean(0), xt.std(0) + 1e-6
    xt, xv = (xt - mu) / sd, (xv - mu) / sd
    shuffled = torch.as_tensor(np.random.default_rng(0).permutation(yt.numpy()))
    d = xt.shape[1]

    def linear():
        return torch.nn.Linear(d, 1)

    def mlp():
        return torch.nn.Sequential(torch.nn.Linear(d, 128), torch.nn.ReLU(), torch.nn.Linear(128, 1))

    probes = (("linear", linear, yt), ("linear, labels shuffled (null)", linear, shuffled), ("mlp", mlp, yt))
    for name, make, labels in probes:
        for subset, (mt, mv) in (("level", (lt, lv)), ("all", (np.ones_like(lt), np.ones_like(lv)))):
            mt, mv = torch.as_tensor(mt), torch.as_tensor(mv)
            model = fit(make(), xt[mt], labels[mt], 200)
            with torch.no_grad():
                sv = model(xv[mv]).squeeze(-1)
            y = yv[mv]
            acc = float(((sv > 0).float() == y).float().mean())
            base = float(max(y.mean(), 1 - y.mean()))
            print(json.dumps({"probe": name, "poses": subset, "train_poses": int(mt.sum()), "val_poses": int(mv.sum()),
                              "blocked_share_val": round(float(y.mean()), 4), "val_accuracy": round(acc, 4),
                              "majority_accuracy": round(base, 4), "val_auc": round(roc_auc(sv.numpy(), y.numpy()), 4)}), flush=True)


if __name__ == "__main__":
    main()
