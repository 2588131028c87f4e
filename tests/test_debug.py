"""Domain-constraint debugging (`fss_sat.debug`, `fss-sat explain`, `fss-sat check`) against BFS."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from conftest import DATA, loop_problems, problem_paths, run_cli, shipped_problems, space, task

from fss_sat import load_task
from fss_sat.compiled import CompileConfig
from fss_sat.constraints.derive import derive_constraints
from fss_sat.debug import check, explain, literal_core, violated_rows
from fss_sat.errors import InputError
from fss_sat.io import write_states

EXPLAIN_KEYS = {"valid", "check", "wrong_atoms", "violated", "min_flips", "mus"}
CHECK_KEYS = {
    "sound", "complete", "n_models", "n_reachable", "model_count_capped", "spurious_example",
    "dead_atoms", "constant_atoms", "rules", "observed_violations",
}
BUGGY = (str(DATA / "buggy_blocksworld.pddl"), str(DATA / "buggy_blocksworld_p03.pddl"))
CYCLE = ["on(a,b)", "on(b,c)", "on(c,a)", "handempty()"]


LARGE = [("blocksworld", "p08"), ("tables", "p05")]  # beyond BFS here: checked against the constraints
ENUMERABLE = [dp for dp in shipped_problems() if dp not in LARGE]


def _enumerable(domain: str, problem: str):
    return space(domain, problem)


def _one_bad_flip(t, s) -> tuple[np.ndarray, int]:
    """A reachable state and a feature whose flip makes it unreachable (live atoms first)."""
    M = s.bit_matrix()
    dead = ~M.any(axis=0)
    for k in (len(s) // 2, 0, len(s) - 1):
        base = M[k]
        flips = np.tile(base, (t.n_features, 1))
        flips[np.arange(t.n_features), np.arange(t.n_features)] ^= True
        bad = ~s.contains_many(flips)
        for i in [*np.flatnonzero(bad & ~dead), *np.flatnonzero(bad & dead)]:
            return base, int(i)
    raise AssertionError("every single flip of the sampled states is reachable")


@pytest.mark.parametrize("domain,problem", loop_problems(ENUMERABLE))
def test_single_flip_is_explained_and_repaired_by_one_flip(domain, problem):
    s = _enumerable(domain, problem)
    t = task(domain, problem)
    base, i = _one_bad_flip(t, s)
    state = base.copy()
    state[i] ^= True
    ex = explain(t, state)
    assert ex.check == "bfs" and not ex.valid and not ex.satisfies_constraints
    assert ex.violated, "an unreachable state must break some (complete) constraint"
    assert all(v.rule and v.source and v.atoms for v in ex.violated)
    assert len(ex.min_flips) == 1
    fixed = state.copy()
    fixed[t.feature_index(ex.min_flips[0])] ^= True
    assert s.contains(fixed) and ex.flipped_reachable is True and ex.nearest_reachable_flips is None
    assert set(ex.flipped_state) == set(t.atoms_from_bits(fixed))
    # the core is a real conflict: some constraint plus literals that agree with the state
    kinds = {m.kind for m in ex.mus}
    assert kinds == {"constraint", "state"}
    for m in ex.mus:
        if m.kind == "state":
            assert bool(state[t.feature_index(m.atoms[0])]) == m.value
    assert set(ex.to_json()) == EXPLAIN_KEYS


@pytest.mark.parametrize("domain,problem", LARGE)
def test_single_flip_on_large_problems_is_explained_against_the_constraints(domain, problem):
    """Too large for BFS: a random-walk state (reachable by construction) with one flip that
    breaks a constraint; one flip must repair it to a constraint-satisfying state."""
    from fss_sat.encode import compile_task
    from fss_sat.evaluation.trajectories import random_walk

    t = task(domain, problem)
    enc = compile_task(t, rules="static,invariants,cycles")
    base = random_walk(t, 30, random_state=0).states[-1]
    i = next(i for i in range(t.n_features) if not enc.satisfies(np.where(np.arange(t.n_features) == i, ~base, base)))
    state = base.copy()
    state[i] ^= True
    ex = explain(t, state, rules="static,invariants,cycles", max_states=1000)
    assert ex.check == "constraints" and not ex.valid and ex.violated
    assert len(ex.min_flips) == 1
    fixed = state.copy()
    fixed[t.feature_index(ex.min_flips[0])] ^= True
    assert enc.satisfies(fixed)


def test_valid_state_has_nothing_to_explain():
    t = task("blocksworld", "p03")
    ex = explain(t, t.atoms_from_bits(t.init_bits()))
    assert ex.valid and ex.check == "bfs" and ex.satisfies_constraints
    assert ex.violated == () and ex.min_flips == () and ex.mus == ()
    assert ex.to_json() == {"valid": True, "check": "bfs", "wrong_atoms": [], "violated": [], "min_flips": [], "mus": []}


def test_cyclic_state_is_explained_by_the_cycle_rule_only():
    t = task("blocksworld", "p03")
    ex = explain(t, CYCLE)
    assert not ex.valid
    assert [v.rule for v in ex.violated] == ["acyclic(on)"]  # every invariant holds
    (v,) = ex.violated
    assert set(v.atoms) == {"on(a,b)", "on(b,c)", "on(c,a)"}
    nodes = re.search(r"cycle ((?:\w+ → )+\w+)", v.source).group(1).split(" → ")
    assert nodes[0] == nodes[-1] and len(nodes) == 4
    assert set(zip(nodes, nodes[1:])) == {("a", "b"), ("b", "c"), ("c", "a")}
    # repairing a 3-cycle: lift one block off (edge false, block on table, its support clear)
    assert len(ex.min_flips) == 3 and ex.flipped_reachable is True
    core = {m.atoms[0] for m in ex.mus if m.kind == "state"}
    assert core == {"on(a,b)", "on(b,c)", "on(c,a)"}
    assert [m.rule for m in ex.mus if m.kind == "constraint"] == ["acyclic(on)"]


def test_explain_accepts_atoms_string_and_bool_row_alike():
    t = task("blocksworld", "p03")
    a = explain(t, CYCLE).to_json()
    assert explain(t, " ".join(CYCLE)).to_json() == a
    assert explain(t, t.bits_from_atoms(CYCLE)).to_json() == a
    assert explain(t, [bool(x) for x in t.bits_from_atoms(CYCLE)]).to_json() == a
    with pytest.raises(InputError, match="unknown atom 'floating\\(a\\)'"):
        explain(t, ["on(a,b)", "floating(a)"])
    with pytest.raises(InputError, match="shape"):
        explain(t, [True, False])


def test_explain_without_bfs_uses_the_constraints():
    t = task("blocksworld", "p04")
    ex = explain(t, ["on(a,b)", "holding(a)", "handempty()"], max_states=10)
    assert ex.check == "constraints" and not ex.valid and ex.flipped_reachable is None
    assert "invariant" in {v.rule for v in ex.violated}
    assert set(ex.to_json()) == EXPLAIN_KEYS


def test_incomplete_constraints_report_the_unreachable_repair():
    """With static + invariants only, a 2-cycle's repair may be a model no action reaches."""
    t = task("blocksworld", "p04")
    cons = derive_constraints(t, rules="static,invariants")
    ex = explain(t, ["on(a,b)", "on(b,a)", "ontable(c)", "ontable(d)", "clear(c)", "clear(d)", "handempty()"],
                 constraints=cons)
    assert ex.satisfies_constraints and not ex.valid and ex.violated == () and ex.min_flips == ()
    assert ex.flipped_reachable is False and ex.nearest_reachable_flips
    M = space("blocksworld", "p04").bit_matrix()
    bits = t.bits_from_atoms(ex.state)
    assert len(ex.nearest_reachable_flips) == int((M != bits).sum(axis=1).min())


# ---------------------------------------------------------------- check


def test_completeness_agrees_with_the_issue3_model_counts():
    t = task("blocksworld", "p04")
    rep = check(t)
    assert (rep.n_models, rep.n_reachable, rep.model_count_capped) == (125, 125, False)
    assert rep.sound is True and rep.complete is True and rep.spurious_example is None
    assert rep.dead_atoms == ("on(a,a)", "on(b,b)", "on(c,c)", "on(d,d)") and rep.atoms_from == "bfs"
    assert rep.constant_atoms == ()
    assert set(rep.to_json()) == CHECK_KEYS

    weak = check(t, rules="static,invariants")
    assert (weak.n_models, weak.n_reachable, weak.complete, weak.sound) == (345, 125, False, True)
    assert dict(weak.rules) == {"invariant": 135}
    ex = weak.spurious_example
    M = space("blocksworld", "p04").bit_matrix()
    model = t.bits_from_atoms(ex.atoms)
    assert not space("blocksworld", "p04").contains(model)
    core = [t.feature_index(a) for a in ex.core]
    assert ex.core and all(not a.startswith("not ") for a in ex.core)  # true atoms suffice here
    assert not M[:, core].all(axis=1).any()  # no reachable state contains the core
    for j in range(len(core)):  # and it is subset-minimal
        rest = core[:j] + core[j + 1 :]
        assert M[:, rest].all(axis=1).any()


def test_literal_core_handles_spurious_models_that_only_lack_atoms():
    t = task("blocksworld", "p03")
    M = space("blocksworld", "p03").bit_matrix()
    model = M[0].copy()
    model[t.feature_index("handempty()")] = False  # a hand neither empty nor holding
    assert not model[[t.feature_index(f"holding({b})") for b in "abc"]].any()
    core = literal_core(t, model, M)
    assert any(c.startswith("not ") for c in core)
    agree = np.ones(M.shape[0], dtype=bool)
    for c in core:
        neg = c.startswith("not ")
        col = M[:, t.feature_index(c[4:] if neg else c)]
        agree &= ~col if neg else col
    assert not agree.any()


def test_check_flags_exactly_the_invalid_observed_rows(tmp_path):
    t = task("blocksworld", "p03")
    s = space("blocksworld", "p03")
    M = s.bit_matrix()
    bad = [
        t.bits_from_atoms(CYCLE),
        t.bits_from_atoms(["on(a,b)", "holding(a)", "ontable(b)", "ontable(c)", "clear(a)", "clear(c)"]),
        np.zeros(t.n_features, dtype=bool),
        t.bits_from_atoms(["on(a,a)", "ontable(b)", "ontable(c)", "clear(b)", "clear(c)", "handempty()"]),
    ]
    rows = [M[0], bad[0], M[5], M[21], bad[1], bad[2], M[10], bad[3]]
    invalid = {1, 4, 5, 7}
    path = tmp_path / "observed.csv"
    write_states(t, np.array(rows), path)

    r = run_cli("check", *problem_paths("blocksworld", "p03"), "--states", str(path), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == CHECK_KEYS
    assert {v["row"] for v in out["observed_violations"]} == invalid
    assert all(set(v) == {"row", "violated"} and v["violated"] for v in out["observed_violations"])
    assert out["sound"] is False and out["complete"] is True and out["n_reachable"] == 22
    by_row = {v["row"]: v["violated"] for v in out["observed_violations"]}
    assert any(x.startswith("acyclic(on): cycle") for x in by_row[1])
    assert any("{on(?x,?y), ontable(?x), holding(?x)} for ?x=a" in x for x in by_row[4])

    rep = check(t, observed=np.array(rows))
    assert [v.row for v in rep.observed_violations] == sorted(invalid)
    assert rep.n_unsound_reachable == 0 and rep.n_observed == len(rows)

    human = run_cli("check", *problem_paths("blocksworld", "p03"), "--states", str(path))
    assert human.returncode == 0 and "observed rows that disagree" in human.stdout


def test_violated_rows_matches_constraint_holds():
    t = task("blocksworld", "p04")
    cons = derive_constraints(t)
    rng = np.random.default_rng(0)
    X = np.vstack([space("blocksworld", "p04").bit_matrix()[:40], rng.random((200, t.n_features)) < 0.15])
    V = violated_rows(t, cons, X)
    for r in range(X.shape[0]):
        true = frozenset(t.atoms_from_bits(X[r]))
        assert [not c.holds(true) for c in cons] == V[r].tolist()


def test_check_without_bfs_and_with_a_model_cap():
    t = task("blocksworld", "p04")
    rep = check(t, max_states=10)
    assert rep.n_reachable is None and rep.complete is None and rep.sound is None
    assert rep.atoms_from == "constraints" and rep.dead_atoms == ("on(a,a)", "on(b,b)", "on(c,c)", "on(d,d)")
    exact = check(t, model_cap=50)  # the diagram fits its budget: an exact count, the cap unused
    assert (exact.n_models, exact.model_count_capped, exact.complete) == (125, False, True)
    tiny = CompileConfig(max_nodes=1)  # past the budget: blocking clauses, stopping at the cap
    capped = check(t, model_cap=50, compile_config=tiny)
    assert capped.model_count_capped and capped.n_models == 50 and capped.complete is None
    weak = check(t, rules="static,invariants", model_cap=200, compile_config=tiny)  # 200 < 345: a spurious one still shows
    assert weak.model_count_capped and weak.complete is False and weak.spurious_example is not None
    uncapped = check(t, rules="static,invariants", compile_config=tiny)
    assert (uncapped.n_models, uncapped.model_count_capped, uncapped.complete) == (345, False, False)


def test_check_is_deterministic():
    t = task("hanoi", "p03")
    assert check(t).to_json() == check(t).to_json()
    assert check(t).constant_atoms  # the biggest disk never leaves its peg
    ex = explain(t, t.features[:3])
    assert ex.to_json() == explain(t, t.features[:3]).to_json()


# ---------------------------------------------------------------- CLI


def test_explain_cli_json_and_human():
    paths = problem_paths("blocksworld", "p03")
    r = run_cli("explain", *paths, "--state", " ".join(CYCLE), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == EXPLAIN_KEYS
    assert out["valid"] is False and out["check"] == "bfs"
    assert all(set(v) == {"rule", "source", "atoms"} for v in out["violated"])
    assert all(isinstance(a, str) for a in out["min_flips"]) and len(out["min_flips"]) == 3
    assert {m["kind"] for m in out["mus"]} == {"constraint", "state"}
    h = run_cli("explain", *paths, "--state", " ".join(CYCLE))
    assert h.returncode == 0 and "violated constraints" in h.stdout and "a → b → c → a" in h.stdout


@pytest.mark.slow
def test_explain_cli_state_file_row(tmp_path):
    t = task("blocksworld", "p03")
    path = tmp_path / "s.csv"
    write_states(t, np.array([t.init_bits(), t.bits_from_atoms(CYCLE)]), path)
    paths = problem_paths("blocksworld", "p03")
    r = run_cli("explain", *paths, "--state-file", str(path), "--row", "1", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["violated"][0]["rule"] == "acyclic(on)"
    r = run_cli("explain", *paths, "--state-file", str(path), "--row", "0", "--json")
    assert json.loads(r.stdout)["valid"] is True


def _bad_state_file(tmp_path):
    t = task("blocksworld", "p03")
    header, row = write_states(t, np.array([t.init_bits()])).splitlines()
    text = f"{header}\n2{row[1:]}\n"  # a state value that is not 0 or 1
    p = tmp_path / "bad.csv"
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "args,needle",
    [
        (["explain", "--state", "on(a,b) floating(a)"], "unknown atom 'floating(a)'"),
        (["explain", "--state", "on(a, b)"], "without inner spaces"),
        (["explain", "--state-file", "BAD"], "is not 0 or 1"),
        (["explain", "--state-file", "GOOD", "--row", "3"], "--row 3 is out of range"),
        (["explain", "--state-file", "GOOD"], "choose one with --row"),
        (["explain", "--state", "handempty()", "--row", "0"], "--row needs --state-file"),
        (["explain"], "exactly one of --state or --state-file"),
        (["explain", "--state", "handempty()", "--row", "x"], "invalid int value"),
        (["check", "--states", "BAD"], "is not 0 or 1"),
        (["check", "--states", "MISSING"], "states file not found"),
        (["check", "--max-states", "0"], "--max-states must be positive"),
    ],
)
def test_bad_input_exits_2_with_one_error_line(tmp_path, args, needle):
    t = task("blocksworld", "p03")
    good = tmp_path / "good.csv"
    write_states(t, np.array([t.init_bits(), t.bits_from_atoms(CYCLE)]), good)
    subs = {"BAD": str(_bad_state_file(tmp_path)), "GOOD": str(good), "MISSING": str(tmp_path / "nope.csv")}
    argv = [args[0], *problem_paths("blocksworld", "p03"), *(subs.get(a, a) for a in args[1:])]
    r = run_cli(*argv)
    assert r.returncode == 2, r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


# ---------------------------------------------------------------- the buggy domain of the README walk-through


@pytest.mark.slow
def test_buggy_stack_is_exposed_by_check_and_explain():
    """`stack` forgets `(not (holding ?x))`: the hand invariants vanish, the space explodes,
    and ground-truth states from the real domain are unreachable in the model."""
    bug = load_task(*BUGGY)
    real = task("blocksworld", "p03")
    assert bug.features == real.features
    observed = space("blocksworld", "p03").bit_matrix()
    rep = check(bug, observed=observed, model_cap=1_000)
    assert rep.n_reachable == 151_932  # 22 in the real domain
    assert dict(rep.rules) == {}  # every invariant, the acyclicity of on and every mutex are lost
    assert rep.dead_atoms == () and "on(a,a)" not in rep.dead_atoms  # stack(a,a) is reachable
    assert rep.sound is False and rep.complete is False
    on_cols = [i for i, f in enumerate(real.features) if f.startswith("on(")]
    stacked = set(np.flatnonzero(observed[:, on_cols].any(axis=1)).tolist())
    assert {v.row for v in rep.observed_violations} == stacked and len(stacked) == 18
    only_bfs = ("bfs: satisfies every constraint but is not reachable from :init",)
    assert all(v.violated == only_bfs for v in rep.observed_violations)
    assert set(rep.to_json()) == CHECK_KEYS
    # the real domain's constraints reject the impossible state that the buggy model reaches
    impossible = ["on(a,b)", "holding(a)", "clear(a)", "handempty()", "ontable(b)", "ontable(c)", "clear(c)"]
    assert explain(bug, impossible).valid
    assert "{on(?x,?y), ontable(?x), holding(?x)} for ?x=a" in {v.source for v in explain(real, impossible).violated}
    # and a real stacked state is one `holding(a)` away from what the buggy model can reach
    ex = explain(bug, ["on(a,b)", "ontable(b)", "ontable(c)", "clear(a)", "clear(c)", "handempty()"])
    assert not ex.valid and ex.satisfies_constraints and ex.nearest_reachable_flips == ("holding(a)",)


@pytest.mark.slow
def test_buggy_walkthrough_cli():
    r = run_cli("explain", *BUGGY, "--state", "on(a,b) ontable(b) ontable(c) clear(a) clear(c) handempty()")
    assert r.returncode == 0, r.stderr
    assert "INVALID" in r.stdout and "holding(a)" in r.stdout and "incomplete" in r.stdout


# ---------------------------------------------------------------- static and derived atoms in the given state


def test_explain_judges_static_atoms_it_is_given():
    """hanoi p03: the init plus `smaller(d1,d3)`, false in :init, is INVALID with that reason."""
    from fss_sat.debug import explain

    t = task("hanoi", "p03")
    init = list(t.atoms_from_bits(t.init_bits()))
    ex = explain(t, [*init, "smaller(d1,d3)"])
    assert not ex.valid and ex.features_valid
    assert "smaller(d1,d3): static atom false in :init" in ex.wrong_atoms
    statics = [str(a) for a in sorted(t.static_atoms, key=str)]
    assert explain(t, [*init, *statics]).valid  # every true static atom, none false
    short = explain(t, [*init, *statics[1:]])
    assert not short.valid and short.wrong_atoms == (f"{statics[0]}: static atom true in :init and missing",)
    assert explain(t, init).valid  # no static atom named: statics come from :init
    assert explain(t, t.init_bits()).valid


def test_explain_judges_derived_atoms_against_their_rules(tmp_path):
    from test_normalise import DERIVED_GOAL_DOMAIN, DERIVED_GOAL_PROBLEM

    from fss_sat import load_task
    from fss_sat.debug import explain

    (tmp_path / "d.pddl").write_text(DERIVED_GOAL_DOMAIN)
    (tmp_path / "p.pddl").write_text(DERIVED_GOAL_PROBLEM)
    t = load_task(tmp_path / "d.pddl", tmp_path / "p.pddl")  # lit(x) is derived from on(x)
    assert explain(t, ["on(a)", "lit(a)"]).valid
    wrong = explain(t, ["on(a)", "lit(b)"])
    assert not wrong.valid
    assert wrong.wrong_atoms == ("lit(b): derived atom false in this state by its rules",
                                 "lit(a): derived atom true in this state by its rules and missing")
    with pytest.raises(InputError, match="unknown atom"):
        explain(t, ["on(a)", "shines(a)"])
