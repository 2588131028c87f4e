"""Forest cuts for functional acyclic relations (`fss_sat.constraints.forest`), issue 16.

Oracles: BFS (every reachable state satisfies every cut, so the cuts are sound), brute force
over all edge sets of a small functional relation (every acyclic one satisfies the cuts), and
enumeration of the reachable states for the MAP of frames with every probability low.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SMALL, space, task

from fss_sat.constraints.base import Constraint, find_cycle
from fss_sat.constraints.derive import derive_constraints
from fss_sat.constraints.forest import forest_cuts, is_functional
from fss_sat.errors import SolverError
from fss_sat.evaluation.adversarial import family_frames
from fss_sat.problems import generated_task
from fss_sat.samplers import ExactSampler, MaxSatSampler, log_likelihood
from fss_sat.solve import make_backend

NODES = ("a", "b", "c", "d")
EDGES = tuple(f"r({u},{v})" for u in NODES for v in NODES if u != v)
ACYCLIC = Constraint("acyclic(r)", "acyclic", "test", EDGES, NODES)


def _out_groups() -> list[Constraint]:
    return [Constraint("test", "at_most_one", "test", tuple(e for e in EDGES if e.startswith(f"r({u},"))) for u in NODES]


@pytest.mark.oracle
def test_every_acyclic_functional_edge_set_satisfies_the_cuts():
    cuts = forest_cuts(ACYCLIC, _out_groups())
    assert len(cuts) == 1 + len(NODES)
    acyclic_seen = cyclic_cut = 0
    for mask in range(1 << len(EDGES)):
        true = [e for k, e in enumerate(EDGES) if mask >> k & 1]
        if any(sum(e.startswith(f"r({u},") for e in true) > 1 for u in NODES):
            continue  # not functional: outside the groups
        ok = all(sum(a in true for a in atoms) <= bound for atoms, bound in cuts)
        if find_cycle(true) is None:
            acyclic_seen += 1
            assert ok, true
        elif not ok:
            cyclic_cut += 1
    assert acyclic_seen == 5**3  # rooted forests on 4 labelled nodes: (n + 1)^(n - 1)
    assert cyclic_cut > 0  # the cuts do exclude cyclic edge sets


def test_no_cuts_without_a_group_bounding_the_degree():
    assert not is_functional(ACYCLIC, [])
    assert forest_cuts(ACYCLIC, []) == []
    half = _out_groups()[:2]  # two nodes unbounded
    assert forest_cuts(ACYCLIC, half) == []
    inc = [Constraint("test", "exactly_one", "test", tuple(e for e in EDGES if e.endswith(f",{v})"))) for v in NODES]
    assert is_functional(ACYCLIC, inc)  # at most one in-edge per node is a forest too


@pytest.mark.parametrize("domain,problem", [p for p in SMALL if p[0] in ("blocksworld", "hanoi", "containers", "tables")])
def test_every_reachable_state_satisfies_the_cuts(domain, problem):
    t = task(domain, problem)
    cons = derive_constraints(t)
    rows = [r for c in cons if c.kind == "acyclic" for r in forest_cuts(c, cons)]
    if domain == "blocksworld":
        assert rows  # on(a,b) is functional under the invariant groups
    X = space(domain, problem).bit_matrix()
    for atoms, bound in rows:
        cols = [t.index[a] for a in atoms]
        assert int(X[:, cols].sum(axis=1).max()) <= bound, (atoms, bound)


@pytest.mark.oracle
@pytest.mark.parametrize("family", ["all-0", "all-0.1", "noisy-4"])
def test_levels_with_cuts_give_the_enumeration_optimum(family):
    t = generated_task("blocksworld", 6)
    frames = family_frames(t, family, 2, seed=3)
    best = log_likelihood(frames, ExactSampler(t).fit().predict(frames))
    for cycles in ("levels", "auto"):
        s = MaxSatSampler(t, cycles=cycles, timeout=None, portfolio=False).fit()
        X = s.predict(frames)
        assert np.all(np.abs(best - log_likelihood(frames, X)) <= 1e-6 * t.n_features), cycles
        assert all(s.satisfies(x) for x in X)


def test_at_most_rows_in_cpsat():
    b = make_backend("cpsat", [], 3)
    b.add_at_most([1, 2, 3], 1)
    res = b.solve(weights=np.array([5, 4, 3]))
    assert res.optimal and res.model.tolist() == [True, False, False]
    with pytest.raises(SolverError, match="positive"):
        b.add_at_most([1, -2], 1)
