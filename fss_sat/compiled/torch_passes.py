"""The compiled-circuit passes in torch: CPU or CUDA, differentiable sum-product.

`TorchCircuit(circuit, device=...)` holds the level index tensors of a `Circuit` on a device.
`log_partition(W)` and `log_likelihood(W, Y) = Y . W - log Z(W)` are built from `index_select`,
`logaddexp` and `cat`, so autograd differentiates them: the gradient of `log Z` with respect to
the log-odds `W` is the matrix of exact constrained marginals, and a training loop can backprop
the constrained log-likelihood of ground-truth states through the circuit on tasks far too
large to enumerate. `map` and `sample` run without gradients.

Import cost: torch is imported with this module only; `fss_sat.compiled` does not need it and
loads this module on the first access to `fss_sat.compiled.TorchCircuit`.
Deterministic on CPU; on CUDA the backward of `index_select` accumulates with atomics, so
gradients may differ in the last bits between runs.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from fss_sat.compiled.circuit import Circuit, _levels
from fss_sat.errors import InputError


class TorchCircuit:
    """Exact passes over a compiled circuit in torch. `W` is an `N x F` tensor of log-odds."""

    def __init__(self, circuit: Circuit, *, device: str | torch.device | None = None, dtype: torch.dtype = torch.float64) -> None:
        self.circuit = circuit
        self.n_features = circuit.n_features
        self.device = torch.device(device) if device is not None else torch.device("cpu")
        self.dtype = dtype

        def t(a: np.ndarray) -> torch.Tensor:
            return torch.as_tensor(np.ascontiguousarray(a), dtype=torch.long, device=self.device)

        self._levels = []
        for L in _levels(circuit):
            self._levels.append(
                (L.feature, L.n_lo, L.n_hi, L.width, t(L.lo_only), t(L.hi_only), t(L.b_lo), t(L.b_hi), t(L.lo_loc), t(L.hi_loc))
            )
        self._order = t(circuit.order)

    def _W(self, W: Any) -> torch.Tensor:
        w = torch.as_tensor(W, dtype=self.dtype, device=self.device)
        if w.dim() == 1:
            w = w.unsqueeze(0)
        if w.dim() != 2 or w.shape[1] != self.n_features:
            raise InputError(f"weights must have shape (N, {self.n_features}), got {tuple(w.shape)}")
        return w

    def _up(self, W: torch.Tensor, op: Any, keep: bool) -> tuple[list[torch.Tensor], list[torch.Tensor | None]]:
        Wt = W.t()
        n = Wt.shape[1]
        V = torch.zeros((1, n), dtype=W.dtype, device=W.device)
        vals: list[torch.Tensor] = [None] * self.n_features  # type: ignore[list-item]
        picks: list[torch.Tensor | None] = [None] * self.n_features
        for i in range(self.n_features - 1, -1, -1):
            f, n_lo, n_hi, width, lo_only, hi_only, b_lo, b_hi, _, _ = self._levels[i]
            w = Wt[f]
            parts = []
            if n_lo:
                parts.append(V.index_select(0, lo_only))
            if n_hi:
                parts.append(V.index_select(0, hi_only) + w)
            if n_lo + n_hi < width:
                lo_v = V.index_select(0, b_lo)
                hi_v = V.index_select(0, b_hi) + w
                if op == "max":
                    picks[i] = hi_v > lo_v
                    parts.append(torch.maximum(lo_v, hi_v))
                else:
                    parts.append(torch.logaddexp(lo_v, hi_v))
            V = parts[0] if len(parts) == 1 else torch.cat(parts)
            if keep or i == 0:
                vals[i] = V
        return vals, picks

    def log_partition(self, W: Any) -> torch.Tensor:
        """`log sum_{valid x} exp(x . w)` per frame; differentiable in `W`."""
        w = self._W(W)
        return self._up(w, "lse", keep=False)[0][0][0]

    def log_likelihood(self, W: Any, Y: Any) -> torch.Tensor:
        """Constrained log-likelihood `Y . W - log Z(W)` of valid states `Y` (`N x F`)."""
        w = self._W(W)
        y = torch.as_tensor(Y, device=w.device).to(w.dtype)
        if y.shape != w.shape:
            raise InputError(f"states must have shape {tuple(w.shape)}, got {tuple(y.shape)}")
        return (w * y).sum(dim=1) - self.log_partition(w)

    def marginals(self, W: Any) -> torch.Tensor:
        """Exact constrained marginals, the gradient of `sum log Z` with respect to `W`."""
        w = self._W(W).detach().requires_grad_(True)
        with torch.enable_grad():
            (g,) = torch.autograd.grad(self.log_partition(w).sum(), w)
        return g.clamp(0.0, 1.0)

    @torch.no_grad()
    def map(self, W: Any) -> torch.Tensor:
        """Exact MAP states (bool `N x F`), ties to false as in the numpy passes."""
        w = self._W(W)
        _, picks = self._up(w, "max", keep=False)
        n = w.shape[0]
        fr = torch.arange(n, device=w.device)
        cur = torch.zeros(n, dtype=torch.long, device=w.device)
        X = torch.empty((self.n_features, n), dtype=torch.bool, device=w.device)
        for i, (_f, n_lo, n_hi, width, _, _, _, _, lo_loc, hi_loc) in enumerate(self._levels):
            b = n_lo + n_hi
            bit = cur >= n_lo
            if b < width:
                both = cur >= b
                pick = picks[i][(cur - b).clamp(min=0), fr]
                bit = torch.where(both, pick, bit)
            X[i] = bit
            cur = torch.where(bit, hi_loc[cur], lo_loc[cur])
        out = torch.empty((n, self.n_features), dtype=torch.bool, device=w.device)
        out[:, self._order] = X.t()
        return out

    @torch.no_grad()
    def sample(self, W: Any, n: int = 1, generator: torch.Generator | None = None) -> torch.Tensor:
        """Exact posterior samples, bool `(N, n, F)`."""
        if int(n) < 1:
            raise InputError(f"number of samples must be at least 1, got {n}")
        w = self._W(W)
        vals, _ = self._up(w, "lse", keep=True)
        m = w.shape[0]
        fr = torch.arange(m, device=w.device).repeat_interleave(int(n))
        cur = torch.zeros(m * int(n), dtype=torch.long, device=w.device)
        X = torch.empty((self.n_features, m * int(n)), dtype=torch.bool, device=w.device)
        zero = torch.zeros((1, m), dtype=w.dtype, device=w.device)
        for i, (f, _n_lo, _n_hi, _width, _, _, _, _, lo_loc, hi_loc) in enumerate(self._levels):
            lo_c, hi_c = lo_loc[cur], hi_loc[cur]
            Vn = vals[i + 1] if i + 1 < self.n_features else zero
            p = torch.exp(Vn[hi_c.clamp(min=0), fr] + w[fr, f] - vals[i][cur, fr])
            u = torch.rand(cur.shape[0], dtype=w.dtype, device=w.device, generator=generator)
            bit = (hi_c >= 0) & ((lo_c < 0) | (u < p))
            X[i] = bit
            cur = torch.where(bit, hi_c, lo_c)
        out = torch.empty((m * int(n), self.n_features), dtype=torch.bool, device=w.device)
        out[:, self._order] = X.t()
        return out.reshape(m, int(n), self.n_features)
