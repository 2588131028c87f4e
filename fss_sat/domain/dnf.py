"""Ground conditions as disjunctive normal forms over feature literals.

A literal is a signed int: `i + 1` says feature i is true, `-(i + 1)` that it is false. A cube
(conjunction) is a sorted tuple of literals with no complementary pair; a DNF is a sorted tuple
of cubes with none subsumed by another (`absorb`), so equal up-sets have one spelling and
fixpoints over DNFs terminate. `FALSE` is `()`, `TRUE` is `((),)`. Every function returns that
canonical form and raises `TooLarge` past `limit` cubes, which callers turn into an error
naming the construct that grew too large.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence

Cube = tuple[int, ...]
DNF = tuple[Cube, ...]

FALSE: DNF = ()
TRUE: DNF = ((),)
LIMIT = 20_000
"""Most cubes one DNF may hold (a guard against exponential normal forms)."""


class TooLarge(Exception):
    """A normal form grew past its limit (callers raise a positioned `GroundingError`)."""


def cube(lits: Iterable[int]) -> Cube | None:
    """The canonical cube of `lits`, or None when it holds a complementary pair."""
    s = set(lits)
    if any(-x in s for x in s):
        return None
    return tuple(sorted(s, key=lambda x: (abs(x), x)))


def absorb(cubes: Iterable[Sequence[int]], limit: int = LIMIT) -> DNF:
    """Canonical DNF: complementary cubes dropped, duplicates and subsumed cubes removed.

    The cubes are taken shortest first (ties: by literals); one is kept unless a kept cube is a
    subset of it. That test is the cheaper of two exact ones, per cube: look up each of its
    sub-cubes of a length some kept cube has (a hash set), or count, through an index from
    literal to the kept cubes holding it, how many of each kept cube's literals it holds.
    """
    uniq: dict[Cube, None] = {}
    for c in cubes:
        k = cube(c)
        if k is not None:
            uniq[k] = None
    ordered = sorted(uniq, key=lambda c: (len(c), [(abs(x), x) for x in c]))
    if ordered and not ordered[0]:  # the empty cube subsumes every other
        return ((),)
    kept: list[Cube] = []
    keys: set[Cube] = set()
    lengths: list[int] = []  # distinct lengths of kept cubes, ascending
    by_lit: dict[int, list[int]] = {}  # literal -> indices of the kept cubes holding it
    for c in ordered:
        n = len(c)
        if lengths and _subsumed(c, n, kept, keys, lengths, by_lit):
            continue
        for x in c:
            by_lit.setdefault(x, []).append(len(kept))
        kept.append(c)
        keys.add(c)
        if not lengths or lengths[-1] != n:
            lengths.append(n)
        if len(kept) > limit:
            raise TooLarge(f"more than {limit} cases")
    return tuple(kept)


def _subsumed(c: Cube, n: int, kept: list[Cube], keys: set[Cube], lengths: list[int], by_lit: dict[int, list[int]]) -> bool:
    """Whether some kept cube (each at most as long as `c`, none equal to it) is a subset of `c`."""
    shorter = [k for k in lengths if k < n]
    if not shorter:
        return False
    ways = sum(math.comb(n, k) for k in shorter)
    cost = sum(len(by_lit.get(x, ())) for x in c)
    if ways <= cost:
        return any(sub in keys for k in shorter for sub in itertools.combinations(c, k))
    count: dict[int, int] = {}
    for x in c:
        for i in by_lit.get(x, ()):
            v = count.get(i, 0) + 1
            if v == len(kept[i]):
                return True
            count[i] = v
    return False


def disjoin(*dnfs: DNF, limit: int = LIMIT) -> DNF:
    return absorb((c for d in dnfs for c in d), limit)


def conjoin(*dnfs: DNF, limit: int = LIMIT) -> DNF:
    """The DNF of the conjunction (distributing products, absorbing after each factor)."""
    out: DNF = TRUE
    for d in dnfs:
        if not d:
            return FALSE
        if len(out) * len(d) > limit * 8:
            raise TooLarge(f"more than {limit} cases")
        out = absorb((a + b for a in out for b in d), limit)
        if not out:
            return FALSE
    return out


def negate(d: DNF, limit: int = LIMIT) -> DNF:
    """The DNF of the negation: one complemented literal of every cube, in all combinations."""
    return conjoin(*(tuple((-x,) for x in c) for c in d), limit=limit)


def holds(d: DNF, true: Sequence[bool]) -> bool:
    """Whether the DNF holds in a state given as one bool per feature."""
    return any(all(true[abs(x) - 1] == (x > 0) for x in c) for c in d)


def disjoint(d: DNF, limit: int = LIMIT) -> DNF:
    """An equivalent DNF whose cubes are pairwise exclusive (at most one holds in any state).

    Shannon expansion on the most frequent variable (ties: the lowest feature), positive
    branch first; a branch left with one cube keeps it whole. Deterministic.
    """
    d = absorb(d, limit)
    if len(d) <= 1:
        return d
    out: list[Cube] = []

    def rec(cubes: list[frozenset[int]], path: tuple[int, ...]) -> None:
        if not cubes:
            return
        if any(not c for c in cubes):
            out.append(path)
        elif len(cubes) == 1:
            out.append(path + tuple(cubes[0]))
        else:
            count: dict[int, int] = {}
            for c in cubes:
                for x in c:
                    count[abs(x)] = count.get(abs(x), 0) + 1
            v = min(count, key=lambda k: (-count[k], k))
            for lit in (v, -v):
                rec([c - {lit} for c in cubes if -lit not in c], path + (lit,))
        if len(out) > limit:
            raise TooLarge(f"more than {limit} exclusive cases")

    rec([frozenset(c) for c in d], ())
    return tuple(t for t in (cube(c) for c in out) if t is not None)
