"""Primitive constraint kinds to CNF over a variable pool keyed by atoms.

Variables 1..F are the features in canonical order (`task.features[i]` is variable i + 1);
auxiliaries (cardinality counters) come after, from the same pool. Every kind but `acyclic`
lowers here: `fss_sat.encode` adds the acyclicity encodings and assembles an `Encoding`, and
the acyclicity proof (`constraints.cycles`) SAT-checks these clauses directly.
"""

from __future__ import annotations

import itertools
from collections.abc import Hashable, Sequence

from fss_sat.constraints.base import Constraint
from fss_sat.domain import Task

PAIRWISE_MAX = 6  # groups up to this size use pairwise at-most-one (no auxiliaries)
PRIMITIVE_KINDS = ("fixed_false", "fixed_true", "mutex", "nand", "at_most_one", "exactly_one")


class VarPool:
    """Variables keyed by feature name or by auxiliary key; features are 1..F in order,
    auxiliaries numbered from F + 1 in order of first request (as pysat's `IDPool`)."""

    def __init__(self, task: Task) -> None:
        self._ids: dict[Hashable, int] = {("f", f): i + 1 for i, f in enumerate(task.features)}
        self.n_features = task.n_features
        self.top = task.n_features
        self.aux_names: dict[int, str] = {}

    def feature(self, name: str) -> int:
        return self._ids[("f", name)]

    def aux(self, key: tuple, label: str) -> int:
        k = ("aux", *key)
        v = self._ids.get(k)
        if v is None:
            self.top += 1
            v = self._ids[k] = self.top
        self.aux_names.setdefault(v, label)
        return v

    def fresh(self, n: int) -> range:
        """`n` new anonymous variables."""
        first = self.top + 1
        self.top += n
        return range(first, self.top + 1)


def at_most_one_seqcounter(lits: Sequence[int], pool: VarPool) -> list[list[int]]:
    """Sinz's sequential counter for "at most one of `lits`" (three or more positive literals),
    with `len(lits) - 1` fresh auxiliaries `s_i` ("one of the first i holds"). Clauses and
    auxiliaries come in the order of pysat's `CardEnc.atmost(..., EncType.seqcounter)`, which
    earlier versions called, so the encodings stay the same."""
    n = len(lits)
    s = pool.fresh(n - 1)
    out = [[-lits[0], s[0]]]
    for i in range(1, n - 1):
        out += [[-s[i - 1], s[i]], [-lits[i], -s[i - 1]], [-lits[i], s[i]]]
    out.append([-lits[-1], -s[-1]])
    return out


def primitive_clauses(c: Constraint, pool: VarPool) -> list[list[int]]:
    """The clauses of one constraint of a primitive kind (not `acyclic`)."""
    lits = [pool.feature(a) for a in c.atoms]
    k = c.kind
    if k == "fixed_false":
        return [[-v] for v in lits]
    if k == "fixed_true":
        return [[v] for v in lits]
    if k == "mutex" or k == "nand":
        return [[-v for v in lits]]
    if k not in ("at_most_one", "exactly_one"):
        raise ValueError(f"'{k}' is not a primitive constraint kind")
    if len(lits) <= PAIRWISE_MAX:
        cls = [[-a, -b] for a, b in itertools.combinations(lits, 2)]
    else:
        first = pool.top + 1
        cls = at_most_one_seqcounter(lits, pool)
        for v in range(first, pool.top + 1):
            pool.aux_names[v] = f"card:{c.rule}"
    if k == "exactly_one":
        cls = [list(lits)] + cls
    return cls
