"""Copy an ``ultra-lite reproduce`` output directory into the repository, without the bulk.

    python scripts/commit_results.py runs/table1_ref2m data/results/ref2m

Everything that makes the tables, figures and claims is copied as is: ``jobs/*.json`` (each
job's metrics, config, seed, versions and git commit), the tables, figures and ``summary.md``,
and per job its ``config.json``, ``provenance.json``, ``test.json`` (every test episode's record)
and logs (``*.jsonl``). Of the checkpoints only what the notebooks and README pictures read is
kept: every ULTRA row's pre-trained θ (``ultra*__seed*/checkpoints/pretrain_final.*``: ULTRA, its
ablations, the K sweep and the rows beyond the paper; what the skill report measures), ULTRA seed
0's transferred policy, A3C's and the fine-tuned row's (``ultra__seed0``, ``a3c__seed*``,
``ultra_finetune__seed*``: ``checkpoints/transfer_best.*``, the skill report's A3C θ and the θ that
fine-tuning at meta-test ends with). The rest (intermediate
checkpoints, every other method's weights: ~10 MB a job) and ``stale/`` (results of older code
that the runner kept aside) are left out, and listed in
``DST/LEFT_OUT.txt``; rerunning the reproduce command at the recorded commit recreates them. From
a sweep still running, the jobs it has finished are copied: the run directories of jobs without a
``jobs/*.json`` yet, and the sweep's ``.lock``, are left out (and listed) too. SRC may be a copy
of DST that a later sweep added rows to: the entries of DST's old ``LEFT_OUT.txt`` for files SRC
does not hold (left out of the earlier commit, so absent from the copy) are kept in the new list.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

LEFT_OUT_HEAD = "files of the run not committed (path, bytes); rerun to recreate"
"""The first line of ``DST/LEFT_OUT.txt`` (``scripts/adopt_rows.py`` writes the same)."""

KEEP_CHECKPOINTS = {
    "pretrain_final": lambda job: job.startswith("ultra"),
    "transfer_best": lambda job: job == "ultra__seed0" or job.startswith(("a3c__seed", "ultra_finetune__seed")),
}


def keep(rel: Path) -> bool:
    """Whether ``rel`` (a path inside the reproduce directory) is copied."""
    parts = rel.parts
    if parts[0] == "stale":
        return False  # results of other code, kept aside by the runner
    if "checkpoints" not in parts:
        return True
    if len(parts) != 4 or parts[0] != "runs" or parts[2] != "checkpoints":
        return False  # e.g. runs/JOB/pretrain/checkpoints/...: Algorithm 1's intermediate state
    rule = KEEP_CHECKPOINTS.get(Path(parts[3]).stem)
    return bool(rule and rule(parts[1]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("src", type=Path)
    ap.add_argument("dst", type=Path)
    a = ap.parse_args(argv)
    if not (a.src / "jobs").is_dir():
        print(f"{a.src}: not a reproduce output directory (no jobs/)", file=sys.stderr)
        return 1
    old_list = a.dst / "LEFT_OUT.txt"
    earlier = old_list.read_text().splitlines()[1:] if old_list.is_file() else []
    if a.dst.exists():
        shutil.rmtree(a.dst)
    left_out = []
    finished = {p.stem for p in (a.src / "jobs").glob("*.json")}
    for path in sorted(p for p in a.src.rglob("*") if p.is_file()):
        rel = path.relative_to(a.src)
        # a sweep still running: its lock and its unfinished jobs' run directories stay behind
        unfinished = rel.name == ".lock" or (rel.parts[0] == "runs" and len(rel.parts) > 2 and rel.parts[1] not in finished)
        if keep(rel) and not unfinished:
            (a.dst / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, a.dst / rel)
        else:
            left_out.append(f"{rel}\t{path.stat().st_size}")
    listed = {line.split("\t")[0] for line in left_out}
    for line in earlier:  # left out of an earlier commit into DST, so SRC (a copy of DST) lacks them
        rel = line.split("\t")[0]
        if line and rel not in listed and not (a.src / rel).exists():
            left_out.append(line)
            listed.add(rel)
    (a.dst / "LEFT_OUT.txt").write_text(LEFT_OUT_HEAD + "\n"
                                        + "\n".join(left_out) + "\n")
    size = sum(p.stat().st_size for p in a.dst.rglob("*") if p.is_file())
    print(f"copied {a.src} -> {a.dst}: {size / 1e6:.1f} MB; left out {len(left_out)} files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
