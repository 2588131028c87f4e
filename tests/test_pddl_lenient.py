"""PDDL that Fast Downward or unified-planning read and fss_sat now reads too (issue 15, parts 2 and 5).

Oracles: a lenient file loads with the named warnings into the same task as the file written
by the book (flags declared, sections in order); `strict=True` and `--strict` refuse it with
the old message; Fast Downward's translator and unified-planning's `PDDLReader` accept (or
refuse) each file as the warning says; a quantified or disjunctive goal is checked against a
recursive evaluation of the `pddl` formula on every reachable state.
"""

from __future__ import annotations

import itertools
import re
import subprocess
import sys
import threading
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA, problem_paths, run_cli, slow_unless

from fss_sat import StateSpace, load_task
from fss_sat.errors import GroundingError, PddlError, PddlWarning

LENIENT = DATA / "lenient"
BW_DOMAIN, BW_P03 = (Path(p) for p in problem_paths("blocksworld", "p03"))
HANOI_DOMAIN, HANOI_P03 = (Path(p) for p in problem_paths("hanoi", "p03"))


def _same_task(a, b) -> None:
    assert (a.features, a.init, a.static_atoms, a.objects, dict(a.object_types), dict(a.types)) == (
        b.features, b.init, b.static_atoms, b.objects, dict(b.object_types), dict(b.types)
    )
    assert a.predicates == b.predicates and a.schemas == b.schemas
    assert a.actions == b.actions
    assert a.goal == b.goal and a.static_init == b.static_init


def _load_quietly(domain, problem, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the reference files load without a warning
        return load_task(domain, problem, **kw)


def _warning_texts(record) -> list[str]:
    return [str(w.message) for w in record if issubclass(w.category, PddlWarning)]


# (domain, problem, reference domain, reference problem, warnings in order, strict error)
BW_OR_GOAL = "(:goal (or (holding a) (and (on a b) (clear c))))"
CASES = {
    "adl without flags": (
        LENIENT / "rooms_domain.pddl", LENIENT / "rooms_problem.pddl",
        LENIENT / "rooms_domain_declared.pddl", LENIENT / "rooms_problem.pddl",
        [r"rooms_domain\.pddl:8:25: uses :negative-preconditions without declaring it in :requirements$",
         r"rooms_domain\.pddl:9:27: uses :conditional-effects without declaring it in :requirements$",
         r"rooms_domain\.pddl:12:20: uses :disjunctive-preconditions without declaring it in :requirements$",
         r"rooms_domain\.pddl:12:32: uses :existential-preconditions without declaring it in :requirements$",
         r"rooms_domain\.pddl:16:20: uses :universal-preconditions without declaring it in :requirements$"],
        # the pddl package's own check (it reads the inner `exists` before the `or`), as before issue 15
        r"rooms_domain\.pddl:12:31: invalid domain: Missing PDDL requirement, :existential-preconditions not found\.$",
    ),
    "types without :typing": (
        LENIENT / "bw_no_typing_domain.pddl", BW_P03, BW_DOMAIN, BW_P03,
        [r"bw_no_typing_domain\.pddl:4:3: uses :typing without declaring it in :requirements$"],
        r"bw_no_typing_domain\.pddl:\d+:\d+: invalid domain: typing requirement is not specified, but the following types were used",
    ),
    "domain sections out of order": (
        LENIENT / "bw_domain_reordered.pddl", BW_P03, BW_DOMAIN, BW_P03,
        [r"bw_domain_reordered\.pddl:9:3: \(:types \.\.\.\) comes after \(:predicates \.\.\.\), out of the PDDL order "
         r":requirements, :types, :constants, :predicates, :functions; read as if in that order "
         r"\(Fast Downward accepts this order too, unified-planning refuses it\)$"],
        r"bw_domain_reordered\.pddl:9:3: malformed domain: \(:types \.\.\.\) comes after \(:predicates \.\.\.\)",
    ),
    ":init before :objects": (
        BW_DOMAIN, LENIENT / "bw_p03_init_first.pddl", BW_DOMAIN, BW_P03,
        [r"bw_p03_init_first\.pddl:12:3: \(:objects \.\.\.\) comes after \(:init \.\.\.\), out of the PDDL order "
         r":domain, :requirements, :objects, :init, :goal, :metric; read as if in that order "
         r"\(Fast Downward and unified-planning refuse this order\)$"],
        r"bw_p03_init_first\.pddl:12:3: malformed problem: \(:objects \.\.\.\) comes after \(:init \.\.\.\)",
    ),
    ":goal before :init": (
        BW_DOMAIN, LENIENT / "bw_p03_goal_first.pddl", BW_DOMAIN, BW_P03,
        [r"bw_p03_goal_first\.pddl:11:3: \(:init \.\.\.\) comes after \(:goal \.\.\.\)"],
        r"bw_p03_goal_first\.pddl:11:3: malformed problem: \(:init \.\.\.\) comes after \(:goal \.\.\.\)",
    ),
    ":requirements after :objects, :domain last": (
        BW_DOMAIN, LENIENT / "bw_p03_requirements_late.pddl", BW_DOMAIN, LENIENT / "bw_p03_requirements.pddl",
        [r"bw_p03_requirements_late\.pddl:5:3: \(:requirements \.\.\.\) comes after \(:objects \.\.\.\)"],  # one per file
        r"bw_p03_requirements_late\.pddl:5:3: malformed problem: \(:requirements \.\.\.\) comes after",
    ),
    "or in a goal without its flag": (
        BW_DOMAIN, "goal_or.pddl", BW_DOMAIN, "goal_or_declared.pddl",
        [r"goal_or\.pddl:13:11: uses :disjunctive-preconditions without declaring it in :requirements$"],
        r"goal_or\.pddl:13:\d+: invalid problem: Missing PDDL requirement, :disjunctive-preconditions not found\.$",
    ),
}


def _materialise(tmp_path: Path, name: str | Path) -> Path:
    """Data files as they are; the or-goal problems are blocksworld p03 with another goal."""
    if isinstance(name, Path):
        return name
    text = BW_P03.read_text()
    text = text[: text.index("  (:goal")] + "  " + BW_OR_GOAL + ")\n"
    if name == "goal_or_declared.pddl":
        text = text.replace("  (:objects", "  (:requirements :disjunctive-preconditions)\n  (:objects")
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("case", CASES)
def test_a_lenient_file_loads_with_its_warnings_into_the_task_of_the_file_by_the_book(tmp_path, case):
    d, p, rd, rp, expected, _ = CASES[case]
    d, p, rd, rp = (_materialise(tmp_path, x) for x in (d, p, rd, rp))
    reference = _load_quietly(rd, rp)
    with pytest.warns(PddlWarning) as record:
        task = load_task(d, p)
    got = _warning_texts(record)
    assert len(got) == len(expected), got
    for text, pattern in zip(got, expected):
        assert re.search(pattern, text), (text, pattern)
    _same_task(task, reference)
    assert StateSpace.build(task).n_states == StateSpace.build(reference).n_states


@pytest.mark.parametrize("case", CASES)
def test_strict_refuses_a_lenient_file_with_the_old_message(tmp_path, case):
    d, p, rd, rp, _, pattern = CASES[case]
    d, p, rd, rp = (_materialise(tmp_path, x) for x in (d, p, rd, rp))
    with pytest.raises(PddlError, match=pattern) as info:
        load_task(d, p, strict=True)
    assert "\n" not in str(info.value)
    _same_task(_load_quietly(rd, rp, strict=True), _load_quietly(rd, rp))


def test_strict_names_a_flag_the_pddl_package_does_not_check(tmp_path):
    # the package never checks :negative-preconditions or :conditional-effects: strict does
    text = BW_DOMAIN.read_text().replace(
        ":precondition (and (holding ?x) (clear ?y))", ":precondition (and (holding ?x) (clear ?y) (not (on ?y ?x)))"
    )
    d = tmp_path / "domain.pddl"
    d.write_text(text)
    with pytest.raises(PddlError, match=r"domain\.pddl:29:49: invalid domain: uses :negative-preconditions without declaring it in :requirements$"):
        load_task(d, BW_P03, strict=True)
    with pytest.warns(PddlWarning, match=r"domain\.pddl:29:49: uses :negative-preconditions"):
        assert load_task(d, BW_P03).n_features == 19


def test_a_problem_has_its_domains_flags():
    # declared in the domain, used in the problem: no warning, also under strict (the pddl
    # package checked problems against no flags at all, so this failed before issue 15)
    domain = BW_DOMAIN.read_text().replace("(:requirements :strips :typing)", "(:requirements :adl)")
    text = BW_P03.read_text()
    problem = text[: text.index("  (:goal")] + "  (:goal (forall (?x - block) (or (ontable ?x) (exists (?y - block) (on ?x ?y))))))\n"
    for strict in (False, True):
        t = _load_quietly(domain, problem, strict=strict)
        assert t.goal_satisfied(t.init_bits())


def test_one_warning_per_flag_and_file():
    # the domain uses :typing thrice and the problem's typed objects need it too: one line
    with pytest.warns(PddlWarning) as record:
        load_task(LENIENT / "bw_no_typing_domain.pddl", BW_P03)
    assert len(_warning_texts(record)) == 1


# ---------------------------------------------------------------- what other tools accept


def _fast_downward_accepts(domain: Path, problem: Path, tmp_path: Path) -> bool:
    r = subprocess.run(
        [sys.executable, "-m", "fast_downward.translate", str(domain), str(problem), "--sas-file", str(tmp_path / "out.sas")],
        capture_output=True, text=True, cwd=tmp_path, timeout=300,
    )
    return r.returncode == 0


def _unified_planning_accepts(domain: Path, problem: Path) -> bool:
    from unified_planning.io import PDDLReader

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            PDDLReader().parse_problem(str(domain), str(problem))
    except Exception:
        return False
    return True


# (domain, problem, Fast Downward accepts, unified-planning accepts): as the warnings say
CLAIMS = [
    (LENIENT / "rooms_domain.pddl", LENIENT / "rooms_problem.pddl", True, True),
    (LENIENT / "bw_no_typing_domain.pddl", BW_P03, True, True),
    (BW_DOMAIN, "goal_or.pddl", True, True),
    (LENIENT / "bw_domain_reordered.pddl", BW_P03, True, False),
    (BW_DOMAIN, LENIENT / "bw_p03_init_first.pddl", False, False),
    (BW_DOMAIN, LENIENT / "bw_p03_goal_first.pddl", False, False),
    (BW_DOMAIN, LENIENT / "bw_p03_requirements_late.pddl", False, False),
    (BW_DOMAIN, LENIENT / "bw_p03_digit_names.pddl", True, False),  # read with a warning, see below
]


@pytest.mark.planner
@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem,fd,up", slow_unless(CLAIMS, [CLAIMS[0], CLAIMS[4]]), ids=[f"{Path(str(c[0])).stem}+{Path(str(c[1])).stem}" for c in CLAIMS])
def test_fast_downward_and_unified_planning_read_the_files_as_claimed(tmp_path, domain, problem, fd, up):
    problem = _materialise(tmp_path, problem)
    assert _fast_downward_accepts(domain, problem, tmp_path) == fd
    assert _unified_planning_accepts(domain, problem) == up


def _renamed(task, names: dict[str, str]) -> tuple:
    """What `_same_task` compares, with object names mapped through `names` (others kept)."""
    import re as _re

    def atom(text: str) -> str:
        return _re.sub(r"[^(),]+", lambda m: names.get(m.group(0), m.group(0)), text)

    return (tuple(atom(f) for f in task.features), task.init, tuple(names.get(o, o) for o in task.objects),
            sorted(atom(str(a)) for a in task.static_atoms), [atom(str(a)) for a in task.actions], task.goal)


def test_names_that_start_with_a_digit_load_with_one_warning_and_keep_their_spelling():
    # Fast Downward reads any word as a name; the pddl package holds such names spelled with a
    # prefix that occurs nowhere in the files, and every name fss_sat shows is the source's
    digits = LENIENT / "bw_p03_digit_names.pddl"
    with pytest.warns(PddlWarning) as record:
        task = load_task(BW_DOMAIN, digits)
    assert _warning_texts(record) == [
        f"{digits}:5:5: name '1a' starts with a digit, outside the PDDL BNF; read as a name "
        "(Fast Downward reads it too, unified-planning refuses it)"]
    assert task.objects == ("1a", "2", "10") and "on(1a,2)" in task.features
    lettered = digits.read_text().replace("1a", "xa").replace(" 2", " xb").replace(" 10", " xc")
    reference = _load_quietly(BW_DOMAIN, lettered)
    assert _renamed(task, {"1a": "xa", "2": "xb", "10": "xc"}) == _renamed(reference, {})
    assert StateSpace.build(task).bit_matrix().tolist() == StateSpace.build(reference).bit_matrix().tolist()
    out = task.with_init({f: f in ("on(1a,2)", "clear(1a)", "ontable(2)") for f in task.features})
    assert "    (on 1a 2)\n" in out and "digit_" not in out
    with pytest.raises(PddlError, match=r"bw_p03_digit_names\.pddl:5:5: malformed problem: name '1a' starts with a digit"):
        load_task(BW_DOMAIN, digits, strict=True)


def test_digit_names_everywhere_and_a_name_like_the_prefix_stay_distinct():
    # a predicate, a type, a variable and constants that start with a digit, next to names that
    # look like the package's spelling of them: the prefix grows until it occurs nowhere
    dom = ("(define (domain 2d) (:requirements :strips :typing) (:types 3t) (:constants 4c digit_4c - 3t)\n"
           " (:predicates (2p ?1x - 3t) (digit_2p ?x - 3t))\n"
           " (:action 5go :parameters (?1x - 3t) :precondition (2p ?1x) :effect (and (not (2p ?1x)) (digit_2p ?1x))))")
    prob = "(define (problem 6q) (:domain 2d) (:objects 7o - 3t) (:init (2p 7o) (2p 4c)) (:goal (and (digit_2p 7o) (digit_2p 4c))))"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PddlWarning)
        task = load_task(dom, prob)
    assert (task.domain_name, task.problem_name, dict(task.types)) == ("2d", "6q", {"3t": "object", "object": None})
    assert task.objects == ("4c", "digit_4c", "7o")
    assert task.features == tuple(f"{p}({o})" for p in ("2p", "digit_2p") for o in task.objects)
    assert [p.params for p in task.predicates] == [(("?1x", ("3t",)),), (("?x", ("3t",)),)]
    # 2p(digit_4c) is never true, so 5go(digit_4c) is not relaxed-reachable; the cross product has it
    assert sorted(str(a) for a in task.actions) == ["5go(4c)", "5go(7o)"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PddlWarning)
        full = load_task(dom, prob, reachable_only=False)
    assert sorted(str(a) for a in full.actions) == ["5go(4c)", "5go(7o)", "5go(digit_4c)"]
    assert len(StateSpace.build(task)) == len(StateSpace.build(full)) == 4
    # the package's own messages show the source's names too
    bad = prob.replace("(:objects 7o - 3t)", "(:objects 7o - 3t 7o - 3t)")
    with pytest.raises(PddlError) as info:
        load_task(dom, bad)
    assert "7o" in str(info.value) and "digit" not in str(info.value)


def test_a_digit_name_next_to_another_error_reports_that_error():
    text = (LENIENT / "bw_p03_digit_names.pddl").read_text().replace("(ontable 10))))", "(ontable 10)))))")
    with pytest.raises(PddlError, match=r"<problem string>:\d+:\d+: malformed problem: unexpected token '\)'"):
        load_task(BW_DOMAIN, text)
    init = (LENIENT / "bw_p03_digit_names.pddl").read_text().replace("    (handempty))", "    (handempty)\n    (= (moves) 0.5))")
    with pytest.raises(PddlError, match=r"<problem string>:14:16: initial value of \(moves\) is 0\.5: only non-negative "
                                        r"integers are supported \(as in Fast Downward\)$"):
        load_task(BW_DOMAIN, init)


# ---------------------------------------------------------------- case, absent sections, types declared twice


def test_keywords_and_names_are_case_insensitive_and_errors_keep_their_positions():
    upper_d = BW_DOMAIN.read_text().upper().replace("?X", "?x")
    upper_p = BW_P03.read_text().upper()
    _same_task(_load_quietly(upper_d, upper_p), _load_quietly(BW_DOMAIN, BW_P03))
    task = _load_quietly(upper_d, upper_p)
    assert task.objects == ("a", "b", "c") and task.domain_name == "blocksworld"
    # the text is lower-cased letter for letter, so positions are those of the source, which messages quote
    bad = upper_p.replace("(ONTABLE C))))", "(ONTABLE C)) (FOO)))")
    line = next(i for i, t in enumerate(bad.splitlines(), 1) if "(FOO)" in t)
    col = bad.splitlines()[line - 1].index("(FOO)") + 1
    with pytest.raises(PddlError, match=rf"<problem string>:{line}:{col}: malformed problem: unexpected token '\('"):
        load_task(upper_d, bad)
    with pytest.raises(GroundingError, match=r"<problem string>:\d+:\d+: undeclared object 'zz' in on\(a,zz\)"):
        load_task(upper_d, upper_p.replace("(ON A B)", "(ON A ZZ)"))


def test_an_action_without_precondition_or_effect_loads():
    text = BW_DOMAIN.read_text().replace(
        "  (:action put-down", "  (:action reset :parameters ()\n    :effect (handempty))\n  (:action idle :parameters ())\n  (:action put-down", 1)
    task = _load_quietly(text, BW_P03)
    reset = task.action_by_name("reset()")
    assert (reset.pre_pos, reset.pre_neg, [task.features[i] for i in reset.add]) == ((), (), ["handempty()"])
    idle = task.action_by_name("idle()")
    assert (idle.pre_pos, idle.pre_neg, idle.add, idle.delete, idle.cond) == ((), (), (), (), ())


STORAGE_TYPES = "(:types hoist surface place area - object container depot - place storearea transitarea - area area crate - surface)"


def _typed(types: str) -> str:
    return (f"(define (domain d) (:requirements :typing) {types}\n"
            " (:predicates (on ?c - crate ?s - surface) (at ?a - area) (here ?p - place))\n"
            " (:action put :parameters (?c - crate ?s - surface) :precondition (at ?s) :effect (on ?c ?s)))")


TYPED_PROBLEM = ("(define (problem p) (:domain d) (:objects s1 - storearea t1 - transitarea c1 - crate d1 - depot)\n"
                 " (:init (at s1)) (:goal (on c1 s1)))")


@pytest.mark.oracle
def test_a_type_declared_twice_takes_the_most_specific_parent_as_fast_downward_does(tmp_path):
    with pytest.warns(PddlWarning) as record:
        task = load_task(_typed(STORAGE_TYPES), TYPED_PROBLEM)
    col = _typed(STORAGE_TYPES).index("area crate") + 1
    assert _warning_texts(record) == [
        f"<domain string>:1:{col}: type 'area' declared twice (first at line 1); read as a subtype of 'surface' "
        "(and 'object', which 'surface' descends from), as Fast Downward reads it"]
    once = "(:types hoist surface place - object container depot - place storearea transitarea - area area crate - surface)"
    _same_task(task, _load_quietly(_typed(once), TYPED_PROBLEM))
    assert task.objects_of(["surface"]) == ("s1", "t1", "c1") and task.types["area"] == "surface"
    # Fast Downward's translator: its objects of type surface are ours (put's arguments)
    import fd_oracle

    (tmp_path / "d.pddl").write_text(_typed(STORAGE_TYPES))
    (tmp_path / "p.pddl").write_text(TYPED_PROBLEM)
    sas = fd_oracle.translate(tmp_path / "d.pddl", tmp_path / "p.pddl", tmp_path / "fd")
    assert sorted(op.name for op in sas.operators) == sorted(f"put {a.args[0]} {a.args[1]}" for a in task.actions)
    with pytest.raises(PddlError, match=rf"<domain string>:1:{col}: invalid domain: type 'area' declared twice \(first at line 1\)$"):
        load_task(_typed(STORAGE_TYPES), TYPED_PROBLEM, strict=True)


def test_a_type_declared_twice_on_two_branches_is_refused_by_name():
    types = "(:types surface place - object area - surface crate - surface area - place)"
    col = _typed(types).index("area - place") + 1
    with pytest.raises(PddlError, match=rf"<domain string>:1:{col}: invalid domain: type 'area' is declared a subtype of "
                                        r"'surface' and 'place', neither a subtype of the other"):
        load_task(_typed(types), TYPED_PROBLEM.replace("d1 - depot", "d1 - place"))
    # the same parent twice, or once with and once without a parent, is one declaration
    for types in ("(:types surface place - object area crate - surface storearea transitarea - area area - surface)",
                  "(:types area surface place crate - object area - surface storearea transitarea - area)"):
        with pytest.warns(PddlWarning, match="type 'area' declared twice"):
            task = load_task(_typed(types), TYPED_PROBLEM.replace("d1 - depot", "d1 - place"))
        assert task.types["area"] == "surface"


# ---------------------------------------------------------------- refused constructs, by name

_PICK_UP_EFFECT = "(holding ?x)))\n\n  (:action put-down"


@pytest.mark.parametrize(
    "old,new,where,message",
    [
        (_PICK_UP_EFFECT, "(probabilistic 0.8 (holding ?x))))\n\n  (:action put-down", "domain",
         r":17:18: probabilistic effects \(probabilistic\) are not supported$"),
        (_PICK_UP_EFFECT, "(oneof (holding ?x) (handempty))))\n\n  (:action put-down", "domain",
         r":17:18: non-deterministic effects \(oneof\) are not supported$"),
        (_PICK_UP_EFFECT, "(holding ?x) (increase (moves) 1)))\n\n  (:action put-down", "domain",
         r":17:31: action 'pick-up': numeric effect \(increase \(moves\) 1\) is not supported: only action costs, .*"),
        (_PICK_UP_EFFECT, "(holding ?x) (decrease (total-cost) 1)))\n\n  (:action put-down", "domain",
         r":17:31: action 'pick-up': numeric effect \(decrease \(total-cost\) 1\) is not supported: only action costs, .*"),
        ("(and (clear ?x) (ontable ?x) (handempty))", "(and (clear ?x) (ontable ?x) (handempty) (> (moves) 2))", "domain",
         r":13:60: numeric condition \(> \(moves\) 2\) is not supported: only action costs, .*"),
        ("  (:action put-down", "  (:durative-action put-down", "domain",
         r":19:3: durative actions \(:durative-action\) are not supported$"),
        ("(:requirements :strips :typing)", "(:requirements :strips :typing :durative-actions)", "domain",
         r":2:34: requirement ':durative-actions' is not supported$"),
        ("      (ontable c))))", "      (ontable c)))\n  (:metric maximize (total-cost)))", "problem",
         r":18:3: metric \(:metric maximize \(total-cost\)\) is not supported: only \(:metric minimize \(total-cost\)\) is$"),
        ("    (handempty))", "    (handempty)\n    (= (moves) 0) (= (moves) 1))", "problem",
         r":13:19: conflicting initial values for \(moves\): 0 and 1$"),
    ],
)
def test_numeric_probabilistic_and_temporal_constructs_are_named(tmp_path, old, new, where, message):
    d, p = BW_DOMAIN.read_text(), BW_P03.read_text()
    if where == "domain":
        assert old in d
        d = d.replace(old, new, 1)
    else:
        assert old in p
        p = p.replace(old, new, 1)
    (tmp_path / "domain.pddl").write_text(d)
    (tmp_path / "problem.pddl").write_text(p)
    with pytest.raises(PddlError, match=rf"{where}\.pddl" + message) as info:
        load_task(tmp_path / "domain.pddl", tmp_path / "problem.pddl")
    assert "\n" not in str(info.value)


# ---------------------------------------------------------------- goals beyond conjunctions


def _holds(f, env: dict[str, str], true: set[str], task) -> bool:
    """An independent recursive evaluation of a `pddl` goal formula in a state (`true`: atom names)."""
    from pddl.logic.base import And, ExistsCondition, ForallCondition, Imply, Not, Or
    from pddl.logic.predicates import EqualTo, Predicate
    from pddl.logic.terms import Variable

    def name(t) -> str:
        return env[t.name.lower()] if isinstance(t, Variable) else t.name.lower()

    if isinstance(f, And):
        return all(_holds(g, env, true, task) for g in f.operands)
    if isinstance(f, Or):
        return any(_holds(g, env, true, task) for g in f.operands)
    if isinstance(f, Not):
        return not _holds(f.argument, env, true, task)
    if isinstance(f, Imply):
        a, b = f.operands
        return not _holds(a, env, true, task) or _holds(b, env, true, task)
    if isinstance(f, (ForallCondition, ExistsCondition)):
        vs = sorted(f.variables, key=lambda v: v.name)
        domains = [task.objects_of(sorted(v.type_tags) or ["object"]) for v in vs]
        values = (
            _holds(f.condition, {**env, **{v.name.lower(): o for v, o in zip(vs, combo)}}, true, task)
            for combo in itertools.product(*domains)
        )
        return all(values) if isinstance(f, ForallCondition) else any(values)
    if isinstance(f, EqualTo):
        return name(f.left) == name(f.right)
    if isinstance(f, Predicate):
        return f"{f.name.lower()}({','.join(name(t) for t in f.terms)})" in true
    raise AssertionError(f"unexpected formula {f!r}")


def _with_goal(problem: Path, goal: str) -> str:
    text = problem.read_text()
    text = text[: text.index("  (:goal")] + f"  (:goal {goal}))\n"
    return text.replace("  (:objects", "  (:requirements :adl)\n  (:objects", 1)


GOALS = [
    (BW_DOMAIN, BW_P03, "(forall (?b - block) (or (ontable ?b) (holding ?b)))"),
    (BW_DOMAIN, BW_P03, "(exists (?x - block) (and (clear ?x) (not (ontable ?x))))"),
    (BW_DOMAIN, BW_P03, "(imply (holding a) (clear b))"),
    (BW_DOMAIN, BW_P03, "(not (and (ontable a) (ontable b)))"),
    (BW_DOMAIN, BW_P03, "(or (and (on a b) (on b c)) (and (on c b) (not (clear a))))"),
    (BW_DOMAIN, BW_P03, "(forall (?x ?y - block) (imply (on ?x ?y) (not (= ?x ?y))))"),
    (BW_DOMAIN, BW_P03, "(exists (?x - block) (forall (?y - block) (not (on ?y ?x))))"),
    (BW_DOMAIN, BW_P03, "(forall (?x - block) (exists (?y - block) (or (on ?x ?y) (on ?y ?x) (holding ?x))))"),
    (BW_DOMAIN, BW_P03, "(not (exists (?x - block) (holding ?x)))"),
    (BW_DOMAIN, BW_P03, "(and (or (on a b) (on b a)) (or (clear c) (not (handempty))) (imply (ontable a) (= a a)))"),
    (BW_DOMAIN, BW_P03, "(and)"),
    (BW_DOMAIN, BW_P03, "(or)"),
    (HANOI_DOMAIN, HANOI_P03, "(forall (?d - disc) (exists (?p - place) (and (on ?d ?p) (smaller ?p ?d))))"),
    (HANOI_DOMAIN, HANOI_P03, "(exists (?d - disc) (and (clear ?d) (smaller peg1 ?d) (not (on ?d peg1))))"),
    (HANOI_DOMAIN, HANOI_P03, "(forall (?x - object) (imply (clear ?x) (exists (?d - disc) (smaller ?x ?d))))"),
    (HANOI_DOMAIN, HANOI_P03, "(exists (?p - peg) (forall (?d - disc) (not (on ?d ?p))))"),
    (HANOI_DOMAIN, HANOI_P03, "(or (on d1 peg3) (and (smaller d1 d2) (not (clear d1))) (= peg1 peg2))"),
    (LENIENT / "rooms_domain_declared.pddl", LENIENT / "rooms_problem.pddl",
     "(exists (?r - room) (and (lit ?r) (not (exists (?s - switch) (and (wired ?s ?r) (on ?s))))))"),
    (LENIENT / "rooms_domain_declared.pddl", LENIENT / "rooms_problem.pddl", "(forall (?s - switch) (or (broken ?s) (on ?s)))"),
]


@pytest.mark.parametrize("domain,problem,goal", GOALS, ids=[g for _, _, g in GOALS])
def test_goal_satisfied_is_the_goal_formula_on_every_reachable_state(domain, problem, goal):
    from fss_sat.domain.parse import parse

    text = _with_goal(problem, goal)
    task = _load_quietly(domain, text)
    formula = parse(text, "<goal>", "problem", domain=parse(Path(domain).read_text(), "<domain>", "domain")[0])[0].goal
    statics = {str(a) for a in task.static_atoms}
    matrix = StateSpace.build(task).bit_matrix()
    got = np.array([task.goal_satisfied(row) for row in matrix])
    want = np.array([_holds(formula, {}, statics | set(task.atoms_from_bits(row)), task) for row in matrix])
    np.testing.assert_array_equal(got, want)


def test_a_disjunctive_goal_is_a_dnf_with_the_shared_literals_factored_out():
    from fss_sat.domain.goal import Goal

    task = _load_quietly(BW_DOMAIN, _with_goal(BW_P03, "(and (clear a) (or (on a b) (on a c)))"))
    i = task.index
    assert (task.goal.pos, task.goal.neg) == ((i["clear(a)"],), ())
    assert sorted(c.pos for c in task.goal.cubes) == [(i["on(a,b)"],), (i["on(a,c)"],)]
    assert Goal.from_dnf(task.goal.dnf()) == task.goal
    # a conjunction of literals keeps its old spelling
    assert _load_quietly(BW_DOMAIN, BW_P03).goal == Goal(tuple(sorted(i[a] for a in ("on(a,b)", "on(b,c)", "ontable(c)"))), (), True)


def test_a_goal_past_the_budget_is_an_error_naming_it():
    blocks = [f"b{k}" for k in range(12)]
    text = (
        f"(define (problem big) (:domain blocksworld) (:requirements :adl) (:objects {' '.join(blocks)} - block)\n"
        f"  (:init (handempty) {' '.join(f'(ontable {b}) (clear {b})' for b in blocks)})\n"
        "  (:goal (forall (?x - block) (or (ontable ?x) (holding ?x)))))"
    )
    with pytest.raises(PddlError, match=r"<problem string>:3:\d+: .*disjunctive normal form") as info:
        load_task(BW_DOMAIN, text)
    assert re.search(r"more than \d+", str(info.value))


# ---------------------------------------------------------------- command line and threads


def test_cli_prints_each_warning_on_one_line_and_strict_exits_2():
    lenient = run_cli("features", str(LENIENT / "rooms_domain.pddl"), str(LENIENT / "rooms_problem.pddl"))
    reference = run_cli("features", str(LENIENT / "rooms_domain_declared.pddl"), str(LENIENT / "rooms_problem.pddl"))
    assert lenient.returncode == 0 and reference.returncode == 0 and reference.stderr == ""
    assert lenient.stdout == reference.stdout
    lines = lenient.stderr.splitlines()
    assert len(lines) == 5 and all(re.fullmatch(r"warning: \S*rooms_domain\.pddl:\d+:\d+: uses :\S+ without declaring it in :requirements", x) for x in lines)

    strict = run_cli("features", "--strict", str(LENIENT / "rooms_domain.pddl"), str(LENIENT / "rooms_problem.pddl"))
    assert strict.returncode == 2 and strict.stdout == ""
    assert re.fullmatch(r"error: \S*rooms_domain\.pddl:12:31: invalid domain: Missing PDDL requirement, "
                        r":existential-preconditions not found\.\n", strict.stderr)

    order = run_cli("states", str(BW_DOMAIN), str(LENIENT / "bw_p03_init_first.pddl"), "--count", "--strict")
    assert order.returncode == 2 and order.stderr.count("\n") == 1 and "Traceback" not in order.stderr
    assert "malformed problem: (:objects ...) comes after (:init ...)" in order.stderr


@pytest.mark.parametrize("command", ["features", "states", "check", "explain", "sample"])
def test_every_command_that_loads_a_task_takes_strict(command):
    from fss_sat.cli import build_parser

    args = build_parser().parse_args([command, "blocksworld", "p03", "--strict", *(["--probs", "x.csv"] if command == "sample" else [])])
    assert args.strict is True


def test_cli_strict_loads_a_file_by_the_book(capsys):
    from fss_sat.cli import main

    assert main(["states", "blocksworld", "p03", "--count", "--strict"]) == 0
    out, err = capsys.readouterr()
    assert out.strip().endswith("22") and err == ""


def test_lenient_loading_in_eight_threads_at_once():
    reference = _load_quietly(LENIENT / "rooms_domain_declared.pddl", LENIENT / "rooms_problem.pddl")
    barrier = threading.Barrier(8)
    results, errors = [], []

    def work() -> None:
        barrier.wait()
        try:
            for _ in range(3):
                rooms = load_task(LENIENT / "rooms_domain.pddl", LENIENT / "rooms_problem.pddl")
                results.append((rooms, load_task(BW_DOMAIN, LENIENT / "bw_p03_goal_first.pddl")))
        except Exception as exc:  # collected, so a failure names the thread's error
            errors.append(repr(exc))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PddlWarning)
        threads = [threading.Thread(target=work) for _ in range(8)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    assert errors == []
    assert len(results) == 24
    bw = _load_quietly(BW_DOMAIN, BW_P03)
    for rooms, blocks in results:
        _same_task(rooms, reference)
        _same_task(blocks, bw)
