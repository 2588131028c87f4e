"""Nested-containers generators: loose boxes to be nested into a single chain."""

from __future__ import annotations

from fss_sat.problems.common import _objects, _problem

_CONTAINERS_DOMAIN = """\
(define (domain containers)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types box)
  (:predicates
    (in ?x - box ?y - box)
    (loose ?x - box)
    (empty ?x - box))

  (:action nest
    :parameters (?x - box ?y - box)
    :precondition (and (loose ?x)
                       (loose ?y)
                       (empty ?y)
                       (not (= ?x ?y)))
    :effect (and (in ?x ?y)
                 (not (loose ?x))
                 (not (empty ?y))))

  (:action unnest
    :parameters (?x - box ?y - box)
    :precondition (and (in ?x ?y) (loose ?y))
    :effect (and (not (in ?x ?y))
                 (loose ?x)
                 (empty ?y))))
"""


def containers_domain() -> str:
    """Return the nested-containers domain (``in`` stays acyclic)."""
    return _CONTAINERS_DOMAIN


def containers_problem(boxes: int) -> str:
    """Return a containers problem: ``boxes`` loose, empty boxes.

    The goal is the single chain box1 in box2 in ... in boxN.
    """
    if boxes < 1:
        raise ValueError(f"need at least one box, got {boxes}")
    bs = [f"box{k}" for k in range(1, boxes + 1)]
    init = [f"(loose {b})" for b in bs] + [f"(empty {b})" for b in bs]
    goal = [f"(in {x} {y})" for x, y in zip(bs, bs[1:])]
    goal.append(f"(loose {bs[-1]})")
    return _problem(f"containers-{boxes:02d}", "containers",
                    _objects([(bs, "box")]), init, goal)
