"""The record schema (``ultra_lite.records``) and ``ultra-lite figures --run`` / ``view --run`` on
a real smoke run (conftest.smoke_sweep), not on made-up files."""

import json

from ultra_lite import records as R
from ultra_lite.cli import main
from ultra_lite.viz import run_figures
from ultra_lite.viz.loaders import load_tasks
from ultra_lite.viz.scene_drawing import plot_curriculum
from ultra_lite.viz.subpolicies import plot_subpolicy_grid


def test_records_name_and_read_every_file_of_a_real_job(smoke_sweep):
    job = smoke_sweep / "runs" / "ultra__seed0"
    assert R.is_sweep_dir(smoke_sweep) and not R.is_job_dir(smoke_sweep)
    assert R.is_job_dir(job) and R.job_dirs(smoke_sweep) == [job] and R.job_dir(smoke_sweep, "ultra") == job
    assert {p.name for p in job.iterdir()} == {R.CONFIG, R.PROVENANCE, R.FINGERPRINT, R.TRANSFER_LOG, R.TEST,
                                               R.CHECKPOINTS, R.PRETRAIN_DIR}
    log = (job / R.PRETRAIN_DIR / R.META_TRAIN_LOG).read_text().splitlines()
    tasks = R.read_tasks(job)
    assert tasks == [json.loads(line) for line in log] and [t["task"] for t in tasks] == list(range(len(tasks)))
    assert {"scene", "start", "target", "generator/steps", "learner/success_rate"} <= set(tasks[0])
    val = R.read_transfer(job)
    assert val and all(set(R.TransferRecord.__annotations__) | {"val/spl_all"} <= set(h) for h in val)
    test = R.read_test(job)
    assert set(test["records"][0]) == set(R.TestRecord.__annotations__)
    assert set(R.JobResult.__annotations__) == set(test["result"])
    assert R.job_config(job) == json.loads((job / R.CONFIG).read_text())["job"] == test["result"]["config"]
    assert R.checkpoint_path(job).is_file() and R.checkpoint_path(job, R.PRETRAIN_FINAL).is_file()
    swept = json.loads((smoke_sweep / R.JOBS / "ultra__seed0.json").read_text())
    assert swept["metrics"] == test["result"]["metrics"]


def test_each_figure_draws_the_jobs_records(by_gid, smoke_sweep):
    job = smoke_sweep / "runs" / "ultra__seed0"
    val = R.read_transfer(job)
    fig = run_figures.plot_meta_test(val)
    curves = by_gid(fig.axes[0], "curve")
    assert len(curves) == 5 and all(len(c.get_xdata()) == len(val) for c in curves)
    assert list(curves[0].get_ydata()) == [h["val/success_all"] for h in val]
    result = R.read_test(job)["result"]
    fig = run_figures.plot_test_by_category(result)
    heights = [b.get_height() for b in by_gid(fig.axes[0], "bar")]
    cats = sorted(result["per_category"])
    assert heights == [result["per_category"][c][k] for k in ("success_all", "spl_all") for c in cats]
    tasks = load_tasks(job)
    assert len(tasks) == len(R.read_tasks(job)) and tasks[0]["path"] == [tasks[0]["start"], tasks[0]["target"]]
    fig = plot_curriculum(tasks, same_start=False)
    assert sum(len(by_gid(ax, "task")) for ax in fig.axes) == len(tasks)
    fig = run_figures.plot_curriculum_trend(R.read_tasks(job))
    assert [len(by_gid(ax, "curve")) for ax in fig.axes] == [1, 1, 1]


def test_figures_of_a_real_sweep_and_of_one_job(smoke_sweep, tmp_path, capsys):
    per_job = set(run_figures.ALL_FIGURES) - {"k_sweep"}  # one K only
    for run, out in ((smoke_sweep, tmp_path / "sweep"), (smoke_sweep / "runs" / "ultra__seed0", tmp_path / "job")):
        assert main(["figures", "--run", str(run), "--out", str(out), "--val-episodes", "4"]) == 0
        assert {p.stem for p in out.glob("*.png")} == per_job, run
    printed = capsys.readouterr().out
    assert "skipped k_sweep: no job at K other than 7" in printed
    (tmp_path / "empty").mkdir()
    assert main(["figures", "--run", str(tmp_path / "empty"), "--out", str(tmp_path / "o2")]) == 1


def test_sub_policy_pictures_of_the_transferred_policy(by_gid, smoke_sweep):
    from ultra_lite.algos.transfer import load_policy
    from ultra_lite.viz.rollouts import subpolicy_records

    policy, _ = load_policy(R.checkpoint_path(smoke_sweep / "runs" / "ultra__seed0"))
    sub = subpolicy_records(policy, run_figures.FIG4_SCENES[:2], steps=4)
    K = policy.theta["subpolicies"].num_options
    assert sorted(sub) == sorted((k, s) for k in range(K) for s in run_figures.FIG4_SCENES[:2])
    assert all(r["options"] == [k] * 4 and len(r["poses"]) == 5 for (k, _), r in sub.items())
    fig = plot_subpolicy_grid(sub)
    assert sum(len(by_gid(ax, "trajectory")) > 0 for ax in fig.axes) == K * 2  # a panel per (k, scene)


def test_view_run_shows_the_jobs_generator_tasks(smoke_sweep, monkeypatch, capsys):
    from ultra_lite.viz import viewer

    seen = {}

    class Handle:
        url = "http://127.0.0.1:1"

        def stop(self):
            seen["stopped"] = True

    def fake_show(scene, records=None, tasks=None, **kw):
        seen.update(scene=scene.id, records=records, tasks=tasks)
        return Handle()

    def interrupt(_):
        raise KeyboardInterrupt

    monkeypatch.setattr(viewer, "show", fake_show)
    monkeypatch.setattr("time.sleep", interrupt)
    for run in (smoke_sweep, smoke_sweep / "runs" / "ultra__seed0"):
        assert main(["view", "--run", str(run)]) == 0
        tasks = R.read_tasks(smoke_sweep / "runs" / "ultra__seed0")
        assert seen["scene"] == tasks[0]["scene"] and seen["stopped"]
        assert [t["task"] for t in seen["tasks"]] == [t["task"] for t in tasks]
    assert "generator tasks" in capsys.readouterr().out
