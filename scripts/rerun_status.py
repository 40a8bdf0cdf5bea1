"""How far a rerun of the reference results has come, and what Algorithm 1 did in its ULTRA jobs.

    python scripts/rerun_status.py data/results/ref2m
    python scripts/rerun_status.py data/results/ref2m_next --rows algorithm1

Prints, for every row ``scripts/rerun_reference.sh`` runs at ``ref2m`` (``--rows algorithm1``:
only the rows whose pre-training is Algorithm 1's, those ``scripts/rerun_ultra_rows.sh`` runs
again; the K = 7 row is "ULTRA" itself), the seeds finished of
those it needs and their mean Success (All) on the test episodes; the job-minutes spent and the
job-minutes left by the committed reference results' times for the rows not yet run (a rough
guide: Algorithm 1's jobs take longer now); then, for each finished job that meta-trained with
Algorithm 1, ``algos.ultra.meta_training_stats`` of its log (the curriculum's and Reptile's
numbers) beside its test Success. It also says whether this checkout's code can continue the
rerun (the runner reuses a finished job only under the code fingerprint it was made with). A row
with no finished job yet is estimated by the same row's time in the earlier reference results
(``data/results/ref2m`` at commit 956a252, read with git; K does not make a job slower, pixels do).
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import numpy as np

from ultra_lite.algos.ultra import meta_training_stats
from ultra_lite.experiments.registry import METHODS, TABLES
from ultra_lite.experiments.runner import load_results
from ultra_lite.provenance import code_fingerprint
from ultra_lite.runs import RunDir

PIXEL_SEEDS = 3
"""The "from pixels" rows run three seeds (the script's ``--seeds 0,1,2``); every other row five."""
ROOT = Path(__file__).resolve().parents[1]
OLD_COMMIT, OLD_DIR = "956a252", "data/results/ref2m"
"""The earlier reference results (Algorithm 1 as first written), whose job times estimate the rows
not yet run: ``OLD_DIR`` at ``OLD_COMMIT``."""
STATS = ("frontier_share", "zero_share", "distance_first_third", "distance_last_third", "near_r_first_half",
         "near_r_second_half", "drift_ratio", "mix_drift_ratio", "cosine_previous", "option_share_max", "jsd_first",
         "jsd_last")


def needed(rows: str = "all") -> dict[str, int]:
    """Seeds each row needs: every tabled row (``rows="all"``), or those whose pre-training is
    Algorithm 1's with its own settings (``"algorithm1"``: not "as first written", which fixes
    its own)."""
    every = {**{k: 5 for k in TABLES["all"]}, **{k: PIXEL_SEEDS for k in TABLES["pixels"]}}
    if rows == "all":
        return every
    return {k: n for k, n in every.items() if METHODS[k].pretrain == "ultra" and not METHODS[k].settings}


def by_method(out: Path) -> dict[str, list[dict]]:
    """The finished jobs of a results directory (``runner.load_results``), grouped by row."""
    jobs: dict[str, list[dict]] = {}
    for res in load_results(out):
        jobs.setdefault(res["method_key"], []).append(res)
    return jobs


def old_jobs() -> dict[str, list[dict]]:
    """The earlier reference results' jobs by row, read from git ({} where git or the commit is
    not there: a shallow clone)."""
    def git(*args):
        return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=True).stdout

    try:
        names = git("ls-tree", "--name-only", f"{OLD_COMMIT}:{OLD_DIR}/jobs").split()
        jobs: dict[str, list[dict]] = {}
        for name in names:
            res = json.loads(git("show", f"{OLD_COMMIT}:{OLD_DIR}/jobs/{name}"))
            jobs.setdefault(res["method_key"], []).append(res)
        return jobs
    except (OSError, subprocess.CalledProcessError, json.JSONDecodeError, KeyError):
        return {}


def mean_minutes(jobs: list[dict]) -> float:
    return float(np.mean([r.get("wall_time_s", 0.0) / 60 for r in jobs])) if jobs else float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", type=Path)
    ap.add_argument("--rows", choices=("all", "algorithm1"), default="all",
                    help="every row of the reference results, or only those Algorithm 1 pre-trains")
    args = ap.parse_args(argv)
    jobs = by_method(args.results)
    rows = needed(args.rows)
    old = old_jobs() if any(len(jobs.get(k, [])) == 0 for k in rows) else {}
    spent = left = 0.0
    print(f"{'row':<24} {'seeds':>7}  Success (All)")
    for key, n in rows.items():
        done = jobs.get(key, [])
        spent += sum(r.get("wall_time_s", 0.0) for r in done) / 60
        missing = max(0, n - len(done))
        per = mean_minutes(done or old.get(key, []))
        left += missing * (0.0 if np.isnan(per) else per)
        success = ", ".join(f"{r['metrics']['success_all']:.1f}" for r in sorted(done, key=lambda r: r["seed"]))
        print(f"{key:<24} {len(done):>3} of {n}  {success}")
    print(f"job-minutes spent: {spent:.0f}; left (estimated): {left:.0f}, {left / 2:.0f} min of two workers")
    made = sorted({(r.get("fingerprint"), r.get("provenance", {}).get("git_commit")) for rs in jobs.values() for r in rs},
                  key=str)
    here = code_fingerprint()
    for fingerprint, commit in made:
        verdict = ("this checkout's code: the rerun continues here" if fingerprint == here else
                   f"not this checkout's code ({here}): continue it in a worktree at that commit, or its jobs run again")
        print(f"jobs made by code {fingerprint} (commit {commit}): {verdict}")
    print("\nAlgorithm 1 in each finished job (algos.ultra.meta_training_stats of its log):")
    for key in sorted(jobs):
        for res in sorted(jobs[key], key=lambda r: r["seed"]):
            log = args.results / "runs" / f"{key}__seed{res['seed']}" / "pretrain"
            if not (log / "meta_train.jsonl").is_file():
                continue
            st = meta_training_stats(RunDir(log).read_log("meta_train"))
            # a flat learner (the "− hierarchical policy" row) has no sub-policies' action mixes
            print(f"{key}__seed{res['seed']}: " + ", ".join(f"{k} {st[k]:.3f}" if st.get(k) is not None else f"{k} –" for k in STATS)
                  + f"; test Success {res['metrics']['success_all']:.1f}, SPL {res['metrics']['spl_all']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
