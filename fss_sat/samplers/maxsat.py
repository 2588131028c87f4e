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

Threads: CP-SAT and RC2 backends and the SAT oracle are not thread-safe, so each thread that
uses a fitted sampler (or a shallow copy of it) gets its own, built on first use from the
fitted encodings (`_SolverPool`; `fit` builds the fitting thread's). The lazy cycle-ban pool
(`cycle_bans_`) and the solved-frame cache are shared under a lock, and a thread's solvers
take up the bans other threads found before each frame: bans are sound clauses (a cycle is
never valid), so every answer stays the exact optimum and a batch split across threads gets
the serial answer (frames whose optimum is not unique, or that time out, may differ, as they
may between two serial call orders). `result_` is written under a lock; `predict_with_result`
returns it with the states.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from fss_sat.constraints.base import Constraint, ConstraintConfig, find_cycle
from fss_sat.encode import Encoding, encode
from fss_sat.errors import InputError, SolverError, StateSpaceError
from fss_sat.samplers.base import MaxSatResult, Sampler, at_threshold, distinct_weights, log_odds, rng_of
from fss_sat.samplers.tiers import (
    AUTO_BANS_PER_FRAME,
    MATCHING_BATCH_MIN_NODES,
    MATCHING_MAX_NODES,
    MATCHING_ONE_FRAME_MIN_NODES,
    MATCHING_ONE_FRAME_NODES,
    MATCHING_TRIAL,
    SOLVED_CACHE,
    cpsat_backend,
    portfolio_circuit,
    ranked_backend,
    ranked_is_strong,
)
from fss_sat.solve import INFEASIBLE, SatOracle, make_backend

BACKENDS = ("rc2", "cpsat", "compiled")  # "compiled": delegate to CompiledSampler


class _Solvers:
    """One thread's solvers: the MaxSAT backend (None with the "compiled" backend), the SAT
    oracle, the strong backend a stalling frame switches to (built on first need), and how many
    bans of the shared pool they hold."""

    __slots__ = ("backend", "feas", "make_strong", "strong", "synced")

    def __init__(self, backend: Any, feas: SatOracle, make_strong: Callable[[], Any] | None) -> None:
        self.backend = backend
        self.feas = feas
        self.make_strong = make_strong  # None: no switch (eager / levels / lazy, or no acyclic relation)
        self.strong: Any = None
        self.synced = 0

    def strong_backend(self) -> Any:
        if self.strong is None:
            self.strong = self.make_strong()
        return self.strong


class _SolverPool:
    """What a fitted `MaxSatSampler` solves with, shared by its shallow copies and threads.

    Per thread: a `_Solvers`, built from the fitted encodings on first use. Shared, under
    `lock`: the cycle-ban pool (`bans`, append-only, `index` by sorted edges), the solved-frame
    cache (`solved`) and the enumeration sampler for marginals (`exact`, built once)."""

    def __init__(
        self, task: Any, backend: str, mode: str, encoding: Encoding, base: Encoding, acyclic: list[Constraint]
    ) -> None:
        self.task = task
        self.backend = backend
        self.mode = mode
        self.encoding = encoding  # every hard constraint
        self.base = base  # without the acyclic constraints where the solver handles them apart
        self.acyclic = acyclic
        self.bans: list[tuple[str, ...]] = []
        self.index: dict[tuple[str, ...], int] = {}
        self.solved: dict[bytes, tuple] = {}  # integer weights -> (state, timed out, gap bound)
        self.exact: Any = None  # None: not built yet; False: BFS passed max_states
        self._init_transient()

    def _init_transient(self) -> None:
        self.lock = threading.Lock()
        self.exact_lock = threading.Lock()
        self.local = threading.local()

    def __getstate__(self) -> dict[str, Any]:  # solvers and locks are rebuilt where the copy is used
        return {k: v for k, v in self.__dict__.items() if k not in ("lock", "exact_lock", "local")}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._init_transient()

    def build(self) -> _Solvers:
        """Fresh solvers over the fitted encodings (no bans yet: `solvers` adds them)."""
        base, enc = self.base, self.encoding
        clauses = [list(c) for c in base.clauses]
        feas = SatOracle(clauses)
        strong = None
        if self.backend == "compiled":
            backend = None
        elif self.backend == "rc2":
            backend = make_backend("rc2", clauses, base.n_vars)
            if self.mode == "auto" and self.acyclic:
                def strong() -> Any:
                    return make_backend("rc2", [list(c) for c in enc.clauses], enc.n_vars)
        elif self.mode == "levels":
            backend, _ = ranked_backend(base, self.acyclic, self.task.index)
        else:
            backend = cpsat_backend(base)
            if self.mode == "auto" and self.acyclic:
                def strong() -> Any:
                    return self._strong_cpsat()
        return _Solvers(backend, feas, strong)

    def _strong_cpsat(self) -> Any:
        """The cpsat backend a stalling frame switches to: levels with forest cuts when every
        acyclic relation is functional, else the closure encoding."""
        if ranked_is_strong(self.base, self.acyclic):
            return ranked_backend(self.base, self.acyclic, self.task.index)[0]
        return cpsat_backend(self.encoding)

    def solvers(self) -> _Solvers:
        """This thread's solvers, holding every ban of the pool."""
        s = getattr(self.local, "solvers", None)
        if s is None:
            s = self.local.solvers = self.build()
        self.sync(s)
        return s

    def sync(self, s: _Solvers) -> None:
        if s.synced == len(self.bans):
            return
        with self.lock:
            new = self.bans[s.synced :]
        for edges in new:
            clause = [-(self.task.index[e] + 1) for e in edges]
            if s.backend is not None:
                s.backend.add_hard(clause)
            s.feas.add(clause)
        s.synced += len(new)

    def add_ban(self, s: _Solvers, edges: tuple[str, ...]) -> None:
        """Ban the cycle `edges` in the pool and in this thread's solvers."""
        key = tuple(sorted(edges))
        with self.lock:
            at = self.index.get(key)
            if at is not None and at < s.synced:  # pragma: no cover - a banned cycle cannot reappear
                raise SolverError(f"cycle {edges} reappeared after its ban")
            if at is None:  # else another thread found it first
                self.index[key] = len(self.bans)
                self.bans.append(edges)
        self.sync(s)

    def cached(self, key: bytes) -> tuple | None:
        with self.lock:
            return self.solved.get(key)

    def remember(self, key: bytes, value: tuple) -> None:
        with self.lock:
            if len(self.solved) < SOLVED_CACHE:
                self.solved.setdefault(key, value)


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
    for one, `PORTFOLIO_MAX_FEATURES` and `PORTFOLIO_MAX_NODES`, then the matching tier, then the
    solver; every tier is exact, `result_.by_circuit` and `result_.by_matching` say which frames
    the circuit and the matching tier answered; `"no-circuit"`: every tier but the circuit,
    for a task whose circuit is known not to fit).

    Parameters are stored unchanged and checked at `fit`; `backend`, `rules`, `cycles`,
    `cycle_encoding` and `portfolio` take effect at the next `fit`, the others per call.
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
        portfolio: bool | str = True,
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
        """Compile the hard constraints and build this thread's solvers once. `states`: observed
        ground truth for the co-occurrence rule (default: the reachable states when enumerable)."""
        from fss_sat.constraints.derive import derive_constraints

        self._validate_params()
        if self.backend not in BACKENDS:
            raise InputError(f"unknown MaxSAT backend '{self.backend}': choose from {', '.join(BACKENDS)}")
        mode = self.cycle_mode
        cfg = ConstraintConfig(cycle_encoding=self.cycle_encoding, cooc_max_states=self.max_states)
        cons = constraints if constraints is not None else derive_constraints(self.task, rules=self.rules, cooc_states=states, config=cfg)
        encoding = encode(self.task, cons, cfg)
        if mode in ("lazy", "levels", "auto"):
            acyclic = [c for c in cons if c.kind == "acyclic"]
            base = encode(self.task, [c for c in cons if c.kind != "acyclic"], cfg)
        else:
            acyclic, base = [], encoding
        delegate = None
        if self.backend == "compiled":  # the one import between the two: the fallback is passed in
            from fss_sat.samplers.compiled import CompiledSampler

            def cpsat() -> MaxSatSampler:
                return MaxSatSampler(
                    self.task, backend="cpsat", rules=self.rules, threshold=self.threshold,
                    timeout=self.timeout, max_states=self.max_states, portfolio="no-circuit",  # the circuit failed
                )

            delegate = CompiledSampler(
                self.task, threshold=self.threshold, rules=self.rules, max_states=self.max_states, timeout=self.timeout,
                fallback=cpsat,
            ).fit(states, constraints=cons)
        pool = _SolverPool(self.task, self.backend, mode, encoding, base, acyclic)
        pool.solvers()  # this thread's, now: a backend that cannot be built fails here, not in predict
        self.constraints_ = cons
        self.encoding_ = encoding
        self._sparse = sum(c.kind == "exactly_one" for c in cons) / 2  # fewer true atoms: a frame lacking evidence
        self._acyclic = acyclic
        self._solver_encoding = base
        self._delegate = delegate
        self._circuit = portfolio_circuit(encoding) if self.portfolio is True and delegate is None else None
        self._matching = None
        if self.portfolio and delegate is None:  # with a circuit too: it answers single frames of a large one
            from fss_sat.samplers.matching import MatchingRoute

            self._matching = MatchingRoute.build(self.task.n_features, self.task.index, cons)
        self._roots = None
        if self._matching is not None:  # the matching route's root for a whole batch at once
            from fss_sat.samplers.matching_batch import RootBatch

            self._roots = RootBatch(self._matching)
        self._matching_tally = [0, 0]  # frames tried, frames given up (see `_matching_pays`)
        self._pool = pool
        self.cycle_bans_: list[tuple[str, ...]] = pool.bans  # shared by every thread, under the pool's lock
        self._solved = pool.solved
        self.fitted_ = True
        return self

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

    def _solve_frame(self, s: _Solvers, weights: np.ndarray) -> tuple[np.ndarray, bool, bool, int, bool]:
        """(state, timed_out, fast_path, gap, matched) for one frame of integer weights with this
        thread's solvers `s`; `gap` is the proven gap of the state in weight units, `matched`
        whether the matching tier answered."""
        state, timed_out, fast, bound, matched = self._solve_frame_inner(s, weights)
        gap = 0
        if timed_out:
            cost = int(np.abs(weights)[state != (weights > 0)].sum())
            gap = max(0, cost - bound)
        return state, timed_out, fast, gap, matched

    def _solve_frame_inner(self, s: _Solvers, weights: np.ndarray) -> tuple[np.ndarray, bool, bool, int, bool]:
        """(state, timed_out, fast_path, bound, matched): `bound` is a proven lower bound on the
        violated weight (0 always is one)."""
        bound = 0
        greedy = weights > 0
        if self._matching is not None and self._circuit is None and self._matching_pays():  # branch and bound, when it proves its answer
            bits = self._matching.solve(weights, max_nodes=MATCHING_MAX_NODES)
            self._matching_tally[0] += 1
            if bits is not None:  # optimal; it is the thresholded state exactly when that one is valid
                fast = self.fast_path and bool(np.array_equal(bits, greedy))
                return bits, False, fast, bound, not fast
            self._matching_tally[1] += 1
        lits = [int(i + 1) if g else -int(i + 1) for i, g in enumerate(greedy)]
        if self.fast_path and s.feas.feasible(lits) and self._cycle_in(greedy) is None:
            return greedy, False, True, bound, False
        if self._circuit is not None:
            return self._circuit.map(weights[None, :] / self.scale)[0], False, False, bound, False
        if not weights.any():  # every valid state is optimal
            return self._repair(s, lits), False, False, bound, False
        deadline = None if self.timeout is None else time.perf_counter() + self.timeout
        backend, bans = s.backend, 0
        if s.make_strong is not None and int(greedy.sum()) < self._sparse:  # lazy bans would stall
            backend = s.strong_backend()
        while True:
            left = None if deadline is None else max(1e-3, deadline - time.perf_counter())
            res = backend.solve(weights=weights, timeout=left)
            if res.status == INFEASIBLE:
                raise SolverError("the hard constraints are unsatisfiable")
            if res.bound is not None:  # a bound without lazy bans is a bound with them too
                bound = max(bound, int(res.bound))
            timed_out = res.timed_out
            bits = None if res.model is None else res.model[: self.task.n_features]
            if bits is None:  # no solution before the timeout: any valid state near the threshold
                return self._repair(s, lits), True, False, bound, False
            cyc = self._cycle_in(bits)
            if cyc is None:
                return bits, timed_out, False, bound, False
            self._pool.add_ban(s, cyc)
            bans += 1
            if s.make_strong is not None and bans > AUTO_BANS_PER_FRAME:  # lazy bans stall: the closure
                backend = s.strong_backend()
            if timed_out or (deadline is not None and time.perf_counter() > deadline):
                return self._repair(s, lits), True, False, bound, False

    def _matching_pays(self) -> bool:
        """Whether the matching tier still answers most frames: after `MATCHING_TRIAL` frames it
        is skipped for good once it has given up on half of them (each give-up costs up to
        `MATCHING_MAX_NODES` relaxations before the solver runs). Either way the answer is exact."""
        tries, fails = self._matching_tally
        return tries < MATCHING_TRIAL or 2 * fails < tries

    def _repair(self, s: _Solvers, lits: list[int]) -> np.ndarray:
        while True:
            bits = s.feas.model_near(lits, self.task.n_features)
            if bits is None:
                raise SolverError("the hard constraints are unsatisfiable")
            cyc = self._cycle_in(bits)
            if cyc is None:
                return bits
            self._pool.add_ban(s, cyc)

    def predict(self, P: np.ndarray) -> np.ndarray:
        return self.predict_with_result(P)[0]

    def predict_with_result(self, P: np.ndarray) -> tuple[np.ndarray, MaxSatResult]:
        """`predict` and this call's `MaxSatResult` (also left in `result_`, which another
        thread's call may overwrite)."""
        arr = self._check(P)
        out, res = self._predict(arr)
        self._record(result_=res)
        return out, res

    def _predict(self, arr: np.ndarray) -> tuple[np.ndarray, MaxSatResult]:
        if self._delegate is not None:
            t0 = time.perf_counter()
            out, res = at_threshold(self._delegate, self.threshold).predict_with_result(arr)
            ms = np.full(arr.shape[0], (time.perf_counter() - t0) * 1e3 / max(1, arr.shape[0]))
            return out, MaxSatResult(res.timed_out, res.fast_path, ms, len(self._pool.bans), res.gap_bound)
        W = self.integer_weights(arr)
        N = arr.shape[0]
        out = np.zeros(arr.shape, dtype=bool)
        timed = np.zeros(N, dtype=bool)
        fast = np.zeros(N, dtype=bool)
        ms = np.zeros(N)
        gap = np.zeros(N)
        by_circuit = np.zeros(N, dtype=bool)
        by_matching = np.zeros(N, dtype=bool)
        one = N == 1 and self._circuit is not None and self._matching is not None
        # a few relaxations beat a big circuit's pass; a frame of repeated weights (where optima
        # may tie) stays with the circuit, so that a frame alone gets the state it gets in a batch
        if one and self._circuit.n_nodes > MATCHING_ONE_FRAME_MIN_NODES and distinct_weights(W)[0]:
            t0 = time.perf_counter()
            bits = self._matching.solve(W[0], max_nodes=MATCHING_ONE_FRAME_NODES)
            if bits is not None:
                out[0] = bits
                fast[0] = self.fast_path and bool(np.array_equal(bits, W[0] > 0))
                by_matching[0] = not fast[0]
                ms[0] = (time.perf_counter() - t0) * 1e3
                return out, MaxSatResult(timed, fast, ms, len(self._pool.bans), gap, by_circuit, by_matching)
        if self._circuit is not None:  # one batched circuit pass, no solver call per frame
            # The circuit's MAP is the thresholded state whenever that state is valid (it is then
            # optimal, and any other optimum differs only by zero-weight features set true,
            # which the circuit's ties send to false), so it doubles as the fast-path test.
            t0 = time.perf_counter()
            rest = np.ones(N, dtype=bool)
            if N > 1 and self._roots is not None and self._circuit.n_nodes > MATCHING_BATCH_MIN_NODES:
                # a big circuit's pass costs more than the batched root relaxation: the frames
                # whose root is a valid state (optimal, with its proof) skip the circuit
                rest = ~distinct_weights(W)
                roots, solved = self._roots.solve(W[~rest])
                out[~rest] = roots
                rest[np.flatnonzero(~rest)[~solved]] = True
            if rest.any():
                out[rest] = self._circuit.map(W[rest] / self.scale)
            if self.fast_path:
                fast = (out == (W > 0)).all(axis=1)
            by_circuit = rest & ~fast
            by_matching = ~rest & ~fast
            ms[:] = (time.perf_counter() - t0) * 1e3 / max(1, N)
            return out, MaxSatResult(timed, fast, ms, len(self._pool.bans), gap, by_circuit, by_matching)
        pool = self._pool
        s = pool.solvers()
        t0 = time.perf_counter()
        hits: dict[int, tuple] = {}
        for r in range(N):
            hit = pool.cached(W[r].tobytes())  # a frame solved before (an estimator seeing nothing repeats itself)
            if hit is not None:
                hits[r] = hit
        todo = np.array([r for r in range(N) if r not in hits], dtype=np.int64)
        by_root = np.zeros(N, dtype=bool)
        # a batch takes the batched matching route first; a frame alone goes straight to the
        # per-frame branch and bound, which explores its nodes lazily (blocksworld 12: 0.14
        # against 0.27 ms a frame on average). Both are exact; on a frame of distinct weights
        # they could break a tie between two optimal states differently
        if todo.size > 1 and self._roots is not None and self._matching_pays():
            roots, solved = self._roots.solve(W[todo])  # optimal where solved, with its proof
            by_root[todo[solved]] = True
            out[todo[solved]] = roots[solved]
            self._matching_tally[0] += int(solved.sum())
        root_ms = (time.perf_counter() - t0) * 1e3 / max(1, N)
        for r in range(N):
            t0 = time.perf_counter()
            key = W[r].tobytes()
            if r in hits:
                out[r], timed[r], gap[r] = hits[r]
            elif by_root[r]:
                fast[r] = self.fast_path and bool(np.array_equal(out[r], W[r] > 0))
                by_matching[r] = not fast[r]
                if not fast[r]:
                    pool.remember(key, (out[r].copy(), False, 0.0))
            else:
                pool.sync(s)  # bans other threads found meanwhile
                out[r], timed[r], fast[r], g, by_matching[r] = self._solve_frame(s, W[r])
                gap[r] = g / self.scale if timed[r] else 0.0
                if not fast[r]:
                    pool.remember(key, (out[r].copy(), timed[r], gap[r]))
            ms[r] = (time.perf_counter() - t0) * 1e3 + root_ms
        return out, MaxSatResult(timed, fast, ms, len(pool.bans), gap, by_circuit, by_matching)

    # ---------------------------------------------------------------- marginals
    def _exact_sampler(self):
        """An `ExactSampler` over the reachable states (built once, shared), or None when BFS
        passes `max_states`."""
        pool = self._pool
        if pool.exact is None:
            with pool.exact_lock:
                if pool.exact is None:
                    from fss_sat.samplers.exact import ExactSampler

                    try:
                        pool.exact = ExactSampler(self.task, threshold=self.threshold, max_states=self.max_states).fit()
                    except StateSpaceError:
                        pool.exact = False
        return pool.exact or None

    def predict_proba(self, P: np.ndarray) -> np.ndarray:
        """Exact constrained marginals when enumerable, else a perturb-and-MAP estimate.

        `marginals_exact_` says which one the last call returned.
        """
        arr = self._check(P)
        if self._delegate is not None:
            view = at_threshold(self._delegate, self.threshold)
            out = view.predict_proba(arr)
            self._record(marginals_exact_=view.marginals_exact_)
            return out
        if self._circuit is not None:  # exact, in linear passes
            self._record(marginals_exact_=True)
            return np.clip(self._circuit.marginals(log_odds(arr, self.threshold)), 0.0, 1.0)
        exact = self._exact_sampler()
        if exact is not None:
            self._record(marginals_exact_=True)
            return at_threshold(exact, self.threshold).predict_proba(arr)
        self._record(marginals_exact_=False)
        samples = self._perturb_and_map(arr, self.marginal_samples, rng_of(self.random_state))
        return samples.mean(axis=1)

    def _perturb_and_map(self, arr: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
        """MAP under log-odds perturbed by logistic noise (a difference of two Gumbels)."""
        N, F = arr.shape
        out = np.zeros((N, n, F), dtype=bool)
        base = log_odds(arr, self.threshold)
        pool = self._pool
        s = pool.solvers()
        for r in range(N):
            for k in range(n):
                noise = rng.logistic(size=F)
                w = np.rint((base[r] + noise) * self.scale).astype(np.int64)
                pool.sync(s)
                out[r, k] = self._solve_frame(s, w)[0]
        return out

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        """Valid states: exact posterior draws when enumerable, perturb-and-MAP otherwise. (N, n, F)."""
        arr, n, rng = self._check_sample(P, n, random_state)
        if self._delegate is not None:
            view = at_threshold(self._delegate, self.threshold)
            out = view.sample(arr, n, rng)
            self._record(samples_exact_=view.samples_exact_)
            return out
        if self._circuit is not None:
            self._record(samples_exact_=True)
            return self._circuit.sample(log_odds(arr, self.threshold), n, rng)
        exact = self._exact_sampler()
        if exact is not None:
            self._record(samples_exact_=True)
            return at_threshold(exact, self.threshold).sample(arr, n, rng)
        self._record(samples_exact_=False)
        return self._perturb_and_map(arr, n, rng)

    def satisfies(self, bits: np.ndarray) -> bool:
        """Whether a feature row satisfies all compiled hard constraints (cycles included)."""
        self._ensure_fitted()
        row = np.asarray(bits, dtype=bool)
        lits = [int(i + 1) if v else -int(i + 1) for i, v in enumerate(row)]
        return self._pool.solvers().feas.feasible(lits) and self._cycle_in(row) is None

    def fixed_features(self) -> tuple[np.ndarray, np.ndarray]:
        """The features the hard constraints force (`fss_sat.models.forced_features`, one SAT
        call per feature, computed once per fit)."""
        self._ensure_fitted()
        fixed = self.__dict__.get("fixed_")
        if fixed is None:
            from fss_sat.models import forced_features

            with self._instance_lock():
                fixed = self.__dict__.get("fixed_")
                if fixed is None:
                    fixed = forced_features(self.encoding_)
                    self.fixed_ = fixed
        return fixed[0].copy(), fixed[1].copy()

    @property
    def hard_encoding(self) -> Encoding:
        self._ensure_fitted()
        return self.encoding_
