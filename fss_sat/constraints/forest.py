"""Forest inequalities: linear cuts that give an acyclic *functional* relation a strong bound.

A relation R is functional when every node has at most one true out-edge (or at most one true
in-edge) in every valid state, because those edges form one at-most-one or exactly-one group
(blocksworld's `on(a,x)` over x: a block is on at most one thing). An acyclic functional graph
is a forest, so for every node set S the true edges inside S number at most `|S| - 1`.

Cycle bans and level (rank) integers are exact but their linear relaxation is weak: with every
probability low, the cheapest relaxed assignment is a cycle through all nodes, and the solver
proves optimality one cycle at a time (blocksworld 20, every p = 0.1: 10 s timeouts). The cut
for S = all nodes, plus one per node for S = all nodes but that one, closes that gap (the
same frames: 0.3 s; blocksworld 30: 1.4 s; measured by `benchmarks/bench_adversarial.py`).
The cuts are implied by acyclicity and the groups, so adding them never changes an optimum.
"""

from __future__ import annotations

from collections.abc import Sequence

from fss_sat.constraints.base import Constraint, edge_of

CARDINALITY_KINDS = ("at_most_one", "exactly_one")


def is_functional(acyclic: Constraint, groups: Sequence[Constraint]) -> bool:
    """Whether each node's possible out-edges, or each node's possible in-edges, lie within one
    at-most-one / exactly-one group of `groups`."""
    member: dict[str, list[int]] = {}
    for g, c in enumerate(groups):
        if c.kind in CARDINALITY_KINDS:
            for a in c.atoms:
                member.setdefault(a, []).append(g)
    out: dict[str, list[str]] = {}
    inc: dict[str, list[str]] = {}
    for a in acyclic.atoms:
        u, v = edge_of(a)
        out.setdefault(u, []).append(a)
        inc.setdefault(v, []).append(a)

    def one_group(edges: list[str]) -> bool:
        if len(edges) < 2:
            return True
        common = set(member.get(edges[0], ()))
        for e in edges[1:]:
            common &= set(member.get(e, ()))
        return bool(common)

    return all(one_group(es) for es in out.values()) or all(one_group(es) for es in inc.values())


def forest_cuts(acyclic: Constraint, groups: Sequence[Constraint]) -> list[tuple[tuple[str, ...], int]]:
    """`(edge atoms, bound)` rows, each meaning "at most `bound` of these atoms are true": one
    for all of the relation's nodes and one for each node left out. Empty when the relation is
    not functional under `groups` (then the cuts would not be valid)."""
    nodes = acyclic.nodes
    if len(nodes) < 2 or not is_functional(acyclic, groups):
        return []
    edges = [(a, *edge_of(a)) for a in acyclic.atoms]
    rows = [(tuple(a for a, _, _ in edges), len(nodes) - 1)]
    for x in nodes:
        inside = tuple(a for a, u, v in edges if u != x and v != x)
        if len(inside) > len(nodes) - 2:  # a row that can bind
            rows.append((inside, len(nodes) - 2))
    return rows
