"""Ground normal-form conditions and effects, and assemble ground actions from their copies.

`Grounder` turns lifted literals under a binding into DNFs over feature literals
(`fss_sat.domain.dnf`): equality and static atoms are decided here, a fluent atom that is not
type-consistent is false, and a derived atom is replaced by its compiled DNF
(`fss_sat.domain.derived`). One ground action (name and visible arguments) can come from
several schemas (precondition disjuncts) and hidden-parameter bindings; `assemble` merges
them into one precondition DNF and, when that is a true disjunction, emits mutually exclusive
copies (`dnf.disjoint`) sharing the name, so at most one copy is applicable in any state and
counting applicable actions stays exact. Conditional effects are simplified against each
copy's precondition: a condition it contradicts drops the effect, literals it implies drop
out, and an effect left unconditional joins the simple add/delete lists.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from fss_sat.domain import dnf as D
from fss_sat.domain.model import GroundAction, GroundEffect, LiftedAtom, LiftedEffect, LiftedLiteral, is_subtype
from fss_sat.errors import GroundingError
from fss_sat.features import Atom

GEffect = tuple[D.DNF, tuple[int, ...], tuple[int, ...]]  # condition, adds, deletes


class Grounder:
    """Literal grounding for one task (see the module docstring)."""

    def __init__(
        self,
        objects: Sequence[str],
        object_types: Mapping[str, str],
        types: Mapping[str, str | None],
        fluent: frozenset[str],
        index: Mapping[Atom, int],
        static_true: frozenset[Atom],
    ) -> None:
        self.objects = tuple(objects)
        self.object_types = object_types
        self.types = types
        self.fluent = fluent
        self.index = index
        self.static_true = static_true
        self.derived = None  # a `DerivedTable` once compiled
        self._domains: dict[tuple[str, ...], tuple[str, ...]] = {}
        self._static_index: dict[tuple[str, int], dict[tuple[str, ...], frozenset[str]]] = {}

    def is_static(self, predicate: str) -> bool:
        """A predicate decided by `:init` alone (not fluent, derived or equality)."""
        return predicate != "=" and predicate not in self.fluent and not (
            self.derived is not None and self.derived.defines(predicate)
        )

    def static_values(self, predicate: str, position: int, others: tuple[str, ...]) -> frozenset[str]:
        """The objects `o` for which the static atom `predicate(..., o at position, ...)`, with
        `others` the remaining arguments in order, is true in `:init` (an index built on first use)."""
        key = (predicate, position)
        table = self._static_index.get(key)
        if table is None:
            grouped: dict[tuple[str, ...], set[str]] = {}
            for a in self.static_true:
                if a.predicate == predicate and len(a.args) > position:
                    rest = a.args[:position] + a.args[position + 1 :]
                    grouped.setdefault(rest, set()).add(a.args[position])
            table = self._static_index[key] = {k: frozenset(v) for k, v in grouped.items()}
        return table.get(others, frozenset())

    def objects_of(self, union: Sequence[str]) -> tuple[str, ...]:
        key = tuple(union)
        if key not in self._domains:
            self._domains[key] = tuple(
                o for o in self.objects if any(is_subtype(self.types, self.object_types[o], t) for t in key)
            )
        return self._domains[key]

    def atom(self, a: LiftedAtom, env: Mapping[str, str]) -> Atom:
        return Atom(a.predicate, tuple(env.get(x, x) for x in a.args))

    def literal(self, lit: LiftedLiteral, env: Mapping[str, str]) -> D.DNF:
        g = self.atom(lit.atom, env)
        if g.predicate == "=":
            return D.TRUE if (g.args[0] == g.args[1]) == lit.positive else D.FALSE
        if self.derived is not None and self.derived.defines(g.predicate):
            value = self.derived.value(g)
            return value if lit.positive else D.negate(value)
        if g.predicate in self.fluent:
            i = self.index.get(g)
            if i is None:  # not type-consistent: never true
                return D.FALSE if lit.positive else D.TRUE
            return ((i + 1 if lit.positive else -(i + 1),),)
        return D.TRUE if (g in self.static_true) == lit.positive else D.FALSE

    def conjunction(self, lits: Sequence[LiftedLiteral], env: Mapping[str, str]) -> D.DNF:
        """DNF of a conjunction of literals; simple literals first, so a false one stops early."""
        simple: list[int] = []
        complex_: list[D.DNF] = []
        for lit in lits:
            d = self.literal(lit, env)
            if not d:
                return D.FALSE
            if len(d) == 1:
                simple.extend(d[0])
            else:
                complex_.append(d)
        base = D.cube(simple)
        if base is None:
            return D.FALSE
        return D.conjoin((base,), *complex_) if complex_ else (base,)

    def effects(self, effects: Sequence[LiftedEffect], env: Mapping[str, str], where: str) -> list[GEffect]:
        """Every binding of every conditional effect whose condition can hold."""
        out: list[GEffect] = []
        for e in effects:
            for combo in itertools.product(*(self.objects_of(t) for _, t in e.params)):
                inner = dict(env)
                inner.update((v, o) for (v, _), o in zip(e.params, combo))
                cond = self.conjunction(e.condition, inner)
                if not cond:
                    continue
                adds = self.adds(e.add, inner, where)
                dels = self.deletes(e.delete, inner)
                if adds or dels:
                    out.append((cond, adds, dels))
        return out

    def adds(self, atoms: Sequence[LiftedAtom], env: Mapping[str, str], where: str) -> tuple[int, ...]:
        out = []
        for a in atoms:
            g = self.atom(a, env)
            if g not in self.index:
                raise GroundingError(f"{where} adds {g}, which is not type-consistent")
            out.append(self.index[g])
        return tuple(out)

    def deletes(self, atoms: Sequence[LiftedAtom], env: Mapping[str, str]) -> tuple[int, ...]:
        return tuple(self.index[g] for a in atoms if (g := self.atom(a, env)) in self.index)


@dataclass(frozen=True, slots=True)
class Instance:
    """One binding of one schema, before copies of the same ground action are merged."""

    name: str
    args: tuple[str, ...]
    pre: D.DNF
    add: tuple[int, ...]
    delete: tuple[int, ...]
    effects: tuple[GEffect, ...]


def assemble(instances: Sequence[Instance], rank: Mapping[str, int], obj_pos: Mapping[str, int], where: Mapping[str, str]) -> tuple[GroundAction, ...]:
    """Ground actions in (schema order, argument object order), copies merged (module docstring)."""
    groups: dict[tuple[str, tuple[str, ...]], list[Instance]] = {}
    for inst in instances:
        groups.setdefault((inst.name, inst.args), []).append(inst)
    out: list[GroundAction] = []
    for key in sorted(groups, key=lambda k: (rank[k[0]], tuple(obj_pos[a] for a in k[1]))):
        insts = groups[key]
        first = insts[0]
        try:
            pre = D.disjoint(D.disjoin(*(i.pre for i in insts))) if len(insts) > 1 or len(first.pre) > 1 else first.pre
        except D.TooLarge as exc:
            raise GroundingError(f"{where[key[0]]}: action {key[0]}({','.join(key[1])}): precondition has {exc}") from None
        for c in pre:
            out.append(make_action(first.name, first.args, c, first.add, first.delete, first.effects))
    return tuple(out)


def make_action(
    name: str, args: tuple[str, ...], cube: D.Cube, add: Sequence[int], delete: Sequence[int], effects: Sequence[GEffect]
) -> GroundAction:
    """A ground action with precondition `cube`, its effects simplified against it."""
    P = {x - 1 for x in cube if x > 0}
    N = {-x - 1 for x in cube if x < 0}
    simple_add = set(add)
    simple_del = set(delete)
    conds: dict[tuple[tuple[int, ...], tuple[int, ...]], tuple[set[int], set[int]]] = {}
    for cond, adds, dels in effects:
        for c in cond:
            cp = {x - 1 for x in c if x > 0}
            cn = {-x - 1 for x in c if x < 0}
            if cp & N or cn & P:
                continue
            cp -= P
            cn -= N
            if not cp and not cn:
                simple_add.update(adds)
                simple_del.update(dels)
                continue
            entry = conds.setdefault((tuple(sorted(cp)), tuple(sorted(cn))), (set(), set()))
            entry[0].update(adds)
            entry[1].update(dels)
    simple_del -= simple_add
    ground: list[GroundEffect] = []
    for (cp, cn), (a, d) in conds.items():
        a = a - simple_add
        d = d - simple_add
        if a or d:
            ground.append(GroundEffect(cp, cn, tuple(sorted(a)), tuple(sorted(d))))
    return GroundAction(
        name, args, tuple(sorted(P)), tuple(sorted(N)), tuple(sorted(simple_add)), tuple(sorted(simple_del)), tuple(ground)
    )


def goal_from(disjuncts, grounder: Grounder):
    """A normalised goal (`lift.lift_goal`: hidden `exists` variables, literals) grounded into a
    `Goal` (`Goal.from_dnf`: exact for any DNF within `dnf.LIMIT`; raises `dnf.TooLarge`). A
    single conjunction whose literals' normal forms would multiply out past the limit stays a
    conjunction of disjunctions (`Goal.from_factors`)."""
    from fss_sat.domain.goal import Goal

    if len(disjuncts) == 1 and not disjuncts[0][0]:  # one conjunction: its factors may stay apart
        dnfs = [grounder.literal(lit, {}) for lit in disjuncts[0][1]]
        multi = [d for d in dnfs if len(d) > 1]
        if len(multi) > 1 and math.prod(len(d) for d in multi) > D.LIMIT:
            return Goal.from_factors([x for d in dnfs if len(d) == 1 for x in d[0]], multi + [d for d in dnfs if not d])
    parts: list[D.DNF] = []
    for hidden, lits in disjuncts:
        for combo in itertools.product(*(grounder.objects_of(t) for _, t in hidden)):
            parts.append(grounder.conjunction(lits, {v: o for (v, _), o in zip(hidden, combo)}))
    return Goal.from_dnf(D.disjoin(*parts))
