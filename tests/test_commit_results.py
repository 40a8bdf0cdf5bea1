"""scripts/commit_results.py keeps the figures and the checkpoints the notebooks read, nothing else."""

import importlib.util
import json
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("commit_results", ROOT / "scripts" / "commit_results.py")
commit_results = importlib.util.module_from_spec(spec)
spec.loader.exec_module(commit_results)


def _write(root: Path, files: dict[str, str]) -> None:
    """Create ``files`` (relative path -> text) under ``root``."""
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)


def test_keep_rules():
    keep = commit_results.keep
    assert keep(Path("jobs/ultra__seed0.json")) and keep(Path("table1.md"))
    assert keep(Path("runs/a3c__seed1/test.json")) and keep(Path("runs/ultra__seed2/pretrain/meta_train.jsonl"))
    assert keep(Path("runs/ultra__seed2/checkpoints/pretrain_final.pt"))
    assert keep(Path("runs/ultra__seed0/checkpoints/transfer_best.json"))
    assert not keep(Path("runs/ultra__seed1/checkpoints/transfer_best.pt"))
    assert keep(Path("runs/ultra_k4__seed0/checkpoints/pretrain_final.pt"))  # every ULTRA row's θ
    assert keep(Path("runs/ultra_first__seed3/checkpoints/pretrain_final.pt"))
    assert keep(Path("runs/a3c__seed2/checkpoints/transfer_best.pt"))  # A3C's θ for the skill report
    assert keep(Path("runs/ultra_finetune__seed3/checkpoints/transfer_best.pt"))  # the θ fine-tuning ends with
    assert not keep(Path("runs/ultra_first__seed3/checkpoints/transfer_best.pt"))
    assert not keep(Path("runs/a3c__seed2/checkpoints/transfer_000004.pt"))
    assert not keep(Path("runs/diayn__seed0/checkpoints/pretrain_final.pt"))
    assert not keep(Path("runs/ultra__seed0/checkpoints/transfer_000004.pt"))
    assert not keep(Path("runs/ultra__seed0/pretrain/checkpoints/meta_train_000038.pt"))
    assert keep(Path("runs/ultra__seed0/fingerprint.txt"))
    assert not keep(Path("stale/0123456789abcdef/jobs/ultra__seed0.json"))


def test_copy_lists_what_it_left_out(tmp_path):
    src, dst = tmp_path / "run", tmp_path / "committed"
    files = {"jobs/a3c__seed0.json": "{}", "runs/a3c__seed0/test.json": "{}",
             "runs/a3c__seed0/checkpoints/transfer_000300.pt": "x" * 10}
    _write(src, files)
    assert commit_results.main([str(src), str(dst)]) == 0
    assert json.loads((dst / "jobs/a3c__seed0.json").read_text()) == {}
    assert (dst / "runs/a3c__seed0/test.json").is_file()
    assert not (dst / "runs/a3c__seed0/checkpoints").exists()
    assert "runs/a3c__seed0/checkpoints/transfer_000300.pt\t10" in (dst / "LEFT_OUT.txt").read_text()
    assert commit_results.main([str(tmp_path / "nothing"), str(dst)]) == 1


def test_a_running_sweeps_unfinished_jobs_stay_behind(tmp_path):
    src, dst = tmp_path / "run", tmp_path / "committed"
    files = {"jobs/a3c__seed0.json": "{}", "runs/a3c__seed0/test.json": "{}", ".lock": "",
             "runs/a3c__seed1/transfer.jsonl": "{}", "runs/a3c__seed1/checkpoints/transfer_000200.pt": "x"}
    _write(src, files)
    assert commit_results.main([str(src), str(dst)]) == 0
    assert (dst / "runs/a3c__seed0/test.json").is_file() and not (dst / "runs/a3c__seed1").exists()
    assert not (dst / ".lock").exists()
    left = (dst / "LEFT_OUT.txt").read_text()
    assert "runs/a3c__seed1/transfer.jsonl\t2" in left and ".lock\t0" in left


def test_entries_left_out_of_an_earlier_commit_stay_listed(tmp_path):
    run1, run2, dst = tmp_path / "run1", tmp_path / "run2", tmp_path / "committed"
    first = {"jobs/a3c__seed0.json": "{}", "runs/a3c__seed0/checkpoints/transfer_000300.pt": "x" * 10}
    _write(run1, first)
    assert commit_results.main([str(run1), str(dst)]) == 0
    # a second sweep into a copy of the committed directory: the first one's checkpoint is not in it
    shutil.copytree(dst, run2)
    _write(run2, {"jobs/a3c__seed1.json": "{}", "runs/a3c__seed1/checkpoints/transfer_000300.pt": "y" * 3})
    assert commit_results.main([str(run2), str(dst)]) == 0
    left = (dst / "LEFT_OUT.txt").read_text().splitlines()
    assert "runs/a3c__seed0/checkpoints/transfer_000300.pt\t10" in left
    assert "runs/a3c__seed1/checkpoints/transfer_000300.pt\t3" in left
    assert len(left) == 3 and left[0].startswith("files of the run not committed")
