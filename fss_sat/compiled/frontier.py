"""The frontier state machine behind `compile_encoding`: CNF clauses to per-level transitions.

Compiling from the CNF of an `Encoding` goes top-down by frontier states: one bit per clause or
group that straddles the current level, deduplicated per level (the driver and the bottom-up
reduction are in `fss_sat.compiled.compile`). Auxiliary variables never enter the diagram: a
clause group that uses them is compiled from its constraint's meaning, which is the existential
projection of its clauses onto the features (`exists aux. seqcounter(x) == at-most-one(x)`,
`exists t. closure(e) == acyclic(e)`), tracked natively (a seen-bit; a reachability matrix over
the relation's nodes). Any other auxiliary-bearing group raises `SolverError`. States are
normalised after each level (reachability kept only between nodes that unblocked future edges
can still enter / leave), which keeps the diagram built top-down within 3% of the reduced one
on blocksworld.
"""

from __future__ import annotations

import heapq
from typing import TYPE_CHECKING

import numpy as np

from fss_sat.compiled.order import _feature_levels
from fss_sat.errors import SolverError

if TYPE_CHECKING:  # pragma: no cover
    from fss_sat.constraints.base import Constraint
    from fss_sat.encode import Encoding


def _interval_bits(intervals: list[tuple[int, int]]) -> tuple[np.ndarray, int]:
    """Greedy interval colouring: a bit position per item, reused only after strict disjointness."""
    pos = np.empty(len(intervals), dtype=np.int64)
    free: list[int] = []  # heap of free bit positions
    live: list[tuple[int, int]] = []  # heap of (end, bit) of items still active
    n_bits = 0
    for k in sorted(range(len(intervals)), key=lambda j: (intervals[j][0], intervals[j][1], j)):
        start, end = intervals[k]
        while live and live[0][0] < start:
            heapq.heappush(free, heapq.heappop(live)[1])
        if free:
            b = heapq.heappop(free)
        else:
            b = n_bits
            n_bits += 1
        pos[k] = b
        heapq.heappush(live, (end, b))
    return pos, n_bits


class _Frontier:
    """Per-level transition masks of the frontier compiler over packed uint64 state words.

    A state is: one bit per live clause (satisfied yet?) and per live cardinality group (an
    atom true yet?), reusing bit positions across disjoint live ranges; then, per acyclic
    relation, one reachability word per node (`R[x]` bit y: x reaches y). After each level the
    state is normalised so that equal residual functions tend to get equal states: `R[x][y]`
    is kept only if x can still be entered and y still be left by an edge that is not already
    blocked (by a set at-most-one bit or an unsatisfied binary clause).
    """

    def __init__(self, enc: Encoding, order: np.ndarray, native: bool = True) -> None:
        task = enc.task
        F = task.n_features
        level = _feature_levels(order, F)
        self.F = F
        idx = task.index
        cards: list[Constraint] = []
        acyc: list[Constraint] = []
        raw: list[tuple[int, ...]] = []
        done: set[int] = set()
        for g in enc.groups:
            c = enc.constraints[g.constraint]
            cls = enc.clauses[g.start : g.end]
            has_aux = any(abs(l) > F for cl in cls for l in cl)
            if has_aux and c.kind not in ("at_most_one", "exactly_one", "acyclic"):
                raise SolverError(f"{task.name}: cannot project the auxiliary variables of rule '{g.rule}' ({c.kind})")
            if has_aux or (native and c.kind in ("at_most_one", "exactly_one")):
                if g.constraint not in done:
                    done.add(g.constraint)
                    (acyc if c.kind == "acyclic" else cards).append(c)
                continue
            raw.extend(cls)
        # groups as sets of levels; binary negative clauses inside one group are implied by it
        card_lv = [sorted({int(level[idx[a]]) for a in c.atoms}) for c in cards]
        pair_in_group: set[tuple[int, int]] = set()
        for lv in card_lv:
            if len(lv) <= 64:
                pair_in_group.update((a, b) for ai, a in enumerate(lv) for b in lv[ai + 1 :])
        clause_lits: list[list[tuple[int, int]]] = []
        seen: set[tuple[tuple[int, int], ...]] = set()
        for cl in raw:
            lits: dict[int, int] = {}
            taut = False
            for l in cl:
                s = 1 if l > 0 else 0
                lv = int(level[abs(l) - 1])
                if lits.get(lv, s) != s:
                    taut = True
                lits[lv] = s
            key = tuple(sorted(lits.items()))
            if taut or key in seen:
                continue
            seen.add(key)
            if len(key) == 2 and key[0][1] == 0 and key[1][1] == 0 and (key[0][0], key[1][0]) in pair_in_group:
                continue
            clause_lits.append(list(key))
        intervals = [(cl[0][0], cl[-1][0]) for cl in clause_lits] + [(lv[0], lv[-1]) for lv in card_lv]
        pos, n_bits = _interval_bits(intervals)
        W = (n_bits + 63) // 64
        self.n_bit_words = W
        Wm = max(W, 1)
        self.sat = np.zeros((F, 2, Wm), dtype=np.uint64)  # clause bits set by value v at level i
        self.need = np.zeros((F, Wm), dtype=np.uint64)  # bits that must be set after level i
        self.clear = np.zeros((F, Wm), dtype=np.uint64)  # bits freed after level i
        self.grp = np.zeros((F, Wm), dtype=np.uint64)  # cardinality bits hit by value 1 at level i
        one = np.uint64(1)

        def bit(b: int) -> np.ndarray:
            m = np.zeros(Wm, dtype=np.uint64)
            m[b // 64] = one << np.uint64(b % 64)
            return m

        blockers: dict[int, list[tuple[int, int]]] = {}  # level -> [(bit, level where it becomes live)]
        neg_blockers: dict[int, list[tuple[int, int]]] = {}  # level -> [(clause bit, level of the other literal)]
        for k, cl in enumerate(clause_lits):
            b = bit(int(pos[k]))
            for lv, s in cl:
                self.sat[lv, s] |= b
            self.need[cl[-1][0]] |= b
            self.clear[cl[-1][0]] |= b
            if len(cl) == 2 and cl[0][1] == 0 and cl[1][1] == 0:
                neg_blockers.setdefault(cl[1][0], []).append((int(pos[k]), cl[0][0]))
        for j, (c, lv) in enumerate(zip(cards, card_lv)):
            pb = int(pos[len(clause_lits) + j])
            b = bit(pb)
            for l in lv:
                self.grp[l] |= b
                blockers.setdefault(l, []).append((pb, lv[0]))
            self.clear[lv[-1]] |= b
            if c.kind == "exactly_one":
                self.need[lv[-1]] |= b
        self.has_grp = self.grp.any(axis=1)
        self.has_need = self.need.any(axis=1)
        # acyclic relations
        self.acyc: list[tuple[int, int]] = []  # (word offset, node count)
        self.edge_at: list[list[tuple[int, int, int]]] = [[] for _ in range(F)]  # (relation, u, v)
        self.norm: list[list[tuple]] = [[] for _ in range(F)]
        off = W
        for r, c in enumerate(acyc):
            nodes = list(c.nodes)
            if len(nodes) > 64:
                raise SolverError(f"{task.name}: acyclic relation over {len(nodes)} nodes (more than 64)")
            npos = {x: j for j, x in enumerate(nodes)}
            edges = []  # (level, u, v)
            for a in sorted(set(c.atoms)):
                inner = a[a.index("(") + 1 : -1]
                u, v = inner.split(",")
                lv = int(level[idx[a]])
                edges.append((lv, npos[u], npos[v]))
                self.edge_at[lv].append((r, npos[u], npos[v]))
            edges.sort()
            first_edge = edges[0][0] if edges else F
            for i in range(first_edge, F):
                fut = [e for e in edges if e[0] > i]
                # per future edge: live blocker bits (set => blocked) and negative-clause bits (clear => blocked)
                GB = np.zeros((len(fut), Wm), dtype=np.uint64)
                CB = np.zeros((len(fut), Wm), dtype=np.uint64)
                for k, (lv, _, _) in enumerate(fut):
                    for pb, live in blockers.get(lv, ()):
                        if live <= i:
                            GB[k] |= bit(pb)
                    for pb, other in neg_blockers.get(lv, ()):
                        if other <= i:
                            CB[k] |= bit(pb)
                # per node, the packed set of future edges entering / leaving it
                EW = max(1, (len(fut) + 63) // 64)
                enter = np.zeros((len(nodes), EW), dtype=np.uint64)
                leave = np.zeros((len(nodes), EW), dtype=np.uint64)
                for k, (_, u, v) in enumerate(fut):
                    enter[v, k // 64] |= one << np.uint64(k % 64)
                    leave[u, k // 64] |= one << np.uint64(k % 64)
                self.norm[i].append((r, GB, CB, enter, leave, len(fut), bool(GB.any() or CB.any())))
            self.acyc.append((off, len(nodes)))
            off += len(nodes)
        self.n_words = max(off, 1)

    def step(self, states: np.ndarray, i: int, v: int) -> tuple[np.ndarray, np.ndarray]:
        """(next states, dead) after setting the feature on level i to v, normalised."""
        s = states.copy()
        dead = np.zeros(s.shape[0], dtype=bool)
        W = self.n_bit_words
        if W:
            bits = s[:, :W]
            if v == 1 and self.has_grp[i]:
                dead |= np.any(bits & self.grp[i], axis=1)
                bits |= self.grp[i]
            bits |= self.sat[i, v]
            if self.has_need[i]:
                need = self.need[i]
                dead |= np.any((bits & need) != need, axis=1)
        one = np.uint64(1)
        if v == 1:
            for r, a, b in self.edge_at[i]:
                o, n = self.acyc[r]
                R = s[:, o : o + n]
                if a == b:
                    dead[:] = True
                    continue
                dead |= ((R[:, b] >> np.uint64(a)) & one).astype(bool)  # b already reaches a
                add = R[:, b] | (one << np.uint64(b))
                src = ((R >> np.uint64(a)) & one).astype(bool)
                src[:, a] = True
                R |= np.where(src, add[:, None], np.uint64(0))
        for r, GB, CB, enter_m, leave_m, n_fut, any_block in self.norm[i]:
            o, n = self.acyc[r]
            R = s[:, o : o + n]
            if n_fut == 0:
                R[:] = 0
                continue
            if any_block:  # the masks depend on the bit words only: work on their distinct values
                ub, inv = _unique_rows(s[:, :W])
                U = ub.shape[0]
                blocked = np.zeros((U, n_fut), dtype=bool)
                for w in range(W):
                    col = ub[:, w][:, None]
                    blocked |= (col & GB[None, :, w]) != 0
                    blocked |= (~col & CB[None, :, w]) != 0
                packed = np.packbits(~blocked, axis=1, bitorder="little")
                live = np.zeros((U, enter_m.shape[1] * 8), dtype=np.uint8)
                live[:, : packed.shape[1]] = packed
                live = live.view(np.uint64)  # U x EW: future edges not yet blocked
            else:
                inv = np.zeros(s.shape[0], dtype=np.int64)
                live = np.full((1, enter_m.shape[1]), ~np.uint64(0), dtype=np.uint64)
            colmask = np.zeros(live.shape[0], dtype=np.uint64)  # nodes that can still be left
            enter = np.zeros((live.shape[0], n), dtype=bool)  # nodes that can still be entered
            for x in range(n):
                colmask |= np.any(live & leave_m[x], axis=1).astype(np.uint64) << np.uint64(x)
                enter[:, x] = np.any(live & enter_m[x], axis=1)
            R &= colmask[inv][:, None]
            R[~enter[inv]] = 0
        if W:
            s[:, :W] &= ~self.clear[i]
        return s, dead


def _unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if rows.shape[1] == 1:
        u, inv = np.unique(rows[:, 0], return_inverse=True)
        return u[:, None], inv
    r = np.ascontiguousarray(rows)
    keys = r.view(np.dtype((np.void, r.shape[1] * 8)))[:, 0]
    _, first, inv = np.unique(keys, return_index=True, return_inverse=True)
    return r[first], inv
