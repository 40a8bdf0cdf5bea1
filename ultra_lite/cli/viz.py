"""``ultra-lite view`` (the viser viewer) and ``ultra-lite figures`` (every figure the records allow).

What is read from a run directory ``--run DIR`` (one job's, of ``ultra-lite train``, or a sweep's
output of ``ultra-lite reproduce``, with ``jobs/`` and ``runs/<method>__seed<k>/``; the files are
``ultra_lite.records``'):

* ``figures``: every figure ``ultra_lite.viz.run_figures`` lists that the records allow
  (learning curves, the K sweep, meta-testing's validations, test Success by category, the
  generator's curriculum, the sub-policies, trajectories coloured by the sub-policy in control);
* ``view``: the generator's tasks (Algorithm 1's ``pretrain/meta_train.jsonl``: the job's, or the
  sweep's ULTRA job's); episodes with their trajectories come from ``--episodes FILE``, the file
  ``ultra-lite evaluate DIR --json FILE`` writes.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

# --------------------------------------------------------------------------- view


MAX_PORT = 65535


def port_number(text: str) -> int:
    """argparse type of ``--port``: an integer in 0..65535 (0: any free port)."""
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer port (0..{MAX_PORT}; 0: any free port)") from None
    if not 0 <= port <= MAX_PORT:
        raise argparse.ArgumentTypeError(f"{port} is not in 0..{MAX_PORT} (0: any free port)")
    return port


def cmd_view(args) -> int:
    from ultra_lite.records import read_tasks
    from ultra_lite.viz.common import as_scene
    from ultra_lite.viz.viewer import ViewerError, check_address, show
    from ultra_lite.world.scene import SceneError

    try:  # before anything is loaded: a bad --host or --port fails at once, not after a hang
        check_address(args.host, args.port)
    except ViewerError as e:
        print(f"view: {e}", file=sys.stderr)
        return 2
    run = Path(args.run) if args.run else None
    if run is not None and not run.is_dir():
        print(f"view: --run {run}: not a directory", file=sys.stderr)
        return 2
    eps = Path(args.episodes) if args.episodes else None
    if eps is not None and not eps.is_file():
        print(f"view: --episodes {eps}: no such file", file=sys.stderr)
        return 2
    from ultra_lite.viz.loaders import as_tasks, load_records
    from ultra_lite.viz.run_figures import main_job

    job = main_job(run) if run is not None else None
    try:
        data = {"tasks": as_tasks(read_tasks(job)) if job is not None else [],
                "records": load_records(eps, strict=True) if eps is not None else []}
    except ValueError as e:
        print(f"view: {e}", file=sys.stderr)
        return 2
    scene_id = args.scene
    if scene_id is None:
        ids = [r.get("scene") for r in data["records"] if r.get("scene")] + [t.get("scene") for t in data["tasks"]
                                                                              if t.get("scene")]
        if not ids:
            print("view: give --scene ID (no episode or task names a scene)", file=sys.stderr)
            return 2
        scene_id = ids[0]
    try:
        scene = as_scene(scene_id)
    except SceneError as e:
        print(f"view: {e}", file=sys.stderr)
        return 2
    records = [r for r in data["records"] if r.get("scene") in (None, scene_id)]
    try:
        handle = show(scene, records=records, tasks=data["tasks"], port=args.port, host=args.host)
    except ViewerError as e:  # the port was taken between the check and the start
        print(f"view: {e}", file=sys.stderr)
        return 2
    print(f"ultra-lite view: {scene_id} — {len(records)} episodes, "
          f"{sum(1 for t in data['tasks'] if t.get('scene') in (None, scene_id))} generator tasks")
    print(f"open {handle.url}   (Ctrl-C to stop)", flush=True)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        print("\nstopping")
    finally:
        handle.stop()
    return 0


# --------------------------------------------------------------------------- figures


def cmd_figures(args) -> int:
    run = Path(args.run)
    if not run.is_dir():
        print(f"figures: --run {run}: not a directory", file=sys.stderr)
        return 2
    from ultra_lite.records import is_sweep_dir
    from ultra_lite.viz.run_figures import make_figures

    if is_sweep_dir(run):  # a damaged job result is an error, not a figure silently left out
        from ultra_lite.experiments.runner import load_results

        try:
            load_results(run)
        except ValueError as e:
            print(f"figures: {e}", file=sys.stderr)
            return 2
    written = make_figures(run, Path(args.out), max_scenes=args.max_scenes, val_episodes=args.val_episodes)
    if not written:
        print(f"figures: nothing to draw from {run}", file=sys.stderr)
        return 1
    print(f"{len(written)} figures in {args.out}")
    return 0


def _int_at_least(low: int):
    from ultra_lite.cli.experiments import _int_at_least as at_least

    return at_least(low)


def register(subparsers) -> None:
    p = subparsers.add_parser("view", help="3D viewer (viser) of a scene with episodes and generator tasks",
                              description="Serve a scene, its episodes and generator tasks in 3D on "
                                          "http://HOST:PORT until Ctrl-C.")
    p.add_argument("--scene", default=None, help="scene id, e.g. kitchen_00 (default: the first episode's scene)")
    p.add_argument("--run", default=None, help="run directory (a job's or a sweep's): the generator's tasks")
    p.add_argument("--episodes", default=None,
                   help="episode records with trajectories: the file `ultra-lite evaluate DIR --json FILE` writes")
    p.add_argument("--port", type=port_number, default=None,
                   help="port, 1..65535, must be free (default, or 0: a free one)")
    p.add_argument("--host", default="127.0.0.1",
                   help="interface to bind, a name or address that resolves here (default 127.0.0.1: this machine only)")
    p.set_defaults(func=cmd_view)

    f = subparsers.add_parser("figures", help="PNG of every figure a run directory's data allows",
                              formatter_class=argparse.RawDescriptionHelpFormatter,
                              description=__doc__.split("\n\n", 1)[1])
    f.add_argument("--run", required=True, help="run directory (a job's, or a sweep's output)")
    f.add_argument("--out", required=True, help="output directory for the PNGs")
    f.add_argument("--max-scenes", type=_int_at_least(1), default=3, help="scenes per multi-scene figure (default 3)")
    f.add_argument("--val-episodes", type=_int_at_least(1), default=40,
                   help="validation episodes the transferred policy runs for the trajectory maps (default 40)")
    f.set_defaults(func=cmd_figures)
