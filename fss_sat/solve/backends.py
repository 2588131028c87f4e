"""Backend construction by name, and one-shot solves of a `MaxSatProblem`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from fss_sat.errors import InputError
from fss_sat.solve.base import BACKENDS, MaxSatBackend, MaxSatProblem, SolveResult


def make_backend(name: str, hard: Sequence[Sequence[int]], n_vars: int, **options: Any) -> MaxSatBackend:
    """A persistent backend: "rc2" (`Rc2Backend`) or "cpsat" (`CpSatBackend`), hard clauses cached."""
    if name == "rc2":
        from fss_sat.solve.rc2 import Rc2Backend

        return Rc2Backend(hard, n_vars, **options)
    if name == "cpsat":
        from fss_sat.solve.cpsat import CpSatBackend

        return CpSatBackend(hard, n_vars, **options)
    raise InputError(f"unknown MaxSAT backend '{name}': choose from {', '.join(BACKENDS)}")


def solve_problem(problem: MaxSatProblem, backend: str = "cpsat", **options: Any) -> SolveResult:
    """Solve one problem with a fresh backend."""
    if backend == "cpsat":
        options.setdefault("one_shot", True)
    b = make_backend(backend, problem.hard, problem.n_vars, **options)
    return b.solve(problem.soft, timeout=problem.timeout)
