"""Greedy co-occurrence FSS against exact MaxSAT as blocksworld grows (4 to 20 blocks).

Ground truth: seeded random walks with action failures; probabilities: the generic `vlm`
preset (blocksworld pick-up/unstack get the grasp ambiguity). Greedy's co-occurrence matrix
comes from a separate training walk's true states, as in the seed paper. Validity is BFS
reachability up to 8 blocks and the complete constraint set (static, invariants, acyclic
`on`) beyond; `ll_gap` is against the exact optimum (enumeration) where the state space has
at most `--exact-max-states` states, else against MaxSAT's own optimum (then 0 unless a frame
timed out). Latency is per frame, greedy and MaxSAT side by side in one process.

Run: python benchmarks/bench_exact_vs_greedy.py [--blocks 4,5,6,7,8,10,12,16,20] [--frames 200] [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fss_sat.errors import StateSpaceError
from fss_sat.evaluation import metrics as M
from fss_sat.evaluation.estimators import preset
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.problems import generated_task
from fss_sat.samplers import ExactSampler, GreedyCoocSampler, MaxSatSampler, ThresholdSampler, log_likelihood
from fss_sat.statespace import StateSpace


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--blocks", default="4,5,6,7,8,10,12,16,20")
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--train-frames", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=5.0, help="MaxSAT seconds per frame")
    ap.add_argument("--bfs-max-blocks", type=int, default=8)
    ap.add_argument("--exact-max-states", type=int, default=100_000)
    ap.add_argument("--quick", action="store_true", help="4,6,8,10 blocks, 50 frames")
    args = ap.parse_args()
    blocks = (4, 6, 8, 10) if args.quick else tuple(int(b) for b in args.blocks.split(","))
    frames = 50 if args.quick else args.frames

    print("| blocks | features | states | validity by | threshold validity | greedy validity | maxsat validity | "
          "greedy ll_gap | maxsat ll_gap | optimum from | greedy ms median / p95 | maxsat ms median / p95 | maxsat timeouts | greedy forbidden pairs |")
    print("|---:|---:|---:|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|")
    for n in blocks:
        task = generated_task("blocksworld", n)
        rng = np.random.default_rng([args.seed, n])
        train = random_walk(task, args.train_frames, fail_prob=0.1, random_state=rng)
        test = random_walk(task, frames, fail_prob=0.1, random_state=rng)
        P = preset("vlm", task).probabilities(task, test, rng, estimator_seed=args.seed)
        space = None
        if n <= args.bfs_max_blocks:
            try:
                space = StateSpace.build(task)
            except StateSpaceError:
                space = None
        judge = M.reachable_judge(space) if space is not None else M.constraint_judge(task)
        greedy = GreedyCoocSampler(task).fit(train.states)
        maxsat = MaxSatSampler(task, rules=M.COMPLETE_RULES, timeout=args.timeout).fit()
        greedy.predict(P[:1])
        maxsat.predict(P[:1])
        Xg, ms_g = M.timed_predict(greedy, P)
        Xm, ms_m = [], []
        timeouts = 0
        for i in range(frames):
            t0 = time.perf_counter()
            Xm.append(maxsat.predict(P[i : i + 1])[0])
            ms_m.append((time.perf_counter() - t0) * 1e3)
            timeouts += maxsat.result_.n_timed_out
        Xm, ms_m = np.array(Xm), np.array(ms_m)
        if space is not None and len(space) <= args.exact_max_states:
            opt = log_likelihood(P, ExactSampler(task).fit(space=space).predict(P))
            source = "exact"
        else:
            opt = log_likelihood(P, Xm)
            source = "maxsat"
        Xt = ThresholdSampler(task).predict(P)
        lg, lm = M.Latency.from_ms(ms_g), M.Latency.from_ms(ms_m)
        states = str(len(space)) if space is not None else "-"
        pairs = int(greedy.forbidden_.sum() // 2)
        print(
            f"| {n} | {task.n_features} | {states} | {judge.kind} | {M.validity(Xt, judge):.3f} | {M.validity(Xg, judge):.3f} | "
            f"{M.validity(Xm, judge):.3f} | {M.ll_gap(P, Xg, opt):.3f} | {M.ll_gap(P, Xm, opt):.2e} | {source} | "
            f"{lg.ms_median:.3f} / {lg.ms_p95:.3f} | {lm.ms_median:.2f} / {lm.ms_p95:.2f} | {timeouts} | {pairs} |"
        )


if __name__ == "__main__":
    main()
