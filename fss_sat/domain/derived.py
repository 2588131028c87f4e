"""`:derived` predicates compiled away: each ground derived atom as a DNF over the features.

Design. A derived atom is a function of the state (the stratified least fixpoint of its
rules), so it is not a feature: no state stores it, estimators' values for it are ignored
like a static atom's (`Task.is_derived_name`), and it cannot be an effect or an `:init`
atom. Wherever a precondition, effect condition or goal mentions it, grounding substitutes
its DNF over feature literals (negated, for a negative literal), so every consumer of ground
actions (BFS, `Task.applicable`/`apply`, the goal check, relaxed reachability, the acyclicity
proof, the temporal tables, MaxSAT windows) stays exact without knowing derived predicates.

Compilation. Predicates are stratified (a predicate's stratum is at least that of every
derived predicate its rules use positively and above that of those used negatively; a cycle
through a negation is refused). Stratum by stratum, from the lowest, the ground rules are
iterated from all-false: a head's DNF is the disjunction over its ground rules of the
conjunction of the body literals' DNFs. DNFs are kept canonical (`dnf.absorb`: the minimal
cubes of an up-set), the iteration is monotone, so it reaches the least fixpoint in finitely
many rounds and stops when nothing changes. The size of these DNFs can grow exponentially
(a transitive closure lists paths); past `dnf.LIMIT` cubes loading stops with a positioned
`GroundingError` rather than approximating.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

from fss_sat.domain import dnf as D
from fss_sat.domain.instantiate import Grounder
from fss_sat.domain.lift import DerivedRule
from fss_sat.errors import GroundingError, PddlError
from fss_sat.features import Atom


def stratify(rules: Sequence[DerivedRule], derived: Sequence[str] = ()) -> dict[str, int]:
    """Stratum of every derived predicate (those of `derived` without a rule are always false,
    stratum 0); `PddlError` at a rule that breaks stratification."""
    names = list(dict.fromkeys([*derived, *(r.head.predicate for r in rules)]))
    level = {p: 0 for p in names}
    for _ in range(len(names) + 1):
        changed = False
        for r in rules:
            for lit in r.body:
                q = lit.atom.predicate
                if q not in level:
                    continue
                need = level[q] + (0 if lit.positive else 1)
                if need > level[r.head.predicate]:
                    if need > len(names):
                        raise PddlError(
                            f"{r.where}: derived predicate '{r.head.predicate}' depends on the negation of "
                            f"'{q}' through a cycle (the rules are not stratified)"
                        )
                    level[r.head.predicate] = need
                    changed = True
        if not changed:
            return level
    bad = next(r for r in rules if any(lit.atom.predicate in level and not lit.positive for lit in r.body))
    raise PddlError(f"{bad.where}: derived predicate '{bad.head.predicate}': the rules are not stratified")


class DerivedTable:
    """Compiled DNFs of ground derived atoms (see the module docstring)."""

    def __init__(self, rules: Sequence[DerivedRule], grounder: Grounder, derived: Sequence[str] = ()) -> None:
        self.strata = stratify(rules, derived)
        self._dnf: dict[Atom, D.DNF] = {}
        self._grounder = grounder
        grounder.derived = self
        for level in sorted(set(self.strata.values())):
            self._compile([r for r in rules if self.strata[r.head.predicate] == level], level)

    def defines(self, predicate: str) -> bool:
        return predicate in self.strata

    def value(self, atom: Atom) -> D.DNF:
        """The DNF of a ground derived atom of a compiled stratum (false without a rule)."""
        return self._dnf.get(atom, D.FALSE)

    def _compile(self, rules: Sequence[DerivedRule], level: int) -> None:
        g = self._grounder
        ground: list[tuple[Atom, D.DNF, tuple[Atom, ...], DerivedRule]] = []
        for r in rules:
            same = [lit for lit in r.body if self.strata.get(lit.atom.predicate) == level]
            other = [lit for lit in r.body if self.strata.get(lit.atom.predicate) != level]
            for combo in itertools.product(*(g.objects_of(t) for _, t in r.params)):
                env = {v: o for (v, _), o in zip(r.params, combo)}
                try:
                    base = g.conjunction(other, env)
                except D.TooLarge as exc:
                    raise GroundingError(f"{r.where}: derived predicate '{r.head.predicate}' has {exc}") from None
                if base:
                    ground.append((g.atom(r.head, env), base, tuple(g.atom(lit.atom, env) for lit in same), r))
        heads = list(dict.fromkeys(h for h, _, _, _ in ground))
        cur: dict[Atom, D.DNF] = {h: D.FALSE for h in heads}
        while True:
            self._dnf.update(cur)
            parts: dict[Atom, list[D.DNF]] = {h: [] for h in heads}
            for head, base, deps, r in ground:
                try:
                    parts[head].append(D.conjoin(base, *(cur.get(d, D.FALSE) for d in deps)))
                except D.TooLarge as exc:
                    raise GroundingError(f"{r.where}: derived predicate '{r.head.predicate}' has {exc}") from None
            try:
                new = {h: D.disjoin(*parts[h]) for h in heads}
            except D.TooLarge as exc:
                raise GroundingError(f"{rules[0].where}: derived predicate '{rules[0].head.predicate}' has {exc}") from None
            if new == cur:
                return
            cur = new
