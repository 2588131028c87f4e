"""The exact chain over the reachable states: forward filtering, forward-backward smoothing
(sum-product) and Viterbi (max-product), with sparse successor lists built once."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fss_sat.errors import InputError
from fss_sat.statespace import StateSpace
from fss_sat.temporal.model import TransitionModel


@dataclass(frozen=True, slots=True)
class _Step:
    """One transition kind (an action index or unknown) over the reachable states.

    `src, dst, logw`: non-reset events (sorted by dst, then src), for max-product; `starts`,
    `counts`, `udst`, `group`: the dst groups; `matrix`: `S x S` (dst, src) probabilities of
    the non-reset events summed, for sum-product; `log_reset`: the uniform reset term.
    """

    src: np.ndarray
    dst: np.ndarray
    logw: np.ndarray
    starts: np.ndarray
    counts: np.ndarray
    udst: np.ndarray
    group: np.ndarray
    matrix: Any
    log_reset: float


class _ExactChain:
    """Filtering and Viterbi over the reachable states of a `StateSpace`."""

    def __init__(self, space: StateSpace, model: TransitionModel, objective: str) -> None:
        self.space = space
        self.model = model
        self.objective = objective
        self.M = space.bit_matrix().astype(np.float64)
        self.S = len(space)
        self.log_S = math.log(self.S)
        indptr, target, action = space.successors()
        self.src_all = np.repeat(np.arange(self.S, dtype=np.int64), np.diff(indptr))
        self.dst_all = target
        self.act_all = action
        self.n_app = np.diff(indptr)
        self._steps: dict[int | None, _Step] = {}

    def step(self, key: int | None) -> _Step:
        st = self._steps.get(key)
        if st is None:
            st = self._build_step(key)
            self._steps[key] = st
        return st

    def _build_step(self, key: int | None) -> _Step:
        from scipy import sparse

        m, S = self.model, self.S
        diag_idx = np.arange(S, dtype=np.int64)
        if key is None:
            e_src, e_dst = self.src_all, self.dst_all
            e_w = m.log_act(self.n_app[e_src])
            d_w = m.log_noop(self.n_app)
        else:
            sel = self.act_all == key
            e_src, e_dst = self.src_all[sel], self.dst_all[sel]
            e_w = np.full(e_src.size, m.log_success)
            d_w = np.full(S, m.log_inapplicable)
            d_w[e_src] = m.log_failure
        src = np.concatenate([e_src, diag_idx])
        dst = np.concatenate([e_dst, diag_idx])
        logw = np.concatenate([e_w, d_w]).astype(np.float64)
        keep = logw > -np.inf
        src, dst, logw = src[keep], dst[keep], logw[keep]
        prob = np.exp(logw)
        matrix = sparse.csr_matrix((prob, (dst, src)), shape=(S, S))  # duplicates summed
        log_reset = m.log_reset(self.log_S)
        if self.objective == "states":  # merge events per (src, dst) pair, reset included
            pair = src * S + dst
            order = np.argsort(pair, kind="stable")
            pair, logw = pair[order], logw[order]
            first = np.flatnonzero(np.r_[True, pair[1:] != pair[:-1]])
            logw = np.logaddexp.reduceat(logw, first)
            pair = pair[first]
            if log_reset > -np.inf:
                logw = np.logaddexp(logw, log_reset)
            src, dst = pair // S, pair % S
        order = np.lexsort((src, dst))
        src, dst, logw = src[order], dst[order], logw[order]
        starts = np.flatnonzero(np.r_[True, dst[1:] != dst[:-1]]) if dst.size else np.zeros(0, dtype=np.int64)
        counts = np.diff(np.r_[starts, dst.size])
        group = np.repeat(np.arange(starts.size), counts)
        return _Step(src, dst, logw, starts, counts, dst[starts], group, matrix, log_reset)

    # ---------------------------------------------------------------- scores
    def obs(self, W: np.ndarray) -> np.ndarray:
        """`e(x) = W . x` for every reachable state, one row per frame of log-odds `W`."""
        return W @ self.M.T

    def max_step(self, delta: np.ndarray, key: int | None) -> tuple[np.ndarray, np.ndarray]:
        """One max-product step: (new scores before the observation, back-pointers)."""
        st = self.step(key)
        new = np.full(self.S, -np.inf)
        bp = np.full(self.S, -1, dtype=np.int64)
        if st.src.size:
            cand = delta[st.src] + st.logw
            gmax = np.maximum.reduceat(cand, st.starts)
            idx = np.flatnonzero(cand == np.repeat(gmax, st.counts))
            first = idx[np.unique(st.group[idx], return_index=True)[1]]
            new[st.udst] = gmax
            bp[st.udst] = st.src[first]
        if st.log_reset > -np.inf:
            j = int(np.argmax(delta))
            rv = delta[j] + st.log_reset
            mask = rv > new
            new[mask] = rv
            bp[mask] = j
        return new, bp

    def sum_step(self, log_alpha: np.ndarray, key: int | None) -> np.ndarray:
        """One normalised sum-product step (before the observation) in log space."""
        st = self.step(key)
        m = log_alpha.max()
        a = np.exp(log_alpha - m)
        s = st.matrix @ a
        if st.log_reset > -np.inf:
            s = s + math.exp(st.log_reset) * a.sum()
        with np.errstate(divide="ignore"):
            return np.log(s) + m

    def viterbi(self, E: np.ndarray, keys: Sequence[int | None]) -> tuple[np.ndarray, float]:
        """MAP state indices and their total log-score, for observation scores `E` (T x S)."""
        T = E.shape[0]
        back = np.empty((T, self.S), dtype=np.int32)  # T x S back-pointers: the memory bound
        delta = E[0].copy()
        for t in range(1, T):
            new, back[t] = self.max_step(delta, keys[t])
            delta = new + E[t]
            if not np.isfinite(delta.max()):
                raise InputError(_NO_SEQUENCE.format(t=t))
        path = np.empty(T, dtype=np.int64)
        path[-1] = int(np.argmax(delta))
        for t in range(T - 1, 0, -1):
            path[t - 1] = back[t, path[t]]
        return path, float(delta[path[-1]])

    def filter(self, E: np.ndarray, keys: Sequence[int | None]) -> np.ndarray:
        """Normalised filtering posteriors `P(x_t | psi_1..t)`, shape T x S."""
        T = E.shape[0]
        out = np.empty((T, self.S))
        la = E[0] - _logsumexp(E[0])
        out[0] = np.exp(la)
        for t in range(1, T):
            la = self.sum_step(la, keys[t]) + E[t]
            z = _logsumexp(la)
            if not np.isfinite(z):
                raise InputError(_NO_SEQUENCE.format(t=t))
            la = la - z
            out[t] = np.exp(la)
        return out

    def smooth(self, E: np.ndarray, keys: Sequence[int | None]) -> np.ndarray:
        """Forward-backward posteriors `P(x_t | psi_1..T)`, shape T x S (log-space scaled)."""
        T = E.shape[0]
        post = self.filter(E, keys)
        lb = np.zeros(self.S)  # log beta_{T-1} = 0
        for t in range(T - 2, -1, -1):
            st = self.step(keys[t + 1])
            v = E[t + 1] + lb
            m = v.max()
            a = np.exp(v - m)
            s = st.matrix.T @ a
            if st.log_reset > -np.inf:
                s = s + math.exp(st.log_reset) * a.sum()
            with np.errstate(divide="ignore"):
                lb = np.log(s) + m
            lb -= lb.max()
            with np.errstate(divide="ignore"):
                la = np.log(post[t]) + lb
            post[t] = np.exp(la - _logsumexp(la))
        return post


_NO_SEQUENCE = (
    "no valid state sequence explains the actions up to frame {t} "
    "(with inapplicable='forbid', set p_reset > 0 or check the actions)"
)


def _logsumexp(v: np.ndarray) -> float:
    """`log sum exp(v)` as a float (scipy's; -inf when every entry is -inf)."""
    from scipy.special import logsumexp

    return float(logsumexp(v))
