#!/usr/bin/env bash
# Every sweep of the reference results, in the order they are best had when the compute comes in
# pieces: the rows beyond the paper (with A3C and ULTRA, what they bound), the rest of Table 1,
# Table 2, Figure 5's K sweep, the "from pixels" rows (3 seeds) and the low-budget meta-testing.
#
#     scripts/rerun_reference.sh [OUT] [LOW_OUT]      # defaults runs/ref2m and runs/low
#
# Every step is an `ultra-lite reproduce` sweep into OUT, so the script resumes where it stopped
# (finished jobs are kept; a job finished by other code is run again): run it again after an
# interruption, or on another machine after copying OUT there (a results directory committed by
# scripts/commit_results.py is such a copy: its jobs/*.json are what the runner reuses). Set
# WORKERS for more processes (default 2) and EXTRA for further reproduce options, e.g.
# EXTRA="--backend dask --scheduler tcp://HOST:8786" (docs/cluster.md).
set -euo pipefail
OUT=${1:-runs/ref2m}
LOW_OUT=${2:-runs/low}
WORKERS=${WORKERS:-2}
EXTRA=${EXTRA:-}
run() { MPLBACKEND=Agg ultra-lite reproduce "$@" --workers "$WORKERS" $EXTRA; }

run beyond --profile ref2m --out "$OUT"
run table1 --profile ref2m --out "$OUT"
run table2 --profile ref2m --out "$OUT"
run fig5 --profile ref2m --out "$OUT"
run pixels --profile ref2m --seeds 0,1,2 --out "$OUT"
run all --profile ref2m --out "$OUT"          # every table, figure and the skill report over all the jobs
run table1 --methods random,a3c,ultra,handwritten --profile low --pretrained-from "$OUT" --out "$LOW_OUT"
