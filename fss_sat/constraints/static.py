"""Atoms fixed by relaxed reachability: never reachable (fixed false) or never deleted (fixed true).

An atom false initially that no action adds in the delete relaxation can never become true:
Hanoi's `on(d3,d1)` is only added by a move whose static precondition `smaller(d1,d3)` fails,
so that move is not even grounded. An atom true initially that no ground action deletes stays
true in every reachable state. A conditional effect counts as an action of its own in the
relaxation (precondition of its action plus its condition, its adds), and every conditional
delete counts as a delete.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fss_sat.constraints.base import Constraint
from fss_sat.domain import Task
from fss_sat.domain.relaxation import relaxed_atoms

if TYPE_CHECKING:  # numpy loads only for the mask form of `relaxed_reachable`
    import numpy as np


def relaxed_reachable(task: Task) -> np.ndarray:
    """Bool mask of features reachable in the delete relaxation (a counting fixpoint over add
    effects, a conditional effect's adds once its action's and its own positive conditions are:
    `fss_sat.domain.relaxation.relaxed_atoms`)."""
    import numpy as np

    reached = np.zeros(task.n_features, dtype=bool)
    reached[sorted(relaxed_atoms(task.actions, task.init))] = True
    return reached


def static_constraints(task: Task) -> tuple[Constraint, ...]:
    """Unit constraints: relaxed-unreachable atoms false, never-deleted initial atoms true."""
    reached = relaxed_atoms(task.actions, task.init)
    added: set[int] = set()
    deleted: set[int] = set()
    for a in task.actions:
        added.update(a.add)
        deleted.update(a.delete)
        for e in a.cond:
            added.update(e.add)
            deleted.update(e.delete)
    init = set(task.init)
    out: list[Constraint] = []
    for i, name in enumerate(task.features):
        if i not in reached:
            why = "no ground action adds it" if i not in added else "unreachable in the delete relaxation"
            out.append(Constraint("static", "fixed_false", f"{name} is false initially and {why}", (name,)))
        elif i in init and i not in deleted:
            out.append(Constraint("static", "fixed_true", f"{name} is true initially and no action deletes it", (name,)))
    return tuple(out)
