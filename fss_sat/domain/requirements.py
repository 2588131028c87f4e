"""Requirement flags of a PDDL parse tree, and the constructs fss_sat refuses.

`declared_requirements` reads the `:requirements` flags with what they imply (`implied`);
`missing_requirements` finds the first use of each construct whose flag is not declared (the
parser warns and adds the flag, or refuses it under `strict`); `refuse_unsupported` stops at
the first numeric or non-deterministic construct, naming it with FILE:LINE:COL, before the
`pddl` package's transformer sees the tree.
"""

from __future__ import annotations

from fss_sat.domain.tree import Pos, subtrees
from fss_sat.errors import PddlError

# flags that imply others, as the `pddl` package and the PDDL manuals read them
_IMPLIES = {
    ":adl": (":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality",
             ":quantified-preconditions", ":conditional-effects"),
    ":quantified-preconditions": (":universal-preconditions", ":existential-preconditions"),
    ":fluents": (":numeric-fluents", ":object-fluents"),
}


def declared_requirements(tree) -> set[str]:
    """The `:requirements` flags of a domain or problem tree, lower-cased, with what they imply."""
    from fss_sat.domain.ast import Leaf

    flags = {t.value.lower() for sub in subtrees(tree, "requirements") for t in sub.children[2:-1] if isinstance(t, Leaf)}
    return implied(flags)


def implied(flags: set[str]) -> set[str]:
    """`flags` closed under `_IMPLIES` (`:adl` gives `:typing`, ...)."""
    out = set(flags)
    todo = list(flags)
    while todo:
        for f in _IMPLIES.get(todo.pop(), ()):
            if f not in out:
                out.add(f)
                todo.append(f)
    return out


def missing_requirements(tree, declared: set[str]) -> list[Pos]:
    """The first use of each flag the tree needs but `declared` lacks, in source order.

    A `(:types ...)` section or a typed list needs `:typing`; in conditions (preconditions,
    `when` conditions, goals) `or` and `imply` need `:disjunctive-preconditions`, `not` of
    an atom `:negative-preconditions` (of `=`: only `:equality`, as common practice has it),
    `not` of a compound formula `:disjunctive-preconditions`, `forall`
    `:universal-preconditions`, `exists` `:existential-preconditions`; `=` needs
    `:equality`; `when` and `forall` effects need `:conditional-effects`. `Pos.name` is the flag.
    """
    from fss_sat.domain.ast import Leaf, Node

    first: dict[str, tuple[int, int]] = {}

    def need(flag: str, node) -> None:
        if flag in declared:
            return
        line, col = _position(node)
        if flag not in first or (line, col) < first[flag]:
            first[flag] = (line, col)

    for node in tree.iter_subtrees():
        kw = [c for c in node.children if isinstance(c, Leaf)]
        kinds = {t.type for t in kw}
        if node.data == "types":
            need(":typing", node)
        elif node.data in ("typed_list_name", "typed_list_variable"):
            for t in kw:
                if t.type == "TYPE_SEP":
                    need(":typing", t)
                    break
        elif node.data == "gd":
            for t in kw:
                if t.type in ("OR", "IMPLY"):
                    need(":disjunctive-preconditions", t)
                elif t.type == "FORALL":
                    need(":universal-preconditions", t)
                elif t.type == "EXISTS":
                    need(":existential-preconditions", t)
                elif t.type == "NOT":
                    arg = next(c for c in node.children if isinstance(c, Node))
                    atoms = [c for c in arg.children if isinstance(c, Node) and c.data == "atomic_formula_term"]
                    if len(arg.children) == 1 and atoms:
                        if atoms[0].children[1].type != "EQUAL_OP":
                            need(":negative-preconditions", t)
                    else:
                        need(":disjunctive-preconditions", t)
        elif node.data == "atomic_formula_term" and "EQUAL_OP" in kinds:
            need(":equality", node.children[1])
        elif node.data == "c_effect" and kinds & {"WHEN", "FORALL"}:
            need(":conditional-effects", next(t for t in kw if t.type in ("WHEN", "FORALL")))
    return [Pos(flag, *pos) for flag, pos in sorted(first.items(), key=lambda kv: (kv[1], kv[0]))]


def refuse_unsupported(tree, path: str) -> None:
    """`PddlError` at the first numeric or non-deterministic construct, naming it.

    `:functions`, numeric effects (`increase`, ...), numeric comparisons, numeric `:init`
    values, `:metric` and `oneof`. (What the grammar does not know, such as `probabilistic`
    or `:durative-action`, fails to parse and is named by `fss_sat.domain.parse_errors`.)
    """
    from fss_sat.domain.ast import Leaf, Node

    found: list[tuple[tuple[int, int], str]] = []
    for node in tree.iter_subtrees():
        kw = [c for c in node.children if isinstance(c, Leaf)]
        if node.data == "functions":
            found.append((_position(node), "numeric fluents (:functions) are"))
        elif node.data == "num_effect":
            found.append((_position(node), f"numeric effects ({node.children[1].value.lower()}) are"))
        elif node.data == "gd" and any(isinstance(c, Node) and c.data == "f_exp" for c in node.children):
            found.append((_position(node), f"numeric comparisons ({node.children[1].value}) are"))
        elif node.data == "init_el" and any(t.type == "EQUAL_OP" for t in kw):
            found.append((_position(node), "numeric initial values (= ...) are"))
        elif node.data == "metric_spec":
            found.append((_position(node), "plan metrics (:metric) are"))
        elif node.data == "c_effect" and any(t.type == "ONEOF" for t in kw):
            found.append((_position(node), "non-deterministic effects (oneof) are"))
    if found:
        (line, col), what = min(found)
        raise PddlError(f"{path}:{line}:{col}: {what} not supported")


def _position(node) -> tuple[int, int]:
    """(line, column) of a token or of a tree with positions."""
    from fss_sat.domain.ast import Leaf

    if isinstance(node, Leaf):
        return node.line, node.column
    return node.meta.line, node.meta.column
