"""Helpers shared by `explain` and `check`: state rows, constraints, the BFS space and the
violation of constraints by one state (`violation`, `violations`) or many (`violated_rows`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import numpy as np

from fss_sat.constraints.base import Constraint, edge_of, find_cycle
from fss_sat.debug.reports import ARROW, StageProgress, Violation
from fss_sat.domain import Task
from fss_sat.errors import InputError, StateSpaceError
from fss_sat.statespace import StateSpace

# ---------------------------------------------------------------- helpers


def state_bits(task: Task, state: Iterable[str] | Sequence[bool] | np.ndarray) -> np.ndarray:
    """A state as a bool row: true atom names (a list, or one string split on whitespace;
    unknown atoms raise `InputError`) or a bool row of length F."""
    if isinstance(state, np.ndarray) and state.dtype.kind in "biuf":
        row = state
    else:
        items = state.split() if isinstance(state, str) else list(state)
        if all(isinstance(x, str) for x in items):  # static atoms are accepted and ignored
            return task.bits_from_atoms(n for n in items if _is_feature_name(task, n) or not task.is_static_name(n))
        if any(isinstance(x, str) for x in items):
            raise InputError("a state is either atom names or a bool row, not a mix")
        row = np.asarray(items)
    if row.ndim != 1 or row.shape[0] != task.n_features:
        raise InputError(f"state has shape {row.shape}, expected ({task.n_features},) for {task.name}")
    if row.dtype != bool and not np.isin(row, (0, 1)).all():
        raise InputError("a bool state row must hold only 0/1 or True/False")
    return row.astype(bool)


def _is_feature_name(task: Task, name: str) -> bool:
    return name.replace(" ", "").lower() in task.index


def _constraints(task: Task, constraints: Sequence[Constraint] | None, rules, reachable=None, progress=None) -> tuple[Constraint, ...]:
    if constraints is not None:
        return tuple(constraints)
    from fss_sat.constraints.derive import derive_constraints

    return derive_constraints(task, rules=rules, reachable=reachable, progress=progress)


def _space(task: Task, max_states: int, progress: Callable[[int, int | None], None] | None = None) -> StateSpace | None:
    try:
        return StateSpace.build(task, max_states=max_states, progress=progress)
    except StateSpaceError:
        return None


def _stage(progress: StageProgress, name: str) -> Callable[[int, int | None], None]:
    """The `(done, total)` callback of one named stage."""
    return lambda done, total=None: progress(name, done, total)


def violation(c: Constraint, index: int, true_atoms: frozenset[str]) -> Violation | None:
    """The `Violation` of constraint `c` by a state's true atoms, or None if `c` holds."""
    if c.holds(true_atoms):
        return None
    on = tuple(a for a in c.atoms if a in true_atoms)
    if c.kind == "acyclic":
        cyc = find_cycle(list(on)) or []
        pred = c.atoms[0].split("(")[0]
        edges = tuple(f"{pred}({u},{v})" for u, v in zip(cyc, cyc[1:]))
        return Violation(c.rule, c.kind, f"cycle {ARROW.join(cyc)} of the acyclic relation {pred}", edges, index)
    if c.kind == "fixed_true":
        atoms = tuple(a for a in c.atoms if a not in true_atoms)
    elif c.kind == "exactly_one" and not on:
        atoms = c.atoms
    else:
        atoms = on
    return Violation(c.rule, c.kind, c.source, atoms, index)


def violations(task: Task, constraints: Sequence[Constraint], bits: np.ndarray) -> tuple[Violation, ...]:
    """Every constraint a state (bool row) violates, in constraint order."""
    true_atoms = frozenset(task.atoms_from_bits(bits))
    out = (violation(c, i, true_atoms) for i, c in enumerate(constraints))
    return tuple(v for v in out if v is not None)


def violated_rows(task: Task, constraints: Sequence[Constraint], bits: np.ndarray) -> np.ndarray:
    """Bool `N x C`: entry (r, k) is true when state r violates constraint k (vectorised)."""
    rows = np.asarray(bits, dtype=bool)
    out = np.zeros((rows.shape[0], len(constraints)), dtype=bool)
    for k, c in enumerate(constraints):
        if not c.atoms:
            continue
        idx = [task.feature_index(a) for a in c.atoms]
        sub = rows[:, idx]
        n = sub.sum(axis=1)
        if c.kind == "fixed_false":
            out[:, k] = n > 0
        elif c.kind == "fixed_true":
            out[:, k] = n < len(idx)
        elif c.kind in ("at_most_one", "mutex"):
            out[:, k] = n > 1
        elif c.kind == "exactly_one":
            out[:, k] = n != 1
        elif c.kind == "nand":
            out[:, k] = n == len(idx)
        else:  # acyclic: transitive closure over the nodes (Warshall, vectorised over rows)
            pos = {v: i for i, v in enumerate(c.nodes)}
            m = len(c.nodes)
            reach = np.zeros((rows.shape[0], m, m), dtype=bool)
            for j, a in enumerate(c.atoms):
                u, v = edge_of(a)
                reach[:, pos[u], pos[v]] = sub[:, j]
            for w in range(m):
                reach |= reach[:, :, w, None] & reach[:, None, w, :]
            out[:, k] = reach[:, np.arange(m), np.arange(m)].any(axis=1)
    return out
