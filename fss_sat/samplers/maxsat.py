"""Maximum-likelihood valid state by weighted MaxSAT (python-sat RC2 or OR-Tools CP-SAT).

Objective: maximise `sum_i x_i w_i` with `w_i = logit(p_i) - logit(t)` over assignments that
satisfy the task's hard constraints. The soft clauses are unit clauses weighted by
`round(|w_i| * scale)`; with `scale >= 1e6` per nat the returned state is within `F / scale`
nats of the true optimum (each of F weights is off by at most half a unit, on both sides).

Speed-ups that keep the answer exact:
- *fast path*: when the thresholded state already satisfies the hard constraints it is the
  unconstrained optimum, hence the constrained one; no MaxSAT call is made;
- *lazy cycle bans* (`cycles="lazy"`, the default): acyclic relations are left out of the
  solver; a solution with a cycle gets that cycle's ban clause added and is solved again. The
  pool of bans is kept across frames, so it converges to the few cycles the data provokes;
- each backend is built once per task: CP-SAT keeps one model and changes only the objective;
  RC2 starts from a cached hard-clause formula (RC2 has no assumption interface, and adding
  clauses to a stratified RC2 after solving is unsafe, pysat issue 203).
A frame whose solve passes `timeout` seconds returns the best valid state found so far and is
flagged in `result_.timed_out`.
"""

from __future__ import annotations

import atexit
import threading
import time
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from pysat.solvers import Solver

from fss_sat.constraints.base import Constraint, ConstraintConfig, find_cycle
from fss_sat.encode import Encoding, encode
from fss_sat.errors import InputError, SolverError, StateSpaceError
from fss_sat.samplers.base import Sampler, log_odds, rng_of

BACKENDS = ("rc2", "cpsat", "compiled")  # "compiled": delegate to CompiledSampler


@dataclass(frozen=True, slots=True)
class MaxSatResult:
    """Per-frame facts about the last `predict` call."""

    timed_out: np.ndarray  # bool[N]: solve hit the timeout; the state is the best found
    fast_path: np.ndarray  # bool[N]: the thresholded state was already valid
    solve_ms: np.ndarray  # float[N]: wall time per frame
    cycle_bans: int  # size of the lazy cycle-ban pool after the call

    @property
    def n_timed_out(self) -> int:
        return int(self.timed_out.sum())


_LIVE_SOLVERS: weakref.WeakSet = weakref.WeakSet()


@atexit.register
def _delete_live_solvers() -> None:
    """Free persistent solvers before interpreter teardown, where pysat's `__del__` fails noisily."""
    for s in list(_LIVE_SOLVERS):
        s.delete()


class _Feasibility:
    """A persistent SAT solver over the hard clauses, to test assignments and repair timeouts."""

    def __init__(self, clauses: list[list[int]]) -> None:
        self._s = Solver(name="m22", bootstrap_with=clauses)
        _LIVE_SOLVERS.add(self._s)

    def add(self, clause: list[int]) -> None:
        self._s.add_clause(clause)

    def feasible(self, lits: list[int]) -> bool:
        return bool(self._s.solve(assumptions=lits))

    def any_model_near(self, lits: list[int], n_features: int) -> np.ndarray:
        """Some model, steered towards `lits` by phases (used only when a solve timed out)."""
        self._s.set_phases(lits)
        if not self._s.solve():
            raise SolverError("the hard constraints are unsatisfiable")
        model = self._s.get_model()
        out = np.zeros(n_features, dtype=bool)
        for lit in model:
            if 0 < lit <= n_features:
                out[lit - 1] = True
        return out

    def close(self) -> None:
        self._s.delete()


class _RC2Backend:
    """A fresh `RC2Stratified` per frame from the cached hard formula (adapt, exhaust, minz, blo=cluster)."""

    def __init__(self, clauses: list[list[int]], n_vars: int, n_features: int) -> None:
        from pysat.formula import WCNF

        self.n_features = n_features
        self.hard = WCNF()
        for c in clauses:
            self.hard.append(c)
        self.hard.nv = max(self.hard.nv, n_vars)

    def add_hard(self, clause: list[int]) -> None:
        self.hard.append(clause)

    def solve(self, weights: np.ndarray, timeout: float | None) -> tuple[np.ndarray | None, bool]:
        from pysat.examples.rc2 import RC2Stratified

        w = self.hard.copy()
        for i, wi in enumerate(weights.tolist()):
            if wi > 0:
                w.append([i + 1], weight=wi)
            elif wi < 0:
                w.append([-(i + 1)], weight=-wi)
        rc2 = RC2Stratified(w, solver="g3", adapt=True, exhaust=True, minz=True, blo="cluster")
        timer = None
        try:
            if timeout is not None:
                timer = threading.Timer(timeout, rc2.interrupt)
                timer.start()
            model = rc2.compute(expect_interrupt=timeout is not None)
        finally:
            if timer is not None:
                timer.cancel()
            rc2.delete()
        if model is None:
            return None, True
        out = np.zeros(self.n_features, dtype=bool)
        for lit in model:
            if 0 < lit <= self.n_features:
                out[lit - 1] = True
        return out, False


class _CpSatBackend:
    """One CP-SAT model for the task; each frame sets a new objective (1 worker, fixed seed)."""

    #: presolve costs more than it saves on small models (measured: tables 8x6 1.6 -> 1.0 ms),
    #: and helps on large ones (blocksworld 12: 18 ms median without it, 8 ms with it)
    PRESOLVE_MIN_VARS = 200

    def __init__(self, enc: Encoding) -> None:
        from ortools.sat.python import cp_model

        self._cp = cp_model
        self.n_features = enc.n_features
        self.model = cp_model.CpModel()
        self.x = [self.model.NewBoolVar(f"v{i + 1}") for i in range(enc.n_vars)]
        # cardinality groups as native AtMostOne / ExactlyOne (no auxiliaries), the rest as clauses
        n_vars = enc.n_features
        for g in enc.groups:
            c = enc.constraints[g.constraint]
            if c.kind in ("at_most_one", "exactly_one"):
                lits = [self.x[enc.var(a) - 1] for a in c.atoms]
                (self.model.AddExactlyOne if c.kind == "exactly_one" else self.model.AddAtMostOne)(lits)
            else:
                for cl in enc.clauses[g.start : g.end]:
                    self.add_hard(list(cl))
                    n_vars = max(n_vars, max(abs(v) for v in cl))
        self.presolve = n_vars >= self.PRESOLVE_MIN_VARS

    def _lit(self, lit: int):
        v = self.x[abs(lit) - 1]
        return v if lit > 0 else v.Not()

    def add_hard(self, clause: list[int]) -> None:
        self.model.AddBoolOr([self._lit(l) for l in clause])

    def solve(self, weights: np.ndarray, timeout: float | None) -> tuple[np.ndarray | None, bool]:
        cp = self._cp
        nz = np.flatnonzero(weights)
        obj = self.model.Proto().objective  # maximise sum w x: CP-SAT minimises -sum w x
        obj.vars.clear()
        obj.coeffs.clear()
        obj.clear_offset()
        obj.vars.extend(nz.tolist())
        obj.coeffs.extend((-weights[nz]).tolist())
        obj.scaling_factor = -1.0
        solver = cp.CpSolver()
        p = solver.parameters
        p.num_workers = 1
        p.random_seed = 0
        p.cp_model_presolve = self.presolve
        if not self.presolve:
            p.symmetry_level = 0
        if timeout is not None:
            p.max_time_in_seconds = float(timeout)
        status = solver.Solve(self.model)
        if status == cp.OPTIMAL:
            timed_out = False
        elif status == cp.FEASIBLE:
            timed_out = True
        elif status == cp.INFEASIBLE:
            raise SolverError("the hard constraints are unsatisfiable")
        else:
            return None, True
        vals = np.fromiter(solver.ResponseProto().solution, dtype=np.int64, count=len(self.x))[: self.n_features]
        return vals.astype(bool), timed_out


class MaxSatSampler(Sampler):
    """Exact maximum-likelihood valid state under the compiled hard constraints.

    Parameters (keyword-only): `backend` ("rc2", "cpsat", or "compiled": exact MAP, marginals
    and samples from a compiled circuit, `CompiledSampler`, which itself falls back to CP-SAT
    past its budget), `rules` (constraint rules, default
    all sound ones), `threshold`, `timeout` (seconds per frame, None for no limit), `scale`
    (integer weight units per nat, at least 1e6 for the exactness bound), `cycles` ("lazy" or
    "eager"), `cycle_encoding` for eager bans, `marginal_samples` (perturb-and-MAP draws when the
    task is too large to enumerate), `max_states` (enumeration cap for exact marginals) and
    `fast_path` (skip the solver when the thresholded state is already valid).
    """

    def __init__(
        self,
        task,
        *,
        backend: str = "cpsat",
        rules: Any = None,
        threshold: float = 0.5,
        timeout: float | None = 10.0,
        scale: float = 1e6,
        cycles: str = "lazy",
        cycle_encoding: str = "closure",
        marginal_samples: int = 64,
        max_states: int = 200_000,
        random_state: Any = 0,
        fast_path: bool = True,
    ) -> None:
        super().__init__(task, threshold=threshold)
        self.backend = backend
        self.rules = rules
        self.timeout = timeout
        self.scale = scale
        self.cycles = cycles
        self.cycle_encoding = cycle_encoding
        self.marginal_samples = marginal_samples
        self.max_states = max_states
        self.random_state = random_state
        self.fast_path = fast_path

    # ---------------------------------------------------------------- fitting
    def fit(self, states: np.ndarray | None = None, *, constraints: tuple[Constraint, ...] | None = None) -> MaxSatSampler:
        """Compile the hard constraints and build the solver once. `states`: observed ground truth
        for the co-occurrence rule (default: the reachable states when enumerable)."""
        from fss_sat.constraints.derive import derive_constraints

        self._validate_params()
        if self.backend not in BACKENDS:
            raise InputError(f"unknown MaxSAT backend '{self.backend}': choose from {', '.join(BACKENDS)}")
        if self.cycles not in ("lazy", "eager"):
            raise InputError(f"cycles must be 'lazy' or 'eager', got '{self.cycles}'")
        cfg = ConstraintConfig(cycle_encoding=self.cycle_encoding, cooc_max_states=self.max_states)
        cons = constraints if constraints is not None else derive_constraints(self.task, rules=self.rules, cooc_states=states, config=cfg)
        self.constraints_ = cons
        self.encoding_ = encode(self.task, cons, cfg)
        if self.cycles == "lazy":
            self._acyclic = [c for c in cons if c.kind == "acyclic"]
            base = encode(self.task, [c for c in cons if c.kind != "acyclic"], cfg)
        else:
            self._acyclic = []
            base = self.encoding_
        clauses = [list(c) for c in base.clauses]
        self._solver_encoding = base
        self._feas = _Feasibility(clauses)
        if self.backend == "compiled":  # the one import between the two: the fallback is passed in
            from fss_sat.samplers.compiled import CompiledSampler

            def cpsat() -> MaxSatSampler:
                return MaxSatSampler(
                    self.task, backend="cpsat", rules=self.rules, threshold=self.threshold,
                    timeout=self.timeout, max_states=self.max_states,
                )

            self._backend = CompiledSampler(
                self.task, threshold=self.threshold, rules=self.rules, max_states=self.max_states, timeout=self.timeout,
                fallback=cpsat,
            ).fit(states, constraints=cons)
        elif self.backend == "rc2":
            self._backend = _RC2Backend(clauses, base.n_vars, self.task.n_features)
        else:
            self._backend = _CpSatBackend(base)
        self.cycle_bans_: list[tuple[str, ...]] = []
        self._ban_keys: set[tuple[str, ...]] = set()
        self._exact = None
        self.fitted_ = True
        return self

    # ---------------------------------------------------------------- solving
    def integer_weights(self, P: np.ndarray) -> np.ndarray:
        """`round(w * scale)` as int64, `w` the threshold-shifted log-odds."""
        return np.rint(log_odds(P, self.threshold) * self.scale).astype(np.int64)

    def _cycle_in(self, bits: np.ndarray) -> tuple[str, ...] | None:
        true = bits
        for c in self._acyclic:
            edges = [a for a in c.atoms if true[self.task.index[a]]]
            cyc = find_cycle(edges)
            if cyc is not None:
                pred = c.atoms[0].split("(")[0]
                return tuple(f"{pred}({cyc[i]},{cyc[i + 1]})" for i in range(len(cyc) - 1))
        return None

    def _add_ban(self, edges: tuple[str, ...]) -> None:
        key = tuple(sorted(edges))
        if key in self._ban_keys:  # pragma: no cover - a banned cycle cannot reappear
            raise SolverError(f"cycle {edges} reappeared after its ban")
        self._ban_keys.add(key)
        self.cycle_bans_.append(edges)
        clause = [-(self.task.index[e] + 1) for e in edges]
        self._backend.add_hard(clause)
        self._feas.add(clause)

    def _solve_frame(self, weights: np.ndarray) -> tuple[np.ndarray, bool, bool]:
        """(state, timed_out, fast_path) for one frame of integer weights."""
        greedy = weights > 0
        lits = [int(i + 1) if g else -int(i + 1) for i, g in enumerate(greedy)]
        if self.fast_path and self._feas.feasible(lits) and self._cycle_in(greedy) is None:
            return greedy, False, True
        if not weights.any():  # every valid state is optimal (and RC2 cannot take zero soft clauses)
            return self._repair(lits), False, False
        deadline = None if self.timeout is None else time.perf_counter() + self.timeout
        while True:
            left = None if deadline is None else max(1e-3, deadline - time.perf_counter())
            bits, timed_out = self._backend.solve(weights, left)
            if bits is None:  # no solution before the timeout: any valid state near the threshold
                bits = self._repair(lits)
                return bits, True, False
            cyc = self._cycle_in(bits)
            if cyc is None:
                return bits, timed_out, False
            self._add_ban(cyc)
            if timed_out or (deadline is not None and time.perf_counter() > deadline):
                return self._repair(lits), True, False

    def _repair(self, lits: list[int]) -> np.ndarray:
        while True:
            bits = self._feas.any_model_near(lits, self.task.n_features)
            cyc = self._cycle_in(bits)
            if cyc is None:
                return bits
            self._add_ban(cyc)

    def _compiled(self):
        """The delegate `CompiledSampler` (backend "compiled"), threshold kept in sync."""
        self._backend.threshold = self.threshold
        return self._backend

    def predict(self, P: np.ndarray) -> np.ndarray:
        arr = self._check(P)
        if self.backend == "compiled":
            t0 = time.perf_counter()
            out = self._compiled().predict(arr)
            ms = np.full(arr.shape[0], (time.perf_counter() - t0) * 1e3 / max(1, arr.shape[0]))
            no = np.zeros(arr.shape[0], dtype=bool)
            self.result_ = MaxSatResult(no, no.copy(), ms, len(self.cycle_bans_))
            return out
        W = self.integer_weights(arr)
        N = arr.shape[0]
        out = np.zeros(arr.shape, dtype=bool)
        timed = np.zeros(N, dtype=bool)
        fast = np.zeros(N, dtype=bool)
        ms = np.zeros(N)
        for r in range(N):
            t0 = time.perf_counter()
            out[r], timed[r], fast[r] = self._solve_frame(W[r])
            ms[r] = (time.perf_counter() - t0) * 1e3
        self.result_ = MaxSatResult(timed, fast, ms, len(self.cycle_bans_))
        return out

    # ---------------------------------------------------------------- marginals
    def _exact_sampler(self):
        """An `ExactSampler` over the reachable states, or None when BFS passes `max_states`."""
        if self._exact is None:
            from fss_sat.samplers.exact import ExactSampler

            try:
                self._exact = ExactSampler(self.task, threshold=self.threshold, max_states=self.max_states).fit()
            except StateSpaceError:
                self._exact = False
        return self._exact or None

    def predict_proba(self, P: np.ndarray) -> np.ndarray:
        """Exact constrained marginals when enumerable, else a perturb-and-MAP estimate.

        `marginals_exact_` says which one the last call returned.
        """
        arr = self._check(P)
        if self.backend == "compiled":
            out = self._compiled().predict_proba(arr)
            self.marginals_exact_ = self._backend.marginals_exact_
            return out
        exact = self._exact_sampler()
        if exact is not None:
            exact.threshold = self.threshold
            self.marginals_exact_ = True
            return exact.predict_proba(arr)
        self.marginals_exact_ = False
        samples = self._perturb_and_map(arr, self.marginal_samples, rng_of(self.random_state))
        return samples.mean(axis=1)

    def _perturb_and_map(self, arr: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
        """MAP under log-odds perturbed by logistic noise (a difference of two Gumbels)."""
        N, F = arr.shape
        out = np.zeros((N, n, F), dtype=bool)
        base = log_odds(arr, self.threshold)
        for r in range(N):
            for k in range(n):
                noise = rng.logistic(size=F)
                w = np.rint((base[r] + noise) * self.scale).astype(np.int64)
                out[r, k] = self._solve_frame(w)[0]
        return out

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        """Valid states: exact posterior draws when enumerable, perturb-and-MAP otherwise. (N, n, F)."""
        arr, n, rng = self._check_sample(P, n, random_state)
        if self.backend == "compiled":
            out = self._compiled().sample(arr, n, rng)
            self.samples_exact_ = self._backend.samples_exact_
            return out
        exact = self._exact_sampler()
        if exact is not None:
            exact.threshold = self.threshold
            self.samples_exact_ = True
            return exact.sample(arr, n, rng)
        self.samples_exact_ = False
        return self._perturb_and_map(arr, n, rng)

    def satisfies(self, bits: np.ndarray) -> bool:
        """Whether a feature row satisfies all compiled hard constraints (cycles included)."""
        self._ensure_fitted()
        row = np.asarray(bits, dtype=bool)
        lits = [int(i + 1) if v else -int(i + 1) for i, v in enumerate(row)]
        return self._feas.feasible(lits) and self._cycle_in(row) is None

    @property
    def hard_encoding(self) -> Encoding:
        self._ensure_fitted()
        return self.encoding_
