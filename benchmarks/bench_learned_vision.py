"""The learned image estimator (`vision-learned`) against the zero-shot one, on the same images.

Per problem: the `vision-learned` preset trains its CNN (seed 0: a 1000-frame walk from its own
generator, rendered under the effects); the bench's seed-0 test walk (`[0, 1]`, fail_prob 0.1)
is rendered once from the seed the bench draws (`[0, 3]`), and both the CNN and the zero-shot
`ImageEstimator` read those images. Printed: training seconds, the share of test frames whose
state was among the CNN's training states, and atom accuracy (P > 0.5 against the truth) over
all test frames, over those of seen states and over those of unseen states.

Run: python benchmarks/bench_learned_vision.py [--effects hard] [--frames 300]
     [--problems tables/p01,tables/p03,realrobot/p03,blocksworld/p04]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fss_sat.domain import load_task
from fss_sat.evaluation.bench import default_domains_dir, resolve_problems
from fss_sat.evaluation.learned_vision import LearnedVisionEstimator
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.scenes import ImageEstimator, render_states
from fss_sat.scenes.render import CAMERA, CLEAN, HARD


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--problems", default="tables/p01,tables/p03,realrobot/p03,blocksworld/p04")
    ap.add_argument("--effects", default="hard", choices=("clean", "camera", "hard"))
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--epochs", type=int, default=25)
    args = ap.parse_args()
    effects = {"clean": CLEAN, "camera": CAMERA, "hard": HARD}[args.effects]
    preset = LearnedVisionEstimator("vision-learned", instruct=False, effects=effects, epochs=args.epochs)
    print(f"effects {args.effects}, {args.frames} test frames, instruct=False (the vision preset's variant)")
    print("| problem | train s | seen | learned all | learned seen | learned unseen | zero-shot all | zero-shot unseen |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for ref in resolve_problems([], args.problems.split(","), default_domains_dir()):
        task = load_task(ref.domain_path, ref.problem_path)
        t0 = time.perf_counter()
        est = preset.model(task, 0)
        secs = time.perf_counter() - t0
        test = random_walk(task, args.frames, fail_prob=0.1, random_state=[0, 1]).states
        seed = int(np.random.default_rng([0, 3]).integers(0, 2**63))
        images = render_states(task, est.layout, test, effects=effects, instruct=False, seed=seed)
        seen = est.seen(test)
        acc_l = ((est.estimate_probabilities(images) > 0.5) == test).mean(axis=1)
        acc_z = ((ImageEstimator(task).estimate_probabilities(images) > 0.5) == test).mean(axis=1)

        def mean(a: np.ndarray) -> str:
            return f"{a.mean():.3f}" if a.size else "-"

        print(f"| {ref.domain}/{ref.problem} | {secs:.0f} | {seen.mean():.2f} | {mean(acc_l)} | {mean(acc_l[seen])} | "
              f"{mean(acc_l[~seen])} | {mean(acc_z)} | {mean(acc_z[~seen])} |", flush=True)


if __name__ == "__main__":
    main()
