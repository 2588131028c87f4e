"""Speed-up of chunked batch runs: serial vs joblib (loky processes) vs a local Dask cluster.

MaxSAT (CP-SAT) over noisy frames of a blocksworld random walk, chunks of about 100 frames,
each worker building the encoding and solver once (`fss_sat.evaluation.batch`). Wall times include
starting the workers and building the sampler in each; a second, warm run reuses them.
States must be identical to the serial run. On a shared 2-core machine the speed-up is
bounded by 2 and by whatever else runs.

Run: python benchmarks/bench_batch.py [--blocks 10] [--frames 1000] [--n-jobs 2] [--quick]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from fss_sat.evaluation.batch import SamplerJob, run_batch
from fss_sat.evaluation.estimators import preset
from fss_sat.evaluation.metrics import COMPLETE_RULES
from fss_sat.evaluation.registry import SamplerSpec
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.problems import generated_task


def _spin(n: int) -> int:
    s = 0
    for i in range(n):
        s += i * i
    return s


def cpu_control(n_jobs: int, n: int = 4_000_000) -> float:
    """Speed-up of a pure-Python CPU loop on `n_jobs` loky workers: what the machine allows right now."""
    from joblib import Parallel, delayed

    Parallel(n_jobs=n_jobs)(delayed(_spin)(10) for _ in range(n_jobs))  # start the workers
    t0 = time.perf_counter()
    for _ in range(2 * n_jobs):
        _spin(n)
    t1 = time.perf_counter()
    Parallel(n_jobs=n_jobs)(delayed(_spin)(n) for _ in range(2 * n_jobs))
    return (t1 - t0) / (time.perf_counter() - t1)


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--blocks", type=int, default=10)
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--sampler", default="maxsat")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="8 blocks, 300 frames")
    args = ap.parse_args()
    blocks, frames = (8, 300) if args.quick else (args.blocks, args.frames)
    task = generated_task("blocksworld", blocks)
    rng = np.random.default_rng(args.seed)
    walk = random_walk(task, frames, fail_prob=0.1, random_state=rng)
    P = preset("vlm", task).probabilities(task, walk, rng)
    job = SamplerJob(task.domain_path, task.problem_path, args.sampler, SamplerSpec(rules=COMPLETE_RULES, timeout=5.0))
    kw = dict(scores=False, chunk=100)

    serial, t_serial = timed(lambda: run_batch(job, P, **kw))
    rows = [("serial (one process)", t_serial, t_serial, True)]

    from joblib.externals.loky import get_reusable_executor

    get_reusable_executor().shutdown(wait=True)  # cold start: workers and samplers built inside the timing
    cold, t_cold = timed(lambda: run_batch(job, P, n_jobs=args.n_jobs, backend="loky", **kw))
    warm, t_warm = timed(lambda: run_batch(job, P, n_jobs=args.n_jobs, backend="loky", **kw))
    rows.append((f"joblib loky, n_jobs={args.n_jobs}", t_cold, t_warm, np.array_equal(cold.states, serial.states) and np.array_equal(warm.states, serial.states)))

    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    with LocalCluster(n_workers=args.n_jobs, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        d1 = run_batch(job, P, dask=client, **kw)
        t_dcold = time.perf_counter() - t0
        d2, t_dwarm = timed(lambda: run_batch(job, P, dask=client, **kw))
    rows.append((f"Dask LocalCluster, {args.n_jobs} worker processes", t_dcold, t_dwarm, np.array_equal(d1.states, serial.states) and np.array_equal(d2.states, serial.states)))

    control = cpu_control(args.n_jobs)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{args.sampler} on blocksworld {blocks} blocks ({task.n_features} features), {frames} frames, "
          f"chunks of 100, {os.cpu_count()} CPUs; median per-frame solve {np.median(serial.ms):.2f} ms")
    print(f"control: a pure-Python CPU loop on {args.n_jobs} loky workers runs {control:.2f}x faster than serial "
          f"(1-minute load average {load:.1f}): the ceiling for the rows below\n")
    print("| mode | wall s (cold: start + build) | speed-up cold | wall s (warm) | speed-up warm | identical to serial |")
    print("|---|---:|---:|---:|---:|---|")
    for name, cold_s, warm_s, same in rows:
        print(f"| {name} | {cold_s:.2f} | {t_serial / cold_s:.2f}x | {warm_s:.2f} | {t_serial / warm_s:.2f}x | {'yes' if same else 'NO'} |")


if __name__ == "__main__":
    main()
