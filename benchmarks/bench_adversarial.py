"""Per-frame latency on adversarial frame families: the default sampler against greedy.

Families (`fss_sat.evaluation.adversarial`): every atom at 0, 0.01, 0.1, 0.5 or 0.9; uniform
random; noisy views of random-walk states at sigma 1, 2, 4; a noisy view of a state of another
problem of the same domain. For each problem and family prints a markdown row: greedy's median
ms per frame (fitted on 2,000 random-walk states) and the default `MaxSatSampler`'s (the portfolio: fast path, circuit, CP-SAT
with `cycles="auto"`) median / p99 / max ms, its timeouts at `--timeout` and the largest gap
bound reported. A family's frames are solved one `predict` call each, in order; repeated
frames (the constant families) are answered from the sampler's memory after the first, so
their max is the first solve. `--modes` adds rows for other acyclicity
encodings (`cpsat:lazy`, `cpsat:levels`, `rc2:eager`, ...), measured in the same run.

Run: python benchmarks/bench_adversarial.py [--frames 10] [--quick] [--timeout 10] [--modes cpsat:lazy,cpsat:levels]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fss_sat.evaluation.adversarial import FAMILIES, family_frames
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.problems import generated_task
from fss_sat.samplers import GreedyCoocSampler, MaxSatSampler

SETUPS = [
    ("blocksworld", (6,), (5,)), ("blocksworld", (8,), (7,)), ("blocksworld", (12,), (11,)),
    ("blocksworld", (20,), (19,)), ("blocksworld", (30,), (29,)),
    ("tables", (8, 6), (7, 6)), ("tables", (20, 10), (19, 10)), ("gripper", (20,), (19,)),
]
QUICK = [("blocksworld", (6,), (5,)), ("blocksworld", (8,), (7,)), ("tables", (8, 6), (7, 6))]


def per_frame_ms(sampler, P: np.ndarray) -> tuple[np.ndarray, int, float]:
    """Milliseconds per frame (one `predict` call each), timeouts and the largest gap bound."""
    ms = np.zeros(len(P))
    timeouts, gap = 0, 0.0
    for i in range(len(P)):
        t0 = time.perf_counter()
        sampler.predict(P[i : i + 1])
        ms[i] = (time.perf_counter() - t0) * 1e3
        res = getattr(sampler, "result_", None)
        if res is not None:
            timeouts += res.n_timed_out
            gap = max(gap, float(np.max(res.gap_bound)) if res.gap_bound is not None else 0.0)
    return ms, timeouts, gap


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=10, help="frames per family")
    ap.add_argument("--quick", action="store_true", help="3 small problems, 3 frames per family")
    ap.add_argument("--timeout", type=float, default=10.0, help="MaxSAT seconds per frame (the default)")
    ap.add_argument("--modes", default="", help="extra backend:cycles rows, e.g. cpsat:lazy,cpsat:levels,rc2:eager")
    ap.add_argument("--only", default="", help="comma list of problems to run, e.g. blocksworld-8,tables-8x6")
    args = ap.parse_args()
    frames = 3 if args.quick else args.frames
    modes = [m.split(":") for m in args.modes.split(",") if m]
    print("| problem | F | family | greedy ms (median) | sampler | median / p99 / max ms | timeouts | max gap bound (nats) |")
    print("|---|---:|---|---:|---|---|---:|---:|")
    summary: list[str] = []
    for domain, size, other_size in QUICK if args.quick else SETUPS:
        label = f"{domain}-{'x'.join(map(str, size))}"
        if args.only and label not in args.only.split(","):
            continue
        t, o = generated_task(domain, *size), generated_task(domain, *other_size)
        greedy = GreedyCoocSampler(t).fit(random_walk(t, 2000, random_state=1).states)  # its co-occurrence reference
        samplers = [("default", MaxSatSampler(t, timeout=args.timeout).fit())]
        samplers += [(f"{b}, {c}", MaxSatSampler(t, backend=b, cycles=c, timeout=args.timeout).fit()) for b, c in modes]
        per_family: dict[str, tuple[np.ndarray, int]] = {}
        greedy_worst = 0.0
        for family in FAMILIES:
            P = family_frames(t, family, frames, seed=0, other=o)
            g, _, _ = per_frame_ms(greedy, P)
            greedy_worst = max(greedy_worst, float(np.median(g)))
            for name, s in samplers:
                ms, timeouts, gap = per_frame_ms(s, P)
                if name == "default":
                    per_family[family] = (ms, timeouts)
                print(f"| {label} | {t.n_features} | {family} | {np.median(g):.3f} | {name} "
                      f"| {np.median(ms):.1f} / {np.percentile(ms, 99):.1f} / {ms.max():.1f} | {timeouts} | {gap:.3g} |",
                      flush=True)
        summary.append(summary_row(label, t.n_features, greedy_worst, per_family))
    print()
    print("| problem | F | greedy ms (median, worst family) | default median ms: all frames / best family / worst family "
          "| worst p99 ms | max ms | timeouts | families that time out |")
    print("|---|---:|---:|---|---:|---:|---:|---|")
    for row in summary:
        print(row)


def summary_row(label: str, n_features: int, greedy_worst: float, per_family: dict[str, tuple[np.ndarray, int]]) -> str:
    """One markdown row over the default sampler's families (frames pooled for the overall median)."""
    every = np.concatenate([ms for ms, _ in per_family.values()])
    medians = [float(np.median(ms)) for ms, _ in per_family.values()]
    p99 = max(float(np.percentile(ms, 99)) for ms, _ in per_family.values())
    timeouts = sum(n for _, n in per_family.values())
    stalled = ", ".join(f for f, (_, n) in per_family.items() if n) or "–"
    return (f"| {label} | {n_features} | {greedy_worst:.2f} | {np.median(every):.1f} / {min(medians):.1f} / {max(medians):.1f} "
            f"| {p99:.1f} | {every.max():.1f} | {timeouts} of {every.size} | {stalled} |")


if __name__ == "__main__":
    main()
