"""Compiled exact inference against MaxSAT (CP-SAT) and greedy, side by side in one process.

For each problem: compile time and circuit size, then per-frame latency (one `predict` /
`predict_proba` call per frame) and batched throughput (one call over the whole batch) for
compiled MAP, compiled marginals, MaxSAT CP-SAT (per frame only: it solves frame by frame) and
the greedy co-occurrence baseline. Frames are noisy views of random-walk ground truth, as in
`bench_samplers.py`. A second table shows how the blocksworld circuit grows with block count.

The batch is 10,000 frames, fewer where one pass over a large circuit would take minutes
(the `frames` column says how many). Compile budgets are raised so that every size compiles;
with the default `CompileConfig` (2M nodes) blocksworld 11 and up fall back to MaxSAT.

Batched throughput is the median of 3 calls; the compiled passes run on the default thread
count (`CompiledCircuit.threads`: the CPU count, at most 4; 2 on this machine), greedy on one.

Run: python benchmarks/bench_compiled.py [--batch 10000] [--per-frame 200] [--quick]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_samplers import noisy_frames  # noqa: E402

from fss_sat.compiled import CompileConfig, CompiledCircuit, compile_circuit  # noqa: E402
from fss_sat.errors import StateSpaceError  # noqa: E402
from fss_sat.evaluation.trajectories import random_walk  # noqa: E402
from fss_sat.problems import generated_task  # noqa: E402
from fss_sat.samplers import GreedyCoocSampler, MaxSatSampler, log_likelihood  # noqa: E402
from fss_sat.samplers.compiled import CompiledSampler  # noqa: E402
from fss_sat.statespace import StateSpace  # noqa: E402

SETUPS = [
    ("tables", (5, 4)), ("tables", (8, 6)), ("tables", (12, 8)),
    ("blocksworld", (5,)), ("blocksworld", (8,)), ("blocksworld", (10,)), ("blocksworld", (12,)),
]
RULES = "static,invariants,cycles"
BIG = CompileConfig(max_nodes=40_000_000, max_seconds=1800)
EDGE_FRAMES = 4e9  # batch at most this many edge-frames per pass (about 10-20 s)


def per_frame_ms(fn, P: np.ndarray) -> np.ndarray:
    ms = np.empty(len(P))
    for i in range(len(P)):
        t0 = time.perf_counter()
        fn(P[i : i + 1])
        ms[i] = (time.perf_counter() - t0) * 1e3
    return ms


def batched_fps(fn, P: np.ndarray, repeats: int = 3) -> float:
    """Frames per second of one call over the whole batch, median of `repeats` calls."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(P)
        times.append(time.perf_counter() - t0)
    return len(P) / float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--batch", type=int, default=10_000)
    ap.add_argument("--per-frame", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="skip blocksworld 12 and the size sweep past 10")
    args = ap.parse_args()
    setups = [s for s in SETUPS if not (args.quick and s == ("blocksworld", (12,)))]
    print("| problem | F | compile s | nodes | edges | max width | sampler | median ms/frame | p95 ms/frame | batched frames/s | frames | notes |")
    print("|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---|")
    for domain, size in setups:
        task = generated_task(domain, *size)
        rng = np.random.default_rng(args.seed)
        P = noisy_frames(random_walk(task, args.batch, random_state=rng).states, rng)
        setup = f"{domain} {'x'.join(map(str, size))}"
        t0 = time.perf_counter()
        cs = CompiledSampler(task, rules=RULES, config=BIG).fit()
        fit_s = time.perf_counter() - t0
        c = cs.circuit_
        head = f"| {setup} | {task.n_features} | {fit_s:.2f} | {c.n_nodes} | {c.n_edges} | {c.max_width}"
        n_batch = int(min(args.batch, max(50, EDGE_FRAMES // c.n_edges)))
        n_pf = int(min(args.per_frame, max(10, EDGE_FRAMES // (20 * c.n_edges))))
        Pb, Pf = P[:n_batch], P[:n_pf]
        cs.predict(Pb[:2])
        X = cs.predict(Pf)
        n_marg = int(min(args.batch, max(20, EDGE_FRAMES // (4 * c.n_edges))))
        for name, fn, nb in [("compiled MAP", cs.predict, n_batch), ("compiled marginals", cs.predict_proba, n_marg)]:
            ms = per_frame_ms(fn, Pf)
            fps = batched_fps(fn, P[:nb])
            print(f"{head} | {name} | {np.median(ms):.3f} | {np.percentile(ms, 95):.3f} | {fps:.0f} | {nb} | exact |")
        m = MaxSatSampler(task, backend="cpsat", timeout=1.0, rules=RULES).fit()
        m.predict(Pf[:2])
        ms = np.empty(len(Pf))
        Xm = np.zeros_like(X)
        for i in range(len(Pf)):
            t0 = time.perf_counter()
            Xm[i] = m.predict(Pf[i : i + 1])[0]
            ms[i] = (time.perf_counter() - t0) * 1e3
        gap = np.abs(log_likelihood(Pf, X) - log_likelihood(Pf, Xm)).max()
        print(f"{head} | MaxSAT cpsat | {np.median(ms):.3f} | {np.percentile(ms, 95):.3f} | {1e3 / ms.mean():.0f} | {len(Pf)} | per-frame solves; max LL gap to compiled {gap:.1e} |")
        try:
            ref = StateSpace.build(task, max_states=800_000).bit_matrix()
            note = "reference: reachable"
        except StateSpaceError:
            ref = random_walk(task, 5000, random_state=np.random.default_rng(1)).states
            note = "reference: walk states"
        g = GreedyCoocSampler(task).fit(ref)
        g.predict(P[:2])
        ms = per_frame_ms(g.predict, P[: args.per_frame])
        fps = batched_fps(g.predict, P)
        print(f"{head} | greedy | {np.median(ms):.3f} | {np.percentile(ms, 95):.3f} | {fps:.0f} | {len(P)} | {note} |")
    print()
    print("| blocks | F | states (closed form) | nodes | edges | max width | built nodes | compile s | nodes / previous |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    prev = None
    for n in range(3, 11 if args.quick else 13):
        task = generated_task("blocksworld", n)
        t0 = time.perf_counter()
        c = compile_circuit(task, rules=RULES, config=BIG)
        dt = time.perf_counter() - t0
        count = CompiledCircuit(c).model_count()
        ratio = "" if prev is None else f"{c.n_nodes / prev:.2f}"
        print(f"| {n} | {task.n_features} | {count} | {c.n_nodes} | {c.n_edges} | {c.max_width} | {c.built_nodes} | {dt:.2f} | {ratio} |")
        prev = c.n_nodes


if __name__ == "__main__":
    main()
