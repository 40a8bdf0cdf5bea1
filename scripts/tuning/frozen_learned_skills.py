"""Skills learned on the object-goal task itself, frozen: what a learned θ can give a new master.

    python scripts/tuning/frozen_learned_skills.py --row a3c --seeds 0,2,4 --out DIR

For each seed, the θ (encoder and sub-policies) that meta-testing trained in the row ``--row`` of
``--source`` (``a3c``: A3C's whole policy trained from θ_0; ``ultra_finetune``: ULTRA's θ trained
on at meta-test; the job's ``checkpoints/transfer_best.pt``) is frozen under a fresh master, and
the row "ULTRA"'s meta-testing and test run over it (``experiments.methods.meta_test`` and
``score_on_test`` with ULTRA's spec, profile ``ref2m``, the seed's own streams): the frozen-option
design with skills learned on the very task it is tested on. Against the same meta-testing over
the untrained θ_0 (``data/results/ref2m_theta0``) and over the hand-written skills, it says what
frozen learned skills can buy here at best, which no meta-training on image goals is expected to
beat. Prints one JSON line a seed and writes ``DIR/seed<k>/result.json`` (a seed with one is
skipped: the run resumes). Two processes for two cores: split the seeds. ``--summary`` runs
nothing and prints, over the seeds of ``DIR`` with a result: test Success, SPL and Success at
L ≥ 5 (mean ± 95 % interval), each one's paired difference and the seeds it is higher on against the same seed's meta-testing over θ_0 (``--null``) and against the
row "Hand-written skills (frozen)" of ``--source``, and whether the intervals of each pair overlap,
with the comparison's power (``experiments.report.detectable_difference``).

A diagnostic, not a method: its θ comes from a run that trained on the test task's training
scenes, which no pre-training may see.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ultra_lite.envs.metrics import summarize
from ultra_lite.experiments.methods import job_profile, make_policy, meta_test, score_on_test
from ultra_lite.experiments.profiles import get_profile
from ultra_lite.experiments.registry import get_method
from ultra_lite.experiments.report import detectable_difference, separated_values
from ultra_lite.experiments.runner import load_results, reference_results_dir
from ultra_lite.provenance import atomic_write_json, provenance, setup_torch
from ultra_lite.runs import STREAM_TRANSFER, load_checkpoint, perception_record, seeded
from ultra_lite.stats import fmt_ci, mean_ci

PROFILE = "ref2m"


def learned_theta(source: Path, row: str, seed: int) -> dict:
    """θ's state (``policy.theta``: encoder and sub-policies) of ``row``'s meta-tested policy."""
    spec = get_method(row)
    prof = job_profile(spec, get_profile(PROFILE))
    path = source / "runs" / f"{row}__seed{seed}" / "checkpoints" / "transfer_best.pt"
    if not path.is_file():
        raise SystemExit(f"{path}: no meta-test checkpoint (the row {row!r} of {source}, seed {seed})")
    state, _ = load_checkpoint(path, perception_record(prof.perception))
    policy = make_policy(spec, prof, seeded(seed, STREAM_TRANSFER)[1])
    policy.load_state_dict(state["policy"])
    return policy.theta.state_dict()


METRICS = ("success_all", "spl_all", "success_l5")
"""Success, SPL and Success at L ≥ 5 (percent) on the fixed test episodes."""


def summary(out: Path, source: Path, null: Path) -> dict:
    """The seeds of ``out`` with a result against θ_0's and the hand-written skills' (module docstring)."""
    ours = {r["seed"]: r["metrics"] for r in (json.loads(p.read_text()) for p in sorted(out.glob("seed*/result.json")))}
    if not ours:
        raise SystemExit(f"{out}: no seed*/result.json yet")
    others = {"theta_0": {r["seed"]: r["metrics"] for r in load_results(null) if r["method_key"] == "ultra"},
              "handwritten": {r["seed"]: r["metrics"] for r in load_results(source) if r["method_key"] == "handwritten"}}
    seeds = sorted(ours)
    text: dict = {"seeds": seeds}
    for key in METRICS:
        text[key] = {"ours": fmt_ci(*mean_ci([ours[s][key] for s in seeds]))}
        for name, theirs in others.items():
            common = [s for s in seeds if s in theirs]
            xa, xb = [ours[s][key] for s in common], [theirs[s][key] for s in common]
            apart, _ = separated_values(xa, xb)
            text[key][name] = {"theirs": fmt_ci(*mean_ci(xb)), "paired": fmt_ci(*mean_ci([a - b for a, b in zip(xa, xb)])),
                               "higher_on": sum(a > b for a, b in zip(xa, xb)), "beyond_noise": apart,
                               "power": round(detectable_difference(xa, xb), 2)}
    return text


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--row", default="a3c", choices=("a3c", "ultra_finetune"))
    ap.add_argument("--source", type=Path, default=reference_results_dir())
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--null", type=Path, default=reference_results_dir().parent / "ref2m_theta0")
    ap.add_argument("--summary", action="store_true")
    args = ap.parse_args()
    if args.summary:
        print(json.dumps(summary(args.out, args.source, args.null), ensure_ascii=False))
        return 0
    setup_torch(1)
    spec = get_method("ultra")
    prof = job_profile(spec, get_profile(PROFILE))
    committed = {(r["method_key"], r["seed"]): r["metrics"]["success_all"] for r in load_results(args.source)}
    for seed in (int(s) for s in args.seeds.split(",")):
        out = args.out / f"seed{seed}"
        if (out / "result.json").is_file():
            print((out / "result.json").read_text().strip())
            continue
        out.mkdir(parents=True, exist_ok=True)
        policy = make_policy(spec, prof, seeded(seed, STREAM_TRANSFER)[1])
        policy.theta.load_state_dict(learned_theta(args.source, args.row, seed))
        res = meta_test(policy, spec, prof, seed, out)
        metrics = summarize(score_on_test(policy, prof, seed))
        result = {"seed": seed, "theta_from": f"{args.row} (meta-tested)", "metrics": metrics,
                  "best_update": res["best_update"], "source_success": committed.get((args.row, seed)),
                  "ultra_success": committed.get(("ultra", seed)), "profile": PROFILE, "provenance": provenance()}
        atomic_write_json(out / "result.json", result)
        print(json.dumps({k: result[k] for k in ("seed", "theta_from", "source_success", "ultra_success")}
                         | {"success_all": metrics["success_all"], "spl_all": metrics["spl_all"],
                            "success_l5": metrics["success_l5"]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
