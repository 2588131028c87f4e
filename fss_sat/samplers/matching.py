"""An exact MAP route by branch and bound over an assignment relaxation.

Many domains' constraints are mostly exactly-one and at-most-one groups in which each feature
sits in at most two groups (blocksworld: what block x stands on, what stands on block y, with
`on(x, y)` in one group of each kind). Keeping such groups, two-coloured so that every kept
pair meets across the colours, the MAP over them alone is an assignment problem: left groups
against right groups, a feature in two kept groups the edge between them, a feature in one
kept group an edge to that group's filler, fillers pairing up at no cost. scipy's
`linear_sum_assignment` solves it exactly in microseconds. Its optimum bounds the true MAP,
since every valid state is an assignment.

A left-out group of pair features (blocksworld's hand) gets one more row and column of the
assignment: `fss_sat.samplers.matching_hands`.

The solution is checked against every constraint (the groups left out, fixed atoms,
acyclicity, nand). If it breaks one, the node is split so that every valid state stays in
exactly one child: a cycle `e1..ek` into "e1 false", "e1 true, e2 false", and so on; a group
with two members `a`, `b` true into "a false" and "a true, b false"; an exactly-one group with
none true into "m1 true", "m1 false, m2 true", and so on. Nodes are expanded best bound first,
so the first node whose solution is valid holds an optimum. Past `max_nodes` the route gives
up and returns None, and the caller asks the solver. Nothing is assumed: the answer is
returned only with its proof (a valid state whose score meets the best open bound).

`MatchingRoute.build` returns None when a constraint kind is outside these, or when no group
can be kept.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment  # this module loads with a fitted sampler's tier only

from fss_sat.constraints.base import Constraint, edge_of
from fss_sat.samplers.matching_hands import HAND_ROUNDS, Hand, hand_groups, hand_step, with_hands

NEG = -np.inf
SUPPORTED = ("fixed_false", "fixed_true", "mutex", "at_most_one", "exactly_one", "nand", "acyclic")


@dataclass(frozen=True)
class _Check:
    kind: str  # "eo", "amo", "nand" or "acyclic"
    members: tuple[int, ...]  # features (for acyclic: the edge features, `names` their atoms)
    names: tuple[str, ...] = ()


class MatchingRoute:
    """See the module docstring. Built once per fitted sampler; `solve` is thread-safe."""

    def __init__(self, n_features: int, left: list[tuple[tuple[int, ...], bool]],
                 right: list[tuple[tuple[int, ...], bool]], fixed: dict[int, bool], checks: list[_Check]) -> None:
        self.F = n_features
        self.left, self.right = left, right
        self.fixed = fixed
        self.checks = checks
        nL, nR = len(left), len(right)
        self.nL, self.nR = nL, nR
        where: dict[int, list[tuple[str, int]]] = {}
        for side, groups in (("L", left), ("R", right)):
            for g, (members, _) in enumerate(groups):
                for f in members:
                    where.setdefault(f, []).append((side, g))
        self.pair: dict[tuple[int, int], list[int]] = {}  # (left, right) -> features joining them
        self.half_l: list[list[int]] = [[] for _ in range(nL)]
        self.half_r: list[list[int]] = [[] for _ in range(nR)]
        self.free: list[int] = []
        self.place: dict[int, tuple] = {}
        for f in range(n_features):
            spots = where.get(f, [])
            if len(spots) == 2:
                i = next(g for s, g in spots if s == "L")
                j = next(g for s, g in spots if s == "R")
                self.pair.setdefault((i, j), []).append(f)
                self.place[f] = ("pair", i, j)
            elif len(spots) == 1:
                side, g = spots[0]
                (self.half_l if side == "L" else self.half_r)[g].append(f)
                self.place[f] = (side, g)
            else:
                self.free.append(f)
                self.place[f] = ("free",)

    # ------------------------------------------------------------------ building
    @classmethod
    def build(cls, n_features: int, index: dict[str, int], constraints: Sequence[Constraint]) -> MatchingRoute | None:
        """The route for these constraints, or None (see the module docstring)."""
        if any(c.kind not in SUPPORTED for c in constraints):
            return None
        fixed: dict[int, bool] = {}
        groups: list[tuple[tuple[int, ...], bool]] = []
        checks: list[_Check] = []
        for c in constraints:
            ids = tuple(index[a] for a in c.atoms)
            if c.kind in ("fixed_false", "fixed_true"):
                for f in ids:
                    fixed[f] = c.kind == "fixed_true"
            elif c.kind in ("mutex", "at_most_one", "exactly_one"):
                groups.append((tuple(sorted(set(ids))), c.kind == "exactly_one"))
            elif c.kind == "nand":
                checks.append(_Check("nand", ids))
            else:  # acyclic: the relation's edges
                checks.append(_Check("acyclic", ids, tuple(c.atoms)))
        # keep groups largest first while every feature sits in at most two kept groups and the
        # kept groups can be two-coloured so that a shared feature joins different colours
        order = sorted(range(len(groups)), key=lambda k: (-len(groups[k][0]), groups[k][0], not groups[k][1]))
        count: dict[int, list[int]] = {}
        colour: dict[int, int] = {}
        kept: list[int] = []
        for k in order:
            members, exact = groups[k]
            others = {g for f in members for g in count.get(f, ())}
            if any(len(count.get(f, ())) >= 2 for f in members):
                checks.append(_Check("eo" if exact else "amo", members))
                continue
            need = {1 - colour[g] for g in others}
            if len(need) > 1 or any(members == groups[g][0] for g in others):
                checks.append(_Check("eo" if exact else "amo", members))
                continue
            colour[k] = need.pop() if need else 0
            kept.append(k)
            for f in members:
                count.setdefault(f, []).append(k)
        if not kept:
            return None
        dead = {f for f, v in fixed.items() if not v}  # never true: out of the groups (and their cells)
        groups = [(tuple(f for f in m if f not in dead), e) for m, e in groups]
        checks = [_Check(c.kind, tuple(f for f in c.members if f not in dead), c.names) if c.kind in ("eo", "amo")
                  else c for c in checks]
        left = [groups[k] for k in kept if colour[k] == 0]
        right = [groups[k] for k in kept if colour[k] == 1]
        route = cls(n_features, left, right, fixed, checks)
        route._prepare()  # every index array now: `solve` only reads them, from any thread
        return route

    # ------------------------------------------------------------------ one node
    def _prepare(self) -> None:
        """Index arrays for the vectorised relaxation and checks (built on first use)."""
        if getattr(self, "_ready", False):
            return
        nL, nR = self.nL, self.nR
        cells = sorted(self.pair.items())
        self._pr = np.array([i for (i, _), fs in cells for _ in fs], dtype=np.int64)
        self._pc = np.array([j for (_, j), fs in cells for _ in fs], dtype=np.int64)
        self._pf = np.array([f for _, fs in cells for f in fs], dtype=np.int64)
        self._unique = len(cells) == len(self._pf)
        self._cell_feature = np.full((nL + nR, nL + nR), -1, dtype=np.int64)
        if self._unique:
            self._cell_feature[self._pr, self._pc] = self._pf
        halves = []
        for side, lists, groups in (("L", self.half_l, self.left), ("R", self.half_r, self.right)):
            width = max((len(x) for x in lists), default=0)
            H = np.full((len(lists), max(1, width)), self.F, dtype=np.int64)  # F: a padding feature at -inf
            for g, feats in enumerate(lists):
                H[g, : len(feats)] = feats
            exact = np.array([e for _, e in groups], dtype=bool)
            g_idx = np.arange(len(lists))
            rows, cols = (g_idx, nR + g_idx) if side == "L" else (nL + g_idx, g_idx)
            halves.append((H, exact, rows, cols))
        self._halves = halves
        self._free = np.array(self.free, dtype=np.int64)
        groups = [c for c in self.checks if c.kind in ("eo", "amo")]
        width = max((len(c.members) for c in groups), default=1)
        G = np.full((len(groups), width), self.F, dtype=np.int64)
        for k, c in enumerate(groups):
            G[k, : len(c.members)] = c.members
        self._groups = groups
        self._G = G
        self._eo = np.array([c.kind == "eo" for c in groups], dtype=bool)
        self._other = [c for c in self.checks if c.kind not in ("eo", "amo")]
        self._ends: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}  # acyclic: members, tails, heads
        for k, c in enumerate(self._other):
            if c.kind == "acyclic":
                pairs = [edge_of(a) for a in c.names]
                nodes = {v: i for i, v in enumerate(sorted({x for p in pairs for x in p}))}
                self._ends[k] = (np.array(c.members, dtype=np.int64), np.array([nodes[u] for u, _ in pairs]),
                                 np.array([nodes[v] for _, v in pairs]))
        # the common case, one feature per cell (every half-edge list of length <= 1): the cost
        # matrix is one gather from [w, -inf, 0] (`_src`), at-most-one half cells floored at 0
        n = nL + nR
        self._simple = self._unique and all(len(x) <= 1 for x in (*self.half_l, *self.half_r))
        if self._simple:
            src = np.full((n, n), self.F, dtype=np.int64)  # -inf
            src[nL:, nR:] = self.F + 1  # fillers pair up at 0
            src[self._pr, self._pc] = self._pf
            amo: list[int] = []
            for side, lists, groups in (("L", self.half_l, self.left), ("R", self.half_r, self.right)):
                for g, feats in enumerate(lists):
                    r, c = (g, nR + g) if side == "L" else (nL + g, g)
                    exact = groups[g][1]
                    src[r, c] = feats[0] if feats else (self.F if exact else self.F + 1)
                    if feats and not exact:
                        amo.append(r * n + c)
            fixed_true = {f for f, v in self.fixed.items() if v}
            self._hands: list[Hand] = hand_groups(self._groups, self.place, fixed_true, nL + nR)
            if self._hands:
                src, amo, in_hands = with_hands(src, amo, self._hands, self.F)
                self._free = np.array([f for f in self.free if f not in in_hands], dtype=np.int64)
            self._n = src.shape[0]
            self._src = src.ravel()
            self._amo_cells = np.array(amo, dtype=np.int64)
            self._force = self._force_cells()
            outside = np.ones(self.F, dtype=bool)  # features with no cell: free, decoded alone
            outside[self._src[self._src < self.F]] = False
            outside[(self._src[self._src >= self.F + 2] - self.F - 2) % self.F] = False
            self._outside = outside
        self._ready = True

    def _force_cells(self) -> dict[int, list[tuple[int, int, int]]]:
        """Per feature, the cells that force it true, each with the source of its kept value."""
        nL, nR, F = self.nL, self.nR, self.F
        force: dict[int, list[tuple[int, int, int]]] = {}
        for f in range(F):
            p = self.place[f]
            if p[0] == "pair":
                force[f] = [(p[1], p[2], f)]
            elif p[0] == "L":
                force[f] = [(p[1], nR + p[1], f)]
            elif p[0] == "R":
                force[f] = [(nL + p[1], p[1], f)]
            else:
                force[f] = []
        n = nL + nR
        for h, (pairs, free, _) in enumerate(self._hands):
            for f, i, j in pairs:
                force[f] = [(i, n + h, F + 2 + f), (n + h, j, 2 * F + 2 + f)]
            if free is not None:
                force[free] = [(n + h, n + h, free)]
        return force

    def _relaxation(self, w: np.ndarray, true: frozenset[int], false: frozenset[int]):
        """(bound, bits) of the assignment relaxation with these features forced, or None."""
        self._prepare()
        if self._simple:
            return self._relaxation_simple(w, true, false)
        nL, nR = self.nL, self.nR
        n = nL + nR
        wv = np.empty(self.F + 1)
        wv[: self.F] = w
        wv[self.F] = NEG
        if false:
            wv[list(false)] = NEG
        C = np.full((n, n), NEG)
        C[nL:, nR:] = 0.0  # fillers pair up
        if self._unique:
            C[self._pr, self._pc] = wv[self._pf]
        else:
            np.maximum.at(C, (self._pr, self._pc), wv[self._pf])
        best_half = []
        for H, exact, rows, cols in self._halves:
            vals = wv[H]
            k = np.argmax(vals, axis=1)  # the first of equal values: the lowest feature index
            best = H[np.arange(H.shape[0]), k]
            v = vals[np.arange(H.shape[0]), k]
            take = exact | (v > 0)  # an at-most-one group takes its best half-edge only when it pays
            C[rows, cols] = np.where(take, v, 0.0)
            best_half.append(np.where(take, best, -1))
        for f in true:
            p = self.place[f]
            if p[0] == "pair":
                i, j = p[1], p[2]
                C[i, :] = NEG
                C[:, j] = NEG
                C[i, j] = wv[f]
            elif p[0] == "L":
                g = p[1]
                C[g, :] = NEG
                C[g, nR + g] = wv[f]
                best_half[0][g] = f
            elif p[0] == "R":
                g = p[1]
                C[:, g] = NEG
                C[nL + g, g] = wv[f]
                best_half[1][g] = f
        try:
            rows, cols = linear_sum_assignment(C, maximize=True)
        except ValueError:  # no assignment with these features forced
            return None
        if not np.isfinite(C[rows, cols]).all():
            return None
        bits = np.zeros(self.F + 1, dtype=bool)
        pair = (rows < nL) & (cols < nR)
        if self._unique:
            bits[self._cell_feature[rows[pair], cols[pair]]] = True
        else:
            for r, c in zip(rows[pair].tolist(), cols[pair].tolist()):
                feats = [f for f in self.pair[r, c] if wv[f] > NEG]
                forced = [f for f in feats if f in true]
                bits[forced[0] if forced else max(feats, key=lambda f: (wv[f], -f))] = True
        lh = (rows < nL) & (cols == nR + rows)
        fl = best_half[0][rows[lh]]
        bits[fl[fl >= 0]] = True
        rh = (rows >= nL) & (cols == rows - nL)
        fr = best_half[1][rows[rh] - nL]
        bits[fr[fr >= 0]] = True
        if self._free.size:
            bits[self._free] = wv[self._free] > 0
        bits = bits[: self.F]
        if true:
            bits[list(true)] = True
        return float(w[bits].sum()), bits

    def _relaxation_simple(self, w: np.ndarray, true: frozenset[int], false: frozenset[int]):
        """`_relaxation` when every cell holds one feature: one gather builds the costs and one
        decodes the assignment. The bound is the assignment's value plus the free features'.

        With hands, a member's two halves start at half its weight each; while a hand's halves
        name different members (up to `HAND_ROUNDS` more times) the row-side half of the one
        and the column-side half of the other give up weight to their partners (`hand_step`)
        and the assignment is solved again. Every split is a bound, so any round's is."""
        F = self.F
        n = self._n
        hands = bool(self._hands)
        wv = np.empty(3 * F + 2 if hands else F + 2)
        wv[:F] = w
        wv[F], wv[F + 1] = NEG, 0.0
        if false:
            wv[list(false)] = NEG
        lam = np.zeros(F) if hands else None
        for rnd in range(HAND_ROUNDS + 1):
            if hands:
                half = wv[:F] / 2
                wv[F + 2 : 2 * F + 2] = half + lam
                wv[2 * F + 2 :] = half - lam
            flat = wv[self._src]
            if self._amo_cells.size:
                flat[self._amo_cells] = np.maximum(flat[self._amo_cells], 0.0)
            C = flat.reshape(n, n)
            for f in true:
                for i, j, source in self._force[f]:
                    keep = wv[source]
                    C[i, :] = NEG
                    C[:, j] = NEG
                    C[i, j] = keep
            try:
                rows, cols = linear_sum_assignment(C, maximize=True)
            except ValueError:  # no assignment with these features forced
                return None
            cells = rows * n + cols
            if not np.isfinite(flat[cells]).all():
                return None
            if not hands or rnd == HAND_ROUNDS or not hand_step(self._src[cells], F, w, lam):
                break
        bits = np.zeros(wv.shape[0], dtype=bool)
        bits[self._src[cells]] = True
        if hands:
            bits[:F] |= bits[F + 2 : 2 * F + 2] | bits[2 * F + 2 :]
        if self._amo_cells.size:  # an at-most-one group's half-edge at weight <= 0 is "none"
            f_amo = self._src[self._amo_cells]
            bits[f_amo] &= wv[f_amo] > 0
        bits = bits[:F]
        if self._free.size:
            bits[self._free] = wv[self._free] > 0
        if true:
            bits[list(true)] = True
        if not hands:
            return float(w[bits].sum()), bits
        return float(flat[cells].sum() + w[bits & self._outside].sum()), bits

    def _violation(self, bits: np.ndarray) -> list[tuple[frozenset[int], frozenset[int]]] | None:
        """None when `bits` satisfies every check, else the children's (extra true, extra false)."""
        if len(self._groups):
            on = np.concatenate([bits, [False]])[self._G]
            count = on.sum(axis=1)
            bad = np.flatnonzero((count >= 2) | (self._eo & (count == 0)))
            if bad.size:
                ch = self._groups[int(bad[0])]
                members = [f for f in ch.members if bits[f]]
                if len(members) >= 2:
                    a, b = members[0], members[1]
                    return [(frozenset(), frozenset([a])), (frozenset([a]), frozenset([b]))]
                return [(frozenset([m]), frozenset(ch.members[:k])) for k, m in enumerate(ch.members)]
        for k, ch in enumerate(self._other):
            if ch.kind == "acyclic":
                members, tails, heads = self._ends[k]
                on = np.flatnonzero(bits[members])
                cycle = _cycle(tails[on].tolist(), heads[on].tolist())
                if cycle is None:
                    continue
                return _split_all_true([int(members[on[e]]) for e in cycle])
            if all(bits[f] for f in ch.members):  # nand
                return _split_all_true(list(ch.members))
        return None

    # ------------------------------------------------------------------ search
    def solve(self, w: np.ndarray, max_nodes: int = 64) -> np.ndarray | None:
        """An optimal valid state for weights `w` (log-odds, or MaxSAT's integer weights), or
        None past `max_nodes` relaxations or when no state is valid."""
        w = np.asarray(w, dtype=np.float64)
        true0 = frozenset(f for f, v in self.fixed.items() if v)
        false0 = frozenset(f for f, v in self.fixed.items() if not v)
        root = self._relaxation(w, true0, false0)
        if root is None:
            return None
        heap = [(-root[0], 0, true0, false0, root[1])]
        solved, tick = 1, 1
        while heap:
            _, _, true, false, bits = heapq.heappop(heap)
            children = self._violation(bits)
            if children is None:
                return bits
            for extra_true, extra_false in children:
                t, f = true | extra_true, false | extra_false
                if t & f:
                    continue
                if solved >= max_nodes:
                    return None
                node = self._relaxation(w, t, f)
                solved += 1
                if node is not None:
                    heapq.heappush(heap, (-node[0], tick, t, f, node[1]))
                    tick += 1
        return None


def _split_all_true(features: list[int]) -> list[tuple[frozenset[int], frozenset[int]]]:
    """Children for "not all of `features` true": the k-th sets the first k true and the next false."""
    return [(frozenset(features[:k]), frozenset([features[k]])) for k in range(len(features))]


def _cycle(tails: list[int], heads: list[int]) -> list[int] | None:
    """The positions of the edges of a directed cycle among edges `tails[k] -> heads[k]`, or None
    (iterative DFS, nodes and edges in the given order: deterministic). `constraints.base.find_cycle`
    does the same on atom names; this one runs at every branch-and-bound node, on ints."""
    out: dict[int, list[int]] = {}
    for k, u in enumerate(tails):
        out.setdefault(u, []).append(k)
    colour: dict[int, int] = {}
    for start in out:
        if colour.get(start):
            continue
        colour[start] = 1
        path: list[int] = []  # edge positions from `start`
        stack = [(start, iter(out[start]))]
        while stack:
            node, it = stack[-1]
            e = next(it, None)
            if e is None:
                colour[node] = 2
                stack.pop()
                if path:
                    path.pop()
                continue
            v = heads[e]
            c = colour.get(v, 0)
            if c == 1:  # back to a node on the path: the cycle is the path from v on, then e
                starts = [tails[p] for p in path]
                return path[starts.index(v):] + [e] if v in starts else [e]
            if c == 0:
                colour[v] = 1
                path.append(e)
                stack.append((v, iter(out.get(v, ()))))
        # every edge out of `start` explored
    return None
