"""Mutex groups from lifted monotonicity invariants (Helmert 2009, "Concise finite-domain
representations for PDDL planning tasks").

A lifted invariant is a set of predicate *parts* sharing parameter variables; each part may
leave one argument *counted* (free). For a binding of the parameters, its instance is the set
of ground atoms the parts match, and the invariant claims that at most one of them is true in
every reachable state.

`synthesize` proves such claims by induction on plan length, one instance at a time: an
instance with at most one true initial atom keeps that property when every action schema is
balanced for the candidate: it never adds two distinct atoms of one instance, and
each add effect that lands in an instance either was already true (a positive precondition),
comes with a delete of an atom of the same instance that the precondition makes true (so the
instance's only true atom is the one removed), or the precondition denies every other atom of
the instance. An unbalanced add effect refines the candidate with a part for one of the
action's delete effects. Everything is checked on the lifted schemas, so the cost does not
depend on the number of objects; only the initial-state check looks at ground atoms, and
instances it finds overcrowded are recorded as exceptions rather than sinking the invariant.

The lifted checks quantify over all bindings of a schema. Only which terms are equal matters,
so a binding is represented by a partition of the schema's terms (an *equality pattern*):
success conditions survive merging classes, so the finest pattern decides balance unless it is
inconsistent, and then the coarser patterns are enumerated (they are few: schemas are small;
past `MAX_PATTERN_CLASSES` the check gives up and answers conservatively).

`ground_groups` turns invariants into `Constraint`s over features, marking a group
`exactly_one` when its count starts at one and no action can bring it to zero.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import replace

from fss_sat.constraints.balance import MAX_PATTERN_CLASSES, _Checker, _normalise, _Schema  # noqa: F401
from fss_sat.constraints.base import Constraint
from fss_sat.constraints.invariant_types import COUNTED, Invariant, InvariantPart, _var_name
from fss_sat.domain import ActionSchema, LiftedAtom, Task

MAX_CANDIDATES = 100_000
"""Cap on the candidates the search may generate (Fast Downward uses the same default)."""


# ---------------------------------------------------------------- synthesis


def _canonical(parts: Iterable[InvariantPart], rank: dict[str, int]) -> Invariant:
    """Parts in domain predicate order, parameters renumbered by first appearance."""
    ordered = sorted(parts, key=lambda p: rank[p.predicate])
    remap: dict[int, int] = {}
    for p in ordered:
        for k in p.args:
            if k != COUNTED and k not in remap:
                remap[k] = len(remap)
    new = tuple(
        InvariantPart(p.predicate, tuple(COUNTED if k == COUNTED else remap[k] for k in p.args)) for p in ordered
    )
    return Invariant(tuple(_var_name(i) for i in range(len(remap))), new)


def _initial_candidates(task: Task, rank: dict[str, int]) -> list[Invariant]:
    """Per fluent predicate: all arguments as parameters, then each argument counted in turn."""
    out: list[Invariant] = []
    for p in task.predicates:
        if not p.fluent:
            continue
        n = p.arity
        out.append(_canonical([InvariantPart(p.name, tuple(range(n)))], rank))
        for c in range(n):
            args = tuple(COUNTED if j == c else (j if j < c else j - 1) for j in range(n))
            out.append(_canonical([InvariantPart(p.name, args)], rank))
    return out


def _refinements(
    inv: Invariant, e: LiftedAtom, dels: Sequence[LiftedAtom], fluent: set[str]
) -> Iterator[list[InvariantPart]]:
    """Candidates adding a part for a deleted atom that covers the same instance as add `e`:
    each parameter goes to a position holding the same term, the rest (at most one) counted."""
    theta = inv.part(e.predicate).instance(e.args)  # type: ignore[union-attr]
    k = len(theta)
    for d in dels:
        if d.predicate not in fluent or inv.part(d.predicate) is not None:
            continue
        choices = [[j for j, t in enumerate(d.args) if t == theta[i]] for i in range(k)]
        for pick in itertools.product(*choices):
            if len(set(pick)) != k or len(d.args) - k > 1:
                continue
            args = [COUNTED] * len(d.args)
            for i, j in enumerate(pick):
                args[j] = i
            yield [*inv.parts, InvariantPart(d.predicate, tuple(args))]


def _overcrowded(task: Task, inv: Invariant) -> tuple[tuple[str, ...], ...]:
    """Bindings whose instance has more than one true initial atom, in object order."""
    seen: set[tuple[str, ...]] = set()
    out: set[tuple[str, ...]] = set()
    for i in task.init:
        a = task.atoms[i]
        part = inv.part(a.predicate)
        if part is None:
            continue
        key = part.instance(a.args)
        (out if key in seen else seen).add(key)
    pos = {o: i for i, o in enumerate(task.objects)}
    return tuple(sorted(out, key=lambda k: tuple(pos.get(o, -1) for o in k)))


def synthesize(task: Task, *, max_candidates: int = MAX_CANDIDATES) -> tuple[Invariant, ...]:
    """Lifted invariants of `task`: balanced in every schema, with the bindings whose instance
    the initial state already overcrowds recorded in `excluded` (every other instance has at
    most one true atom in every reachable state).

    Breadth-first over candidates in a fixed order; a candidate failing only because an add
    effect is unbalanced spawns refinements. Trivial invariants (a single part without a
    counted argument, whose instances are single atoms) are left out of the result, as are
    invariants with every instance excluded.
    """
    rank = {p.name: i for i, p in enumerate(task.predicates)}
    fluent = {p.name for p in task.predicates if p.fluent}
    obj_bit = {o: 1 << i for i, o in enumerate(task.objects)}
    schemas = [(s, n) for s in task.schemas if (n := _normalise(task, s, obj_bit)) is not None]

    queue: deque[Invariant] = deque()
    seen: set[Invariant] = set()

    def enqueue(inv: Invariant) -> None:
        if inv not in seen and len(seen) < max_candidates:
            seen.add(inv)
            queue.append(inv)

    for inv in _initial_candidates(task, rank):
        enqueue(inv)
    found: list[Invariant] = []
    while queue:
        inv = queue.popleft()
        if not _balanced(inv, schemas, fluent, rank, enqueue):
            continue
        if len(inv.parts) == 1 and inv.parts[0].counted is None:
            continue
        excluded = _overcrowded(task, inv)
        if excluded and not _has_sound_instance(task, inv, set(excluded)):
            continue
        found.append(replace(inv, excluded=excluded) if excluded else inv)
    return tuple(found)


def _has_sound_instance(task: Task, inv: Invariant, excluded: set[tuple[str, ...]]) -> bool:
    """Whether some feature belongs to an instance that is not excluded."""
    return any(
        part.instance(a.args) not in excluded for a in task.atoms if (part := inv.part(a.predicate)) is not None
    )


def _balanced(
    inv: Invariant,
    schemas: Sequence[tuple[ActionSchema, _Schema]],
    fluent: set[str],
    rank: dict[str, int],
    enqueue: Callable[[Invariant], None],
) -> bool:
    """Balance check in every schema; on the first unbalanced add effect, enqueue refinements."""
    checker = _Checker(inv)
    preds = set(inv.predicates)
    for s, sch in schemas:
        if not (sch.add_preds & preds):
            continue
        if checker.too_heavy(sch):
            return False
        e = checker.unbalanced_add(sch)
        if e is not None:
            lifted = s.add[sch.add.index(e)]
            for parts in _refinements(inv, lifted, s.delete, fluent):
                enqueue(_canonical(parts, rank))
            return False
    return True


# ---------------------------------------------------------------- grounding


def ground_groups(task: Task, invariants: Iterable[Invariant]) -> tuple[Constraint, ...]:
    """Ground each invariant into at-most-one groups over features.

    Instances come from the features themselves (so bindings are type-consistent); groups with
    fewer than two atoms, excluded instances and instances with two true initial atoms (the
    per-instance initial-state check), and atom sets already emitted are dropped. A group is
    `exactly_one` when one atom is true initially and every ground action deleting one of its
    atoms adds one of them too, so the count can never fall to zero.
    """
    by_pred: dict[str, list[int]] = {}
    for i, a in enumerate(task.atoms):
        by_pred.setdefault(a.predicate, []).append(i)
    obj_pos = {o: i for i, o in enumerate(task.objects)}
    init = set(task.init)
    deleters: dict[int, list[int]] = {}
    for ai, act in enumerate(task.actions):
        for f in act.delete:
            deleters.setdefault(f, []).append(ai)

    out: list[Constraint] = []
    emitted: set[frozenset[int]] = set()
    for inv in invariants:
        excluded = set(inv.excluded)
        buckets: dict[tuple[str, ...], list[int]] = {}
        for part in inv.parts:
            for i in by_pred.get(part.predicate, ()):
                buckets.setdefault(part.instance(task.atoms[i].args), []).append(i)
        for key in sorted(buckets, key=lambda k: tuple(obj_pos.get(o, -1) for o in k)):
            members = sorted(set(buckets[key]))
            group = frozenset(members)
            if len(members) < 2 or group in emitted:
                continue
            n_init = len(group & init)
            if n_init > 1 or key in excluded:
                continue
            emitted.add(group)
            exact = n_init == 1 and all(
                any(f in group for f in task.actions[ai].add)
                for ai in sorted({ai for f in members for ai in deleters.get(f, ())})
            )
            out.append(
                Constraint(
                    rule="invariant",
                    kind="exactly_one" if exact else "at_most_one",
                    source=inv.describe(key),
                    atoms=tuple(task.features[i] for i in members),
                )
            )
    return tuple(out)


def invariant_constraints(task: Task) -> tuple[Constraint, ...]:
    """Ground mutex groups of every synthesised invariant of `task`, in a fixed order."""
    return ground_groups(task, synthesize(task))
