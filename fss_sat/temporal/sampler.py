"""`TemporalSampler`: MAP state sequences, filtering and smoothing marginals, and streaming
updates, by the exact chain or fixed-lag MaxSAT windows (see `fss_sat.temporal`)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError, StateSpaceError
from fss_sat.features import probs_from_dict, state_to_dict
from fss_sat.samplers.base import Sampler, log_odds
from fss_sat.statespace import StateSpace
from fss_sat.temporal.chain import _NO_SEQUENCE, _ExactChain, _logsumexp
from fss_sat.temporal.model import (
    BACKENDS,
    METHODS,
    OBJECTIVES,
    ActionLike,
    ActionTables,
    TransitionModel,
    action_names,
    resolve_action,
    resolve_actions,
    transition_log_prob,
)
from fss_sat.temporal.window import _WindowMaxSat


@dataclass(slots=True)
class _Stream:
    """Streaming state: frame count, exact max-product / filter vectors, fixed-lag buffers."""

    t: int = 0
    delta: np.ndarray | None = None
    log_alpha: np.ndarray | None = None
    weights: list[np.ndarray] = field(default_factory=list)
    keys: list[int | None] = field(default_factory=list)
    anchor: np.ndarray | None = None
    last: np.ndarray | None = None
    committed: list[np.ndarray] = field(default_factory=list)


class TemporalSampler(Sampler):
    """MAP state sequences and filtering marginals from per-frame probabilities and actions.

    Parameters (keyword-only): `model` (`TransitionModel`), `method` ("exact", "maxsat" or
    "auto": exact when BFS fits under `max_states`), `window` (frames per fixed-lag MaxSAT
    window), `backend` ("cpsat" or "rc2"), `threshold`, `objective` ("explanation" or, exact
    only, "states"; see the module docstring), `rules` (constraint rules for the per-frame hard
    clauses), `timeout` (seconds per window solve), `scale` (integer cost units per nat, at
    least 1e6 for a `1e-6` nats-per-weight bound), `max_states` (BFS cap) and `n_states` (the
    number of valid states the reset spreads over; default the reachable count, or `2**F` when
    BFS passes the cap).
    """

    def __init__(
        self,
        task: Task,
        *,
        model: TransitionModel | None = None,
        method: str = "exact",
        window: int = 8,
        backend: str = "cpsat",
        threshold: float = 0.5,
        objective: str = "explanation",
        rules: Any = None,
        timeout: float | None = 10.0,
        scale: float = 1e6,
        max_states: int = 200_000,
        n_states: int | None = None,
    ) -> None:
        super().__init__(task, threshold=threshold)
        self.model = model if model is not None else TransitionModel()
        self.method = method
        self.window = window
        self.backend = backend
        self.objective = objective
        self.rules = rules
        self.timeout = timeout
        self.scale = scale
        self.max_states = max_states
        self.n_states = n_states

    # ---------------------------------------------------------------- fitting
    def fit(self, states: np.ndarray | None = None, *, space: StateSpace | None = None) -> TemporalSampler:
        """Validate the options and build the engine (BFS for exact; the clause template for
        MaxSAT). `states` is ignored: validity is reachability. `space` reuses a `StateSpace`."""
        if not isinstance(self.model, TransitionModel):
            raise InputError(f"model must be a TransitionModel, got {type(self.model).__name__}")
        if self.method not in METHODS:
            raise InputError(f"unknown temporal method '{self.method}': choose from {', '.join(METHODS)}")
        if self.objective not in OBJECTIVES:
            raise InputError(f"unknown objective '{self.objective}': choose from {', '.join(OBJECTIVES)}")
        if self.backend not in BACKENDS:
            raise InputError(f"unknown MaxSAT backend '{self.backend}': choose from {', '.join(BACKENDS)}")
        if isinstance(self.window, bool) or not isinstance(self.window, (int, np.integer)) or self.window < 1:
            raise InputError(f"window must be a positive integer, got {self.window!r}")
        if not self.scale >= 1:
            raise InputError(f"scale must be at least 1, got {self.scale}")
        if self.n_states is not None and (not isinstance(self.n_states, (int, np.integer)) or self.n_states < 1):
            raise InputError(f"n_states must be a positive integer, got {self.n_states!r}")
        method = self.method
        sp = space
        if sp is None and method in ("exact", "auto"):
            try:
                sp = StateSpace.build(self.task, max_states=self.max_states)
            except StateSpaceError:
                if method == "exact":
                    raise
                sp = None
        if method == "auto":
            method = "exact" if sp is not None else "maxsat"
        if method == "maxsat" and self.objective != "explanation":
            raise InputError("objective='states' needs method='exact'; fixed-lag MaxSAT optimises 'explanation'")
        if self.n_states is not None:
            log_S = math.log(int(self.n_states))
        elif sp is not None:
            log_S = math.log(len(sp))
        elif method == "maxsat":
            try:
                sp = StateSpace.build(self.task, max_states=self.max_states)
                log_S = math.log(len(sp))
            except StateSpaceError:
                log_S = self.task.n_features * math.log(2.0)
        self.method_ = method
        self.log_n_states_ = log_S
        self.space_ = sp
        self._tables = ActionTables(self.task)
        self._names = action_names(self.task)
        if method == "exact":
            if self.n_states is not None and int(self.n_states) != len(sp):
                raise InputError(f"n_states={self.n_states} but the task has {len(sp)} reachable states")
            self._chain = _ExactChain(sp, self.model, self.objective)
            self._window = None
        else:
            self._chain = None
            max_app = int(np.diff(sp.successors()[0]).max()) if sp is not None else None
            self._window = _WindowMaxSat(
                self.task, self.model, log_n_states=log_S, backend=self.backend, rules=self.rules,
                scale=self.scale, timeout=self.timeout, max_applicable=max_app,
            )
        self._stream = _Stream()
        self.fitted_ = True
        return self

    # ---------------------------------------------------------------- batch
    def _weights(self, arr: np.ndarray) -> np.ndarray:
        return log_odds(arr, self.threshold)

    def predict_sequence(self, P: Any, actions: Sequence[ActionLike] | None = None) -> np.ndarray:
        """The MAP state sequence (bool T x F); `actions[t]` is the action tried before frame t."""
        arr = self._check(P)
        keys = resolve_actions(self.task, actions, arr.shape[0])
        W = self._weights(arr)
        if self.method_ == "exact":
            E = self._chain.obs(W)
            path, score = self._chain.viterbi(E, keys)
            self.map_score_ = score
            self.indices_ = path
            return self._chain.space.bit_matrix()[path].copy()
        return self._fixed_lag(W, keys)

    def _fixed_lag(self, W: np.ndarray, keys: list[int | None]) -> np.ndarray:
        T, k = W.shape[0], int(self.window)
        Wi = self._int_weights(W)
        out: list[np.ndarray] = []
        anchor = None
        timed = 0
        for start in range(max(1, T - k + 1)):
            res = self._window.solve(Wi[start : start + k], keys[start : start + k], anchor)
            timed += int(res.timed_out)
            if start + k < T:
                out.append(res.states[0])
                anchor = res.states[0]
            else:
                out.extend(res.states)
        self.window_timeouts_ = timed
        return np.array(out, dtype=bool).reshape(T, self.task.n_features)

    def _int_weights(self, W: np.ndarray) -> np.ndarray:
        return np.rint(W * self.scale).astype(np.int64)

    def predict(self, P: Any) -> np.ndarray:
        """`predict_sequence(P)` with every action unknown."""
        return self.predict_sequence(P)

    def filter_posterior(self, P: Any, actions: Sequence[ActionLike] | None = None) -> np.ndarray:
        """Exact filtering posteriors over the reachable states, `P(x_t = s | psi_1..t)`, T x S
        (states in `space_` order). Exact method only."""
        arr = self._check(P)
        if self.method_ != "exact":
            raise InputError("filtering marginals need method='exact' (the task must be enumerable)")
        keys = resolve_actions(self.task, actions, arr.shape[0])
        return self._chain.filter(self._chain.obs(self._weights(arr)), keys)

    def filter_marginals(self, P: Any, actions: Sequence[ActionLike] | None = None) -> np.ndarray:
        """Exact per-frame filtering marginals `P(x_t,i = 1 | psi_1..t)`, float T x F."""
        post = self.filter_posterior(P, actions)
        return np.clip(post @ self._chain.M, 0.0, 1.0)

    def smooth_posterior(self, P: Any, actions: Sequence[ActionLike] | None = None) -> np.ndarray:
        """Exact smoothing posteriors `P(x_t = s | psi_1..T)` (forward-backward), T x S."""
        arr = self._check(P)
        if self.method_ != "exact":
            raise InputError("smoothing marginals need method='exact' (the task must be enumerable)")
        keys = resolve_actions(self.task, actions, arr.shape[0])
        return self._chain.smooth(self._chain.obs(self._weights(arr)), keys)

    def smooth_marginals(self, P: Any, actions: Sequence[ActionLike] | None = None) -> np.ndarray:
        """Exact per-frame smoothing marginals `P(x_t,i = 1 | psi_1..T)`, float T x F."""
        return np.clip(self.smooth_posterior(P, actions) @ self._chain.M, 0.0, 1.0)

    def predict_proba(self, P: Any) -> np.ndarray:
        """`filter_marginals(P)` with every action unknown."""
        return self.filter_marginals(P)

    # ---------------------------------------------------------------- scores
    def log_score(self, P: Any, actions: Sequence[ActionLike] | None, states: np.ndarray) -> float:
        """Total log-score of a state sequence under this sampler's objective (prior omitted):
        `sum_t e_t(x_t) + sum_{t>=1} log T(x_t | x_{t-1}, a_t)`; -inf if the sequence is impossible."""
        arr = self._check(P)
        X = np.asarray(states, dtype=bool)
        if X.shape != arr.shape:
            raise InputError(f"states have shape {X.shape}, expected {arr.shape}")
        keys = resolve_actions(self.task, actions, arr.shape[0])
        W = self._weights(arr)
        total = float((W * X).sum())
        for t in range(1, X.shape[0]):
            total += transition_log_prob(
                self.model, self._tables, X[t - 1], X[t], keys[t], self.log_n_states_, self.objective
            )
        return total

    # ---------------------------------------------------------------- streaming
    def restart(self) -> TemporalSampler:
        """Forget the frames seen so far: the next `update` starts a new sequence."""
        self._ensure_fitted()
        self._stream = _Stream()
        return self

    def update(self, probs: Any, action: ActionLike = None, *, missing: str = "error") -> np.ndarray:
        """Take one frame (an F row or an s3e dict) and the action tried before it; return the
        current state estimate (bool F): the last state of the MAP sequence so far (see module
        docstring). The action of the first frame of a stream is ignored. `missing="prior"`:
        features absent from a dict are p = 0.5."""
        self._ensure_fitted()
        if isinstance(probs, Mapping):
            row = probs_from_dict(self.task, probs, missing=missing)
        else:
            row = np.asarray(probs, dtype=float)
            if row.ndim == 2 and row.shape[0] == 1:
                row = row[0]
            if row.ndim != 1:
                raise InputError(f"update takes one frame: a row of {self.task.n_features} probabilities, got shape {row.shape}")
        arr = self._check(row[None, :])
        key = resolve_action(self.task, action, f"frame {self._stream.t}: action", self._names)
        w = self._weights(arr)[0]
        st = self._stream
        if self.method_ == "exact":
            out = self._update_exact(st, w, key)
        else:
            out = self._update_maxsat(st, w, key)
        st.t += 1
        return out

    def _update_exact(self, st: _Stream, w: np.ndarray, key: int | None) -> np.ndarray:
        ch = self._chain
        e = ch.obs(w[None, :])[0]
        if st.delta is None:
            st.delta = e
            la = e
        else:
            new, _ = ch.max_step(st.delta, key)
            st.delta = new + e
            la = ch.sum_step(st.log_alpha, key) + e
            if not np.isfinite(st.delta.max()):
                raise InputError(_NO_SEQUENCE.format(t=st.t))
        st.log_alpha = la - _logsumexp(la)
        self.marginals_ = np.clip(np.exp(st.log_alpha) @ ch.M, 0.0, 1.0)
        idx = int(np.argmax(st.delta))
        self.index_ = idx
        return ch.space.bit_matrix()[idx].copy()

    def _update_maxsat(self, st: _Stream, w: np.ndarray, key: int | None) -> np.ndarray:
        k = int(self.window)
        if len(st.weights) == k:  # slide: commit the first frame of the last window's path
            st.anchor = st.last[0]
            st.committed.append(st.last[0])
            st.weights.pop(0)
            st.keys.pop(0)
        st.weights.append(self._int_weights(w[None, :])[0])
        st.keys.append(key)
        res = self._window.solve(np.array(st.weights), st.keys, st.anchor)
        self.window_result_ = res
        st.last = res.states
        return res.states[-1].copy()

    @property
    def smoothed_(self) -> np.ndarray:
        """The stream's fixed-lag sequence so far (maxsat: committed frames + last window path;
        exact: the Viterbi path is not kept while streaming, so this raises)."""
        st = self._stream
        if self.method_ != "maxsat":
            raise InputError("smoothed_ is kept for method='maxsat'; use predict_sequence for exact")
        if st.last is None:
            return np.zeros((0, self.task.n_features), dtype=bool)
        return np.array([*st.committed, *st.last], dtype=bool)

    def __call__(
        self, probs: Mapping[str, float | None], action: ActionLike = None, *, missing: str = "error"
    ) -> dict[str, bool]:
        """Streaming drop-in: `{atom: p}` (+ the action tried before this frame) -> `{atom: bool}`."""
        return state_to_dict(self.task, self.update(probs, action, missing=missing))
