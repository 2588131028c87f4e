"""PDDL text in (`load_task` takes strings as s3e does) and PDDL text out (`Task.with_init`).

Oracles: loading from a string must ground exactly what loading the file grounds; a problem
written by `with_init` must load back to the same state with the same statics, and differ
from the original file only inside its `(:init ...)` block; the goal check is compared with
the goal atoms read off the problem file by a regular expression.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from conftest import loop_problems, problem_paths, shipped_problems, slow_unless, space, task

from fss_sat import InputError, load_task
from fss_sat.errors import GroundingError, PddlError


def _same_task(a, b) -> None:
    assert a.features == b.features
    assert a.init == b.init
    assert a.static_atoms == b.static_atoms
    assert [str(x) for x in a.actions] == [str(x) for x in b.actions]
    assert [(x.pre_pos, x.pre_neg, x.add, x.delete) for x in a.actions] == [
        (x.pre_pos, x.pre_neg, x.add, x.delete) for x in b.actions
    ]
    assert a.goal == b.goal


@pytest.mark.parametrize("domain,problem", loop_problems(shipped_problems()))
def test_text_loads_exactly_like_the_file(domain, problem):
    dpath, ppath = problem_paths(domain, problem)
    from_text = load_task(Path(dpath).read_text(), Path(ppath).read_text())
    _same_task(from_text, task(domain, problem))
    assert from_text.domain_path == "<domain string>" and from_text.problem_path == "<problem string>"
    # a shipped name with a problem text, and a domain text with a problem path
    _same_task(load_task(domain, Path(ppath).read_text()), from_text)
    _same_task(load_task(Path(dpath).read_text(), ppath), from_text)


DOMAIN = """(define (domain lamp)
  (:requirements :strips)
  (:predicates (on ?x) (wired ?x))
  (:action switch :parameters (?x) :precondition (and (wired ?x) (not (on ?x))) :effect (on ?x)))
"""


def test_errors_in_text_name_the_string_line_and_column():
    bad = DOMAIN.replace("(on ?x)))", "(on ?x))")
    with pytest.raises(PddlError, match=r"^<domain string>:\d+:\d+: malformed domain"):
        load_task(bad, "(define (problem p) (:domain lamp) (:objects a) (:init) (:goal (on a)))")
    with pytest.raises(GroundingError, match=r"^<problem string>:3:11: undeclared object 'b' in on\(b\)"):
        load_task(DOMAIN, "(define (problem p) (:domain lamp)\n  (:objects a)\n  (:init (on b))\n  (:goal (on a)))")
    with pytest.raises(InputError, match="unknown domain 'x{57}\\.\\.\\.'"):
        load_task("x" * 5000, "p01")  # neither text, nor a file (the name is too long), nor shipped


def test_a_one_line_text_and_a_leading_comment_are_text():
    one_line = DOMAIN.replace("\n", " ")
    t = load_task(one_line, "; a lamp\n(define (problem p) (:domain lamp) (:objects a b) (:init (wired a)) (:goal (on a)))")
    assert t.features == ("on(a)", "on(b)")
    assert t.goal_satisfied({"on(a)": True, "on(b)": False})
    assert not t.goal_satisfied({"on(a)": False, "on(b)": True})


def _outside_init(text: str) -> str:
    return re.sub(r"\(:init.*?\n  \)", "(:init)", text, count=1, flags=re.S)


@pytest.mark.parametrize("domain,problem", slow_unless([("hanoi", "p03"), ("tables", "p02"), ("blocksworld", "p03"), ("gripper", "p01")],
                                                     [("hanoi", "p03"), ("tables", "p02")]))
def test_with_init_round_trips_every_reachable_state(domain, problem):
    t = task(domain, problem)
    M = space(domain, problem).bit_matrix()
    rng = np.random.default_rng(0)
    original = Path(t.problem_path).read_text()
    for row in M[rng.choice(len(M), size=min(25, len(M)), replace=False)]:
        text = t.with_init(row)
        assert text == t.with_init({f: bool(v) for f, v in zip(t.features, row)})  # byte-stable, dict or row
        back = load_task(t.domain_text, text)
        np.testing.assert_array_equal(back.init_bits(), row)
        assert back.static_atoms == t.static_atoms
        assert back.features == t.features
        # only the :init block differs from the problem file
        init_start = original.index("(:init")
        assert text[:init_start] == original[:init_start]
        goal_start = original.index("(:goal")
        assert text.endswith(original[goal_start - 2 :])
        # the init block lists statics, then the true features in canonical order
        listed = re.findall(r"^    \((.*)\)$", text[init_start : text.index("(:goal")], flags=re.M)
        names = [f"{a.split()[0]}({','.join(a.split()[1:])})" for a in listed]
        statics = [str(a) for a in t.static_init]
        assert names == statics + list(t.atoms_from_bits(row))


def test_with_init_keeps_statics_that_a_state_dict_repeats():
    t = task("hanoi", "p03")
    state = {f: bool(v) for f, v in zip(t.features, t.init_bits())}
    state["smaller(peg1,d1)"] = True  # a static atom: accepted and ignored, the problem keeps its own
    state["smaller(d1,d2)"] = False
    assert t.with_init(state) == t.with_init(t.init_bits())
    assert "(smaller peg1 d1)" in t.with_init(state)


def _goal_atoms(text: str) -> list[str]:
    goal = text[text.index("(:goal") :]
    return [f"{m.split()[0]}({','.join(m.split()[1:])})" for m in re.findall(r"\(([a-z][\w-]*(?: [\w-]+)*)\)", goal)]


@pytest.mark.parametrize("domain,problem", [(d, p) for d, p in shipped_problems() if p in ("p01", "p02", "p03")])
def test_goal_satisfied_matches_the_goal_atoms_of_the_file(domain, problem):
    t = task(domain, problem)
    wanted = [a for a in _goal_atoms(Path(t.problem_path).read_text()) if a in t.index]
    assert wanted, "every shipped goal names fluent atoms"
    M = space(domain, problem).bit_matrix()
    expected = M[:, [t.index[a] for a in wanted]].all(axis=1)
    got = np.array([t.goal_satisfied(row) for row in M])
    np.testing.assert_array_equal(got, expected)
    assert expected.any(), "the goal is reachable"


def test_state_errors_name_the_atom():
    t = task("tables", "p01")
    full = {f: False for f in t.features}
    with pytest.raises(InputError, match=r"state gives no value for '.*' \(1 feature\(s\) of tables/tables-3x3 missing\)"):
        t.with_init({k: v for k, v in list(full.items())[1:]})
    with pytest.raises(InputError, match="unknown atom 'flies\\(x\\)'"):
        t.with_init({**full, "flies(x)": True})
    with pytest.raises(InputError, match="atom 'robot-gripper-empty\\(\\)': state value 0.7 is not true or false"):
        t.with_init({**full, "robot-gripper-empty()": 0.7})
    with pytest.raises(InputError, match="state has shape \\(2,\\)"):
        t.goal_satisfied(np.zeros(2, dtype=bool))
    with pytest.raises(InputError, match="values other than 0 and 1"):
        t.with_init(np.full(t.n_features, 2))


def test_a_disjunctive_goal_is_exact_and_an_ungrounded_quantifier_is_refused_with_the_reason():
    from dataclasses import replace

    from pddl.logic import Predicate, variables
    from pddl.logic.base import ForallCondition

    from fss_sat.domain.goal import goal_of

    t = load_task(DOMAIN, "(define (problem p) (:domain lamp) (:requirements :disjunctive-preconditions) (:objects a b)"
                          " (:init (wired a)) (:goal (or (on a) (and (on b) (wired b)) (imply (wired a) (not (on b))))))")
    # (wired b) is static and false: the goal is on(a) or not on(b)
    for on_a, on_b in [(False, False), (False, True), (True, False), (True, True)]:
        assert t.goal_satisfied({"on(a)": on_a, "on(b)": on_b}) == (on_a or not on_b)
    # goal_of reads the formula alone: a quantifier needs the objects (load_task grounds it)
    (x,) = variables("x")
    goal = goal_of(ForallCondition(Predicate("on", x), [x]), {a: i for i, a in enumerate(t.atoms)}, t.static_atoms)
    assert goal.unsupported.startswith("the goal uses ForallCondition")
    with pytest.raises(InputError, match="<problem string>: the goal uses ForallCondition .* grounding over the objects"):
        replace(t, goal_spec=goal).goal_satisfied({"on(a)": True, "on(b)": True})


def test_static_goal_literals_are_decided_at_load():
    dom = DOMAIN
    t = load_task(dom, "(define (problem p) (:domain lamp) (:objects a) (:init (wired a)) (:goal (and (on a) (not (wired a)))))")
    assert not t.goal_satisfied({"on(a)": True})
    t = load_task(dom, "(define (problem p) (:domain lamp) (:objects a) (:init (wired a)) (:goal (and (on a) (wired a))))")
    assert t.goal_satisfied({"on(a)": True})


@pytest.mark.slow
def test_sample_pddl_out_writes_one_planner_ready_problem_per_frame(tmp):
    from conftest import run_cli

    from fss_sat.io import read_states, write_probabilities

    t = task("blocksworld", "p03")
    M = space("blocksworld", "p03").bit_matrix()
    truth = M[[0, 3, 7, 11]]
    P = np.where(truth, 0.8, 0.2)
    P[1, 0] = 0.9  # an invalid threshold state; the MaxSAT state is valid
    probs = tmp / "p.csv"
    write_probabilities(t, P, probs)
    out = tmp / "pddl"
    r = run_cli("sample", *problem_paths("blocksworld", "p03"), "--probs", str(probs), "-o", str(tmp / "s.csv"),
                "--pddl-out", str(out))
    assert r.returncode == 0, r.stderr
    states = read_states(t, tmp / "s.csv")
    files = sorted(out.glob("frame-*.pddl"))
    assert [f.name for f in files] == [f"frame-{i}.pddl" for i in range(4)]  # the CSV frame labels
    assert (out / "domain.pddl").read_text() == t.domain_text
    for f, row in zip(files, states):
        assert f.read_text() == t.with_init(row)
        np.testing.assert_array_equal(load_task(out / "domain.pddl", f).init_bits(), row)
    (tmp / "file").write_text("")
    r = run_cli("sample", *problem_paths("blocksworld", "p03"), "--probs", str(probs), "--pddl-out", str(tmp / "file"))
    assert r.returncode == 2 and r.stderr.strip() == f"error: {tmp / 'file'}: --pddl-out must be a folder, found a file"


def test_problem_file_names_use_safe_unique_labels_else_rows():
    from fss_sat.io import problem_file_names

    assert problem_file_names(2, ["a1", "b.2"]) == ["frame-a1.pddl", "frame-b.2.pddl"]
    assert problem_file_names(2, ["x", "x"]) == ["frame-0000.pddl", "frame-0001.pddl"]
    assert problem_file_names(2, ["../up", "ok"]) == ["frame-0000.pddl", "frame-0001.pddl"]
    assert problem_file_names(12345)[-1] == "frame-12344.pddl"
