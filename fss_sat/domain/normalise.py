"""ADL formulas of the positioned parse tree in normal form (Helmert 2009, sections 4-5).

Preconditions, `when` conditions, `:derived` bodies and goals are read from the Lark tree (so
quantified variables keep source order and every refusal names FILE:LINE:COL; the reading is
`fss_sat.domain.read_formula`) into a small formula tree, then normalised, deterministically:

1. negation normal form: `(imply a b)` is `(or (not a) b)`; `not` is pushed down to the atoms
   (De Morgan; `not forall` is `exists not`, `not exists` is `forall not`);
2. `forall` becomes the conjunction of its body over every object of the variables' types
   (the problem's objects are known when a task is lifted);
3. disjunctive normal form: `and` distributes over `or`, and each `exists` variable becomes a
   fresh hidden parameter of the disjuncts it occurs in (`?z`, then `?z@2`, ... per action).

A `Disjunct` is `(hidden parameters, literals)`. Literals that are decided here drop out
before the product is formed: equality between equal terms or two distinct constants, and
static atoms, from the problem's `:init`: over constants only by the `:init` list
(`Lifter.static`), and with variables false when no `:init` atom matches them
(`Lifter.matches`; so, for instance,
the copy of a `forall` body for an object that is part of nothing drops out before the
product is formed); a disjunction with a true member is true, complementary or duplicate
literals are folded, and a disjunct without hidden parameters absorbs every disjunct
containing its literals. A quantifier over a type that is not declared is a `PddlError`
(`Lifter.types`).
Quantified variables of a formula are renamed `?v#k` while it is read and only get their final
names in step 3, so shadowing and `forall` copies never capture a variable.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from fss_sat.domain.model import LiftedAtom, LiftedLiteral
from fss_sat.errors import PddlError

Params = tuple[tuple[str, tuple[str, ...]], ...]
Disjunct = tuple[Params, tuple[LiftedLiteral, ...]]
MAX_DISJUNCTS = 1024
"""Most disjuncts one normalised formula may have (its DNF can be exponential in its size)."""


@dataclass(frozen=True, slots=True)
class Lit:
    atom: LiftedAtom
    positive: bool = True


@dataclass(frozen=True, slots=True)
class Op:
    kind: str  # "and" | "or" | "not"
    parts: tuple[Formula, ...]


@dataclass(frozen=True, slots=True)
class Quant:
    kind: str  # "forall" | "exists"
    params: Params
    body: Formula


Formula = Lit | Op | Quant
TRUE = Op("and", ())


@dataclass(frozen=True)
class Lifter:
    """What reading a formula needs: the file, declared predicates and constants, derived
    predicates (never effects), the objects of a type union (for `forall`), the truth of a
    decided atom over constants (`static`; None: not decided), whether an atom with variables
    can hold at all (`matches`; False: under no binding; None: not known) and the declared
    types (None: not checked)."""

    path: str
    arity: Mapping[str, int]
    constants: frozenset[str]
    derived: frozenset[str]
    objects_of: Callable[[tuple[str, ...]], Sequence[str]]
    static: Callable[[LiftedAtom], bool | None] = lambda atom: None  # truth of a decided atom
    types: frozenset[str] | None = None
    matches: Callable[[LiftedAtom], bool | None] | None = None

    def at(self, node) -> str:
        from fss_sat.domain.tree import node_position

        line, col = node_position(node)
        return f"{self.path}:{line}:{col}"


class Names:
    """Fresh variable names within one action, rule or goal (`?z`, `?z@2`, ...)."""

    def __init__(self, used: Sequence[str] = ()) -> None:
        self.used = set(used)
        self.k = 0

    def fresh(self, base: str) -> str:
        name, n = base, 1
        while name in self.used:
            n += 1
            name = f"{base}@{n}"
        self.used.add(name)
        return name

    def provisional(self, base: str) -> str:
        self.k += 1
        return f"{base}#{self.k}"


def base_name(var: str) -> str:
    return var.split("#", 1)[0].split("@", 1)[0]


# ---------------------------------------------------------------- normal form


def nnf(f: Formula, positive: bool = True) -> Formula:
    """Negation normal form: `not` only on literals."""
    if isinstance(f, Lit):
        return Lit(f.atom, f.positive == positive)
    if isinstance(f, Quant):
        kind = f.kind if positive else ("exists" if f.kind == "forall" else "forall")
        return Quant(kind, f.params, nnf(f.body, positive))
    if f.kind == "not":
        return nnf(f.parts[0], not positive)
    kind = f.kind if positive else ("or" if f.kind == "and" else "and")
    return Op(kind, tuple(nnf(p, positive) for p in f.parts))


def dnf(f: Formula, lf: Lifter, names: Names, where: str, env: Mapping[str, str] | None = None) -> list[Disjunct]:
    """Disjunctive normal form of an NNF formula, simplified (see the module docstring)."""
    out: list[Disjunct] = []
    seen: set[Disjunct] = set()
    for d in _dnf(f, dict(env or {}), lf, names, where):
        s = _simplify(d, lf)
        if s is not None and s not in seen:
            seen.add(s)
            out.append(s)
    return out


_TRUE: list[Disjunct] = [((), ())]


class TooMany(PddlError):
    """A normal form past `MAX_DISJUNCTS` (the message names where)."""


def _too_many(where: str) -> PddlError:
    return TooMany(f"{where}: the formula has more than {MAX_DISJUNCTS} disjuncts in disjunctive normal form")


def free_variables(f: Formula) -> set[str]:
    """The variables of `f` that no quantifier of `f` binds."""
    if isinstance(f, Lit):
        return {a for a in f.atom.args if a.startswith("?")}
    if isinstance(f, Op):
        return set().union(*(free_variables(p) for p in f.parts))
    return free_variables(f.body) - {v for v, _ in f.params}


Axiom = tuple[LiftedAtom, Params, Formula]  # head, its typed parameters, its definition


def axiomatise(f: Formula, types: Mapping[str, tuple[str, ...]], base: str, *,
               universal_only: bool = False) -> tuple[Formula, list[Axiom]]:
    """`f` (in NNF) with each outermost quantified subformula replaced by a literal of a new
    predicate, and `(head, head parameters, definition)` of each, as Fast Downward's axioms.

    `(exists ?x g)` becomes `(A v...)` with `A` defined by it, `(forall ?x g)` becomes
    `(not (A v...))` with `A` defined by `(exists ?x (not g))`; `v...` are its free variables,
    in the order of `types` (which gives their types); `A` is `base` and a count. A
    subformula whose free variables `types` does not type is kept as it is.

    `universal_only` keeps every `exists` (its variables stay hidden parameters of the
    disjuncts, so they are typed for what lies below) and replaces the outermost `forall`s
    under them: this is what a precondition or a `:derived` body needs, whose own top-level
    `exists` would otherwise become a predicate defined by itself.
    """
    found: list[Axiom] = []
    scope = dict(types)

    def walk(g: Formula) -> Formula:
        if isinstance(g, Lit):
            return g
        if isinstance(g, Op):
            return Op(g.kind, tuple(walk(p) for p in g.parts))
        if universal_only and g.kind == "exists":
            saved = {v: scope.get(v) for v, _ in g.params}
            scope.update(g.params)
            body = walk(g.body)
            for v, t in saved.items():
                if t is None:
                    del scope[v]
                else:
                    scope[v] = t
            return Quant("exists", g.params, body)
        free = free_variables(g)
        if not free <= set(scope):
            return g
        params = tuple((v, scope[v]) for v in scope if v in free)
        head = LiftedAtom(f"{base}{len(found) + 1}", tuple(v for v, _ in params))
        if g.kind == "exists":
            found.append((head, params, g))
            return Lit(head, True)
        found.append((head, params, Quant("exists", g.params, nnf(g.body, False))))
        return Lit(head, False)

    return walk(f), found


def _absorb(ds: list[Disjunct]) -> list[Disjunct]:
    """Drop duplicates and disjuncts containing the literals of one without hidden variables.

    Each plain disjunct is indexed by its rarest literal, so a disjunct is tested only against
    those whose rarest literal it contains (the all-pairs test was quadratic)."""
    plain = {frozenset(l) for h, l in ds if not h}
    has_true = frozenset() in plain
    count: dict[LiftedLiteral, int] = {}
    for p in plain:
        for lit in p:
            count[lit] = count.get(lit, 0) + 1
    by_literal: dict[LiftedLiteral, list[frozenset[LiftedLiteral]]] = {}
    for p in plain:
        if p:
            by_literal.setdefault(min(p, key=count.__getitem__), []).append(p)
    out: list[Disjunct] = []
    seen: set[Disjunct] = set()
    for h, l in ds:
        if (h, l) in seen:
            continue
        key = frozenset(l)
        if has_true and (key or h):
            continue
        if any(p < key or (h and p <= key) for lit in key for p in by_literal.get(lit, ())):
            continue
        seen.add((h, l))
        out.append((h, l))
    return out


def _share_no_literal(a: list[Disjunct], b: list[Disjunct]) -> bool:
    """Whether no literal occurs in a disjunct of `a` and in one of `b`."""
    seen = {lit for _, lits in a for lit in lits}
    return not any(lit in seen for _, lits in b for lit in lits)


def _product(parts: list[list[Disjunct]], where: str) -> list[Disjunct]:
    out: list[Disjunct] = _TRUE
    for p in parts:
        if not p:
            return []
        if p == _TRUE:
            continue
        if len(out) * len(p) > MAX_DISJUNCTS * 4:
            raise _too_many(where)
        pairs = [(h1 + h2, l1 + l2) for h1, l1 in out for h2, l2 in p]
        # Both factors are absorbed; with no literal in common, so is their product.
        out = pairs if _share_no_literal(out, p) else _absorb(pairs)
        if len(out) > MAX_DISJUNCTS:
            raise _too_many(where)
    return out


def _dnf(f: Formula, env: dict[str, str], lf: Lifter, names: Names, where: str) -> list[Disjunct]:
    if isinstance(f, Lit):
        atom = LiftedAtom(f.atom.predicate, tuple(env.get(a, a) for a in f.atom.args))
        if atom.predicate == "=":
            x, y = atom.args
            truth = True if x == y else (None if x.startswith("?") or y.startswith("?") else False)
        elif not any(a.startswith("?") for a in atom.args):
            truth = lf.static(atom)
        else:
            truth = False if lf.matches is not None and lf.matches(atom) is False else None
        if truth is not None:
            return _TRUE if truth == f.positive else []
        return [((), (LiftedLiteral(atom, f.positive),))]
    if isinstance(f, Op):
        parts = [_dnf(p, env, lf, names, where) for p in f.parts]
        if f.kind == "and":
            return _product(parts, where)
        if any(p == _TRUE for p in parts):
            return _TRUE
        out = _absorb([d for p in parts for d in p])
        if len(out) > MAX_DISJUNCTS:
            raise _too_many(where)
        return out
    if f.kind == "exists":
        inner = dict(env)
        hidden = []
        for v, types in f.params:
            inner[v] = names.fresh(base_name(v))
            hidden.append((inner[v], types))
        out = [_simplify((tuple(hidden) + h, lits), lf) for h, lits in _dnf(f.body, inner, lf, names, where)]
        return _absorb([d for d in out if d is not None])
    domains = [lf.objects_of(types) for _, types in f.params]
    copies = []
    for combo in itertools.product(*domains):
        inner = dict(env)
        inner.update((v, o) for (v, _), o in zip(f.params, combo))
        copies.append(_dnf(f.body, inner, lf, names, where))
    return _product(copies, where)


def _simplify(d: Disjunct, lf: Lifter) -> Disjunct | None:
    """Fold decided equalities, duplicate and complementary literals, unused hidden variables."""
    hidden, lits = d
    out: list[LiftedLiteral] = []
    for lit in lits:
        if lit.atom.predicate == "=":
            x, y = lit.atom.args
            if x == y or not (x.startswith("?") or y.startswith("?")):
                if (x == y) != lit.positive:
                    return None
                continue
        if LiftedLiteral(lit.atom, not lit.positive) in out:
            return None
        if lit not in out:
            out.append(lit)
    used = {a for lit in out for a in lit.atom.args}
    kept = []
    for v, types in hidden:
        if v in used:
            kept.append((v, types))
        elif not lf.objects_of(types):  # `exists` over an empty type: false
            return None
    return tuple(kept), tuple(out)
