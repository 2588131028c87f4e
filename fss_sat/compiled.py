"""Compiled exact inference: a task's hard constraints compiled once into an ordered decision
diagram, then MAP, marginals, samples and the partition function in a few vectorised passes.

The circuit is a *layered, reduced ordered binary decision diagram* (quasi-reduced: every
path tests every feature once, in `order`). Level `i` tests feature `order[i]`; each node has
a `lo` child (feature false) and a `hi` child (feature true) on level `i + 1`, or `-1` for the
FALSE terminal; the last level is the TRUE terminal. No two nodes of a level have the same
children, so for a fixed order the diagram of a set of states is unique: both routes below
give identical arrays when the constraints are complete (they are, on every shipped problem).
Layering makes each pass a few gathers per level, batched over frames, with no per-node Python.

Two routes build it:
- `compile_states`: straight from the reachable-state bit matrix (a reduced trie, bottom-up
  with numpy). Exact validity by definition; needs BFS.
- `compile_encoding` (the default route, `compile_circuit(route="auto")`): from the CNF of an
  `Encoding`, top-down by frontier states (one bit per clause or group that straddles the
  current level), deduplicated per level, then reduced bottom-up. Auxiliary variables never
  enter the diagram: a clause group that uses them is compiled from its constraint's meaning,
  which is the existential projection of its clauses onto the features (`exists aux.
  seqcounter(x) == at-most-one(x)`, `exists t. closure(e) == acyclic(e)`), tracked natively
  (a seen-bit; a reachability matrix over the relation's nodes). Any other auxiliary-bearing
  group raises `SolverError`. States are normalised after each level (reachability kept only
  between nodes that unblocked future edges can still enter / leave), which keeps the
  diagram built top-down within 3% of the reduced one on blocksworld.

Scores are `s(x) = sum_i x_i w_i` with `w = log_odds(P, t)`; `log Z = log sum_valid exp s(x)`.
Every pass is in log space: max-product for MAP, log-sum-exp (`max + log1p(exp(-|a - b|))`)
for `log Z`. The marginals come from the derivative pass of `log Z`: the flow into each child
is the parent's flow times `exp(child value + w - parent value)`, a probability in [0, 1], so
nothing overflows and what underflows is below 1e-308 of probability; marginals are exact to
rounding. `model_count()` is an exact Python int.

Variable order matters (blocksworld 8: 300k nodes in canonical order, 86k with `auto`).
`order="auto"` puts fixed features first, then lays out disjoint exactly-one / at-most-one
groups one after another (a multi-valued variable each), then the remaining features after the
last group they share a constraint with. Blocksworld grows by about 3.6x per block (86k nodes
at 8 blocks, 1.1M at 10, 15M at 12); tables stay tiny (4,242 nodes at 20 x 10).
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fss_sat.errors import InputError, SolverError

if TYPE_CHECKING:  # pragma: no cover
    from fss_sat.constraints.base import Constraint
    from fss_sat.domain import Task
    from fss_sat.encode import Encoding

ORDERS = ("auto", "canonical")
ROUTES = ("auto", "states", "cnf")

#: `progress(done, total)`: called as work advances (levels compiled, levels counted); the
#: library never prints, the CLI turns it into a progress bar on a terminal
Progress = Callable[[int, "int | None"], None]


@dataclass(frozen=True, slots=True)
class CompileConfig:
    """Budgets and options for compilation. Past `max_nodes` (nodes built so far, before
    reduction) or `max_seconds`, compilation raises `SolverError` so callers can fall back to
    MaxSAT. `order` is `auto` or `canonical` (see the module docstring)."""

    max_nodes: int = 2_000_000
    max_seconds: float = 60.0
    order: str = "auto"

    def __post_init__(self) -> None:
        if self.order not in ORDERS:
            raise InputError(f"unknown variable order '{self.order}': choose from {', '.join(ORDERS)}")
        if self.max_nodes < 1:
            raise InputError(f"max_nodes must be at least 1, got {self.max_nodes}")
        if not self.max_seconds > 0:
            raise InputError(f"max_seconds must be positive, got {self.max_seconds}")


@dataclass(frozen=True, eq=False, slots=True)
class Circuit:
    """Flat arrays of a layered reduced OBDD, nodes in topological order (root first).

    `order[i]` is the feature tested on level i; nodes of level i are `level_ptr[i]` to
    `level_ptr[i + 1] - 1`; the last node is the TRUE terminal (`var == -1`). `lo` / `hi` are
    global child ids (`-1`: FALSE). Within a level, nodes come lo-only, hi-only, then both.
    """

    n_features: int
    order: np.ndarray  # int32[F]
    level_ptr: np.ndarray  # int64[F + 2]
    var: np.ndarray  # int32[n_nodes], feature tested, -1 for the terminal
    lo: np.ndarray  # int32[n_nodes]
    hi: np.ndarray  # int32[n_nodes]
    route: str = ""
    compile_seconds: float = 0.0
    built_nodes: int = 0  # nodes created before reduction (what the budget counts)

    @property
    def n_nodes(self) -> int:
        return int(self.var.shape[0])

    @property
    def n_edges(self) -> int:
        """Edges to non-FALSE children (the TRUE terminal counts as a child)."""
        return int((self.lo >= 0).sum() + (self.hi >= 0).sum())

    @property
    def max_width(self) -> int:
        return int(np.diff(self.level_ptr).max())

    def widths(self) -> np.ndarray:
        return np.diff(self.level_ptr)[: self.n_features]


# --------------------------------------------------------------------------- orders
def _feature_levels(order: np.ndarray, F: int) -> np.ndarray:
    level = np.empty(F, dtype=np.int64)
    level[order] = np.arange(F)
    return level


def check_order(order: Sequence[int], n_features: int) -> np.ndarray:
    """Validate a permutation of `range(n_features)`."""
    arr = np.asarray(order, dtype=np.int64)
    if arr.ndim != 1 or arr.shape[0] != n_features or not np.array_equal(np.sort(arr), np.arange(n_features)):
        raise InputError(f"order must be a permutation of the {n_features} feature indices")
    return arr.astype(np.int32)


def auto_order(task: Task, constraints: Sequence[Constraint], fixed: Sequence[int] = ()) -> np.ndarray:
    """A variable order from the constraints: fixed features first, then disjoint exactly-one /
    at-most-one groups laid out one after another, then the rest after their last group.

    Deterministic: groups are taken largest first, ties by their sorted feature indices.
    """
    F = task.n_features
    idx = task.index
    fixed_set = {int(i) for i in fixed}
    for c in constraints:
        if c.kind in ("fixed_false", "fixed_true"):
            fixed_set.update(idx[a] for a in c.atoms)
    groups = []
    for c in constraints:
        if c.kind in ("exactly_one", "at_most_one"):
            g = tuple(sorted({idx[a] for a in c.atoms} - fixed_set))
            if len(g) > 1:
                groups.append(g)
    groups = sorted(set(groups), key=lambda g: (-len(g), g))
    taken: set[int] = set()
    chosen = []
    for g in groups:
        if taken.isdisjoint(g):
            chosen.append(g)
            taken.update(g)
    chosen.sort(key=lambda g: g[0])
    rank = {}  # feature -> index of its chosen group
    for k, g in enumerate(chosen):
        for f in g:
            rank[f] = k
    # every other feature goes after the last chosen group it shares a constraint with
    after = {f: -1 for f in range(F) if f not in rank and f not in fixed_set}
    for c in constraints:
        members = [idx[a] for a in c.atoms]
        last = max((rank[m] for m in members if m in rank), default=-1)
        for m in members:
            if m in after:
                after[m] = max(after[m], last)
    slots: list[list[int]] = [[] for _ in range(len(chosen) + 1)]
    for f in sorted(after):
        slots[after[f] + 1].append(f)
    out = sorted(fixed_set) + slots[0]
    for k, g in enumerate(chosen):
        out.extend(g)
        out.extend(slots[k + 1])
    return check_order(out, F)


# --------------------------------------------------------------------------- reduction
class _Budget:
    """Node and time budget of one compilation; also reports progress in levels (2F: the
    layered build, then the bottom-up reduction)."""

    def __init__(self, config: CompileConfig, what: str, n_features: int = 0, progress: Progress | None = None) -> None:
        self.config = config
        self.what = what
        self.t0 = time.perf_counter()
        self.nodes = 0
        self.progress = progress
        self.total = 2 * n_features
        self.done = 0

    def tick(self) -> None:
        """One level built or reduced."""
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.total)

    def add(self, n: int, level: int, F: int) -> None:
        self.tick()
        self.nodes += int(n)
        if self.nodes > self.config.max_nodes:
            raise SolverError(
                f"{self.what}: compiled circuit passed {self.config.max_nodes} nodes at level {level}/{F} "
                "(CompileConfig.max_nodes); use MaxSAT or raise the budget"
            )
        self.check_time(level, F)

    def check_time(self, level: int, F: int) -> None:
        if time.perf_counter() - self.t0 > self.config.max_seconds:
            raise SolverError(
                f"{self.what}: compilation passed {self.config.max_seconds:g} s at level {level}/{F} "
                "(CompileConfig.max_seconds); use MaxSAT or raise the budget"
            )

    @property
    def seconds(self) -> float:
        return time.perf_counter() - self.t0


def _reduce_levels(
    los: list[np.ndarray], his: list[np.ndarray], order: np.ndarray, route: str, budget: _Budget, what: str
) -> Circuit:
    """Bottom-up reduction of a layered diagram given per-level local child ids (-1: FALSE).

    Level F (the TRUE terminal) has one node, id 0. Nodes with two FALSE children become FALSE,
    nodes with equal children merge; each level is renumbered canonically by (class, lo, hi).
    """
    F = len(los)
    remap = np.zeros(1, dtype=np.int64)  # level F: the terminal stays 0
    new_lo: list[np.ndarray] = [None] * F  # type: ignore[list-item]
    new_hi: list[np.ndarray] = [None] * F  # type: ignore[list-item]
    for i in range(F - 1, -1, -1):
        lo = np.asarray(los[i], dtype=np.int64)
        hi = np.asarray(his[i], dtype=np.int64)
        lo = np.where(lo >= 0, remap[np.maximum(lo, 0)], -1)
        hi = np.where(hi >= 0, remap[np.maximum(hi, 0)], -1)
        alive = (lo >= 0) | (hi >= 0)
        cls = np.where(lo < 0, 1, np.where(hi < 0, 0, 2))  # 0 lo-only, 1 hi-only, 2 both
        width = int(remap.max()) + 2
        key = (cls * width + (lo + 1)) * width + (hi + 1)
        uniq, inv = np.unique(key[alive], return_inverse=True)
        remap = np.full(lo.shape[0], -1, dtype=np.int64)
        remap[alive] = inv
        ulo = (uniq // width) % width - 1
        uhi = uniq % width - 1
        new_lo[i], new_hi[i] = ulo, uhi
        budget.tick()
        budget.check_time(i, F)
    if remap.shape[0] != 1 or remap[0] < 0:
        raise SolverError(f"{what}: the hard constraints have no model")
    sizes = np.array([len(x) for x in new_lo] + [1], dtype=np.int64)
    ptr = np.zeros(F + 2, dtype=np.int64)
    np.cumsum(sizes, out=ptr[1:])
    n = int(ptr[-1])
    var = np.full(n, -1, dtype=np.int32)
    glo = np.full(n, -1, dtype=np.int32)
    ghi = np.full(n, -1, dtype=np.int32)
    for i in range(F):
        s, e = ptr[i], ptr[i + 1]
        var[s:e] = order[i]
        glo[s:e] = np.where(new_lo[i] >= 0, new_lo[i] + ptr[i + 1], -1)
        ghi[s:e] = np.where(new_hi[i] >= 0, new_hi[i] + ptr[i + 1], -1)
    return Circuit(len(order), order.astype(np.int32), ptr, var, glo, ghi, route, budget.seconds, budget.nodes)


# --------------------------------------------------------------------------- route (a)
def compile_states(
    bits: np.ndarray,
    *,
    order: Sequence[int] | None = None,
    config: CompileConfig | None = None,
    name: str = "states",
    progress: Progress | None = None,
) -> Circuit:
    """The reduced OBDD of a set of states (bool `S x F`), e.g. `StateSpace.bit_matrix()`.

    Rows are sorted in `order`; trie nodes at level i are runs of equal prefixes; residuals are
    merged bottom-up by their (lo, hi) children. `order` defaults to canonical. `progress(done,
    total)` counts levels (see `Progress`).
    """
    cfg = config or CompileConfig()
    B = np.asarray(bits, dtype=bool)
    if B.ndim != 2 or B.shape[0] == 0:
        raise InputError(f"states must be a non-empty bool matrix, got shape {B.shape}")
    S, F = B.shape
    ordr = check_order(order if order is not None else range(F), F)
    budget = _Budget(cfg, name, F, progress)
    X = np.ascontiguousarray(B[:, ordr])
    packed = np.packbits(X, axis=1)
    keys = np.ascontiguousarray(packed).view(np.dtype((np.void, packed.shape[1])))[:, 0]
    _, first = np.unique(keys, return_index=True)
    X = X[first]  # sorted lexicographically in `order`, duplicates dropped
    S = X.shape[0]
    lcp = np.full(S, -1, dtype=np.int64)  # first level where row r differs from row r - 1
    if S > 1:
        lcp[1:] = np.argmax(X[1:] != X[:-1], axis=1)
    res = np.zeros(S, dtype=np.int64)  # residual id of each row's suffix below the level
    los: list[np.ndarray] = [None] * F  # type: ignore[list-item]
    his: list[np.ndarray] = [None] * F  # type: ignore[list-item]
    for i in range(F - 1, -1, -1):
        p = np.cumsum(lcp < i) - 1  # trie node (prefix of length i) of each row
        n_p = int(p[-1]) + 1
        b = X[:, i]
        lo = np.full(n_p, -1, dtype=np.int64)
        hi = np.full(n_p, -1, dtype=np.int64)
        lo[p[~b]] = res[~b]
        hi[p[b]] = res[b]
        width = int(res.max()) + 2
        uniq, inv = np.unique((lo + 1) * width + (hi + 1), return_inverse=True)
        los[i], his[i] = uniq // width - 1, uniq % width - 1
        res = inv[p]
        budget.add(len(uniq), F - i, F)
    return _reduce_levels(los, his, ordr, "states", budget, name)


# --------------------------------------------------------------------------- route (b)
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


def compile_encoding(
    enc: Encoding,
    *,
    order: Sequence[int] | None = None,
    config: CompileConfig | None = None,
    native: bool = True,
    progress: Progress | None = None,
) -> Circuit:
    """The reduced OBDD of the feature projection of an encoding's hard clauses.

    `order` defaults to `config.order` (`auto` from the encoding's constraints, or canonical).
    With `native` (the default) every at-most-one / exactly-one group is tracked by its seen-bit
    and the binary clauses it implies are dropped; without it only groups with auxiliaries are
    (for cross-checking: the diagram is the same either way). `progress(done, total)` counts
    levels (see `Progress`).
    """
    cfg = config or CompileConfig()
    task = enc.task
    F = task.n_features
    if order is not None:
        ordr = check_order(order, F)
    elif cfg.order == "auto":
        ordr = auto_order(task, enc.constraints)
    else:
        ordr = check_order(range(F), F)
    budget = _Budget(cfg, task.name, F, progress)
    fr = _Frontier(enc, ordr, native)
    states = np.zeros((1, fr.n_words), dtype=np.uint64)
    los: list[np.ndarray] = []
    his: list[np.ndarray] = []
    for i in range(F):
        s0, d0 = fr.step(states, i, 0)
        s1, d1 = fr.step(states, i, 1)
        n = states.shape[0]
        cand = np.concatenate([s0[~d0], s1[~d1]])
        if cand.shape[0] == 0:
            raise SolverError(f"{task.name}: the hard constraints have no model")
        uniq, inv = _unique_rows(cand)
        lo = np.full(n, -1, dtype=np.int64)
        hi = np.full(n, -1, dtype=np.int64)
        k0 = int((~d0).sum())
        lo[~d0] = inv[:k0]
        hi[~d1] = inv[k0:]
        los.append(lo)
        his.append(hi)
        states = uniq
        budget.add(n, i, F)
    if states.shape[0] != 1 or states.any():  # pragma: no cover - every bit is freed at its last level
        raise SolverError(f"{task.name}: frontier compiler left {states.shape[0]} final states")
    return _reduce_levels(los, his, ordr, "cnf", budget, task.name)


def compile_circuit(
    task: Task,
    *,
    route: str = "auto",
    rules: Any = None,
    cooc_states: np.ndarray | None = None,
    constraints: Sequence[Constraint] | None = None,
    config: CompileConfig | None = None,
    space: Any = None,
    max_states: int = 200_000,
    progress: Progress | None = None,
) -> Circuit:
    """Compile a task. `route`: `states` (BFS bit matrix; exact reachability), `cnf` (the
    derived hard constraints; any size), or `auto` (`cnf`, the one that scales).

    For `states`, `order="auto"` uses the static and invariant constraints to pick the order and
    fixes the columns constant over the states first. `progress(done, total)` counts the
    levels compiled (see `Progress`).
    """
    from fss_sat.constraints.base import ConstraintConfig
    from fss_sat.constraints.derive import derive_constraints
    from fss_sat.encode import encode

    cfg = config or CompileConfig()
    if route not in ROUTES:
        raise InputError(f"unknown compile route '{route}': choose from {', '.join(ROUTES)}")
    if route == "states":
        from fss_sat.statespace import StateSpace

        t0 = time.perf_counter()
        sp = space if space is not None else StateSpace.build(task, max_states=max_states)
        B = sp.bit_matrix()
        if cfg.order == "auto":
            const = np.flatnonzero(B.all(axis=0) | ~B.any(axis=0))
            cons = constraints if constraints is not None else derive_constraints(task, rules="static,invariants")
            ordr = auto_order(task, cons, fixed=const.tolist())
        else:
            ordr = np.arange(task.n_features)
        remaining = cfg.max_seconds - (time.perf_counter() - t0)
        if remaining <= 0:
            raise SolverError(f"{task.name}: BFS passed {cfg.max_seconds:g} s (CompileConfig.max_seconds)")
        sub = CompileConfig(max_nodes=cfg.max_nodes, max_seconds=remaining, order=cfg.order)
        return compile_states(B, order=ordr, config=sub, name=task.name, progress=progress)
    ccfg = ConstraintConfig(cooc_max_states=max_states)
    cons = constraints if constraints is not None else derive_constraints(task, rules=rules, cooc_states=cooc_states, config=ccfg)
    return compile_encoding(encode(task, cons, ccfg), config=cfg, progress=progress)


# --------------------------------------------------------------------------- passes
@dataclass(frozen=True, slots=True)
class _Level:
    """Level-local view of one level: children index the next level's nodes."""

    feature: int
    n_lo: int  # lo-only nodes (feature forced false)
    n_hi: int  # hi-only nodes (feature forced true)
    lo_only: np.ndarray
    hi_only: np.ndarray
    b_lo: np.ndarray
    b_hi: np.ndarray
    lo_loc: np.ndarray  # every node's lo child, -1 if none
    hi_loc: np.ndarray
    width: int


def _levels(c: Circuit) -> list[_Level]:
    out = []
    for i in range(c.n_features):
        s, e, base = int(c.level_ptr[i]), int(c.level_ptr[i + 1]), int(c.level_ptr[i + 1])
        lo = c.lo[s:e].astype(np.int64)
        hi = c.hi[s:e].astype(np.int64)
        lo_loc = np.where(lo >= 0, lo - base, -1)
        hi_loc = np.where(hi >= 0, hi - base, -1)
        n_lo = int((hi < 0).sum())
        n_hi = int((lo < 0).sum())
        out.append(
            _Level(
                int(c.order[i]), n_lo, n_hi,
                lo_loc[:n_lo].copy(), hi_loc[n_lo : n_lo + n_hi].copy(),
                lo_loc[n_lo + n_hi :].copy(), hi_loc[n_lo + n_hi :].copy(),
                lo_loc, hi_loc, e - s,
            )
        )
    return out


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
    values.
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
        from fss_sat.samplers.base import rng_of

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
