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

from collections.abc import Sequence

from fss_sat.domain import dnf as D
from fss_sat.domain.instantiate import Grounder
from fss_sat.domain.lift import DerivedRule
from fss_sat.domain.model import LiftedLiteral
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

    def values(self) -> dict[Atom, D.DNF]:
        """Every ground derived atom that has a rule, with its DNF."""
        return dict(self._dnf)

    def value(self, atom: Atom) -> D.DNF:
        """The DNF of a ground derived atom of a compiled stratum (false without a rule)."""
        return self._dnf.get(atom, D.FALSE)

    def _compile(self, rules: Sequence[DerivedRule], level: int) -> None:
        g = self._grounder
        ground: list[tuple[Atom, D.DNF, tuple[Atom, ...], DerivedRule]] = []
        for r in rules:
            same = [lit for lit in r.body if self.strata.get(lit.atom.predicate) == level]
            other = [lit for lit in r.body if self.strata.get(lit.atom.predicate) != level]
            for combo in self._bindings(r, other):
                env = {v: o for (v, _), o in zip(r.params, combo)}
                try:
                    base = g.conjunction(other, env)
                except D.TooLarge as exc:
                    raise GroundingError(f"{r.where}: derived predicate '{r.head.predicate}' has {exc}") from None
                if base:
                    ground.append((g.atom(r.head, env), base, tuple(g.atom(lit.atom, env) for lit in same), r))
        heads = list(dict.fromkeys(h for h, _, _, _ in ground))
        cur: dict[Atom, D.DNF] = {h: D.FALSE for h in heads}
        # Jacobi iteration from all-false. A ground rule's conjunction, and a head's disjunction,
        # is recomputed only when the DNFs it reads changed in the last round: a value that did
        # not change gives the same result, so each round's values are what a full round gives.
        deps_of = [tuple(cur.get(d, D.FALSE) for d in deps) for _, _, deps, _ in ground]
        conj: list[D.DNF | None] = [None] * len(ground)
        by_head: dict[Atom, list[int]] = {h: [] for h in heads}
        for k, (head, _, _, _) in enumerate(ground):
            by_head[head].append(k)
        dirty = set(range(len(ground)))
        while True:
            self._dnf.update(cur)
            for k in sorted(dirty):
                head, base, deps, r = ground[k]
                try:
                    conj[k] = D.conjoin(base, *deps_of[k])
                except D.TooLarge as exc:
                    raise GroundingError(f"{r.where}: derived predicate '{r.head.predicate}' has {exc}") from None
            touched = {ground[k][0] for k in dirty}
            new = dict(cur)
            for h in heads:
                if h not in touched:
                    continue
                try:
                    new[h] = D.disjoin(*(conj[k] for k in by_head[h]))
                except D.TooLarge as exc:
                    raise GroundingError(f"{rules[0].where}: derived predicate '{rules[0].head.predicate}' has {exc}") from None
            if new == cur:
                return
            changed = {h for h in heads if new[h] != cur[h]}
            cur = new
            dirty = set()
            for k, (_, _, deps, _) in enumerate(ground):
                if any(d in changed for d in deps):
                    deps_of[k] = tuple(cur.get(d, D.FALSE) for d in deps)
                    dirty.add(k)

    def _bindings(self, r: DerivedRule, other: Sequence[LiftedLiteral]):
        """The bindings of `r`'s parameters (cross product of their types, in object order)
        that no literal of `other` rules out on its own, checked as soon as its variables are
        bound. Only literals that cannot raise are checked (not a negated derived atom, whose
        DNF may grow too large), and only up to the first that can, so a binding skipped here
        is one whose `conjunction(other)` is false without raising."""
        g = self._grounder
        pos = {v: i for i, (v, _) in enumerate(r.params)}
        checks: list[list[LiftedLiteral]] = [[] for _ in range(len(r.params) + 1)]
        # a positive static literal whose last variable occurs in it once filters that variable's
        # values through the `:init` index before recursing (the same bindings, in the same order)
        filters: list[list[tuple[str, int, tuple[str, ...]]]] = [[] for _ in range(len(r.params))]
        for lit in other:
            if not lit.positive and self.defines(lit.atom.predicate):
                break
            depth = max((pos[a] + 1 for a in lit.atom.args if a in pos), default=0)
            args = lit.atom.args
            if depth and lit.positive and g.is_static(lit.atom.predicate):
                var = r.params[depth - 1][0]
                if args.count(var) == 1:
                    k = args.index(var)
                    filters[depth - 1].append((lit.atom.predicate, k, args[:k] + args[k + 1 :]))
                    continue
            checks[depth].append(lit)
        domains = [g.objects_of(t) for _, t in r.params]
        env: dict[str, str] = {}
        names = [v for v, _ in r.params]

        def values(depth: int):
            allowed = None
            for pred, k, others in filters[depth]:
                got = g.static_values(pred, k, tuple(env.get(x, x) for x in others))
                allowed = got if allowed is None else allowed & got
            return domains[depth] if allowed is None else [o for o in domains[depth] if o in allowed]

        def rec(depth: int):
            if any(not g.literal(lit, env) for lit in checks[depth]):
                return
            if depth == len(names):
                yield tuple(env[v] for v in names)
                return
            for o in values(depth):
                env[names[depth]] = o
                yield from rec(depth + 1)
            env.pop(names[depth], None)

        return rec(0)
