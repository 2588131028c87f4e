"""Pairwise co-occurrence mutexes from a set of states, as in the seed paper.

Two features that are each true in some given state but never true together form a mutex.
From all reachable states the mutexes are sound; from observed ground truth they reflect what
was observed. Features never true in the given states are left to the static rule.

States come as a bool matrix (packed into bit columns) or, from a BFS small enough to run in
plain Python (`fss_sat.bfs.search`), as ints with bit i for feature i; both give
the same pairs in the same order.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

from fss_sat.constraints.base import Constraint
from fss_sat.domain import Task

if TYPE_CHECKING:  # numpy loads for matrix input only
    import numpy as np


def cooccurrence_matrix(states: np.ndarray) -> np.ndarray:
    """`C[i, j]` = number of states where features i and j are both true (int64 F x F)."""
    import numpy as np

    M = np.asarray(states, dtype=np.float64)  # BLAS; exact for counts below 2**53
    return np.rint(M.T @ M).astype(np.int64)


def never_cooccurring_pairs(states: np.ndarray) -> np.ndarray:
    """Pairs `(i, j)`, `i < j`, both observed true somewhere but never together; lexicographic order.

    Each observed feature's column is packed into 64-bit words over the states, and one pass
    per feature ANDs its column with every later one: F^2 S / 64 word operations, with no BLAS
    call (a float product `M.T @ M` is no faster and, with BLAS threads contending for busy
    cores, can be a hundred times slower)."""
    import numpy as np

    M = np.asarray(states, dtype=bool)
    idx = np.flatnonzero(M.any(axis=0))
    n_bytes = -(-M.shape[0] // 64) * 8
    cols = np.zeros((idx.size, n_bytes), dtype=np.uint8)
    cols[:, : -(-M.shape[0] // 8)] = np.packbits(M[:, idx].T, axis=1)
    words = cols.view(np.uint64)
    out = [np.zeros((0, 2), dtype=np.int64)]
    for a in range(idx.size - 1):
        apart = np.flatnonzero(~(words[a] & words[a + 1 :]).any(axis=1))
        if apart.size:
            out.append(np.stack([np.full(apart.size, idx[a]), idx[a + 1 + apart]], axis=1))
    return np.concatenate(out)


def never_cooccurring_bit_pairs(rows: Iterable[int], n_features: int) -> list[tuple[int, int]]:
    """`never_cooccurring_pairs` of states given as ints (bit i = feature i)."""
    together = [0] * n_features  # together[i]: every feature true in some state with i
    seen = 0
    for s in rows:
        seen |= s
        m = s
        while m:
            low = m & -m
            together[low.bit_length() - 1] |= s
            m ^= low
    out: list[tuple[int, int]] = []
    for i in range(n_features):
        if not seen >> i & 1:
            continue
        never = (seen & ~together[i]) >> (i + 1)
        while never:
            low = never & -never
            out.append((i, i + low.bit_length()))
            never ^= low
    return out


def cooccurrence_constraints(task: Task, states: np.ndarray, *, source: str = "reachable states") -> tuple[Constraint, ...]:
    """One `mutex` constraint per never-co-occurring pair in `states` (bool S x F)."""
    import numpy as np

    arr = np.asarray(states, dtype=bool)
    if arr.ndim != 2 or arr.shape[1] != task.n_features:
        raise ValueError(f"states must be (S, {task.n_features}), got {arr.shape}")
    return _mutexes(task, never_cooccurring_pairs(arr).tolist(), arr.shape[0], source)


def bit_cooccurrence_constraints(task: Task, rows: Sequence[int], *, source: str = "reachable states") -> tuple[Constraint, ...]:
    """`cooccurrence_constraints` of states given as ints (bit i = feature i)."""
    return _mutexes(task, never_cooccurring_bit_pairs(rows, task.n_features), len(rows), source)


def _mutexes(task: Task, pairs: Iterable[Sequence[int]], n: int, source: str) -> tuple[Constraint, ...]:
    out = []
    for i, j in pairs:
        a, b = task.features[i], task.features[j]
        out.append(Constraint("cooc", "mutex", f"{a} and {b} never co-occur in {n} {source}", (a, b)))
    return tuple(out)
