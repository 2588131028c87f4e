"""The circuit value type: a layered, quasi-reduced ordered binary decision diagram.

Every path tests every feature once, in `order`. Level `i` tests feature `order[i]`; each node
has a `lo` child (feature false) and a `hi` child (feature true) on level `i + 1`, or `-1` for
the FALSE terminal; the last level is the TRUE terminal. No two nodes of a level have the same
children, so for a fixed order the diagram of a set of states is unique (both compilation
routes of `fss_sat.compiled.compile` give identical arrays when the constraints are complete).
Layering makes each pass a few gathers per level, batched over frames, with no per-node Python.

`_levels` gives the level-local view that the numpy and torch passes walk.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: `progress(done, total)`: called as work advances (levels compiled, levels counted); the
#: library never prints, the CLI turns it into a progress bar on a terminal
Progress = Callable[[int, "int | None"], None]


@dataclass(frozen=True, eq=False, slots=True)
class Circuit:
    """Flat arrays of a layered reduced OBDD, nodes in topological order (root first).

    `order[i]` is the feature tested on level i; nodes of level i are `level_ptr[i]` to
    `level_ptr[i + 1] - 1`; the last node is the TRUE terminal (`var == -1`). `lo` / `hi` are
    global child ids (`-1`: FALSE). Within a level, nodes come lo-only, hi-only, then both.
    """

    n_features: int
    order: np.ndarray  # int32[F]
    level_ptr: np.ndarray  # int64[F + 2]
    var: np.ndarray  # int32[n_nodes], feature tested, -1 for the terminal
    lo: np.ndarray  # int32[n_nodes]
    hi: np.ndarray  # int32[n_nodes]
    route: str = ""
    compile_seconds: float = 0.0
    built_nodes: int = 0  # nodes created before reduction (what the budget counts)

    @property
    def n_nodes(self) -> int:
        return int(self.var.shape[0])

    @property
    def n_edges(self) -> int:
        """Edges to non-FALSE children (the TRUE terminal counts as a child)."""
        return int((self.lo >= 0).sum() + (self.hi >= 0).sum())

    @property
    def max_width(self) -> int:
        return int(np.diff(self.level_ptr).max())

    def widths(self) -> np.ndarray:
        return np.diff(self.level_ptr)[: self.n_features]



@dataclass(frozen=True, slots=True)
class _Level:
    """Level-local view of one level: children index the next level's nodes."""

    feature: int
    n_lo: int  # lo-only nodes (feature forced false)
    n_hi: int  # hi-only nodes (feature forced true)
    lo_only: np.ndarray
    hi_only: np.ndarray
    b_lo: np.ndarray
    b_hi: np.ndarray
    lo_loc: np.ndarray  # every node's lo child, -1 if none
    hi_loc: np.ndarray
    width: int


def _levels(c: Circuit) -> list[_Level]:
    out = []
    for i in range(c.n_features):
        s, e, base = int(c.level_ptr[i]), int(c.level_ptr[i + 1]), int(c.level_ptr[i + 1])
        lo = c.lo[s:e].astype(np.int64)
        hi = c.hi[s:e].astype(np.int64)
        lo_loc = np.where(lo >= 0, lo - base, -1)
        hi_loc = np.where(hi >= 0, hi - base, -1)
        n_lo = int((hi < 0).sum())
        n_hi = int((lo < 0).sum())
        out.append(
            _Level(
                int(c.order[i]), n_lo, n_hi,
                lo_loc[:n_lo].copy(), hi_loc[n_lo : n_lo + n_hi].copy(),
                lo_loc[n_lo + n_hi :].copy(), hi_loc[n_lo + n_hi :].copy(),
                lo_loc, hi_loc, e - s,
            )
        )
    return out
