"""h^2 mutexes (Haslum & Geffner 2000; Haslum 2009) on the ground task.

The h^2 relaxation keeps a set R of atoms and atom pairs, started from the initial state's
atoms and pairs, and grows it to a fixpoint. A ground action fires when its positive
preconditions and all their pairs are in R; then its adds and all pairs of adds join R, and
so does every pair {p, q} of an add p with an atom q that survives the action: q is in R
together with every precondition, q is not deleted and not a negative precondition (then q
is false before and, not added, false after). Pairs never reached are mutexes, atoms never
reached are false, in every reachable state: by induction, every atom and pair of a
reachable state is in R (Alcázar & Torralba 2015 report that h^2 finds more mutexes than
invariant synthesis).

Negative preconditions only make an action fire less often, so firing ignores them (an
over-approximation); they only strike the atoms they name from the survivors.

Conditional effects (`GroundAction.cond`) are handled conservatively: each effect e is a row
of its own whose precondition is the action's plus e's positive condition (it cannot fire
before those pairs are reached), whose adds are e's adds, and whose survivors also exclude
e's negative condition and e's own deletes (when e adds p, e fired, so its deletes happened).
Every conditional add is a possible add: the adds of two rows of one action are paired when
the two rows' preconditions are reached together (both may fire in one step). A conditional
delete never deletes anything else: it strikes no survivors of the action's unconditional
adds or of other effects (those may fire without it).

Algorithm: R is a bool matrix over the features plus one sentinel atom (index F, paired
with everything) that pads the per-row index lists. One pass over the rows, in chunks,
gathers `~R` at each row's precondition (k padded indices) to find the survivors of every
row at once: O(E * k * F) for E rows (actions plus conditional effects); the adds scatter
the survivor rows into R by a sorted `logical_or.reduceat` (O(adds * F)), and the rows of one
action with conditional effects are paired in O(n^2 * k^2) for its n rows (past the chunk
size, all their adds are paired: coarser, still sound). Passes repeat until R stops
growing (each pass reaches at least one new pair, so at most F^2 passes; in practice about the
depth of the h^2 relaxation). Memory is O(F^2 + chunk). Budgets (`ConstraintConfig`):
`h2_max_pairs` atom pairs, `h2_max_action_atoms` rows x atoms, `h2_max_seconds`; past any of
them an `InputError` names the budget and the field to raise.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fss_sat.constraints.base import Constraint, ConstraintConfig
from fss_sat.domain import Task
from fss_sat.errors import InputError

PROVENANCE = "h^2 mutex"
CHUNK_CELLS = 1 << 24  # elements of the largest temporary per chunk (bool: 16 MiB)


@dataclass(frozen=True, slots=True)
class H2Result:
    """The h^2 fixpoint: `pairs[i, j]` (symmetric, bool F x F) says the pair {i, j} is reached,
    the diagonal that atom i is; `passes` counts the sweeps over the rows."""

    pairs: np.ndarray
    passes: int

    @property
    def reachable(self) -> np.ndarray:
        """Bool mask of the atoms reached under h^2."""
        return np.diagonal(self.pairs).copy()

    def mutex_pairs(self) -> np.ndarray:
        """Pairs `(i, j)`, `i < j`, of reached atoms never reached together; lexicographic."""
        r = self.reachable
        mask = ~self.pairs & r[:, None] & r[None, :]
        i, j = np.nonzero(np.triu(mask, k=1))
        return np.stack([i, j], axis=1)


@dataclass(frozen=True, slots=True)
class _Rows:
    """Padded index lists (pad = F, the sentinel) of the rows: precondition, adds, struck survivors."""

    pre: np.ndarray  # E x k
    add: np.ndarray  # E x m
    excl: np.ndarray  # E x x
    groups: tuple[np.ndarray, ...]  # row indices of each action with more than one row


def _pad(lists: list[list[int]], pad: int) -> np.ndarray:
    width = max((len(x) for x in lists), default=0) or 1
    out = np.full((len(lists), width), pad, dtype=np.intp)
    for r, x in enumerate(lists):
        out[r, : len(x)] = x
    return out


def _rows(task: Task) -> _Rows:
    """One row per action (its unconditional part) and one per conditional effect; rows that
    cannot fire (contradictory preconditions) or add nothing are left out."""
    F = task.n_features
    pre: list[list[int]] = []
    add: list[list[int]] = []
    excl: list[list[int]] = []
    groups: list[np.ndarray] = []
    for a in task.actions:
        pos, neg = set(a.pre_pos), set(a.pre_neg)
        if pos & neg:
            continue  # never applicable
        first = len(pre)
        if a.add:
            pre.append(sorted(pos))
            add.append(sorted(set(a.add)))
            excl.append(sorted(neg | set(a.delete)))
        for e in a.cond:
            epos, eneg = pos | set(e.pos), neg | set(e.neg)
            if not e.add or epos & eneg:
                continue  # adds nothing, or never fires
            pre.append(sorted(epos))
            add.append(sorted(set(e.add)))
            excl.append(sorted(eneg | set(a.delete) | set(e.delete)))
        if len(pre) - first > 1:
            groups.append(np.arange(first, len(pre), dtype=np.intp))
    return _Rows(_pad(pre, F), _pad(add, F), _pad(excl, F), tuple(groups))


def _check_size(task: Task, n_rows: int, cfg: ConstraintConfig) -> None:
    F = task.n_features
    n_pairs = F * (F - 1) // 2
    if n_pairs > cfg.h2_max_pairs:
        raise InputError(
            f"{task.name}: h^2 mutexes need {n_pairs} atom pairs, past the size budget of {cfg.h2_max_pairs} "
            "(raise ConstraintConfig.h2_max_pairs)"
        )
    if n_rows * F > cfg.h2_max_action_atoms:
        raise InputError(
            f"{task.name}: h^2 mutexes need {n_rows} action rows x {F} atoms = {n_rows * F}, past the size budget "
            f"of {cfg.h2_max_action_atoms} (raise ConstraintConfig.h2_max_action_atoms)"
        )


def h2_fixpoint(
    task: Task,
    config: ConstraintConfig | None = None,
    *,
    progress: Callable[[int, int | None], None] | None = None,
) -> H2Result:
    """The h^2 reachable atoms and pairs of `task` (see the module docstring).

    `progress(reached, None)` is called after each pass with the number of reached atoms and
    pairs so far; the library itself never prints.
    """
    cfg = config or ConstraintConfig()
    if not cfg.h2_max_seconds > 0:
        raise InputError(f"h2_max_seconds must be positive, got {cfg.h2_max_seconds}")
    start = time.perf_counter()
    rows = _rows(task)
    _check_size(task, rows.pre.shape[0], cfg)
    F = task.n_features
    R = np.zeros((F + 1, F + 1), dtype=bool)
    init = np.zeros(F + 1, dtype=bool)
    init[list(task.init)] = True
    R[np.ix_(init, init)] = True
    R[F, :] = R[:, F] = True  # the sentinel pads index lists: reached with everything
    E = rows.pre.shape[0]
    width = max(rows.pre.shape[1], rows.add.shape[1], 1)
    chunk = max(1, CHUNK_CELLS // (width * (F + 1)))
    fired = np.zeros(E, dtype=bool)
    passes, count = 0, int(R.sum())
    while True:
        passes += 1
        for lo in range(0, E, chunk):
            if time.perf_counter() - start > cfg.h2_max_seconds:
                raise InputError(
                    f"{task.name}: h^2 mutexes ran past the time budget of {cfg.h2_max_seconds:g} s "
                    "(raise ConstraintConfig.h2_max_seconds)"
                )
            _sweep(R, rows, slice(lo, min(E, lo + chunk)), fired)
        for g in rows.groups:
            _pair_rows(R, rows, g[fired[g]])
        new = int(R.sum())
        if progress is not None:
            progress(_n_reached(R, F), None)
        if new == count:
            return H2Result(R[:F, :F].copy(), passes)
        count = new


def _pair_rows(R: np.ndarray, rows: _Rows, live: np.ndarray) -> None:
    """Pair the adds of every two fired rows of one action whose preconditions are reached
    together (every pair across them), as both may fire in one step; past `CHUNK_CELLS`, pair
    all their adds (coarser, still sound)."""
    n = live.size
    if n < 2:
        return
    pre, add = rows.pre[live], rows.add[live]
    k = pre.shape[1]
    if n * n * k * k > CHUNK_CELLS:
        adds = np.unique(add)
        R[np.ix_(adds, adds)] = True
        return
    joint = R[pre[:, None, :, None], pre[None, :, None, :]].all(axis=(2, 3))  # n x n
    a, b = np.nonzero(np.triu(joint, k=1))
    if a.size:
        R[add[a][:, :, None], add[b][:, None, :]] = True
        R[add[b][:, :, None], add[a][:, None, :]] = True


def _n_reached(R: np.ndarray, F: int) -> int:
    """Atoms and pairs reached, the sentinel left out."""
    sub = R[:F, :F]
    return (int(sub.sum()) + int(np.trace(sub))) // 2


def _sweep(R: np.ndarray, rows: _Rows, span: slice, fired: np.ndarray) -> None:
    """One chunk of rows: fire those whose precondition pairs are reached, add their pairs."""
    pre, add, excl = rows.pre[span], rows.add[span], rows.excl[span]
    n = pre.shape[0]
    bad = ~R[pre].all(axis=1)  # bad[r, q]: q not reached with some precondition of row r
    idx = np.arange(n)[:, None]
    fire = ~bad[idx, pre].any(axis=1)  # bad[r, c] covers the pair {c, c'} and the atom c itself
    if not fire.any():
        return
    fired[span] |= fire
    pre, add, excl, bad = pre[fire], add[fire], excl[fire], bad[fire]
    keep = ~bad & np.diagonal(R)[None, :]  # survivors: reached, with every precondition
    keep[np.arange(pre.shape[0])[:, None], excl] = False  # deleted or false before (the pad is harmless)
    R[add[:, :, None], add[:, None, :]] = True  # adds and pairs of adds
    rr, cc = np.nonzero(add != R.shape[0] - 1)
    ps = add[rr, cc]
    order = np.argsort(ps, kind="stable")
    ps, src = ps[order], rr[order]
    starts = np.flatnonzero(np.r_[True, ps[1:] != ps[:-1]])
    agg = np.logical_or.reduceat(keep[src], starts, axis=0)  # per added atom: every survivor
    targets = ps[starts]
    R[targets, :] |= agg
    R[:, targets] |= agg.T


def h2_constraints(
    task: Task,
    config: ConstraintConfig | None = None,
    *,
    progress: Callable[[int, int | None], None] | None = None,
) -> tuple[Constraint, ...]:
    """`fixed_false` for each atom h^2 never reaches, then one `mutex` per h^2 mutex pair of
    reached atoms, both in canonical feature order (rule `h2`)."""
    res = h2_fixpoint(task, config, progress=progress)
    names = task.features
    out = [
        Constraint("h2", "fixed_false", f"{PROVENANCE}: {names[i]} is unreachable in the h^2 relaxation", (names[i],))
        for i in np.flatnonzero(~res.reachable)
    ]
    for i, j in res.mutex_pairs():
        a, b = names[i], names[j]
        why = f"{PROVENANCE}: {a} and {b} are never reached together in the h^2 relaxation"
        out.append(Constraint("h2", "mutex", why, (a, b)))
    return tuple(out)
