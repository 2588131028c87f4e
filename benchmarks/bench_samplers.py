"""Per-frame latency of greedy, MaxSAT (RC2, CP-SAT) and exact, side by side in one process.

Frames are noisy views of random-walk ground truth: log-odds +-2 around the true state plus
Gaussian noise (sigma 1.5). Prints a markdown table of median / p95 / p99 / max latency per
frame, frames per second, timeouts and the fraction of frames the fast path answered.

Run: python benchmarks/bench_samplers.py [--frames 200] [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fss_sat.errors import StateSpaceError
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.problems import generated_task
from fss_sat.samplers import ExactSampler, GreedyCoocSampler, MaxSatSampler, log_likelihood

SETUPS = [
    ("tables", (5, 4)), ("tables", (8, 6)),
    ("blocksworld", (5,)), ("blocksworld", (8,)), ("blocksworld", (12,)), ("blocksworld", (20,)),
]


def noisy_frames(states: np.ndarray, rng: np.random.Generator, margin: float = 2.0, sigma: float = 1.5) -> np.ndarray:
    z = np.where(states, margin, -margin) + rng.normal(0.0, sigma, states.shape)
    return 1.0 / (1.0 + np.exp(-z))


def per_frame(sampler, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States and per-frame latency (ms), one `predict` call per frame."""
    out = np.zeros(P.shape, dtype=bool)
    ms = np.zeros(len(P))
    timed = fast = 0
    for i in range(len(P)):
        t0 = time.perf_counter()
        out[i] = sampler.predict(P[i : i + 1])[0]
        ms[i] = (time.perf_counter() - t0) * 1e3
        res = getattr(sampler, "result_", None)
        if res is not None:
            timed += int(res.n_timed_out)
            fast += int(res.fast_path.sum())
    sampler.timeouts_seen_ = timed
    sampler.fast_seen_ = fast / max(1, len(P))
    return out, ms


def row(name, setup, ms, extra="") -> str:
    med, p95, p99, mx = np.median(ms), np.percentile(ms, 95), np.percentile(ms, 99), ms.max()
    return f"| {setup} | {name} | {med:.3f} | {p95:.3f} | {p99:.3f} | {mx:.1f} | {1e3 / ms.mean():.0f} | {extra} |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=1.0)
    ap.add_argument("--quick", action="store_true", help="40 frames, skip blocksworld 20")
    args = ap.parse_args()
    n = 40 if args.quick else args.frames
    setups = [s for s in SETUPS if not (args.quick and s == ("blocksworld", (20,)))]
    print("| problem | sampler | median ms | p95 ms | p99 ms | max ms | frames/s | notes |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    for domain, size in setups:
        task = generated_task(domain, *size)
        rng = np.random.default_rng(args.seed)
        walk = random_walk(task, n, random_state=rng)
        P = noisy_frames(walk.states, rng)
        setup = f"{domain} {'x'.join(map(str, size))} (F={task.n_features})"
        exact = None
        try:
            exact = ExactSampler(task, max_states=800_000).fit()
        except StateSpaceError:
            pass
        ref = exact.states_ if exact is not None else walk.states
        g = GreedyCoocSampler(task).fit(ref)
        g.predict(P[:1])
        _, ms = per_frame(g, P)
        print(row("greedy", setup, ms, "reference: " + ("reachable" if exact is not None else "walk states")))
        best = None
        for backend in ("rc2", "cpsat"):
            m = MaxSatSampler(task, backend=backend, timeout=args.timeout, rules="static,invariants,cycles").fit()
            X, ms = per_frame(m, P)
            ll = log_likelihood(P, X)
            best = ll if best is None else np.maximum(best, ll)
            print(row(f"maxsat {backend}", setup, ms, f"timeouts {m.timeouts_seen_}, fast path {m.fast_seen_:.0%}, cycle bans {len(m.cycle_bans_)}"))
        if exact is not None:
            exact.predict(P[:1])
            X, ms = per_frame(exact, P)
            gap = np.abs(log_likelihood(P, X) - best).max()
            print(row("exact (enumeration)", setup, ms, f"{len(exact.states_)} states; max |LL gap| vs MaxSAT {gap:.2e}"))


if __name__ == "__main__":
    main()
