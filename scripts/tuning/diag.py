"""Tuning diagnostic: train a meta-testing policy on object goals (the 20 train scenes) with A2C and
validate on an evenly spaced subset of the fixed val episodes (docs/tuning.md, every "Runs" row).

    python scripts/tuning/diag.py --policy hier --whole 1 --done_prior 0.02 --kl 0.5 --updates 400

``--whole 1`` trains θ as well (A3C learn-from-scratch); ``--whole 0`` freezes θ (meta-testing on a
random or ``--theta`` θ). Every ``--eval_every`` updates it prints the training success rate, the
mean training-episode length and the validation figures.
"""

import argparse
import time

import numpy as np
import torch

from ultra_lite.agents import FlatLSTMPolicy, HierarchicalPolicy
from ultra_lite.algos.a2c import A2CConfig, Episodes, Runner, a2c_loss, collect_rollout
from ultra_lite.algos.transfer import evaluate
from ultra_lite.envs.batched import BatchedObjectGoalEnv
from ultra_lite.envs.scene_cache import word_vectors
from ultra_lite.provenance import setup_torch

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("--policy", default="hier", choices=["hier", "flat"])
ap.add_argument("--whole", type=int, default=1, help="1: train θ too (A3C from scratch); 0: freeze θ")
ap.add_argument("--done_prior", type=float, default=1 / 6)
ap.add_argument("--lr", type=float, default=1e-3, help="master (φ) learning rate")
ap.add_argument("--shared_lr", type=float, default=None, help="θ learning rate (default: --lr)")
ap.add_argument("--ent", type=float, default=0.01)
ap.add_argument("--T", type=int, default=20)
ap.add_argument("--B", type=int, default=16)
ap.add_argument("--N", type=int, default=4)
ap.add_argument("--updates", type=int, default=200)
ap.add_argument("--eval_every", type=int, default=50)
ap.add_argument("--val", type=int, default=100, help="validation episodes (evenly spaced subset)")
ap.add_argument("--greedy", type=int, default=0)
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--kl", type=float, default=0.0, help="A2CConfig.done_kl_coef")
ap.add_argument("--theta", default=None, help="a θ state dict to load (hier only)")
args = ap.parse_args()

setup_torch()
gen = torch.Generator().manual_seed(args.seed)
dim = word_vectors()[0].shape[1]
if args.policy == "flat":
    policy = FlatLSTMPolicy(goal="vector", goal_dim=dim, generator=gen, done_prior=args.done_prior)
else:
    policy = HierarchicalPolicy(7, args.N, goal="vector", goal_dim=dim, done_prior=args.done_prior, generator=gen)
    if args.theta:
        policy.theta.load_state_dict(torch.load(args.theta, weights_only=True))
policy.train_shared = bool(args.whole)
groups = [{"params": policy.master_parameters(), "lr": args.lr}]
if args.whole:
    groups.append({"params": policy.shared_parameters(), "lr": args.shared_lr or args.lr})
params = [p for g in groups for p in g["params"]]
opt = torch.optim.Adam(groups)
cfg = A2CConfig(rollout_steps=args.T, entropy_coef=args.ent, done_kl_coef=args.kl)
env = BatchedObjectGoalEnv("train", args.B, seed=args.seed, max_steps=50)
runner = Runner.start(env, policy)


def validate() -> dict:
    if hasattr(policy, "greedy"):
        policy.greedy = bool(args.greedy)
    summary = evaluate(policy, "val", seed=args.seed, limit=args.val)["summary"]
    if hasattr(policy, "greedy"):
        policy.greedy = False
    policy.train_shared = bool(args.whole)
    return summary


episodes, t0 = Episodes(), time.time()
for u in range(1, args.updates + 1):
    rollout = collect_rollout(runner, policy, args.T, gen)
    loss, stats = a2c_loss(rollout, cfg, getattr(policy, "num_options", 0))
    opt.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(params, cfg.max_grad_norm)
    opt.step()
    episodes.extend(rollout.episodes)
    if u % args.eval_every == 0:
        s = validate()
        ep_len = np.mean(episodes.length) if episodes.length else 0
        print(f"u={u} t={time.time() - t0:.0f}s train_succ={episodes.success_rate():.3f} ep_len={ep_len:.1f} "
              f"n_ep={episodes.count} ent={stats['losses/entropy']:.2f} | val succ={s['success_all']:.1f} "
              f"spl={s['spl_all']:.1f} L5={s['success_l5']:.1f}", flush=True)
        episodes = Episodes()
