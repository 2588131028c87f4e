"""What the hard clauses of an `Encoding` admit, read back as feature rows and indices.

- `iter_feature_models` / `enumerate_count`: feature-projected models by blocking clauses,
  with a cap (for completeness checks). The exact count of any size is
  `fss_sat.compiled.count_models`, on the compiled diagram.
- `forced_features`: the features every model fixes false (dead) or true (constant).
- `smallest_core`: the constraints and state features of a smallest conflict with a state.

The solving goes through `fss_sat.solve.sat`; literals stay between the encoding and the
solver, and callers get bool rows and indices.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from fss_sat.encode import Encoding
from fss_sat.errors import SolverError
from fss_sat.solve.sat import backbone, guard_groups, iter_models, smallest_mus


def iter_feature_models(enc: Encoding, *, cap: int | None = None) -> Iterator[np.ndarray]:
    """Distinct feature assignments that extend to models of the hard clauses.

    Blocking clauses range over the feature variables only, so auxiliaries never duplicate a
    model. Order is the solver's (deterministic for fixed input).
    """
    yield from iter_models(enc.clauses, enc.n_features, cap=cap)


def enumerate_count(enc: Encoding, *, cap: int = 1_000_000) -> tuple[int, bool]:
    """`(count, capped)`: the number of feature-projected models, enumerated by blocking
    clauses and stopping past `cap` (then `(cap, True)`)."""
    n = 0
    for _ in iter_feature_models(enc, cap=cap + 1):
        n += 1
    return (cap, True) if n > cap else (n, False)


def forced_features(enc: Encoding) -> tuple[np.ndarray, np.ndarray]:
    """(dead, constant) bool masks over the features: those the hard clauses force false / true.
    Raises `SolverError` when the clauses have no model."""
    forced = backbone(enc.clauses, enc.n_features)
    if forced is None:
        raise SolverError(f"{enc.task.name}: the constraints are unsatisfiable")
    return forced


def smallest_core(enc: Encoding, bits: Sequence[bool] | np.ndarray) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """A smallest unsatisfiable core of the state `bits` against the constraints: (indices into
    `enc.constraints`, feature indices of the state), each sorted; ((), ()) when the state
    satisfies them. Each constraint's clauses count as one item, as does each state literal."""
    by_constraint: dict[int, list[tuple[int, ...]]] = {}
    for g in enc.groups:
        by_constraint.setdefault(g.constraint, []).extend(enc.clauses[g.start : g.end])
    order = sorted(by_constraint)
    guarded, selectors = guard_groups([by_constraint[ci] for ci in order], enc.n_vars)
    state = [[lit] for lit in enc.assumptions(bits)]
    mus = smallest_mus(guarded, [*selectors, *state])
    k = len(order)
    return tuple(order[i] for i in mus if i < k), tuple(i - k for i in mus if i >= k)
