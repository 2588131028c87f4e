"""Exact inference through a compiled decision diagram: MAP, marginals and samples per batch.

`fit` compiles the task's hard constraints once (`fss_sat.compiled`); after that `predict` is
the exact MAP state, `predict_proba` the exact constrained marginals `P(x_i = 1 | psi, valid)`
and `sample` exact posterior draws, each a few vectorised passes over the diagram for the whole
batch of frames. Scores are `w = logit(p) - logit(t)` as in the MaxSAT and exact samplers.

When compilation passes its budget (`CompileConfig.max_nodes` / `max_seconds`) the sampler
warns and falls back to `MaxSatSampler` (`fallback_` holds it; `circuit_` is None).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from fss_sat.compiled import Circuit, CompileConfig, CompiledCircuit, compile_circuit
from fss_sat.errors import SolverError
from fss_sat.samplers.base import Sampler, log_odds


class CompiledSampler(Sampler):
    """Exact MAP, marginals and samples from a compiled circuit, with a MaxSAT fallback.

    Parameters (keyword-only): `route` (`auto`/`cnf`: from the derived constraints, any size;
    `states`: from the BFS bit matrix), `rules` (constraint rules, default all sound ones),
    `config` (`CompileConfig`: budgets and variable order), `max_states` (BFS cap for the
    `states` route and the co-occurrence rule), `fallback` (use MaxSAT past the budget instead
    of raising), and `backend` / `timeout` for that fallback.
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
        fallback: bool = True,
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
        try:
            circuit = compile_circuit(
                self.task, route=self.route, rules=self.rules, cooc_states=states, constraints=constraints,
                config=self.config, space=space, max_states=self.max_states, progress=progress,
            )
        except SolverError as err:
            if not self.fallback:
                raise
            from fss_sat.samplers.maxsat import MaxSatSampler

            warnings.warn(f"{err}; CompiledSampler falls back to MaxSAT ({self.backend})", RuntimeWarning, stacklevel=2)
            self.circuit_: Circuit | None = None
            self.compiled_: CompiledCircuit | None = None
            self.fallback_: Any = MaxSatSampler(
                self.task, backend=self.backend, rules=self.rules, threshold=self.threshold,
                timeout=self.timeout, max_states=self.max_states,
            ).fit(states, constraints=constraints)
        else:
            self.circuit_ = circuit
            self.compiled_ = CompiledCircuit(circuit)
            self.fallback_ = None
        self.fitted_ = True
        return self

    def _fallback(self):
        fb = self.fallback_
        fb.threshold = self.threshold
        return fb

    def weights(self, P: np.ndarray) -> np.ndarray:
        """The threshold-shifted log-odds the passes use."""
        return log_odds(self._check(P), self.threshold)

    def predict(self, P: np.ndarray) -> np.ndarray:
        """Exact MAP valid state per frame (the maximum-likelihood valid state at t = 0.5)."""
        arr = self._check(P)
        if self.fallback_ is not None:
            return self._fallback().predict(arr)
        return self.compiled_.map(log_odds(arr, self.threshold))

    def predict_proba(self, P: np.ndarray) -> np.ndarray:
        """Exact constrained marginals `P(x_i = 1 | psi, valid)`; `marginals_exact_` says so."""
        arr = self._check(P)
        if self.fallback_ is not None:
            fb = self._fallback()
            out = fb.predict_proba(arr)
            self.marginals_exact_ = fb.marginals_exact_
            return out
        self.marginals_exact_ = True
        return self.compiled_.marginals(log_odds(arr, self.threshold))

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        """Exact posterior samples, bool `(N, n, F)`; `samples_exact_` says so."""
        arr, n, rng = self._check_sample(P, n, random_state)
        if self.fallback_ is not None:
            fb = self._fallback()
            out = fb.sample(arr, n, rng)
            self.samples_exact_ = fb.samples_exact_
            return out
        self.samples_exact_ = True
        return self.compiled_.sample(log_odds(arr, self.threshold), n, rng)

    def log_partition(self, P: np.ndarray) -> np.ndarray:
        """`log sum_{valid x} exp(x . w)` per frame (compiled only)."""
        arr = self._check(P)
        if self.fallback_ is not None:
            raise SolverError(f"{self.task.name}: no compiled circuit (fell back to MaxSAT), so no log partition")
        return self.compiled_.log_partition(log_odds(arr, self.threshold))
