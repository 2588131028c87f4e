"""Constraints to CNF through a variable pool keyed by atoms; DIMACS WCNF (2022 format) output.

Variables 1..F are the features in canonical order (`task.features[i]` is variable i + 1).
Auxiliary variables (cardinality encodings, transitive closure) come after, from the same
pool. Every clause group keeps the rule and source of the constraint that produced it.
Raw integer literals do not leave this module except through `Encoding`.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fss_sat.constraints.base import Constraint, ConstraintConfig
from fss_sat.constraints.cnf import PRIMITIVE_KINDS, VarPool, primitive_clauses
from fss_sat.constraints.derive import derive_constraints
from fss_sat.domain import Task
from fss_sat.errors import InputError

if TYPE_CHECKING:  # pysat's formula types load with `cnf()` / `wcnf()`
    from pysat.formula import CNF, WCNF


@dataclass(frozen=True, slots=True)
class ClauseGroup:
    """Clauses `[start, end)` of an encoding, produced by one constraint."""

    rule: str
    source: str
    start: int
    end: int
    constraint: int  # index into Encoding.constraints


def simple_cycles(nodes: Sequence[str], max_length: int) -> Iterable[tuple[str, ...]]:
    """Every simple directed cycle of length 2..max_length over `nodes`, each listed once.

    A cycle starts at its lowest-indexed node; order follows node order (deterministic).
    """
    n = len(nodes)
    for length in range(2, min(max_length, n) + 1):
        for start in range(n):
            rest = range(start + 1, n)
            for perm in itertools.permutations(rest, length - 1):
                yield tuple(nodes[i] for i in (start, *perm))


def _edge(pred: str, u: str, v: str) -> str:
    return f"{pred}({u},{v})"


def clauses_for(c: Constraint, pool: VarPool, config: ConstraintConfig) -> list[tuple[list[list[int]], str]]:
    """CNF clause groups for one constraint: a list of `(clauses, detail)` pairs."""
    k = c.kind
    if k in PRIMITIVE_KINDS:
        return [(primitive_clauses(c, pool), "")]
    if k == "acyclic":
        pred = c.atoms[0].split("(")[0] if c.atoms else "?"
        present = set(c.atoms)
        if config.cycle_encoding == "explicit":
            groups = []
            for cyc in simple_cycles(c.nodes, config.max_cycle_length):
                edges = [_edge(pred, cyc[i], cyc[(i + 1) % len(cyc)]) for i in range(len(cyc))]
                if all(e in present for e in edges):
                    groups.append(([[-pool.feature(e) for e in edges]], "cycle " + ">".join(cyc)))
            return groups
        if config.cycle_encoding != "closure":
            raise InputError(f"unknown cycle encoding '{config.cycle_encoding}': use closure or explicit")
        return [(closure_clauses(pred, c.nodes, present, pool), f"transitive closure over {len(c.nodes)} nodes")]
    raise InputError(f"cannot encode constraint kind '{k}'")  # pragma: no cover


def closure_clauses(pred: str, nodes: Sequence[str], present: set[str], pool: VarPool) -> list[tuple[int, ...]]:
    """The transitive-closure encoding of "no cycle among the `present` edges of `pred`"
    (O(n^3) clauses). One auxiliary `t(u,v)` per ordered pair, "u reaches v", allocated
    u-major. Clauses, in this order: an edge implies reachability; edge `u -> w` and `t(w,v)`
    imply `t(u,v)` (for every `v` other than `u`, `w`); no two nodes reach each other."""
    n = len(nodes)
    if n < 2:
        return []
    T = [[0] * n for _ in range(n)]
    edges: list[tuple[int, int, int]] = []  # (u, w, feature variable of the edge u -> w), u-major
    for i, u in enumerate(nodes):
        for j, v in enumerate(nodes):
            if i != j:
                T[i][j] = pool.aux(("closure", pred, u, v), f"closure({pred}):{u}>{v}")
                e = _edge(pred, u, v)
                if e in present:
                    edges.append((i, j, pool.feature(e)))
    out: list[tuple[int, ...]] = [(-e, T[u][w]) for u, w, e in edges]
    for u, w, e in edges:
        Tu, Tw = T[u], T[w]
        out.extend((-e, -Tw[v], Tu[v]) for v in range(n) if v != u and v != w)
    out.extend((-T[i][j], -T[j][i]) for i in range(n) for j in range(i + 1, n))
    return out


@dataclass(frozen=True, eq=False)
class Encoding:
    """The hard CNF of a task's constraints, with the provenance of every clause."""

    task: Task
    constraints: tuple[Constraint, ...]
    clauses: tuple[tuple[int, ...], ...]
    groups: tuple[ClauseGroup, ...]
    n_vars: int
    aux_names: dict[int, str]
    config: ConstraintConfig

    @property
    def n_features(self) -> int:
        return self.task.n_features

    def var(self, feature: str) -> int:
        """The DIMACS variable of a feature name."""
        return self.task.feature_index(feature) + 1

    def cnf(self) -> CNF:
        from pysat.formula import CNF

        return CNF(from_clauses=[list(c) for c in self.clauses])

    def wcnf(self) -> WCNF:
        from pysat.formula import WCNF

        w = WCNF()
        for c in self.clauses:
            w.append(list(c))
        return w

    def rule_sizes(self) -> dict[str, int]:
        """Clauses per rule, in first-appearance order."""
        out: dict[str, int] = {}
        for g in self.groups:
            out[g.rule] = out.get(g.rule, 0) + (g.end - g.start)
        return out

    def group_of_clause(self, k: int) -> ClauseGroup:
        for g in self.groups:
            if g.start <= k < g.end:
                return g
        raise IndexError(k)

    def to_wcnf_text(self) -> str:
        """DIMACS WCNF (2022 format: `h` marks hard clauses) with variable and rule comments."""
        t = self.task
        lines = [
            f"c fss_sat hard constraints for {t.name}",
            f"c domain {t.domain_name} problem {t.problem_name}",
            f"c features {t.n_features} vars {self.n_vars} clauses {len(self.clauses)}",
        ]
        lines.extend(f"c var {i + 1} {f}" for i, f in enumerate(t.features))
        lines.extend(f"c aux {v} {self.aux_names[v]}" for v in sorted(self.aux_names))
        for g in self.groups:
            lines.append(f"c rule {g.rule}: {g.source}")
            for c in self.clauses[g.start : g.end]:
                lines.append("h " + " ".join(str(x) for x in c) + " 0")
        return "\n".join(lines) + "\n"

    def satisfies(self, bits) -> bool:
        """Whether a feature assignment extends to a model of the hard clauses (SAT check)."""
        from fss_sat.solve.sat import satisfiable

        return satisfiable(self.clauses, self.assumptions(bits))

    def assumptions(self, bits) -> list[int]:
        """The feature literals of a bool row (`v` true, `-v` false, in feature order)."""
        import numpy as np

        row = np.asarray(bits, dtype=bool)
        return [int(i + 1) if v else -int(i + 1) for i, v in enumerate(row)]

    def feature_model(self, model: Sequence[int]):
        """Bool feature row from a solver model (auxiliaries dropped)."""
        import numpy as np

        out = np.zeros(self.task.n_features, dtype=bool)
        for lit in model:
            if 0 < lit <= self.task.n_features:
                out[lit - 1] = True
        return out


def encode(task: Task, constraints: Sequence[Constraint], config: ConstraintConfig | None = None) -> Encoding:
    """Encode constraints (in the given order) into hard clauses with provenance."""
    cfg = config or ConstraintConfig()
    pool = VarPool(task)
    clauses: list[tuple[int, ...]] = []
    groups: list[ClauseGroup] = []
    seen: set[tuple[int, ...]] = set()
    for ci, c in enumerate(constraints):
        for cls, detail in clauses_for(c, pool, cfg):
            start = len(clauses)
            if c.kind == "acyclic" and cfg.cycle_encoding == "closure":  # fresh auxiliaries: no duplicates
                clauses.extend(tuple(cl) for cl in cls)
                cls = ()
            for cl in cls:
                key = tuple(cl)
                if len(key) <= 3:  # drop exact duplicates of short clauses (mutex pairs, units)
                    norm = tuple(sorted(key))
                    if norm in seen:
                        continue
                    seen.add(norm)
                clauses.append(key)
            if len(clauses) > start:
                source = c.source if not detail else f"{detail}"
                groups.append(ClauseGroup(c.rule, source, start, len(clauses), ci))
    return Encoding(task, tuple(constraints), tuple(clauses), tuple(groups), pool.top, dict(pool.aux_names), cfg)


def compile_task(
    task: Task,
    *,
    rules: str | Sequence[str] | None = None,
    cooc_states: Any = None,
    config: ConstraintConfig | None = None,
    progress: Any = None,
) -> Encoding:
    """Derive and encode: the task's hard constraints as an `Encoding` (`progress`: see
    `derive_constraints`; the last stage is `encoding`)."""
    cfg = config or ConstraintConfig()
    cons = derive_constraints(task, rules=rules, cooc_states=cooc_states, config=cfg, progress=progress)
    if progress is not None:
        progress("encoding", 0, 1)
    enc = encode(task, cons, cfg)
    if progress is not None:
        progress("encoding", 1, 1)
    return enc
