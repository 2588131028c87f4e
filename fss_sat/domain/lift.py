"""Actions, `:derived` rules and goals of the parse tree as lifted normal-form schemas.

An action becomes one `ActionSchema` per disjunct of its precondition's DNF (see
`fss_sat.domain.normalise`), with the disjunct's `exists` variables appended to its
parameters (`n_hidden` of them: they are not part of a ground action's name). Its effect is
split into simple add/delete lists and `LiftedEffect`s: a `forall` contributes its variables,
a `when` its condition (normalised the same way: its `exists` variables become further
effect parameters, since `(when (exists ?y c) e)` is `(forall ?y (when c e))` when `e` does
not mention `?y`, and a disjunctive condition gives one `LiftedEffect` per disjunct, which is
exact because effects are idempotent). Every split schema shares the same effects.

A precondition or `:derived` body past `SPLIT_DISJUNCTS` disjuncts has its universal
quantifiers replaced by derived predicates first (`dnf_or_axioms`). A `when` condition whose
normal form is past `MAX_DISJUNCTS` even so (a negated `exists`
over objects that a parameter leaves open, say) has each outermost quantified subformula
replaced by a literal of a new derived predicate (`normalise.axiomatise`, as Fast Downward's
axioms), named `ACTION@GROUP.K` (no PDDL name holds `@`): its rules (`Axioms`) are compiled
per ground binding by `fss_sat.domain.derived`, where static atoms and equality are decided,
so the condition stays small and exact.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from fss_sat.domain.model import ActionSchema, LiftedAtom, LiftedEffect, LiftedLiteral
from fss_sat.domain.normalise import TRUE, Disjunct, Lifter, Names, Params, TooMany, axiomatise, dnf, nnf
from fss_sat.domain.read_formula import check_types, child, keyword, read_atom, read_gd, typed_vars
from fss_sat.errors import PddlError


def term(t) -> str:
    from pddl.logic.terms import Variable

    return f"?{t.name.lower()}" if isinstance(t, Variable) else t.name.lower()


@dataclass(frozen=True, slots=True)
class DerivedRule:
    """`head` holds for every binding of `params` (head variables, then hidden `exists`
    variables) under which every literal of `body` holds."""

    head: LiftedAtom
    params: Params
    body: tuple[LiftedLiteral, ...]
    where: str  # FILE:LINE:COL of the `:derived` rule


@dataclass
class Axioms:
    """Derived predicates made for effect conditions (`axiomatise`): parameters by name, rules."""

    heads: dict[str, Params] = field(default_factory=dict)
    rules: list[DerivedRule] = field(default_factory=list)


def lift_action(tree, lf: Lifter, axioms: Axioms | None = None) -> list[ActionSchema]:
    """The normal-form schemas of one `action_def` subtree (none if the precondition is false);
    `axioms` collects the derived predicates of effect conditions past the budget (None: those
    are an error)."""
    from fss_sat.domain.tree import direct_names

    pos = direct_names(tree)[0]
    owner = f"action '{pos.name}'"
    where = f"{lf.path}:{pos.line}:{pos.column}"
    params = typed_vars(child(child(tree, "action_parameters"), "typed_list_variable"))
    env = {v: v for v, _ in params}
    names = Names(env)
    body = child(tree, "action_body_def")
    pre_tree = child(body, "emptyor_pregd") if body is not None else None
    eff_tree = child(body, "emptyor_effect") if body is not None else None
    gd = child(pre_tree, "gd") if pre_tree is not None else None
    add, delete, cond = lift_effects(eff_tree, env, names, lf, owner, where, axioms, pos.name, dict(params))
    pre = nnf(read_gd(gd, env, names, lf, owner)) if gd is not None else TRUE
    out = []
    label = f"{where}: {owner}: precondition"
    for hidden, lits in dnf_or_axioms(pre, lf, names, label, dict(params), f"{pos.name}@pre.", axioms, where):
        out.append(ActionSchema(pos.name, tuple(params) + hidden, lits, add, delete, cond, n_hidden=len(hidden)))
    return out


def lift_effects(tree, env: dict[str, str], names: Names, lf: Lifter, owner: str, where: str,
                 axioms: Axioms | None = None, action: str = "", types: dict[str, tuple[str, ...]] | None = None):
    """`(add, delete, cond_effects)` of an `emptyor_effect` subtree (`axioms`, `action` and the
    action's parameter `types`: for conditions past the budget, see the module docstring)."""
    from fss_sat.domain.ast import Node

    # contexts in source order: (forall params, when conditions) -> (adds, deletes)
    groups: dict[int, tuple[Params, tuple, list[LiftedAtom], list[LiftedAtom]]] = {}
    top = 0
    groups[top] = ((), (), [], [])

    def p_effect(node, env, key: int) -> None:
        atom_node = child(node, "atomic_formula_term")
        if atom_node is None:
            raise PddlError(f"{lf.at(node)}: {owner}: numeric effect '{keyword(child(node, 'num_effect'))}' is not supported (numeric fluents)")
        atom = read_atom(atom_node, env, lf, owner, False)
        if atom.predicate == "=":
            raise PddlError(f"{lf.at(atom_node)}: {owner}: an equality cannot be an effect")
        if atom.predicate in lf.derived:
            raise PddlError(f"{lf.at(atom_node)}: {owner}: derived predicate '{atom.predicate}' cannot be an effect")
        groups[key][3 if keyword(node) == "not" else 2].append(atom)

    def walk(node, env, key: int) -> None:
        if node is None or not isinstance(node, Node):
            return
        kw = keyword(node)
        if node.data in ("emptyor_effect", "effect", "cond_effect") or (node.data == "c_effect" and not kw):
            for c in node.children:
                if isinstance(c, Node):
                    (p_effect if c.data == "p_effect" else walk)(c, env, key)
        elif node.data == "p_effect":
            p_effect(node, env, key)
        elif kw == "forall":
            check_types(child(node, "typed_list_variable"), lf, owner)
            inner = dict(env)
            fv = []
            for v, types in typed_vars(child(node, "typed_list_variable")):
                inner[v] = names.fresh(v)
                fv.append((inner[v], types))
            params, conds = groups[key][0], groups[key][1]
            new = len(groups)
            groups[new] = (params + tuple(fv), conds, [], [])
            walk(child(node, "effect"), inner, new)
        elif kw == "when":
            params, conds = groups[key][0], groups[key][1]
            cond = read_gd(child(node, "gd"), env, names, lf, owner)
            new = len(groups)
            groups[new] = (params, conds + (cond,), [], [])
            walk(child(node, "cond_effect"), env, new)
        elif kw == "oneof":
            raise PddlError(f"{lf.at(node)}: {owner}: non-deterministic effect (oneof) is not supported")
        else:  # pragma: no cover - the grammar has no other effect
            raise PddlError(f"{lf.at(node)}: {owner}: unsupported effect '{kw}'")

    walk(tree, env, top)
    add = list(groups[top][2])
    delete = list(groups[top][3])
    cond: list[LiftedEffect] = []
    for key in sorted(groups)[1:]:
        params, conds, adds, dels = groups[key]
        if not adds and not dels:
            continue
        formula = nnf(conds[0] if len(conds) == 1 else _conj(conds))
        label = f"{where}: {owner}: effect condition"
        try:
            disjuncts = dnf(formula, lf, names, label)
        except TooMany:
            if axioms is None:
                raise
            formula, found = axiomatise(formula, {**(types or {}), **dict(params)}, f"{action}@{key}.")
            if not found:
                raise
            for head, head_params, definition in found:
                axioms.heads[head.predicate] = head_params
                for hidden, lits in dnf(definition, lf, Names(head.args), label):
                    axioms.rules.append(DerivedRule(head, head_params + hidden, lits, where))
            disjuncts = dnf(formula, lf, names, label)
        for hidden, lits in disjuncts:
            if not params and not hidden and not lits:
                add.extend(adds)
                delete.extend(dels)
            else:
                cond.append(LiftedEffect(params + hidden, lits, tuple(adds), tuple(dels)))
    return tuple(add), tuple(delete), tuple(cond)


def _conj(parts: tuple):
    from fss_sat.domain.normalise import Op

    return Op("and", parts)


SPLIT_DISJUNCTS = 16
"""Most DNF disjuncts a precondition or `:derived` body is split into before its universal
quantifiers become derived predicates instead. Each disjunct is a lifted schema (or rule) that
relaxed grounding joins on its own, while a derived predicate is decided once per ground binding,
with the static atoms known: assembly's `forall ?res (imply (requires ?w ?res) ...)` splits
into 392 schemas, whose joins cost 3x its whole load, for the same 114 ground actions."""


def dnf_or_axioms(formula, lf: Lifter, names: Names, label: str, types: dict[str, tuple[str, ...]], base: str,
                  axioms: Axioms | None, where: str):
    """The DNF of a precondition or `:derived` body (NNF); past `SPLIT_DISJUNCTS` disjuncts (or
    `MAX_DISJUNCTS`, where the DNF itself is refused), with its outermost `forall`s under its
    `exists` replaced by negated literals of new derived predicates named `base` and a count
    (`axiomatise(universal_only=True)`, as Fast Downward's translator compiles universal
    conditions), whose rules `axioms` collects. Their own bodies are treated the same way, so no
    exponential limit is left to hit where `forall` is the cause. Without `axioms`, or with no
    `forall` to replace, the DNF stands (past `MAX_DISJUNCTS`: the `TooMany` error)."""
    try:
        disjuncts = dnf(formula, lf, names, label)
    except TooMany:
        if axioms is None:
            raise
        reduced, found = axiomatise(formula, types, base, universal_only=True)
        if not found:
            raise
    else:
        if axioms is None or len(disjuncts) <= SPLIT_DISJUNCTS:
            return disjuncts
        reduced, found = axiomatise(formula, types, base, universal_only=True)
        if not found:
            return disjuncts
    for head, head_params, definition in found:
        axioms.heads[head.predicate] = head_params
        for hidden, lits in dnf_or_axioms(definition, lf, Names(head.args), label, dict(head_params),
                                          f"{head.predicate}.", axioms, where):
            axioms.rules.append(DerivedRule(head, head_params + hidden, lits, where))
    return dnf(reduced, lf, names, label)


def lift_derived(tree, lf: Lifter, axioms: Axioms | None = None) -> list[DerivedRule]:
    """The rules of one `derived_predicates` subtree: one per disjunct of its body (`axioms`
    collects the derived predicates made for a body past the budget, see `dnf_or_axioms`)."""
    from fss_sat.domain.tree import direct_names

    skel = child(tree, "atomic_formula_skeleton")
    pos = direct_names(skel)[0]
    where = f"{lf.path}:{pos.line}:{pos.column}"
    owner = f"derived predicate '{pos.name}'"
    head_vars = typed_vars(child(skel, "typed_list_variable"))
    if pos.name not in lf.arity:
        raise PddlError(f"{where}: {owner} is not declared in :predicates")
    if lf.arity[pos.name] != len(head_vars):
        raise PddlError(f"{where}: {owner} takes {lf.arity[pos.name]} arguments, got {len(head_vars)}")
    if len({v for v, _ in head_vars}) != len(head_vars):
        raise PddlError(f"{where}: {owner} declares a parameter twice")
    env = {v: v for v, _ in head_vars}
    names = Names(env)
    body = nnf(read_gd(child(tree, "gd"), env, names, lf, owner, check=True))
    head = LiftedAtom(pos.name, tuple(v for v, _ in head_vars))
    disjuncts = dnf_or_axioms(body, lf, names, where, dict(head_vars), f"{pos.name}@{pos.line}.", axioms, where)
    return [DerivedRule(head, tuple(head_vars) + hidden, lits, where) for hidden, lits in disjuncts]


def lift_goal(tree, lf: Lifter) -> list[Disjunct]:
    """The disjuncts of a problem's `goal` subtree (hidden variables are its `exists`)."""
    gd = child(tree, "gd")
    names = Names()
    formula = nnf(read_gd(gd, {}, names, lf, "the goal", check=True))
    return dnf(formula, lf, names, f"{lf.at(gd)}: the goal")
