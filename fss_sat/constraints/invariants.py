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
from dataclasses import dataclass, replace

from fss_sat.constraints.base import Constraint
from fss_sat.domain import ActionSchema, LiftedAtom, Task

COUNTED = -1
"""Marker in `InvariantPart.args` for the counted (existentially free) argument."""

MAX_CANDIDATES = 100_000
"""Cap on the candidates the search may generate (Fast Downward uses the same default)."""

MAX_PATTERN_CLASSES = 9
"""Largest number of term classes whose coarser partitions are enumerated (Bell(9) = 21147)."""

_NAMES = ("?x", "?y", "?z", "?w", "?v", "?u", "?t", "?s", "?r", "?q")


def _var_name(i: int) -> str:
    return _NAMES[i] if i < len(_NAMES) else f"?p{i}"


# ---------------------------------------------------------------- value types


@dataclass(frozen=True, slots=True, order=True)
class InvariantPart:
    """One predicate of an invariant.

    `args[j]` is the index of the invariant parameter at argument position `j`, or `COUNTED`
    for the at most one argument that ranges freely within an instance.
    """

    predicate: str
    args: tuple[int, ...]

    @property
    def counted(self) -> int | None:
        """Position of the counted argument, or None when every argument is a parameter."""
        return self.args.index(COUNTED) if COUNTED in self.args else None

    @property
    def param_positions(self) -> tuple[int, ...]:
        """Argument position of each invariant parameter, in parameter order."""
        pos = [0] * sum(1 for a in self.args if a != COUNTED)
        for j, k in enumerate(self.args):
            if k != COUNTED:
                pos[k] = j
        return tuple(pos)

    def instance(self, atom_args: Sequence[str]) -> tuple[str, ...]:
        """The parameter values of the instance a ground atom of this predicate belongs to."""
        return tuple(atom_args[j] for j in self.param_positions)

    def render(self, names: Sequence[str], counted: str) -> str:
        return f"{self.predicate}({','.join(counted if k == COUNTED else names[k] for k in self.args)})"


@dataclass(frozen=True, slots=True)
class Invariant:
    """A lifted at-most-one invariant: parameter names and parts, at most one part per predicate.

    `excluded` lists parameter bindings whose instance has two true initial atoms: the balance
    proof is per instance, so the claim holds for every other binding (as in Fast Downward).
    """

    parameters: tuple[str, ...]
    parts: tuple[InvariantPart, ...]
    excluded: tuple[tuple[str, ...], ...] = ()

    @property
    def predicates(self) -> tuple[str, ...]:
        return tuple(p.predicate for p in self.parts)

    def part(self, predicate: str) -> InvariantPart | None:
        for p in self.parts:
            if p.predicate == predicate:
                return p
        return None

    def describe(self, binding: Sequence[str] = ()) -> str:
        """`{...}` plus ` for ?x=a` when a ground binding of the parameters is given."""
        if not binding:
            return str(self)
        return f"{self} for {', '.join(f'{n}={v}' for n, v in zip(self.parameters, binding))}"

    def __str__(self) -> str:
        """Parts in order; each counted argument gets its own name after the parameters'."""
        fresh = (n for i in itertools.count(len(self.parameters)) if (n := _var_name(i)) not in self.parameters)
        return "{" + ", ".join(
            p.render(self.parameters, next(fresh) if p.counted is not None else "") for p in self.parts
        ) + "}"


# ---------------------------------------------------------------- normalised schemas

_Atom = tuple[str, tuple[int, ...]]  # predicate, term indices (or class ids under a pattern)


@dataclass(frozen=True, slots=True)
class _Schema:
    """An action schema over term indices, with the partition its `=` preconditions force."""

    name: str
    n_terms: int
    is_const: tuple[bool, ...]
    allowed: tuple[int, ...]  # bitmask of objects each term may denote
    base: tuple[int, ...]  # forced classes: representative term index per term
    neq: tuple[tuple[int, int], ...]
    pos: tuple[_Atom, ...]
    neg: tuple[_Atom, ...]
    add: tuple[_Atom, ...]
    delete: tuple[_Atom, ...]
    add_preds: frozenset[str]


def _normalise(task: Task, s: ActionSchema, obj_bit: dict[str, int]) -> _Schema | None:
    """Term-indexed form of `s`; None when its equality preconditions can never hold."""
    terms: list[str] = [v for v, _ in s.params]
    allowed: list[int] = []
    for _, types in s.params:
        allowed.append(sum(obj_bit[o] for o in task.objects_of(types)))
    index = {t: i for i, t in enumerate(terms)}

    def term(t: str) -> int:
        if t not in index:  # a constant
            index[t] = len(terms)
            terms.append(t)
            allowed.append(obj_bit.get(t, 0))
        return index[t]

    def atom(a: LiftedAtom) -> _Atom:
        return a.predicate, tuple(term(x) for x in a.args)

    pos: list[_Atom] = []
    neg: list[_Atom] = []
    eq: list[tuple[int, int]] = []
    neq: list[tuple[int, int]] = []
    for lit in s.precondition:
        a = atom(lit.atom)
        if lit.atom.predicate == "=":
            (eq if lit.positive else neq).append((a[1][0], a[1][1]))
        else:
            (pos if lit.positive else neg).append(a)
    add = [atom(a) for a in s.add]
    delete = [atom(a) for a in s.delete]
    n = len(terms)
    is_const = tuple(not t.startswith("?") for t in terms)
    base = _merge(list(range(n)), eq, is_const, allowed)
    if base is None:
        return None
    return _Schema(
        s.name, n, is_const, tuple(allowed), base, tuple(neq), tuple(pos), tuple(neg), tuple(add), tuple(delete),
        frozenset(a[0] for a in add),
    )


def _merge(
    rep: list[int], pairs: Iterable[tuple[int, int]], is_const: Sequence[bool], allowed: Sequence[int]
) -> tuple[int, ...] | None:
    """Coarsen the partition `rep` by merging each pair; None if that equates two constants
    or leaves a class no object can denote. Representatives are the smallest term index."""
    rep = list(rep)
    for a, b in pairs:
        ra, rb = rep[a], rep[b]
        if ra == rb:
            continue
        lo, hi = min(ra, rb), max(ra, rb)
        rep = [lo if r == hi else r for r in rep]
    return _rep_if_valid(tuple(rep), is_const, allowed)


def _rep_if_valid(rep: tuple[int, ...], is_const: Sequence[bool], allowed: Sequence[int]) -> tuple[int, ...] | None:
    """`rep` unless a class holds two constants or no object fits all its members' types."""
    consts: dict[int, int] = {}
    masks: dict[int, int] = {}
    for i, r in enumerate(rep):
        if is_const[i]:
            if consts.setdefault(r, i) != i:
                return None
        masks[r] = masks.get(r, allowed[i]) & allowed[i]
    return rep if all(masks.values()) else None


def _coarsenings(sch: _Schema, base: tuple[int, ...]) -> Iterator[tuple[int, ...]]:
    """Every valid partition coarser than `base` (including it), in a fixed order."""
    classes = sorted(set(base))
    members = {c: [i for i, r in enumerate(base) if r == c] for c in classes}
    cmask = {c: _and_all(sch.allowed[i] for i in members[c]) for c in classes}
    cconst = {c: any(sch.is_const[i] for i in members[c]) for c in classes}

    def rec(k: int, blocks: list[list[int]], masks: list[int], consts: list[bool]) -> Iterator[list[list[int]]]:
        if k == len(classes):
            yield blocks
            return
        c = classes[k]
        for b in range(len(blocks)):
            m = masks[b] & cmask[c]
            if m and not (consts[b] and cconst[c]):
                blocks[b].append(c)
                old_m, old_c = masks[b], consts[b]
                masks[b], consts[b] = m, old_c or cconst[c]
                yield from rec(k + 1, blocks, masks, consts)
                masks[b], consts[b] = old_m, old_c
                blocks[b].pop()
        blocks.append([c])
        masks.append(cmask[c])
        consts.append(cconst[c])
        yield from rec(k + 1, blocks, masks, consts)
        blocks.pop()
        masks.pop()
        consts.pop()

    for blocks in rec(0, [], [], []):
        to = {c: min(b) for b in blocks for c in b}
        yield tuple(to[r] for r in base)


def _and_all(xs: Iterable[int]) -> int:
    out = -1
    for x in xs:
        out &= x
    return out


# ---------------------------------------------------------------- balance checking


class _Checker:
    """Balance checks of one candidate invariant against normalised schemas."""

    def __init__(self, inv: Invariant) -> None:
        self.inv = inv
        self.parts = {p.predicate: p for p in inv.parts}
        self.ppos = {p.predicate: p.param_positions for p in inv.parts}
        self.no_counted = all(p.counted is None for p in inv.parts)

    def rel(self, atoms: Iterable[_Atom]) -> list[_Atom]:
        return [a for a in atoms if a[0] in self.parts]

    def inst(self, a: _Atom, rep: tuple[int, ...]) -> tuple[int, ...]:
        return tuple(rep[a[1][j]] for j in self.ppos[a[0]])

    @staticmethod
    def ground(a: _Atom, rep: tuple[int, ...]) -> _Atom:
        return a[0], tuple(rep[t] for t in a[1])

    def consistent(self, sch: _Schema, rep: tuple[int, ...], theta: tuple[int, ...]) -> bool:
        """Whether some state satisfying instance `theta` admits a binding with pattern `rep`."""
        if any(rep[a] == rep[b] for a, b in sch.neq):
            return False
        pos = {self.ground(a, rep) for a in sch.pos}
        if any(self.ground(a, rep) in pos for a in sch.neg):
            return False
        # two distinct true atoms of the instance under test contradict the induction hypothesis
        inside = {self.ground(a, rep) for a in self.rel(sch.pos) if self.inst(a, rep) == theta}
        return len(inside) <= 1

    def balanced_at(self, sch: _Schema, e: _Atom, rep: tuple[int, ...]) -> bool:
        """Success conditions for add effect `e` under pattern `rep` (monotone under coarsening)."""
        ae = self.ground(e, rep)
        pos = {self.ground(a, rep) for a in sch.pos}
        if ae in pos:  # already true: the instance's only true atom stays the same
            return True
        theta = self.inst(e, rep)
        for d in self.rel(sch.delete):  # a true atom of the same instance is removed
            if self.inst(d, rep) == theta and self.ground(d, rep) in pos:
                return True
        if self.no_counted and len(self.inv.parts) > 1:  # the precondition denies the others
            # (a lone part without a counted argument is trivially balanced, but is treated as
            # unbalanced here so that it is refined like any other candidate)
            neg = {self.ground(a, rep) for a in sch.neg}
            others = ((p.predicate, tuple(theta[k] for k in p.args)) for p in self.inv.parts)
            if all(q == ae or q in neg for q in others):
                return True
        return False

    def unbalanced_add(self, sch: _Schema) -> _Atom | None:
        """The first add effect that some consistent binding leaves unbalanced, or None."""
        for e in self.rel(sch.add):
            if self.balanced_at(sch, e, sch.base):
                continue
            if self.consistent(sch, sch.base, self.inst(e, sch.base)) or len(set(sch.base)) > MAX_PATTERN_CLASSES:
                return e
            for rep in _coarsenings(sch, sch.base):
                if self.consistent(sch, rep, self.inst(e, rep)) and not self.balanced_at(sch, e, rep):
                    return e
        return None

    def too_heavy(self, sch: _Schema) -> bool:
        """Whether some consistent binding adds two distinct atoms of one instance."""
        adds = self.rel(sch.add)
        for e1, e2 in itertools.combinations(adds, 2):
            pairs = zip((e1[1][j] for j in self.ppos[e1[0]]), (e2[1][j] for j in self.ppos[e2[0]]))
            base = _merge(list(sch.base), pairs, sch.is_const, sch.allowed)
            if base is None or self.ground(e1, base) == self.ground(e2, base):
                continue
            if len(set(base)) > MAX_PATTERN_CLASSES:
                return True
            for rep in itertools.chain((base,), _coarsenings(sch, base)):
                if self.ground(e1, rep) != self.ground(e2, rep) and self.consistent(sch, rep, self.inst(e1, rep)):
                    return True
        return False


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
