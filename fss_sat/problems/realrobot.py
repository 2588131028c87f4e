"""Real-robot generators: items moved between coloured table sections."""

from __future__ import annotations

from fss_sat.problems.common import _objects, _problem, _take

REALROBOT_ITEMS: tuple[str, ...] = (
    "red-cube", "blue-cube", "yellow-cube", "green-cube", "banana", "toy-car",
    "white-cube", "black-cube",
)
"""Item names for the real-robot domain (in order of use)."""

REALROBOT_COLORS: tuple[str, ...] = (
    "red", "blue", "yellow", "green", "white", "black",
)
"""Table-section colour names for the real-robot domain (in order of use)."""


_REALROBOT_DOMAIN = """\
(define (domain realrobot)
  (:requirements :strips :typing)
  (:types item color)
  (:predicates
    (in-table-section ?i - item ?c - color)
    (robot-holding-in-air ?i - item)
    (robot-gripper-empty))

  (:action pick-up
    :parameters (?i - item ?c - color)
    :precondition (and (in-table-section ?i ?c) (robot-gripper-empty))
    :effect (and (not (in-table-section ?i ?c))
                 (not (robot-gripper-empty))
                 (robot-holding-in-air ?i)))

  (:action put-down
    :parameters (?i - item ?c - color)
    :precondition (robot-holding-in-air ?i)
    :effect (and (in-table-section ?i ?c)
                 (robot-gripper-empty)
                 (not (robot-holding-in-air ?i)))))
"""


def realrobot_domain() -> str:
    """Return the real-robot domain (items in coloured table sections)."""
    return _REALROBOT_DOMAIN


def realrobot_problem(items: int, sections: int) -> str:
    """Return a real-robot problem with ``items`` items and ``sections`` colours.

    Item k (0-based) starts in section k mod S with the gripper empty; the goal
    moves every item k to section (k + 1) mod S.
    """
    its = _take(REALROBOT_ITEMS, items, "item")
    cols = _take(REALROBOT_COLORS, sections, "color")
    init = [f"(in-table-section {i} {cols[k % sections]})" for k, i in enumerate(its)]
    init.append("(robot-gripper-empty)")
    goal = [f"(in-table-section {i} {cols[(k + 1) % sections]})"
            for k, i in enumerate(its)]
    goal.append("(robot-gripper-empty)")
    return _problem(f"realrobot-{items}x{sections}", "realrobot",
                    _objects([(its, "item"), (cols, "color")]), init, goal)
