"""ADL formulas read from the positioned parse tree into the formula tree of `normalise`.

Preconditions, `when` conditions, `:derived` bodies and goals are read from the Lark tree, not
from the `pddl` package's objects, so quantified variables keep source order and every refusal
(an undeclared variable, predicate, constant or quantified type, a wrong arity, a numeric
comparison) names FILE:LINE:COL. Quantified variables get provisional names (`?v#k`,
`Names.provisional`) while a formula is read; `normalise.dnf` gives them their final names.
"""

from __future__ import annotations

from collections.abc import Mapping

from fss_sat.domain.model import ROOT_TYPE, LiftedAtom
from fss_sat.domain.normalise import Formula, Lifter, Lit, Names, Op, Quant
from fss_sat.errors import PddlError


def type_union(tags) -> tuple[str, ...]:
    """Sorted lower-case type names; `object` for none."""
    tags = sorted(t.lower() for t in tags)
    return tuple(tags) if tags else (ROOT_TYPE,)


def typed_vars(tlv) -> list[tuple[str, tuple[str, ...]]]:
    """`(?name, types)` of a `typed_list_variable`, in source order (untyped: `object`)."""
    from fss_sat.domain.ast import Leaf, Node

    out: list[tuple[str, tuple[str, ...]]] = []
    pending: list[str] = []
    children = list(tlv.children) if tlv is not None else []
    i = 0
    while i < len(children):
        c = children[i]
        if isinstance(c, Leaf) and c.type == "TYPE_SEP":
            t = children[i + 1]
            names = [x.value for x in (t.scan_values(lambda v: isinstance(v, Leaf)) if isinstance(t, Node) else [t])
                     if x.type in ("NAME", "OBJECT")]
            out.extend((f"?{v}", type_union(names)) for v in pending)
            pending = []
            i += 2
            continue
        if isinstance(c, Leaf) and c.type == "NAME":
            pending.append(c.value.lower())
        i += 1
    out.extend((f"?{v}", type_union(())) for v in pending)
    return out


def check_types(tlv, lf: Lifter, owner: str) -> None:
    """`PddlError` at the first type of a quantifier's `typed_list_variable` that is not declared."""
    from fss_sat.domain.ast import Leaf, Node

    if lf.types is None or tlv is None:
        return
    pending: list[str] = []
    children = list(tlv.children)
    for i, c in enumerate(children):
        if isinstance(c, Leaf) and c.type == "TYPE_SEP":
            t = children[i + 1]
            for tok in (t.scan_values(lambda v: isinstance(v, Leaf)) if isinstance(t, Node) else [t]):
                if tok.type == "NAME" and tok.value.lower() not in lf.types:
                    which = " ".join(f"?{v}" for v in pending)
                    raise PddlError(f"{lf.at(tok)}: {owner} quantifies {which} over undeclared type '{tok.value.lower()}'")
            pending = []
        elif isinstance(c, Leaf) and c.type == "NAME" and not (i and isinstance(children[i - 1], Leaf)
                                                                 and children[i - 1].type == "TYPE_SEP"):
            pending.append(c.value.lower())


def child(node, data: str):
    """The first direct subtree of `node` named `data`, or None."""
    from fss_sat.domain.ast import Node

    for c in getattr(node, "children", ()):
        if isinstance(c, Node) and c.data == data:
            return c
    return None


def keyword(node) -> str:
    """The keyword token after `(` in a tree (`and`, `forall`, ...), lower-cased; '' if none."""
    from fss_sat.domain.ast import Leaf

    toks = [c for c in node.children[:2] if isinstance(c, Leaf)]
    return toks[1].value.lower() if len(toks) == 2 and toks[0].type == "LPAR" else ""


def read_atom(node, env: Mapping[str, str], lf: Lifter, owner: str, check: bool) -> LiftedAtom:
    """An `atomic_formula_term`; with `check`, declarations are verified (derived rules, goals)."""
    from fss_sat.domain.ast import Leaf

    head = node.children[1]
    pred = "=" if head.type == "EQUAL_OP" else head.value.lower()
    args: list[str] = []
    for t in node.children[2:-1]:
        if isinstance(t, Leaf):
            v = f"?{t.value.lower()}"
            if v not in env:
                raise PddlError(f"{lf.at(t)}: {owner} uses undeclared variable {v}")
            args.append(env[v])
        else:
            c = t.children[0]
            name = c.value.lower()
            if check and name not in lf.constants:
                raise PddlError(f"{lf.at(c)}: {owner} uses '{name}', which is not a declared constant or object")
            args.append(name)
    if check and pred != "=":
        if pred not in lf.arity:
            raise PddlError(f"{lf.at(head)}: {owner} uses undeclared predicate '{pred}'")
        if lf.arity[pred] != len(args):
            raise PddlError(f"{lf.at(head)}: {owner}: predicate '{pred}' takes {lf.arity[pred]} arguments, got {len(args)}")
    return LiftedAtom(pred, tuple(args))


def read_gd(node, env: Mapping[str, str], names: Names, lf: Lifter, owner: str, check: bool = False) -> Formula:
    """A `gd` subtree as a `Formula` (quantified variables get provisional names)."""
    from fss_sat.domain.ast import Node

    first = node.children[0]
    if isinstance(first, Node) and first.data == "atomic_formula_term":
        return Lit(read_atom(first, env, lf, owner, check))
    kw = keyword(node)
    gds = [c for c in node.children if isinstance(c, Node) and c.data == "gd"]
    if kw in ("and", "or"):
        return Op(kw, tuple(read_gd(g, env, names, lf, owner, check) for g in gds))
    if kw == "not":
        return Op("not", (read_gd(gds[0], env, names, lf, owner, check),))
    if kw == "imply":
        a, b = (read_gd(g, env, names, lf, owner, check) for g in gds)
        return Op("or", (Op("not", (a,)), b))
    if kw in ("forall", "exists"):
        check_types(child(node, "typed_list_variable"), lf, owner)
        qv = typed_vars(child(node, "typed_list_variable"))
        inner = dict(env)
        params = []
        for v, types in qv:
            inner[v] = names.provisional(v)
            params.append((inner[v], types))
        return Quant(kw, tuple(params), read_gd(gds[0], inner, names, lf, owner, check))
    raise PddlError(f"{lf.at(node)}: {owner}: numeric comparison '{kw}' is not supported (numeric fluents)")
