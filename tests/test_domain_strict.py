"""Loading is thread-safe, and PDDL the `pddl` package accepts but that would ground wrongly is refused.

Each silently-wrong case of issue 12 is here with the right count (BFS) or the one-line error
naming FILE:LINE:COL.
"""

from __future__ import annotations

import re
import threading
import warnings
from pathlib import Path

import pytest
from conftest import problem_paths

from fss_sat import StateSpace, load_task
from fss_sat.errors import PddlError, PddlWarning

BW_DOMAIN = Path(problem_paths("blocksworld", "p03")[0]).read_text()
BW_P03 = Path(problem_paths("blocksworld", "p03")[1]).read_text()


def _write(tmp_path: Path, domain: str, problem: str = BW_P03) -> tuple[Path, Path]:
    d, p = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    d.write_text(domain)
    p.write_text(problem)
    return d, p


def _n_states(task) -> int:
    return StateSpace.build(task, max_states=100_000).n_states


# ---------------------------------------------------------------- threads


def test_load_task_in_eight_threads_at_once():
    expected = load_task("tables", "p03")
    barrier = threading.Barrier(8)
    results, errors = [], []

    def work() -> None:
        barrier.wait()
        try:
            for name in ("p03", "p02", "p03"):
                t = load_task("tables", name)
                if name == "p03":
                    results.append((t.features, t.actions, t.init))
        except Exception as exc:  # collected, so a failure names the thread's error
            errors.append(repr(exc))

    threads = [threading.Thread(target=work) for _ in range(8)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert errors == []
    assert len(results) == 16
    assert all(r == (expected.features, expected.actions, expected.init) for r in results)


def test_a_failed_parse_leaves_no_state_behind(tmp_path):
    # the `pddl` package's shared transformer kept the type hierarchy of a failed parse and
    # then refused every later domain with "parser is in an unexpected state"
    broken = BW_DOMAIN.replace("(:requirements :strips :typing)", "(:requirements :strips)").replace(
        "(:types block)", "(:types block - object)"
    )
    d, p = _write(tmp_path, broken)
    with pytest.raises(PddlError, match=r"domain\.pddl:\d+:\d+: invalid domain: .*typing"):
        load_task(d, p, strict=True)  # leniently, the missing :typing flag is only a warning
    assert load_task("blocksworld", "p03").n_features == 19


# ---------------------------------------------------------------- silently wrong before


def test_negative_init_literal_is_dropped_with_a_warning(tmp_path):
    problem = BW_P03.replace("(ontable a)", "(ontable a)\n    (not (ontable b))")
    problem = problem.replace("(ontable b)\n    (ontable c)", "(ontable c)")
    d, p = _write(tmp_path, BW_DOMAIN, problem)
    with pytest.warns(PddlWarning, match=r"problem\.pddl:\d+:\d+: negative literal \(not \(ontable b\)\) in :init is dropped"):
        t = load_task(d, p)
    assert "ontable(b)" not in t.atoms_from_bits(t.init_bits())
    assert "ontable(a)" in t.atoms_from_bits(t.init_bits())


def test_positive_init_gives_no_warning(tmp_path):
    # the same files as the negative-literal case above, written the same way, minus the literal
    d, p = _write(tmp_path, BW_DOMAIN)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t = load_task(d, p)
    assert [str(w.message) for w in caught] == []
    init = set(t.atoms_from_bits(t.init_bits()))
    assert {"ontable(a)", "ontable(b)", "ontable(c)"} <= init  # every positive literal of :init is kept
    assert t.n_features == 19 and _n_states(t) == _n_states(load_task("blocksworld", "p03"))


def test_two_actions_with_one_name_are_refused(tmp_path):
    # the package keeps only the last body: 1 reachable state where 3 would be right
    dom = BW_DOMAIN.replace("(:action put-down", "(:action pick-up")
    d, p = _write(tmp_path, dom)
    with pytest.raises(PddlError, match=r"domain\.pddl:19:12: action 'pick-up' defined twice \(first at line 11\)"):
        load_task(d, p)


@pytest.mark.parametrize(
    "old,new,pattern",
    [
        # wrong arity in a precondition: the action silently never applied (4 states, not 22)
        ("(and (clear ?x) (ontable ?x) (handempty))", "(and (clear ?x) (ontable ?x ?x) (handempty))",
         r":13:\d+: action 'pick-up': predicate 'ontable' takes 1 arguments, got 2"),
        # wrong arity in a delete: silently ignored
        ("(and (not (ontable ?x))", "(and (not (ontable))",
         r":14:\d+: action 'pick-up': predicate 'ontable' takes 1 arguments, got 0"),
        # wrong arity in an add effect: IndexError in invariant synthesis
        ("(on ?x ?y)))", "(on ?x)))",
         r":\d+:\d+: action 'stack': predicate 'on' takes 2 arguments, got 1"),
        # a variable the action does not declare
        ("(:action put-down\n    :parameters (?x - block)\n    :precondition (holding ?x)",
         "(:action put-down\n    :parameters (?x - block)\n    :precondition (holding ?z)",
         r":21:\d+: action 'put-down' uses undeclared variable \?z"),
        ("(not (holding ?x))\n                 (clear ?x)\n                 (handempty)\n                 (ontable ?x)))",
         "(not (holding ?w))\n                 (clear ?x)\n                 (handempty)\n                 (ontable ?x)))",
         r":22:\d+: action 'put-down' uses undeclared variable \?w"),
        ("(and (holding ?x) (clear ?y))", "(and (holding ?x) (clear b))",
         r":29:44: invalid domain: Constant 'b' not defined"),
        ("(handempty)\n    (holding", "(handempty)\n    (ontable ?y - block)\n    (holding",
         r":9:6: predicate 'ontable' declared twice \(first at line 6\)"),
        (":parameters (?x - block ?y - block)\n    :precondition (and (holding",
         ":parameters (?x - block ?x - block)\n    :precondition (and (holding",
         r":\d+:\d+: action 'stack' declares parameter \?x twice"),
        ("(and (clear ?x) (ontable ?x) (handempty))", "(and (clear ?x) (floating ?x) (handempty))",
         r":13:\d+: action 'pick-up' uses undeclared predicate 'floating'"),
    ],
)
def test_action_bodies_are_checked_against_the_declarations(tmp_path, old, new, pattern):
    assert old in BW_DOMAIN
    d, p = _write(tmp_path, BW_DOMAIN.replace(old, new, 1))
    with pytest.raises(PddlError, match=r"domain\.pddl" + pattern):
        load_task(d, p)


def test_the_real_domain_still_has_22_states():
    assert _n_states(load_task("blocksworld", "p03")) == 22


# ---------------------------------------------------------------- positions everywhere


@pytest.mark.parametrize(
    "text,pattern",
    [
        (BW_DOMAIN[:-40], r":\d+:\d+: malformed domain: unexpected end of file"),
        (BW_DOMAIN.replace("?x - block)\n    :precondition (and (clear", "?x - thingy)\n    :precondition (and (clear"),
         r":12:23: invalid domain: types \['thingy'\] of term Variable\(x\) are not in available types"),
        ("(define (domain x) " + "(:predicates (p))" + ")" * 3, r":1:\d+: malformed domain: unexpected token"),
        ("(define (domain d) (:predicates (p)) (:action a :parameters () :precondition "
         + "(and " * 3000 + "(p)" + ")" * 3000 + " :effect (p)))", r":1:1: domain is nested too deeply"),
    ],
)
def test_every_pddl_error_names_line_and_column(tmp_path, text, pattern):
    d, p = _write(tmp_path, text)
    with pytest.raises(PddlError, match=r"domain\.pddl" + pattern) as info:
        load_task(d, p)
    assert "\n" not in str(info.value)


# ---------------------------------------------------------------- through the CLI


def test_cli_bad_action_body_is_one_line_exit_2(tmp_path, capsys):
    from fss_sat.cli import main

    d, p = _write(tmp_path, BW_DOMAIN.replace("(on ?x ?y)))", "(on ?x)))"))
    for cmd in (["features"], ["check"], ["compile", "-o", str(tmp_path / "x.wcnf")]):
        assert main([cmd[0], str(d), str(p), *cmd[1:]]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err
        assert re.match(r"error: .*domain\.pddl:\d+:\d+: action 'stack': predicate 'on' takes 2 arguments, got 1$", err.strip())
    assert not (tmp_path / "x.wcnf").exists()


def test_cli_negative_init_warns_on_one_line_and_succeeds(tmp_path, capsys):
    from fss_sat.cli import main

    d, p = _write(tmp_path, BW_DOMAIN, BW_P03.replace("(handempty))", "(handempty)\n    (not (holding a)))"))
    assert main(["states", str(d), str(p), "--count"]) == 0
    out, err = capsys.readouterr()
    assert out.strip().endswith("22")
    assert re.fullmatch(r"warning: \S*problem\.pddl:\d+:\d+: negative literal \(not \(holding a\)\) in :init is dropped \(closed world: unlisted atoms are false\)\n", err)
