"""Plain SAT over hard clauses (python-sat): feasibility tests and repairs after a timeout."""

from __future__ import annotations

import atexit
import weakref
from collections.abc import Sequence

import numpy as np
from pysat.solvers import Solver

from fss_sat.solve.base import model_array

_LIVE_SOLVERS: weakref.WeakSet = weakref.WeakSet()


@atexit.register
def _delete_live_solvers() -> None:
    """Free persistent solvers before interpreter teardown, where pysat's `__del__` fails noisily."""
    for s in list(_LIVE_SOLVERS):
        s.delete()


class SatOracle:
    """A persistent SAT solver (minisat22) over hard clauses, clauses added incrementally."""

    def __init__(self, clauses: Sequence[Sequence[int]]) -> None:
        self._s = Solver(name="m22", bootstrap_with=[list(c) for c in clauses])
        _LIVE_SOLVERS.add(self._s)

    def add(self, clause: Sequence[int]) -> None:
        self._s.add_clause(list(clause))

    def feasible(self, lits: list[int]) -> bool:
        """Whether the clauses hold together with the assumption literals `lits`."""
        return bool(self._s.solve(assumptions=lits))

    def model_near(self, lits: list[int], n_vars: int) -> np.ndarray | None:
        """Some model (bool over 1..n_vars), steered towards `lits` by phases; None if UNSAT."""
        self._s.set_phases(lits)
        if not self._s.solve():
            return None
        return model_array(self._s.get_model(), n_vars)

    def close(self) -> None:
        self._s.delete()


def any_model(hard: Sequence[Sequence[int]], n_vars: int, phases: list[int]) -> np.ndarray | None:
    """Some model of the hard clauses (phases towards `phases`), bool over 1..n_vars, or None."""
    with Solver(name="m22", bootstrap_with=hard) as s:
        s.set_phases(phases)
        if not s.solve():
            return None
        return model_array(s.get_model(), n_vars)
