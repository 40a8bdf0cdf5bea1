"""Loaders of what the figures draw, from files or from records already in memory.

* **Episode record** (``algos.transfer.evaluate``, ``ultra-lite evaluate --json``, sub-policy
  rollouts; ``ultra_lite.records.EpisodeRecord``): ``{"scene", "target", "poses",
  "actions", "options", "success", "frames"?}``; ``poses`` are ``[x, y, heading, horizon]``
  (start included, one per step), ``options[t]`` is the sub-policy that chose ``actions[t]``
  (``-1`` if none). ``target`` is a class name (object goal) or a pose (image goal).
* **Generator task** (a line of Algorithm 1's ``meta_train.jsonl``, ``ultra_lite.records``):
  ``{"task_index", "scene", "start", "target", "path"}``; see :func:`as_tasks`.
* **Runner jobs** (``RUN/jobs/<method>__seed<k>.json``): ``{"method", "seed", "metrics":
  {"success_all", "spl_all", "success_l5", "spl_l5"}, "curve": {"iterations", "reward"},
  "config", "K"?}``; see :func:`load_jobs`.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

from .common import _is_pose, _pose


def _read_json_or_jsonl(path: Path, strict: bool = False) -> list:
    """A JSON file's rows (a list, or one object) or a JSON Lines file's. A line that is not JSON
    is skipped (a live log's truncated last line), or with ``strict`` a ``ValueError`` naming the
    file and the line, unless it is the last line of a JSON Lines file."""
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text file (JSON or JSON Lines)") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        data, whole = None, e
    if data is not None:
        return data if isinstance(data, list) else [data]
    rows = []
    lines = [(n, line.strip()) for n, line in enumerate(text.splitlines(), 1) if line.strip()]
    for i, (n, line) in enumerate(lines):
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError as e:
            if strict and not (rows and i == len(lines) - 1):
                raise ValueError(f"{path}: not valid JSON ({whole.msg} at line {whole.lineno}) nor JSON Lines (line "
                                 f"{n}: {e.msg}); a truncated or edited file? Write it again with `ultra-lite "
                                 "evaluate DIR --json FILE`") from None
            continue  # tolerate a truncated last line of a live log
    return rows


def _check_record(path: Path, i: int, r: dict) -> None:
    """``ValueError`` naming the file and the record when an episode record cannot be drawn."""
    where = f"{path}: episode record {i}"
    if r.get("scene") is not None and not isinstance(r["scene"], str):
        raise ValueError(f"{where}: scene is {r['scene']!r}, not a scene id")
    def pose(p):
        return _is_pose(p) and len(p) <= 4 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in p)

    if not isinstance(r["poses"], list) or not all(pose(p) for p in r["poses"]):
        raise ValueError(f"{where}: poses is not a list of [x, y, heading, horizon]")
    for key in ("actions", "options"):
        v = r.get(key)
        if v is not None and (not isinstance(v, list) or not all(isinstance(a, int) and not isinstance(a, bool)
                                                                  for a in v)):
            raise ValueError(f"{where}: {key} is not a list of integers")


def load_records(path: str | Path, strict: bool = False) -> list[dict]:
    """Episode records with their trajectories: the ``records`` of ``ultra-lite evaluate --json
    FILE`` (``ultra_lite.records.EpisodeRecord``), or a JSON list or JSON Lines of such records.
    Records without poses (a job's ``test.json`` keeps none) are dropped; missing optional keys
    get defaults. ``strict`` (``ultra-lite view --episodes``): a file that is not JSON, a record
    that cannot be drawn, or a file without one record with poses is a ``ValueError`` naming the
    file."""
    path = Path(path)
    rows = _read_json_or_jsonl(path, strict)
    if len(rows) == 1 and isinstance(rows[0], dict) and "poses" not in rows[0]:
        for key in ("episodes", "records"):
            if isinstance(rows[0].get(key), list):
                rows = rows[0][key]
                break
    out = []
    for i, r in enumerate(rows):
        if not isinstance(r, dict) or not r.get("poses"):
            continue
        if strict:
            _check_record(path, i, r)
        r = dict(r)
        r.setdefault("scene", None)
        r.setdefault("target", None)
        r.setdefault("actions", [])
        r.setdefault("options", [-1] * len(r["actions"]))
        r.setdefault("success", False)
        out.append(r)
    if strict and not out:
        raise ValueError(f"{path}: no episode record with a trajectory (poses); the file `ultra-lite evaluate DIR "
                         "--json FILE` writes has them")
    return out


def as_tasks(rows: Iterable[Mapping]) -> list[dict]:
    """Generator tasks to draw from Algorithm 1's per-task records (``meta_train.jsonl``: see
    ``ultra_lite.records.TaskRecord``): each gets ``path`` (``[start, target]`` when the record
    has no path), ``start``/``target`` as poses and ``task_index`` (its ``task``, else its
    position). Rows with neither a path nor a start and a target are dropped."""
    tasks = []
    for n, row in enumerate(rows):
        if not isinstance(row, Mapping):
            continue
        t = dict(row)
        pth = [list(_pose(p)) for p in (t.get("path") or [])]
        start = t.get("start")
        target = t.get("target")
        if not pth and start is not None and target is not None and _is_pose(start) and _is_pose(target):
            pth = [list(_pose(start)), list(_pose(target))]
        if not pth:
            continue
        t["path"] = pth
        t["start"] = list(_pose(start)) if start is not None and _is_pose(start) else pth[0]
        t["target"] = list(_pose(target)) if target is not None and _is_pose(target) else pth[-1]
        t["task_index"] = int(t.get("task_index", t.get("task", n)))
        t.setdefault("scene", None)
        tasks.append(t)
    return tasks


def load_tasks(path: str | Path) -> list[dict]:
    """The generator's tasks of a run (:func:`as_tasks`): ``path`` is Algorithm 1's log
    (``meta_train.jsonl``) or a run directory holding one (``ultra_lite.records.read_tasks``)."""
    from ultra_lite.records import read_jsonl, read_tasks

    path = Path(path)
    return as_tasks(read_tasks(path) if path.is_dir() else read_jsonl(path))


_JOB_NAME = re.compile(r"^(?P<method>.+?)__seed(?P<seed>-?\d+)$")
_K_SUFFIX = re.compile(r"^(?P<base>.*?)[\s_\-(,]+K\s*=?\s*(?P<k>\d+)\)?$", re.IGNORECASE)


def split_k_suffix(method: str) -> tuple[str, int | None]:
    """``"ultra_k4"`` / ``"ULTRA (K=4)"`` -> ``("ultra", 4)`` / ``("ULTRA", 4)``; else ``(method, None)``."""
    m = _K_SUFFIX.match(method)
    if not m or not m.group("base"):
        return method, None
    return m.group("base"), int(m.group("k"))


def load_jobs(run_dir: str | Path) -> list[dict]:
    """The runner's per-job results ``RUN/jobs/*.json`` (or ``RUN`` itself if it holds them).

    ``method`` and ``seed`` default to the file name ``<method>__seed<k>.json``; ``K`` to
    ``config["K"]`` (or ``config["num_subpolicies"]``) when present. Unreadable files are skipped.
    """
    run_dir = Path(run_dir)
    jobs_dir = run_dir / "jobs" if (run_dir / "jobs").is_dir() else run_dir
    jobs = []
    for f in sorted(jobs_dir.glob("*.json")):
        try:
            d = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            continue
        if not isinstance(d, dict):
            continue
        m = _JOB_NAME.match(f.stem)
        d.setdefault("method", m.group("method") if m else f.stem)
        d.setdefault("seed", int(m.group("seed")) if m else 0)
        cfg = d.get("config") or {}
        if d.get("K") is None:
            for key in ("K", "num_subpolicies", "n_subpolicies"):
                if isinstance(cfg, dict) and cfg.get(key) is not None:
                    d["K"] = cfg[key]
                    break
        base, k_name = split_k_suffix(str(d["method"]))
        if d.get("K") is None and k_name is not None:
            d["K"] = k_name
        d["method_base"] = base
        d["_file"] = str(f)
        jobs.append(d)
    return jobs
