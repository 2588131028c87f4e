"""The matching route's root relaxation for a whole batch of frames at once.

`MatchingRoute.solve` (`fss_sat.samplers.matching`) costs about 50 us a frame at its root, of
which scipy's `linear_sum_assignment` is 2-7 us (blocksworld 6-12); the rest is building the
cost matrix, decoding the assignment and checking it, in Python, per frame. Here those steps
run once for the batch: one gather builds every frame's cost matrix, one gather decodes every
assignment, and the groups the relaxation left out are counted for all frames together. Only
the assignment itself is solved frame by frame.

The answer is the root's: a frame whose root assignment is a valid state is solved (that
state is optimal, since the relaxation's optimum bounds every valid state's score), and it is
the state `MatchingRoute.solve` returns for that frame alone, because the cost matrices are
built value for value as it builds them. Frames whose root breaks a constraint are returned
unsolved, for the caller's next exact route (the branch and bound, the circuit, the solver).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from fss_sat.samplers.matching import NEG, MatchingRoute

#: acyclic relations over at most this many nodes are tested for all frames at once (an
#: `N x m x m` closure); larger ones frame by frame
MAX_BATCH_NODES = 64


def _has_cycle(edges: np.ndarray, m: int) -> np.ndarray:
    """Per frame, whether the relation has a directed cycle. `edges`: `N x m*m` edge counts.
    The closure by squaring: after k rounds it holds every path of up to 2^k edges."""
    R = (edges.reshape(-1, m, m) > 0).astype(np.float32)
    for _ in range(max(1, int(np.ceil(np.log2(max(m, 2))))) + 1):
        R = np.minimum(R + R @ R, 1.0)
    return np.einsum("nii->n", R) > 0


class RootBatch:
    """The batched root of one `MatchingRoute` (built once per fitted sampler, read-only after)."""

    def __init__(self, route: MatchingRoute) -> None:
        route._prepare()
        self.route = route
        F, nL, nR = route.F, route.nL, route.nR
        self.n = n = nL + nR
        true0 = [f for f, v in route.fixed.items() if v]  # in `MatchingRoute.solve`'s order
        self._true_set = frozenset(true0)
        self._false_set = frozenset(f for f, v in route.fixed.items() if not v)
        self.false0 = np.array(sorted(f for f, v in route.fixed.items() if not v), dtype=np.int64)
        self.true0 = np.array(sorted(true0), dtype=np.int64)
        self.simple = route._simple
        if not self.simple:
            return
        # the forced-true features rewrite cells exactly as `_relaxation_simple` does, in its
        # order (a frozenset's iteration order): their rows and columns to -inf, their cell kept
        src = route._src.reshape(n, n).copy()
        touched = np.zeros((n, n), dtype=bool)
        for f in self._true_set:
            p = route.place[f]
            if p[0] == "pair":
                i, j = p[1], p[2]
            elif p[0] == "L":
                i, j = p[1], nR + p[1]
            elif p[0] == "R":
                i, j = nL + p[1], p[1]
            else:
                continue
            src[i, :] = F
            src[:, j] = F
            touched[i, :] = True
            touched[:, j] = True
            src[i, j] = f
        self.src = src.ravel()
        amo = route._amo_cells
        self.amo = amo[~touched.ravel()[amo]] if amo.size else amo  # cells floored at 0 before forcing
        self.f_amo = route._src[amo] if amo.size else amo
        # the checks outside the relaxation, as batched tests: acyclic relations over at most
        # `MAX_BATCH_NODES` nodes by their transitive closure, nand constraints by an `all`
        self.nands: list[np.ndarray] = []
        self.relations: list[tuple[np.ndarray, np.ndarray, int]] = []  # (edge features, edge -> cell matrix, nodes)
        self.per_frame = False  # a check only `MatchingRoute._violation` does
        for k, ch in enumerate(route._other):
            if ch.kind == "nand":
                self.nands.append(np.array(ch.members, dtype=np.int64))
                continue
            members, tails, heads = route._ends[k]
            m = int(max(tails.max(initial=-1), heads.max(initial=-1))) + 1
            if m > MAX_BATCH_NODES:
                self.per_frame = True
                continue
            to_cell = np.zeros((len(members), m * m), dtype=np.float32)
            to_cell[np.arange(len(members)), tails * m + heads] = 1.0
            self.relations.append((members, to_cell, m))

    def solve(self, W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(states `N x F`, solved `N`): a solved frame's state is optimal; the others' rows are
        left false. `W`: per-frame weights, log-odds or MaxSAT's integer weights."""
        W = np.asarray(W, dtype=np.float64)
        N, F = W.shape
        out = np.zeros((N, F), dtype=bool)
        solved = np.zeros(N, dtype=bool)
        if N == 0:
            return out, solved
        route = self.route
        if not self.simple:  # one frame at a time, the root only
            for r in range(N):
                node = route._relaxation(W[r], self._true_set, self._false_set)
                if node is not None and route._violation(node[1]) is None:
                    out[r], solved[r] = node[1], True
            return out, solved
        n = self.n
        wv = np.empty((N, F + 2))
        wv[:, :F] = W
        wv[:, F] = NEG
        wv[:, F + 1] = 0.0
        if self.false0.size:
            wv[:, self.false0] = NEG
        flat = np.take(wv, self.src, axis=1)
        if self.amo.size:
            flat[:, self.amo] = np.maximum(flat[:, self.amo], 0.0)
        C = flat.reshape(N, n, n)
        cells = np.zeros((N, n), dtype=np.int64)
        feasible = np.ones(N, dtype=bool)
        for r in range(N):
            try:
                rows, cols = linear_sum_assignment(C[r], maximize=True)
            except ValueError:  # no assignment with the forced features
                feasible[r] = False
                continue
            cells[r] = rows * n + cols
        finite = np.isfinite(np.take_along_axis(flat, cells, axis=1)).all(axis=1)
        feasible &= finite
        bits = np.zeros((N, F + 2), dtype=bool)
        np.put_along_axis(bits, self.src[cells], True, axis=1)
        if self.f_amo.size:  # an at-most-one group's half-edge at weight <= 0 is "none"
            bits[:, self.f_amo] &= wv[:, self.f_amo] > 0
        if route._free.size:
            bits[:, route._free] = wv[:, route._free] > 0
        if self.true0.size:
            bits[:, self.true0] = True
        bits[:, F:] = False
        ok = feasible.copy()
        if len(route._groups):  # the groups the relaxation left out, for every frame at once
            count = bits[:, route._G].sum(axis=2)
            ok &= ~((count >= 2) | (route._eo & (count == 0))).any(axis=1)
        for members in self.nands:
            ok &= ~bits[:, members].all(axis=1)
        for members, to_cell, m in self.relations:
            ok &= ~_has_cycle(bits[:, members].astype(np.float32) @ to_cell, m)
        if self.per_frame:  # a relation too large for the batched test
            for r in np.flatnonzero(ok):
                if route._violation(bits[r, :F]) is not None:
                    ok[r] = False
        out[ok] = bits[ok, :F]
        solved[:] = ok
        return out, solved
