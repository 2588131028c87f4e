"""The MaxSAT problem and result values, weight checks, and the backend interface."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from fss_sat.errors import InputError, SolverError

BACKENDS = ("rc2", "cpsat")
OPTIMAL, FEASIBLE, INFEASIBLE, TIMEOUT = "optimal", "feasible", "infeasible", "timeout"

Soft = Sequence[tuple[Sequence[int], int]]


@dataclass(frozen=True, slots=True)
class SolveResult:
    """One solve. `status`: optimal, feasible (timed out with a model), infeasible, or timeout
    (no model in time). `model`: bool over variables 1..n_vars (index v-1), None without one.
    `cost`: the model's total soft weight violated; `bound`: a proven lower bound on the cost."""

    status: str
    model: np.ndarray | None = None
    cost: int | None = None
    bound: int | None = None

    @property
    def timed_out(self) -> bool:
        return self.status in (FEASIBLE, TIMEOUT)

    @property
    def optimal(self) -> bool:
        return self.status == OPTIMAL


def _is_int(w: Any) -> bool:
    return isinstance(w, (int, np.integer)) and not isinstance(w, (bool, np.bool_))


def check_soft(soft: Soft) -> list[tuple[list[int], int]]:
    """Soft clauses as (literals, int weight) with weight-0 clauses dropped; raises
    `SolverError` on a negative or non-integer weight, `InputError` on an empty clause."""
    out = []
    for k, (lits, w) in enumerate(soft):
        if not _is_int(w):
            raise SolverError(f"soft clause {k}: weight {w!r} is not an integer")
        if w < 0:
            raise SolverError(f"soft clause {k}: weight {w} is negative")
        if w == 0:
            continue
        clause = [int(l) for l in lits]
        if not clause:
            raise InputError(f"soft clause {k} is empty")
        out.append((clause, int(w)))
    return out


def check_weights(weights: Any) -> np.ndarray:
    """A signed integer weight vector (variable v = index v-1; > 0 prefers true, < 0 false)."""
    arr = np.asarray(weights)
    if arr.ndim != 1 or not (arr.size == 0 or np.issubdtype(arr.dtype, np.integer)):
        raise SolverError(f"unit weights must be a 1-d integer array, got dtype {arr.dtype} shape {arr.shape}")
    return arr.astype(np.int64, copy=False)


def units_from_weights(weights: Any) -> list[tuple[list[int], int]]:
    """Signed unit weights -> soft unit clauses `([v], w)` / `([-v], -w)`; zeros dropped."""
    out = []
    for i, w in enumerate(check_weights(weights).tolist()):
        if w > 0:
            out.append(([i + 1], w))
        elif w < 0:
            out.append(([-(i + 1)], -w))
    return out


class MaxSatBackend(Protocol):
    """A solver over cached hard clauses; each `solve` takes a new objective."""

    n_vars: int

    def add_hard(self, clause: Sequence[int]) -> None: ...

    def solve(self, soft: Soft = (), *, weights: Any = None, timeout: float | None = None) -> SolveResult: ...


@dataclass(frozen=True, slots=True)
class MaxSatProblem:
    """A weighted MaxSAT problem: `hard` clauses, `soft` (clause, positive int weight) pairs
    over variables 1..n_vars, and an optional `timeout` in seconds."""

    hard: tuple[tuple[int, ...], ...]
    soft: tuple[tuple[tuple[int, ...], int], ...] = ()
    n_vars: int = 0
    timeout: float | None = None

    @classmethod
    def build(cls, hard: Sequence[Sequence[int]], soft: Soft = (), n_vars: int | None = None, timeout: float | None = None) -> MaxSatProblem:
        h = tuple(tuple(int(l) for l in c) for c in hard)
        s = tuple((tuple(c), w) for c, w in check_soft(soft))
        top = max((abs(l) for c in (*h, *(c for c, _ in s)) for l in c), default=0)
        return cls(h, s, max(top, int(n_vars or 0)), timeout)
