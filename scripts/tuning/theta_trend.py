"""Does ULTRA's θ learn? Run Algorithm 1 (or read a run's log) and print the θ diagnostics that
``algos.ultra`` logs per task, by fifths of the run, plus Eq. 3's terms and the learner's r.

    python scripts/tuning/theta_trend.py --out /tmp/run --tasks 120 --warmup 4 --joint 12
    python scripts/tuning/theta_trend.py --log runs/x/meta_train.jsonl      # an existing run
    python scripts/tuning/theta_trend.py --run runs/x --eval-tasks 20        # its last checkpoint

Printed per fifth: ‖θ̃ − θ‖/‖θ‖ (``reptile/relative_change``), the sub-policies' mean action
entropy on the probe frames (nats; ln 5 = 1.609 is uniform, the kit's target is at most
0.8 ln 5 = 1.288), their mean pairwise Jensen–Shannon divergence (bits; target >= 0.1), the
largest option share of the master's decisions, the generator's steps, the learner's r, and the
magnitudes of Eq. 3's step term |−λn| and diversity term η·ΣKL (with the raw KL sum). At the end:
the last task's entropies and option shares, and ‖θ_end − θ_0‖/‖θ_0‖ when the run was made here.
Settings not given come from the profile's Algorithm 1 config (``experiments.methods.job_configs``;
until 2026-12-16 ``runs.make_config``, whose quick profile had 150 tasks).

``--eval-tasks M`` then measures the meta-objective on M of the run's own tasks (evenly spaced
over the log): for θ at the start (θ_0) and at the end, a fresh master adapts with θ frozen for
the run's W + J updates on each task (the same seeds for both), and r is the success rate over
the episodes that finished; a θ that learned something transferable gives the fresh masters a
higher r.
"""

import argparse
import copy
import json
import sys

import numpy as np


def load(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def summarise(recs, out=sys.stdout):
    blocks = np.array_split(np.arange(len(recs)), min(5, len(recs)))

    def col(key, f=lambda v: v):
        return np.array([f(r[key]) if key in r else np.nan for r in recs], dtype=float)

    cols = {
        "rel_change": col("reptile/relative_change"),
        "entropy": col("theta/mean_entropy"),
        "jsd_bits": col("theta/pairwise_jsd"),
        "max_share": col("master/option_share", max),
        "gen_steps": col("generator/steps"),
        "r": col("learner/success_rate"),
        "|step_term|": np.abs(col("reward/step_term")),
        "div_term": col("reward/diversity_term"),
        "kl_sum": col("generator/kl"),
    }
    print(f"{len(recs)} tasks; by fifths:", file=out)
    print("  " + " ".join(f"{k:>11s}" for k in ["tasks"] + list(cols)), file=out)
    for b in blocks:
        vals = [f"{b[0]:>5d}-{b[-1]:<5d}"] + [f"{np.nanmean(v[b]):11.4f}" for v in cols.values()]
        print("  " + " ".join(vals), file=out)
    last = recs[-1]
    if "theta/entropy" in last:
        print("  last task: entropies " + " ".join(f"{e:.3f}" for e in last["theta/entropy"])
              + f" (mean {last['theta/mean_entropy']:.3f}, 0.8 ln 5 = {0.8 * np.log(5):.3f}); "
              f"pairwise JSD {last['theta/pairwise_jsd']:.3f} bits (both met by an untrained θ too)", file=out)
    if "master/option_share" in last:
        share = np.mean([r["master/option_share"] for r in recs[-max(1, len(recs) // 5):]], axis=0)
        print("  option share, last fifth: " + " ".join(f"{s:.2f}" for s in share), file=out)
    nz = [r for r in recs if r.get("generator/kl", 0) > 0]
    if nz:
        ratio = np.median([abs(r["reward/step_term"]) / r["generator/kl"] for r in nz if r["reward/step_term"]])
        print(f"  median |step term| / KL sum over tasks with KL > 0: {ratio:.3g} "
              "(the η that makes the diversity term the step term's size)", file=out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--log", help="summarise this meta_train.jsonl instead of running")
    ap.add_argument("--out", help="run directory (resumed if it exists)")
    ap.add_argument("--run", help="an existing run directory: summarise its log and evaluate its last checkpoint")
    ap.add_argument("--profile", default="quick")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tasks", type=int)
    ap.add_argument("--warmup", type=int)
    ap.add_argument("--joint", type=int)
    ap.add_argument("--shared-lr", type=float)
    ap.add_argument("--beta", type=float)
    ap.add_argument("--eta", type=float)
    ap.add_argument("--lam", type=float)
    ap.add_argument("--scenes", type=int, help="use every n-th meta-training scene only")
    ap.add_argument("--eval-tasks", type=int, default=0, help="compare θ_0 and θ_end on this many of the run's tasks")
    args = ap.parse_args(argv)
    if args.log:
        summarise(load(args.log))
        return 0
    from ultra_lite.algos.reptile import relative_change
    from ultra_lite.algos.ultra import MetaTrainConfig, init_meta_learner, meta_train, restore_meta_learner
    from ultra_lite.configs import config_from_dict
    from ultra_lite.experiments.methods import job_configs
    from ultra_lite.runs import RunDir
    from ultra_lite.world.splits import split_scenes

    if args.run:
        from ultra_lite.provenance import setup_torch

        setup_torch()
        run = RunDir(args.run)
        cfg = config_from_dict(MetaTrainConfig, json.loads((run.path / "config.json").read_text())["meta_train"])
        theta0 = copy.deepcopy(init_meta_learner(cfg).meta_theta)
        ms = init_meta_learner(cfg)
        restore_meta_learner(ms, run.latest("meta_train"))
        log = run.read_log("meta_train")[:ms.tasks_done]
        return report(args, ms, theta0, log, relative_change)
    if not args.out:
        ap.error("--out, --run or --log is required")

    cfg = job_configs("ultra", args.profile, seed=args.seed).pretrain
    for name, attr in (("tasks", "num_tasks"), ("warmup", "warmup_updates"), ("joint", "joint_updates"),
                       ("shared_lr", "shared_lr"), ("beta", "reptile_beta"), ("eta", "eta"), ("lam", "lam")):
        if getattr(args, name) is not None:
            setattr(cfg, attr, getattr(args, name))
    if args.scenes:
        cfg.scenes = split_scenes("meta_train")[::args.scenes]
    theta0 = copy.deepcopy(init_meta_learner(cfg).meta_theta)
    ms = meta_train(cfg, args.out, progress=False)
    return report(args, ms, theta0, RunDir(args.out).read_log("meta_train"), relative_change)


def report(args, ms, theta0, log, relative_change):
    summarise(log)
    print(f"  ‖θ_end − θ_0‖/‖θ_0‖ = {relative_change(theta0.parameters(), ms.meta_theta.parameters()):.3f}")
    if args.eval_tasks:
        picks = [log[i] for i in np.linspace(0, len(log) - 1, args.eval_tasks).round().astype(int)]
        for name, theta in (("θ_0", theta0), ("θ_end", ms.meta_theta)):
            rs = [adapt_master(ms, theta, rec, i) for i, rec in enumerate(picks)]
            print(f"  fresh master, θ frozen, {args.eval_tasks} of the run's tasks: {name} mean r {np.mean(rs):.3f} "
                  f"(per task {' '.join(f'{r:.2f}' for r in rs)})")
    return 0


def adapt_master(ms, theta, record, index):
    """r of a fresh master trained W + J updates on ``record``'s task with θ = ``theta`` frozen."""
    from ultra_lite.algos.a2c import Episodes, Runner, a2c_loss, apply_gradients, collect_rollout, make_adam
    from ultra_lite.envs.tasks import ImageGoalTask
    from ultra_lite.runs import seeded

    cfg, env, policy = ms.config, ms.env, ms.policy
    _, gen = seeded(cfg.seed, 99, index)
    env.set_task(ImageGoalTask(record["scene"], tuple(record["start"]), tuple(record["target"])))
    policy.reset_master(gen)
    policy.theta.load_state_dict(theta.state_dict())
    policy.train_shared = False
    opt = make_adam(policy.master_parameters(), lr=cfg.master_lr)
    runner, episodes = Runner.start(env, policy), Episodes()
    for _ in range(cfg.warmup_updates + cfg.joint_updates):
        rollout = collect_rollout(runner, policy, cfg.a2c.rollout_steps, gen)
        loss, _ = a2c_loss(rollout, cfg.a2c, policy.num_options)
        apply_gradients(loss, opt, policy.master_parameters(), cfg.a2c.max_grad_norm)
        episodes.extend(rollout.episodes)
    return episodes.success_rate()


if __name__ == "__main__":
    sys.exit(main())
