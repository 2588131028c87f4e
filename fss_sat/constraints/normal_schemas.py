"""Action schemas over term indices, the form the balance proof (`balance`) works on.

Terms are the schema's parameters, then its constants, then each effect's quantified
variables (twice for a quantified effect: a second copy stands for another binding of the
same effect, which the too-heavy check needs). A binding of the terms matters only up to which
terms denote the same object, so the proof reasons about *patterns*: partitions of the terms,
written as a tuple giving each term's class representative (its smallest member). A pattern
is valid when no class holds two constants and some object fits every member of each class.

Each term may denote only the objects in its `allowed` bitmask: its type, narrowed for a
parameter to the objects it takes among the relaxed-reachable ground actions; parameter pairs
never bound to one object there join the precondition's inequalities (`fss_sat.constraints.bindings`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from fss_sat.constraints.bindings import SchemaBindings
from fss_sat.domain import ActionSchema, LiftedAtom, LiftedEffect, LiftedLiteral, Task

Atom = tuple[str, tuple[int, ...]]  # predicate, term indices (or class ids under a pattern)
Pairs = tuple[tuple[int, int], ...]
Eqs = list[tuple[int, int]]


@dataclass(frozen=True, slots=True)
class Effect:
    """One effect over term indices: for every binding of `params`, when the condition holds
    before the action (positive `pos`, negative `neg`, (in)equalities `eq` / `neq`), add `add`
    and delete `delete`. The schema's simple effects are an effect without params or condition."""

    params: tuple[int, ...]
    pos: tuple[Atom, ...]
    neg: tuple[Atom, ...]
    eq: Pairs
    neq: Pairs
    add: tuple[Atom, ...]
    delete: tuple[Atom, ...]


@dataclass(frozen=True, slots=True)
class Schema:
    """An action schema over term indices with the partition its `=` preconditions force.

    `effects[0]` is the simple (unconditional) effect; `copies[k]` is `effects[k]` over fresh
    terms for its quantified variables (None when it has none)."""

    name: str
    n_terms: int
    is_const: tuple[bool, ...]
    allowed: tuple[int, ...]  # bitmask of objects each term may denote
    base: tuple[int, ...]  # forced classes: representative term index per term
    neq: Pairs  # precondition inequalities and parameter pairs never bound to one object
    pos: tuple[Atom, ...]
    neg: tuple[Atom, ...]
    effects: tuple[Effect, ...]
    copies: tuple[Effect | None, ...]
    add_preds: frozenset[str]  # predicates some effect adds
    preds: frozenset[str]  # predicates the schema mentions anywhere


def normalise(
    task: Task, s: ActionSchema, obj_bit: dict[str, int], bindings: SchemaBindings | None = None
) -> Schema | None:
    """Term-indexed form of `s`; None when it can never be applied (its equality
    preconditions contradict each other or the types, or it has no reachable grounding)."""
    if bindings is not None and bindings.count == 0:
        return None
    terms: list[str] = []
    allowed: list[int] = []
    is_const: list[bool] = []
    for j, (v, types) in enumerate(s.params):
        objs = bindings.objects[j] if bindings is not None and j < len(bindings.objects) else task.objects_of(types)
        terms.append(v)
        allowed.append(sum(obj_bit[o] for o in objs))
        is_const.append(False)
    consts: dict[str, int] = {}

    def fresh(name: str, mask: int, const: bool) -> int:
        terms.append(name)
        allowed.append(mask)
        is_const.append(const)
        return len(terms) - 1

    def term(t: str, scope: dict[str, int]) -> int:
        if t in scope:
            return scope[t]
        if t not in consts:
            consts[t] = fresh(t, obj_bit.get(t, 0), True)
        return consts[t]

    def atom(a: LiftedAtom, scope: dict[str, int]) -> Atom:
        return a.predicate, tuple(term(x, scope) for x in a.args)

    def literals(lits: Iterable[LiftedLiteral], scope: dict[str, int]) -> tuple[list[Atom], list[Atom], Eqs, Eqs]:
        pos: list[Atom] = []
        neg: list[Atom] = []
        eq: Eqs = []
        neq: Eqs = []
        for lit in lits:
            a = atom(lit.atom, scope)
            if lit.atom.predicate == "=":
                (eq if lit.positive else neq).append((a[1][0], a[1][1]))
            else:
                (pos if lit.positive else neg).append(a)
        return pos, neg, eq, neq

    outer = {v: j for j, (v, _) in enumerate(s.params)}
    pos, neg, eq, neq = literals(s.precondition, outer)
    simple = Effect((), (), (), (), (), tuple(atom(a, outer) for a in s.add), tuple(atom(a, outer) for a in s.delete))

    def effect(e: LiftedEffect, scope: dict[str, int]) -> Effect:
        cpos, cneg, ceq, cneq = literals(e.condition, scope)
        params = tuple(scope[v] for v, _ in e.params)
        return Effect(
            params, tuple(cpos), tuple(cneg), tuple(ceq), tuple(cneq),
            tuple(atom(a, scope) for a in e.add), tuple(atom(a, scope) for a in e.delete),
        )

    effects = [simple]
    copies: list[Effect | None] = [None]
    for e in s.cond_effects:
        masks = [sum(obj_bit[o] for o in task.objects_of(types)) for _, types in e.params]
        if not all(masks):  # a quantifier over no objects: the effect never fires
            continue
        scope = dict(outer)
        scope.update({v: fresh(v, m, False) for (v, _), m in zip(e.params, masks)})
        effects.append(effect(e, scope))
        if e.params:
            again = dict(outer)
            again.update({v: fresh(v, m, False) for (v, _), m in zip(e.params, masks)})
            copies.append(effect(e, again))
        else:
            copies.append(None)

    n = len(terms)
    base = valid(tuple(range(n)), is_const, allowed)
    base = merge(base, eq, is_const, allowed) if base is not None else None
    if base is None:
        return None
    if bindings is not None:
        neq.extend(bindings.distinct)
    mentioned = {a[0] for a in (*pos, *neg)}
    for e in effects:
        mentioned.update(a[0] for a in (*e.pos, *e.neg, *e.add, *e.delete))
    return Schema(
        s.name, n, tuple(is_const), tuple(allowed), base, tuple(neq), tuple(pos), tuple(neg),
        tuple(effects), tuple(copies), frozenset(a[0] for e in effects for a in e.add), frozenset(mentioned),
    )


def merge(
    rep: tuple[int, ...], pairs: Iterable[tuple[int, int]], is_const: Sequence[bool], allowed: Sequence[int]
) -> tuple[int, ...] | None:
    """Coarsen the pattern `rep` by merging each pair; None if the result is not valid."""
    out = list(rep)
    changed = False
    for a, b in pairs:
        ra, rb = out[a], out[b]
        if ra == rb:
            continue
        lo, hi = min(ra, rb), max(ra, rb)
        out = [lo if r == hi else r for r in out]
        changed = True
    if not changed:
        return rep
    return valid(tuple(out), is_const, allowed)


def valid(rep: tuple[int, ...], is_const: Sequence[bool], allowed: Sequence[int]) -> tuple[int, ...] | None:
    """`rep` unless a class holds two constants or no object fits all its members."""
    consts: dict[int, int] = {}
    masks: dict[int, int] = {}
    for i, r in enumerate(rep):
        if is_const[i] and consts.setdefault(r, i) != i:
            return None
        masks[r] = masks.get(r, allowed[i]) & allowed[i]
    return rep if all(masks.values()) else None


def class_masks(rep: tuple[int, ...], allowed: Sequence[int]) -> dict[int, int]:
    """Objects each class of `rep` may denote."""
    masks: dict[int, int] = {}
    for i, r in enumerate(rep):
        masks[r] = masks.get(r, allowed[i]) & allowed[i]
    return masks
