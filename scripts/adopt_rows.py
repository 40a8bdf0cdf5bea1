"""Put a committed rerun's rows into a committed results directory, keeping the rows they replace.

    python scripts/adopt_rows.py data/results/ref2m_next data/results/ref2m data/results/ref2m_1494046

Every job of ROWS (``jobs/KEY.json`` and ``runs/KEY/``) takes the place of the same job in TARGET;
the job it replaces, when TARGET has one, moves to SUPERSEDED (made if absent), so that what was
measured against the old rows can still be read beside them. The skill report's entries, the
``LEFT_OUT.txt`` lists and the sweeps' records (``sweeps.jsonl``) follow their jobs; TARGET's
tables, figures and ``summary.md`` are then rewritten from every job's file
(``experiments.report.write_outputs``), and SUPERSEDED gets none (its rows are a part of a table).
ROWS is left as it is: remove it with ``git rm`` once TARGET holds it. Each directory keeps its own
``notes.md``, to be written by hand: the script prints what moved where.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from commit_results import LEFT_OUT_HEAD  # noqa: E402

from ultra_lite.experiments.report import write_outputs  # noqa: E402
from ultra_lite.experiments.skills import SKILLS_JSON, load_skill_report, write_skill_report  # noqa: E402

LEFT_OUT = "LEFT_OUT.txt"


def job_keys(d: Path) -> list[str]:
    """The finished jobs of results directory ``d`` (``jobs/*.json``)."""
    if not (d / "jobs").is_dir():
        raise SystemExit(f"{d}: not a results directory (no jobs/)")
    return sorted(p.stem for p in (d / "jobs").glob("*.json"))


def _left_out(d: Path) -> list[str]:
    f = d / LEFT_OUT
    return [line for line in f.read_text().splitlines()[1:] if line] if f.is_file() else []


def _job_of(line: str) -> str | None:
    """The job a ``LEFT_OUT.txt`` line's path belongs to (``runs/KEY/...``), or None."""
    parts = Path(line.split("\t")[0]).parts
    return parts[1] if len(parts) > 1 and parts[0] == "runs" else None


def _write_left_out(d: Path, lines: list[str]) -> None:
    (d / LEFT_OUT).write_text(LEFT_OUT_HEAD + "\n" + "\n".join(sorted(set(lines))) + "\n")


def _move_job(src: Path, dst: Path, key: str, copy: bool) -> None:
    for rel in (Path("jobs") / f"{key}.json", Path("runs") / key):
        if not (src / rel).exists():
            continue
        if (dst / rel).is_dir():
            shutil.rmtree(dst / rel)
        elif (dst / rel).exists():
            (dst / rel).unlink()
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        if copy:
            (shutil.copytree if (src / rel).is_dir() else shutil.copy2)(src / rel, dst / rel)
        else:
            shutil.move(str(src / rel), str(dst / rel))


def _skill_report(d: Path) -> dict | None:
    return load_skill_report(d) if (d / SKILLS_JSON).is_file() else None


def _merge_skills(into: dict | None, frm: dict | None, keys: set, drop: set, where: tuple) -> dict | None:
    """Skill report ``into`` without the entries of ``drop``, with ``frm``'s entries of ``keys``
    (``where``: the two directories, for the error)."""
    if into is None and frm is None:
        return None
    base = into if into is not None else dict(frm, jobs=[])
    extra = [e for e in frm["jobs"] if e["job"] in keys] if frm is not None else []
    if extra and base["probe"] != frm["probe"]:
        raise SystemExit(f"{where[1]}: its skill report's probe differs from {where[0]}'s; measure again with "
                         f"`ultra-lite skills {where[0]}`")
    jobs = [e for e in base["jobs"] if e["job"] not in drop] + extra
    return dict(base, jobs=sorted(jobs, key=lambda e: e["job"]))


def _sweeps(d: Path) -> list[str]:
    f = d / "sweeps.jsonl"
    return [line for line in f.read_text().splitlines() if line.strip()] if f.is_file() else []


def adopt(rows: Path, target: Path, superseded: Path) -> dict:
    """Move TARGET's jobs that ROWS replaces into SUPERSEDED, copy ROWS' jobs in -> what moved."""
    new, old = job_keys(rows), set(job_keys(target))
    new_set = set(new)
    replaced = sorted(new_set & old)
    moved = set(replaced)
    # the skill reports first: they read the job lists as they stand, and refuse before anything moves
    reports = {d: _skill_report(d) for d in (rows, target, superseded)}
    kept_skills = (_merge_skills(reports[superseded], reports[target], moved, set(), (superseded, target))
                   if replaced else None)
    target_skills = _merge_skills(reports[target], reports[rows], new_set, new_set, (target, rows))
    left_target, left_rows, left_sup = _left_out(target), _left_out(rows), _left_out(superseded)
    sweeps_target = _sweeps(target)
    superseded.mkdir(parents=True, exist_ok=True)
    for key in replaced:
        _move_job(target, superseded, key, copy=False)
    for key in new:
        _move_job(rows, target, key, copy=True)
    _write_left_out(superseded, left_sup + [line for line in left_target if _job_of(line) in moved])
    _write_left_out(target, [line for line in left_target if _job_of(line) not in new_set]
                    + [line for line in left_rows if _job_of(line) in new_set])
    if kept_skills is not None:
        write_skill_report(superseded, kept_skills)
    if target_skills is not None:
        write_skill_report(target, target_skills)
    if replaced:
        (superseded / "sweeps.jsonl").write_text("".join(line + "\n" for line in _sweeps(superseded) + sweeps_target))
    rows_sweeps = [json.dumps(dict(json.loads(line), into=str(rows))) for line in _sweeps(rows)]
    (target / "sweeps.jsonl").write_text("".join(line + "\n" for line in sweeps_target + rows_sweeps))
    write_outputs(target)
    return {"copied": new, "replaced": replaced, "added": sorted(new_set - old)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rows", type=Path, help="the rerun's results directory (its jobs are copied)")
    ap.add_argument("target", type=Path, help="the results directory that takes them")
    ap.add_argument("superseded", type=Path, help="where TARGET's replaced jobs go")
    a = ap.parse_args(argv)
    out = adopt(a.rows, a.target, a.superseded)
    print(f"{a.rows} -> {a.target}: {len(out['copied'])} jobs ({len(out['added'])} new); "
          f"{len(out['replaced'])} replaced jobs moved to {a.superseded}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
