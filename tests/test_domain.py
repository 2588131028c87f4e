"""Loading and grounding against independent oracles: brute-force feature spaces, known counts."""

from __future__ import annotations

import itertools

import pytest
from conftest import DATA, loop_problems, problem_paths, shipped_problems, task
from pddl import parse_domain, parse_problem

from fss_sat import InputError, load_task
from fss_sat.errors import GroundingError, PddlError


def _brute_force_features(dpath: str, ppath: str) -> set[str]:
    """Every type-consistent grounding of every predicate some action changes (pddl objects only)."""
    d, p = parse_domain(dpath), parse_problem(ppath)
    parents = {t: par for t, par in (d.types or {}).items()}

    def ancestors(t):
        out = {t, "object"}
        while t in parents and parents[t] is not None:
            t = parents[t]
            out.add(t)
        return out

    objs = {o.name: set(o.type_tags) for o in list(d.constants) + list(p.objects)}
    changed = set()
    for a in d.actions:
        stack = [a.effect]
        while stack:
            e = stack.pop()
            if hasattr(e, "operands"):
                stack.extend(e.operands)
            elif hasattr(e, "argument"):
                stack.append(e.argument)
            else:
                changed.add(e.name)
    out = set()
    for pred in d.predicates:
        if pred.name not in changed:
            continue
        pools = []
        for v in pred.terms:
            want = set(v.type_tags) or {"object"}
            pools.append([o for o, tags in objs.items() if any(want & ancestors(t) for t in (tags or {"object"}))])
        for combo in itertools.product(*pools):
            out.add(f"{pred.name}({','.join(combo)})")
    return out


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", loop_problems(shipped_problems()))
def test_feature_space_equals_brute_force_product(domain, problem):
    t = task(domain, problem)
    assert len(set(t.features)) == len(t.features)
    assert set(t.features) == _brute_force_features(*problem_paths(domain, problem))


def test_canonical_order_is_domain_predicates_then_object_order():
    t = task("blocksworld", "p03")
    assert t.features[:4] == ("on(a,a)", "on(a,b)", "on(a,c)", "on(b,a)")
    assert t.features[9:] == (
        "ontable(a)", "ontable(b)", "ontable(c)", "clear(a)", "clear(b)", "clear(c)",
        "handempty()", "holding(a)", "holding(b)", "holding(c)",
    )
    tables = task("tables", "p01")
    assert tables.features[0] == "on-table(milk-carton,wood-table)"
    assert tables.features[-1] == "robot-gripper-empty()"


def test_static_atoms_and_pruned_actions_on_hanoi():
    t = task("hanoi", "p03")
    assert not any(f.startswith("smaller(") for f in t.features)
    assert any(a.predicate == "smaller" for a in t.static_atoms)
    # a move of d3 onto d1 fails its static precondition smaller(d1,d3), so it is pruned
    assert not any(a.name == "move" and a.args[0] == "d3" and a.args[2] == "d1" for a in t.actions)
    assert any(str(a) == "move(d1,d2,peg2)" for a in t.actions)
    assert t.is_static_name("smaller(peg1,d1)")
    assert not t.is_static_name("on(d1,peg1)")


def test_equality_and_negative_preconditions_ground():
    t = task("containers", "p03")
    assert not any(str(a) == "nest(box1,box1)" for a in t.actions)
    nest = t.action_by_name("nest(box1,box2)")
    assert set(t.features[i] for i in nest.pre_pos) == {"loose(box1)", "loose(box2)", "empty(box2)"}


def test_initial_state_and_apply():
    t = task("tables", "p01")
    init = t.init_bits()
    assert set(t.atoms_from_bits(init)) >= {"robot-gripper-empty()"}
    acts = t.applicable(init)
    assert all(a.name == "pick-up" for a in acts)
    nxt = t.apply(init, acts[0])
    assert "robot-gripper-empty()" not in t.atoms_from_bits(nxt)


def test_loading_twice_is_identical():
    a = load_task(*problem_paths("gripper", "p02"))
    b = load_task(*problem_paths("gripper", "p02"))
    assert a.features == b.features
    assert [str(x) for x in a.actions] == [str(x) for x in b.actions]
    assert a.actions == b.actions and a.init == b.init


def test_type_hierarchy_and_constants():
    t = load_task(DATA / "typed_domain.pddl", DATA / "typed_problem.pddl")
    # ?v - vehicle covers truck and car subtypes; the domain constant depot comes first
    assert t.objects[0] == "depot"
    assert "at(t1,depot)" in t.features and "at(c1,depot)" in t.features
    assert "at(p1,depot)" not in t.features  # p1 is a package, not a vehicle
    assert "loaded(p1,t1)" in t.features and "loaded(p1,c1)" not in t.features


BAD_PROBLEMS = {
    "bad_malformed.pddl": r"bad_malformed\.pddl:\d+:\d+: malformed problem",
    "bad_undeclared_object.pddl": r"bad_undeclared_object\.pddl:\d+:\d+: undeclared object 'zz'",
    "bad_undeclared_predicate.pddl": r"bad_undeclared_predicate\.pddl:\d+:\d+: undeclared predicate 'floating'",
    "bad_type_mismatch.pddl": r"bad_type_mismatch\.pddl:\d+:\d+: type mismatch in .*'wood-table' is a table",
    "bad_other_domain.pddl": r"bad_other_domain\.pddl:\d+:\d+: problem is for domain 'gripper'",
    "bad_arity.pddl": r"bad_arity\.pddl:\d+:\d+: predicate 'robot-gripping' takes 1 arguments, got 2",
}


@pytest.mark.parametrize("name,pattern", sorted(BAD_PROBLEMS.items()))
def test_bad_problem_raises_with_location(name, pattern):
    with pytest.raises((PddlError, GroundingError), match=pattern):
        load_task(problem_paths("tables", "p01")[0], DATA / name)


def test_missing_file_raises_input_error():
    with pytest.raises(InputError, match=r"nope\.pddl: problem file not found"):
        load_task(problem_paths("tables", "p01")[0], DATA / "nope.pddl")
    with pytest.raises(InputError, match=r"nope\.pddl: domain file not found"):
        load_task(DATA / "nope.pddl", problem_paths("tables", "p01")[1])


@pytest.mark.parametrize(
    "name,pattern",
    [
        ("unsupported_numeric.pddl", r"unsupported_numeric\.pddl:9:29: action 'wash': numeric effect \(increase \(cost \?x\) 1\) "
                                     r"is not supported: only action costs"),
    ],
)
def test_unsupported_constructs_are_named(name, pattern):
    with pytest.raises(PddlError, match=pattern):
        load_task(DATA / name, DATA / "unsupported_problem.pddl")


@pytest.mark.parametrize(
    "name,actions,n_states",
    [
        # (when (dirty ?x) (clean ?x)): `dirty` is static, so push(a) adds clean(a) unconditionally
        ("unsupported_when.pddl", ["push(a)"], 2),
        # (forall (?y) (dirty ?y)) fails on b: the action never applies
        ("unsupported_forall.pddl", [], 1),
        # (or (dirty ?x) (clean ?x)): go(a) by the static disjunct, go(b) only once clean(b)
        # holds, which nothing reachable makes true (so only the cross product keeps it)
        ("unsupported_or.pddl", ["go(a)", "go(b)"], 2),
    ],
)
def test_adl_constructs_once_refused_now_load(name, actions, n_states):
    from fss_sat import StateSpace

    full = load_task(DATA / name, DATA / "unsupported_problem.pddl", reachable_only=False)
    assert [str(a) for a in full.actions] == actions
    assert StateSpace.build(full).n_states == n_states
    t = load_task(DATA / name, DATA / "unsupported_problem.pddl")
    assert [str(a) for a in t.actions] == [a for a in actions if a != "go(b)" or name != "unsupported_or.pddl"]
    assert StateSpace.build(t).n_states == n_states


def test_unknown_atom_names_the_atom():
    t = task("tables", "p01")
    with pytest.raises(InputError, match=r"unknown atom 'on-table\(spoon,wood-table\)'"):
        t.feature_index("on-table(spoon,wood-table)")


def test_shipped_files_match_generator():
    from fss_sat.problems import shipped_files
    from fss_sat.shipped import domains_root

    root = domains_root()  # the installed package data (the checkout's domains/ when editable); read only
    for rel, text in shipped_files().items():
        assert (root / rel).read_text() == text, f"domains/{rel} is stale: run python -m fss_sat.problems --out domains"
