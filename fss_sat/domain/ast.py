"""The positioned syntax tree of a PDDL file: immutable nodes that every stage after parsing reads.

`fss_sat.domain.parse` turns the Lark parse into `Node`s and `Leaf`s once; nothing after it
sees Lark. A `Node` is a grammar rule (`data`, as in the `pddl` package's grammar) with its
children and source span; a `Leaf` is a token: its text (a `Leaf` is a `str`), kind (`type`)
and position. Both are immutable, so a tree can be shared between threads and an edit makes a
new node (`Node.replace`). `Node.subtrees(rule)` is indexed once per node, since loading asks
for the same rules of a tree many times.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field


class Leaf(str):
    """A token: its text (a `Leaf` is that `str`), its kind (`NAME`, `LPAR`, ...), its 1-based
    line and column and its character span."""

    type: str
    value: str
    line: int
    column: int
    start_pos: int
    end_pos: int

    def __new__(cls, type: str, value: str, line: int = 1, column: int = 1, start_pos: int = 0,
                end_pos: int = 0) -> Leaf:
        self = str.__new__(cls, value)
        self.__dict__.update(type=type, value=value, line=line, column=column, start_pos=start_pos, end_pos=end_pos)
        return self

    def __setattr__(self, name: str, value) -> None:
        raise AttributeError(f"a Leaf is immutable: cannot set {name}")

    def __reduce__(self):
        return (Leaf, (self.type, self.value, self.line, self.column, self.start_pos, self.end_pos))

    def __repr__(self) -> str:
        return f"Leaf({self.type!r}, {self.value!r}, {self.line}:{self.column})"

    @classmethod
    def at(cls, type: str, value: str, where: Leaf | Node) -> Leaf:
        """A new token positioned where `where` starts (for the tokens that an edit adds)."""
        return cls(type, value, where.line, where.column, where.start_pos, where.start_pos)


@dataclass(frozen=True, slots=True, eq=False)
class Node:
    """A grammar rule with its children in source order and its span (`empty`: no tokens).

    `meta` is the node itself, so `node.meta.line` reads as on a Lark tree."""

    data: str
    children: tuple[Node | Leaf, ...]
    line: int = 1
    column: int = 1
    start_pos: int = 0
    end_pos: int = 0
    empty: bool = True
    _index: dict | None = field(default=None, repr=False)

    @property
    def meta(self) -> Node:
        return self

    def replace(self, children) -> Node:
        """This node with other children (same rule and position)."""
        return Node(self.data, tuple(children), self.line, self.column, self.start_pos, self.end_pos, self.empty)

    def edit(self, changes: Mapping[int, Sequence[Node | Leaf | None]]) -> Node:
        """This tree with the children of each node in `changes` (keyed by `id(node)`) replaced:
        the nodes above a change are new, every other node is shared."""
        if not changes:
            return self

        def walk(n: Node) -> Node:
            kids = tuple(changes.get(id(n), n.children))
            new = tuple(walk(c) if isinstance(c, Node) else c for c in kids)
            if id(n) not in changes and all(a is b for a, b in zip(new, n.children)):
                return n
            return n.replace(new)

        return walk(self)

    def iter_subtrees_topdown(self) -> Iterator[Node]:
        """Every node below and including this one, in preorder (source order)."""
        stack: list[Node] = [self]
        while stack:
            node = stack.pop()
            yield node
            stack.extend(c for c in reversed(node.children) if isinstance(c, Node))

    iter_subtrees = iter_subtrees_topdown

    def subtrees(self, rule: str) -> list[Node]:
        """Every node named `rule` at or below this one, in preorder; indexed on first use."""
        index = self._index
        if index is None:
            index = {}
            for node in self.iter_subtrees_topdown():
                index.setdefault(node.data, []).append(node)
            object.__setattr__(self, "_index", index)
        return list(index.get(rule, ()))

    def scan_values(self, pred: Callable[[Node | Leaf], bool]) -> Iterator[Leaf]:
        """The leaves below this node that satisfy `pred`, in source order."""
        stack: list[Node | Leaf] = [self]
        while stack:
            item = stack.pop()
            if isinstance(item, Node):
                stack.extend(reversed(item.children))
            elif pred(item):
                yield item
