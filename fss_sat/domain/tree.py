"""Positioned names and subtrees of a PDDL syntax tree (`fss_sat.domain.ast`, made by `fss_sat.domain.parse`).

Small readers shared by the parser's lenient passes, requirement detection, validation and
loading: `Pos` (a name with its 1-based line and column), the subtrees of a rule, the names a
typed list declares, and source positions and spans of nodes. They only read the tree; every
error message of fss_sat names FILE:LINE:COL through them.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Pos:
    """A name in the source with its 1-based line and column."""

    name: str
    line: int
    column: int


def subtrees(tree, rule: str):
    """Every subtree named `rule`, top-down, in source order (indexed once per node, `Node.subtrees`)."""
    return tree.subtrees(rule)


def direct_names(tree) -> list[Pos]:
    """NAME tokens that are direct children of `tree`, lower-cased, with positions."""
    from fss_sat.domain.ast import Leaf

    return [
        Pos(c.value.lower(), c.line, c.column) for c in tree.children if isinstance(c, Leaf) and c.type == "NAME"
    ]


def declared_names(typed_list) -> list[Pos]:
    """The declared names of a `typed_list_name`/`typed_list_variable` (not their types)."""
    from fss_sat.domain.ast import Leaf

    out: list[Pos] = []
    skip = False
    for c in typed_list.children:
        if isinstance(c, Leaf) and c.type == "TYPE_SEP":
            skip = True  # the next child is the type, not a declared name
        elif skip:
            skip = False
        elif isinstance(c, Leaf) and c.type == "NAME":
            out.append(Pos(c.value.lower(), c.line, c.column))
    return out


def names_under(tree, rule: str) -> list[Pos]:
    """Names declared by the typed lists under every `rule` subtree (objects, constants)."""
    return [p for sub in subtrees(tree, rule) for tl in subtrees(sub, "typed_list_name") for p in declared_names(tl)]


def child_tree(node, data: str):
    """The first direct subtree of `node` named `data`, or None."""
    from fss_sat.domain.ast import Node

    return next((c for c in node.children if isinstance(c, Node) and c.data == data), None)


def node_position(node) -> tuple[int, int]:
    """(line, column) of a node or token (ours, or Lark's in the parser's errors); (1, 1) when it carries none."""
    line = getattr(node, "line", None)
    if line is None:
        meta = getattr(node, "meta", None)
        if meta is not None and not getattr(meta, "empty", True):
            return meta.line, meta.column
        return 1, 1
    return line, getattr(node, "column", 1) or 1


def span(tree, rule: str) -> tuple[int, int] | None:
    """Character span of the first `rule` subtree."""
    found = subtrees(tree, rule)
    meta = found[0].meta if found else None
    return (meta.start_pos, meta.end_pos) if meta is not None and not meta.empty else None


def first_position(tree, rule: str) -> tuple[int, int]:
    """Line and column where the first `rule` subtree starts."""
    found = subtrees(tree, rule)
    meta = found[0].meta if found else None
    return (meta.line, meta.column) if meta is not None and not meta.empty else (1, 1)
