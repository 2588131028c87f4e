"""Hands: a left-out group of pair features held by the assignment with one more row and column.

`MatchingRoute` (`fss_sat.samplers.matching`) keeps the exactly-one and at-most-one groups in
which each feature sits at most twice; a feature in two kept groups is the *pair* cell between
them. Blocksworld's `holding(x)` sits in three groups: what x stands on, what stands on x, and
the hand. So the hand's exactly-one group was left out of the relaxation, and it broke most
roots.

A left-out group whose members are all pair features (their rows distinct, their columns
distinct), with at most one free feature, is a *hand* (`hand_groups`). It gets one more row and
one more column (`with_hands`). A member at (i, j) leaves its cell for (i, hand column) and
(hand row, j), each at half its weight, and the free member sits where the hand row meets the
hand column. Every valid state is an assignment of the same score, so the relaxation still
bounds the MAP, and the bound is the assignment's value.

When a hand's halves name different members, up to `HAND_ROUNDS` more assignments move weight
from the lone halves to their partners (`hand_step`). Every split gives a bound. Two
disagreeing halves set both members, which breaks the hand's group (still a check), so such a
state is never accepted.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

#: extra assignments per node while a hand's two halves name different members, and the share
#: of a member's weight a lone half gives up each time (`hand_step`)
HAND_ROUNDS = 2
HAND_STEP = 0.5

#: (pair members as (feature, row, column), the free member or None, exactly-one)
Hand = tuple[list[tuple[int, int, int]], "int | None", bool]


def hand_groups(groups: Sequence[Any], place: dict[int, tuple], fixed_true: set[int], max_hands: int) -> list[Hand]:
    """The left-out `groups` (`_Check`s of kind eo/amo) that become hands, in their order: every
    member a pair feature (rows distinct, columns distinct) but at most one free feature, no
    member in an earlier hand, none fixed true; at most `max_hands` (the assignment grows as
    n^3)."""
    hands: list[Hand] = []
    used: set[int] = set()
    for c in groups:
        pairs, free = [], []
        for f in c.members:
            p = place[f]
            if p[0] == "pair":
                pairs.append((f, p[1], p[2]))
            elif p[0] == "free":
                free.append(f)
            else:
                break
        else:
            if len(hands) >= max_hands:
                break
            members = set(c.members)
            if (len(free) <= 1 and pairs and members.isdisjoint(used) and members.isdisjoint(fixed_true)
                    and len({i for _, i, _ in pairs}) == len(pairs) == len({j for _, _, j in pairs})):
                hands.append((pairs, free[0] if free else None, c.kind == "eo"))
                used |= members
    return hands


def with_hands(src: np.ndarray, amo: list[int], hands: list[Hand], F: int) -> tuple[np.ndarray, list[int], set[int]]:
    """(cost sources with a row and a column per hand, at-most-one cells, the free members now
    in a hand). Sources: a feature f, `F` for -inf, `F + 1` for 0, `F + 2 + m` for member m's
    row-side half and `2F + 2 + m` for its column-side half. The hand row meets the hand column
    at the free member's weight (at 0 for an at-most-one hand without one, -inf for an
    exactly-one hand without one)."""
    n, H = src.shape[0], len(hands)
    out = np.full((n + H, n + H), F, dtype=np.int64)
    out[:n, :n] = src
    amo_cells = [(c // n) * (n + H) + c % n for c in amo]
    in_hands: set[int] = set()
    for h, (pairs, free, exact) in enumerate(hands):
        r = c = n + h
        for f, i, j in pairs:
            out[i, j] = F
            out[i, c] = F + 2 + f
            out[r, j] = 2 * F + 2 + f
        if free is not None:
            out[r, c] = free
            in_hands.add(free)
            if not exact:
                amo_cells.append(r * (n + H) + c)
        else:
            out[r, c] = F if exact else F + 1
    return out, amo_cells, in_hands


def hand_step(sources: np.ndarray, F: int, w: np.ndarray, lam: np.ndarray) -> bool:
    """Move the split of every hand whose halves disagree; False when none does. `sources`: the
    chosen cells' sources. A member whose row-side half is chosen without its column-side half
    moves `HAND_STEP * |w|` from the former to the latter (`lam` down), and the other way round."""
    halves = (sources[sources >= F + 2] - F - 2).tolist()  # row sides 0..F-1, column sides F..2F-1
    row_side = {h for h in halves if h < F}
    col_side = {h - F for h in halves if h >= F}
    if row_side == col_side:
        return False
    for p in row_side - col_side:
        lam[p] -= HAND_STEP * abs(w[p])
    for q in col_side - row_side:
        lam[q] += HAND_STEP * abs(w[q])
    return True
