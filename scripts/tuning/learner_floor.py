"""What bounds the learner's frames/s on one CPU thread? (2026-12-18)

``ultra-lite bench train`` sets a target of 25k end-to-end frames/s a process on the frozen
features (K = 7, B = 32, T = 10). This script measures the two floors under it, on the bench's
set-up, learner only (replayed observations), in each update mode:

* the **arithmetic**: the matmul FLOPs of one A2C update (``torch.profiler`` with
  ``with_flops``), the time the profiler puts in those matmuls, and the frames/s the FLOPs alone
  would allow at the single thread's measured matmul peak (a ``(32, 256) @ (256, 448)`` product,
  the sub-policies' first layer: the shape of one acting step);
* the **dispatch**: the number of ATen operator calls per update (each costs a few microseconds of
  framework overhead in eager PyTorch, whatever the size of its tensors) and the profiled time
  outside the matmuls.

    OMP_NUM_THREADS=1 python scripts/tuning/learner_floor.py [--updates 10] [--compile]

``--compile`` also times one acting step of the hierarchical policy (the master, the sub-policy
in control, the draws; no graph) eager and through ``torch.compile`` (inductor's default mode,
which needs a C++ compiler), with the compilation's seconds: how much of the dispatch cost a
fused step would remove.

Needs an idle machine; the profiler itself slows every operator down, so its totals run above
``bench train``'s timings.
"""

import argparse
import time

import numpy as np
import torch
from torch.profiler import profile

from ultra_lite.algos import bench
from ultra_lite.algos.a2c import A2CConfig, Runner, a2c_loss, apply_gradients, collect_rollout, make_adam

MATMULS = ("aten::mm", "aten::addmm", "aten::bmm", "aten::baddbmm")


def peak_gflops(m: int = 32, k: int = 256, n: int = 448, reps: int = 500) -> float:
    a, b = torch.randn(m, k), torch.randn(k, n)
    for _ in range(50):
        a @ b
    t = time.perf_counter()
    for _ in range(reps):
        a @ b
    return 2 * m * k * n * reps / (time.perf_counter() - t) / 1e9


def floors(mode: str, updates: int, peak: float) -> str:
    env, policy, params = bench._setup(bench.NUM_ENVS, 0, mode)
    obs = env.reset()
    rng = np.random.default_rng(0)
    replay = bench._ReplayEnv([env.step(rng.integers(0, 6, bench.NUM_ENVS)) for _ in range(40)], obs, bench.NUM_ENVS)
    cfg, gen = A2CConfig(), torch.Generator().manual_seed(0)
    opt = make_adam(params, lr=1e-4)
    runner = Runner.start(replay, policy)

    def update():
        rollout = collect_rollout(runner, policy, cfg.rollout_steps, gen)
        loss, _ = a2c_loss(rollout, cfg, policy.num_options)
        apply_gradients(loss, opt, params, cfg.max_grad_norm)
        return rollout.num_frames

    for _ in range(3):
        update()
    with profile(with_flops=True) as prof:
        frames = sum(update() for _ in range(updates)) / updates
    events = prof.key_averages()
    flops = sum(e.flops for e in events if e.flops) / updates
    matmul_ms = sum(e.self_cpu_time_total for e in events if e.key in MATMULS) / updates / 1e3
    total_ms = sum(e.self_cpu_time_total for e in events) / updates / 1e3
    ops = sum(e.count for e in events if e.key.startswith("aten::")) / updates
    return (f"[{mode}] {flops / 1e9:.3f} GFLOP of matmul an update ({frames:.0f} frames): "
            f"{frames / (flops / (peak * 1e9)):,.0f} frames/s at the peak; profiled {matmul_ms:.1f} ms in matmuls "
            f"of {total_ms:.1f} ms an update; {ops:,.0f} ATen calls an update")


def acting_step_us(compile_step: bool, reps: int = 1000) -> tuple[float, float]:
    """Microseconds of one no-graph acting step (min of five windows), and the compile seconds."""
    from ultra_lite.agents.core import DONE, prev_action_onehot

    env, policy, _ = bench._setup(bench.NUM_ENVS, 0, "joint")
    obs, B, K = env.reset(), bench.NUM_ENVS, policy.num_options
    phi, subs = policy.phi, policy.theta["subpolicies"]
    x, g = torch.from_numpy(obs["features"]), torch.from_numpy(obs["goal_vector"])
    h = c = torch.zeros(B, phi.hidden)
    first = torch.zeros(B, dtype=torch.bool)
    prev = steps_in = option = torch.zeros(B, dtype=torch.int64)

    def step(u):  # HierarchicalPolicy.act_step's arithmetic
        keep = (~first).float().unsqueeze(-1)
        opt_logits, done_logit, _, (h2, c2) = phi(x, g, (h * keep, c * keep), prev_action_onehot(prev, first))
        gumbel = u[:, :-1].clamp(1e-10, 1.0).log().neg().log().neg()
        decision = first | (steps_in >= policy.option_len)
        opt = torch.where(decision, (opt_logits + gumbel[:, :K]).argmax(-1), option)
        move = (subs.selected(x, opt) + gumbel[:, K:]).argmax(-1)
        return torch.where(u[:, -1] < torch.sigmoid(done_logit), DONE, move), opt, h2, c2

    gen = torch.Generator().manual_seed(0)
    fn, compile_s = step, 0.0
    with torch.no_grad():
        if compile_step:
            t = time.perf_counter()
            fn = torch.compile(step, dynamic=False)
            fn(torch.rand(B, K + 6, generator=gen))
            compile_s = time.perf_counter() - t
        for _ in range(50):
            fn(torch.rand(B, K + 6, generator=gen))
        best = float("inf")
        for _ in range(5):
            t = time.perf_counter()
            for _ in range(reps // 5):
                fn(torch.rand(B, K + 6, generator=gen))
            best = min(best, (time.perf_counter() - t) / (reps // 5) * 1e6)
    return best, compile_s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--updates", type=int, default=10)
    ap.add_argument("--compile", action="store_true", help="also time a torch.compile'd acting step")
    args = ap.parse_args()
    torch.set_num_threads(1)
    peak = peak_gflops()
    print(f"matmul peak, one thread, (32, 256) @ (256, 448): {peak:.1f} GFLOP/s")
    for mode in ("joint", "master"):
        print(floors(mode, args.updates, peak))
    if args.compile:
        eager, _ = acting_step_us(False)
        fused, seconds = acting_step_us(True)
        print(f"one acting step (B = {bench.NUM_ENVS}, no graph): eager {eager:.0f} us, torch.compile {fused:.0f} us "
              f"({eager / fused:.2f}x; compiled in {seconds:.1f} s)")


if __name__ == "__main__":
    main()
