"""How much the transition function adds: per-frame vs temporal estimation as noise grows.

Ground truth: random walks (`fail_prob` 0.2) with a few *resets*: at random frames the world
jumps to another reachable state (a person moved items) while the robot reports the action it
tried; the walk goes on from there. Frames are noisy estimator outputs (`noisy_frames`: log-odds
+-2 around the truth plus Gaussian noise of growing sigma).

Methods, on the same frames:
- `threshold`: raw p cut at 0.5 (the unconstrained estimator);
- `per-frame MaxSAT`: `MaxSatSampler` (CP-SAT), PR-AUC from per-frame exact marginals;
- `temporal exact (Viterbi)`: `TemporalSampler` exact MAP sequence with the actions (offline:
  it sees future frames; PR-AUC from the exact smoothing marginals, forward-backward);
- `temporal exact (online)`: the streaming estimate (`update`: the last state of the prefix
  MAP; causal; PR-AUC from the exact filtering marginals);
- `temporal exact, no actions`: Viterbi with every action unknown (dynamics only; smoothing);
- `temporal fixed-lag MaxSAT (k)`: the sliding-window MaxSAT MAP with the actions (frame t is
  fixed by the window starting at t); it has no marginals, so its PR-AUC (marked *) scores its
  0/1 states.
Metrics (fluent features, dead atoms excluded): micro PR-AUC, exact match, validity.
Then: exact match in the 5 frames after each reset, for several `p_reset`.

Run: python benchmarks/bench_temporal.py [--frames 60] [--seeds 5] [--windows 4,8] [--quick]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from sklearn.metrics import average_precision_score

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_samplers import noisy_frames  # noqa: E402

from fss_sat.evaluation.trajectories import random_walk  # noqa: E402
from fss_sat.problems import generated_task  # noqa: E402
from fss_sat.samplers import ExactSampler, MaxSatSampler  # noqa: E402
from fss_sat.statespace import StateSpace  # noqa: E402
from fss_sat.temporal import TemporalSampler, TransitionModel  # noqa: E402

SETUPS = [("tables", (5, 4)), ("blocksworld", (5,))]
QUICK_SETUPS = [("tables", (4, 3)), ("blocksworld", (4,))]
SIGMAS = (1.0, 2.0, 3.0, 4.0)
RECOVERY = 5  # frames after a reset scored for recovery


def walk_with_resets(task, space: StateSpace, n: int, n_resets: int, rng: np.random.Generator):
    """(states T x F, actions, reset frames): a random walk whose state jumps at `n_resets` frames.

    At a reset frame the robot still reports an action it tried (applicable in the old state),
    but the world is a uniformly drawn other reachable state; the walk continues from it."""
    X = space.bit_matrix()
    cuts = np.sort(rng.choice(np.arange(5, n - RECOVERY), size=n_resets, replace=False)) if n_resets else []
    bounds = [0, *cuts, n]
    states, actions = [], []
    start = None
    for seg, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:])):
        w = random_walk(task, hi - lo, fail_prob=0.2, random_state=rng, start=start)
        acts = list(w.actions)
        if seg:
            prev = states[-1]
            app = [k for k, a in enumerate(task.actions) if a in task.applicable(prev)]
            acts[0] = int(rng.choice(app)) if app else None
        states.extend(w.states)
        actions.extend(acts)
        if hi < n:
            cur = w.states[-1]
            others = np.flatnonzero(~(X == cur).all(axis=1))
            start = X[others[rng.integers(others.size)]]
    return np.array(states), actions, list(cuts)


def micro_pr_auc(Y: np.ndarray, S: np.ndarray, live: np.ndarray) -> float:
    return float(average_precision_score(Y[:, live].ravel(), S[:, live].ravel()))


def evaluate(name, Y, X, S, space, cuts, ms, out, key):
    exact = (X == Y).all(axis=1)
    rec = [exact[c : c + RECOVERY].mean() for c in cuts]
    out.setdefault(key, {})[name] = {
        "auc": S,
        "exact": exact.mean(),
        "valid": space.contains_many(X).mean(),
        "recovery": float(np.mean(rec)) if rec else float("nan"),
        "ms": ms,
    }


def run_setup(domain, size, args, rows, recovery_rows):
    task = generated_task(domain, *size)
    space = StateSpace.build(task)
    live = space.bit_matrix().any(axis=0)
    label = f"{domain} {'x'.join(map(str, size))} (F={task.n_features}, S={len(space)})"
    model = TransitionModel(p_success=0.8, p_reset=args.p_reset)
    per_frame = MaxSatSampler(task, backend="cpsat", timeout=10.0).fit()
    per_frame_exact = ExactSampler(task).fit(space=space)
    tex = TemporalSampler(task, model=model).fit(space=space)
    tex_na = TemporalSampler(task, model=model).fit(space=space)
    tfl = {k: TemporalSampler(task, model=model, method="maxsat", window=k, backend=args.backend).fit() for k in args.windows}
    recov_models = {r: TemporalSampler(task, model=TransitionModel(p_success=0.8, p_reset=r)).fit(space=space) for r in args.recovery_resets}
    for sigma in SIGMAS:
        acc: dict[str, dict[str, list]] = {}
        rec_acc: dict[str, list] = {}
        for seed in range(args.seeds):
            rng = np.random.default_rng([seed, int(sigma * 10)])
            Y, actions, cuts = walk_with_resets(task, space, args.frames, args.resets, rng)
            P = noisy_frames(Y, rng, sigma=sigma)
            res: dict = {}
            t0 = time.perf_counter()
            Xt = P >= 0.5
            evaluate("threshold (raw p)", Y, Xt, P, space, cuts, (time.perf_counter() - t0) * 1e3 / len(P), res, 0)
            t0 = time.perf_counter()
            Xp = per_frame.predict(P)
            ms = (time.perf_counter() - t0) * 1e3 / len(P)
            evaluate("per-frame MaxSAT", Y, Xp, per_frame_exact.predict_proba(P), space, cuts, ms, res, 0)
            t0 = time.perf_counter()
            Xv = tex.predict_sequence(P, actions)
            ms = (time.perf_counter() - t0) * 1e3 / len(P)
            Mf = tex.filter_marginals(P, actions)
            evaluate("temporal exact (Viterbi)", Y, Xv, tex.smooth_marginals(P, actions), space, cuts, ms, res, 0)
            tex.restart()
            t0 = time.perf_counter()
            Xo = np.array([tex.update(P[k], actions[k]) for k in range(len(P))])
            ms = (time.perf_counter() - t0) * 1e3 / len(P)
            evaluate("temporal exact (online)", Y, Xo, Mf, space, cuts, ms, res, 0)
            t0 = time.perf_counter()
            Xn = tex_na.predict_sequence(P)
            ms = (time.perf_counter() - t0) * 1e3 / len(P)
            evaluate("temporal exact, no actions", Y, Xn, tex_na.smooth_marginals(P), space, cuts, ms, res, 0)
            for k, smp in tfl.items():
                t0 = time.perf_counter()
                Xm = smp.predict_sequence(P, actions)
                ms = (time.perf_counter() - t0) * 1e3 / len(P)
                evaluate(f"temporal fixed-lag MaxSAT (k={k})", Y, Xm, Xm.astype(float), space, cuts, ms, res, 0)
            for name, r in res[0].items():
                d = acc.setdefault(name, {"Y": [], "S": [], "exact": [], "valid": [], "recovery": [], "ms": []})
                d["Y"].append(Y)
                d["S"].append(r["auc"])
                for k in ("exact", "valid", "recovery", "ms"):
                    d[k].append(r[k])
            for r, smp in recov_models.items():
                Xr = smp.predict_sequence(P, actions)
                smp.restart()
                Xro = np.array([smp.update(P[k], actions[k]) for k in range(len(P))])
                for mode, Z in (("Viterbi", Xr), ("online", Xro)):
                    ok = (Z == Y).all(axis=1)
                    rec_acc.setdefault(f"{mode}|{r}", []).extend(ok[c : c + RECOVERY].mean() for c in cuts)
        for name, d in acc.items():
            auc = micro_pr_auc(np.vstack(d["Y"]), np.vstack(d["S"]), live)
            rows.append((label, sigma, name, auc, np.mean(d["exact"]), np.mean(d["valid"]), np.nanmean(d["recovery"]), np.mean(d["ms"])))
        for k, v in rec_acc.items():
            mode, r = k.split("|")
            recovery_rows.append((label, sigma, mode, float(r), float(np.mean(v))))
        print(f"  done {label} sigma={sigma}", file=sys.stderr, flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--resets", type=int, default=2, help="world jumps per sequence")
    ap.add_argument("--p-reset", type=float, default=0.01)
    ap.add_argument("--windows", default="4,8", help="fixed-lag MaxSAT windows, comma-separated ('' for none)")
    ap.add_argument("--backend", default="cpsat", choices=("cpsat", "rc2"))
    ap.add_argument("--quick", action="store_true", help="small problems, 30 frames, 2 seeds")
    args = ap.parse_args()
    args.recovery_resets = (0.0, 0.001, 0.01, 0.05)
    args.windows = [int(k) for k in args.windows.split(",") if k.strip()]
    setups = QUICK_SETUPS if args.quick else SETUPS
    if args.quick:
        args.frames, args.seeds = 30, 2
    rows: list[tuple] = []
    recovery_rows: list[tuple] = []
    for domain, size in setups:
        run_setup(domain, size, args, rows, recovery_rows)
    print(
        f"frames {args.frames} x seeds {args.seeds} per cell, {args.resets} resets per sequence, "
        f"p_success 0.8, p_reset {args.p_reset}, noise margin 2, fixed-lag backend {args.backend}\n"
    )
    methods = list(dict.fromkeys(r[2] for r in rows))
    labels = list(dict.fromkeys(r[0] for r in rows))
    for metric, col, fmt in (("exact match", 4, "{:.3f}"), ("micro PR-AUC", 3, "{:.3f}"), ("validity", 5, "{:.3f}"),
                             ("exact match in the 5 frames after a reset", 6, "{:.3f}"), ("ms per frame", 7, "{:.2f}")):
        print(f"### {metric}\n")
        print("| problem | method | " + " | ".join(f"sigma {s:g}" for s in SIGMAS) + " |")
        print("|---|---|" + "---:|" * len(SIGMAS))
        for lab in labels:
            for m in methods:
                cells = [next((fmt.format(r[col]) for r in rows if r[0] == lab and r[2] == m and r[1] == s), "") for s in SIGMAS]
                star = "*" if metric == "micro PR-AUC" and "fixed-lag" in m else ""
                print(f"| {lab} | {m}{star} | " + " | ".join(cells) + " |")
        print()
    print("### reset recovery: exact match in the 5 frames after a reset, temporal exact with actions\n")
    print("| problem | estimate | p_reset | " + " | ".join(f"sigma {s:g}" for s in SIGMAS) + " |")
    print("|---|---|---:|" + "---:|" * len(SIGMAS))
    for lab in labels:
        for mode in ("Viterbi", "online"):
            for r in args.recovery_resets:
                cells = [next((f"{x[4]:.3f}" for x in recovery_rows if x[0] == lab and x[2] == mode and x[3] == r and x[1] == s), "") for s in SIGMAS]
                print(f"| {lab} | {mode} | {r:g} | " + " | ".join(cells) + " |")
    print("\n* fixed-lag MaxSAT has no marginals: its PR-AUC scores its 0/1 states.")


if __name__ == "__main__":
    main()
