"""Compilation: a task's hard constraints to a reduced `Circuit`, within a budget.

Two routes build the diagram (`fss_sat.compiled.circuit` describes it):
- `compile_states`: straight from the reachable-state bit matrix (a reduced trie, bottom-up
  with numpy). Exact validity by definition; needs BFS.
- `compile_encoding` (the default route, `compile_circuit(route="auto")`): from the CNF of an
  `Encoding`, top-down by frontier states (`fss_sat.compiled.frontier`), deduplicated per
  level, then reduced bottom-up.

`CompileConfig` holds the node and time budgets (past either, `SolverError`, so callers can fall
back to MaxSAT) and the variable order (`fss_sat.compiled.order`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fss_sat.compiled.circuit import Circuit, Progress
from fss_sat.compiled.frontier import _Frontier, _unique_rows
from fss_sat.compiled.order import auto_order, check_order
from fss_sat.errors import InputError, SolverError

if TYPE_CHECKING:  # pragma: no cover
    from fss_sat.constraints.base import Constraint
    from fss_sat.domain import Task
    from fss_sat.encode import Encoding

ORDERS = ("auto", "canonical")
ROUTES = ("auto", "states", "cnf")


@dataclass(frozen=True, slots=True)
class CompileConfig:
    """Budgets and options for compilation. Past `max_nodes` (nodes built so far, before
    reduction) or `max_seconds`, compilation raises `SolverError` so callers can fall back to
    MaxSAT. `order` is `auto` or `canonical` (see `fss_sat.compiled.order`)."""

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
