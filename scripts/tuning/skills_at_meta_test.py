"""Why Algorithm 1's θ has movers but no turners: how evenly each task's fresh master chooses its
options during meta-training, and what the same θ becomes when meta-testing fine-tunes it.

    python scripts/tuning/skills_at_meta_test.py data/results/ref2m

1. For every job with an Algorithm 1 log (``runs/<job>/pretrain/meta_train.jsonl``): the master's
   option shares of each task (``master/option_share``: the share of the task's option choices
   that went to each of the K sub-policies, over its warm-up and joint updates), as their entropy
   over log K (1 = every option chosen equally often) and the largest share (1/K when uniform),
   each averaged over the tasks. A master that chooses evenly sends every sub-policy about the
   same share of the task's gradient.
2. For every ``ultra_finetune`` job whose fine-tuned policy is in the directory
   (``checkpoints/transfer_best.pt``): the skill report's class counts
   (``algos.skills.SkillProbe``, its default probe) of the meta-trained θ (``pretrain_final``,
   what the skill report measures for the row) beside those of the θ meta-testing ends with.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import torch


def choice_evenness(log: Path) -> dict:
    """Mean over the tasks of the master's option-share entropy / log K, and of its largest share."""
    records = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    missing = [r.get("task") for r in records if not r.get("master/option_share")]
    if missing or not records:
        raise ValueError(f"{log}: {len(missing)} of {len(records)} tasks log no 'master/option_share' "
                         f"(tasks {missing[:5]}); a hierarchical learner's log has one a task")
    shares = [np.asarray(r["master/option_share"], dtype=np.float64) for r in records]
    k = len(shares[0])
    ent = [float(-(s[s > 0] * np.log(s[s > 0])).sum() / math.log(k)) for s in shares]
    return {"tasks": len(shares), "K": k, "entropy_over_log_k": float(np.mean(ent)),
            "largest_share": float(np.mean([s.max() for s in shares])), "uniform_share": 1.0 / k}


def finetuned_counts(run_dir: Path, probe) -> dict | None:
    """The class counts of the meta-trained θ and of the fine-tuned θ of one ultra_finetune job
    (``experiments.skills.job_thetas``' ``theta`` and ``theta_tested``); None without the latter."""
    from ultra_lite.experiments.skills import job_thetas

    j = job_thetas(run_dir)
    if j.get("theta_tested") is None:
        return None
    return {"meta_trained": probe.measure(j["theta"], j["option_len"])["counts"],
            "fine_tuned": probe.measure(j["theta_tested"], j["option_len"])["counts"]}


def counts_cell(c: dict) -> str:
    return f"{c['mover']}, {c['left_turner']}, {c['right_turner']}, {c['looker']}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", type=Path, help="a results directory (jobs/*.json, runs/<job>/)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    torch.set_flush_denormal(True)
    runs = args.results / "runs"
    if not runs.is_dir():
        raise SystemExit(f"{args.results}: no runs/ directory (expected a results directory)")
    print("| job | tasks | option-share entropy / log K | largest share (uniform 1/K) |\n|---|---|---|---|")
    for log in sorted(runs.glob("*/pretrain/meta_train.jsonl")):
        first = json.loads(log.read_text().split("\n", 1)[0])
        if "master/option_share" not in first:  # a flat learner ("− hierarchical policy"): no options
            print(f"| {log.parents[1].name} | (a flat learner: no options) | | |")
            continue
        ev = choice_evenness(log)
        print(f"| {log.parents[1].name} | {ev['tasks']} | {ev['entropy_over_log_k']:.3f} | "
              f"{ev['largest_share']:.3f} ({ev['uniform_share']:.3f}) |")
    jobs = sorted(runs.glob("ultra_finetune__seed*"))
    if not jobs:
        return 0
    from ultra_lite.algos.skills import SkillProbe

    probe = SkillProbe()
    print("\n| job | meta-trained θ: movers, left, right turners, lookers | fine-tuned θ: the same |\n|---|---|---|")
    for run_dir in jobs:
        got = finetuned_counts(run_dir, probe)
        if got is None:
            print(f"| {run_dir.name} | (no fine-tuned policy in this directory) | |")
            continue
        print(f"| {run_dir.name} | {counts_cell(got['meta_trained'])} | {counts_cell(got['fine_tuned'])} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
