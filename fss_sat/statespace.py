"""Reachable states by breadth-first search, stored as packed bits.

BFS runs layer by layer and vectorised over the frontier: every ground action is tested
against the frontier states where one of its precondition atoms holds (`_anchors`), all at
once on 64-bit words, and so is every conditional effect
(`GroundEffect`) of an applicable action, against the states it applies to. States are
deduplicated by their packed bytes, so the order is deterministic: BFS layers, and within a
layer by bytes.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError, StateSpaceError


@dataclass(frozen=True, slots=True)
class StateSpaceConfig:
    """Limits for enumeration. `max_states` caps BFS; past it a `StateSpaceError` is raised."""

    max_states: int = 2_000_000


def _n_words(n_features: int) -> int:
    return max(1, (n_features + 63) // 64)


def pack_rows(bits: np.ndarray, n_words: int) -> np.ndarray:
    """Bool `N x F` to uint64 `N x W` (little-endian bit order)."""
    bits = np.asarray(bits, dtype=bool)
    packed = np.packbits(bits, axis=1, bitorder="little")
    out = np.zeros((bits.shape[0], n_words * 8), dtype=np.uint8)
    out[:, : packed.shape[1]] = packed
    return out.view(np.uint64)


def unpack_rows(words: np.ndarray, n_features: int) -> np.ndarray:
    """uint64 `N x W` back to bool `N x F`."""
    as_bytes = np.ascontiguousarray(words).view(np.uint8)
    return np.unpackbits(as_bytes, axis=1, bitorder="little", count=n_features).astype(bool)


def _keys(words: np.ndarray) -> np.ndarray:
    w = np.ascontiguousarray(words)
    return w.view(np.dtype((np.void, w.shape[1] * 8))).ravel()


@dataclass(frozen=True, slots=True)
class _ActionMasks:
    pre: np.ndarray
    neg: np.ndarray
    add: np.ndarray
    keep: np.ndarray  # ~delete
    eff_ptr: np.ndarray  # conditional effects of action a: rows eff_ptr[a]:eff_ptr[a + 1] below
    eff_pos: np.ndarray
    eff_neg: np.ndarray
    eff_add: np.ndarray
    eff_del: np.ndarray

    def successors(self, a: int, rows: np.ndarray) -> np.ndarray:
        """Action `a` applied to packed `rows` where it is applicable: conditions read in
        `rows`, then every delete, then every add (adds win), as `Task.apply`."""
        lo, hi = int(self.eff_ptr[a]), int(self.eff_ptr[a + 1])
        if lo == hi:
            return (rows & self.keep[a]) | self.add[a]
        dele = np.repeat(~self.keep[a][None, :], rows.shape[0], axis=0)
        add = np.repeat(self.add[a][None, :], rows.shape[0], axis=0)
        for e in range(lo, hi):
            fired = np.all((rows & self.eff_pos[e]) == self.eff_pos[e], axis=1) & np.all((rows & self.eff_neg[e]) == 0, axis=1)
            if fired.any():
                dele[fired] |= self.eff_del[e]
                add[fired] |= self.eff_add[e]
        return (rows & ~dele) | add


def _anchors(task: Task) -> list[tuple[int, list[int]]]:
    """Actions grouped by one positive precondition atom each (-1: none), so a layer tests an
    action only on the frontier states where its anchor holds. The anchor is the precondition
    atom of the predicate with the most groundings (true in the fewest states, typically: a
    grid's `at-robot(place)` over `arm-empty()`); groups in order of first action. Successors
    are deduplicated and sorted by bytes per layer, so the grouping does not change the result."""
    size: dict[str, int] = {}
    for atom in task.atoms:
        size[atom.predicate] = size.get(atom.predicate, 0) + 1
    groups: dict[int, list[int]] = {}
    for k, a in enumerate(task.actions):
        f = max(a.pre_pos, key=lambda i: (size[task.atoms[i].predicate], -i)) if a.pre_pos else -1
        groups.setdefault(f, []).append(k)
    return list(groups.items())


def _action_masks(task: Task, n_words: int) -> _ActionMasks:
    A = len(task.actions)
    F = task.n_features

    def mask(items, field: str) -> np.ndarray:
        m = np.zeros((len(items), F), dtype=bool)
        for i, a in enumerate(items):
            m[i, list(getattr(a, field))] = True
        return pack_rows(m, n_words)

    effects = [e for a in task.actions for e in a.cond]
    ptr = np.zeros(A + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(a.cond) for a in task.actions], dtype=np.int64)
    return _ActionMasks(
        mask(task.actions, "pre_pos"), mask(task.actions, "pre_neg"), mask(task.actions, "add"),
        ~mask(task.actions, "delete"), ptr, mask(effects, "pos"), mask(effects, "neg"), mask(effects, "add"),
        mask(effects, "delete"),
    )


class StateSpace:
    """The reachable states of a task: packed rows, membership and index conversion."""

    def __init__(self, task: Task, words: np.ndarray, depth: np.ndarray) -> None:
        self.task = task
        self.words = words
        self.depth = depth
        self._n_words = words.shape[1]
        keys = _keys(words)
        self._order = np.argsort(keys, kind="stable")
        self._sorted_keys = keys[self._order]
        self._bits: np.ndarray | None = None

    # ------------------------------------------------------------ construction
    @classmethod
    def build(
        cls,
        task: Task,
        *,
        config: StateSpaceConfig | None = None,
        max_states: int | None = None,
        progress: Callable[[int, int | None], None] | None = None,
        forecast: bool = False,
    ) -> StateSpace:
        """BFS from the initial state; past `max_states` states a `StateSpaceError`.

        With `forecast`, it also stops (same error) as soon as the layers grow fast enough that
        the next layer would pass the cap: the states so far plus the last layer times its
        growth over the layer before. That saves computing the layer that passes it, for
        callers that only use a complete BFS (`cooc`); it can stop a BFS whose layers would
        have shrunk in time, never one that passes the cap.

        `progress(n, None)` is called after each layer with the number of states found so far
        (the total is unknown until the search ends); the library itself never prints.
        """
        cap = max_states if max_states is not None else (config or StateSpaceConfig()).max_states
        W = _n_words(task.n_features)
        masks = _action_masks(task, W)
        anchors = _anchors(task)
        frontier = pack_rows(task.init_bits()[None, :], W)
        layers = [frontier]
        depths = [np.zeros(1, dtype=np.int32)]
        seen = np.sort(_keys(frontier))
        total = 1
        level = 0
        while frontier.shape[0]:
            level += 1
            succ = []
            for f, acts in anchors:
                if f < 0:
                    rows = frontier
                else:
                    hit = np.flatnonzero((frontier[:, f >> 6] >> np.uint64(f & 63)) & np.uint64(1))
                    if not hit.size:
                        continue
                    rows = frontier[hit]
                for a in acts:
                    ok = np.all((rows & masks.pre[a]) == masks.pre[a], axis=1) & np.all((rows & masks.neg[a]) == 0, axis=1)
                    if ok.any():
                        succ.append(masks.successors(a, rows[ok]))
            if not succ:
                break
            cand = np.concatenate(succ)
            ckeys = _keys(cand)
            _, first = np.unique(ckeys, return_index=True)
            first.sort()
            cand, ckeys = cand[first], ckeys[first]
            pos = np.searchsorted(seen, ckeys)
            pos = np.minimum(pos, seen.size - 1)
            new = seen[pos] != ckeys
            cand, ckeys = cand[new], ckeys[new]
            if not cand.shape[0]:
                break
            order = np.argsort(ckeys, kind="stable")
            cand, ckeys = cand[order], ckeys[order]
            total += cand.shape[0]
            if total > cap:
                raise StateSpaceError(
                    f"{task.name}: more than {cap} reachable states (max_states); "
                    "raise the cap or use constraint-based methods"
                )
            if forecast and cand.shape[0] > frontier.shape[0] and total + cand.shape[0] ** 2 / frontier.shape[0] > cap:
                raise StateSpaceError(
                    f"{task.name}: BFS forecast to pass {cap} reachable states (max_states) at depth {level + 1}; "
                    "raise the cap or use constraint-based methods"
                )
            layers.append(cand)
            depths.append(np.full(cand.shape[0], level, dtype=np.int32))
            seen = np.sort(np.concatenate([seen, ckeys]))
            frontier = cand
            if progress is not None:
                progress(total, None)
        return cls(task, np.concatenate(layers), np.concatenate(depths))

    # ------------------------------------------------------------ queries
    def __len__(self) -> int:
        return int(self.words.shape[0])

    @property
    def n_states(self) -> int:
        return len(self)

    def bit_matrix(self) -> np.ndarray:
        """All states as bool `S x F`, in state-index order (cached)."""
        if self._bits is None:
            self._bits = unpack_rows(self.words, self.task.n_features)
        return self._bits

    def bits(self, index: int) -> np.ndarray:
        if not 0 <= index < len(self):
            raise InputError(f"state index {index} out of range [0, {len(self)})")
        return unpack_rows(self.words[index : index + 1], self.task.n_features)[0]

    def atoms(self, index: int) -> tuple[str, ...]:
        return self.task.atoms_from_bits(self.bits(index))

    def indices_of(self, states: np.ndarray) -> np.ndarray:
        """State index of each bool row of `states` (`N x F`), or -1 where unreachable."""
        rows = np.asarray(states, dtype=bool)
        if rows.ndim == 1:
            rows = rows[None, :]
        if rows.shape[1] != self.task.n_features:
            raise InputError(f"states have {rows.shape[1]} columns, expected {self.task.n_features}")
        keys = _keys(pack_rows(rows, self._n_words))
        pos = np.minimum(np.searchsorted(self._sorted_keys, keys), len(self) - 1)
        hit = self._sorted_keys[pos] == keys
        return np.where(hit, self._order[pos], -1)

    def index_of(self, state: np.ndarray | Iterable[str]) -> int:
        """Index of one state given as a bit row or as its true atoms; -1 if unreachable."""
        return int(self.indices_of(self._as_bits(state))[0])

    def contains(self, state: np.ndarray | Iterable[str]) -> bool:
        return self.index_of(state) >= 0

    def contains_many(self, states: np.ndarray) -> np.ndarray:
        return self.indices_of(states) >= 0

    def _as_bits(self, state: np.ndarray | Iterable[str]) -> np.ndarray:
        if isinstance(state, np.ndarray) and state.dtype != object:
            return state.astype(bool)
        items = list(state)
        if items and all(isinstance(x, str) for x in items):
            return self.task.bits_from_atoms(items)
        return np.asarray(items, dtype=bool)

    def successors(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CSR successor lists over ground actions: `(indptr, target, action)`.

        Row s lists every action applicable in state s (in action order) and the state it leads
        to. A copy of a ground action (see `GroundAction`) is listed under `task.canonical`, the
        index of its first copy; copies are mutually exclusive, so each name appears once.
        """
        masks = _action_masks(self.task, self._n_words)
        S = len(self)
        src_all, dst_all, act_all = [], [], []
        for a in range(masks.pre.shape[0]):
            ok = np.all((self.words & masks.pre[a]) == masks.pre[a], axis=1) & np.all(
                (self.words & masks.neg[a]) == 0, axis=1
            )
            idx = np.flatnonzero(ok)
            if not idx.size:
                continue
            nxt = masks.successors(a, self.words[idx])
            keys = _keys(nxt)
            pos = np.minimum(np.searchsorted(self._sorted_keys, keys), S - 1)
            if not np.all(self._sorted_keys[pos] == keys):  # pragma: no cover - closed under actions by BFS
                raise StateSpaceError("state space is not closed under its actions")
            src_all.append(idx)
            dst_all.append(self._order[pos])
            act_all.append(np.full(idx.size, self.task.canonical[a], dtype=np.int64))
        if not src_all:
            return np.zeros(S + 1, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        src = np.concatenate(src_all)
        dst = np.concatenate(dst_all)
        act = np.concatenate(act_all)
        order = np.lexsort((act, src))
        src, dst, act = src[order], dst[order], act[order]
        indptr = np.zeros(S + 1, dtype=np.int64)
        np.cumsum(np.bincount(src, minlength=S), out=indptr[1:])
        return indptr, dst.astype(np.int64), act
