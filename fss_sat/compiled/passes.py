"""Exact passes over a compiled `Circuit` (numpy, batched over frames, on threads).

Scores are `s(x) = sum_i x_i w_i` with `w = log_odds(P, t)`; `log Z = log sum_valid exp s(x)`.
MAP is max-plus in int32 on rounded weights (float64 where int32 cannot hold the scores). `log Z`
is log-sum-exp (`max + log1p(exp(-|a - b|))`). The marginals come from the derivative pass of
`log Z`: the flow into each child is the parent's flow times `exp(child value + w - parent
value)`, a probability in [0, 1], so nothing overflows and what underflows is below 1e-308 of
probability; marginals are exact to rounding. Frames of bounded weights take the same pass in
linear space (`fss_sat.compiled.linear`), without an `exp` per node. Samples are drawn
top-down from the log-space upward values. Counting lives in `fss_sat.compiled.counting`.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from fss_sat.compiled.circuit import Circuit, Progress, _levels
from fss_sat.compiled.linear import linear_rows, marginals_linear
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


#: thread cap for the passes (numpy gathers are memory-bound past a few cores)
MAX_THREADS = 4
#: int32 MAP: the largest |score| allowed (headroom below 2**31 for the rounding of each weight)
INT32_BUDGET = 2**31 - 2**24
MAP_MIN_SCALE = 1e6  # weight units per nat below which MAP runs in float64
MAP_MAX_SCALE = 1e9
#: a marginal batch is split across the threads from this many node-frames (nodes x frames),
#: each chunk at least `MIN_CHUNK` frames. Measured, 200 frames on 2 threads, one chunk /
#: split: blocksworld 8 (85,806 nodes) 4,492 / 8,106 frames/s; blocksworld 6 (6,844 nodes)
#: 42,512 / 22,665 (small levels hold the GIL between numpy calls)
SPLIT_MIN_WORK = 8_000_000
MIN_CHUNK = 32
#: one frame on a circuit of at most this many nodes takes the scalar pass (tables 8x6, 450
#: nodes: 0.1 ms against 1.1 ms for the per-level numpy pass)
SCALAR_MAX_NODES = 2_000


class CompiledCircuit:
    """Exact passes over a compiled `Circuit`, vectorised over frames (numpy, float64).

    Every pass takes `W`, the `N x F` matrix of log-odds weights (`log_odds(P, threshold)`);
    a state's score is `x . w`. Frames go in chunks sized so that one level's values take about
    `level_bytes` (cache-sized: measured best on this machine) and all stored values at most
    `max_bytes`; `chunk` fixes the chunk size instead. Chunks run on `threads` threads (numpy
    releases the GIL; default: the CPU count, at most `MAX_THREADS`), kept between calls with
    their value buffers (`_executor`); each writes only its own rows, so results do not depend
    on the thread count or the split.

    MAP runs in int32 (weights rounded to `round(w * s)`, `s` as large as int32 allows and at
    least `MAP_MIN_SCALE` per nat, else float64): half the memory traffic, and the state is
    within `F / s` nats of the optimum, the same bound as MaxSAT's at its default scale.
    """

    def __init__(
        self, circuit: Circuit, *, level_bytes: int = 4 << 20, max_bytes: int = 256 << 20, chunk: int | None = None,
        threads: int | None = None,
    ) -> None:
        self.circuit = circuit
        self.n_features = circuit.n_features
        self.level_bytes = level_bytes
        self.max_bytes = max_bytes
        self.chunk = chunk
        self._max_width = circuit.max_width
        self._levels = _levels(circuit)
        self._scatter: list[Any] | None = None
        self._local = threading.local()  # per-thread value buffers
        self._pool: ThreadPoolExecutor | None = None  # built on first use (`_executor`)
        self._pool_pid = 0
        self._pool_lock = threading.Lock()
        self._scalar: tuple[list[int], list[int], list[int]] | None = None
        self._count: int | None = None
        self.threads = max(1, int(threads)) if threads is not None else min(MAX_THREADS, os.cpu_count() or 1)

    def warm(self, batch: int = 256) -> CompiledCircuit:
        """Build what the passes build on first use (the marginal pass's scatter matrices, the
        scalar pass's lists, this thread's and the pass threads' value buffers, sized for
        batches of up to `batch` frames) by MAP and marginal passes on zero frames, so the first real call
        costs what a warm one does. Returns self."""
        one = np.zeros((1, self.n_features))
        self.map(one)  # the one-frame pass
        n = max(2, min(batch, self._chunks(1 << 20, 8)[0].stop * self.threads))  # a full chunk per pass thread
        many = np.zeros((n, self.n_features))
        self.map(many)
        self.marginals(many)  # the linear-space pass
        self.marginals(many + 50.0)  # past the linear pass's bound: the log-space pass
        return self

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

    def _chunks(self, N: int, per_node: int, itemsize: int = 8, split: bool = False) -> list[slice]:
        """Frame slices of equal sizes; `per_node`: bytes kept per node and frame for the whole
        pass. With `split`, a batch of at least `SPLIT_MIN_WORK` node-frames gets at least one
        chunk per thread (the marginal pass; MAP's cheaper one loses more to the threads than
        it gains)."""
        if self.chunk:
            size = self.chunk
        else:
            size = min(8192, max(16, self.level_bytes // (itemsize * self._max_width)))
            size = min(size, max(1, self.max_bytes // max(1, self.n_nodes * per_node)))
        size = max(1, min(N, size))
        k = max(1, -(-N // size))  # equal sizes: the last thread is not left waiting on a short tail
        if split and self.n_nodes * N >= SPLIT_MIN_WORK:
            k = max(k, min(self.threads, N // MIN_CHUNK))
            k = -(-k // self.threads) * self.threads if k > 1 else 1
        size = max(1, -(-N // k))
        return [slice(lo, min(N, lo + size)) for lo in range(0, N, size)]

    # -- upward pass --------------------------------------------------------------
    def _up(self, Wt: np.ndarray, op: Any, choices: bool = False, keep: bool = True) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Node values per level (frames last, `Wt`'s dtype), bottom-up, `op` the max or
        log-sum-exp of the two children; with `choices`, the hi-better bits. Without `keep`
        only the root is kept."""
        n = Wt.shape[1]
        Vn = np.zeros((1, n), dtype=Wt.dtype)
        vals: list[np.ndarray] = [None] * self.n_features  # type: ignore[list-item]
        picks: list[np.ndarray] = [None] * self.n_features  # type: ignore[list-item]
        # reused buffers (fresh pages per level cost more than the pass): values, then one
        # level of scratch; the hi-better bits of every level
        buf = self._buffer(n, extra=self._max_width).view(Wt.dtype)
        scratch = buf[self.n_nodes * n : (self.n_nodes + self._max_width) * n]
        bits = self._bits(n) if choices else None
        ptr = self.circuit.level_ptr
        for i in range(self.n_features - 1, -1, -1):
            L = self._levels[i]
            w = Wt[L.feature]
            V = buf[int(ptr[i]) * n : int(ptr[i + 1]) * n].reshape(L.width, n)
            a, b = L.n_lo, L.n_lo + L.n_hi
            if a:
                np.take(Vn, L.lo_only, axis=0, out=V[:a], mode="wrap")  # "wrap": unbuffered
            if b > a:
                np.take(Vn, L.hi_only, axis=0, out=V[a:b], mode="wrap")
                V[a:b] += w
            if b < L.width:
                lo_v = V[b:]
                np.take(Vn, L.b_lo, axis=0, out=lo_v, mode="wrap")
                hi_v = scratch[: (L.width - b) * n].reshape(L.width - b, n)
                np.take(Vn, L.b_hi, axis=0, out=hi_v, mode="wrap")
                hi_v += w
                if bits is not None:
                    picks[i] = bits[(int(ptr[i]) + b) * n : int(ptr[i + 1]) * n].reshape(L.width - b, n)
                    np.greater(hi_v, lo_v, out=picks[i])
                op(lo_v, hi_v)
            if keep or i == 0:
                vals[i] = V
            Vn = V
        if not vals:  # no features: the root is the TRUE terminal and every score is 0
            vals = [Vn]
        return vals, picks

    def _buffer(self, n: int, extra: int = 0) -> np.ndarray:
        """A flat float64 buffer for `n` frames of every node's value (and `extra` more rows),
        kept between calls."""
        need = (self.n_nodes + extra) * n
        buf = getattr(self._local, "buf", None)
        if buf is None or buf.shape[0] < need:
            buf = self._local.buf = np.empty(need)
        return buf

    def _bits(self, n: int) -> np.ndarray:
        """A flat bool buffer for `n` frames of every node (MAP's choices), kept between calls."""
        bits = getattr(self._local, "bits", None)
        if bits is None or bits.shape[0] < self.n_nodes * n:
            bits = self._local.bits = np.empty(self.n_nodes * n, dtype=bool)
        return bits

    def _run(self, fn: Callable[[slice], None], slices: list[slice]) -> None:
        """`fn(slice)` for every slice, on `threads` threads when there is more than one."""
        if self.threads == 1 or len(slices) < 2:
            for sl in slices:
                fn(sl)
            return
        pool = self._executor()
        for f in [pool.submit(fn, sl) for sl in slices]:
            f.result()

    def _executor(self) -> ThreadPoolExecutor:
        """The pass threads, kept between calls so that their value buffers are too (fresh
        threads each call paid fresh pages: blocksworld 8's first marginal batch after `fit`
        cost 4.6 times a warm one). A forked child builds its own: threads do not survive a fork."""
        with self._pool_lock:
            if self._pool is None or self._pool_pid != os.getpid():
                self._pool = ThreadPoolExecutor(max_workers=self.threads, thread_name_prefix="fss-sat-pass")
                self._pool_pid = os.getpid()
            return self._pool

    def log_partition(self, W: Any) -> np.ndarray:
        """`log sum_{valid x} exp(x . w)` per frame."""
        arr = self._W(W)
        out = np.empty(arr.shape[0])

        def chunk(sl: slice) -> None:
            vals, _ = self._up(np.ascontiguousarray(arr[sl].T), _lse_into, keep=False)
            out[sl] = vals[0][0]

        self._run(chunk, self._chunks(arr.shape[0], 1))
        return out

    def map(self, W: Any) -> np.ndarray:
        """Exact MAP states (bool `N x F`); ties go to the feature being false."""
        return self.map_with_score(W)[0]

    def map_with_score(self, W: Any) -> tuple[np.ndarray, np.ndarray]:
        """MAP states and their scores `x . w` (float64). Each frame's weights are rounded at
        its own scale, so a frame's answer does not depend on the rest of the batch."""
        arr = self._W(W)
        N = arr.shape[0]
        X = np.zeros((N, self.n_features), dtype=bool)
        total = np.abs(arr).sum(axis=1)
        scale = INT32_BUDGET / np.maximum(total, INT32_BUDGET / MAP_MAX_SCALE)  # at most MAP_MAX_SCALE
        exact_int = scale >= MAP_MIN_SCALE  # int32: exact sums of rounded weights, half the traffic
        Wi = np.rint(arr * np.where(exact_int, scale, 0.0)[:, None]).astype(np.int32)
        if N == 1:  # one frame: no per-level numpy calls on a small circuit, 1-D ones on a larger one
            w = Wi[0] if exact_int[0] else arr[0]
            one = self._map_scalar(w.tolist()) if self.n_nodes <= SCALAR_MAX_NODES else self._map_one(w)
            X[0, self.circuit.order] = one
            return X, (arr * X).sum(axis=1)
        for rows, Wr, itemsize in ((np.flatnonzero(exact_int), Wi, 4), (np.flatnonzero(~exact_int), arr, 8)):

            def chunk(sl: slice, rows: np.ndarray = rows, Wr: np.ndarray = Wr) -> None:
                Wt = np.ascontiguousarray(Wr[rows[sl]].T)
                _, picks = self._up(Wt, _max_into, choices=True, keep=False)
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
                X[rows[sl][:, None], self.circuit.order] = Xs.T

            self._run(chunk, self._chunks(rows.size, 2, itemsize))
        return X, (arr * X).sum(axis=1)

    def _map_one(self, w: np.ndarray) -> list[bool]:
        """One frame's MAP bits in level order by 1-D numpy passes per level: the same max-plus
        on the same numbers (int32 or float64, `w`'s dtype) and the same ties (hi only when
        strictly better) as the batched pass, without its 2-D buffers and chunking."""
        picks: list[Any] = [None] * self.n_features
        Vn = np.zeros(1, dtype=w.dtype)
        for i in range(self.n_features - 1, -1, -1):
            L = self._levels[i]
            wi = w[L.feature]
            a, b = L.n_lo, L.n_lo + L.n_hi
            V = np.empty(L.width, dtype=w.dtype)
            if a:
                V[:a] = Vn.take(L.lo_only)
            if b > a:
                V[a:b] = Vn.take(L.hi_only) + wi
            if b < L.width:
                lo_v = Vn.take(L.b_lo)
                hi_v = Vn.take(L.b_hi) + wi
                pick = hi_v > lo_v
                picks[i] = pick
                V[b:] = np.where(pick, hi_v, lo_v)
            Vn = V
        bits: list[bool] = []
        cur = 0
        for i, L in enumerate(self._levels):
            b = L.n_lo + L.n_hi
            bit = cur >= L.n_lo if cur < b else bool(picks[i][cur - b])
            bits.append(bit)
            cur = int(L.hi_loc[cur] if bit else L.lo_loc[cur])
        return bits

    def _map_scalar(self, w: list) -> list[bool]:
        """One frame's MAP bits in level order, by a Python loop over the nodes: the same
        max-plus on the same numbers (ints or floats) as the batched pass, so the same answer."""
        if self._scalar is None:
            c = self.circuit
            self._scalar = (c.var.tolist(), c.lo.tolist(), c.hi.tolist())
        var, lo, hi = self._scalar
        V = [0] * len(var)
        for k in range(len(var) - 2, -1, -1):  # children have larger ids; the last node is TRUE
            l, h = lo[k], hi[k]
            if h < 0:
                V[k] = V[l]
            elif l < 0:
                V[k] = V[h] + w[var[k]]
            else:
                a, b = V[l], V[h] + w[var[k]]
                V[k] = b if b > a else a
        bits, k = [], 0
        for _ in range(self.n_features):
            l, h = lo[k], hi[k]
            up = l < 0 or (h >= 0 and V[h] + w[var[k]] > V[l])
            bits.append(up)
            k = h if up else l
        return bits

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
        fast = linear_rows(arr)  # bounded weights: the linear-space pass (`fss_sat.compiled.linear`)
        mats = self._scatters()
        for rows, linear in ((np.flatnonzero(fast), True), (np.flatnonzero(~fast), False)):

            def chunk(sl: slice, rows: np.ndarray = rows, linear: bool = linear) -> None:
                Wt = np.ascontiguousarray(arr[rows[sl]].T)
                if linear:
                    buf = self._buffer(Wt.shape[1], extra=4 * self._max_width)
                    M = marginals_linear(self._levels, mats, Wt, self.circuit.level_ptr, buf)
                else:
                    M = self._marginals_chunk(Wt)
                out[np.ix_(rows[sl], order)] = M.T

            self._run(chunk, self._chunks(rows.size, 8, split=True))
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
            from fss_sat.compiled.counting import count_models

            self._count = count_models(self.circuit, progress=progress)
        return self._count
