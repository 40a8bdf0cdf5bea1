"""Can the master's architecture *recognise* a visible target? A supervised probe.

Random walks (moves only) on the object-goal env give frames labelled with the env's own success
test (ultra_lite.envs.success: enough target pixels within the visibility distance). A classifier of frame + word vector ->
"Done would succeed here" is trained on the training scenes' frames (balanced minibatches) and
scored (ROC AUC) on frames from the unseen validation scenes, for two ways of joining the goal to
the image:

* ``concat``: the encoder's flat features beside an embedding of the word vector (the master's
  input until now);
* ``spatial``: the word vector's embedding tiled over the encoder's last conv map and joined by a
  1x1 conv before flattening (SAVN's and Zhu et al.'s goal fusion).

With ``--perception frozen`` the image goes through the frozen pretrained encoder
(``data/perception/encoder.pt``, or ``--encoder``) instead of a conv net learned here: the probe
trains only the ``concat`` head on the frozen features, and also scores the encoder's own success
head for the goal class (no training at all).

    python scripts/tuning/probe.py --frames 30000 --steps 3000      # docs/tuning.md, "Probe"
    python scripts/tuning/probe.py --frames 30000 --steps 3000 --perception frozen
"""

import argparse
import time

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from ultra_lite.agents.core import ConvEncoder, images_to_tensor
from ultra_lite.envs.batched import BatchedObjectGoalEnv
from ultra_lite.provenance import setup_torch


def collect(split: str, frames: int, seed: int):
    env = BatchedObjectGoalEnv(split, num_envs=32, seed=seed, max_steps=50, observation="rgb")
    obs = env.reset()
    rng = np.random.default_rng(seed)
    rgb, goal, cls, label = [], [], [], []
    while len(label) * env.num_envs < frames:
        lab = [env.goals.is_success(env.core.starts[k], int(env.core.pose[k])) for k in range(env.num_envs)]
        rgb.append(obs["rgb"].copy())
        goal.append(np.asarray(obs["goal_vector"], dtype=np.float32).copy())
        cls.append(np.asarray(obs["goal_class"]).copy())
        label.append(np.array(lab))
        obs, *_ = env.step(rng.integers(0, 5, env.num_envs))
    return np.concatenate(rgb), np.concatenate(goal), np.concatenate(label), np.concatenate(cls)


class FrozenProbe(nn.Module):
    """The ``concat`` head on frozen encoder features (``x`` is (B, FEATURE_DIM), not pixels)."""

    def __init__(self, feature_dim: int, goal_dim: int):
        super().__init__()
        self.goal = nn.Linear(goal_dim, 64)
        self.head = nn.Sequential(nn.Linear(feature_dim + 64, 128), nn.ReLU(), nn.Linear(128, 1))

    def forward(self, x, g):
        return self.head(torch.cat([torch.as_tensor(x), F.relu(self.goal(g))], -1)).squeeze(-1)


class Probe(nn.Module):
    def __init__(self, fusion: str, goal_dim: int):
        super().__init__()
        self.fusion = fusion
        self.enc = ConvEncoder(64, 64, 256)
        if fusion == "concat":
            self.goal = nn.Linear(goal_dim, 64)
            self.head = nn.Sequential(nn.Linear(256 + 64, 128), nn.ReLU(), nn.Linear(128, 1))
        else:
            self.goal = nn.Linear(goal_dim, 32)
            self.mix = nn.Conv2d(32 + 32, 64, 1)
            self.head = nn.Sequential(nn.Flatten(), nn.Linear(64 * 16, 128), nn.ReLU(), nn.Linear(128, 1))

    def forward(self, rgb, g):
        x = images_to_tensor(rgb)
        if self.fusion == "concat":
            return self.head(torch.cat([self.enc(x), F.relu(self.goal(g))], -1)).squeeze(-1)
        m = self.enc.convs[:-1](x)  # (B, 32, 4, 4): the last conv map, before flattening
        z = F.relu(self.goal(g))[:, :, None, None].expand(-1, -1, *m.shape[2:])
        return self.head(F.relu(self.mix(torch.cat([m, z], 1)))).squeeze(-1)


def auc(score: np.ndarray, label: np.ndarray) -> float:
    order = np.argsort(score)
    ranks = np.empty(len(score))
    ranks[order] = np.arange(1, len(score) + 1)
    pos = label.sum()
    return float((ranks[label].sum() - pos * (pos + 1) / 2) / (pos * (len(label) - pos)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=30000)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--fusion", default="concat,spatial")
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--perception", choices=["pixels", "frozen"], default="pixels",
                    help="pixels: a conv net learned here (the original probe); frozen: the pretrained encoder's features")
    ap.add_argument("--encoder", default=None, help="frozen: encoder file (default data/perception/encoder.pt)")
    a = ap.parse_args()
    setup_torch(1)
    t0 = time.time()
    tr = collect("train", a.frames, 0)
    va = collect("val", a.frames // 3, 1)
    print(f"frames: train {len(tr[2])} ({tr[2].mean():.1%} positive), val {len(va[2])} "
          f"({va[2].mean():.1%} positive), {time.time() - t0:.0f}s", flush=True)
    fusions = a.fusion.split(",")
    if a.perception == "frozen":
        from ultra_lite.perception.encoder import images_to_input, load_encoder

        enc = load_encoder(a.encoder)
        t0 = time.time()
        with torch.inference_mode():
            head = np.concatenate([enc.net(images_to_input(va[0][i:i + 512]))["success"].numpy()
                                   for i in range(0, len(va[0]), 512)])
        own = head[np.arange(len(va[3])), va[3]]
        tr = (enc.features(tr[0]), *tr[1:])
        va = (enc.features(va[0]), *va[1:])
        print(f"frozen encoder {enc.path} ({enc.fingerprint[:12]}): features in {time.time() - t0:.0f}s; "
              f"its own success head for the goal class, no training: val AUC {auc(own, va[2]):.3f}", flush=True)
        fusions = ["concat"]
    pos, neg = np.flatnonzero(tr[2]), np.flatnonzero(~tr[2])
    for fusion in fusions:
        torch.manual_seed(0)
        net = FrozenProbe(tr[0].shape[1], tr[1].shape[1]) if a.perception == "frozen" else Probe(fusion, tr[1].shape[1])
        opt = torch.optim.Adam(net.parameters(), lr=a.lr)
        rng = np.random.default_rng(0)
        t0 = time.time()
        for s in range(1, a.steps + 1):
            idx = np.concatenate([rng.choice(pos, 64), rng.choice(neg, 64)])
            y = torch.from_numpy(tr[2][idx]).float()
            loss = F.binary_cross_entropy_with_logits(net(tr[0][idx], torch.from_numpy(tr[1][idx])), y)
            opt.zero_grad()
            loss.backward()
            opt.step()
            if s in (100, 300, 1000, 3000, 10000) or s == a.steps:
                with torch.no_grad():
                    sc = np.concatenate([net(va[0][i:i + 512], torch.from_numpy(va[1][i:i + 512])).numpy()
                                         for i in range(0, len(va[2]), 512)])
                print(f"{fusion:8s} step {s:5d} ({s * 128} samples) loss {loss.item():.3f} val AUC "
                      f"{auc(sc, va[2]):.3f}  {time.time() - t0:.0f}s", flush=True)


if __name__ == "__main__":
    main()
