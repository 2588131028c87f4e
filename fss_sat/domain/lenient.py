"""The lenient readings of the parser: sections in any order, a type declared twice, digit names.

Each is what Fast Downward accepts beyond the PDDL BNF, read with one `PddlWarning` naming
FILE:LINE:COL and an error under `strict=True` (see `fss_sat.domain.parse`):

- `in_pddl_order`: the sections of a domain or problem parsed in any order (the grammar allows
  it) are put back in the PDDL order, so the tree the `pddl` package transforms is the one of
  the file in order; a section twice or a required one missing is an error;
- `one_parent_per_type`: a type declared more than once in `:types` is kept under its most
  specific parent when its parents lie on one chain of the hierarchy (parents on two branches
  are refused: fss_sat's types have one parent each);
- `NameMap`: names that start with a digit are spelled with a prefix that occurs nowhere in the
  texts for the `pddl` package, reversibly.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass

from fss_sat.domain.tree import child_tree, node_position, subtrees
from fss_sat.errors import PddlError, PddlWarning

ROOT = "object"
# PDDL is case-insensitive: ASCII lower-casing keeps every offset
LOWER = str.maketrans("ABCDEFGHIJKLMNOPQRSTUVWXYZ", "abcdefghijklmnopqrstuvwxyz")

# the PDDL order of the sections, with the keyword that names each in messages
_ORDER = {
    "domain": (("requirements", ":requirements"), ("types", ":types"), ("constants", ":constants"),
               ("predicates", ":predicates"), ("functions", ":functions")),
    "problem": (("problem_domain", ":domain"), ("requirements", ":requirements"), ("objects", ":objects"),
                ("init", ":init"), ("goal", ":goal"), ("metric_spec", ":metric")),
}
_REQUIRED = {"domain": (), "problem": ("problem_domain", "init", "goal")}
_OTHER_TOOLS = {
    "domain": "Fast Downward accepts this order too, unified-planning refuses it",
    "problem": "Fast Downward and unified-planning refuse this order",
}


def in_pddl_order(tree, path: str, kind: str, strict: bool):
    """`tree` with its sections in the PDDL order, as the package's grammar builds it.

    A section given twice or a required one missing is a `PddlError`; sections out of order
    warn once (an error under `strict`). The subtrees keep their source positions.
    """
    from fss_sat.domain.ast import Node

    order = _ORDER[kind]
    rank = {rule: i for i, (rule, _) in enumerate(order)}
    keyword = dict(order)
    lead = 3  # LPAR DEFINE domain_def / problem_def
    children = tree.children
    sections = [c for c in children[lead:] if isinstance(c, Node) and c.data in rank]
    rest = [c for c in children[lead:] if not (isinstance(c, Node) and c.data in rank)]
    found: dict[str, Node] = {}
    for s in sections:
        if s.data in found:
            first = found[s.data].meta.line
            raise PddlError(
                f"{path}:{s.meta.line}:{s.meta.column}: malformed {kind}: a second ({keyword[s.data]} ...) (first at line {first})"
            )
        found[s.data] = s
    for rule in _REQUIRED[kind]:
        if rule not in found:
            line, col = node_position(children[-1])
            raise PddlError(f"{path}:{line}:{col}: malformed {kind}: no ({keyword[rule]} ...) section")
    latest = None
    for s in sections:
        if latest is not None and rank[s.data] < rank[latest.data]:
            where = f"{path}:{s.meta.line}:{s.meta.column}"
            what = (f"({keyword[s.data]} ...) comes after ({keyword[latest.data]} ...), out of the PDDL order "
                    f"{', '.join(k for _, k in order)}")
            if strict:
                raise PddlError(f"{where}: malformed {kind}: {what}")
            warnings.warn(PddlWarning(f"{where}: {what}; read as if in that order ({_OTHER_TOOLS[kind]})"), stacklevel=5)
            break
        if latest is None or rank[s.data] > rank[latest.data]:
            latest = s
    body = [found.get(rule) for rule, _ in order]  # the package's grammar: None for an absent optional section
    return tree.replace([*children[:lead], *body, *rest])


def one_parent_per_type(tree, path: str, strict: bool):
    """`tree` with every type declared once in `(:types ...)`, as Fast Downward reads it.

    Fast Downward gives a type every parent it is declared with (and their ancestors). Where
    one of those parents descends from all the others (`object` is an ancestor of every type),
    that parent alone gives the same ancestors, and the type is kept under it only; one
    `PddlWarning` per such type, at its second declaration (an error under `strict`). Parents on
    two branches of the hierarchy are a `PddlError`: fss_sat's types have one parent each.

    `object` itself listed as a type (`(:types robot object location)`, as IPC's tidybot does,
    which the `pddl` package refuses as a keyword) is the root type, declared already: it is
    dropped from the list. Declaring it below another type is a `PddlError`.
    """
    from fss_sat.domain.ast import Leaf

    section = next(iter(subtrees(tree, "types")), None)
    tl = child_tree(section, "typed_list_name") if section is not None else None
    if tl is None:
        return tree
    groups: list[tuple[list[Leaf], Leaf | None]] = []  # (declared names, parent token or None: object)
    names: list[Leaf] = []
    kids = list(tl.children)
    i = 0
    while i < len(kids):
        c = kids[i]
        if isinstance(c, Leaf) and c.type == "TYPE_SEP":
            groups.append((names, kids[i + 1]))
            names = []
            i += 2
            continue
        names.append(c)
        i += 1
    if names:
        groups.append((names, None))
    decls: dict[str, list[tuple[Leaf, str]]] = {}
    for members, parent in groups:
        for t in members:
            decls.setdefault(t.value, []).append((t, parent.value if parent is not None else ROOT))
    for t, parent in decls.get(ROOT, ()):
        if parent != ROOT:
            raise PddlError(f"{path}:{t.line}:{t.column}: invalid domain: type 'object' is the root type, it cannot be "
                            f"a subtype of '{parent}'")
    twice = [n for n, d in decls.items() if len(d) > 1 and n != ROOT]
    if not twice and ROOT not in decls:
        return tree
    up: dict[str, set[str]] = {n: {p for _, p in d} for n, d in decls.items()}

    def ancestors(t: str) -> set[str]:
        seen: set[str] = set()
        todo = list(up.get(t, ()))
        while todo:
            a = todo.pop()
            if a not in seen:
                seen.add(a)
                todo.extend(up.get(a, ()))
        return seen

    keep: dict[str, Leaf] = {}  # type declared twice -> the name token of the declaration kept
    for n in twice:
        (tok1, _), (tok2, _) = decls[n][:2]
        parents = list(dict.fromkeys(p for _, p in decls[n]))
        where = f"{path}:{tok2.line}:{tok2.column}"
        if strict:
            raise PddlError(f"{where}: invalid domain: type '{n}' declared twice (first at line {tok1.line})")
        most = [p for p in parents if all(q == p or q == ROOT or q in ancestors(p) for q in parents)]
        if not most:
            both = " and ".join(f"'{p}'" for p in parents if p != ROOT)
            raise PddlError(f"{where}: invalid domain: type '{n}' is declared a subtype of {both}, neither a subtype of "
                            "the other: fss_sat's types have one parent each (Fast Downward reads both)")
        parent = most[0]
        keep[n] = next(t for t, p in decls[n] if p == parent)
        others = ", ".join(f"'{p}'" for p in parents if p != parent)
        extra = f" (and {others}, which '{parent}' descends from)" if others else ""
        warnings.warn(PddlWarning(f"{where}: type '{n}' declared twice (first at line {tok1.line}); read as a subtype of "
                                  f"'{parent}'{extra}, as Fast Downward reads it"), stacklevel=5)
    out: list = []
    for members, parent in groups:
        kept = [t for t in members if t.value != ROOT and (t.value not in keep or keep[t.value] is t)]
        if kept:
            out.extend(kept)
            if parent is not None:
                out.extend([Leaf.at("TYPE_SEP", "-", parent), parent])
    new_tl = tl.replace(out)
    new_section = section.replace([new_tl if c is tl else c for c in section.children])
    return tree.replace([new_section if c is section else c for c in tree.children])


@dataclass(frozen=True, slots=True)
class NameMap:
    """How names that start with a digit are spelled for the `pddl` package: `prefix + name`.

    `prefix` occurs nowhere in the (lower-cased) texts it was made for, so a spelled name never
    equals a name of those files and every occurrence of `prefix` in what the package returns
    is one fss_sat put there: the mapping is reversible and collision-free.
    """

    prefix: str

    @classmethod
    def of(cls, *texts: str) -> NameMap:
        """The map for a domain and its problem (one prefix for both, so names agree)."""
        lowered = [t.translate(LOWER) for t in texts]
        prefix = "digit_"
        while any(prefix in t for t in lowered):
            prefix += "_"
        return cls(prefix)

    def mangle(self, tree):
        """A copy of `tree` with every NAME token that starts with a digit spelled `prefix + name`."""
        from fss_sat.domain.ast import Leaf, Node

        def copy(node):
            if isinstance(node, Node):
                return node.replace([copy(c) for c in node.children])
            if isinstance(node, Leaf) and node.type == "NAME" and node.value[:1].isdigit():
                return Leaf(node.type, self.prefix + node.value, node.line, node.column, node.start_pos, node.end_pos)
            return node

        return copy(tree)

    def original(self, name: str) -> str:
        """The lower-case source name of a name the package holds."""
        n = str(name).lower()
        if n.startswith(self.prefix) and n[len(self.prefix):len(self.prefix) + 1].isdigit():
            return n[len(self.prefix):]
        return n

    def restore(self, message: str) -> str:
        """`message` with every spelled name back in its source spelling."""
        return re.sub(re.escape(self.prefix) + r"(?=[0-9])", "", message, flags=re.I)
