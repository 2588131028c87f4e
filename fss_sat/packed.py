"""States as packed bits (uint64 words, bit i of a row is feature i, little-endian) and ground
actions as masks over them: the representation BFS (`fss_sat.bfs`) and `StateSpace` share."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fss_sat.domain import Task

if TYPE_CHECKING:  # numpy loads with the first array work, not with this module
    import numpy as np


def words_for(n_features: int) -> int:
    return max(1, (n_features + 63) // 64)


def pack_rows(bits: np.ndarray, n_words: int) -> np.ndarray:
    """Bool `N x F` to uint64 `N x W` (little-endian bit order)."""
    import numpy as np

    bits = np.asarray(bits, dtype=bool)
    packed = np.packbits(bits, axis=1, bitorder="little")
    out = np.zeros((bits.shape[0], n_words * 8), dtype=np.uint8)
    out[:, : packed.shape[1]] = packed
    return out.view(np.uint64)


def unpack_rows(words: np.ndarray, n_features: int) -> np.ndarray:
    """uint64 `N x W` back to bool `N x F`."""
    import numpy as np

    as_bytes = np.ascontiguousarray(words).view(np.uint8)
    return np.unpackbits(as_bytes, axis=1, bitorder="little", count=n_features).astype(bool)


def ints_to_words(rows: Sequence[int], n_words: int) -> np.ndarray:
    """States as ints (bit i = feature i) to uint64 `N x W`, the layout of `pack_rows`."""
    import numpy as np

    data = b"".join(r.to_bytes(8 * n_words, "little") for r in rows)
    return np.frombuffer(data, dtype=np.uint8).view(np.uint64).reshape(len(rows), n_words).copy()


def row_keys(words: np.ndarray) -> np.ndarray:
    import numpy as np

    w = np.ascontiguousarray(words)
    return w.view(np.dtype((np.void, w.shape[1] * 8))).ravel()


@dataclass(frozen=True, slots=True)
class ActionMasks:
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
        import numpy as np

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


def mask_words(items: Sequence[Sequence[int]], n_words: int) -> np.ndarray:
    """uint64 `len(items) x W`: row k has the bits of `items[k]` set."""
    import numpy as np

    out = np.zeros((len(items), n_words), dtype=np.uint64)
    rows = np.repeat(np.arange(len(items), dtype=np.int64), [len(x) for x in items])
    bits = np.fromiter((f for x in items for f in x), dtype=np.int64, count=rows.size)
    np.bitwise_or.at(out, (rows, bits >> 6), np.left_shift(np.uint64(1), (bits & 63).astype(np.uint64)))
    return out


def action_masks(task: Task, n_words: int) -> ActionMasks:
    import numpy as np

    A = len(task.actions)
    effects = [e for a in task.actions for e in a.cond]
    ptr = np.zeros(A + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(a.cond) for a in task.actions], dtype=np.int64)

    def mask(items, field: str) -> np.ndarray:
        return mask_words([getattr(x, field) for x in items], n_words)

    return ActionMasks(
        mask(task.actions, "pre_pos"), mask(task.actions, "pre_neg"), mask(task.actions, "add"),
        ~mask(task.actions, "delete"), ptr, mask(effects, "pos"), mask(effects, "neg"), mask(effects, "add"),
        mask(effects, "delete"),
    )


# ---------------------------------------------------------------- BFS in plain Python
