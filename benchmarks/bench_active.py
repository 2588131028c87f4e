"""Active querying against s3e's all-atoms estimate: prompts per frame, agreement, validity, PR-AUC.

Per problem the "all atoms" row is what s3e sends (one prompt per ground atom, statics
included); each prior x policy x target row asks open atoms one at a time
(`fss_sat.querying.active_query`) until the predicted all-atoms constrained state is likely
enough. The synthetic `vlm` preset stands in for the VLM; its observation model is fitted on
the training walk, never on the test frames. Same as `fss-sat bench --active` (see
`fss_sat.evaluation.active` for every column).

Run: python benchmarks/bench_active.py [--problems tables/p03,hanoi/p03,blocksworld/p03] [--estimators vlm]
     [--policies eig,uncertainty] [--priors uniform,previous] [--targets 0.8,0.9,0.95,0.99] [--seeds 0,1] [--frames 100] [--quick]
     [--json OUT.json] [--plots DIR]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from fss_sat.evaluation.active import (
    DEFAULT_ACTIVE_PROBLEMS,
    DEFAULT_POLICIES,
    DEFAULT_TARGETS,
    PRIORS,
    ActiveBenchConfig,
    active_table,
    plot_active,
    run_active_bench,
)
from fss_sat.evaluation.bench import default_domains_dir, resolve_problems


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", default=",".join(DEFAULT_ACTIVE_PROBLEMS))
    ap.add_argument("--estimators", default="vlm")
    ap.add_argument("--policies", default=",".join(DEFAULT_POLICIES))
    ap.add_argument("--priors", default=",".join(PRIORS), help="uniform (each frame alone), previous (a video)")
    ap.add_argument("--targets", default=",".join(f"{t:g}" for t in DEFAULT_TARGETS))
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--frames", type=int, default=100, help="test frames per seed")
    ap.add_argument("--train-frames", type=int, default=1000, help="calibration frames per seed")
    ap.add_argument("--quick", action="store_true", help="1 seed, 25 frames")
    ap.add_argument("--json", metavar="OUT.json", help="write the rows here")
    ap.add_argument("--plots", metavar="DIR", help="write active_prompts.png here")
    args = ap.parse_args()
    cfg = ActiveBenchConfig(
        problems=resolve_problems([], args.problems.split(","), default_domains_dir()),
        estimators=tuple(args.estimators.split(",")),
        policies=tuple(args.policies.split(",")),
        priors=tuple(args.priors.split(",")),
        targets=tuple(float(t) for t in args.targets.split(",")),
        seeds=(0,) if args.quick else tuple(int(s) for s in args.seeds.split(",")),
        frames=25 if args.quick else args.frames,
        train_frames=args.train_frames,
    )
    t0 = time.perf_counter()
    rows = run_active_bench(cfg)
    print(active_table(rows, time.perf_counter() - t0), end="")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    if args.plots:
        print(f"wrote {plot_active(rows, Path(args.plots) / 'active_prompts.png')}")


if __name__ == "__main__":
    main()
