"""The solver room: the only place that drives a MaxSAT solver (python-sat RC2, OR-Tools CP-SAT).

- `MaxSatProblem`: hard clauses (DIMACS int lists), soft clauses with positive integer weights,
  a variable count and an optional timeout; `solve_problem(problem, backend)` solves it once.
- `make_backend(name, hard, n_vars, ...)`: a persistent backend (`Rc2Backend`, `CpSatBackend`)
  over cached hard clauses, with `add_hard(clause)` (incremental) and `solve(soft, weights=,
  timeout=)` for many objectives over the same hard formula.
- `SolveResult`: status (optimal / feasible / infeasible / timeout), model (bool over
  variables 1..n, index v-1), cost, bound and `timed_out`.
- `SatOracle` / `any_model`: plain SAT (feasibility tests, repairs after a timeout).

Weights are checked once, here (`check_soft`): a weight of 0 is dropped before it reaches pysat
(whose `WCNF.append` silently turns it into a hard clause), and a negative or non-integer
weight raises `SolverError`. A problem whose weights are all 0 is valid: any model of the hard
clauses is optimal. Solvers are imported lazily, so `import fss_sat` loads neither.
"""

from __future__ import annotations

from fss_sat.solve.base import (
    BACKENDS,
    FEASIBLE,
    INFEASIBLE,
    OPTIMAL,
    TIMEOUT,
    MaxSatBackend,
    MaxSatProblem,
    SolveResult,
    check_soft,
    units_from_weights,
)
from fss_sat.solve.backends import make_backend, solve_problem

__all__ = [
    "BACKENDS",
    "FEASIBLE",
    "INFEASIBLE",
    "OPTIMAL",
    "TIMEOUT",
    "MaxSatBackend",
    "MaxSatProblem",
    "SolveResult",
    "SatOracle",
    "any_model",
    "check_soft",
    "make_backend",
    "solve_problem",
    "units_from_weights",
]


def __getattr__(name: str):
    if name in ("SatOracle", "any_model"):  # pysat on first use only
        from fss_sat.solve import sat

        return getattr(sat, name)
    raise AttributeError(f"module 'fss_sat.solve' has no attribute '{name}'")
