"""Active querying through the real s3e 0.5.0 estimator: prompts per frame against s3e's own
all-atoms estimate, on single frames and on a video.

The VLM is the tests' offline backend (`tests/offline_vlm.py`: answers at logit +-2 plus
N(0, 1) noise, seeded per scene and prompt), so the run needs s3e (`pip install 'fss_sat[s3e]'`)
and a checkout. Per problem the observation model is fitted on 6 calibration scenes with
known states (`tests/test_s3e_active.fitted_observation`). Agreement is with the all-atoms
constrained state, `ce.estimate(images, predicates=estimator.predicates)`.

- single frames: frame k shows reachable state k; uniform prior over the valid states;
- video: a random walk from `:init` (one action or none per frame), `previous=` the last
  frame's estimate.

Run: python benchmarks/bench_active_s3e.py [--frames 100] [--problems tables/p03,hanoi/p03,blocksworld/p03]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from offline_vlm import scene  # noqa: E402  (the tests' offline VLM backend)
from test_s3e_active import PROBLEMS, estimator, fitted_observation, walk_truths  # noqa: E402

from fss_sat.adapters import ConstrainedEstimator  # noqa: E402


def single_frames(domain: str, problem: str, frames: int, policy: str, obs) -> tuple[float, float, float]:
    agree = prompts = default = 0
    for k in range(frames):
        est, vlm = estimator(domain, problem, k=k)
        ce = ConstrainedEstimator(est)
        everything = ce.estimate(scene(k), predicates=est.predicates).state
        before = len(vlm.asked)
        ce.estimate(scene(k))
        default += len(vlm.asked) - before
        r = ce.estimate_active(scene(k), observation=obs, random_state=k, policy=policy)
        agree += r.state == everything
        prompts += r.prompts
    return default / frames, prompts / frames, agree / frames


def video(domain: str, problem: str, frames: int, policy: str, obs) -> tuple[float, float]:
    est, vlm = estimator(domain, problem)
    ce = ConstrainedEstimator(est)
    prev, agree, prompts = None, 0, 0
    for k, state in enumerate(walk_truths(domain, problem, frames, seed=1)):
        vlm.state = state
        everything = ce.estimate(scene(k), predicates=est.predicates).state
        r = ce.estimate_active(scene(k), observation=obs, previous=prev, random_state=k, policy=policy)
        agree += r.state == everything
        prompts += r.prompts
        prev = r.state
    return prompts / frames, agree / frames


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--problems", default=",".join(f"{d}/{p}" for d, p in PROBLEMS))
    ap.add_argument("--policies", default="eig,uncertainty")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    problems = [tuple(x.split("/")) for x in args.problems.split(",")]
    t0 = time.perf_counter()
    print("single frames (uniform prior)\n")
    print("| policy | problem | s3e prompts | default estimate | active | ratio | agreement |")
    print("|---|---|---:|---:|---:|---:|---:|")
    video_rows = []
    for policy in args.policies.split(","):
        for domain, problem in problems:
            obs = fitted_observation(domain, problem)
            n = len(estimator(domain, problem)[0].predicates)
            default, prompts, agree = single_frames(domain, problem, args.frames, policy, obs)
            print(f"| {policy} | {domain}/{problem} | {n} | {default:.1f} | {prompts:.2f} | {prompts / n:.3f} | {agree:.3f} |",
                  flush=True)
            vp, va = video(domain, problem, args.frames, policy, obs)
            video_rows.append(f"| {policy} | {domain}/{problem} | {n} | {vp:.2f} | {vp / n:.3f} | {va:.3f} |")
    print("\nvideo (previous frame's estimate as the prior)\n")
    print("| policy | problem | s3e prompts | active | ratio | agreement |")
    print("|---|---|---:|---:|---:|---:|")
    print("\n".join(video_rows))
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
