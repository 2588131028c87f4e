"""Invariant synthesis on domains where Fast Downward used to find mutexes fss_sat missed
(tests/data/invariants): soundness against BFS, every FD mutex pair implied by the `invariants`
groups alone (plus `static`, without the `cooc` rule), and determinism across hash seeds.

- sokoban-like: player and stones are both `thing`; `push` only balances once the parameter
  pairs never bound to one object among the ground actions (`?ppos`, `?from`, `?to`: the
  static `move-dir` never links a cell to itself or back in one direction) are inequalities.
- depot-like: crates are surfaces, so `drop ?y ?y` adds `on(y,y)` and keeps `clear(y)`; only
  the refinement of the too heavy `{on(?y,?x), clear(?x)}` by `lifting` makes it contradict
  the candidate.
- blocks-heavy: blocksworld with stack and unstack first: `{clear, holding}` is too heavy via
  `unstack ?x ?x` and must be refined, not dropped.
- ferry (untyped, static type predicates) and cart (conditional and quantified effects).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT, slow_unless
from pysat.solvers import Solver
from test_constraints import _fd_groups
from test_invariants import _violations

from fss_sat import StateSpace, load_task
from fss_sat.constraints.invariants import invariant_constraints, synthesize
from fss_sat.constraints.static import static_constraints
from fss_sat.encode import encode

DATA = Path(__file__).resolve().parent / "data" / "invariants"
DOMAINS = ["sokoban", "depot", "blocks_heavy", "ferry", "cart"]
PROBLEMS = [(d, p.stem.split("_")[-1]) for d in DOMAINS for p in sorted(DATA.glob(f"{d}_p*.pddl"))]


def paths(domain: str, problem: str) -> tuple[str, str]:
    return str(DATA / f"{domain}_domain.pddl"), str(DATA / f"{domain}_{problem}.pddl")


def test_every_domain_has_problems():
    assert {d for d, _ in PROBLEMS} == set(DOMAINS) and len(PROBLEMS) >= 10


@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_every_reachable_state_satisfies_every_group(domain, problem):
    t = load_task(*paths(domain, problem))
    groups = invariant_constraints(t)
    assert groups, f"no invariant groups for {domain}/{problem}"
    bits = StateSpace.build(t, max_states=100_000).bit_matrix()
    assert len(bits) > 1
    assert _violations(t, bits, groups) == []


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", slow_unless(PROBLEMS, [("sokoban", "p01"), ("cart", "p01")]))
def test_fast_downward_mutex_pairs_are_implied_by_invariants_alone(domain, problem, tmp_path):
    """Every pair FD declares mutex is unsatisfiable under the static and invariant
    constraints only (the BFS co-occurrence rule would cover anything on small problems)."""
    t = load_task(*paths(domain, problem))
    groups = _fd_groups(*paths(domain, problem), tmp_path)
    pairs = sorted({(a, b) for g in groups for i, a in enumerate(g) for b in g[i + 1 :] if a in t.index and b in t.index})
    assert pairs, "Fast Downward reported no mutex pairs"
    enc = encode(t, (*static_constraints(t), *invariant_constraints(t)))
    with Solver(name="m22", bootstrap_with=[list(c) for c in enc.clauses]) as s:
        missed = [(a, b) for a, b in pairs if s.solve(assumptions=[enc.var(a), enc.var(b)])]
    assert missed == [], f"{len(missed)} of {len(pairs)} Fast Downward mutex pairs missed: {missed[:5]}"


EXPECTED = {
    "sokoban": {"{at(?x,?y)}", "{at(?y,?x), clear(?x)}"},
    "depot": {
        "{lifting(?x,?y), available(?x)}",
        "{at(?x,?y), in(?x,?z), lifting(?w,?x)}",
        "{on(?x,?y), in(?x,?z), lifting(?w,?x)}",
        "{on(?y,?x), in(?x,?z), lifting(?w,?x), clear(?x)}",
    },
    "blocks_heavy": {
        "{on(?x,?y), ontable(?x), holding(?x)}",
        "{on(?y,?x), clear(?x), holding(?x)}",
        "{handempty(), holding(?x)}",
    },
    "ferry": {"{at-ferry(?x)}", "{at(?x,?y), on(?x)}", "{empty-ferry(), on(?x)}"},
    "cart": {"{cart-at(?x)}", "{at(?x,?y), in(?x)}"},
}


@pytest.mark.parametrize("domain", DOMAINS)
def test_lifted_invariants(domain):
    t = load_task(*paths(domain, "p01"))
    assert {str(i) for i in synthesize(t)} == EXPECTED[domain]


SCRIPT = """
import sys
from fss_sat import load_task
from fss_sat.constraints.invariants import invariant_constraints, synthesize
for d, p in zip(sys.argv[1::2], sys.argv[2::2]):
    t = load_task(d, p)
    print([str(i) for i in synthesize(t)])
    print([(c.kind, c.source, c.atoms) for c in invariant_constraints(t)])
"""


def test_deterministic_across_hash_seeds():
    """Same invariants and groups, in the same order, whatever the string hash seed."""
    args = [x for d in DOMAINS for x in paths(d, "p01")]
    outs = []
    for seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        done = subprocess.run([sys.executable, "-c", SCRIPT, *args], capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)
        assert done.returncode == 0, done.stderr[-2000:]
        outs.append(done.stdout)
    assert outs[0] == outs[1] and outs[0].count("\n") == 2 * len(DOMAINS)
