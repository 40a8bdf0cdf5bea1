"""``ultra-lite view`` (the viser viewer) and ``ultra-lite figures`` (every figure the data allows).

What is read from a run directory ``--run DIR`` (a learner run, or the runner's output with
``jobs/`` and ``runs/<method>__seed<k>/``):

* generator tasks: ``DIR/tasks.jsonl``, else every ``tasks.jsonl`` below DIR;
* episode records: files named ``episodes*.json[l]``, ``eval*.json[l]``, ``records*.json[l]`` or
  ``rollouts*.json[l]`` in DIR or below it (see :func:`ultra_lite.viz.figures.load_records`);
  records carrying a ``"subpolicy"`` key (sub-policy ``k`` run alone) feed Figure 4;
* runner results: ``DIR/jobs/*.json`` (Figures 3 and 5).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path

EPISODE_GLOBS = ("episodes*.json", "episodes*.jsonl", "eval*.json", "eval*.jsonl", "records*.json",
                 "records*.jsonl", "rollouts*.json", "rollouts*.jsonl", "subpolicies*.json", "subpolicies*.jsonl")
MAX_DEPTH = 3


def _below(root: Path, pattern: str) -> list[Path]:
    out = []
    for depth in range(MAX_DEPTH + 1):
        out += sorted(root.glob("/".join(["*"] * depth + [pattern])))
    return [p for p in out if p.is_file() and "jobs" not in p.relative_to(root).parts[:-1]]


def find_task_files(run_dir: Path) -> list[Path]:
    run_dir = Path(run_dir)
    if (run_dir / "tasks.jsonl").is_file():
        return [run_dir / "tasks.jsonl"]
    return _below(run_dir, "tasks.jsonl")


def find_episode_files(run_dir: Path) -> list[Path]:
    run_dir = Path(run_dir)
    seen, out = set(), []
    for pat in EPISODE_GLOBS:
        for p in _below(run_dir, pat):
            if p not in seen:
                seen.add(p)
                out.append(p)
    return out


def collect(run_dir: Path | None, episodes: Path | None = None) -> dict:
    """Tasks, episode records and sub-policy records found under ``run_dir`` (and ``episodes``)."""
    from .figures import load_records, load_tasks

    tasks, records, files = [], [], []
    if run_dir is not None:
        for f in find_task_files(run_dir):
            tasks += load_tasks(f)
            files.append(f)
        for f in find_episode_files(run_dir):
            records += load_records(f)
            files.append(f)
    if episodes is not None:
        records += load_records(episodes)
        files.append(episodes)
    sub = [r for r in records if r.get("subpolicy") is not None]
    eps = [r for r in records if r.get("subpolicy") is None]
    return {"tasks": tasks, "records": eps, "subpolicy_records": sub, "files": files}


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
    from ultra_lite.world.scene import SceneError

    from .figures import as_scene
    from .viewer import ViewerError, check_address, show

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
    data = collect(run, eps)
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
    records = [r for r in data["records"] + data["subpolicy_records"] if r.get("scene") in (None, scene_id)]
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


def make_figures(run_dir: Path, out_dir: Path, max_scenes: int = 3, verbose: bool = True) -> dict[str, Path]:
    """Write a PNG of every figure the data in ``run_dir`` allows; return ``{name: path}``.

    Reasons for skipped figures are printed (with ``verbose``).
    """
    from . import figures as F

    run_dir, out_dir = Path(run_dir), Path(out_dir)
    written: dict[str, Path] = {}

    def attempt(name, fn):
        try:
            fig = fn()
        except Exception as e:  # one figure's missing data must not stop the others
            if verbose:
                print(f"skipped {name}: {e}")
            return
        written[name] = F.save_figure(fig, out_dir / f"{name}.png", close=True)
        if verbose:
            print(f"wrote {written[name]}")

    jobs = F.load_jobs(run_dir) if (run_dir / "jobs").is_dir() else []
    if jobs:
        attempt("learning_curves", lambda: F.plot_learning_curves(jobs))
        attempt("k_sweep", lambda: F.plot_k_sweep(jobs))
    elif verbose:
        print(f"skipped learning_curves, k_sweep: no {run_dir / 'jobs'}/*.json")
    data = collect(run_dir)
    if data["tasks"]:
        attempt("curriculum", lambda: F.plot_curriculum(data["tasks"], max_scenes=max_scenes))
    elif verbose:
        print("skipped curriculum: no tasks.jsonl")
    by_scene: dict[str, list] = defaultdict(list)
    for r in data["records"]:
        if r.get("scene"):
            by_scene[str(r["scene"])].append(r)
    for sid in sorted(by_scene, key=lambda s: -len(by_scene[s]))[:max_scenes]:
        recs = by_scene[sid]
        attempt(f"trajectories_{sid}", lambda sid=sid, recs=recs: F.plot_trajectories(F.as_scene(sid), recs[:4]))
    if by_scene:
        sid = max(by_scene, key=lambda s: len(by_scene[s]))
        rec = next((r for r in by_scene[sid] if r.get("success")), by_scene[sid][0])
        attempt("episode_strip", lambda: F.plot_episode_strip(F.as_scene(sid), rec))
    elif verbose:
        print("skipped trajectories, episode_strip: no episode records")
    sub = {(int(r["subpolicy"]), str(r["scene"])): r for r in data["subpolicy_records"] if r.get("scene")}
    if sub:
        attempt("subpolicy_grid", lambda: F.plot_subpolicy_grid(sub))
        attempt("action_distributions", lambda: F.plot_action_distributions(sub))
    elif data["records"] and any(any(o >= 0 for o in (r.get("options") or [])) for r in data["records"]):
        attempt("action_distributions", lambda: F.plot_action_distributions(data["records"]))
    elif verbose:
        print("skipped subpolicy_grid, action_distributions: no sub-policy records")
    return written


def cmd_figures(args) -> int:
    run = Path(args.run)
    if not run.is_dir():
        print(f"figures: --run {run}: not a directory", file=sys.stderr)
        return 2
    written = make_figures(run, Path(args.out), max_scenes=args.max_scenes)
    if not written:
        print(f"figures: nothing to draw from {run}", file=sys.stderr)
        return 1
    print(f"{len(written)} figures in {args.out}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("view", help="3D viewer (viser) of a scene with episodes and generator tasks",
                              description="Serve a scene, its episodes and generator tasks in 3D on "
                                          "http://HOST:PORT until Ctrl-C.")
    p.add_argument("--scene", default=None, help="scene id, e.g. kitchen_00 (default: the first episode's scene)")
    p.add_argument("--run", default=None, help="run directory with tasks.jsonl and/or episode records")
    p.add_argument("--episodes", default=None, help="JSON/JSONL file of episode records")
    p.add_argument("--port", type=port_number, default=None,
                   help="port, 1..65535, must be free (default, or 0: a free one)")
    p.add_argument("--host", default="127.0.0.1",
                   help="interface to bind, a name or address that resolves here (default 127.0.0.1: this machine only)")
    p.set_defaults(func=cmd_view)

    f = subparsers.add_parser("figures", help="PNG of every figure a run directory's data allows",
                              formatter_class=argparse.RawDescriptionHelpFormatter,
                              description=__doc__.split("\n\n", 1)[1])
    f.add_argument("--run", required=True, help="run directory (learner run or runner output)")
    f.add_argument("--out", required=True, help="output directory for the PNGs")
    f.add_argument("--max-scenes", type=int, default=3, help="scenes per multi-scene figure (default 3)")
    f.set_defaults(func=cmd_figures)
