"""Pairwise co-occurrence mutexes from a set of states, as in the seed paper.

Two features that are each true in some given state but never true together form a mutex.
From all reachable states the mutexes are sound; from observed ground truth they reflect what
was observed. Features never true in the given states are left to the static rule.
"""

from __future__ import annotations

import numpy as np

from fss_sat.constraints.base import Constraint
from fss_sat.domain import Task


def cooccurrence_matrix(states: np.ndarray) -> np.ndarray:
    """`C[i, j]` = number of states where features i and j are both true (int64 F x F)."""
    M = np.asarray(states, dtype=np.float64)  # BLAS; exact for counts below 2**53
    return np.rint(M.T @ M).astype(np.int64)


def never_cooccurring_pairs(states: np.ndarray) -> np.ndarray:
    """Pairs `(i, j)`, `i < j`, both observed true somewhere but never together; lexicographic order."""
    C = cooccurrence_matrix(states)
    seen = np.diag(C) > 0
    mask = (C == 0) & seen[:, None] & seen[None, :]
    i, j = np.nonzero(np.triu(mask, k=1))
    return np.stack([i, j], axis=1)


def cooccurrence_constraints(task: Task, states: np.ndarray, *, source: str = "reachable states") -> tuple[Constraint, ...]:
    """One `mutex` constraint per never-co-occurring pair in `states` (bool S x F)."""
    arr = np.asarray(states, dtype=bool)
    if arr.ndim != 2 or arr.shape[1] != task.n_features:
        raise ValueError(f"states must be (S, {task.n_features}), got {arr.shape}")
    n = arr.shape[0]
    out = []
    for i, j in never_cooccurring_pairs(arr):
        a, b = task.features[i], task.features[j]
        out.append(Constraint("cooc", "mutex", f"{a} and {b} never co-occur in {n} {source}", (a, b)))
    return tuple(out)
