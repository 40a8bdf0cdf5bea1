"""Is the frozen θ why ULTRA does not learn object goals? (commit da8641e; a diagnostic, not a method)

Takes ULTRA's meta-trained θ from a finished reproduce job and runs the same meta-testing as the
job did, except that θ is trained too (at ``shared_lr``, as A3C's is), then scores the 1000 test
episodes with the job's test seed. Everything else (profile budget, seeds, master, A2C settings,
checkpoint selection on validation) is the job's. Compare with the job's own (frozen) result and
with A3C's at the same profile.

    python scripts/tuning/unfrozen_transfer.py data/results/long/runs/ultra__seed0 --profile long --seed 0 --out runs/unfrozen_long_seed0

(`data/results/long` is the pixel-era run of commit 2e36add: `git checkout 2e36add -- data/results/long`
first; on today's results, `data/results/ref2m/runs/ultra__seed0 --profile ref2m`)
"""

import argparse
import dataclasses
import json
import shutil
from pathlib import Path

from ultra_lite.envs.metrics import summarize
from ultra_lite.experiments.methods import (
    STREAM_TRANSFER,
    make_policy,
    meta_test,
    pretrain_phase,
    score_on_test,
)
from ultra_lite.experiments.profiles import get_profile
from ultra_lite.experiments.registry import get_method
from ultra_lite.provenance import provenance, setup_torch
from ultra_lite.runs import seeded


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("job_dir", type=Path, help="runs/ultra__seed<k> of a reproduce output (with checkpoints/pretrain_final)")
    ap.add_argument("--profile", default="long")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    setup_torch(1)
    spec, prof = get_method("ultra"), get_profile(args.profile)
    src = args.job_dir / "checkpoints"
    if not (src / "pretrain_final.json").is_file():
        raise SystemExit(f"{src}: no pretrain_final checkpoint (a finished ULTRA job's run directory is needed)")
    (args.out / "checkpoints").mkdir(parents=True, exist_ok=True)
    for f in src.glob("pretrain_final.*"):
        shutil.copy2(f, args.out / "checkpoints" / f.name)
    theta, _ = pretrain_phase(spec, prof, args.seed, args.out)  # loads θ (checked against the config)
    trained = dataclasses.replace(spec, transfer="trained")
    _, gen = seeded(args.seed, STREAM_TRANSFER)
    policy = make_policy(spec, prof, gen)
    policy.theta.load_state_dict(theta)
    res = meta_test(policy, trained, prof, args.seed, args.out)
    records = score_on_test(policy, prof, args.seed)
    out = {"metrics": summarize(records), "best_update": res["best_update"],
           "train_success_rate": res["train_success_rate"], "profile": args.profile, "seed": args.seed,
           "source": str(args.job_dir), "provenance": provenance()}
    (args.out / "result.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out["metrics"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
