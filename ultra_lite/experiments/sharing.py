"""One pre-training, two meta-testing budgets: ``ultra-lite reproduce ... --pretrained-from SRC``.

A job's pre-training is its run directory's ``checkpoints/pretrain_final.pt`` (θ) and sidecar
(``experiments.methods.pretrain_phase``): a job finds it there and skips phase 1 when the sidecar's
``config_hash`` is its own pre-training config's. Two profiles whose pre-training configs are equal
(``low`` and ``ref2m``, ``experiments.profiles``) can therefore share it: :func:`share_pretraining`
copies, for every job of a sweep that pre-trains, the same job's finished pre-training from the
sweep ``SRC`` (``SRC/runs/<method>__seed<k>/``) into the new sweep's run directory before it runs,
with Algorithm 1's logs (``pretrain/*.jsonl``, what the curriculum findings read). The new job then
meta-tests the very θ that ``SRC``'s job meta-tested, and its result's ``pretrain`` summary names
the directory it came from (``shared_from``) and keeps the original pre-training's ``wall_s``.

Nothing is copied unless every job can be: each needs ``SRC``'s finished pre-training of the same
method and seed, made by this code (the run directory's ``fingerprint.txt``: a θ of other code would
mix two versions in one table) and with this job's pre-training config (the sidecar's
``config_hash``). The committed results keep θ only for ULTRA's jobs (``scripts/commit_results.py``),
so sharing the other rows' pre-training needs the sweep's own output directory. A job whose run
directory already exists in the new sweep is left as it is (it resumes as usual).
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Sequence
from pathlib import Path

from ultra_lite.experiments.runner import FINGERPRINT_FILE, Job, stamp_of
from ultra_lite.provenance import atomic_write_json, atomic_write_text

PRETRAIN_FINAL = "pretrain_final"
"""The checkpoint (``checkpoints/<name>.pt`` and ``.json``) that holds a job's pre-trained θ."""


def _plan(src: Path, dst: Path, job: Job, fingerprint: str) -> tuple[Path, Path] | str | None:
    """``(source run dir, destination run dir)`` to copy; None when there is nothing to share (the
    method does not pre-train, or the destination exists); an error message when it cannot be shared."""
    from ultra_lite.experiments.methods import job_profile, pretrain_config
    from ultra_lite.experiments.profiles import get_profile
    from ultra_lite.experiments.registry import get_method
    from ultra_lite.runs import config_hash

    spec = get_method(job.method)
    cfg = pretrain_config(spec, job_profile(spec, get_profile(job.profile)), job.seed, dict(job.overrides) or None)
    if cfg is None:
        return None
    to = dst / "runs" / job.key
    if to.exists() and any(p.name != ".lock" for p in to.iterdir()):
        return None  # the new sweep's own directory: resumed as it is
    run = src / "runs" / job.key
    side = run / "checkpoints" / f"{PRETRAIN_FINAL}.json"
    if not side.is_file() or not side.with_suffix(".pt").is_file():
        return f"{job.key}: {side.with_suffix('.pt')} (and its sidecar) is not there: no finished pre-training to share"
    stamp = run / FINGERPRINT_FILE
    made_by = stamp.read_text().strip() if stamp.is_file() and not stamp.is_symlink() else None
    code = made_by.split()[0] if made_by else None  # the stamp: the code's fingerprint, then the job's identity
    if code != fingerprint:
        return f"{job.key}: {run} was made by other code (fingerprint {code!r}, this code's {fingerprint!r})"
    try:
        recorded = json.loads(side.read_text()).get("config_hash")
    except json.JSONDecodeError as e:
        return f"{job.key}: {side} is not valid JSON ({e.msg})"
    if recorded != config_hash(cfg):
        return (f"{job.key}: {side} has config_hash {recorded!r}, this job's pre-training config {config_hash(cfg)!r} "
                f"(profile {job.profile!r} does not pre-train as that run did)")
    return run, to


def share_pretraining(src: Path, dst: Path, jobs: Sequence[Job], fingerprint: str) -> list[str]:
    """Copy each job's finished pre-training from the sweep directory ``src`` into the sweep
    directory ``dst`` (module docstring); returns the job keys copied. Raises ``ValueError``,
    naming every job that cannot be shared and why, before anything is copied."""
    src, dst = Path(src), Path(dst)
    if not (src / "runs").is_dir():
        raise ValueError(f"--pretrained-from {str(src)!r}: not a reproduce output directory (no runs/)")
    if src.resolve() == dst.resolve():
        raise ValueError(f"--pretrained-from {str(src)!r}: the sweep's own output directory")
    plans = {job.key: _plan(src, dst, job, fingerprint) for job in jobs}
    errors = [p for p in plans.values() if isinstance(p, str)]
    if errors:
        raise ValueError("cannot share pre-training from " + str(src) + ": " + "; ".join(errors))
    copied = []
    for key, plan in plans.items():
        if plan is None:
            continue
        run, to = plan
        (to / "checkpoints").mkdir(parents=True, exist_ok=True)
        # stamped as this sweep's job (its own profile in the identity), so that the job resumes here
        atomic_write_text(to / FINGERPRINT_FILE, stamp_of(next(j for j in jobs if j.key == key), fingerprint) + "\n")
        shutil.copy2(run / "checkpoints" / f"{PRETRAIN_FINAL}.pt", to / "checkpoints" / f"{PRETRAIN_FINAL}.pt")
        meta = json.loads((run / "checkpoints" / f"{PRETRAIN_FINAL}.json").read_text())
        meta.setdefault("summary", {})["shared_from"] = str(run)
        atomic_write_json(to / "checkpoints" / f"{PRETRAIN_FINAL}.json", meta)  # the sidecar last, as saved
        if (run / "pretrain").is_dir():  # Algorithm 1's logs and config (its checkpoints stay behind)
            (to / "pretrain").mkdir(exist_ok=True)
            for f in (run / "pretrain").iterdir():
                if f.is_file() and f.suffix in (".jsonl", ".json"):
                    shutil.copy2(f, to / "pretrain" / f.name)
        copied.append(key)
    return copied
