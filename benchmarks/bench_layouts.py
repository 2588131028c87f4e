"""The zero-shot image estimator on every shipped domain's built-in layout, and on the IPC gripper
problem rendered from a spec: the share of atoms read right (threshold 0.5), on clean renderings
and under `CAMERA` effects, for `vision-instruct` (held items lifted) and `vision` (held items
2-4 rows above a support).

States: up to `--states` BFS-reachable states per problem (a seeded sample, in state order), or
a random walk of that length where the problem has more than 50,000 states ("walk").
"all" counts every feature; "can hold" only the features true at `:init` or added by an action
(an untyped domain has many atoms no state makes true, such as `at-robby(ball1)`, which are
trivially right).

Run: python benchmarks/bench_layouts.py [--states 200] [--seed 0]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from fss_sat import StateSpace, load_task
from fss_sat.errors import StateSpaceError
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.scenes import CAMERA, CLEAN, ImageEstimator, layout_for, render_states
from fss_sat.scenes.layout import possible_atoms

ROOT = Path(__file__).resolve().parents[1]
IPC = ROOT / "tests" / "data" / "ipc_dev" / "gripper"
IPC_SPEC = {"agent": "at-robby", "place": "at", "held": "carry", "empty": "free"}


def problems() -> list[tuple[str, object, dict | None]]:
    out: list[tuple[str, object, dict | None]] = []
    for d in sorted(p for p in (ROOT / "domains").iterdir() if (p / "domain.pddl").is_file()):
        for f in sorted(d.glob("p*.pddl")):
            out.append((f"{d.name}/{f.stem}", load_task(str(d / "domain.pddl"), str(f)), None))
    out.append(("ipc gripper/prob01 (spec)", load_task(str(IPC / "domain.pddl"), str(IPC / "prob01.pddl")), IPC_SPEC))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--states", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print("| problem | states | clean instruct | clean vision | CAMERA instruct | CAMERA vision | (can hold: clean vision / CAMERA vision) |")
    print("|---|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    for name, task, spec in problems():
        try:
            B = StateSpace.build(task, max_states=50_000).bit_matrix()
            rng = np.random.default_rng(args.seed)
            S, how = B[np.sort(rng.choice(len(B), min(args.states, len(B)), replace=False))], ""
        except StateSpaceError:
            S, how = random_walk(task, args.states, random_state=args.seed).states, " (walk)"
        layout = layout_for(task, spec)
        est = ImageEstimator(task, layout)
        can = np.isin(np.array(task.features), possible_atoms(task))
        cells, held = [], []
        for effects in (CLEAN, CAMERA):
            for instruct in (True, False):
                P = est.estimate_probabilities(render_states(task, layout, S, effects=effects, instruct=instruct, seed=args.seed + 1))
                ok = (P > 0.5) == S
                cells.append(f"{100 * ok.mean():.1f}%")
                if not instruct:
                    held.append(f"{100 * ok[:, can].mean():.1f}%")
        print(f"| {name} | {len(S)}{how} | {' | '.join(cells)} | {' / '.join(held)} |", flush=True)
    print(f"\n{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
