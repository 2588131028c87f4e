"""Maximum-likelihood valid state by weighted MaxSAT (the rc2 or cpsat backend of `fss_sat.solve`).

Objective: maximise `sum_i x_i w_i` with `w_i = logit(p_i) - logit(t)` over assignments that
satisfy the task's hard constraints. The soft clauses are unit clauses weighted by
`round(|w_i| * scale)`; with `scale >= 1e6` per nat the returned state is within `F / scale`
nats of the true optimum (each of F weights is off by at most half a unit, on both sides).

Speed-ups that keep the answer exact:
- *fast path*: when the thresholded state already satisfies the hard constraints it is the
  unconstrained optimum, hence the constrained one; no MaxSAT call is made;
- *acyclicity* (`cycles`): `"auto"` (the default) solves with lazy bans, but a frame with
  fewer atoms above the threshold than half the exactly-one groups (evidence too thin for any
  valid state) or past `tiers.AUTO_BANS_PER_FRAME` new bans switches to the strong encoding:
  with cpsat, `"levels"` when every acyclic relation is functional (`tiers.ranked_backend`),
  else the closure; with rc2, the closure. `"levels"` (cpsat) gives CP-SAT one level integer
  per node of each acyclic relation, `level(a) > level(b)` enforced whenever edge `a -> b` is
  true, plus the forest cuts of `fss_sat.constraints.forest` for functional relations (without
  them the linear relaxation is weak: blocksworld 8, every p = 0, 10 s timeouts); `"eager"`
  adds the transitive-closure clauses; `"lazy"` leaves acyclicity out of the solver and bans
  each cycle a solution shows, re-solving (the pool is kept across frames). Lazy bans are the
  cheapest on noisy views and stall when every probability is low: the cheapest assignment is
  a cycle at every re-solve (measured by `benchmarks/bench_adversarial.py`);
- each backend is built once per task (`fss_sat.solve.make_backend`; cpsat changes only the
  objective, rc2 restarts from a cached formula), and a frame solved before gets the same
  answer from memory, timeout flag and gap included (`SOLVED_CACHE` frames, by integer weights).
A frame whose solve passes `timeout` returns the best valid state found, flagged in `result_`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from fss_sat.constraints.base import Constraint, ConstraintConfig, find_cycle
from fss_sat.encode import Encoding, encode
from fss_sat.errors import InputError, SolverError, StateSpaceError
from fss_sat.samplers.base import MaxSatResult, Sampler, log_odds, rng_of
from fss_sat.samplers.tiers import AUTO_BANS_PER_FRAME, SOLVED_CACHE, cpsat_backend, portfolio_circuit, ranked_backend, ranked_is_strong
from fss_sat.solve import INFEASIBLE, SatOracle, make_backend

BACKENDS = ("rc2", "cpsat", "compiled")  # "compiled": delegate to CompiledSampler


class MaxSatSampler(Sampler):
    """Exact maximum-likelihood valid state under the compiled hard constraints.

    Parameters (keyword-only): `backend` ("rc2", "cpsat", or "compiled": exact MAP, marginals
    and samples from a compiled circuit, `CompiledSampler`, which itself falls back to CP-SAT
    past its budget), `rules` (constraint rules, default
    all sound ones), `threshold`, `timeout` (seconds per frame, None for no limit), `scale`
    (integer weight units per nat, at least 1e6 for the exactness bound), `cycles` ("auto",
    "levels" (cpsat only), "eager" or "lazy": module docstring),
    `cycle_encoding` for eager bans, `marginal_samples` (perturb-and-MAP draws when the
    task is too large to enumerate), `max_states` (enumeration cap for exact marginals) and
    `fast_path` (skip the solver when the thresholded state is already valid) and
    `portfolio` (per frame: the fast path, then a compiled circuit when the task is small enough
    for one, `PORTFOLIO_MAX_FEATURES` and `PORTFOLIO_MAX_NODES`, then the solver; every tier is
    exact, `result_.by_circuit` says which frames the circuit answered).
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
        cycles: str = "auto",
        cycle_encoding: str = "closure",
        marginal_samples: int = 64,
        max_states: int = 200_000,
        random_state: Any = 0,
        fast_path: bool = True,
        portfolio: bool = True,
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
        self.portfolio = portfolio

    # ---------------------------------------------------------------- fitting
    def fit(self, states: np.ndarray | None = None, *, constraints: tuple[Constraint, ...] | None = None) -> MaxSatSampler:
        """Compile the hard constraints and build the solver once. `states`: observed ground truth
        for the co-occurrence rule (default: the reachable states when enumerable)."""
        from fss_sat.constraints.derive import derive_constraints

        self._validate_params()
        if self.backend not in BACKENDS:
            raise InputError(f"unknown MaxSAT backend '{self.backend}': choose from {', '.join(BACKENDS)}")
        mode = self.cycle_mode
        self._eager: Any = None  # "auto": builds the closure backend a stalling frame switches to
        self._eager_backend: Any = None
        cfg = ConstraintConfig(cycle_encoding=self.cycle_encoding, cooc_max_states=self.max_states)
        cons = constraints if constraints is not None else derive_constraints(self.task, rules=self.rules, cooc_states=states, config=cfg)
        self.constraints_ = cons
        self.encoding_ = encode(self.task, cons, cfg)
        self._sparse = sum(c.kind == "exactly_one" for c in cons) / 2  # fewer true atoms: a frame lacking evidence
        if mode in ("lazy", "levels", "auto"):
            self._acyclic = [c for c in cons if c.kind == "acyclic"]
            base = encode(self.task, [c for c in cons if c.kind != "acyclic"], cfg)
        else:
            self._acyclic = []
            base = self.encoding_
        clauses = [list(c) for c in base.clauses]
        self._solver_encoding = base
        self._feas = SatOracle(clauses)
        if self.backend == "compiled":  # the one import between the two: the fallback is passed in
            from fss_sat.samplers.compiled import CompiledSampler

            def cpsat() -> MaxSatSampler:
                return MaxSatSampler(
                    self.task, backend="cpsat", rules=self.rules, threshold=self.threshold,
                    timeout=self.timeout, max_states=self.max_states, portfolio=False,  # the circuit failed
                )

            self._backend = CompiledSampler(
                self.task, threshold=self.threshold, rules=self.rules, max_states=self.max_states, timeout=self.timeout,
                fallback=cpsat,
            ).fit(states, constraints=cons)
        elif self.backend == "rc2":
            self._backend = make_backend("rc2", clauses, base.n_vars)
            if mode == "auto" and self._acyclic:
                self._eager = lambda: make_backend("rc2", [list(c) for c in self.encoding_.clauses], self.encoding_.n_vars)
        elif mode == "levels":
            self._backend, _ = ranked_backend(base, self._acyclic, self.task.index)
        else:
            self._backend = cpsat_backend(base)
            if mode == "auto" and self._acyclic:
                self._eager = lambda: self._strong_backend(base)
        self._circuit = portfolio_circuit(self.encoding_) if self.portfolio and self.backend != "compiled" else None
        self.cycle_bans_: list[tuple[str, ...]] = []
        self._ban_keys: set[tuple[str, ...]] = set()
        self._solved: dict[bytes, tuple] = {}  # integer weights -> (state, timed out, gap bound)
        self._exact = None
        self.fitted_ = True
        return self

    def _strong_backend(self, base: Encoding):
        """The cpsat backend a stalling frame switches to: levels with forest cuts when every
        acyclic relation is functional, else the closure encoding."""
        if ranked_is_strong(base, self._acyclic):
            return ranked_backend(base, self._acyclic, self.task.index)[0]
        return cpsat_backend(self.encoding_)

    @property
    def cycle_mode(self) -> str:
        """The acyclicity encoding in use (`cycles`, validated against the backend)."""
        if self.cycles not in ("auto", "levels", "eager", "lazy"):
            raise InputError(f"cycles must be 'auto', 'levels', 'eager' or 'lazy', got '{self.cycles}'")
        if self.cycles == "levels" and self.backend == "rc2":
            raise InputError("cycles='levels' needs the cpsat backend (rc2 takes 'auto', 'eager' or 'lazy')")
        return self.cycles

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
        """(state, timed_out, fast_path) for one frame of integer weights; the proven gap of
        the state, in weight units, is left in `self._gap`."""
        self._gap = 0
        state, timed_out, fast = self._solve_frame_inner(weights)
        if timed_out:
            cost = int(np.abs(weights)[state != (weights > 0)].sum())
            self._gap = max(0, cost - self._bound)
        return state, timed_out, fast

    def _solve_frame_inner(self, weights: np.ndarray) -> tuple[np.ndarray, bool, bool]:
        self._bound = 0  # a proven lower bound on the violated weight (0 always is one)
        greedy = weights > 0
        lits = [int(i + 1) if g else -int(i + 1) for i, g in enumerate(greedy)]
        if self.fast_path and self._feas.feasible(lits) and self._cycle_in(greedy) is None:
            return greedy, False, True
        if self._circuit is not None:
            return self._circuit.map(weights[None, :] / self.scale)[0], False, False
        if not weights.any():  # every valid state is optimal 
            return self._repair(lits), False, False
        deadline = None if self.timeout is None else time.perf_counter() + self.timeout
        backend, bans = self._backend, 0
        if self._eager is not None and int(greedy.sum()) < self._sparse:  # lazy bans would stall
            backend = self._eager_backend = self._eager_backend or self._eager()
        while True:
            left = None if deadline is None else max(1e-3, deadline - time.perf_counter())
            res = backend.solve(weights=weights, timeout=left)
            if res.status == INFEASIBLE:
                raise SolverError("the hard constraints are unsatisfiable")
            if res.bound is not None:  # a bound without lazy bans is a bound with them too
                self._bound = max(self._bound, int(res.bound))
            timed_out = res.timed_out
            bits = None if res.model is None else res.model[: self.task.n_features]
            if bits is None:  # no solution before the timeout: any valid state near the threshold
                bits = self._repair(lits)
                return bits, True, False
            cyc = self._cycle_in(bits)
            if cyc is None:
                return bits, timed_out, False
            self._add_ban(cyc)
            bans += 1
            if self._eager is not None and bans > AUTO_BANS_PER_FRAME:  # lazy bans stall: the closure
                backend = self._eager_backend = self._eager_backend or self._eager()
            if timed_out or (deadline is not None and time.perf_counter() > deadline):
                return self._repair(lits), True, False

    def _repair(self, lits: list[int]) -> np.ndarray:
        while True:
            bits = self._feas.model_near(lits, self.task.n_features)
            if bits is None:
                raise SolverError("the hard constraints are unsatisfiable")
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
            res = self._compiled().result_
            self.result_ = MaxSatResult(res.timed_out, res.fast_path, ms, len(self.cycle_bans_), res.gap_bound)
            return out
        W = self.integer_weights(arr)
        N = arr.shape[0]
        out = np.zeros(arr.shape, dtype=bool)
        timed = np.zeros(N, dtype=bool)
        fast = np.zeros(N, dtype=bool)
        ms = np.zeros(N)
        gap = np.zeros(N)
        by_circuit = np.zeros(N, dtype=bool)
        if self._circuit is not None:  # fast path per frame, then one batched circuit pass
            t0 = time.perf_counter()
            for r in range(N):
                out[r] = W[r] > 0
                fast[r] = self.fast_path and self.satisfies(out[r])
            rest = np.flatnonzero(~fast)
            if rest.size:
                out[rest] = self._circuit.map(W[rest] / self.scale)
                by_circuit[rest] = True
            ms[:] = (time.perf_counter() - t0) * 1e3 / max(1, N)
            self.result_ = MaxSatResult(timed, fast, ms, len(self.cycle_bans_), gap, by_circuit)
            return out
        for r in range(N):
            t0 = time.perf_counter()
            key = W[r].tobytes()  # a frame solved before (an estimator seeing nothing repeats itself)
            if key in self._solved:
                out[r], timed[r], gap[r] = self._solved[key]
            else:
                out[r], timed[r], fast[r] = self._solve_frame(W[r])
                gap[r] = self._gap / self.scale if timed[r] else 0.0
                if not fast[r] and len(self._solved) < SOLVED_CACHE:
                    self._solved[key] = (out[r].copy(), timed[r], gap[r])
            ms[r] = (time.perf_counter() - t0) * 1e3
        self.result_ = MaxSatResult(timed, fast, ms, len(self.cycle_bans_), gap, by_circuit)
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
        if self._circuit is not None:  # exact, in linear passes
            self.marginals_exact_ = True
            return np.clip(self._circuit.marginals(log_odds(arr, self.threshold)), 0.0, 1.0)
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
        if self._circuit is not None:
            self.samples_exact_ = True
            return self._circuit.sample(log_odds(arr, self.threshold), n, rng)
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
