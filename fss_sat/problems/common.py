"""Formatting helpers shared by the domain generators: name-pool slices and PDDL blocks.

``_take`` validates a requested count against a name pool; ``_objects``, ``_facts``,
``_goal`` and ``_problem`` format the parts of a problem file. All are pure.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def _take(pool: Sequence[str], n: int, what: str) -> list[str]:
    """Return the first ``n`` names of ``pool``, validating ``n``."""
    if n < 1:
        raise ValueError(f"need at least one {what}, got {n}")
    if n > len(pool):
        raise ValueError(f"at most {len(pool)} {what}s supported, got {n}")
    return list(pool[:n])


def _objects(groups: Iterable[tuple[Sequence[str], str]]) -> str:
    """Format an ``(:objects ...)`` block, one line per type."""
    lines = [f"    {' '.join(names)} - {typ}" for names, typ in groups if names]
    return "  (:objects\n" + "\n".join(lines) + ")"


def _facts(keyword: str, facts: Sequence[str]) -> str:
    """Format an ``(:init ...)`` block, one fact per line."""
    body = "\n".join(f"    {f}" for f in facts)
    return f"  ({keyword}\n{body})"


def _goal(facts: Sequence[str]) -> str:
    """Format a conjunctive ``(:goal (and ...))`` block, one fact per line."""
    body = "\n".join(f"      {f}" for f in facts)
    return f"  (:goal\n    (and\n{body}))"


def _problem(name: str, domain: str, objects: str, init: Sequence[str],
             goal: Sequence[str]) -> str:
    """Assemble a full problem file."""
    return (
        f"(define (problem {name})\n"
        f"  (:domain {domain})\n"
        f"{objects}\n"
        f"{_facts(':init', init)}\n"
        f"{_goal(goal)})\n"
    )
