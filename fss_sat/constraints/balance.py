"""The balance proof of a candidate invariant on one normalised schema (`normal_schemas`).

The proof is by induction, one instance at a time (see `fss_sat.constraints.invariants`): it
must cover every binding of the schema applicable in a state where the instance under test
has at most one true atom. Only which terms are equal matters (a *pattern*), and each of the
two questions asked here has a least pattern to look at, so no partitions are enumerated:

- the true atoms of the instance that the precondition names must be a single atom, which
  forces merges; their closure (`_collapse`) is the finest consistent pattern, every
  consistent pattern is coarser, and inequalities or clashes of positive and negative
  literals that fail there fail in every coarser pattern too;
- the success conditions of an add effect survive merging classes, so if some consistent
  pattern leaves it unbalanced, the finest one does; and two add effects that are distinct
  atoms of one instance in some consistent pattern are distinct in the finest one.

Conditional and quantified effects follow Helmert (2009): an add effect is balanced by a
delete effect only if the delete surely happens whenever the add does: it is unconditional,
or in the same effect, or its condition is implied by the precondition and the add's
condition for some binding of its quantified variables. Too heavy checks pair every two add
effects, including two bindings of one quantified effect.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from fss_sat.constraints.invariant_types import Invariant
from fss_sat.constraints.normal_schemas import Atom, Effect, Pairs, Schema, class_masks, merge

Pattern = tuple[int, ...]


@dataclass(frozen=True, slots=True)
class Failure:
    """Why a candidate fails in a schema: the instance (term classes) that breaks, and the
    atoms (under the failing pattern) whose predicates may refine the candidate."""

    kind: str  # "heavy" or "unbalanced"
    theta: tuple[int, ...]
    sources: tuple[Atom, ...]


@dataclass(frozen=True, slots=True)
class _Context:
    """What holds before an action when the listed effects fire."""

    base: Pattern
    pos: tuple[Atom, ...]
    neg: tuple[Atom, ...]
    neq: Pairs


def _context(sch: Schema, effects: Sequence[Effect]) -> _Context | None:
    base = merge(sch.base, [p for e in effects for p in e.eq], sch.is_const, sch.allowed)
    if base is None:
        return None
    return _Context(
        base,
        (*sch.pos, *(a for e in effects for a in e.pos)),
        (*sch.neg, *(a for e in effects for a in e.neg)),
        (*sch.neq, *(p for e in effects for p in e.neq)),
    )


def _ground(a: Atom, rep: Pattern) -> Atom:
    return a[0], tuple(rep[t] for t in a[1])


class Checker:
    """Balance checks of one candidate invariant against normalised schemas."""

    def __init__(self, inv: Invariant) -> None:
        self.inv = inv
        self.ppos = {p.predicate: p.param_positions for p in inv.parts}
        # a candidate whose instances are finite sets is balanced where the others are denied
        # (a lone part without a counted argument is trivially balanced, but treated as
        # unbalanced so that it is refined like any other candidate)
        self.deny = len(inv.parts) > 1 and all(p.counted is None for p in inv.parts)

    def rel(self, atoms: Iterable[Atom]) -> list[Atom]:
        return [a for a in atoms if a[0] in self.ppos]

    def inst(self, a: Atom, rep: Pattern) -> tuple[int, ...]:
        return tuple(rep[a[1][j]] for j in self.ppos[a[0]])

    # ------------------------------------------------------------ the finest consistent pattern

    def _collapse(self, sch: Schema, rep: Pattern, anchor: Atom, pos: Sequence[Atom]) -> Pattern | None:
        """The finest pattern coarser than `rep` in which the precondition's atoms of the
        instance of `anchor` are one atom; None when there is none."""
        inside_pos = self.rel(pos)
        while True:
            theta = self.inst(anchor, rep)
            inside = [a for a in inside_pos if self.inst(a, rep) == theta]
            if len({_ground(a, rep) for a in inside}) <= 1:
                return rep
            first = inside[0]
            if any(a[0] != first[0] for a in inside):
                return None  # two predicates: two true atoms in every pattern
            pairs = [(x, y) for a in inside[1:] for x, y in zip(first[1], a[1])]
            nxt = merge(rep, pairs, sch.is_const, sch.allowed)
            if nxt is None:
                return None
            rep = nxt

    @staticmethod
    def _consistent(ctx: _Context, rep: Pattern) -> bool:
        """Inequalities hold and no atom is required both true and false."""
        if any(rep[a] == rep[b] for a, b in ctx.neq):
            return False
        true = {_ground(a, rep) for a in ctx.pos}
        return not any(_ground(a, rep) in true for a in ctx.neg)

    def _finest(self, sch: Schema, ctx: _Context, rep: Pattern | None, anchor: Atom) -> Pattern | None:
        if rep is None:
            return None
        rep = self._collapse(sch, rep, anchor, ctx.pos)
        return rep if rep is not None and self._consistent(ctx, rep) else None

    # ------------------------------------------------------------ too heavy

    def too_heavy(self, sch: Schema) -> Failure | None:
        """Two distinct add effects of one instance under some consistent binding, or None."""
        occ = [(e, eff) for eff in sch.effects for e in self.rel(eff.add)]
        pairs = list(itertools.combinations(occ, 2))
        for eff, copy in zip(sch.effects, sch.copies):
            if copy is not None:  # two bindings of one quantified effect
                pairs += [((e1, eff), (e2, copy)) for e1 in self.rel(eff.add) for e2 in self.rel(copy.add)]
        for (e1, f1), (e2, f2) in pairs:
            if f1 is f2 and e1 == e2:
                continue
            ctx = _context(sch, (f1,) if f1 is f2 else (f1, f2))
            if ctx is None:
                continue
            link = zip((e1[1][j] for j in self.ppos[e1[0]]), (e2[1][j] for j in self.ppos[e2[0]]))
            rep = self._finest(sch, ctx, merge(ctx.base, link, sch.is_const, sch.allowed), e1)
            if rep is None or _ground(e1, rep) == _ground(e2, rep):
                continue
            return Failure("heavy", self.inst(e1, rep), tuple(_ground(a, rep) for a in ctx.pos))
        return None

    # ------------------------------------------------------------ unbalanced add effects

    def unbalanced(self, sch: Schema) -> Failure | None:
        """The first add effect some consistent binding leaves unbalanced, or None."""
        for eff in sch.effects:
            adds = self.rel(eff.add)
            ctx = _context(sch, (eff,)) if adds else None
            if ctx is None:
                continue
            for e in adds:
                rep = self._finest(sch, ctx, ctx.base, e)
                if rep is not None and not self._balanced_at(sch, ctx, e, rep):
                    deletes = tuple(_ground(d, rep) for f in sch.effects for d in f.delete)
                    return Failure("unbalanced", self.inst(e, rep), deletes)
        return None

    def _balanced_at(self, sch: Schema, ctx: _Context, e: Atom, rep: Pattern) -> bool:
        """Success conditions for add effect `e` under pattern `rep` (monotone under coarsening)."""
        ae = _ground(e, rep)
        true = [_ground(a, rep) for a in ctx.pos]
        if ae in true:  # already true: the instance's only true atom stays the same
            return True
        theta = self.inst(e, rep)
        false = [_ground(a, rep) for a in ctx.neg]
        inside = next((_ground(a, rep) for a in self.rel(ctx.pos) if self.inst(a, rep) == theta), None)
        if inside is not None:  # the instance's only true atom is surely removed
            match = _Matcher(sch, ctx, rep, true, false)
            if any(match.deletes(f, d, inside) for f in sch.effects for d in f.delete if d[0] == inside[0]):
                return True
        if self.deny:  # the precondition denies every other atom of the instance
            others = ((p.predicate, tuple(theta[k] for k in p.args)) for p in self.inv.parts)
            if all(q == ae or q in false for q in others):
                return True
        return False


class _Matcher:
    """Whether an effect surely deletes a given atom, for some binding of its variables."""

    def __init__(self, sch: Schema, ctx: _Context, rep: Pattern, true: list[Atom], false: list[Atom]) -> None:
        self.sch, self.ctx, self.rep = sch, ctx, rep
        self.pools: dict[tuple[bool, str], list[Atom]] = {}
        for sign, atoms in ((True, true), (False, false)):
            for a in dict.fromkeys(atoms):
                self.pools.setdefault((sign, a[0]), []).append(a)
        self.masks = class_masks(rep, sch.allowed)
        self.consts = {rep[i] for i, c in enumerate(sch.is_const) if c}

    def deletes(self, eff: Effect, d: Atom, target: Atom) -> bool:
        """Whether `eff` deletes `target` (a true atom, as classes) whenever the action runs in
        a state satisfying the context: `d` matches it and `eff`'s condition is implied."""
        b = self._unify(eff, d[1], target[1], {})
        if b is None:
            return False
        lits = [(a, self.pools.get((True, a[0]), [])) for a in eff.pos]
        lits += [(a, self.pools.get((False, a[0]), [])) for a in eff.neg]
        return self._search(eff, lits, 0, b)

    def _unify(self, eff: Effect, terms: Sequence[int], classes: Sequence[int], b: dict[int, int]) -> dict[int, int] | None:
        out = dict(b)
        for x, c in zip(terms, classes):
            if x in eff.params:
                if out.setdefault(x, c) != c:
                    return None
            elif self.rep[x] != c:
                return None
        return out

    def _search(self, eff: Effect, lits: list[tuple[Atom, list[Atom]]], i: int, b: dict[int, int]) -> bool:
        if i == len(lits):
            return self._finish(eff, b)
        atom, pool = lits[i]
        for g in pool:
            nb = self._unify(eff, atom[1], g[1], b)
            if nb is not None and self._search(eff, lits, i + 1, nb):
                return True
        return False

    def _finish(self, eff: Effect, b: dict[int, int]) -> bool:
        """Equalities, inequalities and the variables' types under binding `b`."""
        b = dict(b)

        def cls(x: int) -> int | None:
            return b.get(x) if x in eff.params else self.rep[x]

        for x, y in eff.eq:
            cx, cy = cls(x), cls(y)
            if cx is None and cy is None:
                return False
            if cx is None:
                b[x] = cy  # type: ignore[assignment]
            elif cy is None:
                b[y] = cx
            elif cx != cy:
                return False
        for x, y in eff.neq:
            cx, cy = cls(x), cls(y)
            if cx is None or cy is None or not self._distinct(cx, cy):
                return False
        for v in eff.params:
            allowed = self.sch.allowed[v]
            if v in b:
                if self.masks[b[v]] & ~allowed:
                    return False
            elif not allowed:
                return False
        return True

    def _distinct(self, c1: int, c2: int) -> bool:
        """Whether classes `c1` and `c2` denote different objects in every consistent coarsening."""
        if c1 == c2:
            return False
        if c1 in self.consts and c2 in self.consts:
            return True
        if not self.masks[c1] & self.masks[c2]:
            return True
        return any({self.rep[a], self.rep[b]} == {c1, c2} for a, b in self.ctx.neq)
