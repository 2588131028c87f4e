"""Noise sweeps: each sampler's validity and micro PR-AUC as the synthetic estimator gets noisier.

Two sweeps on the `vlm` preset of each problem: the per-feature logit noise `sigma`, and the
exactly-one group confusion rate, every other part held at the preset. Each cell pools the
test frames of all seeds. Prints one markdown table per (problem, sweep, metric).

Run: python benchmarks/bench_noise.py [--problems tables/p03,realrobot/p03] [--seeds 0,1] [--frames 200] [--quick]
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from fss_sat.domain import load_task
from fss_sat.evaluation.bench import BenchConfig, default_domains_dir, resolve_problems, run_bench
from fss_sat.evaluation.estimators import GroupConfusion, LogitNoise, preset

SAMPLERS = ("threshold", "greedy", "maxsat", "exact")
SIGMAS = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
RATES = (0.0, 0.1, 0.25, 0.4, 0.6)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", default="tables/p03,realrobot/p03")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--train-frames", type=int, default=1000)
    ap.add_argument("--quick", action="store_true", help="tables only, 1 seed, 80 frames, 3 levels per sweep")
    args = ap.parse_args()
    probs = ["tables/p03"] if args.quick else args.problems.split(",")
    seeds = (0,) if args.quick else tuple(int(s) for s in args.seeds.split(","))
    frames = 80 if args.quick else args.frames
    sigmas = (0.5, 1.5, 3.0) if args.quick else SIGMAS
    rates = (0.0, 0.25, 0.6) if args.quick else RATES
    for ref in resolve_problems([], probs, default_domains_dir()):
        task = load_task(ref.domain_path, ref.problem_path)
        base = preset("vlm", task)
        sweeps = {
            "logit noise sigma": [replace(base.with_part(LogitNoise(s)), name=f"{s:g}") for s in sigmas],
            "group confusion rate": [
                replace(base.with_part(replace(base.part(GroupConfusion), rate=r)), name=f"{r:g}") for r in rates
            ],
        }
        for title, models in sweeps.items():
            cfg = BenchConfig(problems=(ref,), estimators=tuple(models), samplers=SAMPLERS, seeds=seeds, frames=frames, train_frames=args.train_frames)
            rows = {(r.estimator, r.sampler): r for r in run_bench(cfg).rows}
            for metric in ("micro_pr_auc", "validity", "validity_auc"):
                print(f"\n### {ref.domain}/{ref.problem}: {metric} vs {title} (vlm preset otherwise)\n")
                print(f"| {title} | " + " | ".join(SAMPLERS) + " |")
                print("|---:|" + "---:|" * len(SAMPLERS))
                for m in models:
                    print(f"| {m.name} | " + " | ".join(f"{getattr(rows[m.name, s], metric):.3f}" for s in SAMPLERS) + " |")


if __name__ == "__main__":
    main()
