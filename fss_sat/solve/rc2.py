"""The rc2 backend: python-sat's RC2 (stratified by default) over a cached hard formula.

Every solve builds a fresh `RC2Stratified` (solver g3, adapt, exhaust, minz, blo="cluster")
from the cached hard clauses plus that solve's soft clauses: RC2 has no assumption interface,
and adding clauses to a stratified RC2 after solving is unsafe (pysat issue 203). A timeout
interrupts the solver from a timer thread; an interrupted RC2 has no proven model.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import Any

from pysat.examples.rc2 import RC2, RC2Stratified
from pysat.formula import WCNF
from pysat.solvers import Solver

from fss_sat.solve.base import INFEASIBLE, OPTIMAL, TIMEOUT, Soft, SolveResult, check_soft, units_from_weights
from fss_sat.solve.sat import model_array


class Rc2Backend:
    """Hard clauses cached as a `WCNF`; `stratified=False` uses plain `RC2` with its defaults."""

    def __init__(self, hard: Sequence[Sequence[int]], n_vars: int, *, stratified: bool = True) -> None:
        self.n_vars = int(n_vars)
        self.stratified = stratified
        self.hard = WCNF()
        for c in hard:
            self.hard.append(list(c))
        self.hard.nv = max(self.hard.nv, self.n_vars)

    def add_hard(self, clause: Sequence[int]) -> None:
        self.hard.append(list(clause))

    def _rc2(self, w: WCNF):
        if self.stratified:
            return RC2Stratified(w, solver="g3", adapt=True, exhaust=True, minz=True, blo="cluster")
        return RC2(w)

    def solve(self, soft: Soft = (), *, weights: Any = None, timeout: float | None = None) -> SolveResult:
        clauses = check_soft(soft)
        if weights is not None:
            clauses = units_from_weights(weights) + clauses
        if not clauses:  # RC2 cannot take zero soft clauses: any model of the hard ones is optimal
            with Solver(name="g3", bootstrap_with=self.hard.hard) as s:
                if not s.solve():
                    return SolveResult(INFEASIBLE)
                return SolveResult(OPTIMAL, model_array(s.get_model(), self.n_vars), 0, 0)
        w = self.hard.copy()
        for c, wt in clauses:
            w.append(c, weight=wt)
        rc2 = self._rc2(w)
        timer = None
        fired = threading.Event()

        def interrupt() -> None:
            fired.set()
            rc2.interrupt()

        try:
            if timeout is not None:
                timer = threading.Timer(timeout, interrupt)
                timer.start()
            model = rc2.compute(expect_interrupt=timeout is not None)
            interrupted = fired.is_set()
            cost = rc2.cost
        finally:
            if timer is not None:
                timer.cancel()
            rc2.delete()
        if interrupted:
            return SolveResult(TIMEOUT)
        if model is None:
            return SolveResult(INFEASIBLE)
        return SolveResult(OPTIMAL, model_array(model, self.n_vars), int(cost), int(cost))
