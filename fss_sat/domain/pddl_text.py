"""A problem's PDDL text with another `:init`: the hand-off of an estimated state to a planner.

Only the `(:init ...)` block changes; every other byte of the problem file is kept, so the
output is byte-stable for the same state.
"""

from __future__ import annotations

from fss_sat.features import Atom


def pddl_atom(atom: Atom) -> str:
    """`on(a,b)` as PDDL: `(on a b)`; a zero-arity atom is `(handempty)`."""
    return "(" + " ".join((atom.predicate, *atom.args)) + ")"


def replace_init(problem_text: str, span: tuple[int, int], atoms: list[Atom], numeric: tuple[str, ...] = ()) -> str:
    """`problem_text` with the characters `span` (its `(:init ...)` block) replaced by `atoms`
    and then the `numeric` init entries, written as they are (`(= (total-cost) 0)`)."""
    body = "".join(f"    {pddl_atom(a)}\n" for a in atoms) + "".join(f"    {n}\n" for n in numeric)
    start, end = span
    return f"{problem_text[:start]}(:init\n{body}  ){problem_text[end:]}"
