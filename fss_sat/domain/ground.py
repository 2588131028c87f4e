"""Relaxed-reachability grounding: only the bindings reachable in the delete relaxation.

The cross product of parameter types grows with the arity of every schema (a grid's
`unlock(?cur ?lock ?key ?shape)` has |places|² · |keys| · |shapes| candidates). This module
computes instead, like Fast Downward's Datalog grounder (Helmert 2009, §6), the least fixpoint
of the delete-relaxed task as a semi-naive Datalog evaluation:

- reached atoms are kept per predicate with hash indexes on argument positions;
- every schema is one rule: its positive fluent, static and derived preconditions are joined
  (the most selective literal next, a hash lookup on the variables bound so far), parameters
  in no positive precondition are enumerated over their type, and negative static
  preconditions, `=` literals and "a positive and a negative fluent precondition are one
  atom" are filtered as soon as their variables are bound (negative fluent and derived
  preconditions never block in the relaxation);
- a reached binding adds its simple adds and an action atom of its own; every conditional
  effect is a rule joining that action atom with the positive literals of its condition
  (forall variables bound by the join or enumerated), adding the effect's adds; every
  `:derived` rule is a rule adding its head;
- after round 0 a round joins only what involves an atom new in the last round (literal i over
  the new atoms, earlier literals over old atoms only, later ones over all), so every binding
  is derived exactly once.

A ground action (name, visible arguments) can have several instances: one per precondition
disjunct (schemas sharing a name) and hidden `exists` binding, and its copies are built from
all of them (`instantiate.assemble`). So once one instance is reached, every instance of that
ground action that passes the static checks is returned too, and each ground action built
from the bindings is exactly the cross-product grounder's. The relaxation is exact for
conjunctive preconditions and effect conditions over fluent and static atoms (the reached
bindings are exactly the relaxed-reachable ground actions); with derived predicates or
disjunctive preconditions it may over-approximate (a negative derived literal can hide a
positive requirement; copies split a precondition further), and `relaxation.relaxed_prune` over the
ground actions then gives exactly the relaxed-reachable ones.

Bindings come out in the cross-product grounder's order: per schema, lexicographic in problem
object order.

The store of reached atoms and its hash indexes are in `ground_store`, the compilation of
schemas, effects and derived rules into join rules in `ground_rules`; this module holds the
semi-naive fixpoint over them and the public API.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass
from operator import itemgetter
from typing import TYPE_CHECKING

from fss_sat.domain.ground_rules import _Builder, _compile_derived, _compile_schema, _Head, _Lit, _row_maker, _Rule
from fss_sat.domain.ground_store import Binding, Row, _Relation, _World
from fss_sat.domain.model import ActionSchema, PredicateSchema
from fss_sat.features import Atom

if TYPE_CHECKING:
    from fss_sat.domain.lift import DerivedRule

Bindings = tuple[tuple[tuple[str, ...], ...], ...]  # per schema, in schema order


@dataclass(frozen=True, slots=True)
class RelaxedGrounding:
    """What the delete relaxation reaches from the initial state.

    `bindings[i]`: the bindings of `schemas[i]` to instantiate, lexicographic in object order:
    the `reached` ones and, for schemas that share a name or have hidden parameters, every
    other binding of a reached ground action that passes the static checks. `reached[i]`: the
    bindings of `schemas[i]` whose positive preconditions are relaxed-reachable. `atoms`: the
    reachable fluent atoms (init included), predicates in `pred_map` order, arguments in
    object order.
    """

    bindings: Bindings
    reached: Bindings
    atoms: tuple[Atom, ...]


def relaxed_groundings(
    schemas: Sequence[ActionSchema],
    objects: Sequence[str],
    object_types: Mapping[str, str],
    types: Mapping[str, str | None],
    pred_map: Mapping[str, PredicateSchema],
    init_fluent_atoms: Iterable[Atom],
    static_true: Collection[Atom],
    derived_rules: Sequence[DerivedRule] | None = None,
) -> Bindings:
    """Per schema (in `schemas` order), the bindings to instantiate in place of the cross
    product: see `relaxed_exploration` (this is its `bindings`)."""
    return relaxed_exploration(
        schemas, objects, object_types, types, pred_map, init_fluent_atoms, static_true, derived_rules
    ).bindings


def relaxed_exploration(
    schemas: Sequence[ActionSchema],
    objects: Sequence[str],
    object_types: Mapping[str, str],
    types: Mapping[str, str | None],
    pred_map: Mapping[str, PredicateSchema],
    init_fluent_atoms: Iterable[Atom],
    static_true: Collection[Atom],
    derived_rules: Sequence[DerivedRule] | None = None,
) -> RelaxedGrounding:
    """The relaxed fixpoint: bindings per schema and the reachable fluent atoms.

    `objects` in problem order (domain constants first), `object_types[o]` the declared type
    of `o`, `types[t]` the parent of type `t`, `pred_map` every declared predicate (its
    `fluent` and `derived` flags), the fluent atoms of `:init`, the true static atoms and the
    `:derived` rules (None, the default: derived literals are not evaluated and never block,
    a superset; `()`: there are none, so no derived atom is ever true). Atoms over undeclared
    objects or of the wrong types are ignored.

    A binding is reached iff the cross-product grounder keeps it (parameters of their types,
    static preconditions and `=` literals true, every positive fluent precondition
    type-consistent, no atom both a positive and a negative precondition) and every positive
    fluent precondition is relaxed-reachable (for preconditions with derived atoms: a superset).
    """
    world = _World(objects, object_types, types, pred_map, derived_rules is not None)
    for a in init_fluent_atoms:
        world.seed(a, fluent=True)
    for a in static_true:
        world.seed(a, fluent=False)
    rules: list[_Rule] = []
    action_rel: list[int] = []
    for s in schemas:
        action_rel.append(world.new_relation(tuple(world.domain(t)[1] for _, t in s.params)))
        rules.extend(_compile_schema(world, s, action_rel[-1]))
    for r in derived_rules or ():
        if (rule := _compile_derived(world, r)) is not None:
            rules.append(rule)
    _fixpoint(world, rules)

    names = world.names
    name_of = names.__getitem__
    reached_rows = [sorted(world.rels[rel].rows) for rel in action_rel]
    rows = _complete(world, schemas, reached_rows)
    atoms = tuple(
        Atom(p, tuple(map(name_of, row)))
        for p, pred in pred_map.items()
        if pred.fluent
        for row in sorted(world.rels[world.rel_of[p]].rows)
    )
    return RelaxedGrounding(
        tuple(tuple(tuple(map(name_of, r)) for r in rs) for rs in rows),
        tuple(tuple(tuple(map(name_of, r)) for r in rs) for rs in reached_rows),
        atoms,
    )


# ---------------------------------------------------------------- fixpoint


def _fixpoint(world: _World, rules: Sequence[_Rule]) -> None:
    """Round 0 joins every rule over the initial atoms; later rounds only the new atoms."""
    pending: dict[int, dict[Row, None]] = {}
    plans: dict[tuple[int, int | None], tuple[tuple[int, ...], Plan]] = {}
    for k, r in enumerate(rules):
        _evaluate(world, r, None, {}, pending, plans, k)
    while pending:
        delta = {rel: _Relation(list(rows)) for rel, rows in pending.items()}
        for rel, d in delta.items():
            world.rels[rel].extend(d.rows)
        pending = {}
        for k, r in enumerate(rules):
            for i, lit in enumerate(r.body):
                if lit.rel in delta:
                    _evaluate(world, r, i, delta, pending, plans, k)


Plan = tuple[tuple[int, int], ...]  # join order after the seed: (0, body literal) or (1, free variable)


def _plan(world: _World, rule: _Rule, seed: int | None) -> Plan:
    """Greedy join order: the fewest expected rows per binding next (a hash lookup on the
    variables bound so far), free variables by the size of their domain."""
    body = rule.body
    bound: set[int] = set(range(rule.n_vars, len(rule.init)))
    if seed is not None:
        bound.update(body[seed].slots)
    todo = [i for i in range(len(body)) if i != seed]
    free = [v for v in range(rule.n_vars) if not any(v in lit.slots for lit in body)]
    order: list[tuple[int, int]] = []
    while todo or free:
        best: tuple[float, int, int] | None = None
        for i in todo:
            lit = body[i]
            src = world.rels[lit.rel].view(lit.checks)
            key_pos = tuple(p for p, s in enumerate(lit.slots) if s in bound)
            if len(key_pos) == len(lit.slots):
                cost = 0.0
            elif key_pos:
                cost = len(src.rows) / max(1, len(src.index(key_pos)))
            else:
                cost = float(len(src.rows))
            if best is None or cost < best[0]:
                best = (cost, 0, i)
        for v in free:
            cost = float(len(rule.domains[v]))
            if best is None or cost < best[0]:
                best = (cost, 1, v)
        assert best is not None
        _, kind, i = best
        order.append((kind, i))
        if kind == 0:
            todo.remove(i)
            bound.update(body[i].slots)
        else:
            free.remove(i)
            bound.add(i)
    return tuple(order)


def _steps(world: _World, rule: _Rule, seed: int | None, order: Plan) -> tuple[tuple, ...]:
    """The join steps for `order` over the world's relations (their rows, indexes and views are
    kept up to date in place, so the steps stay valid as atoms are added). The seed step is
    (seed, key positions, rest) for `_evaluate` to point at the round's new atoms; the other
    literal steps carry their body index last, for the old-atoms-only exclusion."""
    body = rule.body
    bound: set[int] = set(range(rule.n_vars, len(rule.init)))
    filters = list(rule.filters)

    def ready() -> tuple[Callable[[Binding], bool], ...]:
        now = [f for f in filters if f.slots <= bound]
        for f in now:
            filters.remove(f)
        return tuple(f.test for f in now)

    def lit_step(i: int) -> tuple:
        lit = body[i]
        key_pos = tuple(p for p, s in enumerate(lit.slots) if s in bound)
        binds: list[tuple[int, int]] = []
        same: list[tuple[int, int]] = []
        first: dict[int, int] = {}
        for p, s in enumerate(lit.slots):
            if s in bound:
                continue
            if s in first:
                same.append((p, first[s]))
            else:
                first[s] = p
                binds.append((p, s))
        bound.update(first)
        key = itemgetter(*(lit.slots[p] for p in key_pos)) if key_pos else None
        return key_pos, key, tuple(binds), tuple(same), ready()

    steps: list[tuple] = []
    if seed is not None:
        key_pos, key, binds, same, tests = lit_step(seed)
        steps.append((seed, key_pos, (key, binds, same, None, tests)))
    else:
        steps.append(("F", ready()))
    for kind, i in order:
        if kind == 0:
            key_pos, key, binds, same, tests = lit_step(i)
            source = world.rels[body[i].rel].view(body[i].checks)
            rows = source.index(key_pos) if key_pos else source.rows
            steps.append(("L", rows, key, binds, same, None, tests, i))
        else:
            bound.add(i)
            steps.append(("E", i, rule.domains[i], ready()))
    assert not filters, "every filter's slots are bound once the join is planned"
    return tuple(steps)


def _evaluate(world: _World, rule: _Rule, seed: int | None, delta: Mapping[int, _Relation], pending,
              plans: dict | None = None, rule_id: int = 0) -> None:
    """Emit the heads of every binding of `rule` with a new atom at body literal `seed` and
    old atoms at the literals before it; of every binding when `seed` is None.

    The join order is planned from the relations' sizes and reused (in `plans`) until one of
    the body's relations has doubled since: replanning every round cost more than the joins
    on deep relaxed tasks (IPC assembly). The order never changes what is emitted.
    """
    body = rule.body
    sizes = tuple(len(world.rels[lit.rel].rows) for lit in body)
    if not all(sizes):
        return
    key = (rule_id, seed)
    cached = plans.get(key) if plans is not None else None
    if cached is None or any(n > 2 * m + 64 for n, m in zip(sizes, cached[0])):
        cached = (sizes, _steps(world, rule, seed, _plan(world, rule, seed)))
        if plans is not None:
            plans[key] = cached
    steps = list(cached[1])
    if seed is not None:  # the seed literal reads this round's new atoms, the ones before it old atoms only
        i, positions, rest = steps[0]
        source = delta[body[seed].rel].view(body[seed].checks)
        steps[0] = ("L", source.index(positions) if positions else source.rows, *rest)
        for k, st in enumerate(steps):
            if st[0] == "L" and len(st) == 8:
                old = delta.get(body[st[7]].rel) if st[7] < seed else None
                steps[k] = (*st[:5], old.members if old is not None else None, st[6])
    _join(steps, list(rule.init), _emitter(rule.heads, pending, world.rels))
    for h in rule.heads:
        if h.rel in pending and not pending[h.rel]:
            del pending[h.rel]


def _emitter(heads: Sequence[_Head], pending: dict[int, dict[Row, None]], rels: Sequence[_Relation]):
    """The function that records the new head atoms of a binding in `pending`."""
    plain = [(h.row, pending.setdefault(h.rel, {}), rels[h.rel].members) for h in heads if not h.checks]
    checked = [(h.row, pending.setdefault(h.rel, {}), rels[h.rel].members, h.checks) for h in heads if h.checks]
    if len(plain) == 1 and not checked:
        ((make, pend, members),) = plain

        def emit_one(b: Binding) -> None:
            row = make(b)
            if row not in members:
                pend[row] = None

        return emit_one

    def emit(b: Binding) -> None:
        for make, pend, members in plain:
            row = make(b)
            if row not in members:
                pend[row] = None
        for make, pend, members, checks in checked:
            if all(m[b[s]] for s, m in checks):
                row = make(b)
                if row not in members:
                    pend[row] = None

    return emit


def _join(steps: list[tuple], b: Binding, emit: Callable[[Binding], None]) -> None:
    """Depth-first nested-loop join over the planned steps, with hash lookups."""
    n = len(steps)

    def rec(k: int) -> None:
        if k == n:
            emit(b)
            return
        st = steps[k]
        kind = st[0]
        if kind == "F":
            if all(t(b) for t in st[1]):
                rec(k + 1)
        elif kind == "E":
            _, slot, domain, tests = st
            for o in domain:
                b[slot] = o
                if not tests or all(t(b) for t in tests):
                    rec(k + 1)
        else:
            _, rows, key, binds, same, exclude, tests = st[:7]
            if key is not None:
                rows = rows.get(key(b), ())
            for row in rows:
                if exclude is not None and row in exclude:
                    continue
                if same and any(row[p] != row[q] for p, q in same):
                    continue
                for p, s in binds:
                    b[s] = row[p]
                if not tests or all(t(b) for t in tests):
                    rec(k + 1)

    rec(0)


def _complete(world: _World, schemas: Sequence[ActionSchema], reached: list[list[Row]]) -> list[list[Row]]:
    """Per schema, the reached bindings plus, where a ground action can have several
    instances, every binding of a reached ground action that passes the static checks."""
    out = list(reached)
    by_name: dict[str, list[int]] = {}
    for i, s in enumerate(schemas):
        by_name.setdefault(s.name, []).append(i)
    for _name, idx in by_name.items():
        if len(idx) == 1 and not schemas[idx[0]].n_hidden:
            continue
        visible = len(schemas[idx[0]].params) - schemas[idx[0]].n_hidden
        keys = list(dict.fromkeys(row[:visible] for i in idx for row in reached[i]))
        if not keys:
            continue
        groups = world.new_relation((None,) * visible)
        world.rels[groups].extend(keys)
        for i in idx:
            s = schemas[i]
            n_visible = len(s.params) - s.n_hidden
            if n_visible != visible:
                continue
            b = _Builder(world, s.params, statics_only=True)
            checks = tuple((p, m) for p, m in enumerate(b.masks[:visible]) if m is not None)
            b.body.append(_Lit(groups, tuple(range(visible)), checks))
            for lit in s.precondition:
                b.literal(lit)
            target = world.new_relation(tuple(b.masks))
            b.heads.append(_Head(target, _row_maker(range(len(s.params))), ()))
            if (rule := b.rule()) is not None:
                _fixpoint(world, [rule])
            out[i] = sorted(world.rels[target].rows)
    return out
