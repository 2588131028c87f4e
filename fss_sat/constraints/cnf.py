"""Primitive constraint kinds to CNF over a variable pool keyed by atoms.

Variables 1..F are the features in canonical order (`task.features[i]` is variable i + 1);
auxiliaries (cardinality counters) come after, from the same pool. Every kind but `acyclic`
lowers here: `fss_sat.encode` adds the acyclicity encodings and assembles an `Encoding`, and
the acyclicity proof (`constraints.cycles`) SAT-checks these clauses directly.
"""

from __future__ import annotations

import itertools

from pysat.card import CardEnc, EncType
from pysat.formula import IDPool

from fss_sat.constraints.base import Constraint
from fss_sat.domain import Task

PAIRWISE_MAX = 6  # groups up to this size use pairwise at-most-one (no auxiliaries)
PRIMITIVE_KINDS = ("fixed_false", "fixed_true", "mutex", "nand", "at_most_one", "exactly_one")


class VarPool:
    """Variables keyed by feature name or by auxiliary key; features are 1..F in order."""

    def __init__(self, task: Task) -> None:
        self._pool = IDPool()
        for f in task.features:
            self._pool.id(("f", f))
        self.n_features = task.n_features
        self.aux_names: dict[int, str] = {}

    def feature(self, name: str) -> int:
        return self._pool.id(("f", name))

    def aux(self, key: tuple, label: str) -> int:
        v = self._pool.id(("aux", *key))
        self.aux_names.setdefault(v, label)
        return v

    @property
    def top(self) -> int:
        return self._pool.top

    @property
    def idpool(self) -> IDPool:
        return self._pool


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
        enc = CardEnc.atmost(lits=lits, bound=1, vpool=pool.idpool, encoding=EncType.seqcounter)
        cls = [list(cl) for cl in enc.clauses]
        for v in range(pool.n_features + 1, pool.top + 1):
            pool.aux_names.setdefault(v, f"card:{c.rule}")
    if k == "exactly_one":
        cls = [list(lits)] + cls
    return cls
