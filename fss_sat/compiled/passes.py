"""Exact passes over a compiled `Circuit` (numpy, float64, batched over frames).

Scores are `s(x) = sum_i x_i w_i` with `w = log_odds(P, t)`; `log Z = log sum_valid exp s(x)`.
Every pass is in log space: max-product for MAP, log-sum-exp (`max + log1p(exp(-|a - b|))`)
for `log Z`. The marginals come from the derivative pass of `log Z`: the flow into each child
is the parent's flow times `exp(child value + w - parent value)`, a probability in [0, 1], so
nothing overflows and what underflows is below 1e-308 of probability; marginals are exact to
rounding. Samples are drawn top-down from the same upward values. `count_models` (and
`CompiledCircuit.model_count`) is an exact Python int; `model_outside` finds an assignment one
circuit accepts and another rejects.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fss_sat.compiled.circuit import Circuit, Progress, _levels
from fss_sat.errors import InputError
from fss_sat.features import rng_of


def _max_into(a: np.ndarray, b: np.ndarray) -> None:
    """`a = max(a, b)` in place."""
    np.maximum(a, b, out=a)


def _lse_into(a: np.ndarray, b: np.ndarray) -> None:
    """`a = log(exp(a) + exp(b))` in place, stably (`max + log1p(exp(-|a - b|))`); `b` is scratch.

    Three times faster than `np.logaddexp` on this machine, same result to rounding.
    """
    m = np.maximum(a, b)
    np.subtract(a, b, out=b)
    np.abs(b, out=b)
    np.negative(b, out=b)
    np.exp(b, out=b)
    np.log1p(b, out=b)
    np.add(m, b, out=a)


class CompiledCircuit:
    """Exact passes over a compiled `Circuit`, vectorised over frames (numpy, float64).

    Every pass takes `W`, the `N x F` matrix of log-odds weights (`log_odds(P, threshold)`);
    a state's score is `x . w`. Frames go in chunks sized so that one level's values take about
    `level_bytes` (cache-sized: measured best on this machine) and all stored values at most
    `max_bytes`; `chunk` fixes the chunk size instead.
    """

    def __init__(
        self, circuit: Circuit, *, level_bytes: int = 1 << 20, max_bytes: int = 256 << 20, chunk: int | None = None
    ) -> None:
        self.circuit = circuit
        self.n_features = circuit.n_features
        self.level_bytes = level_bytes
        self.max_bytes = max_bytes
        self.chunk = chunk
        self._max_width = circuit.max_width
        self._levels = _levels(circuit)
        self._scatter: list[Any] | None = None
        self._buf: np.ndarray | None = None
        self._count: int | None = None

    # -- sizes -------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return self.circuit.n_nodes

    @property
    def n_edges(self) -> int:
        return self.circuit.n_edges

    def _W(self, W: Any) -> np.ndarray:
        arr = np.asarray(W, dtype=np.float64)
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != self.n_features:
            raise InputError(f"weights must have shape (N, {self.n_features}), got {np.shape(W)}")
        if not np.isfinite(arr).all():
            raise InputError("weights must be finite (clip probabilities before taking log-odds)")
        return arr

    def _chunks(self, N: int, per_node: int) -> list[slice]:
        """Frame slices; `per_node`: bytes kept per node and frame for the whole pass."""
        if self.chunk:
            size = self.chunk
        else:
            size = min(8192, max(16, self.level_bytes // (8 * self._max_width)))
            size = min(size, max(1, self.max_bytes // max(1, self.n_nodes * per_node)))
        size = max(1, min(N, size))
        return [slice(lo, min(N, lo + size)) for lo in range(0, N, size)]

    # -- upward pass --------------------------------------------------------------
    def _up(self, Wt: np.ndarray, op: Any, choices: bool = False, keep: bool = True) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Node values per level (frames last), bottom-up, `op` the max or log-sum-exp of the two
        children; with `choices`, the hi-better bits. Without `keep` only the root is kept."""
        n = Wt.shape[1]
        Vn = np.zeros((1, n))
        vals: list[np.ndarray] = [None] * self.n_features  # type: ignore[list-item]
        picks: list[np.ndarray] = [None] * self.n_features  # type: ignore[list-item]
        buf = self._buffer(n) if keep else None
        ptr = self.circuit.level_ptr
        for i in range(self.n_features - 1, -1, -1):
            L = self._levels[i]
            w = Wt[L.feature]
            if buf is not None:  # one reused buffer: fresh pages per chunk cost more than the pass
                V = buf[int(ptr[i]) * n : int(ptr[i + 1]) * n].reshape(L.width, n)
            else:
                V = np.empty((L.width, n))
            a, b = L.n_lo, L.n_lo + L.n_hi
            if a:
                np.take(Vn, L.lo_only, axis=0, out=V[:a], mode="wrap")  # "wrap": unbuffered
            if b > a:
                np.take(Vn, L.hi_only, axis=0, out=V[a:b], mode="wrap")
                V[a:b] += w
            if b < L.width:
                lo_v = V[b:]
                np.take(Vn, L.b_lo, axis=0, out=lo_v, mode="wrap")
                hi_v = np.take(Vn, L.b_hi, axis=0, mode="wrap")
                hi_v += w
                if choices:
                    picks[i] = hi_v > lo_v
                op(lo_v, hi_v)
            if keep or i == 0:
                vals[i] = V
            Vn = V
        if not vals:  # no features: the root is the TRUE terminal and every score is 0
            vals = [Vn]
        return vals, picks

    def _buffer(self, n: int) -> np.ndarray:
        """A flat float64 buffer for `n` frames of every node's value, kept between calls."""
        need = self.n_nodes * n
        if self._buf is None or self._buf.shape[0] < need:
            self._buf = np.empty(need)
        return self._buf

    def log_partition(self, W: Any) -> np.ndarray:
        """`log sum_{valid x} exp(x . w)` per frame."""
        arr = self._W(W)
        out = np.empty(arr.shape[0])
        for sl in self._chunks(arr.shape[0], 1):
            vals, _ = self._up(np.ascontiguousarray(arr[sl].T), _lse_into, keep=False)
            out[sl] = vals[0][0]
        return out

    def map(self, W: Any) -> np.ndarray:
        """Exact MAP states (bool `N x F`); ties go to the feature being false."""
        return self.map_with_score(W)[0]

    def map_with_score(self, W: Any) -> tuple[np.ndarray, np.ndarray]:
        """MAP states and their scores `x . w`."""
        arr = self._W(W)
        N = arr.shape[0]
        X = np.zeros((N, self.n_features), dtype=bool)
        best = np.empty(N)
        for sl in self._chunks(N, 2):
            Wt = np.ascontiguousarray(arr[sl].T)
            vals, picks = self._up(Wt, _max_into, choices=True, keep=False)
            best[sl] = vals[0][0]
            n = Wt.shape[1]
            fr = np.arange(n)
            cur = np.zeros(n, dtype=np.int64)
            Xs = np.empty((self.n_features, n), dtype=bool)
            for i, L in enumerate(self._levels):
                b = L.n_lo + L.n_hi
                if b == L.width:  # no choice on this level
                    bit = cur >= L.n_lo
                elif b == 0:
                    bit = picks[i][cur, fr]
                else:
                    both = cur >= b
                    bit = (cur >= L.n_lo) & ~both
                    bit[both] = picks[i][cur[both] - b, fr[both]]
                Xs[i] = bit
                cur = np.where(bit, L.hi_loc[cur], L.lo_loc[cur])
            X[sl][:, self.circuit.order] = Xs.T
        return X, best

    def _scatters(self) -> list[Any]:
        """Per level, a sparse matrix summing the flows [lo-only, lo of both, hi-only, hi of both] into children."""
        if self._scatter is None:
            from scipy.sparse import csr_matrix

            widths = np.diff(self.circuit.level_ptr)
            mats = []
            for i, L in enumerate(self._levels):
                child = np.concatenate([L.lo_only, L.b_lo, L.hi_only, L.b_hi])
                K = child.shape[0]
                mats.append(csr_matrix((np.ones(K), (child, np.arange(K))), shape=(int(widths[i + 1]), K)))
            self._scatter = mats
        return self._scatter

    def _marginals_chunk(self, Wt: np.ndarray) -> np.ndarray:
        """`F x n` marginals (level order): upward log-sum-exp, then the derivative pass.

        `G` is the flow into each node (the probability that a posterior path visits it); a
        node passes `G * p_hi` to its hi child and the rest to its lo child, with
        `p_hi = exp(V[hi] + w - V[node])` in [0, 1]. The marginal of a level's feature is the
        flow along its hi edges.
        """
        vals, _ = self._up(Wt, _lse_into)
        mats = self._scatters()
        n = Wt.shape[1]
        M = np.empty((self.n_features, n))
        G = np.ones((1, n))
        for i, L in enumerate(self._levels):
            a, b = L.n_lo, L.n_lo + L.n_hi
            nb = L.width - b
            # flows in csr column order: [lo-only, lo of both, hi-only, hi of both]
            stack = np.empty((L.width + nb, n))
            stack[:a] = G[:a]
            stack[a + nb : a + nb + L.n_hi] = G[a:b]
            if nb:
                hi = stack[a + nb + L.n_hi :]
                Vn = vals[i + 1] if i + 1 < self.n_features else np.zeros((1, n))
                np.take(Vn, L.b_hi, axis=0, out=hi, mode="wrap")
                hi += Wt[L.feature]
                hi -= vals[i][b:]
                np.exp(hi, out=hi)
                hi *= G[b:]
                np.subtract(G[b:], hi, out=stack[a : a + nb])
            M[i] = stack[a + nb :].sum(axis=0)
            if i + 1 < self.n_features:
                G = mats[i] @ stack
        return M

    def marginals(self, W: Any) -> np.ndarray:
        """Exact constrained marginals `P(x_i = 1 | w, valid)`, `N x F`."""
        arr = self._W(W)
        N = arr.shape[0]
        out = np.empty((N, self.n_features))
        order = self.circuit.order
        for sl in self._chunks(N, 8):
            M = self._marginals_chunk(np.ascontiguousarray(arr[sl].T))
            out[sl][:, order] = M.T
        return np.clip(out, 0.0, 1.0)

    def sample(self, W: Any, n: int = 1, random_state: Any = None) -> np.ndarray:
        """Exact posterior samples, bool `(N, n, F)`, by top-down ancestral sampling."""
        if int(n) < 1:
            raise InputError(f"number of samples must be at least 1, got {n}")
        n = int(n)
        rng = rng_of(random_state)
        arr = self._W(W)
        N = arr.shape[0]
        out = np.zeros((N, n, self.n_features), dtype=bool)
        order = self.circuit.order
        for sl in self._chunks(N, 8):
            Wt = np.ascontiguousarray(arr[sl].T)
            vals, _ = self._up(Wt, _lse_into)
            m = Wt.shape[1]
            fr = np.repeat(np.arange(m), n)
            cur = np.zeros(m * n, dtype=np.int64)
            Xs = np.empty((self.n_features, m * n), dtype=bool)
            for i, L in enumerate(self._levels):
                has_lo = L.lo_loc[cur] >= 0
                has_hi = L.hi_loc[cur] >= 0
                both = has_lo & has_hi
                bit = has_hi & ~has_lo
                if both.any():
                    cb, fb = cur[both], fr[both]
                    Vn = vals[i + 1] if i + 1 < self.n_features else np.zeros((1, m))
                    p = np.exp(Vn[L.hi_loc[cb], fb] + Wt[L.feature, fb] - vals[i][cb, fb])
                    bit[both] = rng.random(cb.shape[0]) < p
                Xs[i] = bit
                cur = np.where(bit, L.hi_loc[cur], L.lo_loc[cur])
            out[sl][:, :, order] = Xs.T.reshape(m, n, self.n_features)
        return out

    def model_count(self, progress: Progress | None = None) -> int:
        """Exact number of valid feature assignments (arbitrary-precision int).

        `progress(done, total)` counts levels (the first call only; the count is cached).
        """
        if self._count is None:
            self._count = count_models(self.circuit, progress=progress)
        return self._count


# --------------------------------------------------------------------------- counting, difference
def count_models(circuit: Circuit, *, progress: Progress | None = None) -> int:
    """Exact number of feature assignments the circuit accepts, as a Python int.

    One bottom-up pass: a node's count is the sum of its children's. Below level i at most
    `2 ** (F - i)` paths remain, so int64 is exact while F <= 62; past that the counts are
    Python ints (arbitrary precision, never a float or a wrapped int64).
    """
    c = circuit
    F = c.n_features
    cnt = np.zeros(c.n_nodes + 1, dtype=np.int64 if F <= 62 else object)  # index -1: FALSE
    cnt[c.n_nodes - 1] = 1
    for k, i in enumerate(range(F - 1, -1, -1)):
        s, e = int(c.level_ptr[i]), int(c.level_ptr[i + 1])
        cnt[s:e] = cnt[c.lo[s:e]] + cnt[c.hi[s:e]]
        if progress is not None:
            progress(k + 1, F)
    return int(cnt[0])


def model_outside(a: Circuit, b: Circuit) -> np.ndarray | None:
    """A feature assignment that `a` accepts and `b` rejects (bool row), or None if none.

    Both circuits must test the features in the same order (`compile_states(bits,
    order=a.order)` gives such a `b`). Breadth-first over the product of the two diagrams,
    level by level with numpy: pairs `(node of a, node of b or FALSE)`, deduplicated per level.
    The first pair whose `b` side is FALSE while `a` still has a path ends the search; the
    assignment follows that prefix (false before true) and then `a`'s lo-first path to TRUE.
    """
    F = a.n_features
    if b.n_features != F or not np.array_equal(a.order, b.order):
        raise InputError("model_outside needs two circuits over the same variable order")
    pa = np.zeros(1, dtype=np.int64)  # level 0: the two roots
    pb = np.zeros(1, dtype=np.int64)
    parents: list[np.ndarray] = []  # per level: index of each pair's parent pair
    bits: list[np.ndarray] = []  # per level: the value taken on the way into the pair
    nb = b.n_nodes + 1
    for i in range(F):
        cand_a, cand_b, cand_p, cand_v = [], [], [], []
        for v, (ca_all, cb_all) in enumerate(((a.lo, b.lo), (a.hi, b.hi))):
            ca = ca_all[pa].astype(np.int64)
            cb = np.where(pb >= 0, cb_all[np.maximum(pb, 0)], -1).astype(np.int64)
            ok = ca >= 0
            cand_a.append(ca[ok])
            cand_b.append(cb[ok])
            cand_p.append(np.flatnonzero(ok))
            cand_v.append(np.full(int(ok.sum()), v, dtype=np.int8))
        ca, cb = np.concatenate(cand_a), np.concatenate(cand_b)
        par, val = np.concatenate(cand_p), np.concatenate(cand_v)
        out = np.flatnonzero(cb < 0)
        if out.size:
            k = int(out[0])
            level_bits = [int(val[k])]
            j = int(par[k])
            for lvl in range(i - 1, -1, -1):  # walk the prefix back to the root
                level_bits.append(int(bits[lvl][j]))
                j = int(parents[lvl][j])
            level_bits.reverse()
            node = int(ca[k])
            for _ in range(i + 1, F):  # complete along a's lo-first path to TRUE
                lo = int(a.lo[node])
                if lo >= 0:
                    level_bits.append(0)
                    node = lo
                else:
                    level_bits.append(1)
                    node = int(a.hi[node])
            x = np.zeros(F, dtype=bool)
            x[a.order] = np.asarray(level_bits, dtype=bool)
            return x
        _, first = np.unique(ca * nb + (cb + 1), return_index=True)
        first.sort()  # keep the discovery order: lo children before hi children
        pa, pb = ca[first], cb[first]
        parents.append(par[first])
        bits.append(val[first])
    return None
