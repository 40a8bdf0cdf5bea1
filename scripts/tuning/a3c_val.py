"""A method's meta-testing (by default A3C: the hierarchical policy trained whole from scratch;
``--policy flat``: the flat LSTM instead) on the object-goal task,
through ``algos.transfer.train_master`` as a reproduce job runs it (the quick profile's settings,
``experiments.methods.transfer_config``), at a budget given on the command line, validated on an
evenly spaced subset of the fixed validation episodes (docs/tuning.md, 2026-12-16).

    python scripts/tuning/a3c_val.py --updates 3000 --eval_every 375 --val 200 --seed 0
    python scripts/tuning/a3c_val.py --policy flat --updates 3000 --eval_every 375 --val 200 --seed 0
    python scripts/tuning/a3c_val.py --random 1 --val 200 --seed 0     # the random policy

Prints, per period of ``--eval_every`` updates: frames so far, the mean training-episode length
(frames / episodes ended in the period), training success, validation Success / SPL / Success
on L >= 5 (percent), the mean entropy term and value loss, and frames/s. ``--a2c`` and ``--tc``
take JSON overrides of ``A2CConfig`` and ``TransferConfig``.
"""

import argparse
import json
import time
from dataclasses import replace

import torch

from ultra_lite.algos.a2c import A2CConfig
from ultra_lite.algos.baselines import RandomPolicy
from ultra_lite.algos.transfer import evaluate, fixed_subset, train_master
from ultra_lite.envs.tasks import load_episodes
from ultra_lite.experiments.methods import make_policy, transfer_config
from ultra_lite.experiments.profiles import get_profile
from ultra_lite.experiments.registry import get_method
from ultra_lite.provenance import setup_torch

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("--method", default="a3c")
ap.add_argument("--updates", type=int, default=1000)
ap.add_argument("--eval_every", type=int, default=250)
ap.add_argument("--val", type=int, default=200)
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--a2c", default="{}", help="JSON overrides of A2CConfig")
ap.add_argument("--tc", default="{}", help="JSON overrides of TransferConfig")
ap.add_argument("--policy", default=None, choices=["flat", "hierarchical"],
                help="override the method's policy (the registry's A3C is the hierarchical policy trained whole; "
                     "'flat' trains the flat LSTM instead)")
ap.add_argument("--random", type=int, default=0)
ap.add_argument("--out", default=None)
a = ap.parse_args()
setup_torch()
prof = get_profile("quick")
spec = get_method(a.method)
if a.policy is not None:
    spec = replace(spec, policy=a.policy, K=None if a.policy == "flat" else spec.K)
if a.random:
    eps = fixed_subset(load_episodes("val"), a.val)
    s = evaluate(RandomPolicy(), eps, num_envs=32, seed=a.seed, trace=False)["summary"]
    print(json.dumps({"random": s}))
    raise SystemExit
cfg = transfer_config(spec, prof, a.seed)
cfg = replace(cfg, updates=a.updates, eval_every=a.eval_every, val_episodes=a.val, curve_points=0,
              a2c=A2CConfig(**{**{"rollout_steps": prof.rollout_steps}, **json.loads(a.a2c)}), **json.loads(a.tc))
print("config", cfg)
pol = make_policy(spec, prof, torch.Generator().manual_seed(a.seed))
t0 = time.time()
res = train_master(pol, cfg, a.out, progress=False)
for h in res["history"]:
    print(f"u={h['updates']:5d} frames={h['updates']*cfg.num_envs*cfg.a2c.rollout_steps:8d} "
          f"ep_len={h['frames']/max(1,h['train/episodes']):5.1f} train_succ={100*h['train/success_rate']:5.1f} "
          f"val_succ={h['val/success_all']:5.1f} val_spl={h['val/spl_all']:5.2f} L5={h['val/success_l5']:5.1f} "
          f"ent={h['losses/entropy']:.3f} vloss={h['losses/value']:.3f} fps={h['charts/fps']:.0f}", flush=True)
print("wall", round(time.time() - t0), "best", res["best"]["updates"], res["best"]["val/success_all"])
