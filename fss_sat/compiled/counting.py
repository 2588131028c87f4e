"""Exact model counting on a compiled `Circuit`, and an assignment one circuit accepts and another
rejects (what `fss-sat check` reports as a missing or an extra state)."""

from __future__ import annotations

import numpy as np

from fss_sat.compiled.circuit import Circuit, Progress
from fss_sat.errors import InputError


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
