"""Blocksworld generators: the typed 4-operator domain and single-tower problems."""

from __future__ import annotations

import string

from fss_sat.problems.common import _objects, _problem

_BLOCKSWORLD_DOMAIN = """\
(define (domain blocksworld)
  (:requirements :strips :typing)
  (:types block)
  (:predicates
    (on ?x - block ?y - block)
    (ontable ?x - block)
    (clear ?x - block)
    (handempty)
    (holding ?x - block))

  (:action pick-up
    :parameters (?x - block)
    :precondition (and (clear ?x) (ontable ?x) (handempty))
    :effect (and (not (ontable ?x))
                 (not (clear ?x))
                 (not (handempty))
                 (holding ?x)))

  (:action put-down
    :parameters (?x - block)
    :precondition (holding ?x)
    :effect (and (not (holding ?x))
                 (clear ?x)
                 (handempty)
                 (ontable ?x)))

  (:action stack
    :parameters (?x - block ?y - block)
    :precondition (and (holding ?x) (clear ?y))
    :effect (and (not (holding ?x))
                 (not (clear ?y))
                 (clear ?x)
                 (handempty)
                 (on ?x ?y)))

  (:action unstack
    :parameters (?x - block ?y - block)
    :precondition (and (on ?x ?y) (clear ?x) (handempty))
    :effect (and (holding ?x)
                 (clear ?y)
                 (not (clear ?x))
                 (not (handempty))
                 (not (on ?x ?y)))))
"""


def blocksworld_domain() -> str:
    """Return the typed 4-operator blocksworld domain."""
    return _BLOCKSWORLD_DOMAIN


def _block_names(n: int) -> list[str]:
    """Block names: ``a b c ...`` for n <= 26, else ``b1 .. bn``."""
    if n < 1:
        raise ValueError(f"need at least one block, got {n}")
    if n <= 26:
        return list(string.ascii_lowercase[:n])
    return [f"b{k}" for k in range(1, n + 1)]


def blocksworld_problem(n: int) -> str:
    """Return a blocksworld problem with ``n`` blocks.

    All blocks start on the table, clear, hand empty; the goal is the single
    tower ``a`` on ``b`` on ``c`` ... with the last block on the table.
    """
    blocks = _block_names(n)
    init = [f"(ontable {b})" for b in blocks]
    init += [f"(clear {b})" for b in blocks]
    init.append("(handempty)")
    goal = [f"(on {x} {y})" for x, y in zip(blocks, blocks[1:])]
    goal.append(f"(ontable {blocks[-1]})")
    return _problem(f"blocksworld-{n:02d}", "blocksworld",
                    _objects([(blocks, "block")]), init, goal)
