"""The previous-frame prior's `escape`: what a wrong previous state costs, and what a right one saves.

For each problem and escape: 60 frames whose previous state is drawn at random (a wrong
prior: agreement with the all-atoms state, prompts per frame), and an 80-frame random walk
with the last frame's decoded state as the prior (the video case). The VLM answers as the
observation model (logit +-2, spread 1) says; `target` 0.95, policy `eig`. The all-atoms state
comes from brute force over the BFS states (`tests/test_querying.all_atoms_state`).

Run: python benchmarks/bench_prior_escape.py [--problems tables/p03,blocksworld/p03] [--escapes 0.05,0.2,0.5]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from conftest import space  # noqa: E402
from test_querying import all_atoms_state, ask_from, setup, walk  # noqa: E402

from fss_sat.querying import ObservationModel, TransitionPrior, active_query  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", default="tables/p03,blocksworld/p03")
    ap.add_argument("--escapes", default="0.05,0.2,0.5")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    obs = ObservationModel(2.0, -2.0, 1.0)
    t0 = time.perf_counter()
    print("| problem | escape | wrong previous: agreement | prompts | video: agreement | prompts |")
    print("|---|---:|---:|---:|---:|---:|")
    for item in args.problems.split(","):
        domain, problem = item.split("/")
        t, circuit, open_ = setup(domain, problem)
        M = space(domain, problem).bit_matrix()
        for esc in (float(e) for e in args.escapes.split(",")):
            rng = np.random.default_rng(9)
            hits, asked = 0, []
            for k in range(60):
                x, far = M[rng.integers(len(M))], M[rng.integers(len(M))]
                p = obs.sample(x, rng)
                r = active_query(circuit, ask_from(p), open_, observation=obs,
                                 prior=TransitionPrior.after(t, far, escape=esc), random_state=k)
                hits += np.array_equal(r.bits, all_atoms_state(t, p, open_))
                asked.append(len(r.queried))
            rng = np.random.default_rng(8)
            prev, agree, vid = None, [], []
            for k, x in enumerate(walk(t, rng, 80)):
                p = obs.sample(x, rng)
                prior = None if prev is None else TransitionPrior.after(t, prev, escape=esc)
                r = active_query(circuit, ask_from(p), open_, observation=obs, prior=prior, random_state=k)
                agree.append(np.array_equal(r.bits, all_atoms_state(t, p, open_)))
                vid.append(len(r.queried))
                prev = r.bits
            print(f"| {item} | {esc:g} | {hits / 60:.2f} | {np.mean(asked):.1f} | {np.mean(agree):.2f} | {np.mean(vid[1:]):.2f} |",
                  flush=True)
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
