"""``data/results/ref2m_next``: the reference results' ULTRA rows again, with the settings the next
reference adopts (``scripts/rerun_ultra_rows.sh``), a rerun committed as its jobs finish. Every
finished job is its row in ``data/results/ref2m`` but for those settings; the script runs every
row whose pre-training is Algorithm 1's, and the rows it has finished sit where their notes say."""

from __future__ import annotations

import re
from dataclasses import asdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NEXT = ROOT / "data" / "results" / "ref2m_next"
SCRIPT = ROOT / "scripts" / "rerun_ultra_rows.sh"
OVERRIDES = {"ultra.master_lr": 0.01, "ultra.generator_turn_at_start": True, "ultra.generator_turn_share": 0.25}


def _script_sweeps() -> list[list[str]]:
    """The ``reproduce`` lines of the script, each as its arguments."""
    return [line.split()[1:] for line in SCRIPT.read_text().splitlines() if line.startswith("run ")]


def test_the_script_reruns_every_row_that_pretrains_with_algorithm_1_and_no_other():
    from ultra_lite.experiments.registry import METHODS, TABLES

    rows = set()
    for args in _script_sweeps():
        if "--profile" in args and args[args.index("--profile") + 1] != "ref2m":
            continue  # the low-budget meta-testing of θs the ref2m sweeps made
        rows |= set(args[args.index("--methods") + 1].split(",")) if "--methods" in args else set(TABLES[args[0]])
    tabled = {k for keys in TABLES.values() for k in keys}  # ultra_k7 is in none: K = 7 is the row "ULTRA"
    algorithm_1 = {k for k, s in METHODS.items() if s.pretrain == "ultra" and not s.settings and k in tabled}
    assert rows == algorithm_1  # "as first written" fixes its own settings: it stays as ref2m holds it
    text = SCRIPT.read_text()
    assert all(f"--set {k}={str(v).lower()}" in text for k, v in OVERRIDES.items())


def test_every_finished_job_is_its_reference_row_but_for_the_adopted_settings():
    from ultra_lite.algos.ultra import MetaTrainConfig
    from ultra_lite.experiments.runner import load_results

    commit = re.search(r"^COMMIT=(\w+)$", SCRIPT.read_text(), re.M).group(1)
    ref = {(r["method_key"], r["seed"]): r for r in load_results(ROOT / "data" / "results" / "ref2m")}
    rows = load_results(NEXT)
    assert {r["method_key"] for r in rows} >= {"ultra", "ultra_finetune", "ultra_no_adv", "ultra_no_hier"}
    defaults = asdict(MetaTrainConfig())
    for r in rows:
        key = (r["method_key"], r["seed"])
        assert r["identity"]["overrides"] == OVERRIDES and r["profile"] == "ref2m", key
        assert r["provenance"]["git_commit"].startswith(commit), key
        assert r["config"]["transfer"] == ref[key]["config"]["transfer"], key
        recorded, before = r["config"]["pretrain"]["settings"], ref[key]["config"]["pretrain"]["settings"]
        # fields added since the reference results count at their defaults there
        assert {k for k in recorded if recorded[k] != before.get(k, defaults.get(k))} == {k.split(".")[1] for k in OVERRIDES}, key


def test_its_ultra_row_is_the_tried_settings_jobs_and_its_notes_name_every_finished_row():
    from ultra_lite.experiments.registry import METHODS
    from ultra_lite.experiments.runner import load_results

    tried = {r["seed"]: r["metrics"] for r in load_results(ROOT / "data" / "results" / "ref2m_mlr_turn25")}
    mine = {r["seed"]: r["metrics"] for r in load_results(NEXT) if r["method_key"] == "ultra"}
    assert mine == tried  # the same jobs, reused by the runner, not run again
    notes = (NEXT / "notes.md").read_text()
    for key in {r["method_key"] for r in load_results(NEXT)}:
        assert f'"{METHODS[key].name}"' in notes, key


@pytest.mark.parametrize("name", ["ultra_no_adv", "ultra_no_hier", "ultra_finetune"])
def test_the_notes_give_each_rows_mean_as_the_jobs_hold_it(name):
    from ultra_lite.experiments.runner import load_results
    from ultra_lite.stats import mean_ci

    done = [r["metrics"]["success_all"] for r in load_results(NEXT) if r["method_key"] == name]
    if len(done) < 5:
        pytest.skip(f"{name}: {len(done)} of 5 seeds finished in the committed rerun")
    m, h = mean_ci(done)
    assert f"{m:.2f} ± {h:.2f}" in (NEXT / "notes.md").read_text()


def test_its_low_budget_row_meta_tests_the_rerun_theta_and_its_notes_give_the_mean():
    """``data/results/ref2m_next_low``: ULTRA at profile ``low``, each seed's pre-training the one
    of ``ref2m_next``'s job of that seed (copied, not run again), the same overrides."""
    from ultra_lite.experiments.runner import load_results
    from ultra_lite.stats import mean_ci

    low_dir = NEXT.parent / "ref2m_next_low"
    low = load_results(low_dir)
    pretrained = {r["seed"]: r["pretrain"] for r in load_results(NEXT) if r["method_key"] == "ultra"}
    assert sorted(r["seed"] for r in low) == sorted(pretrained) and {r["method_key"] for r in low} == {"ultra"}
    for r in low:
        assert r["profile"] == "low" and r["identity"]["overrides"] == OVERRIDES, r["seed"]
        summary = dict(r["pretrain"])
        assert summary.pop("shared_from") == f"runs/ref2m_next/runs/ultra__seed{r['seed']}"
        assert summary == {k: v for k, v in pretrained[r["seed"]].items() if k != "shared_from"}, r["seed"]
    m, h = mean_ci([r["metrics"]["success_all"] for r in low])
    assert f"{m:.2f} ± {h:.2f}" in (low_dir / "notes.md").read_text()
