"""Compile time and clause counts on large blocksworld, for both cycle encodings. Markdown table.

Run: python benchmarks/bench_compile.py [--sizes 8 12 20 30] [--repeats 3]
The co-occurrence rule is left out (it needs the reachable states, which these sizes do not allow).
"""

from __future__ import annotations

import argparse
import statistics
import time

from fss_sat.constraints.base import ConstraintConfig
from fss_sat.constraints.derive import derive_constraints
from fss_sat.encode import encode
from fss_sat.problems import generated_task


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", type=int, nargs="+", default=[8, 12, 20, 30])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--explicit-k", type=int, default=4, help="max cycle length of the explicit encoding")
    args = ap.parse_args()
    print("| blocks | features | encoding | derive (s) | encode (s) | total (s) | variables | clauses | cycle clauses |")
    print("|---:|---:|---|---:|---:|---:|---:|---:|---:|")
    for n in args.sizes:
        task = generated_task("blocksworld", n)
        for enc_name, cfg in (
            ("closure (all lengths)", ConstraintConfig(cycle_encoding="closure")),
            (f"explicit k={args.explicit_k}", ConstraintConfig(cycle_encoding="explicit", max_cycle_length=args.explicit_k)),
        ):
            d_times, e_times = [], []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                cons = derive_constraints(task, rules="static,invariants,cycles", config=cfg)
                t1 = time.perf_counter()
                enc = encode(task, cons, cfg)
                t2 = time.perf_counter()
                d_times.append(t1 - t0)
                e_times.append(t2 - t1)
            cyc = sum(n for r, n in enc.rule_sizes().items() if r.startswith("acyclic"))
            d, e = statistics.median(d_times), statistics.median(e_times)
            print(f"| {n} | {task.n_features} | {enc_name} | {d:.3f} | {e:.3f} | {d + e:.3f} | {enc.n_vars} | {len(enc.clauses)} | {cyc} |")


if __name__ == "__main__":
    main()
