"""`explain(task, state)`: validity, violated constraints, a minimum correction set and a
smallest unsatisfiable core of one state against the task's constraints.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from fss_sat.constraints.base import Constraint
from fss_sat.debug.common import _constraints, _is_feature_name, _space, state_bits, violations
from fss_sat.debug.reports import CoreItem, Explanation
from fss_sat.domain import Task
from fss_sat.encode import Encoding, encode
from fss_sat.errors import SolverError
from fss_sat.features import parse_atom

# ---------------------------------------------------------------- explain


def _flip_names(task: Task, a: np.ndarray, b: np.ndarray) -> tuple[str, ...]:
    return tuple(task.features[i] for i in np.flatnonzero(a != b))


def min_correction(enc: Encoding, bits: np.ndarray) -> np.ndarray:
    """A satisfying feature row at minimum Hamming distance from `bits` (the rc2 backend,
    unstratified, a weight-1 preference per feature for its value in `bits`)."""
    from fss_sat.solve import INFEASIBLE, make_backend

    backend = make_backend("rc2", enc.clauses, enc.n_vars, stratified=False)
    res = backend.solve(weights=np.where(np.asarray(bits, dtype=bool), 1, -1))
    if res.status == INFEASIBLE:
        raise SolverError(f"{enc.task.name}: the constraints are unsatisfiable; no state satisfies them")
    return res.model[: enc.task.n_features].copy()


def minimal_core(enc: Encoding, bits: np.ndarray) -> tuple[CoreItem, ...]:
    """A smallest MUS (`fss_sat.models.smallest_core`, pysat's `OptUx`) of constraint clause
    groups plus the state's literals.

    Each constraint's clauses count as one item, so the core names whole constraints; every
    constraint and every state literal weighs 1, so the core is the shortest conflict between
    the state and the rules. () when the state satisfies them.
    """
    from fss_sat.models import smallest_core

    cons, feats = smallest_core(enc, bits)
    out = []
    for i in cons:
        c = enc.constraints[i]
        out.append(CoreItem("constraint", c.rule, c.source, c.atoms))
    for i in feats:
        out.append(CoreItem("state", atoms=(enc.task.features[i],), value=bool(bits[i])))
    return tuple(out)


def explain(
    task: Task,
    state: Iterable[str] | Sequence[bool] | np.ndarray,
    *,
    constraints: Sequence[Constraint] | None = None,
    rules: str | Sequence[str] | None = None,
    max_states: int = 200_000,
) -> Explanation:
    """Explain one assignment (true atom names or a bool row) against the task's constraints.

    `constraints` default to `derive_constraints(task, rules=rules)`. Validity is BFS
    reachability when the space has at most `max_states` states, else constraint satisfaction.
    """
    bits = state_bits(task, state)
    wrong = judge_atoms(task, state, bits)
    space = _space(task, max_states)
    cons = _constraints(task, constraints, rules, reachable=space if space is not None else max_states)
    enc = encode(task, cons)
    viol = violations(task, cons, bits)
    sat = enc.satisfies(bits)
    if not sat and not viol:  # pragma: no cover - the encoding is exact for every kind
        raise SolverError(f"{task.name}: the state falsifies the clauses but no constraint reports it")
    if sat:
        fixed, mus = bits, ()
    else:
        fixed, mus = min_correction(enc, bits), minimal_core(enc, bits)
    flipped_reachable = None if space is None else space.contains(fixed)
    nearest = None
    if space is not None and not flipped_reachable:
        M = space.bit_matrix()
        nearest = _flip_names(task, bits, M[int(np.argmin((M != bits).sum(axis=1)))])
    return Explanation(
        task=task.name,
        state=task.atoms_from_bits(bits),
        valid=(space.contains(bits) if space is not None else sat) and not wrong,
        features_valid=space.contains(bits) if space is not None else sat,
        check="bfs" if space is not None else "constraints",
        satisfies_constraints=sat,
        violated=viol,
        min_flips=_flip_names(task, bits, fixed),
        flipped_state=task.atoms_from_bits(fixed),
        flipped_reachable=flipped_reachable,
        nearest_reachable_flips=nearest,
        mus=mus,
        n_constraints=len(cons),
        wrong_atoms=wrong,
    )


def judge_atoms(task: Task, state, bits: np.ndarray) -> tuple[str, ...]:
    """`atom: why` for each atom the state gets wrong that is not a feature.

    Given as names, a static atom false in `:init` is wrong, and a derived atom that its rules
    make false in the state. When the names include a static (derived) atom, they are read as
    the whole state for statics (derived atoms) too: a true one left out is wrong as well.
    A bool row says nothing about either."""
    if isinstance(state, np.ndarray) or not isinstance(state, (str, Iterable)):
        return ()
    items = state.split() if isinstance(state, str) else list(state)
    if not all(isinstance(x, str) for x in items):
        return ()
    given = {str(parse_atom(n)) for n in items if not _is_feature_name(task, n) and task.is_static_name(n)}
    derived = {n for n in given if task.is_derived_name(n)}
    static = given - derived
    wrong = []
    true_static = {str(a) for a in task.static_atoms}
    for n in sorted(static):
        if n not in true_static:
            wrong.append(f"{n}: static atom false in :init")
    if static:
        wrong += [f"{n}: static atom true in :init and missing" for n in sorted(true_static - static)]
    for n in sorted(derived):
        if not task.derived_holds(n, bits):
            wrong.append(f"{n}: derived atom false in this state by its rules")
    if derived:
        true_derived = {str(a) for a in task.derived_values if task.derived_holds(str(a), bits)}
        wrong += [f"{n}: derived atom true in this state by its rules and missing" for n in sorted(true_derived - derived)]
    return tuple(wrong)
