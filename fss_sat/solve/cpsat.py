"""The cpsat backend: one OR-Tools CP-SAT model over the hard clauses; each solve resets the
objective (1 worker, seed 0, so results are deterministic).

Soft unit clauses become objective coefficients; a longer soft clause gets a relaxation
literal in a copy of the model, so the cached model only ever holds hard constraints.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from ortools.sat.python import cp_model

from fss_sat.errors import SolverError
from fss_sat.solve.base import FEASIBLE, INFEASIBLE, OPTIMAL, TIMEOUT, Soft, SolveResult, check_soft, check_weights


def _ref(lit: int) -> int:
    """DIMACS literal -> CP-SAT ref: l - 1 for l > 0, and l itself (= -(|l| - 1) - 1) for l < 0."""
    return lit - 1 if lit > 0 else lit


class CpSatBackend:
    """Hard clauses as `bool_or`; `exactly_one` / `at_most_one` groups as native constraints.
    `presolve`: None keeps CP-SAT's default; False also turns symmetry detection off.
    `one_shot`: the model is solved once, so relaxation literals may go into it directly.
    `core`: CP-SAT's core-based objective search (lower bounds from unsatisfiable cores).
    `params`: further `SatParameters` fields by name (e.g. `cp_model_probing_level`)."""

    def __init__(
        self,
        hard: Sequence[Sequence[int]],
        n_vars: int,
        *,
        exactly_one: Sequence[Sequence[int]] = (),
        at_most_one: Sequence[Sequence[int]] = (),
        presolve: bool | None = None,
        one_shot: bool = False,
        core: bool = False,
        params: dict[str, Any] | None = None,
    ) -> None:
        self.n_vars = int(n_vars)
        self.core = core
        self.params = dict(params or {})
        self.one_shot = one_shot
        self._spent = False
        self.presolve = presolve
        self.model = cp_model.CpModel()
        self.proto = self.model.Proto()
        for _ in range(self.n_vars):
            self.proto.variables.add().domain.extend([0, 1])
        for lits in exactly_one:
            self.proto.constraints.add().exactly_one.literals.extend([_ref(l) for l in lits])
        for lits in at_most_one:
            self.proto.constraints.add().at_most_one.literals.extend([_ref(l) for l in lits])
        for c in hard:
            self.add_hard(c)

    def add_acyclic(self, edges: Sequence[tuple[int, int, int]], n_nodes: int) -> None:
        """No cycle among the true `edges` (DIMACS literal, source node, target node; nodes
        numbered from 0): one level integer per node in [0, n_nodes), and each edge literal
        enforces `level(source) >= level(target) + 1`. Exact: a directed graph is acyclic iff
        such a ranking exists (a topological order gives one)."""
        if self._spent:
            raise SolverError("a one-shot cpsat backend was already solved with non-unit soft clauses")
        first = len(self.proto.variables)
        for _ in range(n_nodes):
            self.proto.variables.add().domain.extend([0, max(0, n_nodes - 1)])
        for lit, u, v in edges:
            c = self.proto.constraints.add()
            c.enforcement_literal.append(_ref(int(lit)))
            c.linear.vars.extend([first + u, first + v])
            c.linear.coeffs.extend([1, -1])
            c.linear.domain.extend([1, n_nodes])

    def add_at_most(self, variables: Sequence[int], bound: int) -> None:
        """At most `bound` of the (positive, DIMACS-numbered) `variables` are true: a native
        linear constraint, which CP-SAT's LP relaxation sees (`fss_sat.constraints.forest`)."""
        if self._spent:
            raise SolverError("a one-shot cpsat backend was already solved with non-unit soft clauses")
        if any(int(v) <= 0 for v in variables):
            raise SolverError("add_at_most takes positive variables only")
        c = self.proto.constraints.add()
        c.linear.vars.extend([int(v) - 1 for v in variables])
        c.linear.coeffs.extend([1] * len(variables))
        c.linear.domain.extend([0, int(bound)])

    def add_hard(self, clause: Sequence[int]) -> None:
        if self._spent:
            raise SolverError("a one-shot cpsat backend was already solved with non-unit soft clauses")
        self.proto.constraints.add().bool_or.literals.extend([_ref(int(l)) for l in clause])

    def solve(self, soft: Soft = (), *, weights: Any = None, timeout: float | None = None) -> SolveResult:
        if self._spent:
            raise SolverError("a one-shot cpsat backend was already solved with non-unit soft clauses")
        clauses = check_soft(soft)
        coef = np.zeros(self.n_vars, dtype=np.int64)  # cost = offset + sum coef[v] x_v
        offset = 0
        if weights is not None:  # signed units: w > 0 costs w when x is false, w < 0 costs |w| when true
            w = check_weights(weights)
            coef[: w.size] -= w
            offset += int(w[w > 0].sum())
        longer = []
        for c, wt in clauses:
            if len(c) > 1:
                longer.append((c, wt))
                continue
            l = c[0]
            if l > 0:
                offset += wt
                coef[l - 1] -= wt
            else:
                coef[-l - 1] += wt
        model = self.model
        if longer and not self.one_shot:  # relaxation literals go into a copy: the cached model stays hard-only
            model = self.model.clone()
        elif longer:  # the relaxation literals stay in the model: it cannot be solved again
            self._spent = True
        proto = model.Proto()
        nz = np.flatnonzero(coef)
        obj = proto.objective
        obj.vars.clear()
        obj.coeffs.clear()
        obj.vars.extend(nz.tolist())
        obj.coeffs.extend(coef[nz].tolist())
        nxt = len(proto.variables)  # after the features and any level integers
        for c, wt in longer:
            proto.variables.add().domain.extend([0, 1])
            proto.constraints.add().bool_or.literals.extend([*(_ref(l) for l in c), nxt])
            obj.vars.append(nxt)
            obj.coeffs.append(wt)
            nxt += 1
        obj.offset = float(offset)
        solver = cp_model.CpSolver()
        p = solver.parameters
        p.num_workers = 1
        p.random_seed = 0
        if self.core:
            p.optimize_with_core = True
        if self.presolve is not None:
            p.cp_model_presolve = self.presolve
            if not self.presolve:
                p.symmetry_level = 0
        for name, value in self.params.items():
            setattr(p, name, value)
        if timeout is not None:
            p.max_time_in_seconds = float(timeout)
        status = solver.Solve(model)
        if status == cp_model.INFEASIBLE:
            return SolveResult(INFEASIBLE)
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            return SolveResult(TIMEOUT)
        resp = solver.ResponseProto()
        vals = np.fromiter(resp.solution, dtype=np.int64, count=len(resp.solution))[: self.n_vars]
        cost = int(round(resp.objective_value)) if nz.size or longer else 0
        bound = int(math.ceil(resp.best_objective_bound - 1e-6)) if nz.size or longer else 0
        st = OPTIMAL if status == cp_model.OPTIMAL else FEASIBLE
        return SolveResult(st, vals.astype(bool), cost, cost if st == OPTIMAL else bound)
