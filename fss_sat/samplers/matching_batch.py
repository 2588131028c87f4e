"""The matching route's root relaxation for a whole batch of frames at once.

`MatchingRoute.solve` (`fss_sat.samplers.matching`) costs about 50 us a frame at its root, of
which scipy's `linear_sum_assignment` is 2-7 us (blocksworld 6-12); the rest is building the
cost matrix, decoding the assignment and checking it, in Python, per frame. Here those steps
run once for the batch: one gather builds every frame's cost matrix, one gather decodes every
assignment, and the groups the relaxation left out are counted for all frames together. Only
the assignment itself is solved frame by frame.

The rounds that re-balance a hand's halves (`MatchingRoute._relaxation_simple`) run here too,
row by row on the same numbers. A frame whose root assignment is a valid state is solved:
that state is optimal, since the relaxation's optimum bounds every valid state's score. It is
also the state `MatchingRoute.solve` returns for that frame alone, because the cost matrices
are built value for value as it builds them. A frame whose root breaks a constraint gets one
more level (`RootBatch._expand`), and what that does not prove is returned unsolved, for the
caller's next exact route (the branch and bound, the circuit, the solver).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from fss_sat.samplers.base import distinct_weights
from fss_sat.samplers.matching import NEG, MatchingRoute
from fss_sat.samplers.matching_hands import HAND_ROUNDS, HAND_STEP

#: a frame whose root breaks a check with more children than this is left to the next route
EXPAND_MAX_CHILDREN = 64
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
        F = route.F
        true0 = [f for f, v in route.fixed.items() if v]  # in `MatchingRoute.solve`'s order
        self._true_set = frozenset(true0)
        self._false_set = frozenset(f for f, v in route.fixed.items() if not v)
        self.false0 = np.array(sorted(f for f, v in route.fixed.items() if not v), dtype=np.int64)
        self.true0 = np.array(sorted(true0), dtype=np.int64)
        self.simple = route._simple
        if not self.simple:
            return
        self.n = n = route._n
        self.hands = bool(route._hands)
        # per hand: its row (and column: the same index), and which member each column / row
        # stands for (-1: none)
        self.hand_maps: list[tuple[int, np.ndarray, np.ndarray]] = []
        base = route.nL + route.nR
        for h, (pairs, _, _) in enumerate(route._hands):
            by_col = np.full(n, -1, dtype=np.int64)
            by_row = np.full(n, -1, dtype=np.int64)
            for f, i, j in pairs:
                by_col[j] = f
                by_row[i] = f
            self.hand_maps.append((base + h, by_col, by_row))
        self._splits = self._group_splits()  # `solve` only reads it, from any thread
        # the forced-true features rewrite cells exactly as `_relaxation_simple` does, in its
        # order (a frozenset's iteration order): their rows and columns to -inf, their cell kept
        src = route._src.reshape(n, n).copy()
        touched = np.zeros((n, n), dtype=bool)
        for f in self._true_set:
            for i, j, source in route._force[f]:
                src[i, :] = F
                src[:, j] = F
                touched[i, :] = True
                touched[:, j] = True
                src[i, j] = source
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

        # per feature, the (up to two) cells that force it true and their kept values' sources
        self.force = np.full((F, 2, 3), -1, dtype=np.int64)
        for f in range(F):
            for k, cell in enumerate(route._force[f]):
                self.force[f, k] = cell

    # ------------------------------------------------------------------ relaxations
    def _weights(self, W: np.ndarray) -> np.ndarray:
        """`[w, -inf, 0]` per frame, then with hands two halves of w (set per round by
        `_relax`), the fixed-false features at -inf (`_relaxation_simple`'s `wv`)."""
        N, F = W.shape
        wv = np.empty((N, 3 * F + 2 if self.hands else F + 2))
        wv[:, :F] = W
        wv[:, F] = NEG
        wv[:, F + 1] = 0.0
        if self.false0.size:
            wv[:, self.false0] = NEG
        return wv

    def _assign(self, wv: np.ndarray, forced: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(costs `N x n*n` after forcing, chosen cells `N x n`, feasible `N`) of each row."""
        N, n = wv.shape[0], self.n
        flat = np.take(wv, self.src, axis=1)
        if self.amo.size:
            flat[:, self.amo] = np.maximum(flat[:, self.amo], 0.0)
        C = flat.reshape(N, n, n)
        if forced is not None and forced[0].size:
            for k in range(2):  # a feature's first cell, then its second (a hand member's halves)
                cell = self.force[forced[1], k]
                has = cell[:, 0] >= 0  # a free feature has no cell
                rows, cell = forced[0][has], cell[has]
                keep = wv[rows, cell[:, 2]]
                C[rows, cell[:, 0], :] = NEG
                C[rows, :, cell[:, 1]] = NEG
                C[rows, cell[:, 0], cell[:, 1]] = keep
        cols = np.zeros((N, n), dtype=np.int64)
        feasible = np.ones(N, dtype=bool)
        lsa = linear_sum_assignment
        for r, cost in enumerate(C):
            try:
                cols[r] = lsa(cost, maximize=True)[1]  # square: the rows come back as arange(n)
            except ValueError:  # no assignment with the forced features
                feasible[r] = False
        cells = cols + np.arange(n) * n
        feasible &= np.isfinite(np.take_along_axis(flat, cells, axis=1)).all(axis=1)
        return flat, cells, feasible

    def _relax(self, wv: np.ndarray, forced: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(bits `N x F`, feasible `N`, bound `N`) of the assignment relaxation of every row of
        `wv` (`_weights`; forced-false features already at -inf), the fixed features forced,
        and with `forced = (rows, features)` those features forced true (their rows and columns
        to -inf, their cells kept, after the at-most-one floor). With hands, the rounds of
        `MatchingRoute._relaxation_simple`, row by row the same numbers."""
        N = wv.shape[0]
        F = self.route.F
        route = self.route
        lam = np.zeros((N, F)) if self.hands else None
        active = np.arange(N)
        flat = np.empty((N, self.n * self.n))
        cells = np.zeros((N, self.n), dtype=np.int64)
        feasible = np.ones(N, dtype=bool)
        for rnd in range(HAND_ROUNDS + 1):
            if self.hands:
                half = wv[active, :F] / 2
                wv[active, F + 2 : 2 * F + 2] = half + lam[active]
                wv[active, 2 * F + 2 :] = half - lam[active]
            sub = None
            if forced is not None and forced[0].size:
                pos = np.full(N, -1, dtype=np.int64)
                pos[active] = np.arange(active.size)
                keep = pos[forced[0]] >= 0
                sub = (pos[forced[0][keep]], forced[1][keep])
            f_a, c_a, ok_a = self._assign(wv[active], sub)
            flat[active], cells[active], feasible[active] = f_a, c_a, ok_a
            if not self.hands or rnd == HAND_ROUNDS:
                break
            moved = np.zeros(active.size, dtype=bool)
            cols = c_a - np.arange(self.n) * self.n
            for hand, by_col, by_row in self.hand_maps:
                m_col = by_col[cols[:, hand]]  # the member whose column-side half the hand row took
                m_row = by_row[np.argmax(cols == hand, axis=1)]  # the one whose row-side half took the hand column
                off = (m_col != m_row) & ok_a
                if not off.any():
                    continue
                moved |= off
                r, q = np.flatnonzero(off & (m_row >= 0)), np.flatnonzero(off & (m_col >= 0))
                lam[active[r], m_row[r]] -= HAND_STEP * np.abs(wv[active[r], m_row[r]])
                lam[active[q], m_col[q]] += HAND_STEP * np.abs(wv[active[q], m_col[q]])
            if not moved.any():
                break
            active = active[moved]
        value = np.take_along_axis(flat, cells, axis=1)
        bits = np.zeros((N, wv.shape[1]), dtype=bool)
        np.put_along_axis(bits, self.src[cells], True, axis=1)
        if self.hands:
            bits[:, :F] |= bits[:, F + 2 : 2 * F + 2] | bits[:, 2 * F + 2 :]
        if self.f_amo.size:  # an at-most-one group's half-edge at weight <= 0 is "none"
            bits[:, self.f_amo] &= wv[:, self.f_amo] > 0
        if route._free.size:
            bits[:, route._free] = wv[:, route._free] > 0
        if self.true0.size:
            bits[:, self.true0] = True
        if forced is not None and forced[0].size:
            bits[forced[0], forced[1]] = True
        bits = bits[:, :F]
        outside = np.where(bits & route._outside, wv[:, :F], 0.0).sum(axis=1)
        bound = np.where(feasible, np.where(np.isfinite(value), value, 0.0).sum(axis=1) + outside, -np.inf)
        return bits, feasible, bound

    def _bad_groups(self, bits: np.ndarray) -> np.ndarray:
        """`N x G`: the groups left out of the relaxation that each row breaks."""
        route = self.route
        if not len(route._groups):
            return np.zeros((bits.shape[0], 0), dtype=bool)
        ext = np.concatenate([bits, np.zeros((bits.shape[0], 1), dtype=bool)], axis=1)
        count = ext[:, route._G].sum(axis=2)
        return (count >= 2) | (route._eo & (count == 0))

    def valid(self, bits: np.ndarray) -> np.ndarray:
        """Per row, whether the state meets every check outside the relaxation."""
        ok = ~self._bad_groups(bits).any(axis=1)
        for members in self.nands:
            ok &= ~bits[:, members].all(axis=1)
        for members, to_cell, m in self.relations:
            ok &= ~_has_cycle(bits[:, members].astype(np.float32) @ to_cell, m)
        if self.per_frame:  # a relation too large for the batched test
            for r in np.flatnonzero(ok):
                if self.route._violation(bits[r]) is not None:
                    ok[r] = False
        return ok

    # ------------------------------------------------------------------ solving
    def solve(self, W: np.ndarray, expand: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """(states `N x F`, solved `N`): a solved frame's state is optimal; the others' rows are
        left false. `W`: per-frame weights, log-odds or MaxSAT's integer weights. With
        `expand`, a frame whose root breaks a check gets one more level (`_expand`)."""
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
        wv = self._weights(W)
        if N == 1:  # one frame: the per-frame relaxation is cheaper than the batched one, and the same
            node = route._relaxation(W[0], self._true_set, self._false_set)
            feasible = np.array([node is not None])
            bits = np.zeros((1, F), dtype=bool) if node is None else node[1][None, :]
            ok = feasible & (route._violation(bits[0]) is None)
        else:
            bits, feasible, _ = self._relax(wv)
            ok = feasible & self.valid(bits)
        out[ok] = bits[ok]
        solved[:] = ok
        # a frame of repeated weights (ties likely) goes on to the branch and bound, as it would
        # alone: the level below may break a tie between optimal states differently
        todo = np.flatnonzero(feasible & ~ok & distinct_weights(W))
        if expand and todo.size:
            states, done = self._expand(W[todo], wv[todo], bits[todo])
            out[todo[done]] = states[done]
            solved[todo[done]] = True
        return out, solved

    def _group_splits(self) -> list[tuple[int, np.ndarray, np.ndarray] | None]:
        """Per left-out group: (children, (child, feature) pairs forced true, pairs forced
        false) of its split by members, the children that hold no valid state (against the
        fixed features) left out; None past `EXPAND_MAX_CHILDREN` children."""
        out: list[tuple[int, np.ndarray, np.ndarray] | None] = []
        for g in self.route._groups:
            members = g.members
            split = [((m,), tuple(x for x in members if x != m)) for m in members]
            if g.kind == "amo":
                split.append(((), members))
            split = [(t, f) for t, f in split if not (self._false_set.intersection(t) or self._true_set.intersection(f))]
            if not split or len(split) > EXPAND_MAX_CHILDREN:
                out.append(None)
                continue
            t_pairs = np.array([(j, x) for j, (t, _) in enumerate(split) for x in t], dtype=np.int64).reshape(-1, 2)
            f_pairs = np.array([(j, x) for j, (_, f) in enumerate(split) for x in f], dtype=np.int64).reshape(-1, 2)
            out.append((len(split), t_pairs, f_pairs))
        return out

    def _expand(self, W: np.ndarray, wv: np.ndarray, roots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One level below each frame's root: its children, solved together.

        A broken group is split by its members, every valid state in exactly one child: an
        exactly-one group into "m true, the other members false" for each member m (an
        at-most-one group also into "no member true"), so no child can break it again; a cycle
        or a nand into `MatchingRoute._violation`'s children. The frame is solved when its
        best child (largest bound, the first on ties) is a valid state: its score then meets
        every child's bound, so every valid state's score.
        """
        route = self.route
        N, F = W.shape
        bad = self._bad_groups(roots)
        splits = self._splits
        frames: list[np.ndarray] = []  # per frame: its children's frame index
        trues: list[np.ndarray] = []  # (child, feature) forced true
        falses: list[np.ndarray] = []  # (child, feature) forced false
        base = 0
        fixed_t, fixed_f = self._true_set, self._false_set
        for r in range(N):
            if bad.shape[1] and bad[r].any():
                split = splits[int(np.argmax(bad[r]))]
                if split is None:
                    continue
                k, t_pairs, f_pairs = split
            else:
                children = route._violation(roots[r])
                if children is None:  # pragma: no cover - the root broke a check
                    continue
                kept = [(t, f) for t, f in children if not (fixed_f & t or fixed_t & f or t & f)]
                if not kept or len(kept) > EXPAND_MAX_CHILDREN:
                    continue
                k = len(kept)
                t_pairs = np.array([(j, x) for j, (t, _) in enumerate(kept) for x in sorted(t)], dtype=np.int64).reshape(-1, 2)
                f_pairs = np.array([(j, x) for j, (_, f) in enumerate(kept) for x in sorted(f)], dtype=np.int64).reshape(-1, 2)
            frames.append(np.full(k, r, dtype=np.int64))
            trues.append(t_pairs + [base, 0])
            falses.append(f_pairs + [base, 0])
            base += k
        out = np.zeros((N, F), dtype=bool)
        solved = np.zeros(N, dtype=bool)
        if not frames:
            return out, solved
        frame = np.concatenate(frames)
        K = frame.size
        wk = wv[frame]
        fp = np.concatenate(falses)
        wk[fp[:, 0], fp[:, 1]] = NEG
        tp = np.concatenate(trues)
        bits, feasible, bound = self._relax(wk, (tp[:, 0], tp[:, 1]))
        # each frame's best child: the largest bound, the first of equal ones
        starts = np.flatnonzero(np.r_[True, frame[1:] != frame[:-1]])
        best_bound = np.maximum.reduceat(bound, starts)
        is_best = feasible & (bound == np.repeat(best_bound, np.diff(np.r_[starts, K])))
        pick = np.minimum.reduceat(np.where(is_best, np.arange(K), K), starts)  # the first best child
        has = pick < K
        pick, rows = pick[has], frame[starts][has]
        ok = self.valid(bits[pick])
        out[rows[ok]] = bits[pick[ok]]
        solved[rows[ok]] = True
        return out, solved
