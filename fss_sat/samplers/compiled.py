"""Exact inference through a compiled decision diagram: MAP, marginals and samples per batch.

`fit` compiles the task's hard constraints once (`fss_sat.compiled`); after that `predict` is
the exact MAP state, `predict_proba` the exact constrained marginals `P(x_i = 1 | psi, valid)`
and `sample` exact posterior draws, each a few vectorised passes over the diagram for the whole
batch of frames. Scores are `w = logit(p) - logit(t)` as in the MaxSAT and exact samplers.

When compilation passes its budget (`CompileConfig.max_nodes` / `max_seconds`) the sampler
warns and falls back to the sampler `fallback` gives (`fallback_` holds it; `circuit_` is None).
The fallback is passed in, never imported here: by default (`fallback=True`) it is a
`MaxSatSampler`, installed by `fss_sat.samplers` (see `fss_sat.samplers.fallback`).

Threads: the compiled passes keep per-thread buffers (`CompiledCircuit`), the fallback runs as
a private shallow copy at this sampler's threshold, and the diagnostics (`result_`,
`marginals_exact_`, `samples_exact_`) are written under a lock; `predict_with_result` returns
`result_` with the states.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from fss_sat.compiled import Circuit, CompileConfig, CompiledCircuit, compile_circuit
from fss_sat.errors import InputError, SolverError
from fss_sat.samplers import fallback as _fallback
from fss_sat.samplers.base import MaxSatResult, Sampler, at_threshold, distinct_weights, log_odds
from fss_sat.samplers.tiers import MATCHING_BATCH_MIN_NODES, MATCHING_MAX_NODES


class CompiledSampler(Sampler):
    """Exact MAP, marginals and samples from a compiled circuit, with a MaxSAT fallback.

    Parameters (keyword-only): `route` (`auto`/`cnf`: from the derived constraints, any size;
    `states`: from the BFS bit matrix), `rules` (constraint rules, default all sound ones),
    `config` (`CompileConfig`: budgets and variable order), `max_states` (BFS cap for the
    `states` route and the co-occurrence rule), `fallback` (what to use past the budget: `True`
    for the default `MaxSatSampler`, a sampler instance or a zero-argument factory returning
    one, or `False` / `None` to raise `SolverError`), and `backend` / `timeout` for the default
    MaxSAT fallback. An unfitted fallback is fitted with `fit(states)` (with `constraints=` when
    `fit` was given constraints, as `MaxSatSampler.fit` takes them); a sampler passed in
    unfitted is cloned first, so the parameter itself is left as it was.
    """

    def __init__(
        self,
        task,
        *,
        threshold: float = 0.5,
        route: str = "auto",
        rules: Any = None,
        config: CompileConfig | None = None,
        max_states: int = 200_000,
        fallback: Any = True,
        backend: str = "cpsat",
        timeout: float | None = 10.0,
    ) -> None:
        super().__init__(task, threshold=threshold)
        self.route = route
        self.rules = rules
        self.config = config
        self.max_states = max_states
        self.fallback = fallback
        self.backend = backend
        self.timeout = timeout

    def fit(
        self, states: np.ndarray | None = None, *, constraints: Any = None, space: Any = None, progress: Any = None
    ) -> CompiledSampler:
        """Compile once. `states`: observed ground truth for the co-occurrence rule (`cnf` route;
        the `states` route uses the BFS-reachable states); `constraints` replaces derivation;
        `space` reuses a `StateSpace` for the `states` route; `progress(done, total)` follows
        the compilation level by level (`fss_sat.compiled.Progress`)."""
        self._validate_params()
        if not (isinstance(self.fallback, bool) or self.fallback is None or callable(self.fallback)):
            raise InputError(
                "CompiledSampler: fallback must be True, False, None, a sampler or a zero-argument factory, "
                f"got {self.fallback!r}"
            )
        cons = constraints
        try:
            if self.route in ("auto", "cnf") and cons is None:  # derived here: the matching root reads them too
                from fss_sat.constraints.base import ConstraintConfig
                from fss_sat.constraints.derive import derive_constraints

                cfg = ConstraintConfig(cooc_max_states=self.max_states)
                cons = derive_constraints(self.task, rules=self.rules, cooc_states=states, config=cfg)
            circuit = compile_circuit(
                self.task, route=self.route, rules=self.rules, cooc_states=states, constraints=cons,
                config=self.config, space=space, max_states=self.max_states, progress=progress,
            )
        except SolverError as err:
            fb = self._make_fallback()
            if fb is None:
                raise
            warnings.warn(f"{err}; CompiledSampler falls back to {_describe(fb)}", RuntimeWarning, stacklevel=2)
            if not getattr(fb, "fitted_", False):
                if fb is self.fallback and hasattr(fb, "get_params"):  # fit a clone, not the parameter
                    from sklearn.base import clone

                    fb = clone(fb)
                fb = fb.fit(states) if constraints is None else fb.fit(states, constraints=constraints)
            self.circuit_: Circuit | None = None
            self.compiled_: CompiledCircuit | None = None
            self.fallback_: Any = fb
            self._roots = None
        else:
            self.circuit_ = circuit
            self.compiled_ = CompiledCircuit(circuit).warm()  # the first predict costs what a warm one does
            self.fallback_ = None
            self._roots = _matching_roots(self.task, cons, circuit) if self.route in ("auto", "cnf") else None
        self.fitted_ = True
        if self.compiled_ is not None:  # the sampler's own path once (validation, log-odds, the pass)
            self.predict(np.full((1, self.task.n_features), 0.5))
        return self

    def _make_fallback(self) -> Any:
        """The sampler to fall back to (unfitted unless one was passed in fitted), or None."""
        fb = self.fallback
        if fb is None or fb is False:
            return None
        if fb is True:
            return _fallback.default_for(self)
        is_sampler = hasattr(fb, "predict") and not isinstance(fb, type)
        return fb if is_sampler else fb()  # a sampler instance, or a factory of one

    def _fallback(self):
        """The fitted fallback as a private copy at this sampler's threshold (never retuned in place)."""
        return at_threshold(self.fallback_, self.threshold)

    def weights(self, P: np.ndarray) -> np.ndarray:
        """The threshold-shifted log-odds the passes use."""
        return log_odds(self._check(P), self.threshold)

    def predict(self, P: np.ndarray) -> np.ndarray:
        """Exact MAP valid state per frame (the maximum-likelihood valid state at t = 0.5)."""
        return self.predict_with_result(P)[0]

    def predict_with_result(self, P: np.ndarray) -> tuple[np.ndarray, MaxSatResult]:
        """`predict` and this call's `MaxSatResult` (also left in `result_`, which another
        thread's call may overwrite)."""
        arr = self._check(P)
        if self.fallback_ is not None:
            fb = self._fallback()
            if hasattr(fb, "predict_with_result"):
                out, res = fb.predict_with_result(arr)
            else:
                out, res = fb.predict(arr), getattr(fb, "result_", None)
            res = res or _exact_result(arr.shape[0], 0.0)
        else:
            t0 = time.perf_counter()
            out, matched = self._map(log_odds(arr, self.threshold))
            res = _exact_result(arr.shape[0], (time.perf_counter() - t0) * 1e3 / max(1, arr.shape[0]), matched)
        self._record(result_=res)
        return out, res

    def _map(self, W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(states, matched): the exact MAP of log-odds `W`. On a circuit past
        `MATCHING_BATCH_MIN_NODES` nodes, a frame of distinct weights takes the matching route
        (`matched`): the batched root and the level below, then the per-frame branch and bound;
        what that does not prove, and every frame of repeated weights, takes the circuit's
        pass. The route a frame takes depends on the frame alone, not on its batch."""
        roots = self._roots
        matched = np.zeros(W.shape[0], dtype=bool)
        if roots is None or W.shape[0] == 0:
            return self.compiled_.map(W), matched
        out = np.zeros(W.shape, dtype=bool)
        tried = np.flatnonzero(distinct_weights(W))
        if tried.size:
            states, solved = roots.solve(W[tried])
            out[tried[solved]] = states[solved]
            matched[tried[solved]] = True
            for r in tried[~solved]:  # the few left: the per-frame branch and bound, then the circuit
                bits = roots.route.solve(W[r], max_nodes=MATCHING_MAX_NODES)
                if bits is not None:
                    out[r], matched[r] = bits, True
        if not matched.all():
            out[~matched] = self.compiled_.map(W[~matched])
        return out, matched

    def predict_proba(self, P: np.ndarray) -> np.ndarray:
        """Exact constrained marginals `P(x_i = 1 | psi, valid)`; `marginals_exact_` says so."""
        arr = self._check(P)
        if self.fallback_ is not None:
            fb = self._fallback()
            out = fb.predict_proba(arr)
            self._record(marginals_exact_=getattr(fb, "marginals_exact_", False))
            return out
        self._record(marginals_exact_=True)
        return self.compiled_.marginals(log_odds(arr, self.threshold))

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        """Exact posterior samples, bool `(N, n, F)`; `samples_exact_` says so."""
        arr, n, rng = self._check_sample(P, n, random_state)
        if self.fallback_ is not None:
            fb = self._fallback()
            out = fb.sample(arr, n, rng)
            self._record(samples_exact_=getattr(fb, "samples_exact_", False))
            return out
        self._record(samples_exact_=True)
        return self.compiled_.sample(log_odds(arr, self.threshold), n, rng)

    def fixed_features(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The features the circuit forces, by two exact MAP batches: feature i is dead when the
        MAP under weight +1 on i alone leaves it false, constant when the MAP under -1 sets it
        (the fallback's own answer when there is no circuit)."""
        self._ensure_fitted()
        if self.fallback_ is not None:
            return self.fallback_.fixed_features()
        eye = np.eye(self.task.n_features)
        return ~np.diag(self.compiled_.map(eye)).copy(), np.diag(self.compiled_.map(-eye)).copy()

    def log_partition(self, P: np.ndarray) -> np.ndarray:
        """`log sum_{valid x} exp(x . w)` per frame (compiled only)."""
        arr = self._check(P)
        if self.fallback_ is not None:
            raise SolverError(
                f"{self.task.name}: no compiled circuit (fell back to {_describe(self.fallback_, backend=False)}), "
                "so no log partition"
            )
        return self.compiled_.log_partition(log_odds(arr, self.threshold))


def _matching_roots(task: Any, constraints: Any, circuit: Circuit) -> Any:
    """The batched matching root (`fss_sat.samplers.matching_batch`) for a circuit past
    `MATCHING_BATCH_MIN_NODES` nodes whose constraints it can take, else None. The circuit and
    the route then describe the same valid states: both come from these constraints."""

    if constraints is None or circuit.n_nodes <= MATCHING_BATCH_MIN_NODES:
        return None
    from fss_sat.samplers.matching import MatchingRoute
    from fss_sat.samplers.matching_batch import RootBatch

    route = MatchingRoute.build(task.n_features, task.index, constraints)
    return None if route is None else RootBatch(route)


def _exact_result(n: int, ms: float, matched: np.ndarray | None = None) -> MaxSatResult:
    """`result_` of a batch answered exactly (no timeout, `ms` per frame): by the matching
    relaxation where `matched`, else by the circuit."""
    no = np.zeros(n, dtype=bool)
    matched = no.copy() if matched is None else matched
    return MaxSatResult(no, no.copy(), np.full(n, ms), 0, np.zeros(n), ~matched, matched)


def _describe(sampler: Any, *, backend: bool = True) -> str:
    """`MaxSAT (cpsat)` for a `MaxSatSampler`, else the class name (for warnings and errors)."""
    name = type(sampler).__name__
    name = "MaxSAT" if name == "MaxSatSampler" else name
    which = getattr(sampler, "backend", None) if backend else None
    return name if which is None else f"{name} ({which})"
