"""Facts of a positioned problem tree for loading: `:init` and goal atoms, static truth.

`load_task` checks every `:init` and goal atom against the declared predicates and objects
(with the atom's FILE:LINE:COL), so they are read here from the parse tree, in source order,
rather than from the `pddl` package's frozensets. `static_truth` decides static atoms from
`:init` for the normaliser (`Lifter.static`, `Lifter.matches`), so formulas over them fold
before their normal form is formed.
"""

from __future__ import annotations

from collections.abc import Sequence

from fss_sat.domain.tree import subtrees


def static_truth(init: Sequence[tuple[str, tuple[str, ...]]], static: frozenset[str]):
    """The truth of an atom under every binding of its variables (`Lifter.static` and
    `Lifter.matches`), or None.

    A static atom over objects is true exactly when `:init` lists it; one with variables
    (`?x`, a repeated variable standing for one object) is false when no `:init` atom matches
    it, else undecided. Only atoms of the `static` predicates are decided (not fluent, derived,
    `=` or one that lifting makes).
    """
    by_pred: dict[str, list[tuple[str, ...]]] = {}
    for p, args in init:
        by_pred.setdefault(p, []).append(args)
    ground = {(p, a) for p, args in by_pred.items() for a in args}
    cache: dict[tuple[str, tuple[str, ...]], bool | None] = {}

    def truth(atom) -> bool | None:
        if atom.predicate not in static:
            return None
        if not any(a.startswith("?") for a in atom.args):
            return (atom.predicate, atom.args) in ground
        first: dict[str, int] = {}  # the pattern: a constant, or the first position of its variable
        pattern = tuple(a if not a.startswith("?") else first.setdefault(a, i) for i, a in enumerate(atom.args))
        key = (atom.predicate, pattern)
        if key not in cache:
            cache[key] = None if any(
                len(args) == len(pattern)
                and all(args[i] == x if isinstance(x, str) else args[i] == args[x] for i, x in enumerate(pattern))
                for args in by_pred.get(atom.predicate, ())
            ) else False
        return cache[key]

    return truth



def init_facts(tree):
    """(predicate, args, line, column) of every positive `:init` atom, in source order."""
    from fss_sat.domain.ast import Leaf

    out = []
    for init in subtrees(tree, "init"):
        for lit in subtrees(init, "literal_name"):
            if any(isinstance(c, Leaf) and c.type == "NOT" for c in lit.children):
                continue  # dropped with a warning (closed world)
            for node in subtrees(lit, "atomic_formula_name"):
                names = [c for c in node.children if isinstance(c, Leaf) and c.type == "NAME"]
                out.append((names[0].value.lower(), [c.value.lower() for c in names[1:]], names[0].line, names[0].column))
    return out


def goal_facts(tree):
    """(predicate, args, line, column) of every goal atom over objects (not `=`), in source order.

    Atoms with quantified variables are checked when the goal is normalised."""
    from fss_sat.domain.ast import Leaf

    out = []
    for goal in subtrees(tree, "goal"):
        for node in subtrees(goal, "atomic_formula_term"):
            head = node.children[1]
            terms = node.children[2:-1]
            if head.type == "EQUAL_OP" or any(isinstance(t, Leaf) for t in terms):
                continue
            args = [t.children[0].value.lower() for t in terms]
            out.append((head.value.lower(), args, head.line, head.column))
    return out
