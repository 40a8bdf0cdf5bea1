"""The record schema: every file of a run directory and of a sweep's output, and their readers.

One job of the sweep (``ultra-lite train METHOD --out DIR``, or ``ultra-lite reproduce``'s
``OUT/runs/<method>__seed<k>/``) writes::

    DIR/config.json              {"fingerprint", "job": every setting of the job, "transfer": meta-testing's config}
    DIR/provenance.json          git commit, versions, machine, time
    DIR/fingerprint.txt          the code fingerprint its checkpoints were made with (in a sweep, then
                                 a hash of the job's profile, overrides and encoder)
    DIR/pretrain/meta_train.jsonl   Algorithm 1 (methods that pre-train with it): one TaskRecord a task,
                                 with pretrain/config.json, pretrain/checkpoints/ of its own
    DIR/pretrain.jsonl           the other pre-training loops' log lines (DIAYN, Curiosity, ...)
    DIR/checkpoints/pretrain_final.pt   θ after pre-training (methods that pre-train)
    DIR/transfer.jsonl           meta-testing: one TransferRecord per validation
    DIR/checkpoints/transfer_best.pt    the best validation policy (``algos.transfer.load_policy``)
    DIR/test.json                {"records": one TestRecord per fixed test episode, "result": JobResult}
    DIR/.lock                    while a process writes the run: its PID (``runs.acquire_lock``)

A sweep's output ``OUT`` (``ultra-lite reproduce``) holds ``OUT/jobs/<method>__seed<k>.json`` (each
job's JobResult with its method key, seed, profile, wall time and fingerprint),
``OUT/runs/<method>__seed<k>/`` (the run directories above), ``OUT/sweeps.jsonl``, the tables and
figures. ``ultra-lite evaluate DIR --json FILE`` writes an EvalFile, the one file with whole
trajectories (poses, actions and the sub-policy in control at each step).

The writers are ``runs.RunDir`` (config, provenance, logs, checkpoints), ``algos.ultra.meta_train``,
``algos.transfer.train_master`` and ``experiments.methods.run_method``; the readers below are what
``viz`` and the CLI read them with. This module imports nothing of ``ultra_lite``: every layer
may use it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TypedDict

# --------------------------------------------------------------------------- file names

CONFIG = "config.json"
PROVENANCE = "provenance.json"
FINGERPRINT = "fingerprint.txt"
LOCK = ".lock"
CHECKPOINTS = "checkpoints"
PRETRAIN_DIR = "pretrain"
"""Algorithm 1's own run directory inside a job's (its config, log and checkpoints)."""
META_TRAIN_LOG = "meta_train.jsonl"
"""Algorithm 1's per-task log (in ``DIR/pretrain/``, or at the top of a bare ``meta_train(cfg, out)`` directory)."""
PRETRAIN_LOG = "pretrain.jsonl"
TRANSFER_LOG = "transfer.jsonl"
TEST = "test.json"
PRETRAIN_FINAL = "pretrain_final"
"""Checkpoint name (``checkpoints/pretrain_final.pt``): θ after pre-training."""
TRANSFER_BEST = "transfer_best"
"""Checkpoint name (``checkpoints/transfer_best.pt``): the meta-testing policy with the best validation."""
JOBS = "jobs"
RUNS = "runs"
SWEEPS = "sweeps.jsonl"


# --------------------------------------------------------------------------- record types


class TaskRecord(TypedDict, total=False):
    """One line of ``meta_train.jsonl``: one task of Algorithm 1 (``algos.ultra.run_task``)."""

    task: int
    scene: str
    start: list  # s_0 as [x, y, heading, horizon]
    target: list  # s* (the generator's last pose)
    # and "generator/steps", "generator/distance", "learner/success_rate", "reward/*", "losses/*",
    # "theta/*", "master/option_share", "charts/*" (``algos.ultra``'s docstring lists them)


class TransferRecord(TypedDict, total=False):
    """One line of ``transfer.jsonl``: a validation of meta-testing (``algos.transfer.train_master``)."""

    period: int
    updates: int
    frames: int
    # and "train/success_rate", "train/episodes", "losses/*", "val/success_all", "val/spl_all",
    # "val/success_l5", "val/spl_l5", "val/n_all", "val/n_l5", "charts/fps"


class TestRecord(TypedDict, total=False):
    """One fixed test episode of ``test.json`` (``algos.transfer.evaluate`` with ``trace=False``)."""

    scene: str
    category: str
    target: str
    L: int  # shortest path length in actions
    steps: int
    success: bool
    spl: float
    reward: float


class EpisodeRecord(TestRecord, total=False):
    """An episode with its trajectory (``evaluate`` with ``trace=True``; ``evaluate --json``)."""

    poses: list  # one [x, y, heading, horizon] per step, the start included
    actions: list
    options: list  # options[t]: the sub-policy in control at step t (-1: none, a flat policy)


class EvalFile(TypedDict, total=False):
    """What ``ultra-lite evaluate --json FILE`` writes (``view --episodes FILE`` reads it)."""

    records: list  # EpisodeRecord, one per episode
    summary: dict  # the metrics of JobResult
    by_category: dict
    checkpoint: str
    split: str
    seed: int
    provenance: dict


class JobResult(TypedDict, total=False):
    """``test.json["result"]`` and, with the sweep's fields, ``OUT/jobs/<key>.json``."""

    method: str  # the paper's row label
    K: int | None
    metrics: dict  # success_all, spl_all, success_l5, spl_l5, n_all, n_l5 (percent)
    per_category: dict  # category -> the same figures
    curve: dict  # Figure 3: {"iterations", "reward", "frames"}
    config: dict  # = config.json["job"]
    pretrain: dict
    transfer: dict
    phase_wall_s: dict


# --------------------------------------------------------------------------- readers


def read_json(path: str | Path, rebuild: str = "") -> dict:
    """A JSON file's body; a clear ``ValueError`` naming the file when it is not JSON."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        hint = f"; {rebuild}" if rebuild else ""
        raise ValueError(f"{path}: not valid JSON ({e.msg}, line {e.lineno}){hint}") from None


def read_jsonl(path: str | Path) -> list[dict]:
    """The records of a JSON Lines log ([] when it does not exist). A torn last line (the writer
    was killed while appending it) is dropped; a bad line before the last is corruption, a
    ``ValueError`` naming the file and the line."""
    p = Path(path)
    if not p.exists():
        return []
    lines = [(n, line) for n, line in enumerate(p.read_text().splitlines(), 1) if line.strip()]
    out = []
    for i, (n, line) in enumerate(lines):
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as e:
            if i == len(lines) - 1:
                break  # torn by a kill mid-write
            raise ValueError(f"{p}, line {n}: not valid JSON ({e.msg}); the log is corrupt (only a torn "
                             "last line is dropped on resume). Use a new --out to start again") from None
    return out


def is_job_dir(path: str | Path) -> bool:
    """Whether ``path`` is one job's run directory (its ``config.json`` has a ``job`` entry)."""
    cfg = Path(path) / CONFIG
    if not cfg.is_file():
        return False
    try:
        return "job" in json.loads(cfg.read_text())
    except json.JSONDecodeError:
        return False


def is_sweep_dir(path: str | Path) -> bool:
    """Whether ``path`` is a sweep's output (it has ``jobs/`` or ``runs/``)."""
    return (Path(path) / JOBS).is_dir() or (Path(path) / RUNS).is_dir()


def job_config(run_dir: str | Path) -> dict:
    """``config.json["job"]`` of a job's run directory: every setting of the job (a
    ``ValueError`` naming the directory when it is not one)."""
    run_dir = Path(run_dir)
    cfg = run_dir / CONFIG
    if not cfg.is_file():
        raise ValueError(f"{run_dir}: not a run directory (no {CONFIG}; make one with "
                         "`ultra-lite train METHOD --out DIR`)")
    body = read_json(cfg)
    if not isinstance(body, dict) or "job" not in body:
        raise ValueError(f"{run_dir}: not a run directory of `ultra-lite train` or `reproduce` (its {CONFIG} "
                         f"has no job settings, only {sorted(body) if isinstance(body, dict) else body!r})")
    if not isinstance(body["job"], dict):
        raise ValueError(f"{cfg}: its \"job\" entry is {body['job']!r}, not a job's settings (an object); a "
                         "hand-edited file? Restore it, or run the job again into a new --out")
    return body["job"]


def meta_train_log_path(run_dir: str | Path) -> Path | None:
    """Algorithm 1's per-task log in ``run_dir``: ``pretrain/meta_train.jsonl`` of a job, or
    ``meta_train.jsonl`` of a bare ``meta_train(cfg, out)`` directory; None when neither exists."""
    for p in (Path(run_dir) / PRETRAIN_DIR / META_TRAIN_LOG, Path(run_dir) / META_TRAIN_LOG):
        if p.is_file():
            return p
    return None


def read_tasks(run_dir: str | Path) -> list[TaskRecord]:
    """The tasks Algorithm 1 ran in ``run_dir`` ([] when it has none: another method, or none yet)."""
    p = meta_train_log_path(run_dir)
    return read_jsonl(p) if p is not None else []


def read_transfer(run_dir: str | Path) -> list[TransferRecord]:
    """Meta-testing's validations in ``run_dir`` ([] when there are none)."""
    return read_jsonl(Path(run_dir) / TRANSFER_LOG)


def read_test(run_dir: str | Path) -> dict | None:
    """``test.json`` of a finished job: ``{"records": [TestRecord], "result": JobResult}``, or None
    when the job has not finished."""
    p = Path(run_dir) / TEST
    if not p.is_file():
        return None
    return read_json(p, rebuild="delete it and rerun the job (`ultra-lite train` with the same arguments)")


def checkpoint_path(run_dir: str | Path, name: str = TRANSFER_BEST) -> Path:
    return Path(run_dir) / CHECKPOINTS / f"{name}.pt"


def job_dirs(sweep_dir: str | Path) -> list[Path]:
    """The run directories of a sweep's jobs (``OUT/runs/*``), sorted by name."""
    runs = Path(sweep_dir) / RUNS
    return sorted(p for p in runs.iterdir() if p.is_dir()) if runs.is_dir() else []


def job_dir(sweep_dir: str | Path, method: str, seed: int = 0) -> Path:
    return Path(sweep_dir) / RUNS / f"{method}__seed{seed}"
