"""The `pddl` package's formulas as lifted STRIPS schemas: conjunctive preconditions, add/delete lists."""

from __future__ import annotations

from collections.abc import Iterable

from fss_sat.domain.model import ROOT_TYPE, LiftedAtom, LiftedLiteral
from fss_sat.errors import PddlError


def type_union(tags: Iterable[str]) -> tuple[str, ...]:
    tags = sorted(t.lower() for t in tags)
    return tuple(tags) if tags else (ROOT_TYPE,)


def term(t) -> str:
    from pddl.logic.terms import Variable

    return f"?{t.name.lower()}" if isinstance(t, Variable) else t.name.lower()


def conjuncts(formula, action: str, where: str) -> list[LiftedLiteral]:
    """Flatten a precondition into literals; reject anything that is not a conjunction."""
    from pddl.logic.base import And, Not
    from pddl.logic.predicates import EqualTo, Predicate

    if formula is None:
        return []
    if isinstance(formula, And):
        return [lit for op in formula.operands for lit in conjuncts(op, action, where)]
    if isinstance(formula, Predicate):
        return [LiftedLiteral(LiftedAtom(formula.name.lower(), tuple(term(t) for t in formula.terms)), True)]
    if isinstance(formula, EqualTo):
        return [LiftedLiteral(LiftedAtom("=", (term(formula.left), term(formula.right))), True)]
    if isinstance(formula, Not):
        inner = conjuncts(formula.argument, action, where)
        if len(inner) == 1 and inner[0].positive:
            return [LiftedLiteral(inner[0].atom, False)]
    raise PddlError(f"{where}: action '{action}': unsupported precondition {_construct(formula)}")


def effects(effect, action: str, where: str) -> tuple[list[LiftedAtom], list[LiftedAtom]]:
    from pddl.logic.base import And, Not
    from pddl.logic.predicates import Predicate

    add: list[LiftedAtom] = []
    delete: list[LiftedAtom] = []

    def walk(e) -> None:
        if e is None:
            return
        if isinstance(e, And):
            for op in e.operands:
                walk(op)
        elif isinstance(e, Predicate):
            add.append(LiftedAtom(e.name.lower(), tuple(term(t) for t in e.terms)))
        elif isinstance(e, Not) and isinstance(e.argument, Predicate):
            a = e.argument
            delete.append(LiftedAtom(a.name.lower(), tuple(term(t) for t in a.terms)))
        else:
            raise PddlError(f"{where}: action '{action}': unsupported effect {_construct(e)}")

    walk(effect)
    return add, delete


def _construct(node) -> str:
    names = {
        "When": "conditional effect (when)",
        "Forall": "universally quantified effect (forall)",
        "ForallCondition": "universal quantifier (forall)",
        "ExistsCondition": "existential quantifier (exists)",
        "Or": "disjunction (or)",
        "Imply": "implication (imply)",
        "OneOf": "non-deterministic effect (oneof)",
    }
    kind = type(node).__name__
    if kind in names:
        return f"{names[kind]} '{node}'"
    if "Function" in kind or kind in {"Increase", "Decrease", "Assign", "ScaleUp", "ScaleDown"} or "Than" in kind:
        return f"numeric fluent expression '{node}'"
    return f"'{node}' ({kind})"


