"""The solver room: the only place that drives a solver (python-sat minisat22, RC2 and OptUx;
OR-Tools CP-SAT). Every SAT, MaxSAT, MUS and CP-SAT call of the package goes through here.

MaxSAT (`base`, `backends`, `rc2`, `cpsat`):
- `MaxSatProblem`: hard clauses (DIMACS int lists), soft clauses with positive integer weights,
  a variable count and an optional timeout; `solve_problem(problem, backend)` solves it once.
- `make_backend(name, hard, n_vars, ...)`: a persistent backend (`Rc2Backend`, `CpSatBackend`)
  over cached hard clauses, with `add_hard(clause)` (incremental) and `solve(soft, weights=,
  timeout=)` for many objectives over the same hard formula.
- `SolveResult`: status (optimal / feasible / infeasible / timeout), model (bool over
  variables 1..n, index v-1), cost, bound and `timed_out`.

SAT and MUS (`sat`, the solver primitives; it ranks below the constraint stages, which prove
with it, see tests/test_layering.py):
- `SatSession(clauses, n_vars=)`: incremental SAT, `solve(assumptions)`,
  `solve_with(clauses, assumptions)`, `model()`; `satisfiable(clauses, assumptions)`;
- `iter_models(clauses, n_project, cap=)`, `backbone(clauses, n_vars)`, `any_model`;
- `smallest_mus(hard, soft)` and `guard_groups(groups, top)` (clause groups as selectors);
- `SatOracle`: the samplers' feasibility test and repair.

Weights are checked once, here (`check_soft`): a weight of 0 is dropped before it reaches pysat
(whose `WCNF.append` silently turns it into a hard clause), and a negative or non-integer
weight raises `SolverError`. A problem whose weights are all 0 is valid: any model of the hard
clauses is optimal. Every name loads on first use, so `import fss_sat.solve` (and
`fss_sat.solve.sat`) loads no solver and no numpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fss_sat.solve.backends import make_backend, solve_problem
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
    from fss_sat.solve.sat import (
        SatOracle,
        SatSession,
        any_model,
        backbone,
        guard_groups,
        iter_models,
        satisfiable,
        smallest_mus,
    )

__all__ = [
    "BACKENDS",
    "FEASIBLE",
    "INFEASIBLE",
    "OPTIMAL",
    "TIMEOUT",
    "MaxSatBackend",
    "MaxSatProblem",
    "SatOracle",
    "SatSession",
    "SolveResult",
    "any_model",
    "backbone",
    "check_soft",
    "guard_groups",
    "iter_models",
    "make_backend",
    "satisfiable",
    "smallest_mus",
    "solve_problem",
    "units_from_weights",
]
_BASE = frozenset({
    "BACKENDS", "FEASIBLE", "INFEASIBLE", "OPTIMAL", "TIMEOUT", "MaxSatBackend", "MaxSatProblem",
    "SolveResult", "check_soft", "units_from_weights",
})
_BACKENDS = frozenset({"make_backend", "solve_problem"})
_SAT = frozenset({"SatOracle", "SatSession", "any_model", "backbone", "guard_groups", "iter_models", "satisfiable", "smallest_mus"})


def __getattr__(name: str):
    if name in _BASE:
        from fss_sat.solve import base

        return getattr(base, name)
    if name in _BACKENDS:
        from fss_sat.solve import backends

        return getattr(backends, name)
    if name in _SAT:
        from fss_sat.solve import sat

        return getattr(sat, name)
    raise AttributeError(f"module 'fss_sat.solve' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted((*globals(), *__all__))
