"""Evaluation metrics, as DESIGN.md defines them.

Every metric is over the features (fluent atoms), pooled over frames x features ("micro").
Dead atoms (true in no reachable state, or fixed false by the static rule or as self-loops of
an acyclic relation) are excluded from the AUCs and the Hamming accuracy through a `keep`
mask (`dead_atoms`), since constraints zero them for free; callers report the excluded count.
State-level metrics (`validity`, `exact_match`, `ll_gap`) look at the whole state: a state with
a dead atom true is not the true state and is not reachable.

- `micro_pr_auc`: `average_precision_score(Y.ravel(), S.ravel())`; `micro_roc_auc` likewise;
- `validity`: fraction of frames whose state is valid, judged by a `ValidityJudge`: reachable
  (BFS `StateSpace`) or, for tasks too large to enumerate, satisfying the complete constraint
  set (`kind == "constraints"`); `validity_auc`: mean validity over t in {0.05, ..., 0.95};
- `exact_match`, `hamming_acc`, `ll_gap` (optimum valid log-likelihood minus the state's);
- `Latency`: per-frame median and p95 milliseconds and frames per second.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from fss_sat.constraints.base import Constraint, find_cycle
from fss_sat.domain import Task
from fss_sat.errors import InputError, StateSpaceError
from fss_sat.samplers.base import log_likelihood
from fss_sat.statespace import StateSpace

#: the thresholds `validity_auc` averages over: 0.05, 0.10, ..., 0.95
THRESHOLDS: tuple[float, ...] = tuple(round(0.05 * k, 2) for k in range(1, 20))

#: constraint rules that are complete on the shipped tables, realrobot and blocksworld problems
#: (model count equals the reachable-state count; checked in tests up to blocksworld p05)
COMPLETE_RULES = "static,invariants,cycles"


# ------------------------------------------------------------------ masks


def dead_atoms(task: Task, space: StateSpace | None = None) -> np.ndarray:
    """Bool mask of dead features: fixed false by the static rule or as acyclic self-loops,
    and, given a `StateSpace`, also those true in no reachable state."""
    from fss_sat.constraints.derive import derive_constraints

    dead = np.zeros(task.n_features, dtype=bool)
    for c in derive_constraints(task, rules="static,cycles"):
        if c.kind == "fixed_false":
            dead[[task.index[a] for a in c.atoms]] = True
    if space is not None:
        dead |= ~space.bit_matrix().any(axis=0)
    return dead


def _pooled(Y: np.ndarray, S: np.ndarray, keep: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    Y = np.asarray(Y, dtype=bool)
    S = np.asarray(S, dtype=float)
    if Y.shape != S.shape or Y.ndim != 2:
        raise InputError(f"labels {Y.shape} and scores {S.shape} must be the same 2-D shape")
    if keep is not None:
        k = np.asarray(keep, dtype=bool)
        if k.shape != (Y.shape[1],):
            raise InputError(f"keep mask has shape {k.shape}, expected ({Y.shape[1]},)")
        Y, S = Y[:, k], S[:, k]
    return Y.ravel(), S.ravel()


# ------------------------------------------------------------------ ranking metrics


def micro_pr_auc(Y: np.ndarray, S: np.ndarray, keep: np.ndarray | None = None) -> float:
    """Micro-averaged average precision (area under the PR curve); NaN without positives."""
    from sklearn.metrics import average_precision_score

    y, s = _pooled(Y, S, keep)
    if not y.any():
        return float("nan")
    return float(average_precision_score(y, s))


def micro_roc_auc(Y: np.ndarray, S: np.ndarray, keep: np.ndarray | None = None) -> float:
    """Micro-averaged ROC AUC; NaN when the pooled labels are all one class."""
    from sklearn.metrics import roc_auc_score

    y, s = _pooled(Y, S, keep)
    if y.all() or not y.any():
        return float("nan")
    return float(roc_auc_score(y, s))


def pr_curve(Y: np.ndarray, S: np.ndarray, keep: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Pooled `(recall, precision)` arrays for plotting."""
    from sklearn.metrics import precision_recall_curve

    y, s = _pooled(Y, S, keep)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        precision, recall, _ = precision_recall_curve(y, s)
    return recall, precision


# ------------------------------------------------------------------ validity


@dataclass(frozen=True, slots=True)
class ValidityJudge:
    """Decides which states are valid. `kind` is "reachable" (BFS membership) or "constraints"
    (the state satisfies the complete constraint set; for tasks too large to enumerate)."""

    kind: str
    contains: Callable[[np.ndarray], np.ndarray]

    def __call__(self, states: np.ndarray) -> np.ndarray:
        return np.asarray(self.contains(np.asarray(states, dtype=bool)), dtype=bool)


class ConstraintChecker:
    """Vectorised check of bool states against ground constraints (cycles by search)."""

    def __init__(self, task: Task, constraints: Sequence[Constraint]) -> None:
        self.task = task
        self._linear: list[tuple[str, np.ndarray]] = []
        self._acyclic: list[tuple[np.ndarray, tuple[str, ...]]] = []
        for c in constraints:
            idx = np.array([task.index[a] for a in c.atoms], dtype=np.int64)
            if c.kind == "acyclic":
                self._acyclic.append((idx, c.atoms))
            else:
                self._linear.append((c.kind, idx))

    def __call__(self, states: np.ndarray) -> np.ndarray:
        X = np.asarray(states, dtype=bool)
        if X.ndim == 1:
            X = X[None, :]
        if X.shape[1] != self.task.n_features:
            raise InputError(f"states have {X.shape[1]} columns, expected {self.task.n_features}")
        ok = np.ones(X.shape[0], dtype=bool)
        for kind, idx in self._linear:
            n = X[:, idx].sum(axis=1)
            if kind == "fixed_false":
                ok &= n == 0
            elif kind == "fixed_true":
                ok &= n == idx.size
            elif kind in ("at_most_one", "mutex"):
                ok &= n <= 1
            elif kind == "exactly_one":
                ok &= n == 1
            elif kind == "nand":
                ok &= n < idx.size
        for idx, atoms in self._acyclic:
            for r in np.flatnonzero(ok):
                edges = [atoms[j] for j in np.flatnonzero(X[r, idx])]
                if len(edges) > 1 and find_cycle(edges) is not None:
                    ok[r] = False
        return ok


def reachable_judge(space: StateSpace) -> ValidityJudge:
    return ValidityJudge("reachable", space.contains_many)


def constraint_judge(task: Task, rules: str = COMPLETE_RULES) -> ValidityJudge:
    """Validity as satisfying the constraint set of `rules` (complete ones by default)."""
    from fss_sat.constraints.derive import derive_constraints

    return ValidityJudge("constraints", ConstraintChecker(task, derive_constraints(task, rules=rules)))


def validity_judge(task: Task, *, space: StateSpace | None = None, max_states: int = 200_000) -> ValidityJudge:
    """BFS membership when the task enumerates within `max_states`, else the complete constraints."""
    if space is None:
        try:
            space = StateSpace.build(task, max_states=max_states)
        except StateSpaceError:
            return constraint_judge(task)
    return reachable_judge(space)


def _as_judge(judge: ValidityJudge | StateSpace | Callable[[np.ndarray], np.ndarray]) -> ValidityJudge:
    if isinstance(judge, ValidityJudge):
        return judge
    if isinstance(judge, StateSpace):
        return reachable_judge(judge)
    if callable(judge):
        return ValidityJudge("callable", judge)
    raise InputError(f"cannot judge validity with {type(judge).__name__}: give a StateSpace or a callable")


def validity(states: np.ndarray, judge: ValidityJudge | StateSpace | Callable[[np.ndarray], np.ndarray]) -> float:
    """Fraction of frames (rows) whose state is valid."""
    X = np.asarray(states, dtype=bool)
    if X.ndim != 2 or X.shape[0] == 0:
        raise InputError(f"states must be a non-empty 2-D array, got shape {X.shape}")
    return float(_as_judge(judge)(X).mean())


def validity_curve(
    predict_at: Callable[[float, np.ndarray], np.ndarray] | object,
    P: np.ndarray,
    judge: ValidityJudge | StateSpace | Callable[[np.ndarray], np.ndarray],
    thresholds: Sequence[float] = THRESHOLDS,
) -> np.ndarray:
    """Validity at each threshold, re-running the sampler there.

    `predict_at` is `f(t, P) -> states` or a sampler (its `threshold` is set, then restored).
    """
    j = _as_judge(judge)
    if callable(predict_at) and not hasattr(predict_at, "predict"):
        fn = predict_at
    else:
        fn = _threshold_runner(predict_at)
    return np.array([float(j(fn(float(t), P)).mean()) for t in thresholds])


def predict_at_threshold(sampler, t: float, P: np.ndarray) -> np.ndarray:
    """`sampler.predict(P)` with its threshold temporarily set to `t`."""
    old = sampler.threshold
    sampler.threshold = t
    try:
        return sampler.predict(P)
    finally:
        sampler.threshold = old


def _threshold_runner(sampler) -> Callable[[float, np.ndarray], np.ndarray]:
    return lambda t, P: predict_at_threshold(sampler, t, P)


def validity_auc(
    predict_at: Callable[[float, np.ndarray], np.ndarray] | object,
    P: np.ndarray,
    judge: ValidityJudge | StateSpace | Callable[[np.ndarray], np.ndarray],
    thresholds: Sequence[float] = THRESHOLDS,
) -> float:
    """Mean validity over `thresholds` (default 0.05, ..., 0.95)."""
    return float(validity_curve(predict_at, P, judge, thresholds).mean())


# ------------------------------------------------------------------ accuracy


def _same_shape(Y: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    Y = np.asarray(Y, dtype=bool)
    X = np.asarray(X, dtype=bool)
    if Y.shape != X.shape or Y.ndim != 2:
        raise InputError(f"truth {Y.shape} and predicted states {X.shape} must be the same 2-D shape")
    return Y, X


def exact_match(Y: np.ndarray, X: np.ndarray) -> float:
    """Fraction of frames whose predicted state equals the true state (all features)."""
    Y, X = _same_shape(Y, X)
    return float(np.all(Y == X, axis=1).mean())


def hamming_acc(Y: np.ndarray, X: np.ndarray, keep: np.ndarray | None = None) -> float:
    """Fraction of correct feature values, pooled over frames x kept features."""
    Y, X = _same_shape(Y, X)
    if keep is not None:
        k = np.asarray(keep, dtype=bool)
        Y, X = Y[:, k], X[:, k]
    return float((Y == X).mean())


def optimal_log_likelihood(
    task: Task, P: np.ndarray, *, space: StateSpace | None = None, max_states: int = 200_000, timeout: float | None = None
) -> tuple[np.ndarray, str]:
    """Per-frame optimum valid log-likelihood and its source: "exact" (enumeration) or "maxsat"."""
    from fss_sat.samplers import ExactSampler, MaxSatSampler

    if space is None:
        try:
            space = StateSpace.build(task, max_states=max_states)
        except StateSpaceError:
            space = None
    if space is not None:
        X = ExactSampler(task).fit(space=space).predict(P)
        return log_likelihood(P, X), "exact"
    m = MaxSatSampler(task, rules=COMPLETE_RULES, timeout=timeout).fit()
    X = m.predict(P)
    return log_likelihood(P, X), "maxsat"


def ll_gap(P: np.ndarray, X: np.ndarray, optimum: np.ndarray) -> float:
    """Mean over frames of the optimum valid log-likelihood minus the state's (nats).

    Negative for an invalid state that is likelier than every valid one (e.g. thresholding).
    """
    ll = log_likelihood(P, X)
    opt = np.asarray(optimum, dtype=float)
    if opt.shape != ll.shape:
        raise InputError(f"optimum has shape {opt.shape}, expected {ll.shape}")
    return float((opt - ll).mean())


# ------------------------------------------------------------------ latency


@dataclass(frozen=True, slots=True)
class Latency:
    """Per-frame latency: median and 95th percentile in ms, and frames per second."""

    ms_median: float
    ms_p95: float
    frames_per_s: float

    @classmethod
    def from_ms(cls, ms: np.ndarray) -> Latency:
        a = np.asarray(ms, dtype=float)
        if a.size == 0:
            raise InputError("no frame timings")
        total = a.sum()
        return cls(float(np.median(a)), float(np.percentile(a, 95)), float(a.size / (total / 1e3)) if total > 0 else float("inf"))


def timed_predict(sampler, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """States and per-frame milliseconds, calling `predict` one frame at a time."""
    arr = np.asarray(P, dtype=float)
    out = np.zeros(arr.shape, dtype=bool)
    ms = np.zeros(arr.shape[0])
    for i in range(arr.shape[0]):
        t0 = time.perf_counter()
        out[i] = sampler.predict(arr[i : i + 1])[0]
        ms[i] = (time.perf_counter() - t0) * 1e3
    return out, ms


def timed_predict_with_status(sampler, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`timed_predict` plus each frame's solver status from the sampler's `result_`: timed out
    (bool) and gap bound in nats (NaN for samplers that claim no optimum: no `result_`)."""
    arr = np.asarray(P, dtype=float)
    out = np.zeros(arr.shape, dtype=bool)
    ms = np.zeros(arr.shape[0])
    timed = np.zeros(arr.shape[0], dtype=bool)
    gap = np.full(arr.shape[0], np.nan)
    for i in range(arr.shape[0]):
        t0 = time.perf_counter()
        out[i] = sampler.predict(arr[i : i + 1])[0]
        ms[i] = (time.perf_counter() - t0) * 1e3
        res = getattr(sampler, "result_", None)
        if res is not None:
            timed[i] = bool(np.asarray(res.timed_out)[0])
            if res.gap_bound is not None:
                gap[i] = float(np.asarray(res.gap_bound)[0])
    return out, ms, timed, gap
