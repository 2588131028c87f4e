"""Monotonicity invariants against independent oracles: BFS over reachable states (soundness),
known mutex groups of the shipped domains, and Fast Downward's translator (completeness)."""

from __future__ import annotations

import itertools
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import loop_problems, problem_paths, shipped_problems, space, task

from fss_sat import StateSpace, load_task
from fss_sat.constraints.base import Constraint
from fss_sat.constraints.invariants import (
    COUNTED,
    Invariant,
    InvariantPart,
    ground_groups,
    invariant_constraints,
    synthesize,
)
from fss_sat.problems import blocksworld_problem

# shipped problems with more than ~100k reachable states: no BFS oracle
LARGE = {("blocksworld", "p08"), ("tables", "p05")}
BFS_PROBLEMS = [p for p in shipped_problems() if p not in LARGE]


def _violations(t, states: np.ndarray, groups: tuple[Constraint, ...]) -> list[str]:
    """Groups some state breaks, vectorised over the `S x F` bit matrix."""
    bad = []
    for c in groups:
        counts = states[:, [t.index[a] for a in c.atoms]].sum(axis=1)
        ok = counts == 1 if c.kind == "exactly_one" else counts <= 1
        if not ok.all():
            bad.append(f"{c.kind} {c.source}: {c.atoms}")
    return bad


def _atom_sets(groups: tuple[Constraint, ...]) -> dict[frozenset[str], str]:
    return {frozenset(c.atoms): c.kind for c in groups}


def _load(tmp: Path, domain: str, problem: str):
    (tmp / "domain.pddl").write_text(domain)
    (tmp / "problem.pddl").write_text(problem)
    return load_task(tmp / "domain.pddl", tmp / "problem.pddl")


# ---------------------------------------------------------------- soundness (BFS oracle)


@pytest.mark.parametrize("domain,problem", BFS_PROBLEMS)
def test_every_reachable_state_satisfies_every_group(domain, problem):
    t = task(domain, problem)
    groups = invariant_constraints(t)
    assert groups, f"no invariant groups for {domain}/{problem}"
    bits = space(domain, problem).bit_matrix()
    assert len(bits) <= 100_000
    assert _violations(t, bits, groups) == []
    # the scalar API agrees on a sample of states
    for row in bits[:: max(1, len(bits) // 50)]:
        true = {t.features[i] for i in np.flatnonzero(row)}
        assert all(c.holds(true) for c in groups)


@pytest.mark.parametrize("domain,problem", sorted(LARGE))
def test_large_problems_ground_and_hold_initially(domain, problem):
    t = task(domain, problem)
    groups = invariant_constraints(t)
    init = {t.features[i] for i in t.init}
    assert groups and all(c.holds(init) for c in groups)


def test_groups_are_well_formed_and_deterministic():
    for domain, problem in shipped_problems():
        t = task(domain, problem)
        groups = invariant_constraints(t)
        assert groups == invariant_constraints(load_task(*problem_paths(domain, problem)))
        assert len({frozenset(c.atoms) for c in groups}) == len(groups)
        for c in groups:
            assert c.rule == "invariant" and c.kind in ("at_most_one", "exactly_one")
            assert len(c.atoms) >= 2
            idx = [t.index[a] for a in c.atoms]
            assert idx == sorted(idx) and len(set(idx)) == len(idx)


# ---------------------------------------------------------------- expected groups


def test_blocksworld_lifted_invariants_and_groups():
    t = task("blocksworld", "p03")
    blocks = t.objects_of(("block",))
    assert len(blocks) == 3
    invs = {str(i) for i in synthesize(t)}
    assert invs == {
        "{on(?x,?y), ontable(?x), holding(?x)}",
        "{on(?y,?x), clear(?x), holding(?x)}",
        "{handempty(), holding(?x)}",
    }
    groups = invariant_constraints(t)
    sets = _atom_sets(groups)
    for x in blocks:
        below = frozenset([*(f"on({x},{y})" for y in blocks), f"ontable({x})", f"holding({x})"])
        above = frozenset([*(f"on({y},{x})" for y in blocks), f"clear({x})", f"holding({x})"])
        assert sets[below] == "exactly_one"
        assert sets[above] == "exactly_one"
    assert sets[frozenset(["handempty()", *(f"holding({x})" for x in blocks)])] == "exactly_one"
    assert len(groups) == 2 * len(blocks) + 1
    sources = {c.source for c in groups}
    assert "{on(?x,?y), ontable(?x), holding(?x)} for ?x=a" in sources
    assert "{handempty(), holding(?x)}" in sources


def test_tables_item_and_gripper_groups():
    t = task("tables", "p01")
    items, tables = t.objects_of(("item",)), t.objects_of(("table",))
    assert (len(items), len(tables)) == (3, 3)
    sets = _atom_sets(invariant_constraints(t))
    for i in items:
        assert sets[frozenset([*(f"on-table({i},{tb})" for tb in tables), f"robot-gripping({i})"])] == "exactly_one"
    assert sets[frozenset(["robot-gripper-empty()", *(f"robot-gripping({i})" for i in items)])] == "exactly_one"
    assert len(sets) == len(items) + 1


def test_hanoi_disc_position_and_place_top_groups():
    t = task("hanoi", "p03")
    discs, places = t.objects_of(("disc",)), t.objects_of(("place",))
    assert {str(i) for i in synthesize(t)} == {"{on(?x,?y)}", "{on(?y,?x), clear(?x)}"}
    sets = _atom_sets(invariant_constraints(t))
    for d in discs:  # every disc sits on exactly one place
        assert sets[frozenset(f"on({d},{p})" for p in places)] == "exactly_one"
    for p in places:  # every place is clear or has exactly one disc on it
        assert sets[frozenset([*(f"on({d},{p})" for d in discs), f"clear({p})"])] == "exactly_one"
    assert len(sets) == len(discs) + len(places)


def test_gripper_containers_realrobot_groups():
    g = task("gripper", "p01")
    assert {str(i) for i in synthesize(g)} == {
        "{at-robby(?x)}",
        "{at(?x,?y), carry(?x,?z)}",
        "{free(?x), carry(?y,?x)}",
    }
    sets = _atom_sets(invariant_constraints(g))
    assert sets[frozenset(f"at-robby({r})" for r in g.objects_of(("room",)))] == "exactly_one"
    for b in g.objects_of(("ball",)):
        rooms, hands = g.objects_of(("room",)), g.objects_of(("gripper",))
        atoms = [*(f"at({b},{r})" for r in rooms), *(f"carry({b},{h})" for h in hands)]
        assert sets[frozenset(atoms)] == "exactly_one"
    c = task("containers", "p03")
    assert {str(i) for i in synthesize(c)} == {"{in(?x,?y), loose(?x)}", "{in(?y,?x), empty(?x)}"}
    r = task("realrobot", "p01")
    assert {str(i) for i in synthesize(r)} == {
        "{in-table-section(?x,?y), robot-holding-in-air(?x)}",
        "{robot-holding-in-air(?x), robot-gripper-empty()}",
    }


def test_invariant_value_types():
    part = InvariantPart("on", (COUNTED, 0))
    assert part.counted == 0 and part.param_positions == (1,) and part.instance(("a", "b")) == ("b",)
    inv = Invariant(("?x",), (part, InvariantPart("clear", (0,)), InvariantPart("holding", (0,))))
    assert str(inv) == "{on(?y,?x), clear(?x), holding(?x)}"
    assert inv.describe(("b",)) == "{on(?y,?x), clear(?x), holding(?x)} for ?x=b"
    assert inv.part("clear") == InvariantPart("clear", (0,)) and inv.part("ontable") is None
    with pytest.raises(AttributeError):
        inv.parts = ()  # type: ignore[misc]
    t = task("blocksworld", "p03")
    assert _atom_sets(ground_groups(t, [inv, inv])) == _atom_sets(ground_groups(t, [inv]))
    assert len(ground_groups(t, [inv])) == 3


def test_blocksworld_30_groups(tmp_path):
    # speed is measured in benchmarks/bench_compile.py, not here
    (tmp_path / "p.pddl").write_text(blocksworld_problem(30))
    t = load_task(problem_paths("blocksworld", "p02")[0], tmp_path / "p.pddl")
    groups = invariant_constraints(t)
    assert len(groups) == 61 and all(c.kind == "exactly_one" for c in groups)


# ---------------------------------------------------------------- hand-made edge cases

DEAL = """(define (domain deal)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types person item)
  (:predicates (has ?p - person ?i - item) (empty ?p - person) (free ?i - item))
  (:action deal
    :parameters (?p1 ?p2 - person ?i1 ?i2 - item)
    :precondition (and (empty ?p1) (empty ?p2) (free ?i1) (free ?i2) {extra})
    :effect (and (has ?p1 ?i1) (has ?p2 ?i2) (not (empty ?p1)) (not (empty ?p2))
                 (not (free ?i1)) (not (free ?i2))))
  (:action give-back
    :parameters (?p - person ?i - item)
    :precondition (has ?p ?i)
    :effect (and (not (has ?p ?i)) (empty ?p) (free ?i))))
"""
DEAL_PROBLEM = """(define (problem deal-1) (:domain deal)
  (:objects ann bob - person x y - item)
  (:init (empty ann) (empty bob) (free x) (free y))
  (:goal (and)))
"""


def test_two_add_effects_in_one_instance_need_inequalities(tmp_path):
    """`deal` adds has(p1,i1) and has(p2,i2): one instance when p1 = p2 (or i1 = i2)."""
    loose = _load(tmp_path, DEAL.format(extra=""), DEAL_PROBLEM)
    assert synthesize(loose) == ()
    bits = StateSpace.build(loose).bit_matrix()
    ann = [loose.index["has(ann,x)"], loose.index["has(ann,y)"]]
    assert bits[:, ann].all(axis=1).any()  # the oracle agrees: ann can hold both items

    strict = _load(tmp_path, DEAL.format(extra="(not (= ?p1 ?p2)) (not (= ?i1 ?i2))"), DEAL_PROBLEM)
    assert {str(i) for i in synthesize(strict)} == {"{has(?x,?y), empty(?x)}", "{has(?y,?x), free(?x)}"}
    groups = invariant_constraints(strict)
    assert len(groups) == 4 and _violations(strict, StateSpace.build(strict).bit_matrix(), groups) == []

    half = _load(tmp_path, DEAL.format(extra="(not (= ?p1 ?p2))"), DEAL_PROBLEM)
    assert {str(i) for i in synthesize(half)} == {"{has(?x,?y), empty(?x)}"}


SWAP = """(define (domain swap)
  (:requirements :strips :typing :equality)
  (:types person item)
  (:predicates (has ?p - person ?i - item) (tick))
  (:action swap
    :parameters (?p1 ?p2 - person ?i1 ?i2 - item)
    :precondition (and (has ?p1 ?i1) (has ?p2 ?i2))
    :effect (and (not (has ?p1 ?i1)) (not (has ?p2 ?i2)) (has ?p1 ?i2) (has ?p2 ?i1)))
  (:action copy
    :parameters (?p1 ?p2 - person ?i - item)
    :precondition (and (has ?p1 ?i) (tick) (= ?p1 ?p2))
    :effect (and (not (has ?p1 ?i)) (has ?p2 ?i))))
"""


def test_coinciding_effects_and_equality_preconditions(tmp_path):
    """With p1 = p2, `swap` could only add two atoms of one instance from a state that already
    had two; `copy` is balanced only through its equality precondition."""
    problem = """(define (problem swap-1) (:domain swap)
      (:objects ann bob cat - person x y z - item)
      (:init (has ann x) (has bob y) (has cat z) (tick)) (:goal (and)))"""
    t = _load(tmp_path, SWAP, problem)
    assert {str(i) for i in synthesize(t)} == {"{has(?x,?y)}", "{has(?y,?x)}"}
    groups = invariant_constraints(t)
    assert len(groups) == 6
    assert _violations(t, StateSpace.build(t).bit_matrix(), groups) == []


RING = """(define (domain ring)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types thing)
  (:predicates (bell) (token ?t - thing))
  (:action ring :parameters (?a ?b ?c - thing)
    :precondition (and (token ?a) (token ?c))
    :effect (and (bell) (token ?b) (not (token ?a))))
  (:action jam :parameters (?a ?b ?c - thing)
    :precondition (and (token ?a) (not (token ?b)) (= ?a ?b))
    :effect (token ?c)))
"""


def test_heavy_binding_hidden_behind_an_inconsistent_finest_pattern(tmp_path):
    """With a != c the precondition needs two tokens, impossible under {token(?x)}; only a = c is
    applicable, and then `ring` adds bell() and token(b) together, so {bell(), token(?x)} fails.
    `jam` would add a second token, but its precondition contradicts itself."""
    problem = """(define (problem ring-1) (:domain ring)
      (:objects t1 t2 - thing) (:init (token t1)) (:goal (and)))"""
    t = _load(tmp_path, RING, problem)
    assert {str(i) for i in synthesize(t)} == {"{token(?x)}"}
    bits = StateSpace.build(t).bit_matrix()
    assert bits[:, [t.index["bell()"], t.index["token(t2)"]]].all(axis=1).any()
    assert _violations(t, bits, invariant_constraints(t)) == []


NEG = """(define (domain colours)
  (:requirements :strips :typing :negative-preconditions)
  (:types thing)
  (:constants lamp - thing)
  (:predicates (red ?t - thing) (green ?t - thing))
  (:action recolour-red :parameters (?t - thing)
    :precondition (green ?t) :effect (and (not (green ?t)) (red ?t)))
  (:action recolour-green :parameters (?t - thing)
    :precondition (red ?t) :effect (and (not (red ?t)) (green ?t)))
  (:action paint-red :parameters (?t - thing)
    :precondition ({guard}) :effect (red ?t))
  (:action paint-lamp-green :parameters (?t - thing)
    :precondition (and (not (red lamp))) :effect (green lamp))
  (:action wash :parameters (?t - thing)
    :precondition (and) :effect (and (not (red ?t)) (not (green ?t)))))
"""


def test_negative_preconditions_cover_an_instance(tmp_path):
    """`paint-red` and `paint-lamp-green` are balanced only because they deny the other atom."""
    problem = """(define (problem colours-1) (:domain colours)
      (:objects box - thing) (:init (red box)) (:goal (and)))"""
    t = _load(tmp_path, NEG.format(guard="not (green ?t)"), problem)
    assert {str(i) for i in synthesize(t)} == {"{red(?x), green(?x)}"}
    groups = invariant_constraints(t)
    assert {c.source: c.kind for c in groups} == {
        "{red(?x), green(?x)} for ?x=lamp": "at_most_one",
        "{red(?x), green(?x)} for ?x=box": "at_most_one",  # wash can empty it
    }
    assert _violations(t, StateSpace.build(t).bit_matrix(), groups) == []

    unguarded = _load(tmp_path, NEG.format(guard="and"), problem)
    assert synthesize(unguarded) == ()
    bits = StateSpace.build(unguarded).bit_matrix()
    assert bits[:, [unguarded.index["red(box)"], unguarded.index["green(box)"]]].all(axis=1).any()


TABLES_LOSE = """(define (domain tables)
  (:requirements :strips :typing)
  (:types item table)
  (:predicates (on-table ?i - item ?t - table) (robot-gripping ?i - item) (robot-gripper-empty))
  (:action pick-up :parameters (?i - item ?t - table)
    :precondition (and (on-table ?i ?t) (robot-gripper-empty))
    :effect (and (not (on-table ?i ?t)) (not (robot-gripper-empty)) (robot-gripping ?i)))
  (:action put-down :parameters (?i - item ?t - table)
    :precondition (robot-gripping ?i)
    :effect (and (on-table ?i ?t) (robot-gripper-empty) (not (robot-gripping ?i))))
  (:action throw-away :parameters (?i - item)
    :precondition (robot-gripping ?i)
    :effect (and (not (robot-gripping ?i)) (robot-gripper-empty))))
"""


def test_exactly_one_needs_a_replacing_add(tmp_path):
    problem = """(define (problem lose) (:domain tables)
      (:objects cup mug - item t1 t2 - table)
      (:init (on-table cup t1) (on-table mug t2) (robot-gripper-empty)) (:goal (and)))"""
    t = _load(tmp_path, TABLES_LOSE, problem)
    kinds = {c.source: c.kind for c in invariant_constraints(t)}
    assert kinds == {
        "{on-table(?x,?y), robot-gripping(?x)} for ?x=cup": "at_most_one",  # throw-away empties it
        "{on-table(?x,?y), robot-gripping(?x)} for ?x=mug": "at_most_one",
        "{robot-gripping(?x), robot-gripper-empty()}": "exactly_one",
    }


def test_overcrowded_initial_instances_are_excluded(tmp_path):
    domain = problem_paths("tables", "p01")[0]
    problem = """(define (problem crowded) (:domain tables)
      (:objects cup mug - item t1 t2 - table)
      (:init (on-table cup t1) (on-table cup t2) (on-table mug t2) (robot-gripper-empty)) (:goal (and)))"""
    (tmp_path / "p.pddl").write_text(problem)
    t = load_task(domain, tmp_path / "p.pddl")
    inv = next(i for i in synthesize(t) if i.part("on-table") is not None)
    assert inv.excluded == (("cup",),)
    groups = invariant_constraints(t)
    assert {c.source for c in groups} == {
        "{on-table(?x,?y), robot-gripping(?x)} for ?x=mug",
        "{robot-gripping(?x), robot-gripper-empty()}",
    }
    assert _violations(t, StateSpace.build(t).bit_matrix(), groups) == []


def test_candidate_cap_bounds_the_search():
    t = task("blocksworld", "p03")
    assert synthesize(t, max_candidates=0) == ()
    few = synthesize(t, max_candidates=12)
    assert set(few) <= set(synthesize(t))


# ---------------------------------------------------------------- random domains (BFS oracle)


def _random_task(rng: random.Random, tmp: Path, adl: bool = False):
    """A small random STRIPS task with types, constants, (in)equalities and negative literals;
    with `adl`, actions also get conditional effects, quantified or not."""
    hier = rng.random() < 0.4
    types = ["ta", "tb", "tc"] if hier else (["ta", "tb"] if rng.random() < 0.5 else ["ta"])

    def sub(t: str, anc: str) -> bool:
        return t == anc or (hier and anc == "tc")

    objs = {t: [f"{t}{i}" for i in range(rng.randint(1, 3))] for t in types}
    consts = {"ka": types[0]} if rng.random() < 0.3 else {}
    arity = [rng.choice([0, 1, 1, 2, 2]) for _ in range(rng.randint(2, 4))]
    preds = [(f"p{i}", [rng.choice(types) for _ in range(n)]) for i, n in enumerate(arity)]
    actions = []
    for n in range(rng.randint(1, 4)):
        params = [(f"?v{j}", rng.choice(types)) for j in range(rng.randint(1, 3))]

        def atom(params=params):
            p, ts = rng.choice(preds)
            args = []
            for t in ts:
                pool = [v for v, vt in params if sub(vt, t)] + [k for k, kt in consts.items() if sub(kt, t)]
                if not pool:
                    return None
                args.append(rng.choice(pool))
            return f"({' '.join([p, *args])})"

        pre = [a if rng.random() < 0.75 else f"(not {a})" for a in (atom() for _ in range(rng.randint(0, 3))) if a]
        if len(params) >= 2 and rng.random() < 0.4:
            (a, ta), (b, tb) = rng.sample(params, 2)
            if sub(ta, tb) or sub(tb, ta):
                pre.append(f"(not (= {a} {b}))" if rng.random() < 0.8 else f"(= {a} {b})")
        eff = [a for a in (atom() for _ in range(rng.randint(1, 2))) if a]
        eff += [f"(not {a})" for a in (atom() for _ in range(rng.randint(0, 2))) if a]
        eff += [f"(not {a})" for a in pre if not a.startswith("(not") and rng.random() < 0.5]
        if adl and rng.random() < 0.7:
            quantified = rng.random() < 0.6
            outer = list(params)
            if quantified:
                wtype = rng.choice(types)
                params.append(("?w", wtype))
            cond = [a if rng.random() < 0.7 else f"(not {a})" for a in (atom() for _ in range(rng.randint(1, 2))) if a]
            ceff = [a for a in (atom() for _ in range(rng.randint(1, 2))) if a]
            ceff += [f"(not {a})" for a in (atom() for _ in range(rng.randint(0, 2))) if a]
            ceff += [f"(not {a})" for a in cond if not a.startswith("(not") and rng.random() < 0.5]
            params[:] = outer
            if ceff:
                when = f"(when (and {' '.join(cond)}) (and {' '.join(ceff)}))"
                eff.append(f"(forall (?w - {wtype}) {when})" if quantified else when)
        if eff:
            ps = " ".join(f"{v} - {t}" for v, t in params)
            body = f":precondition (and {' '.join(pre)}) :effect (and {' '.join(eff)})"
            actions.append(f"(:action a{n} :parameters ({ps}) {body})")
    if not actions:
        return None
    decl = "ta tb - tc tc" if hier else " ".join(types)
    cdecl = f"(:constants {' '.join(f'{k} - {t}' for k, t in consts.items())})" if consts else ""
    pdecl = " ".join("(" + " ".join([p, *(f"?a{j} - {t}" for j, t in enumerate(ts))]) + ")" for p, ts in preds)
    reqs = ":strips :typing :negative-preconditions :equality" + (" :conditional-effects" if adl else "")
    domain = f"""(define (domain r) (:requirements {reqs})
      (:types {decl}) {cdecl} (:predicates {pdecl}) {' '.join(actions)})"""
    every = {**{o: t for t, os in objs.items() for o in os}, **consts}
    ground = [
        f"({' '.join([p, *combo])})"
        for p, ts in preds
        for combo in itertools.product(*[[o for o, ot in every.items() if sub(ot, t)] for t in ts])
    ]
    odecl = " ".join(f"{o} - {t}" for t, os in objs.items() for o in os)
    init = " ".join(g for g in ground if rng.random() < 0.3)
    problem = f"(define (problem q) (:domain r) (:objects {odecl}) (:init {init}) (:goal (and)))"
    try:
        t = _load(tmp, domain, problem)
    except Exception:  # the generator may write PDDL the parser rejects; skip those
        return None
    return t if t.n_features <= 16 else None


@pytest.mark.slow
def test_random_domains_are_sound(tmp_path):
    rng = random.Random(20090101)
    checked = with_groups = 0
    while checked < 150:
        t = _random_task(rng, tmp_path)
        if t is None:
            continue
        checked += 1
        groups = invariant_constraints(t)
        with_groups += bool(groups)
        bad = _violations(t, StateSpace.build(t, max_states=100_000).bit_matrix(), groups)
        assert bad == [], f"{bad}\n{(tmp_path / 'domain.pddl').read_text()}\n{(tmp_path / 'problem.pddl').read_text()}"
    assert with_groups > 30


# ---------------------------------------------------------------- Fast Downward oracle


def _fd_groups(domain_path: str, problem_path: str, tmp: Path) -> list[list[str]]:
    """Fast Downward's finite-domain variables and mutex groups as lists of our atom names."""
    import fast_downward.translate  # noqa: F401  (the dev extra must provide it)

    sas = tmp / "out.sas"
    cmd = [sys.executable, "-m", "fast_downward.translate", domain_path, problem_path, "--sas-file", str(sas),
           "--full-encoding", "--keep-unimportant-variables"]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    lines = sas.read_text().splitlines()
    variables: list[list[str]] = []
    mutexes: list[list[tuple[int, int]]] = []
    i = 0
    while i < len(lines):
        if lines[i] == "begin_variable":
            n = int(lines[i + 3])
            variables.append(lines[i + 4 : i + 4 + n])
            i += 4 + n
        elif lines[i] == "begin_mutex_group":
            n = int(lines[i + 1])
            mutexes.append([tuple(map(int, ln.split())) for ln in lines[i + 2 : i + 2 + n]])
            i += 2 + n
        else:
            i += 1

    def name(value: str) -> str | None:  # `NegatedAtom ...` and `<none of those>` are not atoms
        return value[len("Atom ") :].replace(" ", "") if value.startswith("Atom ") else None

    groups = [[n for v in values if (n := name(v))] for values in variables]
    groups += [[n for var, val in m if (n := name(variables[var][val]))] for m in mutexes]
    return [g for g in groups if len(g) > 1]


def _uncovered(t, fd: list[list[str]], dead: set[str]) -> list[tuple[str, str]]:
    pairs = {frozenset(p) for c in invariant_constraints(t) for p in itertools.combinations(c.atoms, 2)}
    out = set()
    for g in fd:
        for a, b in itertools.combinations(g, 2):
            if a not in t.index or b not in t.index:
                raise AssertionError(f"Fast Downward atom {a} or {b} is not a feature of {t.name}")
            if frozenset((a, b)) not in pairs and a not in dead and b not in dead:
                out.add(tuple(sorted((a, b))))
    return sorted(out)


def _dead(t, bits: np.ndarray) -> set[str]:
    return {t.features[i] for i in np.flatnonzero(~bits.any(axis=0))}


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", loop_problems(shipped_problems()))
def test_fast_downward_mutex_pairs_are_covered(domain, problem, tmp_path):
    t = task(domain, problem)
    fd = _fd_groups(*problem_paths(domain, problem), tmp_path)
    assert fd, "Fast Downward found no groups"
    dead = set() if (domain, problem) in LARGE else _dead(t, space(domain, problem).bit_matrix())
    assert _uncovered(t, fd, dead) == []


@pytest.mark.slow
@pytest.mark.oracle
def test_fast_downward_pairs_on_random_domains(tmp_path):
    rng = random.Random(7)
    checked = 0
    while checked < 40:
        t = _random_task(rng, tmp_path)
        if t is None:
            continue
        checked += 1
        fd = _fd_groups(t.domain_path, t.problem_path, tmp_path)
        dead = _dead(t, StateSpace.build(t, max_states=100_000).bit_matrix())
        missed = _uncovered(t, fd, dead)
        assert missed == [], f"{missed}\n{(tmp_path / 'domain.pddl').read_text()}"


@pytest.mark.slow
def test_random_adl_domains_are_sound(tmp_path):
    """Conditional and quantified effects: BFS finds no violated group, and some groups are
    over predicates that conditional effects add (so they are analysed, not just rejected)."""
    rng = random.Random(2009)
    checked = with_groups = touched = 0
    while checked < 150:
        t = _random_task(rng, tmp_path, adl=True)
        if t is None:
            continue
        checked += 1
        groups = invariant_constraints(t)
        with_groups += bool(groups)
        cond_adds = {a.predicate for s in t.schemas for e in s.cond_effects for a in e.add}
        touched += any(t.atoms[t.index[a]].predicate in cond_adds for c in groups for a in c.atoms)
        bad = _violations(t, StateSpace.build(t, max_states=100_000).bit_matrix(), groups)
        assert bad == [], f"{bad}\n{(tmp_path / 'domain.pddl').read_text()}\n{(tmp_path / 'problem.pddl').read_text()}"
    assert with_groups > 30 and touched > 10


# ---------------------------------------------------------------- reachable parameter bindings


def _naive_reachable(t) -> list[bool]:
    """Relaxed reachability by plain iteration (the oracle for the counter-based fixpoint)."""
    reached = set(t.init)
    fired = [False] * len(t.actions)
    changed = True
    while changed:
        changed = False
        for k, a in enumerate(t.actions):
            if not set(a.pre_pos) <= reached:
                continue
            fired[k] = True
            new = set(a.add).union(*(e.add for e in a.cond if set(e.pos) <= reached))
            if not new <= reached:
                reached |= new
                changed = True
    return fired


def _naive_bindings(t, name: str, n: int) -> tuple[list[set[str]], set[tuple[int, int]]]:
    live = [a for a, ok in zip(t.actions, _naive_reachable(t)) if ok and a.name == name]
    objects = [{a.args[j] for a in live} for j in range(n)]
    distinct = {(i, j) for i in range(n) for j in range(i + 1, n) if all(a.args[i] != a.args[j] for a in live)}
    return objects, distinct


TOUCH = """(define (domain touch)
  (:requirements :strips :typing)
  (:types thing)
  (:predicates (p ?x - thing) (q ?x - thing) (r ?x - thing ?y - thing))
  (:action touch :parameters (?x ?y - thing)
    :precondition (and (p ?x) (q ?y))
    :effect (and (r ?x ?y) (not (p ?x))))
  (:action untouch :parameters (?x ?y - thing)
    :precondition (r ?x ?y)
    :effect (and (p ?x) (not (r ?x ?y)) (not (q ?y)))))
"""


@pytest.mark.oracle
def test_parameter_bindings_match_a_naive_oracle(tmp_path):
    """Objects per parameter and never-equal pairs agree with a brute-force computation, and
    relaxed reachability prunes beyond static pruning: `touch(o1,o1)` passes the static checks
    (the cross product keeps it), but `q(o1)` is never reachable, so the loader drops it and
    `?x` and `?y` are never equal."""
    from fss_sat.constraints.bindings import relaxed_reachable_actions, schema_bindings

    touch = _load(tmp_path, TOUCH, """(define (problem touch-1) (:domain touch)
      (:objects o1 o2 - thing) (:init (p o1) (q o2)) (:goal (and)))""")
    assert "touch(o1,o1)" not in {str(a) for a in touch.actions}
    full = load_task(touch.domain_text, touch.problem_text, reachable_only=False)
    assert "touch(o1,o1)" in {str(a) for a in full.actions}
    assert schema_bindings(full)["touch"] == schema_bindings(touch)["touch"]
    b = schema_bindings(touch)["touch"]
    assert b.objects == (("o1",), ("o2",)) and b.distinct == ((0, 1),) and b.count == 1

    data = Path(__file__).resolve().parent / "data" / "invariants"
    cases = [task(d, p) for d, p in [("blocksworld", "p03"), ("gripper", "p01"), ("hanoi", "p03")]]
    cases += [load_task(data / f"{d}_domain.pddl", data / f"{d}_p01.pddl") for d in ("sokoban", "depot", "cart")]
    for t in cases:
        assert relaxed_reachable_actions(t).tolist() == _naive_reachable(t)
        for s in t.schemas:
            got = schema_bindings(t)[s.name]
            objects, distinct = _naive_bindings(t, s.name, len(s.params))
            assert [set(o) for o in got.objects] == objects and set(got.distinct) == distinct, (t.name, s.name)
    sokoban = cases[3]
    push = schema_bindings(sokoban)["push-to-nongoal"]  # ?p ?s ?ppos ?from ?to ?dir
    assert {(2, 3), (2, 4), (3, 4)} <= set(push.distinct) and (0, 1) not in push.distinct
    assert push.objects[0] == ("man",) and "man" in push.objects[1]  # the player may be the stone


def test_static_preconditions_act_as_inequalities(tmp_path):
    """`deal` with static `partner` and `pair` relations instead of inequalities: neither is
    reflexive in the problem, so no ground action binds ?p1 = ?p2 or ?i1 = ?i2, and the
    invariants are those of the explicit `(not (= ...))` version. `conjure` would add any
    `has` atom, but its precondition `magic` is never relaxed reachable."""
    domain = DEAL.format(extra="(partner ?p1 ?p2) (pair ?i1 ?i2)").replace(
        "(free ?i - item))", "(free ?i - item) (partner ?a ?b - person) (pair ?a ?b - item) (magic))"
    ).replace(
        "  (:action give-back",
        """  (:action conjure :parameters (?p - person ?i - item)
    :precondition (magic) :effect (and (has ?p ?i) (not (magic))))
  (:action give-back""",
    )
    problem = DEAL_PROBLEM.replace("(free y))", "(free y) (partner ann bob) (partner bob ann) (pair x y))")
    t = _load(tmp_path, domain, problem)
    assert {str(i) for i in synthesize(t)} == {"{has(?x,?y), empty(?x)}", "{has(?y,?x), free(?x)}"}
    assert _violations(t, StateSpace.build(t).bit_matrix(), invariant_constraints(t)) == []
    reflexive = _load(tmp_path, domain, problem.replace("(pair x y)", "(pair x y) (pair x x)"))
    assert {str(i) for i in synthesize(reflexive)} == {"{has(?x,?y), empty(?x)}"}


# ---------------------------------------------------------------- too heavy candidates are refined


def test_too_heavy_candidates_are_refined():
    """`unstack ?x ?x` adds holding(x) and clear(x): `{clear(?x), holding(?x)}` is too heavy.
    Its refinement by `on(?y,?x)` makes that binding need on(x,x) and clear(x), two true atoms
    of one instance, so `{on(?y,?x), clear(?x), holding(?x)}` survives. The blocksworld variant
    in tests/data/invariants reaches it only through that refinement."""
    from fss_sat.constraints.balance import Checker
    from fss_sat.constraints.normal_schemas import normalise

    data = Path(__file__).resolve().parent / "data" / "invariants"
    t = load_task(data / "blocks_heavy_domain.pddl", data / "blocks_heavy_p01.pddl")
    obj_bit = {o: 1 << i for i, o in enumerate(t.objects)}
    unstack = normalise(t, next(s for s in t.schemas if s.name == "unstack"), obj_bit)
    heavy = Invariant(("?x",), (InvariantPart("clear", (0,)), InvariantPart("holding", (0,))))
    fail = Checker(heavy).too_heavy(unstack)
    assert fail is not None and fail.kind == "heavy" and ("on", (0, 0)) in fail.sources
    refined = Invariant(("?x",), (InvariantPart("on", (COUNTED, 0)), *heavy.parts))
    assert Checker(refined).too_heavy(unstack) is None and Checker(refined).unbalanced(unstack) is None
    assert "{on(?y,?x), clear(?x), holding(?x)}" in {str(i) for i in synthesize(t)}


def test_wide_schemas_are_decided_on_one_pattern(tmp_path):
    """`wiggle` re-adds at(x,a) and at(x,b): distinct atoms of one instance unless a = b, which
    the precondition forces. Deciding that by enumerating the partitions of its 12 terms would
    take Bell(12) patterns (the old proof gave up past 9 classes and dropped `{at(?x,?y)}`);
    the least consistent pattern merges a and b and settles it, even on declared types alone."""
    from fss_sat.constraints.balance import Checker
    from fss_sat.constraints.normal_schemas import normalise

    labels = " ".join(f"?c{i}" for i in range(9))
    domain = f"""(define (domain wide) (:requirements :strips :typing)
      (:types thing loc label)
      (:predicates (at ?x - thing ?l - loc) (tag ?c - label))
      (:action move :parameters (?x - thing ?from ?to - loc)
        :precondition (at ?x ?from) :effect (and (not (at ?x ?from)) (at ?x ?to)))
      (:action wiggle :parameters (?x - thing ?a ?b - loc {labels} - label)
        :precondition (and (at ?x ?a) (at ?x ?b) (tag ?c0)) :effect (and (at ?x ?a) (at ?x ?b))))"""
    problem = """(define (problem wide-1) (:domain wide)
      (:objects box - thing l1 l2 l3 - loc red - label) (:init (at box l1) (tag red)) (:goal (and)))"""
    t = _load(tmp_path, domain, problem)
    assert {str(i) for i in synthesize(t)} == {"{at(?x,?y)}"}
    assert _violations(t, StateSpace.build(t).bit_matrix(), invariant_constraints(t)) == []
    wiggle = normalise(t, t.schemas[1], {o: 1 << i for i, o in enumerate(t.objects)})
    assert wiggle is not None and wiggle.n_terms == 12
    position = Checker(Invariant(("?x",), (InvariantPart("at", (0, COUNTED)),)))
    assert position.too_heavy(wiggle) is None and position.unbalanced(wiggle) is None


# ---------------------------------------------------------------- conditional effects

CART = """(define (domain cart)
  (:requirements :typing :adl)
  (:types loc pkg)
  (:predicates (cart-at ?l - loc) (at ?p - pkg ?l - loc) (in ?p - pkg) (sticky ?p - pkg))
  (:action load :parameters (?p - pkg ?l - loc)
    :precondition (and (at ?p ?l) (cart-at ?l))
    :effect (and (in ?p) (not (at ?p ?l))))
  (:action move :parameters (?from ?to - loc)
    :precondition (and (cart-at ?from) (not (= ?from ?to)))
    :effect (and (cart-at ?to) (not (cart-at ?from))))
  {extra})
"""
CART_PROBLEM = """(define (problem cart-1) (:domain cart)
  (:objects l1 l2 - loc a b - pkg)
  (:init (cart-at l1) (at a l1) (at b l2) (sticky b))
  (:goal (and)))
"""
PLACE = "{at(?x,?y), in(?x)}"
CART_CASES = {
    # the add is balanced by the delete of the same effect, whose condition makes it true
    "same-effect": ("""(:action dump :parameters (?l - loc) :precondition (cart-at ?l)
        :effect (forall (?p - pkg) (when (in ?p) (and (at ?p ?l) (not (in ?p))))))""", True),
    # no delete at all: a package can be in the cart and at a place
    "no-delete": ("""(:action copy :parameters (?l - loc) :precondition (cart-at ?l)
        :effect (forall (?p - pkg) (when (in ?p) (at ?p ?l))))""", False),
    # the delete is another quantified effect, whose condition the add's condition implies
    "other-effect": ("""(:action dump :parameters (?l - loc) :precondition (cart-at ?l)
        :effect (and (forall (?p - pkg) (when (in ?p) (at ?p ?l)))
                     (forall (?q - pkg) (when (in ?q) (not (in ?q))))))""", True),
    # ... but not when its condition is stronger: a non-sticky package stays in the cart
    "weaker-delete": ("""(:action dump :parameters (?l - loc) :precondition (cart-at ?l)
        :effect (and (forall (?p - pkg) (when (in ?p) (at ?p ?l)))
                     (forall (?q - pkg) (when (and (in ?q) (sticky ?q)) (not (in ?q))))))""", False),
    # two bindings of one quantified effect add two atoms of one instance
    "scatter": ("""(:action scatter :parameters (?p - pkg) :precondition (in ?p)
        :effect (and (not (in ?p)) (forall (?l - loc) (at ?p ?l))))""", False),
    # add wins: the delete that balances at(p,l) is undone by a conditional add
    "add-wins": ("""(:action bounce :parameters (?p - pkg ?l - loc) :precondition (and (in ?p) (cart-at ?l))
        :effect (and (at ?p ?l) (not (in ?p)) (when (sticky ?p) (in ?p))))""", False),
}


@pytest.mark.parametrize("case", sorted(CART_CASES))
def test_conditional_effects(case, tmp_path):
    extra, holds = CART_CASES[case]
    t = _load(tmp_path, CART.format(extra=extra), CART_PROBLEM)
    assert any(s.cond_effects for s in t.schemas)
    invs = {str(i) for i in synthesize(t)}
    assert (PLACE in invs) == holds
    bits = StateSpace.build(t).bit_matrix()
    assert _violations(t, bits, invariant_constraints(t)) == []
    # the oracle agrees: without the invariant, some state has a package in two places
    overlaps = [(f"at({p},{l})", f"in({p})") for p in "ab" for l in ("l1", "l2")] + [(f"at({p},l1)", f"at({p},l2)") for p in "ab"]
    twice = any(bits[:, [t.index[x], t.index[y]]].all(axis=1).any() for x, y in overlaps)
    assert twice == (not holds)


def test_conditional_deletes_and_exactly_one(tmp_path):
    """`lose` conditionally deletes in(p) without adding anything: the package groups are only
    at-most-one. `teleport` deletes the cart's position through a quantified conditional
    delete whose binding must be matched to the precondition, and re-adds one: exactly one."""
    extra = """(:action unload :parameters (?p - pkg ?l - loc) :precondition (and (in ?p) (cart-at ?l))
        :effect (and (at ?p ?l) (not (in ?p))))
      (:action lose :parameters (?l - loc) :precondition (cart-at ?l)
        :effect (forall (?p - pkg) (when (in ?p) (not (in ?p)))))
      (:action teleport :parameters (?from ?to - loc) :precondition (cart-at ?from)
        :effect (and (cart-at ?to) (forall (?l - loc) (when (cart-at ?l) (not (cart-at ?l))))))"""
    t = _load(tmp_path, CART.format(extra=extra), CART_PROBLEM)
    assert {str(i) for i in synthesize(t)} == {"{cart-at(?x)}", PLACE}
    kinds = {c.source: c.kind for c in invariant_constraints(t)}
    assert kinds == {
        "{cart-at(?x)}": "exactly_one",
        f"{PLACE} for ?x=a": "at_most_one",
        f"{PLACE} for ?x=b": "at_most_one",
    }
    bits = StateSpace.build(t).bit_matrix()
    assert _violations(t, bits, invariant_constraints(t)) == []
    assert not bits[:, [t.index["at(a,l1)"], t.index["at(a,l2)"], t.index["in(a)"]]].any(axis=1).all()
