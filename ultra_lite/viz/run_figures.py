"""Every figure a real run directory's records allow: ``ultra-lite figures --run DIR`` and the
README pictures (``docs/img/make_images.py``).

``DIR`` is a sweep's output (``ultra-lite reproduce``: ``jobs/`` and ``runs/<method>__seed<k>/``)
or one job's run directory (``ultra-lite train``); the files are ``ultra_lite.records``'. Drawn:

==========================  =====================================================================
``learning_curves``         Figure 3: meta-testing reward on the fixed evaluation tasks, per method
                            (every job's result: ``jobs/*.json``, or the job's ``test.json``)
``k_sweep``                 Figure 5 (a sweep holding jobs at two or more K)
``meta_test``               the job's validations over meta-testing (``transfer.jsonl``):
                            validation Success and SPL, the training episodes' success rate
``test_by_category``        the job's test Success and SPL per room category (``test.json``)
``curriculum``              Figure 2: the tasks Algorithm 1's generator proposed, start to s*,
                            darker = later (``pretrain/meta_train.jsonl``)
``curriculum_trend``        generator steps, distance s0 -> s* and the learner's success rate r
                            over the tasks (the same log)
``subpolicy_grid``,         Figure 4: each sub-policy of the transferred policy
``action_distributions``    (``checkpoints/transfer_best.pt``) run alone for a few steps from the
                            same start in four scenes (``viz.rollouts.subpolicy_records``)
``topdown_trajectories``,   the transferred policy on validation episodes, each step coloured by
``episode_strip``           the sub-policy in control, and one episode's egocentric frames
==========================  =====================================================================

The sweep's figures come from its ULTRA job (``runs/ultra__seed0``, else the first job with
Algorithm 1's log). A figure whose records are not there is skipped with the reason.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ultra_lite import records as R
from ultra_lite.viz.common import _new_figure, save_figure
from ultra_lite.viz.loaders import as_tasks, load_jobs, split_k_suffix
from ultra_lite.viz.plots import _job_K, plot_k_sweep, plot_learning_curves
from ultra_lite.viz.scene_drawing import plot_curriculum, plot_episode_strip, plot_trajectories
from ultra_lite.viz.subpolicies import plot_action_distributions, plot_subpolicy_grid

FIG4_SCENES = ("kitchen_01", "living_room_03", "bedroom_00", "bathroom_03")
"""The scenes the sub-policies are run in for Figure 4 (one of each category)."""

README_FIGURES = ("learning_curves", "k_sweep", "curriculum", "subpolicy_grid", "action_distributions",
                  "topdown_trajectories", "episode_strip")
"""The pictures the README shows (``docs/img/make_images.py``)."""

ALL_FIGURES = README_FIGURES + ("meta_test", "test_by_category", "curriculum_trend")


# --------------------------------------------------------------------------- plots of one job's records


def plot_meta_test(history: Sequence[Mapping]) -> Figure:
    """Meta-testing's validations (``transfer.jsonl``): validation Success and SPL (all episodes
    and L >= 5) and the training episodes' success rate, against meta-testing frames."""
    if not history:
        raise ValueError("plot_meta_test: no validation records")
    frames = np.cumsum([h.get("frames", 0) for h in history])
    fig = _new_figure(6.4, 3.8)
    ax = fig.add_subplot()
    for key, label, style in (("val/success_all", "validation Success", "-"), ("val/spl_all", "validation SPL", "-"),
                              ("val/success_l5", "Success, L >= 5", "--"), ("val/spl_l5", "SPL, L >= 5", "--")):
        if all(key in h for h in history):
            ax.plot(frames, [h[key] for h in history], style, marker="o", ms=3, label=label, gid="curve")
    if all("train/success_rate" in h for h in history):
        ax.plot(frames, [100 * h["train/success_rate"] for h in history], ":", color="grey",
                label="training episodes' success rate", gid="curve")
    ax.set_xlabel("meta-testing frames", fontsize=9)
    ax.set_ylabel("percent", fontsize=9)
    ax.set_title("Meta-testing: validations (the best one's policy is kept)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=8)
    ax.legend(fontsize=8, loc="best")
    return fig


def plot_test_by_category(result: Mapping) -> Figure:
    """A job's test Success and SPL per room category (``test.json["result"]["per_category"]``)."""
    cats = result.get("per_category") or {}
    if not cats:
        raise ValueError("plot_test_by_category: the result has no per-category figures")
    names = sorted(cats)
    x = np.arange(len(names))
    fig = _new_figure(6.4, 3.6)
    ax = fig.add_subplot()
    for i, (key, label) in enumerate((("success_all", "Success"), ("spl_all", "SPL"))):
        ax.bar(x + (i - 0.5) * 0.38, [cats[c][key] for c in names], 0.38, label=label, gid="bar")
    ax.set_xticks(x, [f"{c}\n(n={cats[c]['n_all']})" for c in names], fontsize=8)
    top = max(cats[c][k] for c in names for k in ("success_all", "spl_all"))
    ax.set_ylim(0, max(5.0, 1.15 * top))
    ax.set_ylabel("percent", fontsize=9)
    m = result.get("metrics") or {}
    total = f": all {m['success_all']:.1f} / {m['spl_all']:.1f}" if "success_all" in m else ""
    ax.set_title(f"{result.get('method', '?')} on the test episodes by category{total}", fontsize=10)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    return fig


def plot_curriculum_trend(log: Sequence[Mapping], chunks: int = 10) -> Figure:
    """Algorithm 1's curriculum over its tasks (``meta_train.jsonl``): the generator's steps, the
    distance s0 -> s* and the learner's success rate r, each task and a mean over ``chunks``."""
    keys = (("generator/steps", "generator steps"), ("generator/distance", "distance s0 -> s* (actions)"),
            ("learner/success_rate", "learner success rate r"))
    if not log or not all(k in log[0] for k, _ in keys):
        raise ValueError("plot_curriculum_trend: no Algorithm 1 task records")
    t = np.array([r.get("task", i) for i, r in enumerate(log)])
    fig = _new_figure(12.0, 3.4)
    for c, (key, label) in enumerate(keys):
        ax = fig.add_subplot(1, 3, c + 1)
        y = np.array([float(r[key]) for r in log])
        ax.plot(t, y, ".", ms=3, alpha=0.5, color="grey")
        parts = np.array_split(np.arange(len(y)), min(chunks, len(y)))
        ax.plot([t[p].mean() for p in parts], [y[p].mean() for p in parts], "-o", ms=3, gid="curve")
        ax.set_xlabel("task", fontsize=9)
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=8)
    return fig


# --------------------------------------------------------------------------- the run directory


def _job_of_result(run_dir: Path, result: Mapping) -> dict:
    """A job's ``test.json`` result as the sweep's job dict (``viz.loaders.load_jobs``)."""
    cfg = result.get("config") or {}
    job = {**result, "seed": cfg.get("seed", 0), "method_base": split_k_suffix(str(result.get("method")))[0],
           "_file": str(run_dir / R.TEST)}
    return job


def main_job(run_dir: Path) -> Path | None:
    """The job whose records the per-job figures are drawn from: ``run_dir`` itself when it is a
    job's directory, else the sweep's ``runs/ultra__seed0`` or its first job with Algorithm 1's log."""
    if R.is_job_dir(run_dir) or (R.meta_train_log_path(run_dir) is not None and not R.is_sweep_dir(run_dir)):
        return run_dir
    ultra = R.job_dir(run_dir, "ultra", 0)
    if ultra.is_dir():
        return ultra
    dirs = R.job_dirs(run_dir)
    return next((d for d in dirs if R.meta_train_log_path(d) is not None), dirs[0] if dirs else None)


def _policy(job: Path):
    from ultra_lite.algos.transfer import load_policy

    ckpt = R.checkpoint_path(job, R.TRANSFER_BEST)
    if not ckpt.is_file():
        raise FileNotFoundError(f"no {ckpt.relative_to(job.parent)}")
    return load_policy(ckpt)[0]


def make_figures(run_dir, out_dir, *, only: Sequence[str] | None = None, max_scenes: int = 3,
                 subpolicy_steps: int = 16, val_episodes: int = 40, tag: str = "",
                 verbose: bool = True, curve_methods: Sequence[str] | None = None) -> dict[str, Path]:
    """Write a PNG of every figure (module docstring) that ``run_dir``'s records allow, or of
    those named in ``only``, into ``out_dir``; return ``{name: path}``. ``tag`` is appended to
    the titles; ``val_episodes`` validation episodes are run for the trajectory maps;
    ``curve_methods`` picks and orders the learning curves' methods (default: every method with a
    curve). Skipped figures are printed with their reason (``verbose``)."""
    run_dir, out_dir = Path(run_dir), Path(out_dir)
    wanted = tuple(only) if only is not None else ALL_FIGURES
    unknown = sorted(set(wanted) - set(ALL_FIGURES))
    if unknown:
        raise ValueError(f"only={unknown}: not figures of a run; valid: {', '.join(ALL_FIGURES)}")
    written: dict[str, Path] = {}

    def say(msg: str) -> None:
        if verbose:
            print(msg)

    def attempt(name: str, fn: Callable[[], Figure], title: str | None = None, tagged: bool = True,
                title_size: float = 11) -> None:
        if name not in wanted:
            return
        try:
            fig = fn()
        except (ValueError, FileNotFoundError, KeyError) as e:  # this figure's records are not there
            say(f"skipped {name}: {e}")
            return
        end = tag if tagged else ""
        if title is not None or (end and fig.get_suptitle()):
            fig.suptitle((title or fig.get_suptitle()) + end, fontsize=10 if title is None else title_size)
        elif end:
            ax = fig.axes[0]
            ax.set_title(ax.get_title() + end, fontsize=ax.title.get_fontsize())
        written[name] = save_figure(fig, out_dir / f"{name}.png", close=True)
        say(f"wrote {written[name]}")

    job = main_job(run_dir)
    test = R.read_test(job) if job is not None else None
    if R.is_sweep_dir(run_dir):
        jobs = load_jobs(run_dir)
        attempt("learning_curves", lambda: plot_learning_curves(jobs, methods=curve_methods))
        if any(_job_K(j) not in (None, 7) for j in jobs):
            attempt("k_sweep", lambda: plot_k_sweep(jobs), "Number of sub-policies K (mean ± 95% CI across seeds)")
        elif "k_sweep" in wanted:
            say("skipped k_sweep: no job at K other than 7")
    elif test is not None:
        attempt("learning_curves", lambda: plot_learning_curves([_job_of_result(job, test["result"])]))
    if job is None:
        say(f"skipped the per-job figures: {run_dir} holds no job")
        return written
    attempt("meta_test", lambda: plot_meta_test(R.read_transfer(job)))
    if test is not None:
        attempt("test_by_category", lambda: plot_test_by_category(test["result"]))
    else:
        say(f"skipped test_by_category: no {job / R.TEST}")
    method = R.job_config(job)["method"]["name"] if R.is_job_dir(job) else "ULTRA"
    log = R.read_tasks(job)
    attempt("curriculum", lambda: plot_curriculum(as_tasks(log), same_start=False, max_scenes=max_scenes),
            f"Tasks proposed by {method}'s generator (start to s*), darker = later")
    attempt("curriculum_trend", lambda: plot_curriculum_trend(log))
    if not set(wanted) & {"subpolicy_grid", "action_distributions", "topdown_trajectories", "episode_strip"}:
        return written
    try:
        policy = _policy(job)
    except FileNotFoundError as e:
        say(f"skipped the sub-policy and trajectory figures: {e}")
        return written
    if hasattr(policy, "theta") and "subpolicies" in policy.theta:
        from ultra_lite.viz.rollouts import subpolicy_records

        sub = subpolicy_records(policy, FIG4_SCENES, steps=subpolicy_steps)
        attempt("subpolicy_grid", lambda: plot_subpolicy_grid(sub),
                f"{method}'s sub-policies, each run alone for {subpolicy_steps} steps from the same start")
        attempt("action_distributions", lambda: plot_action_distributions(sub), tagged=False)
    else:
        say("skipped subpolicy_grid, action_distributions: the policy has no sub-policies")
    if set(wanted) & {"topdown_trajectories", "episode_strip"}:
        _trajectory_figures(policy, val_episodes, attempt, method)
    return written


def _trajectory_figures(policy, val_episodes: int, attempt, method: str) -> None:
    from ultra_lite.algos.transfer import evaluate
    from ultra_lite.render.camera import Camera
    from ultra_lite.world.scene import load_scene

    res = evaluate(policy, "val", limit=val_episodes, seed=0)
    by_scene: dict[str, list] = {}
    for r in res["records"]:
        by_scene.setdefault(r["scene"], []).append(r)
    scene_id, recs = max(by_scene.items(), key=lambda kv: (sum(r["success"] for r in kv[1]), len(kv[1])))
    scene = load_scene(scene_id)

    def trajectories():
        fig = plot_trajectories(scene, recs[:3])
        fig.axes[0].set_title(fig.axes[0].get_title() + f"\n{method}'s transferred policy on validation episodes", fontsize=9)
        return fig

    def strip():
        rec = dict(max(recs, key=lambda r: len(r["poses"])))
        cam = Camera(scene, 96, 96)
        rec["frames"] = [cam.render(tuple(p)) for p in rec["poses"]]
        return plot_episode_strip(scene, rec, n_frames=8)

    attempt("topdown_trajectories", trajectories)
    attempt("episode_strip", strip, "Egocentric frames along one episode (numbers match the map)", title_size=10)
