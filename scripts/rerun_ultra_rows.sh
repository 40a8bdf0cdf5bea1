#!/usr/bin/env bash
# The reference results' ULTRA rows again, with Algorithm 1's settings the next reference adopts:
# each task's master stepping at 1e-2 and tasks of turning in place on a quarter of the tasks
# (docs/tuning.md, "A decided master with tasks of turning in place"; the one setting whose frozen
# θ is above θ_0 beyond noise, confirmed on seeds 5-9). Every row whose pre-training is Algorithm
# 1's: ULTRA, its fine-tuned row, "- adversarial training", "- hierarchical policy", Figure 5's K
# sweep and "ULTRA from pixels" (3 seeds), then the low-budget meta-testing of ULTRA's θ. The other
# rows do not read these settings and stay as data/results/ref2m holds them.
#
#     scripts/rerun_ultra_rows.sh [WORKTREE] [OUT]    # defaults ../ultra_next and runs/ref2m_next
#
# The sweeps run in a git worktree at COMMIT (made if absent), the code the committed jobs of
# data/results/ref2m_next were made with: the runner reuses a finished job only under the code
# that made it, so the rerun resumes from the committed jobs (copied into WORKTREE/OUT when OUT is
# absent there) wherever it is continued. Stop it at any point; run it again to go on. Commit what
# it has finished with `python scripts/commit_results.py WORKTREE/OUT data/results/ref2m_next`.
# WORKERS sets the processes (default 2), EXTRA further reproduce options (docs/cluster.md).
# `python scripts/rerun_status.py WORKTREE/OUT --rows algorithm1` says how far it has come.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
COMMIT=4362678
WORKTREE=${1:-$ROOT/../ultra_next}
OUT=${2:-runs/ref2m_next}
WORKERS=${WORKERS:-2}
EXTRA=${EXTRA:-}
SET=(--set ultra.master_lr=0.01 --set ultra.generator_turn_at_start=true --set ultra.generator_turn_share=0.25)

if [ ! -d "$WORKTREE" ]; then
    git -C "$ROOT" worktree add --detach "$WORKTREE" "$COMMIT"
fi
cd "$WORKTREE"
if [ "$(git rev-parse --short=7 HEAD)" != "$COMMIT" ]; then
    echo "$WORKTREE is at $(git rev-parse --short=7 HEAD), not $COMMIT: the committed jobs would not be reused" >&2
    exit 1
fi
if [ ! -d "$OUT" ] && [ -d "$ROOT/data/results/ref2m_next/jobs" ]; then
    mkdir -p "$(dirname "$OUT")"
    cp -r "$ROOT/data/results/ref2m_next" "$OUT"
fi
export MPLBACKEND=Agg PYTHONPATH="$WORKTREE"
run() { "$ROOT/.venv/bin/ultra-lite" reproduce "$@" --workers "$WORKERS" "${SET[@]}" --no-progress $EXTRA; }

run table1 --methods ultra,ultra_finetune,ultra_no_adv,ultra_no_hier --profile ref2m --seeds 5 --out "$OUT"
run fig5 --profile ref2m --seeds 5 --out "$OUT"
run pixels --methods ultra_pixels --profile ref2m --seeds 0,1,2 --out "$OUT"
run table1 --methods ultra --profile low --pretrained-from "$OUT" --out "${OUT}_low"
