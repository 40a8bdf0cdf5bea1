"""Would batching the learner's backward pass make joint-mode training faster? (commit 474dd6d)

``ultra-lite bench train``'s joint mode (everything trained) missed its 3k frames/s target at
B = 16, T = 20 (since commit 2e36add training uses B = 32, T = 10; this script keeps the
set-up it was measured on). The learner keeps the graph of every step of a rollout (T = 20 steps of
B = 16 envs) and runs one backward pass through twenty small graphs. This script times two alternatives on the bench's
set-up (four training scenes, caches filled, one thread), learner only (replayed observations):

* ``encoder``: the conv encoder alone, 20 batches of 16 with graph + one backward, against the
  same 20 forward passes without graph + one forward/backward over all 320 frames (what any
  batched backward must pay: acting needs each step's features before the next step);
* ``update``: one whole A2C update as the kit does it (``collect_rollout`` with graph), against
  a rollout collected without graph and re-evaluated in one batch (encoder and heads over T·B,
  the master's LSTM step by step) before the same loss and backward.

    OMP_NUM_THREADS=1 python scripts/tuning/batched_backward.py [--reps 15]

Prints the minimum and median time of each variant (ms). Needs an idle machine.
"""

import argparse
import time

import numpy as np
import torch

from ultra_lite.agents.core import bernoulli_logp_entropy, categorical_logp_entropy, images_to_tensor
from ultra_lite.algos import bench
from ultra_lite.algos.a2c import A2CConfig, Episodes, Rollout, Runner, a2c_loss, collect_rollout


def timed(fn, reps: int) -> str:
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    ts.sort()
    return f"min {1e3 * ts[0]:6.1f} ms, median {1e3 * ts[len(ts) // 2]:6.1f} ms"


def evaluate_batched(policy, rgb, goal_vector, first, state0, option, decision, sub_acted, move) -> dict:
    """The rollout's log-probabilities, entropies and values recomputed with graph, batched over
    T·B wherever the computation allows (vector goals)."""
    T, B = first.shape
    enc, subs, phi = policy.theta["encoder"], policy.theta["subpolicies"], policy.phi
    x = enc(images_to_tensor(rgb.reshape(T * B, *rgb.shape[2:]))).view(T, B, -1)
    inp = torch.cat([x, phi.embed_goal(x, torch.as_tensor(goal_vector))], -1)
    h, c, hs = state0.h, state0.c, []
    for t in range(T):
        keep = (~first[t]).float().unsqueeze(-1)
        h, c = phi.lstm(inp[t], (h * keep, c * keep))
        hs.append(h)
    hs = torch.stack(hs)
    value = phi.value_head(hs).squeeze(-1)
    zero = torch.zeros_like(value)
    lo, eo = categorical_logp_entropy(phi.option_head(hs), option)
    ld, ed = bernoulli_logp_entropy(phi.done_head(hs).squeeze(-1), ~sub_acted)
    lm, em = categorical_logp_entropy(subs.selected(x.view(T * B, -1), option.view(-1)).view(T, B, -1), move)
    lsub = torch.where(sub_acted, lm, zero)
    return dict(value=value, logp_step=ld + lsub, entropy_step=ed + torch.where(sub_acted, em, zero),
                logp_option=torch.where(decision, lo, zero), entropy_option=torch.where(decision, eo, zero),
                option=option, decision=decision, sub_acted=sub_acted, logp_sub=lsub)


def collect_then_evaluate(runner, policy, T: int, gen) -> Rollout:
    runner.state = runner.state.detach()
    state0, rgb, goal, first, outs, rewards, dones, successes = runner.state, [], [], [], [], [], [], []
    with torch.no_grad():
        for _ in range(T):
            rgb.append(runner.obs["rgb"])
            goal.append(runner.obs["goal_vector"])
            first.append(runner.first)
            out, runner.state = policy.act(runner.obs, runner.state, runner.first, gen)
            runner.obs, reward, term, trunc, info = runner.env.step(out.action.numpy())
            runner.first = torch.from_numpy(term | trunc)
            outs.append(out)
            rewards.append(torch.from_numpy(np.asarray(reward, dtype=np.float32)))
            dones.append(runner.first)
            successes.append(torch.from_numpy(np.asarray(info["success"], dtype=bool)))
        boot = policy.value(runner.obs, runner.state, runner.first)

    def stack(k):
        return torch.stack([getattr(o, k) for o in outs])

    sub = stack("sub_acted")
    ev = evaluate_batched(policy, np.stack(rgb), np.stack(goal), torch.stack(first), state0, stack("option"),
                          stack("decision"), sub, torch.where(sub, stack("action"), 0))
    return Rollout(reward=torch.stack(rewards), done=torch.stack(dones), success=torch.stack(successes),
                   bootstrap_value=boot, episodes=Episodes(), **ev)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=15)
    args = ap.parse_args()
    env, policy, params = bench._setup(16, 0, "joint")
    enc = policy.theta["encoder"]
    imgs = [images_to_tensor(env.table.images(np.arange(16) + 16 * t)) for t in range(20)]

    def per_step():
        torch.stack([enc(x) for x in imgs]).sum().backward()

    def one_batch():
        with torch.no_grad():
            [enc(x) for x in imgs]
        enc(torch.cat(imgs)).sum().backward()

    print("encoder, 20 x 16 frames:")
    for name, fn in (("per-step graphs (the kit)", per_step), ("no-graph steps + one batch", one_batch)) * 2:
        print(f"  {name:28s} {timed(fn, args.reps)}")

    obs = env.reset()
    rng = np.random.default_rng(0)
    replay = bench._ReplayEnv([env.step(rng.integers(0, 6, 16)) for _ in range(80)], obs, 16)
    cfg, gen = A2CConfig(), torch.Generator().manual_seed(0)
    opt = torch.optim.Adam(params, lr=1e-4)
    runner = Runner.start(replay, policy)

    def update(collect):
        loss, _ = a2c_loss(collect(), cfg, policy.num_options)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, cfg.max_grad_norm)
        opt.step()

    kit = lambda: update(lambda: collect_rollout(runner, policy, 20, gen))  # noqa: E731
    batched = lambda: update(lambda: collect_then_evaluate(runner, policy, 20, gen))  # noqa: E731
    print("one A2C update, 320 frames, learner only:")
    for name, fn in (("with graph (the kit)", kit), ("no graph + batched re-evaluation", batched)) * 2:
        print(f"  {name:34s} {timed(fn, args.reps)}")


if __name__ == "__main__":
    torch.set_num_threads(1)
    main()
