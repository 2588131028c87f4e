"""The optional `h2` rule (h^2 mutexes) against independent oracles: BFS or random walks
(soundness), invariant groups (pairwise subsumption), a naive set-based h^2 (the fixpoint
itself), budgets, determinism, and the completeness gain measured by model counts."""

from __future__ import annotations

import itertools
from collections import deque

import numpy as np
import pytest
from conftest import SMALL, loop_problems, problem_paths, run_cli, shipped_problems, space, task

from fss_sat import load_task
from fss_sat.constraints import h2 as h2_module
from fss_sat.constraints.base import Constraint, ConstraintConfig
from fss_sat.constraints.derive import DEFAULT_RULES, derive_constraints, parse_rules
from fss_sat.constraints.h2 import h2_constraints, h2_fixpoint
from fss_sat.constraints.invariants import invariant_constraints
from fss_sat.constraints.static import static_constraints
from fss_sat.domain import GroundAction, Task
from fss_sat.domain.model import GroundEffect, PredicateSchema
from fss_sat.encode import encode
from fss_sat.errors import InputError, StateSpaceError
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.features import parse_atom
from fss_sat.models import enumerate_count

# ---------------------------------------------------------------- oracles


def naive_h2(t: Task) -> tuple[set[int], set[frozenset[int]]]:
    """Textbook h^2 over Python sets: (reached atoms, reached pairs).

    A conditional action becomes one STRIPS action per set S of effects that fire together
    (precondition and negative precondition joined with S's conditions, adds and deletes with
    S's, add over delete), so this is at least as precise as the conservative rule."""
    strips = []
    for a in t.actions:
        for k in range(len(a.cond) + 1):
            for S in itertools.combinations(a.cond, k):
                pre = set(a.pre_pos).union(*(e.pos for e in S))
                neg = set(a.pre_neg).union(*(e.neg for e in S))
                add = set(a.add).union(*(e.add for e in S))
                dele = set(a.delete).union(*(e.delete for e in S)) - add
                if not pre & neg:
                    strips.append((pre, neg, add, dele))
    atoms = set(t.init)
    pairs = {frozenset(p) for p in itertools.combinations(t.init, 2)}

    def has(x: int, y: int) -> bool:
        return x in atoms and y in atoms if x == y else frozenset((x, y)) in pairs

    changed = True
    while changed:
        changed = False
        for pre, neg, add, dele in strips:
            if not all(has(x, y) for x in pre for y in pre):
                continue
            new_atoms = add - atoms
            new_pairs = {frozenset((p, q)) for p in add for q in add if p != q}
            for q in sorted(atoms):
                if q in dele or q in neg or q in add or not all(has(q, r) for r in pre):
                    continue
                new_pairs |= {frozenset((p, q)) for p in add}
            new_pairs -= pairs
            if new_atoms or new_pairs:
                atoms |= new_atoms
                pairs |= new_pairs
                changed = True
    return atoms, pairs


def naive_mutexes(t: Task) -> tuple[set[str], set[frozenset[str]]]:
    """(unreached atoms, mutex pairs of reached atoms) of `naive_h2`, as feature names."""
    atoms, pairs = naive_h2(t)
    f = t.features
    dead = {f[i] for i in range(t.n_features) if i not in atoms}
    mutex = {frozenset((f[i], f[j])) for i, j in itertools.combinations(sorted(atoms), 2) if frozenset((i, j)) not in pairs}
    return dead, mutex


def h2_sets(cons: tuple[Constraint, ...]) -> tuple[set[str], set[frozenset[str]]]:
    dead = {c.atoms[0] for c in cons if c.kind == "fixed_false"}
    mutex = {frozenset(c.atoms) for c in cons if c.kind == "mutex"}
    assert len(dead) + len(mutex) == len(cons)
    return dead, mutex


def bfs_apply(t: Task) -> np.ndarray:
    """Every reachable state by BFS with `Task.apply` (conditional effects included)."""
    start = t.init_bits()
    seen = {start.tobytes(): start}
    todo = deque([start])
    while todo:
        s = todo.popleft()
        for a in t.applicable(s):
            n = t.apply(s, a)
            if n.tobytes() not in seen:
                seen[n.tobytes()] = n
                todo.append(n)
    return np.array(list(seen.values()), dtype=bool)


def violations(t: Task, cons: tuple[Constraint, ...], M: np.ndarray) -> list[str]:
    """Sources of the constraints some row of `M` violates (vectorised over the rows)."""
    bad = []
    for c in cons:
        cols = [t.index[a] for a in c.atoms]
        if c.kind == "fixed_false" and M[:, cols].any():
            bad.append(c.source)
        elif c.kind == "mutex" and (M[:, cols[0]] & M[:, cols[1]]).any():
            bad.append(c.source)
    return bad


def reachable_or_walk(domain: str, problem: str) -> tuple[np.ndarray, str]:
    """All BFS states (up to 200k), else 5 seeded random walks of 20,000 states each."""
    try:
        return space(domain, problem).bit_matrix(), "bfs"
    except StateSpaceError:
        t = task(domain, problem)
        walks = [random_walk(t, 20_000, random_state=seed).states for seed in range(5)]
        return np.concatenate(walks), "walk"


# ---------------------------------------------------------------- tiny tasks


def tiny_task(name: str, features: list[str], init: list[str], actions: list[dict]) -> Task:
    """A grounded task built directly: `actions` are dicts of name lists (`pre`, `neg`, `add`,
    `del`, `cond`: a list of dicts with `pos`, `neg`, `add`, `del`)."""
    ix = {f: i for i, f in enumerate(features)}
    idx = lambda names: tuple(ix[n] for n in names)  # noqa: E731
    ground = []
    for k, a in enumerate(actions):
        cond = tuple(
            GroundEffect(idx(e.get("pos", [])), idx(e.get("neg", [])), idx(e.get("add", [])), idx(e.get("del", [])))
            for e in a.get("cond", [])
        )
        add = idx(a.get("add", []))
        dele = tuple(i for i in idx(a.get("del", [])) if i not in add)
        ground.append(GroundAction(a.get("name", f"a{k}"), (), idx(a.get("pre", [])), idx(a.get("neg", [])), add, dele, cond))
    atoms = tuple(parse_atom(f) for f in features)
    preds = tuple(dict.fromkeys(a.predicate for a in atoms))
    return Task(
        domain_name=name, problem_name="p", domain_path="<toy>", problem_path="<toy>", types={"object": None},
        objects=(), object_types={}, predicates=tuple(PredicateSchema(p, (), True) for p in preds), schemas=(),
        atoms=atoms, static_atoms=frozenset(), actions=tuple(ground), init=idx(init),
    )


def chain_task() -> Task:
    """p -> q -> r by actions that consume their precondition; s needs p and r together, so
    h^1 reaches s but h^2 does not."""
    return tiny_task(
        "chain", ["p()", "q()", "r()", "s()"], ["p()"],
        [
            {"pre": ["p()"], "add": ["q()"], "del": ["p()"]},
            {"pre": ["q()"], "add": ["r()"], "del": ["q()"]},
            {"pre": ["r()"], "add": ["p()"], "del": ["r()"]},
            {"pre": ["p()", "r()"], "add": ["s()"]},
        ],
    )


DOORS_DOMAIN = """(define (domain doors)
  (:requirements :strips :typing :negative-preconditions)
  (:types door)
  (:predicates (open ?d - door) (locked ?d - door) (painted ?d - door))
  (:action unlock :parameters (?d - door) :precondition (locked ?d) :effect (not (locked ?d)))
  (:action lock :parameters (?d - door)
    :precondition (and (not (open ?d)) (not (locked ?d))) :effect (locked ?d))
  (:action open :parameters (?d - door)
    :precondition (and (not (locked ?d)) (not (open ?d))) :effect (open ?d))
  (:action close :parameters (?d - door) :precondition (open ?d) :effect (not (open ?d)))
  (:action paint :parameters (?d - door) :precondition (and (not (open ?d)) (not (painted ?d)))
    :effect (painted ?d)))
"""
DOORS_PROBLEM = """(define (problem doors-2) (:domain doors)
  (:objects d1 d2 - door)
  (:init (locked d1))
  (:goal (and (open d1) (open d2))))
"""


def toggle_task() -> Task:
    """One button flips a light: two conditional effects with mutex conditions."""
    return tiny_task(
        "toggle", ["on()", "off()"], ["off()"],
        [{"name": "push", "cond": [
            {"pos": ["on()"], "add": ["off()"], "del": ["on()"]},
            {"pos": ["off()"], "add": ["on()"], "del": ["off()"]},
        ]}],
    )


def paint_task() -> Task:
    """Painting blue replaces red only when dry (a negative condition and a conditional
    delete), and smudges when wet; a conditional delete that does not fire keeps y."""
    return tiny_task(
        "paint", ["red()", "blue()", "wet()", "smudged()", "x()", "y()", "c()"], ["red()", "y()"],
        [
            {"name": "paint", "cond": [
                {"neg": ["wet()"], "add": ["blue()"], "del": ["red()"]},
                {"pos": ["wet()"], "add": ["smudged()"]},
            ]},
            {"name": "wet", "add": ["wet()"]},
            {"name": "dry", "pre": ["wet()"], "del": ["wet()"]},
            {"name": "mark", "add": ["x()"], "cond": [{"pos": ["c()"], "del": ["y()"]}]},
            {"name": "arm", "neg": ["c()"], "add": ["c()"]},
        ],
    )


# ---------------------------------------------------------------- soundness


@pytest.mark.parametrize("domain,problem", loop_problems(shipped_problems()))
def test_every_reachable_state_satisfies_h2(domain, problem):
    t = task(domain, problem)
    M, how = reachable_or_walk(domain, problem)
    cons = h2_constraints(t)
    assert cons and all(c.rule == "h2" and c.source.startswith("h^2 mutex: ") for c in cons)
    assert violations(t, cons, M) == [], how


@pytest.mark.parametrize("domain,problem", SMALL)
def test_h2_finds_every_invariant_pair(domain, problem):
    t = task(domain, problem)
    dead, mutex = h2_sets(h2_constraints(t))
    missed = []
    for c in invariant_constraints(t):
        if c.kind in ("at_most_one", "exactly_one"):
            for a, b in itertools.combinations(c.atoms, 2):
                if frozenset((a, b)) not in mutex and a not in dead and b not in dead:
                    missed.append((a, b))
    assert missed == []


@pytest.mark.parametrize("domain,problem", [("blocksworld", "p04"), ("containers", "p04"), ("hanoi", "p03")])
def test_h2_equals_the_true_pair_mutexes_on_small_problems(domain, problem):
    """On these problems h^2 is exact for atoms and pairs: its mutexes are the BFS co-occurrence ones."""
    from fss_sat.constraints.cooccurrence import never_cooccurring_pairs

    t = task(domain, problem)
    M = space(domain, problem).bit_matrix()
    r = h2_fixpoint(t)
    assert np.array_equal(r.reachable, M.any(axis=0))
    assert np.array_equal(r.mutex_pairs(), never_cooccurring_pairs(M))


# ---------------------------------------------------------------- the fixpoint itself


@pytest.mark.parametrize(
    "make",
    [chain_task, lambda: load_task(DOORS_DOMAIN, DOORS_PROBLEM), toggle_task, paint_task,
     lambda: task("blocksworld", "p03"), lambda: task("gripper", "p01")],
    ids=["chain", "doors-negative-pre", "toggle-cond", "paint-cond", "blocksworld-p03", "gripper-p01"],
)
def test_h2_matches_naive_set_based_fixpoint(make):
    t = make()
    assert h2_sets(h2_constraints(t)) == naive_mutexes(t)


def test_chain_h2_prunes_what_h1_reaches():
    t = chain_task()
    assert static_constraints(t) == ()  # the delete relaxation reaches s
    dead, mutex = h2_sets(h2_constraints(t))
    assert dead == {"s()"}
    assert mutex == {frozenset(p) for p in itertools.combinations(["p()", "q()", "r()"], 2)}
    assert violations(t, h2_constraints(t), bfs_apply(t)) == []


def test_negative_preconditions():
    t = load_task(DOORS_DOMAIN, DOORS_PROBLEM)
    assert any(a.pre_neg for a in t.actions)
    cons = h2_constraints(t)
    dead, mutex = h2_sets(cons)
    assert {frozenset(("open(d1)", "locked(d1)")), frozenset(("open(d2)", "locked(d2)"))} <= mutex
    assert frozenset(("painted(d1)", "open(d1)")) not in mutex  # open after painting
    M = space_of(t)
    assert violations(t, cons, M) == []
    from fss_sat.constraints.cooccurrence import never_cooccurring_pairs

    assert mutex == {frozenset((t.features[i], t.features[j])) for i, j in never_cooccurring_pairs(M)}


def space_of(t: Task) -> np.ndarray:
    from fss_sat import StateSpace

    return StateSpace.build(t).bit_matrix()


def test_conditional_effects():
    toggle = toggle_task()
    assert h2_sets(h2_constraints(toggle)) == (set(), {frozenset(("on()", "off()"))})
    t = paint_task()
    cons = h2_constraints(t)
    dead, mutex = h2_sets(cons)
    M = bfs_apply(t)
    assert violations(t, cons, M) == []
    assert frozenset(("red()", "blue()")) in mutex  # the effect that adds blue deletes red
    assert frozenset(("x()", "y()")) not in mutex  # mark's conditional delete of y need not fire
    assert "smudged()" not in dead and "blue()" not in dead  # conditional adds are possible adds
    assert {"x()", "y()"} <= set(t.atoms_from_bits(M[M[:, t.index["x()"]] & M[:, t.index["y()"]]][0]))
    # exact here: the pair mutexes are those of the reachable states
    seen = [t.features[i] for i in np.flatnonzero(M.any(axis=0))]
    truth = {frozenset((a, b)) for a, b in itertools.combinations(seen, 2) if not (M[:, t.index[a]] & M[:, t.index[b]]).any()}
    assert mutex == truth


def test_small_chunks_give_the_same_fixpoint(monkeypatch):
    """One row per chunk (in-place sweeps) and the coarse pairing of conditional rows."""
    big = {n: h2_constraints(t) for n, t in [("bw", task("blocksworld", "p04")), ("hanoi", task("hanoi", "p03"))]}
    coarse_before = h2_constraints(paint_task())
    monkeypatch.setattr(h2_module, "CHUNK_CELLS", 1)
    assert h2_constraints(task("blocksworld", "p04")) == big["bw"]
    assert h2_constraints(task("hanoi", "p03")) == big["hanoi"]
    t = paint_task()
    coarse = h2_constraints(t)
    assert violations(t, coarse, bfs_apply(t)) == []
    assert set(coarse) <= set(coarse_before)


# ---------------------------------------------------------------- rules, budgets, determinism


def test_h2_is_optional_and_selectable():
    assert parse_rules(None) == DEFAULT_RULES == ("static", "invariants", "cooc", "cycles")
    assert parse_rules("static,invariants,h2,cycles") == ("static", "invariants", "h2", "cycles")
    for t in (task("blocksworld", "p03"), task("hanoi", "p03")):
        assert not any(c.rule == "h2" for c in derive_constraints(t))
        cons = derive_constraints(t, rules="cycles,h2,static,invariants")
        rules = list(dict.fromkeys("acyclic" if c.rule.startswith("acyclic") else c.rule for c in cons))
        assert "h2" in rules and rules == [r for r in ("static", "invariant", "h2", "acyclic") if r in rules]


def test_compile_cli_with_h2(tmp_path):
    out = tmp_path / "x.wcnf"
    r = run_cli("compile", *problem_paths("blocksworld", "p03"), "--rules", "static,invariants,h2,cycles", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "c rule h2: h^2 mutex: on(a,a) is unreachable in the h^2 relaxation" in out.read_text()


@pytest.mark.parametrize(
    "cfg,field",
    [
        (ConstraintConfig(h2_max_pairs=100), "h2_max_pairs"),
        (ConstraintConfig(h2_max_action_atoms=100), "h2_max_action_atoms"),
        (ConstraintConfig(h2_max_seconds=1e-9), "h2_max_seconds"),
    ],
)
def test_budgets_raise_one_line(cfg, field):
    t = task("blocksworld", "p05")
    with pytest.raises(InputError, match=f"raise ConstraintConfig.{field}") as info:
        h2_constraints(t, cfg)
    assert "\n" not in str(info.value) and t.name in str(info.value)
    with pytest.raises(InputError, match=field):  # through the rule list too
        derive_constraints(t, rules="static,invariants,h2", config=cfg)


def test_budget_error_in_cli_is_one_line(monkeypatch, capsys):
    import functools

    from fss_sat.cli import cmd_compile, main

    monkeypatch.setattr(cmd_compile, "ConstraintConfig", functools.partial(ConstraintConfig, h2_max_pairs=10))
    assert main(["compile", *problem_paths("blocksworld", "p03"), "--rules", "static,invariants,h2,cycles", "-o", "-"]) == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1 and "raise ConstraintConfig.h2_max_pairs" in errors[0]


def test_deterministic():
    t = task("tables", "p03")
    first = h2_constraints(t)
    assert h2_constraints(t) == first
    assert h2_constraints(load_task(*problem_paths("tables", "p03"))) == first
    names = [c.atoms for c in first if c.kind == "mutex"]
    assert names == sorted(names, key=lambda ab: (t.index[ab[0]], t.index[ab[1]]))


def test_progress_reports_growing_counts():
    seen: list[tuple[int, int | None]] = []
    r = h2_fixpoint(task("hanoi", "p03"), progress=lambda d, tot: seen.append((d, tot)))
    assert len(seen) == r.passes and all(tot is None for _, tot in seen)
    counts = [d for d, _ in seen]
    assert counts == sorted(counts) and counts[-1] == counts[-2]
    F = r.pairs.shape[0]
    assert counts[-1] == (int(r.pairs.sum()) + int(np.trace(r.pairs))) // 2 <= F * (F + 1) // 2


# ---------------------------------------------------------------- completeness gain


GAIN = [
    ("blocksworld", "p03"), ("blocksworld", "p04"), ("blocksworld", "p05"),
    ("containers", "p04"), ("containers", "p05"), ("tables", "p02"),
]


def test_completeness_gain(capsys):
    """Models of static + invariants, with and without h2, against the reachable states."""
    rows = []
    for d, p in GAIN:
        t = task(d, p)
        base = (*static_constraints(t), *invariant_constraints(t))
        n = len(space(d, p))
        without = enumerate_count(encode(t, base), cap=100_000)[0]
        with_h2 = enumerate_count(encode(t, (*base, *h2_constraints(t))), cap=100_000)[0]
        assert n <= with_h2 <= without
        rows.append((d, p, n, without, with_h2))
    with capsys.disabled():
        print("\nproblem          reachable  static+inv  +h2  gap closed")
        for d, p, n, w, h in rows:
            closed = 1.0 if w == n else (w - h) / (w - n)
            print(f"{d} {p:<6} {n:>9} {w:>11} {h:>5}  {closed:.0%}")
    counts = {(d, p): (n, w, h) for d, p, n, w, h in rows}
    assert counts[("blocksworld", "p04")] == (125, 345, 147)  # h2 = every true pair mutex (README: cooc 147)
    assert counts[("tables", "p02")][2] == counts[("tables", "p02")][0]  # already complete, and stays so
