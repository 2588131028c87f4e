"""Variable orders for the compiled circuit: validation and the `auto` heuristic.

Order matters (blocksworld 8: 300k nodes in canonical order, 86k with `auto`). `order="auto"`
puts fixed features first, then lays out disjoint exactly-one / at-most-one groups one after
another (a multi-valued variable each), then the remaining features after the last group they
share a constraint with. Blocksworld grows by about 3.6x per block (86k nodes at 8 blocks, 1.1M
at 10, 15M at 12); tables stay tiny (4,242 nodes at 20 x 10).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from fss_sat.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from fss_sat.constraints.base import Constraint
    from fss_sat.domain import Task


def _feature_levels(order: np.ndarray, F: int) -> np.ndarray:
    level = np.empty(F, dtype=np.int64)
    level[order] = np.arange(F)
    return level


def check_order(order: Sequence[int], n_features: int) -> np.ndarray:
    """Validate a permutation of `range(n_features)`."""
    arr = np.asarray(order, dtype=np.int64)
    if arr.ndim != 1 or arr.shape[0] != n_features or not np.array_equal(np.sort(arr), np.arange(n_features)):
        raise InputError(f"order must be a permutation of the {n_features} feature indices")
    return arr.astype(np.int32)


def auto_order(task: Task, constraints: Sequence[Constraint], fixed: Sequence[int] = ()) -> np.ndarray:
    """A variable order from the constraints: fixed features first, then disjoint exactly-one /
    at-most-one groups laid out one after another, then the rest after their last group.

    Deterministic: groups are taken largest first, ties by their sorted feature indices.
    """
    F = task.n_features
    idx = task.index
    fixed_set = {int(i) for i in fixed}
    for c in constraints:
        if c.kind in ("fixed_false", "fixed_true"):
            fixed_set.update(idx[a] for a in c.atoms)
    groups = []
    for c in constraints:
        if c.kind in ("exactly_one", "at_most_one"):
            g = tuple(sorted({idx[a] for a in c.atoms} - fixed_set))
            if len(g) > 1:
                groups.append(g)
    groups = sorted(set(groups), key=lambda g: (-len(g), g))
    taken: set[int] = set()
    chosen = []
    for g in groups:
        if taken.isdisjoint(g):
            chosen.append(g)
            taken.update(g)
    chosen.sort(key=lambda g: g[0])
    rank = {}  # feature -> index of its chosen group
    for k, g in enumerate(chosen):
        for f in g:
            rank[f] = k
    # every other feature goes after the last chosen group it shares a constraint with
    after = {f: -1 for f in range(F) if f not in rank and f not in fixed_set}
    for c in constraints:
        members = [idx[a] for a in c.atoms]
        last = max((rank[m] for m in members if m in rank), default=-1)
        for m in members:
            if m in after:
                after[m] = max(after[m], last)
    slots: list[list[int]] = [[] for _ in range(len(chosen) + 1)]
    for f in sorted(after):
        slots[after[f] + 1].append(f)
    out = sorted(fixed_set) + slots[0]
    for k, g in enumerate(chosen):
        out.extend(g)
        out.extend(slots[k + 1])
    return check_order(out, F)
