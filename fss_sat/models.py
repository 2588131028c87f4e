"""Model enumeration projected onto the features, with a cap (for completeness checks)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from pysat.solvers import Solver

from fss_sat.encode import Encoding


def iter_feature_models(enc: Encoding, *, cap: int | None = None) -> Iterator[np.ndarray]:
    """Distinct feature assignments that extend to models of the hard clauses.

    Blocking clauses range over the feature variables only, so auxiliaries never duplicate a
    model. Order is the solver's (deterministic for fixed input).
    """
    F = enc.n_features
    n = 0
    with Solver(name="m22", bootstrap_with=[list(c) for c in enc.clauses]) as s:
        while (cap is None or n < cap) and s.solve():
            model = s.get_model()
            row = np.zeros(F, dtype=bool)
            for lit in model[:F] if len(model) >= F else model:
                if 0 < lit <= F:
                    row[lit - 1] = True
            yield row
            n += 1
            s.add_clause([-(i + 1) if row[i] else (i + 1) for i in range(F)])


def count_models(enc: Encoding, *, cap: int = 1_000_000) -> tuple[int, bool]:
    """`(count, capped)`: number of feature-projected models, stopping at `cap`."""
    n = 0
    for _ in iter_feature_models(enc, cap=cap + 1):
        n += 1
    return (cap, True) if n > cap else (n, False)
