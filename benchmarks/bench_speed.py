"""Exact samplers at greedy's pace? Issue 28's speed table, its caps and the cost curve.

Per task (kitchen-like tables/p03, the IPC gripper with 4 balls, containers/p05, blocksworld
with 6, 8, 10 and 12 blocks) and sampler (greedy fitted on 2,000 walk states, the default
`MaxSatSampler()`, the default `CompiledSampler()`): fit time, the median of single-frame
`predict` calls, one `predict` per batch of 200 frames (median of the repeats), compiled
marginals and first-call costs, the ratios to greedy on the same frames, the MaxSAT/compiled
objective check and whether each cap of the issue is met. Then the cost curve: time per frame
against features on blocksworld 4-14 blocks and the IPC gripper with 2-8 balls. Every
measurement draws new frames (MaxSAT answers a repeated frame from its cache). Same as
`fss-sat bench --speed` (see `fss_sat.evaluation.speed` for every column).

Run: python benchmarks/bench_speed.py [--tasks tables/p03,gripper-ipc:4,...] [--curve blocksworld:4,...]
     [--frames 200] [--batch 200] [--repeats 5] [--curve-frames 50] [--seed 0] [--quick]
     [--json OUT.json] [--plots DIR]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from fss_sat.evaluation.speed import SpeedConfig, plot_speed, quick_config, run_speed, speed_table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", default=None, help="comma list: domain/pNN, domain:N or gripper-ipc:N ('' for none)")
    ap.add_argument("--curve", default=None, help="the cost curve's tasks ('' for none)")
    ap.add_argument("--frames", type=int, default=None, help="single-frame calls per sampler and task (default 200, --quick 30)")
    ap.add_argument("--batch", type=int, default=None, help="frames per batch call (default 200)")
    ap.add_argument("--repeats", type=int, default=None, help="batches per task (default 5, --quick 2)")
    ap.add_argument("--curve-frames", type=int, default=None, help="single-frame calls per curve point (default 50, --quick 15)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="fewer frames and repeats, a five-point curve")
    ap.add_argument("--json", metavar="OUT.json", help="write the rows here")
    ap.add_argument("--plots", metavar="DIR", help="write speed_curve.png here")
    args = ap.parse_args()
    cfg = quick_config() if args.quick else SpeedConfig()
    over: dict = {"seed": args.seed}
    for key in ("frames", "batch", "repeats", "curve_frames"):
        if getattr(args, key) is not None:
            over[key] = getattr(args, key)
    for key in ("tasks", "curve"):
        if getattr(args, key) is not None:
            over[key] = tuple(x.strip() for x in getattr(args, key).split(",") if x.strip())
    cfg = replace(cfg, **over)
    if args.plots and not cfg.curve:
        ap.error("--plots draws the cost curve: give --curve tasks")
    t0 = time.perf_counter()
    rows = run_speed(cfg)
    print(speed_table(rows, time.perf_counter() - t0), end="")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    if args.plots:
        print(f"wrote {plot_speed(rows, Path(args.plots) / 'speed_curve.png')}")


if __name__ == "__main__":
    main()
