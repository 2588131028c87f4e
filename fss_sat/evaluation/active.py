"""The benchmark behind `fss-sat bench --active`: how many prompts active querying saves.

s3e's all-atoms estimate asks one prompt per ground atom, static atoms included. Active
querying (`fss_sat.querying.active_query`) asks only the open atoms (those the constraints do
not fix), one at a time, and stops once the predicted all-atoms constrained state is likely
enough. This module measures what that costs against asking everything.

For each problem x estimator preset x seed it takes the benchmark's frames
(`fss_sat.evaluation.bench.seed_frames`: the synthetic estimator is the VLM stand-in, and
asking atom j of a frame reveals that frame's precomputed P(true) for j). It fits an
`ObservationModel` on the *training* frames (open atoms' probabilities against their truth:
calibration data, never the test frames), decodes each test frame's all-atoms constrained
state (the circuit's MAP over the full row), and runs one `active_query` per frame, policy and
target, with a random state drawn from (seed, frame index), shared by every policy and target.
Each run has a prior (`priors`): "uniform" over the valid states (every frame on its own), or
"previous": the test frames are one walk, one action or none apart, so frame i's prior is the
`TransitionPrior` of the state decoded for frame i - 1 (a video; the first frame is uniform).

A row pools the frames of all seeds per (problem, estimator, prior, policy, target): `prompts` (mean
per frame) and `ratio` (to s3e's all-atoms count), `agreement` (frames whose decoded state is
the all-atoms one), `validity` (judged by BFS reachability, an oracle independent of the
circuit; the complete constraint set for problems too large to enumerate), `exact_match`
(decoded state = true state), `pr_auc` (micro PR-AUC over the non-dead atoms of the exact
constrained marginals given only the answers asked, each weighted by the observation model's
log-likelihood ratio) against `pr_auc_all` (the same marginals given every open atom's
answer), the mean stopping `confidence` and `seconds_per_frame`. One more row per (problem,
estimator), policy "all atoms", is the baseline: every prompt s3e sends, agreement 1.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fss_sat.errors import InputError
from fss_sat.evaluation.bench import ProblemRef

DEFAULT_ACTIVE_PROBLEMS: tuple[str, ...] = ("tables/p03", "hanoi/p03", "blocksworld/p03")
DEFAULT_POLICIES: tuple[str, ...] = ("eig", "uncertainty")
DEFAULT_TARGETS: tuple[float, ...] = (0.8, 0.9, 0.95, 0.99)
PRIORS: tuple[str, ...] = ("uniform", "previous")
ALL_ATOMS = "all atoms"  # the baseline rows' policy

#: the keys of every row, in order (the table's columns and the `--json` objects)
ACTIVE_KEYS: tuple[str, ...] = (
    "domain", "problem", "estimator", "prior", "policy", "target", "features", "open_atoms", "all_atoms_prompts",
    "prompts", "ratio", "agreement", "validity", "exact_match", "pr_auc", "pr_auc_all", "confidence",
    "seconds_per_frame", "frames",
)


@dataclass(frozen=True, slots=True)
class ActiveBenchConfig:
    """One active-querying benchmark run. `estimators` holds preset names or `NoiseModel`s."""

    problems: tuple[ProblemRef, ...]
    estimators: tuple[Any, ...] = ("vlm",)
    policies: tuple[str, ...] = DEFAULT_POLICIES
    priors: tuple[str, ...] = PRIORS
    targets: tuple[float, ...] = DEFAULT_TARGETS
    seeds: tuple[int, ...] = (0, 1)
    frames: int = 100
    train_frames: int = 1000
    fail_prob: float = 0.1
    threshold: float = 0.5
    samples: int = 128  # posterior draws per question (`active_query`'s `samples`)
    max_states: int = 200_000


def s3e_prompts(task) -> int:
    """The prompts s3e's all-atoms estimate sends for one frame: one per ground atom, the
    static groundings included (s3e's `ground_predicates` count)."""
    from fss_sat.adapters.states import _static_groundings

    return len(_static_groundings(task)) + task.n_features


def frame_seed(seed: int, frame: int) -> int:
    """The `random_state` of frame `frame` of seed `seed`: a fixed function of the pair."""
    import numpy as np

    return int(np.random.SeedSequence([int(seed), int(frame)]).generate_state(1)[0])


def check_config(cfg: ActiveBenchConfig) -> None:
    """One-line `InputError`s for the knobs (the policies and targets as `active_query` checks them)."""
    from fss_sat.querying.active import check_active_args

    if not cfg.problems:
        raise InputError("no problems selected")
    for what in ("estimators", "policies", "priors", "targets", "seeds"):
        if not getattr(cfg, what):
            raise InputError(f"active bench: {what} is empty")
    for what in ("frames", "train_frames"):
        v = getattr(cfg, what)
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InputError(f"active bench: {what} must be a count >= 1, got {v!r}")
    for prior in cfg.priors:
        if prior not in PRIORS:
            raise InputError(f"unknown prior {prior!r}: choose from {', '.join(PRIORS)}")
    for p in cfg.policies:
        for t in cfg.targets:
            check_active_args(t, None, p, 1, cfg.samples)


def run_active_bench(
    cfg: ActiveBenchConfig,
    progress: Callable[[int, int | None], None] | None = None,
    status: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """The rows (see the module docstring), keys `ACTIVE_KEYS`: per (problem, estimator) the
    "all atoms" baseline, then one row per (policy, target) in the order given.

    `progress(done, total)` counts active runs (frames x seeds x policies x targets per
    problem and estimator); `status(text)` names the block being run."""
    import numpy as np

    from fss_sat.domain import load_task
    from fss_sat.evaluation import metrics as M
    from fss_sat.evaluation.bench import _noise_model, problem_oracle, seed_frames
    from fss_sat.querying import ObservationModel, TransitionPrior, active_query
    from fss_sat.samplers import CompiledSampler
    from fss_sat.samplers.base import check_threshold, log_odds

    check_config(cfg)
    t = check_threshold(cfg.threshold)
    combos = [(q, p, float(g)) for q in cfg.priors for p in cfg.policies for g in cfg.targets]
    total = len(cfg.problems) * len(cfg.estimators) * len(cfg.seeds) * cfg.frames * len(combos)
    done = 0
    if progress is not None:
        progress(0, total)
    rows: list[dict[str, Any]] = []
    for ref in cfg.problems:
        if status is not None:
            status(f"{ref.domain}/{ref.problem}: BFS and compiling")
        task = load_task(ref.domain_path, ref.problem_path)
        _, judge, keep = problem_oracle(task, cfg.max_states)
        sampler = CompiledSampler(task, threshold=t, fallback=False, max_states=cfg.max_states).fit()
        circuit = sampler.compiled_
        dead, constant = sampler.fixed_features()
        open_features = np.flatnonzero(~dead & ~constant)
        n_prompts = s3e_prompts(task)
        F = task.n_features
        for est in cfg.estimators:
            model = _noise_model(est, task)
            if status is not None:
                status(f"{ref.domain}/{ref.problem} {model.name}: active querying")
            acc: dict[Any, dict[str, list]] = {
                k: {"X": [], "S": [], "n": [], "conf": [], "sec": []} for k in [ALL_ATOMS, *combos]
            }
            truths, fulls = [], []
            for seed in cfg.seeds:
                train, test, P_train, P = seed_frames(task, model, seed, cfg.frames, cfg.train_frames, cfg.fail_prob)
                obs = ObservationModel.fit(P_train[:, open_features], train.states[:, open_features])
                t0 = time.perf_counter()
                full = circuit.map(log_odds(P, t))  # the all-atoms constrained states
                base_sec = (time.perf_counter() - t0) / len(P)
                W_all = np.zeros_like(P)
                W_all[:, open_features] = obs.log_likelihood_ratio(P[:, open_features])
                base = acc[ALL_ATOMS]
                base["X"].append(full)
                base["S"].append(circuit.marginals(W_all))
                base["n"].append(np.full(len(P), n_prompts))
                base["conf"].append(np.ones(len(P)))
                base["sec"].append(np.full(len(P), base_sec))
                truths.append(test.states)
                fulls.append(full)
                for combo in combos:
                    prior_kind, policy, target = combo
                    X = np.zeros_like(full)
                    W = np.zeros_like(P)
                    n, conf, sec = (np.zeros(len(P)) for _ in range(3))
                    for i in range(len(P)):
                        row = P[i]

                        def ask(features, row=row):
                            return [float(row[j]) for j in features]

                        t0 = time.perf_counter()
                        prior = None
                        if prior_kind == "previous" and i:
                            prior = TransitionPrior.after(task, X[i - 1])
                        run = active_query(
                            circuit, ask, open_features, threshold=t, target=target, policy=policy,
                            observation=obs, samples=cfg.samples, random_state=frame_seed(seed, i), prior=prior,
                        )
                        sec[i] = time.perf_counter() - t0
                        X[i] = run.bits
                        answered = [(j, p) for j, p in zip(run.queried, run.answers) if p is not None]
                        if answered:  # the scores: exact marginals given only the answers asked
                            js, ps = zip(*answered)
                            W[i, list(js)] = obs.log_likelihood_ratio(np.array(ps))
                        n[i], conf[i] = len(run.queried), run.confidence
                        done += 1
                        if progress is not None:
                            progress(done, total)
                    a = acc[combo]
                    a["X"].append(X)
                    a["S"].append(circuit.marginals(W))
                    a["n"].append(n)
                    a["conf"].append(conf)
                    a["sec"].append(sec)
            Y, A = np.concatenate(truths), np.concatenate(fulls)
            pr_all = M.micro_pr_auc(Y, np.concatenate(acc[ALL_ATOMS]["S"]), keep)
            for key in [ALL_ATOMS, *combos]:
                a = acc[key]
                X, S = np.concatenate(a["X"]), np.concatenate(a["S"])
                prompts = float(np.concatenate(a["n"]).mean())
                prior_kind, policy, target = (None, ALL_ATOMS, None) if key == ALL_ATOMS else key
                rows.append({
                    "domain": ref.domain,
                    "problem": ref.problem,
                    "estimator": model.name,
                    "prior": prior_kind,
                    "policy": policy,
                    "target": target,
                    "features": F,
                    "open_atoms": int(open_features.size),
                    "all_atoms_prompts": n_prompts,
                    "prompts": prompts,
                    "ratio": prompts / n_prompts,
                    "agreement": float((X == A).all(axis=1).mean()),
                    "validity": M.validity(X, judge),
                    "exact_match": M.exact_match(Y, X),
                    "pr_auc": M.micro_pr_auc(Y, S, keep),
                    "pr_auc_all": pr_all,
                    "confidence": float(np.concatenate(a["conf"]).mean()),
                    "seconds_per_frame": float(np.concatenate(a["sec"]).mean()),
                    "frames": int(X.shape[0]),
                })
    return rows


def active_table(rows: list[dict[str, Any]], seconds: float | None = None) -> str:
    """The rows as a markdown table (`ACTIVE_KEYS`), then the total wall time when given."""
    from fss_sat.evaluation.report import _fmt

    text = {"domain", "problem", "estimator", "prior", "policy"}
    lines = [
        "| " + " | ".join(ACTIVE_KEYS) + " |",
        "|" + "|".join("---" if k in text else "---:" for k in ACTIVE_KEYS) + "|",
    ]
    for r in rows:
        cells = []
        for k in ACTIVE_KEYS:
            v = r[k]
            if v is None:
                cells.append("-")
            elif k == "target":
                cells.append(f"{v:g}")
            elif k == "seconds_per_frame":
                cells.append(f"{v:.3g}")
            elif k == "prompts":
                cells.append(f"{v:.2f}")
            else:
                cells.append(_fmt(v))
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    if seconds is not None:
        lines.append(f"total {seconds:.1f} s")
    return "\n".join(lines) + "\n"


def plot_active(rows: list[dict[str, Any]], path: str | Path) -> Path:
    """Prompts per frame (x) against agreement with the all-atoms state (y): one line per
    (problem, prior, policy) through its targets (per estimator too when there are several), and a
    star at each problem's all-atoms point. Returns the PNG's path."""
    try:
        import matplotlib
    except ImportError:  # pragma: no cover - optional extra
        raise InputError("--plots needs matplotlib: pip install 'fss_sat[plot]'") from None

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    problems = list(dict.fromkeys(f"{r['domain']}/{r['problem']}" for r in rows))
    estimators = list(dict.fromkeys(r["estimator"] for r in rows))
    series = list(dict.fromkeys((r["prior"], r["policy"]) for r in rows if r["policy"] != ALL_ATOMS))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, ax = plt.subplots(figsize=(7, 5))
    for pi, prob in enumerate(problems):
        colour = colours[pi % len(colours)]
        for ei, est in enumerate(estimators):
            mine = [r for r in rows if f"{r['domain']}/{r['problem']}" == prob and r["estimator"] == est]
            tag = f"{prob}" if len(estimators) == 1 else f"{prob} {est}"
            for qi, (prior, pol) in enumerate(series):
                pts = sorted((r for r in mine if (r["prior"], r["policy"]) == (prior, pol)), key=lambda r: r["target"])
                if not pts:
                    continue
                ax.plot(
                    [r["prompts"] for r in pts], [r["agreement"] for r in pts],
                    ("-", "--", "-.", ":")[qi % 4], marker="os^Dv<>"[(ei * len(series) + qi) % 7], color=colour, label=f"{tag}, {prior}, {pol}",
                )
                for r in pts:
                    ax.annotate(f"{r['target']:g}", (r["prompts"], r["agreement"]), fontsize=6,
                                textcoords="offset points", xytext=(3, -8))
            for r in mine:
                if r["policy"] == ALL_ATOMS:
                    ax.plot([r["prompts"]], [r["agreement"]], "*", color=colour, markersize=12,
                            label=f"{tag}, all atoms ({r['prompts']:.0f} prompts)")
    ax.set_xlabel("prompts per frame")
    ax.set_ylabel("agreement with the all-atoms state")
    lows = [r["agreement"] for r in rows if not math.isnan(r["agreement"])]
    ax.set_ylim(min(0.9, min(lows, default=0.9)) - 0.02, 1.01)
    ax.set_xlim(left=0)
    ax.set_title("active querying: prompts against agreement (points: targets)")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


__all__ = [
    "ACTIVE_KEYS", "ALL_ATOMS", "DEFAULT_ACTIVE_PROBLEMS", "DEFAULT_POLICIES", "DEFAULT_TARGETS", "PRIORS",
    "ActiveBenchConfig", "active_table", "frame_seed", "plot_active", "run_active_bench", "s3e_prompts",
]
