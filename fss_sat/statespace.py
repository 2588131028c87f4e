"""The reachable states of a task (`StateSpace`): BFS (`fss_sat.bfs`) once, then membership,
index conversion and successor lists over the packed rows."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fss_sat.bfs import search
from fss_sat.domain import Task
from fss_sat.errors import InputError, StateSpaceError
from fss_sat.packed import action_masks, pack_rows, row_keys, unpack_rows

if TYPE_CHECKING:  # numpy loads with the first array work, not with this module
    import numpy as np

@dataclass(frozen=True, slots=True)
class StateSpaceConfig:
    """Limits for enumeration. `max_states` caps BFS; past it a `StateSpaceError` is raised."""

    max_states: int = 2_000_000


class StateSpace:
    """The reachable states of a task: packed rows, membership and index conversion."""

    def __init__(self, task: Task, words: np.ndarray, depth: np.ndarray) -> None:
        import numpy as np

        self.task = task
        self.words = words
        self.depth = depth
        self._n_words = words.shape[1]
        keys = row_keys(words)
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
        the next two layers would pass the cap: the states so far plus the last layer grown
        twice more by its growth over the layer before. That saves computing the layers that
        pass it, for callers that only use a complete BFS (`cooc`, where a BFS given up costs
        as much as one finished); it can stop a BFS whose layers would have shrunk in time,
        never one that passes the cap.

        `progress(n, None)` is called after each layer with the number of states found so far
        (the total is unknown until the search ends); the library itself never prints.
        """
        cap = max_states if max_states is not None else (config or StateSpaceConfig()).max_states
        found = search(task, max_states=cap, forecast=forecast, progress=progress)
        return cls(task, found.packed(), found.depths())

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
        import numpy as np

        rows = np.asarray(states, dtype=bool)
        if rows.ndim == 1:
            rows = rows[None, :]
        if rows.shape[1] != self.task.n_features:
            raise InputError(f"states have {rows.shape[1]} columns, expected {self.task.n_features}")
        keys = row_keys(pack_rows(rows, self._n_words))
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
        import numpy as np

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
        import numpy as np

        masks = action_masks(self.task, self._n_words)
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
            keys = row_keys(nxt)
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
