"""The image estimator against the synthetic one: calibration, correlated errors, broken constraints.

For tables p03 and realrobot p03 and the presets vlm, vlm-instruct (synthetic noise on log-odds)
and vision, vision-instruct (rendered images read by the zero-shot `ImageEstimator`), on the
same random-walk test states:
- per predicate: atom error rate and expected calibration error (10 equal-width bins of P,
  the frequency-weighted mean |mean P - frequency of true|), and a reliability table pooled over
  predicates (`--plots DIR` draws the curves per predicate);
- error correlation: the mean Pearson correlation of the error indicators (thresholded at 0.5)
  of two atoms that share an object, against two atoms that share none;
- the share of erroneous frames whose thresholded state is invalid (not BFS-reachable), i.e.
  whose errors break a constraint, and the share of atom errors inside such frames.

Run: python benchmarks/bench_vision.py [--frames 600] [--plots benchmarks/figures]
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

from fss_sat.domain import load_task
from fss_sat.evaluation.bench import _noise_model, default_domains_dir, resolve_problems
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.statespace import StateSpace

PRESETS = ("vlm", "vlm-instruct", "vision", "vision-instruct")
BINS = np.linspace(0.0, 1.0, 11)


def calibration(P: np.ndarray, Y: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(ECE, bin mean P, bin frequency of true, bin counts) over the flattened entries."""
    p, y = P.ravel(), Y.ravel().astype(float)
    k = np.clip(np.digitize(p, BINS) - 1, 0, len(BINS) - 2)
    n = np.bincount(k, minlength=len(BINS) - 1)
    mp = np.bincount(k, weights=p, minlength=len(BINS) - 1) / np.maximum(n, 1)
    fy = np.bincount(k, weights=y, minlength=len(BINS) - 1) / np.maximum(n, 1)
    ece = float((n * np.abs(mp - fy)).sum() / max(1, n.sum()))
    return ece, mp, fy, n


def objects_of(atom: str) -> set[str]:
    return set(atom[atom.index("(") + 1 : -1].split(",")) if "(" in atom else set()


def error_correlation(task, E: np.ndarray) -> tuple[float, float]:
    """Mean correlation of error indicators for atom pairs sharing an object, and for the rest."""
    same, other = [], []
    var = E.std(axis=0) > 0
    C = np.corrcoef(E[:, var].T.astype(float)) if var.sum() > 1 else np.zeros((0, 0))
    idx = np.flatnonzero(var)
    for a, b in itertools.combinations(range(len(idx)), 2):
        fa, fb = task.features[idx[a]], task.features[idx[b]]
        (same if objects_of(fa) & objects_of(fb) else other).append(C[a, b])
    return (float(np.mean(same)) if same else float("nan")), (float(np.mean(other)) if other else float("nan"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=600)
    ap.add_argument("--problems", default="tables/p03,realrobot/p03")
    ap.add_argument("--plots", default=None, help="write reliability curves (PNG) here")
    args = ap.parse_args()
    t0 = time.perf_counter()
    refs = resolve_problems([], args.problems.split(","), default_domains_dir())
    print("| problem | estimator | atom error | frames with an error | invalid / erroneous frames | atom errors in invalid frames "
          "| ECE | error corr. (atoms sharing an object / not) |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    per_pred: list[str] = []
    curves: dict[tuple[str, str], dict[str, tuple]] = {}
    for ref in refs:
        task = load_task(ref.domain_path, ref.problem_path)
        space = StateSpace.build(task)
        Y = random_walk(task, args.frames, fail_prob=0.1, random_state=[9, 1]).states
        for name in PRESETS:
            P = _noise_model(name, task).probabilities(task, Y, [9, 3], estimator_seed=9)
            T = P > 0.5
            E = T != Y
            wrong = E.any(axis=1)
            invalid = space.indices_of(T) < 0
            ece, *_ = calibration(P, Y)
            same, other = error_correlation(task, E)
            share = float((invalid & wrong).sum() / max(1, wrong.sum()))
            in_invalid = float(E[invalid].sum() / max(1, E.sum()))
            print(f"| {ref.domain}/{ref.problem} | {name} | {E.mean():.3f} | {wrong.mean():.2f} | {share:.2f} | {in_invalid:.2f} "
                  f"| {ece:.3f} | {same:+.3f} / {other:+.3f} |")
            preds = sorted({f.split("(")[0] for f in task.features})
            for pred in preds:
                cols = [k for k, f in enumerate(task.features) if f.split("(")[0] == pred]
                e, mp, fy, n = calibration(P[:, cols], Y[:, cols])
                curves.setdefault((ref.domain, pred), {})[name] = (mp, fy, n)
                per_pred.append(f"| {ref.domain}/{ref.problem} | {pred} | {name} | {E[:, cols].mean():.3f} | {e:.3f} | "
                                + " ".join(f"{m:.2f}:{f:.2f}" if c else "–" for m, f, c in zip(mp, fy, n)) + " |")
    print("\n### Per predicate (reliability: mean P : frequency of true, per bin of P from 0 to 1)\n")
    print("| problem | predicate | estimator | atom error | ECE | reliability bins |")
    print("|---|---|---|---:|---:|---|")
    print("\n".join(per_pred))
    if args.plots:
        write_reliability(curves, args.plots)
    print(f"\ntotal {time.perf_counter() - t0:.1f} s")


def write_reliability(curves: dict, out_dir: str) -> None:
    """One PNG per (domain, predicate): the four presets' reliability curves."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    root = Path(out_dir)
    root.mkdir(parents=True, exist_ok=True)
    for (domain, pred), by in curves.items():
        fig, ax = plt.subplots(figsize=(4, 4))
        ax.plot([0, 1], [0, 1], color="grey", lw=0.8, ls="--")
        for name, (mp, fy, n) in by.items():
            ok = n > 0
            ax.plot(mp[ok], fy[ok], marker="o", ms=3, label=name)
        ax.set_xlabel("predicted P(true)")
        ax.set_ylabel("frequency of true")
        ax.set_title(f"{domain}: {pred}")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(root / f"reliability_{domain}_{pred}.png", dpi=90, metadata={"Software": None})
        plt.close(fig)


if __name__ == "__main__":
    main()
