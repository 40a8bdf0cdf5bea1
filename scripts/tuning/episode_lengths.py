"""Mean training-episode length and training success per meta-testing period, from the
``transfer.jsonl`` logs of reproduce jobs (frames of the period / episodes that ended in it).

    python scripts/tuning/episode_lengths.py data/results/ref2m/runs/*/transfer.jsonl

(written for the pixel-era `data/results/long` of commit 2e36add; any run directory's logs work)
"""

import json
import sys


def main(paths) -> int:
    for path in paths:
        recs = [json.loads(line) for line in open(path) if line.strip()]
        cells = [f"{r['updates']}: {r['frames'] / max(1, r['train/episodes']):.1f} steps, "
                 f"{100 * r['train/success_rate']:.1f}%" for r in recs]
        print(f"{path}\n  " + "\n  ".join(cells))
    return 0 if paths else 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
