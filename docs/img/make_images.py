"""Regenerate the README pictures in docs/img/ from a real run (``ultra-lite reproduce`` output).

    python docs/img/make_images.py --run data/results/ref2m

A call of ``ultra_lite.viz.run_figures.make_figures`` (what ``ultra-lite figures --run DIR``
runs) for the README's pictures, titled with the run's profile and name; every picture is drawn
from that directory's result files and checkpoints, nothing synthetic:

* ``learning_curves.png`` (Figure 3): meta-testing reward on 10 fixed evaluation tasks, for
  Figure 3's methods (Random, A3C, DIAYN, Curiosity, ULTRA);
* ``k_sweep.png`` (Figure 5): only when the run holds the K-sweep jobs (the README shows it then);
* ``curriculum.png`` (Figure 2): the tasks ULTRA's generator proposed, start to s*, by task index;
* ``subpolicy_grid.png`` / ``action_distributions.png`` (Figure 4): ULTRA's meta-trained
  sub-policies, each run alone from the same start in four scenes;
* ``topdown_trajectories.png`` / ``episode_strip.png``: ULTRA's transferred policy on validation
  episodes, each step coloured by the sub-policy in control.

``viewer_screenshot.py`` makes ``viewer.png``; ``ultra-lite demo`` makes ``env_demo.png``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ultra_lite.experiments.registry import METHODS, TABLES
from ultra_lite.viz.loaders import load_jobs
from ultra_lite.viz.run_figures import README_FIGURES, make_figures

OUT = Path(__file__).resolve().parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", type=Path, required=True, help="an `ultra-lite reproduce` output directory")
    args = ap.parse_args(argv)
    jobs = load_jobs(args.run)
    if not jobs:
        print(f"{args.run}: no job results", file=sys.stderr)
        return 1
    tag = f"  [{jobs[0].get('profile', 'quick')} profile, {args.run.name}]"
    fig3 = [METHODS[k].name for k in TABLES["fig3"]]  # Figure 3's methods, as the paper draws them
    make_figures(args.run, OUT, only=README_FIGURES, tag=tag, val_episodes=40, verbose=False,
                 curve_methods=fig3)
    for p in sorted(OUT.glob("*.png")):
        print(p.relative_to(OUT.parent.parent), f"{p.stat().st_size // 1024} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
