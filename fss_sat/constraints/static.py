"""Atoms fixed by relaxed reachability: never reachable (fixed false) or never deleted (fixed true).

An atom false initially that no action adds in the delete relaxation can never become true:
Hanoi's `on(d3,d1)` is only added by a move whose static precondition `smaller(d1,d3)` fails,
so that move is not even grounded. An atom true initially that no ground action deletes stays
true in every reachable state. A conditional effect counts as an action of its own in the
relaxation (precondition of its action plus its condition, its adds), and every conditional
delete counts as a delete.
"""

from __future__ import annotations

import numpy as np

from fss_sat.constraints.base import Constraint
from fss_sat.domain import Task


def relaxed_reachable(task: Task) -> np.ndarray:
    """Bool mask of features reachable in the delete relaxation (a fixpoint over add effects,
    a conditional effect's adds once its action's and its own positive conditions are)."""
    F = task.n_features
    rows = [(a.pre_pos, a.add) for a in task.actions]
    rows += [((*a.pre_pos, *e.pos), e.add) for a in task.actions for e in a.cond if e.add]
    A = len(rows)
    pre = np.zeros((A, F), dtype=bool)
    add = np.zeros((A, F), dtype=bool)
    for k, (p, d) in enumerate(rows):
        pre[k, list(p)] = True
        add[k, list(d)] = True
    reached = task.init_bits()
    fired = np.zeros(A, dtype=bool)
    while True:
        ok = ~fired & ~np.any(pre & ~reached, axis=1)
        if not ok.any():
            return reached
        fired |= ok
        new = reached | np.any(add[ok], axis=0)
        if np.array_equal(new, reached):
            return reached
        reached = new


def static_constraints(task: Task) -> tuple[Constraint, ...]:
    """Unit constraints: relaxed-unreachable atoms false, never-deleted initial atoms true."""
    reached = relaxed_reachable(task)
    added = np.zeros(task.n_features, dtype=bool)
    deleted = np.zeros(task.n_features, dtype=bool)
    for a in task.actions:
        added[list(a.add)] = True
        deleted[list(a.delete)] = True
        for e in a.cond:
            added[list(e.add)] = True
            deleted[list(e.delete)] = True
    out: list[Constraint] = []
    init = task.init_bits()
    for i, name in enumerate(task.features):
        if not reached[i]:
            why = "no ground action adds it" if not added[i] else "unreachable in the delete relaxation"
            out.append(Constraint("static", "fixed_false", f"{name} is false initially and {why}", (name,)))
        elif init[i] and not deleted[i]:
            out.append(Constraint("static", "fixed_true", f"{name} is true initially and no action deletes it", (name,)))
    return tuple(out)
