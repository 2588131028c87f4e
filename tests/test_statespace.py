"""Reachable-state counts against known closed forms, and state/index conversions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import space, task

from fss_sat import StateSpace
from fss_sat.errors import StateSpaceError


def a000262(n: int) -> int:
    """Sets of lists: number of ways to arrange n labelled blocks into ordered towers."""
    return 1 if n == 0 else sum(math.factorial(n) // math.factorial(k) * math.comb(n - 1, k - 1) for k in range(1, n + 1))


def blocksworld_count(n: int) -> int:
    return a000262(n) + n * a000262(n - 1)


@pytest.mark.parametrize("n,expected", [(3, 22), (4, 125), (5, 866), (6, 7057), (7, 65990)])
def test_blocksworld_counts_match_a000262(n, expected):
    assert blocksworld_count(n) == expected
    assert len(space("blocksworld", f"p0{n}")) == expected


@pytest.mark.parametrize("problem,items,tables", [("p01", 3, 3), ("p02", 4, 3), ("p03", 5, 4), ("p04", 6, 5)])
def test_tables_counts(problem, items, tables):
    assert len(space("tables", problem)) == tables**items + items * tables ** (items - 1)


def test_known_small_counts():
    assert len(space("tables", "p01")) == 54
    assert len(space("tables", "p03")) == 2304
    assert len(space("realrobot", "p02")) == 4**4 + 4 * 4**3
    assert [len(space("hanoi", p)) for p in ("p03", "p04", "p05")] == [27, 81, 243]
    assert [len(space("containers", p)) for p in ("p03", "p04", "p05")] == [a000262(n) for n in (3, 4, 5)]
    # gripper: robby in one of 2 rooms; each ball in a room or a hand, each hand holds one ball
    for problem, n in (("p01", 2), ("p02", 4)):
        expected = 2 * (2**n + 2 * n * 2 ** (n - 1) + n * (n - 1) * 2 ** (n - 2))
        assert len(space("gripper", problem)) == expected


def test_index_bits_atoms_roundtrip():
    s = space("blocksworld", "p04")
    M = s.bit_matrix()
    assert M.shape == (125, task("blocksworld", "p04").n_features)
    idx = s.indices_of(M)
    assert np.array_equal(idx, np.arange(125))
    for i in (0, 17, 124):
        atoms = s.atoms(i)
        assert s.index_of(atoms) == i
        assert np.array_equal(s.bits(i), M[i])
    bad = M[3].copy()
    bad[0] = True  # on(a,a)
    assert s.index_of(bad) == -1 and not s.contains(bad)
    assert s.contains(M[5])


def test_initial_state_is_first_and_depths_increase():
    t = task("tables", "p02")
    s = space("tables", "p02")
    assert np.array_equal(s.bits(0), t.init_bits())
    assert s.depth[0] == 0 and np.all(np.diff(s.depth) >= 0)


def test_states_are_closed_under_actions_and_successors_are_exact():
    t = task("gripper", "p01")
    s = space("gripper", "p01")
    indptr, target, action = s.successors()
    M = s.bit_matrix()
    for i in range(len(s)):
        expected = [(k, s.index_of(t.apply(M[i], a))) for k, a in enumerate(t.actions) if a in t.applicable(M[i])]
        got = list(zip(action[indptr[i] : indptr[i + 1]].tolist(), target[indptr[i] : indptr[i + 1]].tolist()))
        assert got == expected


def test_cap_raises_clear_error():
    with pytest.raises(StateSpaceError, match=r"more than 100 reachable states \(max_states\)"):
        StateSpace.build(task("blocksworld", "p05"), max_states=100)


def test_enumeration_is_deterministic():
    a = StateSpace.build(task("tables", "p02"))
    b = StateSpace.build(task("tables", "p02"))
    assert a.words.tobytes() == b.words.tobytes()


def test_forecast_stops_before_the_layer_that_passes_the_cap_and_never_otherwise():
    from fss_sat import load_task
    from fss_sat.problems.blocksworld import blocksworld_domain, blocksworld_problem

    t = load_task(blocksworld_domain(), blocksworld_problem(9))
    full, forecast = [], []
    with pytest.raises(StateSpaceError, match="more than 20000 reachable states"):
        StateSpace.build(t, max_states=20_000, progress=lambda n, _: full.append(n))
    with pytest.raises(StateSpaceError, match="forecast to pass 20000 reachable states"):
        StateSpace.build(t, max_states=20_000, forecast=True, progress=lambda n, _: forecast.append(n))
    assert forecast == full[: len(forecast)] and len(forecast) < len(full) + 1
    # the forecast may cut a BFS that would just have fitted (layers shrinking in time) ...
    a = StateSpace.build(task("blocksworld", "p05"))
    with pytest.raises(StateSpaceError, match="forecast"):
        StateSpace.build(task("blocksworld", "p05"), max_states=len(a), forecast=True)
    # ... but at the cooc rule's default cap it cuts none of the shipped problems' BFS
    from conftest import shipped_problems

    from fss_sat.constraints.base import ConstraintConfig

    cap = ConstraintConfig().cooc_max_states
    for d, p in shipped_problems():
        try:
            a = StateSpace.build(task(d, p), max_states=cap)
        except StateSpaceError:
            continue
        b = StateSpace.build(task(d, p), max_states=cap, forecast=True)
        assert np.array_equal(a.words, b.words), (d, p)


def _adl_task(name: str):
    from conftest import DATA

    from fss_sat import load_task

    return load_task(DATA / "adl" / f"{name}.pddl", DATA / "adl" / f"{name}_p1.pddl")


ENGINE_CASES = [("tables", "p03"), ("gripper", "p02"), ("hanoi", "p04"), ("blocksworld", "p05"), ("containers", "p05")]
ADL_CASES = ["briefcase", "cleaning", "elevator", "marking", "switches", "derived"]  # conditional effects, axioms


@pytest.mark.parametrize("case", ENGINE_CASES + ADL_CASES, ids=str)
def test_plain_vectorised_and_mixed_searches_agree(case, monkeypatch):
    """The plain-Python BFS, the numpy one and a switch between them after the first layers
    give the same states, order and depths (layers are sorted by bytes either way)."""
    import fss_sat.bfs as ss

    t = task(*case) if isinstance(case, tuple) else _adl_task(case)
    runs = {}
    for name, work in (("plain", 10**12), ("vectorised", 0), ("mixed", 40)):
        monkeypatch.setattr(ss, "_PY_WORK", work)
        found = ss.search(t, max_states=100_000)
        assert (found.rows is not None) == (name == "plain") or name == "mixed"
        runs[name] = (found.packed().tobytes(), found.depths().tobytes())
    assert runs["plain"] == runs["vectorised"] == runs["mixed"]
    sp = StateSpace.build(t, max_states=100_000)
    assert (sp.words.tobytes(), sp.depth.tobytes()) == runs["plain"]
    for i in range(len(sp)):  # and they are the reachable states: closed under the actions
        bits = sp.bits(i)
        assert all(sp.index_of(t.apply(bits, a)) >= 0 for a in t.applicable(bits))


def test_bit_cooccurrence_matches_the_matrix_form():
    from fss_sat.constraints.cooccurrence import (
        bit_cooccurrence_constraints,
        cooccurrence_constraints,
        never_cooccurring_bit_pairs,
        never_cooccurring_pairs,
    )

    rng = np.random.default_rng(0)
    for n_states, n_features, p in [(1, 5, 0.5), (40, 70, 0.1), (200, 9, 0.4), (3, 130, 0.02)]:
        M = rng.random((n_states, n_features)) < p
        rows = [sum(1 << int(j) for j in np.flatnonzero(r)) for r in M]
        assert never_cooccurring_bit_pairs(rows, n_features) == [tuple(x) for x in never_cooccurring_pairs(M).tolist()]
    t = task("tables", "p02")
    M = space("tables", "p02").bit_matrix()
    rows = [sum(1 << int(j) for j in np.flatnonzero(r)) for r in M]
    assert bit_cooccurrence_constraints(t, rows) == cooccurrence_constraints(t, M)
