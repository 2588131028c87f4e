"""The balance proof of candidate invariants on normalised action schemas.

Each action schema is rewritten over term indices (`_normalise`), with the partition of terms
its `=` preconditions force. A binding of a schema matters only up to which terms are equal,
so `_Checker` decides balance on equality patterns: the finest one unless it is inconsistent,
then every coarser one (`_coarsenings`), giving up conservatively past `MAX_PATTERN_CLASSES`
term classes. See `fss_sat.constraints.invariants` for the induction argument.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

from fss_sat.constraints.invariant_types import Invariant
from fss_sat.domain import ActionSchema, LiftedAtom, Task

MAX_PATTERN_CLASSES = 9
"""Largest number of term classes whose coarser partitions are enumerated (Bell(9) = 21147)."""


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
