"""Marginals in linear space: the fast pass for frames whose weights have a bounded range.

The log-space pass (`CompiledCircuit._marginals_chunk`) pays an `exp` and a `log1p` per node and
frame. Here a lo edge weighs 1 and a hi edge of feature f weighs `r_f = exp(w_f)`, so a node's
value is the sum over the paths below it of `exp(score of the path)`. For a frame with
`sum_f |w_f| + F ln 2 <= LINEAR_MAX_NATS`, every partial path product lies between
`exp(-sum_f |w_f|)` and `exp(sum_f |w_f|)` and a node has at most `2^F` paths below it, so
nothing overflows or underflows (bounds of 5e-283 and 2e282) and the pass is exact to float64
rounding like the log-space one. Frames past the bound take the log-space pass.

The down pass is the same flow computation: a node sends the share `r_f V[hi] / V[node]` of
its flow to its hi child, a division instead of an `exp`. Measured by
`benchmarks/bench_compiled.py`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: `sum_f |w_f| + F ln 2` up to which a frame takes the linear-space pass (exp(-650) = 5e-283)
LINEAR_MAX_NATS = 650.0


def linear_rows(W: np.ndarray) -> np.ndarray:
    """Which frames (rows of log-odds `W`, `N x F`) the linear-space pass takes."""
    return np.abs(W).sum(axis=1) + W.shape[1] * np.log(2.0) <= LINEAR_MAX_NATS


def marginals_linear(levels: list[Any], scatters: list[Any], Wt: np.ndarray, ptr: np.ndarray, buf: np.ndarray) -> np.ndarray:
    """`F x n` marginals (level order) of the frames `Wt` (`F x n`, every one `linear_rows`).

    The upward pass keeps two levels of values and stores, for each node with both children,
    the share `p` of its paths that take the hi edge; the flow pass then splits each node's
    flow by `p`. `levels`, `scatters` and `ptr` are a `CompiledCircuit`'s level views, flow
    matrices and level offsets; `buf` is a reused flat float64 buffer of at least
    `(n_nodes + 4 * max_width) * n` (fresh pages per level would cost more than the pass).
    """
    F, n = Wt.shape
    f_hi = np.exp(Wt)
    width = max(L.width for L in levels) if levels else 1
    top = int(ptr[F]) * n
    ping = [buf[top + k * width * n : top + (k + 1) * width * n] for k in range(2)]
    stack_buf = buf[top + 2 * width * n : top + 4 * width * n]
    share: list[np.ndarray] = [None] * F  # type: ignore[list-item]
    Vn = np.ones((1, n))
    for i in range(F - 1, -1, -1):
        L = levels[i]
        hi = f_hi[L.feature]
        V = ping[i % 2][: L.width * n].reshape(L.width, n)
        a, b = L.n_lo, L.n_lo + L.n_hi
        if a:
            np.take(Vn, L.lo_only, axis=0, out=V[:a], mode="wrap")
        if b > a:
            np.take(Vn, L.hi_only, axis=0, out=V[a:b], mode="wrap")
            V[a:b] *= hi
        if b < L.width:
            both = V[b:]
            p = buf[(int(ptr[i]) + b) * n : int(ptr[i + 1]) * n].reshape(L.width - b, n)
            np.take(Vn, L.b_hi, axis=0, out=p, mode="wrap")
            p *= hi
            np.take(Vn, L.b_lo, axis=0, out=both, mode="wrap")
            both += p
            p /= both
            share[i] = p
        Vn = V
    M = np.empty((F, n))
    G = np.ones((1, n))
    for i, L in enumerate(levels):
        a, b = L.n_lo, L.n_lo + L.n_hi
        nb = L.width - b
        # flows in csr column order: [lo-only, lo of both, hi-only, hi of both]
        stack = stack_buf[: (L.width + nb) * n].reshape(L.width + nb, n)
        stack[:a] = G[:a]
        stack[a + nb : a + nb + L.n_hi] = G[a:b]
        if nb:
            hi = stack[a + nb + L.n_hi :]
            np.multiply(G[b:], share[i], out=hi)
            np.subtract(G[b:], hi, out=stack[a : a + nb])
        M[i] = stack[a + nb :].sum(axis=0)
        if i + 1 < F:
            G = scatters[i] @ stack
    return M
