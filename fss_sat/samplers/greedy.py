"""The seed paper's Factored State Sampler (FSS): greedy co-occurrence cancelling.

Exactly as the paper's text describes it:
1. threshold at `t`;
2. for every pair of true features that never co-occur in the reference states, the one with
   the higher probability is the canceler and the other the canceled (ties: lower column first);
3. visit cancelers in descending probability; a canceler that is still true sets all of its
   canceled features false.
Reference states are given ground truth (`fit(states)`), or by default the BFS-reachable states.
A feature never true in the reference states co-occurs with nothing, as in the paper's matrix.

`sample` draws from greedy's own stochastic version, not from the constrained posterior: each
draw is `x_i ~ Bernoulli(p_i)` independently, then step 3 applied to the drawn true features
(cancelers still visited in descending probability).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fss_sat.constraints.cooccurrence import cooccurrence_matrix
from fss_sat.errors import InputError
from fss_sat.samplers.base import Sampler, bernoulli


class GreedyCoocSampler(Sampler):
    """Greedy co-occurrence sampler, vectorised over frames with numpy."""

    def __init__(self, task, *, threshold: float = 0.5, max_states: int = 2_000_000) -> None:
        super().__init__(task, threshold=threshold)
        self.max_states = max_states

    def fit(self, states: np.ndarray | None = None) -> GreedyCoocSampler:
        self._validate_params()
        if states is None:
            from fss_sat.statespace import StateSpace

            states = StateSpace.build(self.task, max_states=self.max_states).bit_matrix()
        arr = np.asarray(states, dtype=bool)
        if arr.ndim != 2 or arr.shape[1] != self.task.n_features or arr.shape[0] == 0:
            raise InputError(f"reference states must have shape (S, {self.task.n_features}), got {arr.shape}")
        forbidden = cooccurrence_matrix(arr) == 0
        np.fill_diagonal(forbidden, False)
        self.forbidden_ = forbidden
        # per-feature bitmask of the features it cancels, for the per-frame path
        self._masks = [int.from_bytes(np.packbits(r, bitorder="little").tobytes(), "little") for r in forbidden]
        self.n_reference_states_ = arr.shape[0]
        self.fitted_ = True
        return self

    def _cancel(self, arr: np.ndarray, on: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(state, canceled mask) for each checked frame `arr` whose true features are `on`."""
        if arr.shape[0] <= 8:
            return self._cancel_bitmask(arr, on)
        N, F = arr.shape
        order = np.argsort(-arr, axis=1, kind="stable")  # descending probability, ties by column
        canceled = np.zeros((N, F), dtype=bool)
        rows = np.arange(N)
        forb = self.forbidden_
        for r in range(F):
            idx = order[:, r]
            alive = on[rows, idx] & ~canceled[rows, idx]
            if not alive.any():
                continue
            live = rows[alive]
            # every still-true feature that never co-occurs with this canceler is canceled
            hit = forb[idx[alive]] & on[live] & ~canceled[live]
            canceled[live] |= hit
        return on & ~canceled, canceled & on

    def _cancel_bitmask(self, arr: np.ndarray, on: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-frame path on Python-int bitmasks: one AND-NOT per surviving canceler.

        A surviving canceler has no surviving higher-probability mutex partner (that partner
        would have canceled it), so clearing all of its partners equals the paper's rule.
        """
        N, F = arr.shape
        state = np.zeros((N, F), dtype=bool)
        for r in range(N):
            true_idx = np.flatnonzero(on[r])
            order = true_idx[np.argsort(-arr[r, true_idx], kind="stable")]
            alive = 0
            for i in true_idx.tolist():
                alive |= 1 << i
            for i in order.tolist():
                if alive >> i & 1:
                    alive &= ~self._masks[i]
            bits = np.frombuffer(alive.to_bytes((F + 7) // 8, "little"), dtype=np.uint8)
            state[r] = np.unpackbits(bits, bitorder="little", count=F).astype(bool)
        return state, on & ~state

    def predict(self, P: np.ndarray) -> np.ndarray:
        arr = self._check(P)
        return self._cancel(arr, arr >= self.threshold)[0]

    def predict_proba(self, P: np.ndarray) -> np.ndarray:
        """Raw p with canceled features set to 0."""
        arr = self._check(P)
        _, canceled = self._cancel(arr, arr >= self.threshold)
        return np.where(canceled, 0.0, arr)

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        """Draws of greedy's stochastic version (not the constrained posterior): per frame and
        draw, `x_i ~ Bernoulli(p_i)` independently, then the paper's cancelling on `x`. Bool (N, n, F)."""
        arr, n, rng = self._check_sample(P, n, random_state)
        N, F = arr.shape
        drawn = bernoulli(arr, n, rng).reshape(N * n, F)
        return self._cancel(np.repeat(arr, n, axis=0), drawn)[0].reshape(N, n, F)

    def cancel_pairs(self, probs: np.ndarray) -> list[tuple[str, str]]:
        """`(canceled, canceler)` pairs applied on one frame, in visiting order (the paper's Fig. 1d list).

        A pair is listed when its canceler is still true when visited; a canceler that was
        itself canceled earlier cancels nothing.
        """
        row = self._check(probs)[0]
        on = row >= self.threshold
        order = np.argsort(-row, kind="stable")
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        alive = on.copy()
        out = []
        for i in order:
            if not alive[i]:
                continue
            for j in np.flatnonzero(self.forbidden_[i] & on & (rank > rank[i])):
                out.append((self.task.features[j], self.task.features[i]))
                alive[j] = False
        return out
