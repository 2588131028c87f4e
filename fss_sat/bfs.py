"""Reachable states by breadth-first search, stored as packed bits.

BFS runs layer by layer (`search`). A small search runs in plain Python on states held as ints
(bit i is feature i), testing each action only where its anchor atom (`_anchor_of`) holds; once
the work spent and forecast for the next layer passes `_PY_WORK` action and effect tests, the
rest runs vectorised in numpy over the whole frontier (`_Vectorised`): the (state, action)
pairs whose two anchors hold, then every precondition of every pair at once on packed words, then
every conditional effect (`GroundEffect`) of an applicable pair. numpy is imported only then,
so a small task's BFS, and the `cooc` rule built on it, never load it. Either way states are
deduplicated and each layer is sorted by its packed bytes, so the order is the same, and
deterministic: BFS layers, and within a layer by bytes.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fss_sat.domain import Task
from fss_sat.errors import StateSpaceError
from fss_sat.packed import ints_to_words, mask_words, row_keys, unpack_rows, words_for

if TYPE_CHECKING:  # numpy loads with the first array work, not with this module
    import numpy as np

_PY_WORK = 50_000
"""Action and effect tests the plain-Python search may spend, those the next layer is
forecast to take included (about 20 ms, a third of importing numpy), before the rest runs
vectorised."""
_CELLS = 1 << 22  # vectorised BFS: frontier rows x features unpacked at once
_PAIRS = 1 << 19  # and (state, action) or (state, effect) pairs tested at once


def _anchor_of(task: Task) -> list[int]:
    """Per action, one positive precondition atom (-1: none), so a search tests an action only
    on the states where that anchor holds. The anchor is the precondition atom of the predicate
    with the most groundings (true in the fewest states, typically: a grid's `at-robot(place)`
    over `arm-empty()`), the earliest feature among those."""
    size: dict[str, int] = {}
    for atom in task.atoms:
        size[atom.predicate] = size.get(atom.predicate, 0) + 1
    return [
        max(a.pre_pos, key=lambda i: (size[task.atoms[i].predicate], -i)) if a.pre_pos else -1 for a in task.actions
    ]


def _bits(items: Iterable[int]) -> int:
    out = 0
    for f in items:
        out |= 1 << f
    return out


class _Plain:
    """One BFS layer in plain Python over int states, testing only anchored actions."""

    def __init__(self, task: Task) -> None:
        # per action: (pre, neg, keep, add, ((pos, neg, add, delete) per conditional effect))
        self.by_anchor: dict[int, list[tuple[int, int, int, int, tuple[tuple[int, int, int, int], ...]]]] = {}
        for f, a in zip(_anchor_of(task), task.actions):
            conds = tuple((_bits(e.pos), _bits(e.neg), _bits(e.add), _bits(e.delete)) for e in a.cond)
            self.by_anchor.setdefault(f, []).append((_bits(a.pre_pos), _bits(a.pre_neg), ~_bits(a.delete), _bits(a.add), conds))
        self.free = self.by_anchor.pop(-1, [])
        self.anchored = _bits(self.by_anchor)

    def successors(self, frontier: Sequence[int]) -> tuple[set[int], int]:
        """Every successor of `frontier`, and the action and effect tests it took."""
        out: set[int] = set()
        work = 0
        by_anchor, free, anchored = self.by_anchor, self.free, self.anchored
        for s in frontier:
            m = s & anchored
            groups = [free] if free else []
            while m:
                low = m & -m
                groups.append(by_anchor[low.bit_length() - 1])
                m ^= low
            for group in groups:
                work += len(group)
                for pre, neg, keep, add, conds in group:
                    if s & pre != pre or s & neg:
                        continue
                    if not conds:
                        out.add((s & keep) | add)
                        continue
                    work += len(conds)
                    dele, plus = ~keep, add
                    for cpos, cneg, cadd, cdel in conds:
                        if s & cpos == cpos and not s & cneg:
                            dele |= cdel
                            plus |= cadd
                    out.add((s & ~dele) | plus)
        return out, work


# ---------------------------------------------------------------- vectorised BFS (numpy)


def _padded(lists: Sequence[Sequence[int]], pad: int) -> np.ndarray:
    """int64 `len(lists) x max length`, short rows filled with `pad`."""
    import numpy as np

    lengths = np.fromiter(map(len, lists), dtype=np.int64, count=len(lists))
    out = np.full((len(lists), int(lengths.max(initial=0))), pad, dtype=np.int64)
    rows = np.repeat(np.arange(len(lists), dtype=np.int64), lengths)
    cols = np.arange(rows.size, dtype=np.int64) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    out[rows, cols] = np.fromiter((x for lst in lists for x in lst), dtype=np.int64, count=rows.size)
    return out


def _ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The concatenation of `arange(s, s + c)` for each start and count."""
    import numpy as np

    ends = np.cumsum(counts)
    return np.arange(int(ends[-1]) if ends.size else 0, dtype=np.int64) + np.repeat(starts - (ends - counts), counts)


def _slices(weights: np.ndarray, limit: int) -> list[tuple[int, int]]:
    """Consecutive index ranges whose `weights` sum to at most `limit` (one item at least)."""
    import numpy as np

    cum = np.cumsum(weights)
    out, lo, n = [], 0, len(weights)
    while lo < n:
        base = int(cum[lo - 1]) if lo else 0
        hi = max(lo + 1, int(np.searchsorted(cum, base + limit, side="right")))
        out.append((lo, hi))
        lo = hi
    return out


class _Vectorised:
    """One BFS layer in numpy: every successor of a packed frontier, with duplicates.

    Each action is tested on the states where its two anchors hold, the precondition atoms
    rarest among the states found so far: the pairs where the first holds come from a bool
    column per distinct first anchor, and the second filters them (a third of the pairs, or
    fewer, on IPC optical-telegraphs, termes and trucks) before the (state, action) pairs are
    tested at once on packed words.
    For conditional effects, states are unpacked to bool rows with two extra columns, always
    true (index F) and always false (F + 1), which pad the condition index lists to one width."""

    def __init__(self, task: Task, n_words: int, seen: np.ndarray) -> None:
        import numpy as np

        F = task.n_features
        acts = task.actions
        self.F, self.W = F, n_words
        # anchors: the two precondition atoms true in the fewest of the states `seen` so far (bool
        # S x F); the always-true column F stands in for a missing one
        freq = seen.sum(axis=0).tolist()
        pairs = [(sorted(a.pre_pos, key=lambda i: (freq[i], i)) + [F, F])[:2] for a in acts]
        first = np.fromiter((p for p, _ in pairs), dtype=np.int64, count=len(acts))
        self.grouped = np.argsort(first, kind="stable")  # actions by first anchor
        self.cols, self.gstart, self.gsize = np.unique(first[self.grouped], return_index=True, return_counts=True)
        self.second = np.fromiter((q for _, q in pairs), dtype=np.int64, count=len(acts))
        # an anchor's bit read straight from the packed bytes (byte `c // 8`, bit `c % 8`); the
        # always-true column F reads the extra all-ones word W that `successors` appends
        self.col_word, self.col_bit = self._bit_of(self.cols)
        self.sec_word, self.sec_bit = self._bit_of(self.second)
        self.has_cond = bool(any(a.cond for a in acts))
        pre = mask_words([a.pre_pos for a in acts], n_words)
        neg = mask_words([a.pre_neg for a in acts], n_words)
        self.pre_cols = [np.ascontiguousarray(pre[:, k]) for k in range(n_words)]
        self.neg_cols = [np.ascontiguousarray(neg[:, k]) for k in range(n_words)]
        self.keep = ~mask_words([a.delete for a in acts], n_words)
        self.add = mask_words([a.add for a in acts], n_words)
        n_cond = np.fromiter((len(a.cond) for a in acts), dtype=np.int64, count=len(acts))
        self.eptr = np.concatenate([[0], np.cumsum(n_cond)]).astype(np.int64)
        self.n_cond = n_cond
        effects = [e for a in acts for e in a.cond]
        self.epos = _padded([e.pos for e in effects], F)
        self.eneg = _padded([e.neg for e in effects], F + 1)
        self.eadd = mask_words([e.add for e in effects], n_words)
        self.edel = mask_words([e.delete for e in effects], n_words)

    def _bit_of(self, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each column's byte in a row's little-endian bytes and its bit mask there; the
        always-true column F reads the first byte of the all-ones word appended at W."""
        import numpy as np

        byte = np.where(cols >= self.F, 8 * self.W, cols // 8)
        mask = np.where(cols >= self.F, 1, 1 << (cols % 8)).astype(np.uint8)
        return byte, mask

    def successors(self, words: np.ndarray) -> np.ndarray:
        import numpy as np

        F = self.F
        out = [np.zeros((0, self.W), dtype=np.uint64)]
        step = max(1, _CELLS // (F + 2))
        for lo in range(0, words.shape[0], step):
            w = words[lo : lo + step]
            wx = np.empty((w.shape[0], self.W + 1), dtype=np.uint64)  # the words and one all-ones word
            wx[:, : self.W] = w
            wx[:, self.W] = ~np.uint64(0)
            wb = wx.view(np.uint8)  # anchors are read byte-wise: an eighth of the memory traffic
            B = None
            if self.has_cond:  # conditions read bool rows
                B = np.empty((w.shape[0], F + 2), dtype=bool)
                B[:, :F] = unpack_rows(w, F)
                B[:, F] = True
                B[:, F + 1] = False
            rr, kk = np.nonzero(wb[:, self.col_word] & self.col_bit)
            r = np.repeat(rr, self.gsize[kk])
            a = self.grouped[_ranges(self.gstart[kk], self.gsize[kk])]
            hold = (wb[r, self.sec_word[a]] & self.sec_bit[a]) != 0  # the second anchor first
            r, a = r[hold], a[hold]
            for plo in range(0, r.size, _PAIRS):
                out.append(self._apply(w, B, r[plo : plo + _PAIRS], a[plo : plo + _PAIRS]))
        return np.concatenate(out)

    def _apply(self, w: np.ndarray, B: np.ndarray | None, r: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Successors of the applicable (row, action) pairs among `r`, `a`."""
        import numpy as np

        ok = np.ones(r.size, dtype=bool)
        for k in range(self.W):  # word by word: 1-D gathers, no reduction over a short axis
            col = w[:, k][r]
            pre = self.pre_cols[k][a]
            ok &= (col & pre) == pre
            ok &= (col & self.neg_cols[k][a]) == 0
        r, a = r[ok], a[ok]
        succ = (w[r] & self.keep[a]) | self.add[a]
        cond = np.flatnonzero(self.n_cond[a])
        if cond.size and B is not None:
            counts = self.n_cond[a[cond]]
            for clo, chi in _slices(counts, _PAIRS):
                p = cond[clo:chi]
                pair = np.repeat(p, counts[clo:chi])
                e = _ranges(self.eptr[a[p]], counts[clo:chi])
                rows = r[pair][:, None]
                fired = B[rows, self.epos[e]].all(axis=1) & ~B[rows, self.eneg[e]].any(axis=1)
                pair, e = pair[fired], e[fired]
                if not pair.size:
                    continue
                hit, first = np.unique(pair, return_index=True)
                dele = np.bitwise_or.reduceat(self.edel[e], first, axis=0)
                plus = np.bitwise_or.reduceat(self.eadd[e], first, axis=0)
                succ[hit] = (w[r[hit]] & self.keep[a[hit]] & ~dele) | self.add[a[hit]] | plus
        return succ


# ---------------------------------------------------------------- the search


@dataclass(frozen=True, slots=True)
class Reachable:
    """The states a BFS found, in order (by layer, within a layer by packed bytes): as ints
    (`rows`, bit i = feature i) when the whole search ran in plain Python, else as packed
    uint64 rows (`words`). `depth[k]` is the layer of state k."""

    n_features: int
    rows: list[int] | None
    words: Any  # np.ndarray | None
    depth: Any  # list[int] or int32 array

    def __len__(self) -> int:
        return len(self.rows) if self.rows is not None else int(self.words.shape[0])

    def packed(self) -> np.ndarray:
        """The states as uint64 `N x W` (`pack_rows` layout)."""
        return self.words if self.rows is None else ints_to_words(self.rows, words_for(self.n_features))

    def depths(self) -> np.ndarray:
        import numpy as np

        return np.asarray(self.depth, dtype=np.int32)


def search(
    task: Task,
    *,
    max_states: int,
    forecast: bool = False,
    progress: Callable[[int, int | None], None] | None = None,
) -> Reachable:
    """BFS from the initial state; past `max_states` states a `StateSpaceError`, and with
    `forecast` as soon as the layers' growth forecasts that (see `StateSpace.build`)."""
    cap = max_states
    W = words_for(task.n_features)
    plain = _Plain(task)
    init = _bits(task.init)
    rows: list[int] = [init]
    depth: list[int] = [0]
    seen: set[int] = {init}
    frontier: list[int] = [init]
    level, total, spent = 0, 1, 0
    nbytes = 8 * W
    while frontier:
        level += 1
        succ, work = plain.successors(frontier)
        spent += work
        new = sorted(succ - seen, key=lambda x: x.to_bytes(nbytes, "little"))
        if not new:
            return Reachable(task.n_features, rows, None, depth)
        total += len(new)
        _check_cap(task, cap, total, len(new), len(frontier), forecast, level)
        rows.extend(new)
        depth.extend([level] * len(new))
        seen.update(new)
        if progress is not None:
            progress(total, None)
        if (spent + work * len(new) / len(frontier)) > _PY_WORK:  # the next layer would be slow here
            return _search_vectorised(task, cap, forecast, progress, rows, depth, len(new), level, W)
        frontier = new
    return Reachable(task.n_features, rows, None, depth)  # pragma: no cover - the loop returns


def _check_cap(task: Task, cap: int, total: int, n_new: int, n_frontier: int, forecast: bool, level: int) -> None:
    if total > cap:
        raise StateSpaceError(
            f"{task.name}: more than {cap} reachable states (max_states); raise the cap or use constraint-based methods"
        )
    growth = n_new / n_frontier
    if forecast and growth > 1 and total + n_new * growth * (1 + growth) > cap:  # two more layers at this growth
        raise StateSpaceError(
            f"{task.name}: BFS forecast to pass {cap} reachable states (max_states) by depth {level + 2}; "
            "raise the cap or use constraint-based methods"
        )


def _sorted_unique(words: np.ndarray) -> np.ndarray:
    """The distinct rows of `words`, sorted by their bytes (the order of `row_keys`): a big-endian
    word compares as its bytes do, so this is a lexicographic sort on byte-swapped words,
    much faster than sorting the rows as opaque byte strings."""
    import numpy as np

    if words.shape[0] < 2:
        return words
    order = np.lexsort(words.byteswap().T[::-1])  # np.lexsort: the last key is the primary one
    rows = words[order]
    keep = np.empty(rows.shape[0], dtype=bool)
    keep[0] = True
    keep[1:] = (rows[1:] != rows[:-1]).any(axis=1)
    return rows[keep]


def _search_vectorised(
    task: Task, cap: int, forecast: bool, progress, rows: list[int], depth: list[int], n_last: int, level: int, W: int
) -> Reachable:
    """The BFS from the plain-Python layers found so far (the last `n_last` rows are the frontier) on."""
    import numpy as np

    words = ints_to_words(rows, W)
    vec = _Vectorised(task, W, unpack_rows(words, task.n_features))
    layers = [words]
    depths = [np.asarray(depth, dtype=np.int32)]
    seen = np.sort(row_keys(words))
    frontier = words[len(rows) - n_last :]
    total = len(rows)
    while frontier.shape[0]:
        level += 1
        cand = _sorted_unique(vec.successors(frontier))
        ckeys = row_keys(cand)
        pos = np.minimum(np.searchsorted(seen, ckeys), seen.size - 1)
        new = seen[pos] != ckeys
        cand, ckeys = cand[new], ckeys[new]
        if not cand.shape[0]:
            break
        total += cand.shape[0]
        _check_cap(task, cap, total, cand.shape[0], frontier.shape[0], forecast, level)
        layers.append(cand)
        depths.append(np.full(cand.shape[0], level, dtype=np.int32))
        seen = np.sort(np.concatenate([seen, ckeys]), kind="stable")  # merges the two sorted runs
        frontier = cand
        if progress is not None:
            progress(total, None)
    return Reachable(task.n_features, None, np.concatenate(layers), np.concatenate(depths))
