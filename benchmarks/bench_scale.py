"""Scale: load, compile and per-frame MAP on tasks of 1,000 to 10,000 features, with memory.

Problems are the large generated ones of `bench_grounding.py` (blocksworld 30, logistics with
60 packages, the IPC-1 untyped grid, a 20x20 typed grid). Each is run in a fresh subprocess so
its peak memory is its own. A row gives load s, `MaxSatSampler.fit` s (deriving and encoding the
constraints, building the solver), clauses, the median / max ms per frame of the default sampler
on `--frames` noisy views (sigma 2) of random-walk states and on as many frames of the `uniform`
family, its timeouts, greedy's median ms on the same frames, and the subprocess's peak RSS.

Run: python benchmarks/bench_scale.py [--frames 10] [--quick]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, resource, sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
import bench_grounding
from fss_sat import load_task
from fss_sat.evaluation.adversarial import family_frames
from fss_sat.samplers import GreedyCoocSampler, MaxSatSampler

name, frames = sys.argv[2], int(sys.argv[3])
make = dict(bench_grounding.problems(quick=False) + bench_grounding.problems(quick=True))[name]
domain, problem = make()
t0 = time.perf_counter(); task = load_task(domain, problem); load_s = time.perf_counter() - t0
t0 = time.perf_counter(); s = MaxSatSampler(task).fit(); fit_s = time.perf_counter() - t0
from fss_sat.evaluation.trajectories import random_walk
g = GreedyCoocSampler(task).fit(random_walk(task, 2000, random_state=1).states)
row = {"problem": name, "features": task.n_features, "actions": len(task.actions), "load_s": load_s,
       "fit_s": fit_s, "clauses": len(s.encoding_.clauses)}
for fam in ("noisy-2", "uniform"):
    P = family_frames(task, fam, frames, seed=0)
    ms, gms, timeouts = [], [], 0
    for i in range(frames):
        t1 = time.perf_counter(); s.predict(P[i:i + 1]); ms.append((time.perf_counter() - t1) * 1e3)
        timeouts += s.result_.n_timed_out
        t1 = time.perf_counter(); g.predict(P[i:i + 1]); gms.append((time.perf_counter() - t1) * 1e3)
    row[fam] = {"median_ms": float(np.median(ms)), "max_ms": float(np.max(ms)), "timeouts": timeouts,
                "greedy_median_ms": float(np.median(gms))}
row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(row))
"""

PROBLEMS = ["blocksworld 30", "logistics 10x4, 3 planes, 60 pkg", "grid 8x8 untyped (IPC-1)", "grid 20x20 typed, 10 keys"]
QUICK = ["blocksworld 10", "logistics 3x3, 6 pkg"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--quick", action="store_true", help="two small problems, 3 frames")
    args = ap.parse_args()
    frames = 3 if args.quick else args.frames
    print("| problem | features | actions | load s | fit s | clauses | noisy σ=2 median / max ms | uniform median / max ms "
          "| timeouts | greedy median ms | peak RSS MB |")
    print("|---|---:|---:|---:|---:|---:|---|---|---:|---:|---:|")
    for name in QUICK if args.quick else PROBLEMS:
        out = subprocess.run([sys.executable, "-c", CHILD, str(ROOT / "benchmarks"), name, str(frames)],
                             capture_output=True, text=True, cwd=ROOT)
        if out.returncode != 0:
            print(f"| {name} | failed: {out.stderr.strip().splitlines()[-1][:120]} |||||||||")
            continue
        r = json.loads(out.stdout.strip().splitlines()[-1])
        n, u = r["noisy-2"], r["uniform"]
        print(f"| {name} | {r['features']:,} | {r['actions']:,} | {r['load_s']:.2f} | {r['fit_s']:.2f} | {r['clauses']:,} "
              f"| {n['median_ms']:.1f} / {n['max_ms']:.1f} | {u['median_ms']:.1f} / {u['max_ms']:.1f} "
              f"| {n['timeouts'] + u['timeouts']} | {n['greedy_median_ms']:.2f} | {r['peak_rss_mb']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
