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
comes with a delete of an atom of the same instance that the precondition makes true and that
surely happens with the add (so the instance's only true atom is the one removed), or the
precondition denies every other atom of the instance. Conditional and quantified effects are
handled as in Helmert's algorithm (see `fss_sat.constraints.balance`).

A failing candidate is refined, not just dropped: an unbalanced add effect adds a part for one
of the action's delete effects (Helmert's rule); a too heavy one adds a part for a positive
precondition atom of the same instance, which can make the offending binding contradict the
candidate (blocksworld's `{clear, holding}` is too heavy through `unstack ?x ?x`, its
refinement `{on(?y,?x), clear, holding}` is not). Everything is checked on the lifted schemas,
restricted to the parameter bindings that relaxed-reachable ground actions use
(`fss_sat.constraints.bindings`); each check looks at one pattern of equal terms, and results
are cached per schema and the candidate's parts that the schema mentions. Only the
initial-state check looks at ground atoms; instances it finds overcrowded are recorded as
exceptions rather than sinking the invariant.

`ground_groups` turns invariants into `Constraint`s over features, marking a group
`exactly_one` when its count starts at one and no action can bring it to zero.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import replace

from fss_sat.constraints.balance import Checker, Failure
from fss_sat.constraints.base import Constraint
from fss_sat.constraints.bindings import schema_bindings
from fss_sat.constraints.invariant_types import COUNTED, Invariant, InvariantPart, _var_name
from fss_sat.constraints.normal_schemas import Schema, normalise
from fss_sat.domain import GroundAction, Task

__all__ = ["COUNTED", "Invariant", "InvariantPart", "ground_groups", "invariant_constraints", "synthesize"]

MAX_CANDIDATES = 100_000
"""Cap on the candidates the search may generate (Fast Downward uses the same default)."""


# ---------------------------------------------------------------- synthesis


def _canonical(parts: Iterable[InvariantPart], rank: dict[str, int]) -> Invariant:
    """Parts in domain predicate order, parameters renumbered by first appearance (a part whose
    numbering does not change is kept as it is)."""
    remap: dict[int, int] = {}
    new: list[InvariantPart] = []
    for p in sorted(parts, key=lambda p: rank[p.predicate]):
        args = tuple(k if k == COUNTED else remap.setdefault(k, len(remap)) for k in p.args)
        new.append(p if args == p.args else InvariantPart(p.predicate, args))
    return Invariant(tuple(_var_name(i) for i in range(len(remap))), tuple(new))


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


def _new_parts(inv: Invariant, fail: Failure, fluent: set[str]) -> Iterator[InvariantPart]:
    """Parts for the failure's source atoms that cover the failing instance: each parameter
    goes to a position holding the same term class, the rest (at most one) counted."""
    k = len(fail.theta)
    have = set(inv.predicates)
    for pred, args in dict.fromkeys(fail.sources):
        if pred not in fluent or pred in have or not 0 <= len(args) - k <= 1:
            continue
        choices = [[j for j, t in enumerate(args) if t == fail.theta[i]] for i in range(k)]
        for pick in itertools.product(*choices):
            if len(set(pick)) != k:
                continue
            out = [COUNTED] * len(args)
            for i, j in enumerate(pick):
                out[j] = i
            yield InvariantPart(pred, tuple(out))


def _overcrowded(init_by_pred: dict[str, list[tuple[str, ...]]], inv: Invariant,
                 obj_pos: dict[str, int]) -> tuple[tuple[str, ...], ...]:
    """Bindings whose instance has more than one true initial atom (initial atoms' arguments
    per predicate: `init_by_pred`), in object order."""
    seen: set[tuple[str, ...]] = set()
    out: set[tuple[str, ...]] = set()
    for part in inv.parts:
        pos = part.param_positions
        for args in init_by_pred.get(part.predicate, ()):
            key = tuple(args[j] for j in pos)
            (out if key in seen else seen).add(key)
    return tuple(sorted(out, key=lambda k: tuple(obj_pos.get(o, -1) for o in k)))


def synthesize(task: Task, *, max_candidates: int = MAX_CANDIDATES) -> tuple[Invariant, ...]:
    """Lifted invariants of `task`: balanced in every schema, with the bindings whose instance
    the initial state already overcrowds recorded in `excluded` (every other instance has at
    most one true atom in every reachable state).

    Breadth-first over candidates in a fixed order; a candidate failing in a schema spawns
    refinements. Trivial invariants (a single part without a counted argument, whose instances
    are single atoms) are left out of the result, as are invariants with every instance excluded.
    A candidate without parameters whose one instance the initial state already overcrowds is
    dropped unchecked: refinements add parts, never parameters, so each of its refinements
    would be dropped too. The result is the same (below `max_candidates`; at the cap, this only
    leaves room for other candidates); Caldera's zero-arity flags make thousands of them.
    """
    rank = {p.name: i for i, p in enumerate(task.predicates)}
    fluent = {p.name for p in task.predicates if p.fluent}
    obj_bit = {o: 1 << i for i, o in enumerate(task.objects)}
    bindings = schema_bindings(task)
    schemas = [n for s in task.schemas if (n := normalise(task, s, obj_bit, bindings.get(s.name))) is not None]
    balanced = _BalanceCache(schemas, fluent)

    instances = _Instances(task)
    init_by_pred: dict[str, list[tuple[str, ...]]] = {}
    for i in task.init:
        init_by_pred.setdefault(task.atoms[i].predicate, []).append(task.atoms[i].args)
    obj_pos = {o: i for i, o in enumerate(task.objects)}
    queue: deque[Invariant] = deque()
    seen: set[tuple[tuple[str, tuple[int, ...]], ...]] = set()  # parts as plain tuples: C-level hashing

    def enqueue(inv: Invariant) -> None:
        key = tuple((p.predicate, p.args) for p in inv.parts)
        if key not in seen and len(seen) < max_candidates:
            seen.add(key)
            queue.append(inv)

    for inv in _initial_candidates(task, rank):
        enqueue(inv)
    found: list[Invariant] = []
    while queue:
        inv = queue.popleft()
        if not inv.parameters and _overcrowded(init_by_pred, inv, obj_pos):
            continue  # its one instance starts overcrowded, and so does every refinement's
        if not balanced(inv, lambda parts: enqueue(_canonical(parts, rank))):
            continue
        if len(inv.parts) == 1 and inv.parts[0].counted is None:
            continue
        excluded = _overcrowded(init_by_pred, inv, obj_pos)
        if excluded and not instances.any_outside(inv, set(excluded)):
            continue
        found.append(replace(inv, excluded=excluded) if excluded else inv)
    return tuple(found)


class _Instances:
    """The distinct instances each part's predicate has among the features, computed once per
    (predicate, parameter positions): many candidates share parts."""

    def __init__(self, task: Task) -> None:
        self.by_pred: dict[str, list[tuple[str, ...]]] = {}
        for a in task.atoms:
            self.by_pred.setdefault(a.predicate, []).append(a.args)
        self.memo: dict[tuple[str, tuple[int, ...]], frozenset[tuple[str, ...]]] = {}

    def of(self, part: InvariantPart) -> frozenset[tuple[str, ...]]:
        pos = part.param_positions
        key = (part.predicate, pos)
        found = self.memo.get(key)
        if found is None:
            found = self.memo[key] = frozenset(tuple(args[j] for j in pos) for args in self.by_pred.get(part.predicate, ()))
        return found

    def any_outside(self, inv: Invariant, excluded: set[tuple[str, ...]]) -> bool:
        """Whether some feature belongs to an instance of `inv` that is not `excluded`."""
        return any(not self.of(part) <= excluded for part in inv.parts)


class _BalanceCache:
    """Balance checks of candidates against every schema, cached per schema and the parts of
    the candidate that the schema mentions (the check depends on nothing else, but whether
    other parts exist), so refinements re-check only the schemas their new part touches."""

    def __init__(self, schemas: Sequence[Schema], fluent: set[str]) -> None:
        self.schemas = schemas
        self.fluent = fluent
        self.memo: dict[tuple[object, ...], tuple[InvariantPart, ...] | None] = {}
        self.adders: dict[str, list[int]] = {}  # predicate -> indices of the schemas adding it
        for i, sch in enumerate(schemas):
            for pred in sch.add_preds:
                self.adders.setdefault(pred, []).append(i)

    def __call__(self, inv: Invariant, refine: Callable[[list[InvariantPart]], None]) -> bool:
        """Whether `inv` is balanced in every schema; at the first failure, refine it."""
        touched = sorted({i for p in inv.parts for i in self.adders.get(p.predicate, ())})  # schema order
        checker: Checker | None = None
        for i in touched:
            sch = self.schemas[i]
            mentioned = tuple((p.predicate, p.args) for p in inv.parts if p.predicate in sch.preds)
            key = (i, mentioned, len(mentioned) < len(inv.parts), len(inv.parts) > 1)
            if key not in self.memo:
                checker = checker or Checker(inv)
                fail = checker.too_heavy(sch) or checker.unbalanced(sch)
                self.memo[key] = None if fail is None else tuple(_new_parts(inv, fail, self.fluent))
            new = self.memo[key]
            if new is not None:
                for part in new:
                    refine([*inv.parts, part])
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
        for f in (*act.delete, *(f for e in act.cond for f in e.delete)):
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
                _refills(task.actions[ai], group) for ai in sorted({ai for f in members for ai in deleters.get(f, ())})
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


def _refills(act: GroundAction, group: frozenset[int]) -> bool:
    """Whether every effect of `act` that may delete an atom of `group` surely adds one: the
    action adds one unconditionally, or each deleting conditional effect adds one itself."""
    if any(f in group for f in act.add):
        return True
    if any(f in group for f in act.delete):
        return False
    return all(any(f in group for f in e.add) for e in act.cond if any(f in group for f in e.delete))


def invariant_constraints(task: Task) -> tuple[Constraint, ...]:
    """Ground mutex groups of every synthesised invariant of `task`, in a fixed order."""
    return ground_groups(task, synthesize(task))
