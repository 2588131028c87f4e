"""The matching tier on the IPC development set: where the default MaxSAT portfolio takes it (no
circuit fits), its states against the solver route's (`MaxSatSampler(portfolio=False)`).

For every problem of `tests/data/ipc_dev` up to `--max-features` features whose portfolio has a
matching tier and no circuit: 8 noisy frames (log-odds N(0, 2.5)) and two constant ones (every
atom 0.2, every atom 0.8), each answered by both routes with the same per-frame `--timeout`.
A row counts the frames where the portfolio's state scores below the solver's proven optimum
(`worse`: must be 0), the timeouts of each route, whether every state is valid, and the
matching tier's tally (frames tried, frames it gave up on and handed to the solver).

Run: python benchmarks/bench_matching_ipc.py [--max-features 1500] [--timeout 5]
"""

from __future__ import annotations

import argparse
import csv
import time
import warnings
from pathlib import Path

import numpy as np

from fss_sat.domain.load import load_task
from fss_sat.errors import FssSatError
from fss_sat.samplers import MaxSatSampler

ROOT = Path(__file__).resolve().parents[1] / "tests" / "data" / "ipc_dev"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--max-features", type=int, default=1500)
    ap.add_argument("--timeout", type=float, default=5.0)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    print("| problem | features | worse | timeouts portfolio / solver | valid | tried / gave up | s |")
    print("|---|---:|---:|---|---|---|---:|")
    worse_total = frames = 0
    for r in csv.DictReader(open(ROOT / "MANIFEST.tsv"), delimiter="\t"):
        d = ROOT / r["dir"]
        try:
            t = load_task(d / r["domain"], d / r["problem"])
        except FssSatError:
            continue
        if not 2 <= t.n_features <= args.max_features:
            continue
        t0 = time.perf_counter()
        m = MaxSatSampler(t, timeout=args.timeout).fit()
        if m._matching is None or m._circuit is not None:
            continue
        ref = MaxSatSampler(t, portfolio=False, timeout=args.timeout).fit()
        rng = np.random.default_rng(0)
        P = np.concatenate([1 / (1 + np.exp(-rng.normal(0, 2.5, (8, t.n_features)))),
                            np.full((1, t.n_features), 0.2), np.full((1, t.n_features), 0.8)])
        a, ra = m.predict_with_result(P)
        b, rb = ref.predict_with_result(P)
        W = m.integer_weights(P)
        worse = int((((W * a).sum(1) < (W * b).sum(1)) & ~rb.timed_out).sum())
        worse_total += worse
        frames += len(P)
        valid = all(m.satisfies(x) for x in a)
        tried, gave_up = m._matching_tally
        print(f"| {r['dir']} | {t.n_features} | {worse} | {int(ra.timed_out.sum())} / {int(rb.timed_out.sum())} | "
              f"{'yes' if valid else 'NO'} | {tried} / {gave_up} | {time.perf_counter() - t0:.1f} |", flush=True)
    print(f"\n{frames} frames, {worse_total} worse than the solver's proven optimum")


if __name__ == "__main__":
    main()
