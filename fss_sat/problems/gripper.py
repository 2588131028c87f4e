"""Gripper generators: the classic two-room, two-gripper ball-moving domain."""

from __future__ import annotations

from fss_sat.problems.common import _objects, _problem

_GRIPPER_DOMAIN = """\
(define (domain gripper)
  (:requirements :strips :typing)
  (:types room ball gripper)
  (:predicates
    (at-robby ?r - room)
    (at ?b - ball ?r - room)
    (free ?g - gripper)
    (carry ?b - ball ?g - gripper))

  (:action move
    :parameters (?from - room ?to - room)
    :precondition (at-robby ?from)
    :effect (and (at-robby ?to)
                 (not (at-robby ?from))))

  (:action pick
    :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (at ?b ?r) (at-robby ?r) (free ?g))
    :effect (and (carry ?b ?g)
                 (not (at ?b ?r))
                 (not (free ?g))))

  (:action drop
    :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (carry ?b ?g) (at-robby ?r))
    :effect (and (at ?b ?r)
                 (free ?g)
                 (not (carry ?b ?g)))))
"""


def gripper_domain() -> str:
    """Return the classic typed gripper domain."""
    return _GRIPPER_DOMAIN


def gripper_problem(balls: int) -> str:
    """Return a gripper problem: ``balls`` balls in rooma, to be moved to roomb."""
    if balls < 1:
        raise ValueError(f"need at least one ball, got {balls}")
    bs = [f"ball{k}" for k in range(1, balls + 1)]
    init = ["(at-robby rooma)", "(free left)", "(free right)"]
    init += [f"(at {b} rooma)" for b in bs]
    goal = [f"(at {b} roomb)" for b in bs]
    objs = _objects([(["rooma", "roomb"], "room"), (bs, "ball"),
                     (["left", "right"], "gripper")])
    return _problem(f"gripper-{balls:02d}", "gripper", objs, init, goal)
