"""ADL normalisation (issue 15): `forall`, `exists`, `or`, `imply`, negated formulas, `when`
and `:derived` load and behave exactly, checked against independent oracles.

Oracles:
- unified-planning's PDDL reader and model, evaluated here directly (its own expression trees,
  quantifiers and effects; its `SequentialSimulator` is far too slow for a test): BFS over
  every action and parameter binding, PDDL semantics (conditions read before, adds win).
  It reads no `:derived` and no nested `forall` effect, so `derived_up.pddl` and
  `marking_up.pddl` restate those domains by hand;
- Fast Downward's translator (GPL, a test oracle only): its SAS+ task (finite-domain
  variables, operators with effect conditions, layered axioms) searched by BFS here.
Both are compared with fss_sat's BFS as sets of reachable states (true feature names), goal by
goal, and successor by successor.
"""

from __future__ import annotations

import functools
import itertools
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import slow_unless

from fss_sat import StateSpace, load_task
from fss_sat.errors import GroundingError, PddlError

ADL = Path(__file__).resolve().parent / "data" / "adl"

# name -> (domain, problem, unified-planning's domain and problem when they differ)
CASES = {
    "briefcase": ("briefcase", "briefcase_p1", None),
    "elevator": ("elevator", "elevator_p1", None),
    "rooms": ("rooms", "rooms_p1", None),
    "cleaning": ("cleaning", "cleaning_p1", None),
    "negation": ("negation", "negation_p1", None),
    "marking": ("marking", "marking_p1", ("marking_up", "marking_p1")),
    "switches": ("switches", "switches_p1", None),
    "chain": ("chain", "chain_p1", None),
    "derived": ("derived", "derived_p1", ("derived_up", "derived_up_p1")),
}
NAMES = sorted(CASES)
LOOP_NAMES = slow_unless(NAMES, ["derived", "elevator", "switches"])  # the edit loop's share


def _paths(name: str) -> tuple[str, str]:
    d, p, _ = CASES[name]
    return str(ADL / f"{d}.pddl"), str(ADL / f"{p}.pddl")


@functools.cache
def _task(name: str):
    return load_task(*_paths(name))


@functools.cache
def _space(name: str) -> StateSpace:
    return StateSpace.build(_task(name), max_states=50_000)


def _states(name: str) -> set[frozenset[str]]:
    sp = _space(name)
    return {frozenset(sp.atoms(i)) for i in range(len(sp))}


# ---------------------------------------------------------------- oracle 1: unified-planning


def _compile_up(node):
    """A unified-planning expression as `f(state, env) -> value` (bool, or an object name)."""
    if node.is_bool_constant():
        v = node.bool_constant_value()
        return lambda st, env: v
    if node.is_object_exp():
        name = node.object().name.lower()
        return lambda st, env: name
    if node.is_parameter_exp():
        name = node.parameter().name
        return lambda st, env: env[name]
    if node.is_variable_exp():
        name = node.variable().name
        return lambda st, env: env[name]
    if node.is_fluent_exp():
        fname = node.fluent().name.lower()
        args = [_compile_up(a) for a in node.args]
        return lambda st, env: f"{fname}({','.join(a(st, env) for a in args)})" in st
    kids = [_compile_up(a) for a in node.args]
    if node.is_and():
        return lambda st, env: all(k(st, env) for k in kids)
    if node.is_or():
        return lambda st, env: any(k(st, env) for k in kids)
    if node.is_not():
        return lambda st, env: not kids[0](st, env)
    if node.is_implies():
        return lambda st, env: (not kids[0](st, env)) or kids[1](st, env)
    if node.is_iff():
        return lambda st, env: kids[0](st, env) == kids[1](st, env)
    if node.is_equals():
        return lambda st, env: kids[0](st, env) == kids[1](st, env)
    if node.is_exists() or node.is_forall():
        variables = [(v.name, [o.name.lower() for o in _UP_OBJECTS[v.type]]) for v in node.variables()]
        quant = any if node.is_exists() else all

        def q(st, env, variables=variables, quant=quant, body=kids[0]):
            return quant(body(st, {**env, **dict(zip([n for n, _ in variables], combo))})
                         for combo in itertools.product(*(objs for _, objs in variables)))
        return q
    raise AssertionError(f"unexpected unified-planning node {node}")


_UP_OBJECTS: dict = {}


@functools.cache
def _up(name: str):
    """(states, {state: {action name: successor}}, {state: goal holds}) by unified-planning."""
    import unified_planning.shortcuts as up
    from unified_planning.io import PDDLReader

    up.get_environment().credits_stream = None
    d, p, alt = CASES[name]
    if alt is not None:
        d, p = alt
    pb = PDDLReader().parse_problem(str(ADL / f"{d}.pddl"), str(ADL / f"{p}.pddl"))
    for t in pb.user_types:
        _UP_OBJECTS[t] = list(pb.objects(t))
    actions = []
    for a in pb.actions:
        pre = [_compile_up(c) for c in a.preconditions]
        effects = []
        for e in a.effects:
            fvars = [(v.name, [o.name.lower() for o in pb.objects(v.type)]) for v in e.forall]
            fluent = e.fluent
            fname = fluent.fluent().name.lower()
            args = [_compile_up(x) for x in fluent.args]
            effects.append((fvars, _compile_up(e.condition), fname, args, e.value.bool_constant_value()))
        domains = [[o.name.lower() for o in pb.objects(p.type)] for p in a.parameters]
        actions.append((a.name.lower(), [p.name for p in a.parameters], domains, pre, effects))
    goal = [_compile_up(g) for g in pb.goals]

    def successors(st: frozenset[str]) -> dict[str, frozenset[str]]:
        out = {}
        for aname, params, domains, pre, effects in actions:
            for combo in itertools.product(*domains):
                env = dict(zip(params, combo))
                if not all(c(st, env) for c in pre):
                    continue
                adds, dels = set(), set()
                for fvars, cond, fname, args, value in effects:
                    for fc in itertools.product(*(objs for _, objs in fvars)):
                        env2 = {**env, **dict(zip([n for n, _ in fvars], fc))}
                        if cond(st, env2):
                            (adds if value else dels).add(f"{fname}({','.join(x(st, env2) for x in args)})")
                out[f"{aname}({','.join(combo)})"] = frozenset((st - dels) | adds)
        return out

    init = frozenset(str(f).replace(" ", "").lower() if "(" in str(f) else f"{str(f).lower()}()"
                     for f, v in pb.initial_values.items() if v.bool_constant_value())
    edges: dict[frozenset[str], dict[str, frozenset[str]]] = {}
    seen = {init}
    frontier = [init]
    while frontier:
        nxt = []
        for st in frontier:
            edges[st] = successors(st)
            for s2 in edges[st].values():
                if s2 not in seen:
                    seen.add(s2)
                    nxt.append(s2)
        frontier = nxt
    goals = {st: all(g(st, {}) for g in goal) for st in edges}
    return edges, goals


def _project(task, st: frozenset[str]) -> frozenset[str]:
    return frozenset(a for a in st if a in task.index)


@pytest.fixture(scope="module")
def up_oracle():
    """Imports unified-planning once (seconds), so that no single test pays for it."""
    import unified_planning.io  # noqa: F401
    import unified_planning.shortcuts  # noqa: F401

    return _up


@pytest.mark.planner
@pytest.mark.oracle
@pytest.mark.parametrize("name", LOOP_NAMES)
def test_reachable_states_and_goals_match_unified_planning(name, up_oracle):
    task = _task(name)
    edges, goals = up_oracle(name)
    oracle = {_project(task, st) for st in edges}
    assert len(oracle) == len(edges)  # static atoms never change
    assert _states(name) == oracle
    by_state = {_project(task, st): g for st, g in goals.items()}
    sp = _space(name)
    for i in range(len(sp)):
        assert task.goal_satisfied(sp.bits(i)) == by_state[frozenset(sp.atoms(i))], sp.atoms(i)


@pytest.mark.planner
@pytest.mark.oracle
@pytest.mark.parametrize("name", LOOP_NAMES)
def test_apply_matches_the_oracle_successor_of_every_action(name, up_oracle):
    task = _task(name)
    edges, _ = up_oracle(name)
    for st, succ in edges.items():
        bits = task.bits_from_atoms(_project(task, st))
        applicable = task.applicable(bits)
        names = [str(a) for a in applicable]
        assert len(names) == len(set(names)), f"two copies of one action applicable in {sorted(st)}"
        assert set(names) == set(succ), sorted(st)
        for a in applicable:
            got = frozenset(task.atoms_from_bits(task.apply(bits, a)))
            assert got == _project(task, succ[str(a)]), (str(a), sorted(st))


# ---------------------------------------------------------------- oracle 2: Fast Downward's translator


def _read_sas(text: str):
    lines = iter(text.split("\n"))
    nxt = lambda: next(lines).strip()  # noqa: E731
    variables, operators, axioms = [], [], []
    init, goal = [], []
    while True:
        try:
            line = nxt()
        except StopIteration:
            break
        if line == "begin_variable":
            nxt()
            layer = int(nxt())
            values = [nxt() for _ in range(int(nxt()))]
            variables.append((layer, values))
        elif line == "begin_state":
            init = [int(nxt()) for _ in variables]
        elif line == "begin_goal":
            goal = [tuple(map(int, nxt().split())) for _ in range(int(nxt()))]
        elif line == "begin_operator":
            opname = nxt()
            prevail = [tuple(map(int, nxt().split())) for _ in range(int(nxt()))]
            effects = []
            for _ in range(int(nxt())):
                x = list(map(int, nxt().split()))
                n = x[0]
                conds = [(x[1 + 2 * k], x[2 + 2 * k]) for k in range(n)]
                var, pre, post = x[1 + 2 * n:]
                effects.append((conds, var, pre, post))
            operators.append((opname, prevail, effects))
        elif line == "begin_rule":
            conds = [tuple(map(int, nxt().split())) for _ in range(int(nxt()))]
            var, _old, new = map(int, nxt().split())
            axioms.append((conds, var, new))
    return variables, init, goal, operators, axioms


@functools.cache
def _fd(name: str, tmp: str):
    d, p = _paths(name)
    out = Path(tmp) / f"{name}.sas"
    res = subprocess.run(
        [sys.executable, "-m", "fast_downward.translate", d, p, "--sas-file", str(out), "--keep-unimportant-variables"],
        capture_output=True, text=True, timeout=120, cwd=tmp,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    variables, init, goal, operators, axioms = _read_sas(out.read_text())
    derived = [v for v, (layer, _) in enumerate(variables) if layer >= 0]
    layers = sorted({variables[v][0] for v in derived})
    defaults = {v: init[v] for v in derived}

    def evaluate(s: tuple[int, ...]) -> list[int]:
        full = list(s)
        for v in derived:
            full[v] = defaults[v]
        for layer in layers:
            rules = [r for r in axioms if variables[r[1]][0] == layer]
            changed = True
            while changed:
                changed = False
                for conds, var, new in rules:
                    if full[var] != new and all(full[c] == val for c, val in conds):
                        full[var] = new
                        changed = True
        return full

    def atoms(s: tuple[int, ...]) -> frozenset[str]:
        out = set()
        for v, (layer, values) in enumerate(variables):
            text = values[s[v]]
            if layer < 0 and text.startswith("Atom "):
                out.add(text[5:].replace(" ", ""))
        return frozenset(out)

    universe = {vals[5:].replace(" ", "") for layer, values in variables if layer < 0 for vals in values if vals.startswith("Atom ")}
    start = tuple(init)
    seen = {start}
    frontier = [start]
    goals = {}
    while frontier:
        new = []
        for s in frontier:
            full = evaluate(s)
            goals[atoms(s)] = all(full[v] == val for v, val in goal)
            for _, prevail, effects in operators:
                if not all(full[v] == val for v, val in prevail):
                    continue
                if not all(pre == -1 or full[var] == pre for _, var, pre, _ in effects):
                    continue
                s2 = list(s)
                for conds, var, _, post in effects:
                    if all(full[c] == val for c, val in conds):
                        s2[var] = post
                t = tuple(s2)
                if t not in seen:
                    seen.add(t)
                    new.append(t)
        frontier = new
    return universe, goals


@pytest.mark.oracle
@pytest.mark.parametrize("name", LOOP_NAMES)
def test_reachable_states_and_goals_match_fast_downward(name, tmp_path_factory):
    task = _task(name)
    universe, goals = _fd(name, str(tmp_path_factory.getbasetemp()))
    ours = _states(name)
    assert {frozenset(s & universe) for s in ours} == set(goals)
    assert len(ours) == len(goals)
    # an atom the translator dropped never changes in a reachable state
    for atom in set(task.features) - universe:
        assert len({atom in s for s in ours}) == 1, atom
    sp = _space(name)
    for i in range(len(sp)):
        assert task.goal_satisfied(sp.bits(i)) == goals[frozenset(set(sp.atoms(i)) & universe)]


# ---------------------------------------------------------------- consumers


@pytest.mark.parametrize("name", LOOP_NAMES)
def test_action_tables_and_successor_lists_equal_task_apply(name):
    from fss_sat.temporal import ActionTables, action_names, resolve_action

    task = _task(name)
    sp = _space(name)
    tables = ActionTables(task)
    names = action_names(task)
    for j, a in enumerate(task.actions):  # any copy of a ground action stands for its first
        assert resolve_action(task, j) == resolve_action(task, str(a)) == names[str(a)] == task.canonical[j]
    indptr, target, act = sp.successors()
    bits = sp.bit_matrix()
    for i in range(0, len(sp), max(1, len(sp) // 300)):  # every state, or 300 spread over them
        s = bits[i]
        applicable = {str(a): a for a in task.applicable(s)}
        ks = tables.applicable(s)
        assert sorted(str(task.actions[k]) for k in ks) == sorted(applicable)
        succ = tables.successors(s)
        for k in ks:
            want = task.apply(s, applicable[str(task.actions[k])])
            assert names[str(task.actions[k])] == k
            assert np.array_equal(tables.apply(s, k), want)
            assert np.array_equal(succ[k], want)
        row = slice(indptr[i], indptr[i + 1])
        assert sorted(act[row].tolist()) == sorted(ks.tolist())
        for k, t in zip(act[row], target[row]):
            assert np.array_equal(bits[t], tables.apply(s, int(k)))


@pytest.mark.parametrize("name", LOOP_NAMES)
def test_relaxed_reachability_is_sound(name):
    from fss_sat.constraints.static import relaxed_reachable

    reached = relaxed_reachable(_task(name))
    assert not (_space(name).bit_matrix() & ~reached).any()


@pytest.mark.parametrize("name", LOOP_NAMES)
def test_static_and_cycle_constraints_hold_in_every_reachable_state(name):
    from fss_sat.constraints.derive import derive_constraints

    constraints = derive_constraints(_task(name), rules="static,cycles")
    for st in _states(name):
        for c in constraints:
            assert c.holds(st), (c, sorted(st))


def test_the_acyclicity_proof_sees_conditional_adds():
    from fss_sat.constraints.derive import derive_constraints

    rules = {c.rule for c in derive_constraints(_task("chain"), rules="cycles")}
    assert "acyclic(link)" in rules  # added only under a `when`, never closing a cycle
    assert "acyclic(pull)" not in rules  # one action may add several edges, and cycles are reachable
    assert any("pull(a,b)" in s and "pull(b,a)" in s for s in _states("chain"))


# ---------------------------------------------------------------- the normal form


def test_exists_and_or_split_schemas_and_give_exclusive_copies():
    t = _task("rooms")
    on = [s for s in t.schemas if s.name == "switch-on"]
    assert [(s.n_hidden, [p for p, _ in s.params]) for s in on] == [(1, ["?r", "?p"]), (0, ["?r"])]
    copies = [a for a in t.actions if str(a) == "switch-on(hall)"]
    assert len(copies) == 3  # some person in the hall (two witnesses) or its alarm, made exclusive
    assert [t.canonical[t.actions.index(a)] for a in copies] == [t.actions.index(copies[0])] * 3
    for x, y in itertools.combinations(copies, 2):
        assert set(x.pre_pos) & set(y.pre_neg) or set(x.pre_neg) & set(y.pre_pos)


def test_static_conditions_are_decided_when_grounding():
    t = _task("switches")
    press = t.action_by_name("press(s1)")
    # wired(s1,l1), wired(s1,l2) hold, wired(s1,l3) does not: two effects, each on `broken`
    assert [(tuple(t.features[i] for i in e.neg), tuple(t.features[i] for i in e.add)) for e in press.cond] == [
        (("broken(l1)",), ("on(l1)",)), (("broken(l2)",), ("on(l2)",))]
    release = t.action_by_name("release(s2)")
    assert release.cond == () and [t.features[i] for i in release.delete] == ["on(l3)", "pressed(s2)"]


def test_nested_forall_and_disjunctive_when_become_lifted_effects():
    s = next(s for s in _task("marking").schemas if s.name == "spread")
    assert [[v for v, _ in e.params] for e in s.cond_effects] == [["?x", "?y"]]
    block = next(s for s in _task("marking").schemas if s.name == "block")
    assert len(block.cond_effects) == 2  # (or (edge ?x ?y) (edge ?y ?x)): one effect per disjunct
    unblock = next(s for s in _task("marking").schemas if s.name == "unblock")
    assert [len(e.params) for e in unblock.cond_effects] == [1]  # the `exists` variable


def test_derived_atoms_are_not_features_and_are_ignored_like_static_atoms():
    t = _task("derived")
    assert not any(f.startswith(("clear(", "above(", "free(")) for f in t.features)
    assert [p.name for p in t.predicates if p.derived] == ["clear", "above", "free"]
    assert t.is_derived_name("above(a,b)") and t.is_static_name("above(a,b)")
    assert not t.is_derived_name("on(a,b)") and not t.is_derived_name("above(a,zz)")
    state = {f: (f in {"ontable(a)", "on(b,a)", "ontable(c)", "handempty()"}) for f in t.features}
    assert np.array_equal(t.state_bits({**state, "above(b,a)": True}), t.state_bits(state))
    # unmark needs free(?y): nothing above it, compiled from `above` (a transitive closure)
    unmark = [a for a in t.actions if str(a) == "unmark(a)"]
    assert len(unmark) == 1 and {t.features[i] for i in unmark[0].pre_neg} == {"on(a,a)", "on(b,a)", "on(c,a)"}


def test_loading_is_deterministic_across_processes():
    def digest(task) -> str:
        return repr((task.features, [(str(a), a) for a in task.actions], task.schemas, task.goal))

    here = [digest(_task(n)) for n in NAMES]
    assert here == [digest(load_task(*_paths(n))) for n in NAMES]
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); import test_adl as t; "
        "print(repr([repr((x.features, [(str(a), a) for a in x.actions], x.schemas, x.goal)) "
        "for x in (t._task(n) for n in t.NAMES)]))"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    res = subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent)], capture_output=True, text=True,
                         env=env, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip() == repr(here)


@pytest.mark.oracle
def test_dnf_algebra_against_truth_tables():
    import random

    from fss_sat.domain import dnf as D

    rng = random.Random(15)
    states = list(itertools.product([False, True], repeat=5))
    value = lambda d, s: D.holds(d, s)  # noqa: E731
    for _ in range(200):
        def rand_dnf():
            return D.absorb([rng.choice([1, -1]) * rng.randint(1, 5) for _ in range(rng.randint(0, 3))]
                            for _ in range(rng.randint(0, 4)))
        a, b = rand_dnf(), rand_dnf()
        both, either, neg = D.conjoin(a, b), D.disjoin(a, b), D.negate(a)
        excl = D.disjoint(either)
        for st in states:
            assert value(both, st) == (value(a, st) and value(b, st))
            assert value(either, st) == (value(a, st) or value(b, st))
            assert value(neg, st) == (not value(a, st))
            assert value(excl, st) == value(either, st)
            assert sum(D.holds((c,), st) for c in excl) <= 1


# ---------------------------------------------------------------- refusals


HEAD = ("(define (domain d) (:requirements :adl :derived-predicates)\n"
        " (:types t) (:predicates (p ?x - t) (q ?x - t) (r ?x - t))\n")
PROBLEM = "(define (problem q) (:domain d) (:objects a b - t) (:init (p a)) (:goal (p a)))"
ACTION = " (:action go :parameters (?x - t) :precondition (p ?x) :effect (not (p ?x))))"


@pytest.mark.parametrize(
    "body,pattern",
    [
        (" (:derived (r ?x - t) (p ?x))\n (:action go :parameters (?x - t) :precondition (p ?x) :effect (r ?x)))",
         r"<domain string>:4:64: action 'go': derived predicate 'r' cannot be an effect"),
        (" (:derived (r ?x - t) (not (q ?x)))\n (:derived (q ?x - t) (r ?x))\n" + ACTION,
         r"<domain string>:3:13: derived predicate 'r' depends on the negation of 'q' through a cycle"),
        (" (:derived (r ?x - t) (p ?y))\n" + ACTION, r"<domain string>:3:27: derived predicate 'r' uses undeclared variable \?y"),
        (" (:derived (r ?x - t) (zz ?x))\n" + ACTION, r"<domain string>:3:24: derived predicate 'r' uses undeclared predicate 'zz'"),
        (" (:derived (r ?x ?y - t) (p ?x))\n" + ACTION, r"<domain string>:3:2: invalid domain: Derived predicate 'r' has 2 arguments"),
    ],
)
def test_bad_derived_rules_name_file_line_col(body, pattern):
    with pytest.raises(PddlError, match=pattern) as info:
        load_task(HEAD + body, PROBLEM)
    assert "\n" not in str(info.value)


def test_a_derived_atom_in_init_is_refused_with_its_position():
    dom = HEAD + " (:derived (r ?x - t) (p ?x))\n" + ACTION
    with pytest.raises(GroundingError, match=r"<problem string>:1:66: derived predicate 'r' cannot be listed in :init"):
        load_task(dom, "(define (problem q) (:domain d) (:objects a b - t) (:init (p a) (r b)) (:goal (p a)))")


@pytest.mark.slow
def test_an_exponential_precondition_is_refused_with_its_position():
    # (forall x (or (p x) (q x) (r x))) over 8 objects has 3^8 disjuncts
    dom = HEAD + (" (:action go :parameters () :precondition (forall (?x - t) (or (p ?x) (q ?x) (r ?x)))"
                  " :effect (and (p a) (q a) (r a))))")
    dom = dom.replace("(:types t)", "(:types t) (:constants a - t)")
    prob = "(define (problem q) (:domain d) (:objects b c e f g h i - t) (:init) (:goal (p a)))"
    # past the lifted budget the `forall` becomes a derived predicate (an axiom), but derived atoms
    # are compiled into ground preconditions, where the 3^8 cases are still too many
    with pytest.raises(GroundingError, match=r"<domain string>:3:11: action go\(\): precondition has more than 20000 exclusive cases$"):
        load_task(dom, prob)


# ---------------------------------------------------------------- copies by name (Task.actions_by_name)


@pytest.mark.parametrize("name", ["rooms", "elevator", "derived", "briefcase"])
def test_actions_by_name_and_applicable_copy_against_task_applicable(name):
    from fss_sat.errors import InputError

    task = _task(name)
    names = list(dict.fromkeys(str(a) for a in task.actions))
    for n in names:
        copies = task.actions_by_name(n)
        assert copies == tuple(a for a in task.actions if str(a) == n)
        assert task.action_by_name(n) is copies[0] is task.actions[task.canonical[task.actions.index(copies[-1])]]
        assert task.actions_by_name(n.upper().replace(",", ", ")) == copies
    assert any(len(task.actions_by_name(n)) > 1 for n in names) == (name != "briefcase")
    sp = _space(name)
    bits = sp.bit_matrix()
    for i in range(0, len(sp), max(1, len(sp) // 100)):
        s = bits[i]
        applicable = {str(a): a for a in task.applicable(s)}  # one copy per name (exclusive)
        for n in names:
            assert task.applicable_copy(s, n) is applicable.get(n)
        for a in applicable.values():  # effects(): the adds and deletes that take effect
            add, dele = task.effects(s, a)
            want = task.apply(s, a)
            got = s.copy()
            got[list(dele)] = False
            got[list(add)] = True
            assert np.array_equal(got, want) and not set(add) & set(dele)
    with pytest.raises(InputError, match=r"unknown ground action 'fly\(a\)'"):
        task.actions_by_name("fly(a)")
    with pytest.raises(InputError, match="unknown ground action"):
        task.applicable_copy(bits[0], "fly(a)")


# ---------------------------------------------------------------- static atoms with variables, types of quantifiers, DNF speed


def _same_states_as_fast_downward(dom: str, prob: str, tmp_path: Path):
    """Load the texts, and compare our BFS with a BFS of Fast Downward's SAS+ task, state by state."""
    import fd_oracle

    task = load_task(dom, prob)
    (tmp_path / "d.pddl").write_text(dom)
    (tmp_path / "p.pddl").write_text(prob)
    sas = fd_oracle.translate(tmp_path / "d.pddl", tmp_path / "p.pddl", tmp_path / "fd")
    theirs = fd_oracle.reachable(sas, max_states=50_000)
    ours = StateSpace.build(task, max_states=50_000)
    projected = fd_oracle.project(sas, task, ours.bit_matrix())
    assert {r.tobytes() for r in projected} == {r[sas.state_vars].tobytes() for r in theirs}
    assert len(ours) == len(theirs)
    return task


# (forall ?p (imply (part ?p ?w) (done ?p ?w))) over 12 items has 2^12 disjuncts while ?w is
# a parameter; only the two items that are part of something can make `part` true
ASSEMBLY = """(define (domain parts) (:requirements :adl) (:types item)
 (:predicates (part ?p ?w - item) (done ?p ?w - item) (complete ?w - item) (spare ?p - item))
 (:action mark :parameters (?p ?w - item) :precondition (and (part ?p ?w) (not (done ?p ?w))) :effect (done ?p ?w))
 (:action undo :parameters (?p ?w - item) :precondition (done ?p ?w) :effect (and (not (done ?p ?w)) (not (complete ?w))))
 (:action finish :parameters (?w - item)
  :effect (when (and (forall (?p - item) (imply (part ?p ?w) (done ?p ?w)))
                     (not (exists (?q - item) (and (part ?q ?w) (spare ?q) (not (= ?q ?w))))))
                (complete ?w))))"""
ASSEMBLY_P = """(define (problem parts-12) (:domain parts)
 (:objects whole bolt nut i1 i2 i3 i4 i5 i6 i7 i8 i9 - item)
 (:init (part bolt whole) (part nut whole) (spare i3))
 (:goal (complete whole)))"""


@pytest.mark.oracle
def test_static_atoms_with_variables_no_init_atom_matches_are_false_before_the_normal_form(tmp_path):
    task = _same_states_as_fast_downward(ASSEMBLY, ASSEMBLY_P, tmp_path)
    finish = next(s for s in task.schemas if s.name == "finish")
    # bolt's and nut's copies of the forall body are left (2 x 2 disjuncts), the other ten drop out
    assert len(finish.cond_effects) == 4
    a = task.action_by_name("finish(whole)")
    assert [(sorted(task.features[i] for i in e.pos), e.neg) for e in a.cond] == [
        (["done(bolt,whole)", "done(nut,whole)"], ())]
    assert task.action_by_name("finish(bolt)").add == (task.index["complete(bolt)"],)  # bolt has no parts


def test_static_truth_of_an_atom_with_variables():
    from fss_sat.domain.facts import static_truth
    from fss_sat.domain.model import LiftedAtom

    truth = static_truth([("part", ("bolt", "whole")), ("link", ("a", "a")), ("link", ("a", "b"))],
                         frozenset({"part", "link", "other"}))
    assert truth(LiftedAtom("part", ("bolt", "whole"))) is True and truth(LiftedAtom("part", ("nut", "whole"))) is False
    assert truth(LiftedAtom("part", ("bolt", "?w"))) is None and truth(LiftedAtom("part", ("nut", "?w"))) is False
    assert truth(LiftedAtom("part", ("?p", "?w"))) is None and truth(LiftedAtom("part", ("?p", "?p"))) is False
    assert truth(LiftedAtom("link", ("?x", "?x"))) is None and truth(LiftedAtom("link", ("b", "?x"))) is False
    assert truth(LiftedAtom("other", ("?x",))) is False  # no :init atom at all
    assert truth(LiftedAtom("done", ("?x",))) is None and truth(LiftedAtom("=", ("?x", "?x"))) is None
    assert truth(LiftedAtom("go@1.1", ())) is None  # a predicate lifting makes is never decided


@pytest.mark.parametrize(
    "goal,where",
    [
        ("(forall (?x - thing) (p ?x))", "thing"),
        ("(exists (?x - t ?y - thing) (and (p ?x) (q ?y)))", "thing"),
        ("(and (p a) (forall (?x - (either t thing)) (p ?x)))", "thing"),
        ("(exists (?x - t) (forall (?y - thing) (p ?y)))", "thing"),
    ],
)
def test_a_goal_quantified_over_an_undeclared_type_is_an_error_at_the_type(goal, where):
    prob = f"(define (problem q) (:domain d) (:objects a b - t) (:init (p a))\n (:goal {goal}))"
    col = prob.splitlines()[1].index(where) + 1
    with pytest.raises(PddlError, match=rf"<problem string>:2:{col}: the goal quantifies \?\w+ over undeclared type 'thing'$"):
        load_task(HEAD + ACTION, prob)


def test_absorb_keeps_the_minimal_cubes_in_order_and_is_fast_on_large_forms():
    import random

    from fss_sat.domain import dnf as D

    def reference(cubes, limit=D.LIMIT):  # the quadratic definition
        ordered = sorted({c for c in map(D.cube, cubes) if c is not None}, key=lambda c: (len(c), [(abs(x), x) for x in c]))
        kept: list = []
        for c in ordered:
            if not any(set(k) <= set(c) for k in kept):
                kept.append(c)
                if len(kept) > limit:
                    raise D.TooLarge(f"more than {limit} cases")
        return tuple(kept)

    rng = random.Random(7)
    for _ in range(400):
        n = rng.randint(1, 8)
        cubes = [[rng.choice([-1, 1]) * rng.randint(1, n) for _ in range(rng.randint(0 if rng.random() < .1 else 1, 7))]
                 for _ in range(rng.randint(0, 40))]
        limit = rng.choice([2, 5, 1000])
        outcomes = []
        for f in (reference, D.absorb):
            try:
                outcomes.append(f(cubes, limit))
            except D.TooLarge as exc:
                outcomes.append(str(exc))
        assert outcomes[0] == outcomes[1], cubes
    # (and (exists (?x ?y) (on ?x ?y)) (exists (?z) (holding ?z))) over 21 blocks: 9,261 cubes
    big = [(x, y) for x in range(1, 442) for y in range(1000, 1021)] + [(5, 1000, 7)]
    out = D.absorb(big)  # quadratic before (about 21 s); its speed is not asserted here
    assert len(out) == 9261


# (forall ?p (or (not (part ?p ?w)) (done ?p ?w) (= ?p ?x))) with 7 parts of `whole` has 3^7
# disjuncts even after the static atoms are decided: its quantifiers become derived predicates
AXIOMS = """(define (domain parts) (:requirements :adl) (:types item)
 (:predicates (part ?p ?w - item) (done ?p ?w - item) (complete ?w - item) (spare ?p - item))
 (:action mark :parameters (?p ?w - item) :precondition (and (part ?p ?w) (not (done ?p ?w))) :effect (done ?p ?w))
 (:action undo :parameters (?p ?w - item) :precondition (done ?p ?w) :effect (and (not (done ?p ?w)) (not (complete ?w))))
 (:action finish :parameters (?w ?x - item) :precondition (part ?x ?w)
  :effect (when (and (forall (?p - item) (or (not (part ?p ?w)) (done ?p ?w) (= ?p ?x)))
                     (not (exists (?q - item) (and (part ?q ?w) (spare ?q)))))
                (complete ?w))))"""
AXIOMS_P = """(define (problem parts-7) (:domain parts)
 (:objects whole i1 i2 i3 i4 i5 i6 i7 other i8 - item)
 (:init (part i1 whole) (part i2 whole) (part i3 whole) (part i4 whole) (part i5 whole) (part i6 whole)
        (part i7 whole) (part i8 other) (spare i8))
 (:goal (complete whole)))"""


@pytest.mark.oracle
def test_an_effect_condition_past_the_budget_becomes_derived_predicates_and_stays_exact(tmp_path):
    task = _same_states_as_fast_downward(AXIOMS, AXIOMS_P, tmp_path)
    made = [p for p in task.predicates if "@" in p.name]
    assert [(p.name, p.params, p.fluent, p.derived) for p in made] == [
        ("finish@1.1", (("?w", ("item",)), ("?x", ("item",))), False, True),
        ("finish@1.2", (("?w", ("item",)), ), False, True)]
    assert not any("@" in f for f in task.features)
    finish = next(s for s in task.schemas if s.name == "finish")
    assert [str(lit) for e in finish.cond_effects for lit in e.condition] == ["not finish@1.1(?w,?x)", "not finish@1.2(?w)"]
    # grounded per binding: all parts but ?x done, and nothing else
    a = task.action_by_name("finish(whole,i3)")
    assert [(sorted(task.features[i] for i in e.pos), e.neg) for e in a.cond] == [
        ([f"done(i{k},whole)" for k in (1, 2, 4, 5, 6, 7)], ())]
    assert task.action_by_name("finish(other,i8)").cond == ()  # other's part i8 is spare: never complete
    # without room for the derived predicates, the budget is the error it was
    with pytest.raises(PddlError, match=r"<domain string>:5:\d+: action 'finish': effect condition: the formula has more than 1024"):
        from fss_sat.domain.lift import lift_action
        from fss_sat.domain.normalise import Lifter
        from fss_sat.domain.parse import parse
        from fss_sat.domain.tree import subtrees

        tree = parse(AXIOMS, "<domain string>", "domain")[1]
        lf = Lifter("<domain string>", {"part": 2, "done": 2, "complete": 1, "spare": 1}, frozenset(), frozenset(),
                    lambda union: task.objects)
        lift_action(subtrees(tree, "action_def")[2], lf)
