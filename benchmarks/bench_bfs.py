"""BFS enumeration time for the larger shipped problems. Prints a markdown table.

Run: python benchmarks/bench_bfs.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from fss_sat import StateSpace, load_task

ROOT = Path(__file__).resolve().parents[1] / "domains"
PROBLEMS = [
    ("blocksworld", "p06"), ("blocksworld", "p07"), ("blocksworld", "p08"),
    ("tables", "p04"), ("realrobot", "p03"), ("gripper", "p03"), ("hanoi", "p05"), ("containers", "p05"),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print("| problem | features | ground actions | states | BFS median (s) |")
    print("|---|---:|---:|---:|---:|")
    for d, p in PROBLEMS:
        task = load_task(ROOT / d / "domain.pddl", ROOT / d / f"{p}.pddl")
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            space = StateSpace.build(task, max_states=5_000_000)
            times.append(time.perf_counter() - t0)
        print(f"| {d}/{p} | {task.n_features} | {len(task.actions)} | {len(space)} | {statistics.median(times):.3f} |")


if __name__ == "__main__":
    main()
