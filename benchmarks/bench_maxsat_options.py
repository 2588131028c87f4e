"""What each MaxSAT design choice costs or buys, measured side by side on the same frames.

Rows: weight scale (1e3 / 1e6 / 1e9 units per nat), lazy vs eager cycle bans, the fast path,
and solver reuse (CP-SAT: one model with a new objective vs a new model per frame; RC2: a
fresh RC2Stratified from the cached hard formula vs re-deriving and re-encoding per frame).
Each row reports median / p95 / max ms per frame and the worst log-likelihood gap to the best
state any configuration found (0 means exact on these frames).

Run: python benchmarks/bench_maxsat_options.py [--frames 100]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_samplers import noisy_frames

from fss_sat.evaluation.trajectories import random_walk
from fss_sat.problems import generated_task
from fss_sat.samplers import MaxSatSampler, log_likelihood

RULES = "static,invariants,cycles"


def timed(fn, P):
    out = np.zeros(P.shape, dtype=bool)
    ms = np.zeros(len(P))
    for i in range(len(P)):
        t0 = time.perf_counter()
        out[i] = fn(P[i : i + 1])[0]
        ms[i] = (time.perf_counter() - t0) * 1e3
    return out, ms


def configs(task):
    def sampler(**kw):
        m = MaxSatSampler(task, rules=RULES, timeout=30.0, **kw).fit()
        return m.predict

    def rebuilt(backend):
        def run(P):
            return MaxSatSampler(task, rules=RULES, backend=backend, timeout=30.0).fit().predict(P)

        return run

    yield "cpsat, scale 1e6, lazy bans, fast path (default)", sampler(backend="cpsat")
    yield "cpsat, scale 1e3", sampler(backend="cpsat", scale=1e3)
    yield "cpsat, scale 1e9", sampler(backend="cpsat", scale=1e9)
    yield "cpsat, eager closure bans", sampler(backend="cpsat", cycles="eager")
    yield "cpsat, no fast path", sampler(backend="cpsat", fast_path=False)
    yield "cpsat, model rebuilt per frame", rebuilt("cpsat")
    yield "rc2, scale 1e6, lazy bans, fast path", sampler(backend="rc2")
    yield "rc2, scale 1e3", sampler(backend="rc2", scale=1e3)
    yield "rc2, eager closure bans", sampler(backend="rc2", cycles="eager")
    yield "rc2, formula re-derived per frame", rebuilt("rc2")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--setups", default="tables:8x6,blocksworld:8,blocksworld:12")
    args = ap.parse_args()
    print("| problem | configuration | median ms | p95 ms | max ms | max LL gap (nats) |")
    print("|---|---|---:|---:|---:|---:|")
    for item in args.setups.split(","):
        domain, size = item.split(":")
        dims = tuple(int(x) for x in size.split("x"))
        task = generated_task(domain, *dims)
        rng = np.random.default_rng(args.seed)
        P = noisy_frames(random_walk(task, args.frames, random_state=rng).states, rng)
        results = []
        for name, fn in configs(task):
            fn(P[:1])  # warm up
            X, ms = timed(fn, P)
            results.append((name, log_likelihood(P, X), ms))
        best = np.max([r[1] for r in results], axis=0)
        for name, ll, ms in results:
            gap = float(np.max(best - ll))
            print(f"| {domain} {size} | {name} | {np.median(ms):.3f} | {np.percentile(ms, 95):.3f} | {ms.max():.1f} | {gap:.2e} |")


if __name__ == "__main__":
    main()
