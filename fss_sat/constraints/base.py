"""Value types shared by every constraint source.

A `Constraint` is a rule over features that every reachable state should obey, with its
provenance: the rule that produced it, the lifted source, and the ground atoms involved.
"""

from __future__ import annotations

from dataclasses import dataclass

# what `kind` means for the atoms of a constraint
KINDS = {
    "fixed_false": "every listed atom is false",
    "fixed_true": "every listed atom is true",
    "at_most_one": "at most one listed atom is true",
    "exactly_one": "exactly one listed atom is true",
    "mutex": "the two listed atoms are not both true",
    "nand": "the listed atoms are not all true (an explicit cycle ban)",
    "acyclic": "the listed edge atoms (u,v) over `nodes` contain no directed cycle",
}


@dataclass(frozen=True, slots=True)
class Constraint:
    """One ground constraint with provenance.

    `rule` is the source module's rule name (e.g. `invariant`, `cooc`, `acyclic(on)`),
    `source` the lifted origin in words, `atoms` the feature names it constrains.
    """

    rule: str
    kind: str
    source: str
    atoms: tuple[str, ...]
    nodes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown constraint kind '{self.kind}'")

    def holds(self, true_atoms: frozenset[str] | set[str]) -> bool:
        """Whether a state (given by its true atoms) satisfies this constraint."""
        n = sum(1 for a in self.atoms if a in true_atoms)
        if self.kind == "fixed_false":
            return n == 0
        if self.kind == "fixed_true":
            return n == len(self.atoms)
        if self.kind in ("at_most_one", "mutex"):
            return n <= 1
        if self.kind == "exactly_one":
            return n == 1
        if self.kind == "nand":
            return n < len(self.atoms)
        return find_cycle([a for a in self.atoms if a in true_atoms]) is None


def edge_of(atom: str) -> tuple[str, str]:
    """The (u, v) arguments of a binary atom name `pred(u,v)`."""
    inner = atom[atom.index("(") + 1 : -1]
    u, v = inner.split(",")
    return u, v


def find_cycle(edge_atoms: list[str]) -> list[str] | None:
    """A directed cycle among binary edge atoms, as its node sequence, or None (deterministic)."""
    succ: dict[str, list[str]] = {}
    for a in edge_atoms:
        u, v = edge_of(a)
        succ.setdefault(u, []).append(v)
    color: dict[str, int] = {}
    for start in sorted(succ):
        if color.get(start):
            continue
        stack = [(start, iter(sorted(succ.get(start, ()))))]
        path = [start]
        color[start] = 1
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                color[node] = 2
                stack.pop()
                path.pop()
                continue
            c = color.get(nxt, 0)
            if c == 1:
                return path[path.index(nxt) :] + [nxt]
            if c == 0:
                color[nxt] = 1
                path.append(nxt)
                stack.append((nxt, iter(sorted(succ.get(nxt, ())))))
    return None


@dataclass(frozen=True, slots=True)
class ConstraintConfig:
    """Limits for constraint derivation. `cycle_encoding` is `closure` (all lengths, auxiliary
    transitive-closure variables) or `explicit` (clauses for cycles up to `max_cycle_length`).
    The optional `h2` rule stops with `InputError` past `h2_max_seconds`, `h2_max_pairs` atom
    pairs, or `h2_max_action_atoms` (action and conditional-effect rows x atoms)."""

    cycle_encoding: str = "closure"
    max_cycle_length: int = 4
    cooc_max_states: int = 200_000
    cooc_max_actions: int = 5_000  # no cooc BFS past this many ground actions (it would not finish)
    cooc_max_cells: int = 50_000_000  # and at most this many states x features (the BFS and its matrix)
    h2_max_seconds: float = 60.0
    h2_max_pairs: int = 5_000_000
    h2_max_action_atoms: int = 50_000_000
