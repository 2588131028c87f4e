"""The constraint compiler against independent oracles: BFS (soundness), model counts
(completeness), Fast Downward's mutex groups, and golden encodings."""

from __future__ import annotations

import re

import pytest
from conftest import DATA, loop_problems, problem_paths, run_cli, shipped_problems, space, task
from pysat.solvers import Solver

from fss_sat import load_task
from fss_sat.constraints.base import ConstraintConfig
from fss_sat.constraints.cooccurrence import cooccurrence_constraints
from fss_sat.constraints.cycles import cycle_constraints
from fss_sat.constraints.derive import derive_constraints
from fss_sat.constraints.invariants import invariant_constraints
from fss_sat.constraints.static import static_constraints
from fss_sat.encode import compile_task, encode, simple_cycles
from fss_sat.errors import InputError
from fss_sat.models import enumerate_count
from fss_sat.shipped import encodings_root

ENUMERABLE = [
    (d, p) for d, p in shipped_problems() if (d, p) not in {("blocksworld", "p08"), ("tables", "p05")}
]


@pytest.mark.parametrize("domain,problem", loop_problems(ENUMERABLE))
def test_every_reachable_state_satisfies_the_hard_clauses(domain, problem):
    t = task(domain, problem)
    enc = compile_task(t)
    M = space(domain, problem).bit_matrix()
    with Solver(name="m22", bootstrap_with=[list(c) for c in enc.clauses]) as s:
        for row in M:
            assert s.solve(assumptions=[i + 1 if v else -(i + 1) for i, v in enumerate(row.tolist())])
    # and every constraint holds semantically
    for c in enc.constraints:
        for row in M[:: max(1, len(M) // 500)]:
            assert c.holds(set(t.atoms_from_bits(row))), (c.rule, c.source)


def _count(t, constraints, cfg=None):
    return enumerate_count(encode(t, constraints, cfg), cap=100_000)[0]


@pytest.mark.parametrize(
    "domain,problem,expected",
    [
        ("blocksworld", "p03", 22), ("blocksworld", "p04", 125), ("blocksworld", "p05", 866),
        ("tables", "p01", 54), ("gripper", "p01", 28), ("hanoi", "p03", 27), ("hanoi", "p04", 81),
        ("containers", "p03", 13), ("containers", "p04", 73), ("realrobot", "p01", 54),
    ],
)
def test_all_sound_rules_are_complete(domain, problem, expected):
    t = task(domain, problem)
    assert len(space(domain, problem)) == expected
    assert enumerate_count(compile_task(t), cap=100_000) == (expected, False)


@pytest.mark.slow
def test_blocksworld4_model_counts_per_rule_set():
    """The issue's reference counts: groups 180, + pairwise 147, + 3- and 4-cycle bans 125."""
    t = task("blocksworld", "p04")
    static = static_constraints(t)
    groups = invariant_constraints(t)
    cooc = cooccurrence_constraints(t, space("blocksworld", "p04").bit_matrix())
    cycles = cycle_constraints(t, (*static, *groups))
    assert [c.rule for c in cycles] == ["acyclic(on)", "acyclic(on)"]
    loops = tuple(c for c in cycles if c.kind == "fixed_false")  # on(x,x): the length-1 cycles
    assert loops[0].atoms == ("on(a,a)", "on(b,b)", "on(c,c)", "on(d,d)")
    explicit = lambda k: ConstraintConfig(cycle_encoding="explicit", max_cycle_length=k)  # noqa: E731
    assert _count(t, (*static, *groups)) == 345
    assert _count(t, (*static, *groups, *loops)) == 180
    assert _count(t, (*static, *groups, *loops, *cooc)) == 147
    assert _count(t, (*static, *groups, *cycles), explicit(2)) == 147
    assert _count(t, (*static, *groups, *cycles), explicit(3)) == 131
    assert _count(t, (*static, *groups, *cooc, *cycles), explicit(4)) == 125
    assert _count(t, (*static, *groups, *cycles)) == 125  # closure: every length
    assert _count(t, (*static, *cooc)) == 67392  # pairwise only: far from complete


def test_acyclic_relations_agree_with_bfs():
    """Every relation declared acyclic has no cycle in any reachable state; the graph domain,
    whose edges can close a cycle, gets no acyclicity claim."""
    from fss_sat.constraints.base import find_cycle

    for domain, problem in [("blocksworld", "p05"), ("hanoi", "p04"), ("containers", "p05"), ("tables", "p02")]:
        t = task(domain, problem)
        cons = derive_constraints(t, rules="static,invariants,cycles")
        for c in (c for c in cons if c.kind == "acyclic"):
            for row in space(domain, problem).bit_matrix():
                true = set(t.atoms_from_bits(row))
                assert find_cycle([a for a in c.atoms if a in true]) is None
    declared = {c.rule for d, p in [("blocksworld", "p03"), ("hanoi", "p03"), ("containers", "p03")]
                for c in derive_constraints(task(d, p), rules="cycles") if c.kind == "acyclic"}
    assert declared == {"acyclic(on)", "acyclic(in)"}
    g = load_task(DATA / "graph_domain.pddl", DATA / "graph_problem.pddl")
    assert not [c for c in derive_constraints(g) if c.kind == "acyclic"]
    from fss_sat import StateSpace

    rows = StateSpace.build(g).bit_matrix()
    assert any(find_cycle([a for a in g.atoms_from_bits(r) if a.startswith("edge")]) for r in rows)


def test_explicit_cycles_count_matches_formula():
    nodes = tuple("abcde")
    cycles = list(simple_cycles(nodes, 5))
    # n! / ((n - k)! k) directed simple cycles of length k
    from math import factorial

    assert len(cycles) == sum(factorial(5) // factorial(5 - k) // k for k in range(2, 6))
    assert len({frozenset(zip(c, c[1:] + c[:1])) for c in cycles}) == len(cycles)


def test_encoding_twice_is_byte_identical():
    t1 = load_task(*problem_paths("blocksworld", "p05"))
    t2 = load_task(*problem_paths("blocksworld", "p05"))
    assert compile_task(t1).to_wcnf_text() == compile_task(t2).to_wcnf_text()


def test_wcnf_text_has_var_and_rule_comments():
    text = compile_task(task("blocksworld", "p03"), config=ConstraintConfig(cycle_encoding="explicit", max_cycle_length=3)).to_wcnf_text()
    assert "c var 2 on(a,b)" in text
    assert "c rule acyclic(on): cycle a>b>c" in text
    assert re.search(r"^c rule invariant: \{.*\}", text, re.M)
    assert all(line.startswith(("c ", "h ")) for line in text.splitlines())


@pytest.mark.parametrize("domain,problem", loop_problems(shipped_problems()))
def test_checked_in_encodings_are_current(domain, problem):
    path = encodings_root() / domain / f"{problem}.wcnf"  # the shipped encodings (the checkout's when editable)
    assert path.is_file(), f"{path} missing: run fss-sat compile --all"
    assert path.read_text() == compile_task(task(domain, problem)).to_wcnf_text(), (
        f"{path} is stale: run fss-sat compile --all"
    )


from fd_oracle import _fd_groups  # noqa: E402  (FD translate -> mutex groups, shared with test_ipc_collection)

FD_PROBLEMS = [
    ("blocksworld", "p03"), ("blocksworld", "p04"), ("blocksworld", "p05"), ("tables", "p01"),
    ("tables", "p03"), ("gripper", "p01"), ("gripper", "p02"), ("hanoi", "p03"), ("containers", "p03"),
    ("realrobot", "p01"),
]


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", loop_problems(FD_PROBLEMS))
def test_fast_downward_mutex_pairs_are_unsatisfiable_under_ours(domain, problem, tmp_path):
    t = task(domain, problem)
    enc = compile_task(t)
    groups = _fd_groups(*problem_paths(domain, problem), tmp_path)
    assert groups, "Fast Downward reported no groups"
    with Solver(name="m22", bootstrap_with=[list(c) for c in enc.clauses]) as s:
        for g in groups:
            atoms = [a for a in g if a in t.index]
            for i, a in enumerate(atoms):
                for b in atoms[i + 1 :]:
                    assert not s.solve(assumptions=[enc.var(a), enc.var(b)]), f"{a} and {b} are jointly satisfiable"


def test_compile_cli_writes_file_and_summary(tmp_path):
    out = tmp_path / "p03.wcnf"
    r = run_cli("compile", *problem_paths("blocksworld", "p03"), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert out.read_text() == compile_task(task("blocksworld", "p03")).to_wcnf_text()
    assert "invariant" in r.stdout and "clauses" in r.stdout
    r = run_cli("compile", *problem_paths("blocksworld", "p03"), "--rules", "static,bogus", "-o", str(out))
    assert r.returncode == 2 and r.stderr.startswith("error: unknown rule 'bogus'")


def test_compile_with_observed_cooc_states(tmp_path):
    from fss_sat.io import write_states

    t = task("tables", "p01")
    obs = space("tables", "p01").bit_matrix()[:10]
    path = tmp_path / "obs.csv"
    write_states(t, obs, path)
    r = run_cli("compile", *problem_paths("tables", "p01"), "--rules", "cooc", "--cooc-states", str(path), "-o", str(tmp_path / "x.wcnf"))
    assert r.returncode == 0, r.stderr
    assert "observed states" in (tmp_path / "x.wcnf").read_text()


def test_unknown_rule_raises():
    with pytest.raises(InputError, match="unknown rule 'nope'"):
        derive_constraints(task("tables", "p01"), rules="nope")


def test_strongly_connected_components_against_mutual_reachability():
    import random

    from fss_sat.constraints.cycles import strongly_connected

    rng = random.Random(0)
    for _ in range(300):
        nodes = [f"n{i}" for i in range(rng.randint(1, 8))]
        edges = {(u, v) for u in nodes for v in nodes if u != v and rng.random() < 0.25}
        reach = {u: {u} for u in nodes}
        changed = True
        while changed:  # transitive closure by rounds
            changed = False
            for u, v in edges:
                if reach[v] - reach[u]:
                    reach[u] |= reach[v]
                    changed = True
        expected, seen = [], set()
        for u in nodes:
            if u not in seen:
                comp = tuple(v for v in nodes if v in reach[u] and u in reach[v])
                seen |= set(comp)
                if len(comp) >= 2:
                    expected.append(comp)
        assert strongly_connected(nodes, edges) == expected


def test_cycle_bans_skip_edges_no_cycle_can_use():
    """An untyped key/place relation is acyclic but bipartite in its possible edges: no ban."""
    from fss_sat import load_task
    from fss_sat.constraints.derive import derive_constraints

    domain = """(define (domain kp) (:requirements :strips)
      (:predicates (key ?k) (place ?p) (at ?k ?p) (link ?p ?q))
      (:action move :parameters (?k ?p ?q)
        :precondition (and (key ?k) (place ?p) (place ?q) (link ?p ?q) (at ?k ?p))
        :effect (and (at ?k ?q) (not (at ?k ?p)))))"""
    problem = """(define (problem kp1) (:domain kp) (:objects k1 k2 p1 p2 p3)
      (:init (key k1) (key k2) (place p1) (place p2) (place p3) (link p1 p2) (link p2 p3) (link p3 p1)
             (at k1 p1) (at k2 p2)) (:goal (and (at k1 p3))))"""
    from fss_sat.constraints.cycles import candidate_relations, prove_acyclic

    t = load_task(domain, problem)
    sound = derive_constraints(t, rules="static,invariants")
    assert [p for p, _ in candidate_relations(t)] == ["at"]  # link is static
    assert prove_acyclic(t, "at", t.objects, sound) is None  # proved acyclic ...
    cons = derive_constraints(t, rules="static,invariants,cycles")
    assert not [c for c in cons if c.kind == "acyclic"]  # ... and needs no ban: keys -> places only
    assert [c.atoms for c in cons if c.rule == "acyclic(at)"] == [tuple(f"at({o},{o})" for o in t.objects)]


def test_sequential_counter_is_pysats():
    """`cnf.at_most_one_seqcounter` writes the clauses and auxiliaries of pysat's seqcounter
    (which the encodings used before), so the golden files do not move."""
    import random

    from pysat.card import CardEnc, EncType

    from fss_sat.constraints.cnf import VarPool, at_most_one_seqcounter

    t = task("gripper", "p02")
    rng = random.Random(0)
    for n in [3, 7, 8, 20, t.n_features]:
        lits = rng.sample(range(1, t.n_features + 1), n)
        pool = VarPool(t)
        pool.aux(("x",), "x")  # auxiliaries allocated before continue after them
        ours = at_most_one_seqcounter(lits, pool)
        ref = CardEnc.atmost(lits=lits, bound=1, top_id=t.n_features + 1, encoding=EncType.seqcounter)
        assert ours == ref.clauses and pool.top == ref.nv
