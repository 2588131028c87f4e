"""Plain SAT over clauses (python-sat's minisat22) and a smallest MUS (pysat's `OptUx`).

The solver primitives of the package, over DIMACS clauses (int lists, variables from 1):
- `SatSession`: an incremental solver; `solve(assumptions)`, `solve_with(clauses, assumptions)`
  (temporary clauses under fresh selectors), `model()`;
- `satisfiable(clauses, assumptions)`, `iter_models(clauses, n_project)` (distinct projected
  models by blocking clauses), `backbone(clauses, n_vars)` (variables forced false / true),
  `any_model(hard, n_vars, phases)`, `smallest_mus(hard, soft)` with `guard_groups(groups,
  top)` to make whole clause groups its items, and `model_array` (a model as a bool row);
- `SatOracle`: the samplers' feasibility oracle over a `SatSession`.

This module ranks below the rest of `fss_sat.solve` (see tests/test_layering.py) so the
constraint stages can prove things with SAT: it imports only `fss_sat.errors`, and pysat and
numpy on first use, never at import.
"""

from __future__ import annotations

import atexit
import weakref
from collections.abc import Iterable, Iterator, Sequence
from itertools import chain
from typing import TYPE_CHECKING, Any, Self

from fss_sat.errors import SolverError

if TYPE_CHECKING:
    import numpy as np

SAT_SOLVER = "m22"  # minisat22: deterministic for a fixed input
_LIVE_SOLVERS: weakref.WeakSet = weakref.WeakSet()


@atexit.register
def _delete_live_solvers() -> None:
    """Free persistent solvers before interpreter teardown, where pysat's `__del__` fails noisily."""
    for s in list(_LIVE_SOLVERS):
        s.delete()


def _solver(clauses: list[list[int]]) -> Any:
    from pysat.solvers import Solver

    return Solver(name=SAT_SOLVER, bootstrap_with=clauses)


def model_array(lits: Sequence[int], n_vars: int) -> np.ndarray:
    """A solver's model (signed literals) as bool over variables 1..n_vars."""
    import numpy as np

    arr = np.asarray(lits, dtype=np.int64)
    out = np.zeros(n_vars, dtype=bool)
    pos = arr[(arr > 0) & (arr <= n_vars)]
    out[pos - 1] = True
    return out


def _top(clauses: Iterable[Sequence[int]]) -> int:
    return max(map(abs, chain.from_iterable(clauses)), default=0)


class SatSession:
    """An incremental SAT solver over `clauses`, more added as it goes; the solver is started
    on the first call that needs it (so pysat loads then). `n_vars` reserves variables
    1..n_vars, so `new_var` and `solve_with`'s selectors come after them. Use as a context
    manager or `close()`."""

    def __init__(self, clauses: Iterable[Sequence[int]] = (), *, n_vars: int = 0) -> None:
        self._pending: list[list[int]] | None = [list(c) for c in clauses]
        self._s: Any = None
        self._reserved = int(n_vars)

    def _started(self) -> Any:
        if self._s is None:
            if self._pending is None:
                raise SolverError("the SAT session is closed")
            self._s = _solver(self._pending)
            self._pending = None
            _LIVE_SOLVERS.add(self._s)
        return self._s

    @property
    def top(self) -> int:
        """The highest variable reserved or seen so far (clauses and assumptions)."""
        seen = self._s.nof_vars() if self._s is not None else _top(self._pending or ())
        return max(self._reserved, seen)

    def add_clause(self, clause: Sequence[int]) -> None:
        if self._s is None and self._pending is not None:
            self._pending.append(list(clause))
        else:
            self._started().add_clause(list(clause))

    def new_var(self) -> int:
        """A fresh variable above every one reserved or seen so far."""
        self._reserved = self.top + 1
        return self._reserved

    def solve(self, assumptions: Sequence[int] = ()) -> bool:
        """Whether the clauses hold together with the assumption literals."""
        return bool(self._started().solve(assumptions=list(assumptions)))

    def solve_with(self, clauses: Sequence[Sequence[int]], assumptions: Sequence[int] = ()) -> bool:
        """Whether the clauses, the `assumptions` and the extra `clauses` hold together. Each
        extra clause is added under a fresh selector (above every variable of the call) that
        only this call assumes, so later calls do not see it."""
        self._reserved = max(self._reserved, _top(clauses), _top([assumptions]))
        selectors = []
        for cl in clauses:
            sel = self.new_var()
            self._started().add_clause([-sel, *cl])
            selectors.append(sel)
        return self.solve([*assumptions, *selectors])

    def set_phases(self, lits: Sequence[int]) -> None:
        """Preferred polarities for the next solves (a hint, not a constraint)."""
        self._started().set_phases([int(l) for l in lits])

    def model(self) -> list[int] | None:
        """The last satisfying assignment as signed literals (variables 1..), None without one."""
        return None if self._s is None else self._s.get_model()

    def model_row(self, n_vars: int) -> np.ndarray | None:
        """The last model as bool over variables 1..n_vars, None without one."""
        m = self.model()
        return None if m is None else model_array(m, n_vars)

    def close(self) -> None:
        if self._s is not None:
            self._s.delete()
            _LIVE_SOLVERS.discard(self._s)
        self._s, self._pending = None, None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def satisfiable(clauses: Iterable[Sequence[int]], assumptions: Sequence[int] = ()) -> bool:
    """Whether the clauses hold together with the assumption literals (one-shot)."""
    with SatSession(clauses) as s:
        return s.solve(assumptions)


def iter_models(clauses: Iterable[Sequence[int]], n_project: int, *, cap: int | None = None) -> Iterator[np.ndarray]:
    """Distinct assignments to variables 1..n_project (bool rows) that extend to models.

    Blocking clauses range over those variables only, so other variables never duplicate a
    model. Order is the solver's (deterministic for fixed input); at most `cap` rows.
    """
    n = 0
    with SatSession(clauses) as s:
        while (cap is None or n < cap) and s.solve():
            row = s.model_row(n_project)
            yield row
            n += 1
            s.add_clause([-(i + 1) if row[i] else (i + 1) for i in range(n_project)])


def backbone(clauses: Iterable[Sequence[int]], n_vars: int) -> tuple[np.ndarray, np.ndarray] | None:
    """(forced false, forced true): bool masks over variables 1..n_vars of the literals every
    model agrees on; None when the clauses are unsatisfiable. One solve per variable."""
    import numpy as np

    dead = np.zeros(n_vars, dtype=bool)
    const = np.zeros(n_vars, dtype=bool)
    with SatSession(clauses) as s:
        if not s.solve():
            return None
        model = s.model_row(n_vars)
        for i in range(n_vars):
            v = i + 1
            if model[i]:
                const[i] = not s.solve([-v])
            else:
                dead[i] = not s.solve([v])
    return dead, const


def any_model(hard: Sequence[Sequence[int]], n_vars: int, phases: list[int]) -> np.ndarray | None:
    """Some model of the hard clauses (phases towards `phases`), bool over 1..n_vars, or None."""
    with SatSession(hard) as s:
        s.set_phases(phases)
        if not s.solve():
            return None
        return s.model_row(n_vars)


def smallest_mus(hard: Iterable[Sequence[int]], soft: Sequence[Sequence[int]]) -> tuple[int, ...]:
    """A smallest set of `soft` clauses (0-based indices, sorted) that is unsatisfiable together
    with the `hard` ones (pysat's `OptUx`, every soft clause of weight 1); () when the soft
    clauses are satisfiable with the hard ones."""
    from pysat.examples.optux import OptUx
    from pysat.formula import WCNF

    w = WCNF()
    for c in hard:
        w.append([int(l) for l in c])
    for c in soft:
        w.append([int(l) for l in c], weight=1)
    if satisfiable([*w.hard, *w.soft]):
        return ()
    with OptUx(w) as ox:
        mus = ox.compute()
    return tuple(sorted(k - 1 for k in mus or ()))


def guard_groups(groups: Sequence[Sequence[Sequence[int]]], top: int) -> tuple[list[list[int]], list[list[int]]]:
    """Clause groups reified by selectors `top + 1, top + 2, ...` (one per group, in order):
    (the guarded clauses `[*clause, -selector]`, the selector units `[selector]`)."""
    guarded: list[list[int]] = []
    units: list[list[int]] = []
    for k, group in enumerate(groups):
        sel = top + 1 + k
        guarded.extend([*(int(l) for l in c), -sel] for c in group)
        units.append([sel])
    return guarded, units


class SatOracle:
    """A persistent SAT solver over hard clauses, clauses added incrementally (the samplers'
    feasibility test and repair)."""

    def __init__(self, clauses: Sequence[Sequence[int]]) -> None:
        self._s = SatSession(clauses)
        self._s._started()

    def add(self, clause: Sequence[int]) -> None:
        self._s.add_clause(clause)

    def feasible(self, lits: list[int]) -> bool:
        """Whether the clauses hold together with the assumption literals `lits`."""
        return self._s.solve(lits)

    def model_near(self, lits: list[int], n_vars: int) -> np.ndarray | None:
        """Some model (bool over 1..n_vars), steered towards `lits` by phases; None if UNSAT."""
        self._s.set_phases(lits)
        if not self._s.solve():
            return None
        return self._s.model_row(n_vars)

    def close(self) -> None:
        self._s.close()
