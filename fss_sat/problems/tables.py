"""Simulated-tables generators: items moved between named tables by one gripper."""

from __future__ import annotations

from fss_sat.problems.common import _objects, _problem, _take

TABLES_ITEMS: tuple[str, ...] = (
    "milk-carton", "green-bottle", "red-apple", "cereal-box", "coffee-mug",
    "banana", "tomato-can", "water-bottle", "orange-juice", "yogurt-cup",
    "bread-loaf", "soda-can", "cheese-block", "soup-bowl", "tea-box",
    "ketchup-bottle", "mustard-jar", "salt-shaker", "pepper-grinder", "olive-oil",
    "rice-bag", "sugar-jar", "honey-pot", "jam-jar",
)
"""Item names for the simulated-tables domain (in order of use)."""

TABLES_TABLES: tuple[str, ...] = (
    "wood-table", "white-table", "black-table", "glass-table", "metal-table",
    "steel-table", "red-table", "blue-table", "green-table", "marble-table",
    "oak-table", "pine-table",
)
"""Table names for the simulated-tables domain (in order of use)."""


_TABLES_DOMAIN = """\
(define (domain tables)
  (:requirements :strips :typing)
  (:types item table)
  (:predicates
    (on-table ?i - item ?t - table)
    (robot-gripping ?i - item)
    (robot-gripper-empty))

  (:action pick-up
    :parameters (?i - item ?t - table)
    :precondition (and (on-table ?i ?t) (robot-gripper-empty))
    :effect (and (not (on-table ?i ?t))
                 (not (robot-gripper-empty))
                 (robot-gripping ?i)))

  (:action put-down
    :parameters (?i - item ?t - table)
    :precondition (robot-gripping ?i)
    :effect (and (on-table ?i ?t)
                 (robot-gripper-empty)
                 (not (robot-gripping ?i)))))
"""


def tables_domain() -> str:
    """Return the simulated-tables domain (no table capacity limits)."""
    return _TABLES_DOMAIN


def tables_problem(items: int, tables: int) -> str:
    """Return a simulated-tables problem with ``items`` items and ``tables`` tables.

    Item k (0-based) starts on table k mod T with the gripper empty; the goal
    moves every item k to table (k + 1) mod T.
    """
    its = _take(TABLES_ITEMS, items, "item")
    tbs = _take(TABLES_TABLES, tables, "table")
    init = [f"(on-table {i} {tbs[k % tables]})" for k, i in enumerate(its)]
    init.append("(robot-gripper-empty)")
    goal = [f"(on-table {i} {tbs[(k + 1) % tables]})" for k, i in enumerate(its)]
    goal.append("(robot-gripper-empty)")
    return _problem(f"tables-{items}x{tables}", "tables",
                    _objects([(its, "item"), (tbs, "table")]), init, goal)
