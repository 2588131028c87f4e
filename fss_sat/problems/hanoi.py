"""Towers of Hanoi generators: three pegs, ``discs`` discs moved from peg1 to peg3."""

from __future__ import annotations

from fss_sat.problems.common import _objects, _problem

_HANOI_DOMAIN = """\
(define (domain hanoi)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types disc peg - place
          place - object)
  (:predicates
    (on ?d - disc ?p - place)
    (clear ?p - place)
    (smaller ?p - place ?d - disc))

  (:action move
    :parameters (?d - disc ?from - place ?to - place)
    :precondition (and (smaller ?to ?d)
                       (on ?d ?from)
                       (clear ?d)
                       (clear ?to)
                       (not (= ?from ?to)))
    :effect (and (clear ?from)
                 (on ?d ?to)
                 (not (on ?d ?from))
                 (not (clear ?to)))))
"""

_HANOI_PEGS: tuple[str, ...] = ("peg1", "peg2", "peg3")


def hanoi_domain() -> str:
    """Return the Towers of Hanoi domain (``smaller`` is static)."""
    return _HANOI_DOMAIN


def hanoi_problem(discs: int) -> str:
    """Return a Hanoi problem: ``discs`` discs stacked on peg1, to be moved to peg3.

    ``d1`` is the smallest disc; ``(smaller x d)`` holds for every peg x and
    every disc x larger than d.
    """
    if discs < 1:
        raise ValueError(f"need at least one disc, got {discs}")
    ds = [f"d{k}" for k in range(1, discs + 1)]
    pegs = list(_HANOI_PEGS)
    init: list[str] = []
    for k, d in enumerate(ds):
        init += [f"(smaller {p} {d})" for p in pegs]
        init += [f"(smaller {big} {d})" for big in ds[k + 1:]]
    # Stack: d1 on d2 on ... on dN on peg1.
    below = ds[1:] + ["peg1"]
    init += [f"(on {d} {b})" for d, b in zip(ds, below)]
    init += ["(clear d1)", "(clear peg2)", "(clear peg3)"]
    goal_below = ds[1:] + ["peg3"]
    goal = [f"(on {d} {b})" for d, b in zip(ds, goal_below)]
    objs = _objects([(pegs, "peg"), (ds, "disc")])
    return _problem(f"hanoi-{discs:02d}", "hanoi", objs, init, goal)
