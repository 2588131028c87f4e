"""Action costs as Fast Downward reads them, and the numeric PDDL beyond them that is refused.

The oracle for the costs is Fast Downward's translator (its SAS+ operator costs); the
refusals each name the construct and FILE:LINE:COL on one line.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import fd_oracle
import pytest

from fss_sat import StateSpace, compile_task, load_task
from fss_sat.errors import GroundingError, PddlError

DOMAIN = """(define (domain costly)
  (:requirements :typing :action-costs)
  (:types place)
  (:predicates (at ?p - place) (road ?a ?b - place) (visited ?p - place))
  (:functions (total-cost) - number (length ?a ?b - place) - number)
  (:action drive
    :parameters (?a ?b - place)
    :precondition (and (at ?a) (road ?a ?b))
    :effect (and (not (at ?a)) (at ?b) (increase (total-cost) (length ?a ?b))))
  (:action mark
    :parameters (?a - place)
    :precondition (at ?a)
    :effect (and (visited ?a) (increase (total-cost) 3)))
  (:action rest
    :parameters (?a - place)
    :precondition (at ?a)
    :effect (not (visited ?a))))
"""

PROBLEM = """(define (problem p) (:domain costly)
  (:objects x y z - place)
  (:init (at x) (road x y) (road y z) (road z x)
         (= (length x y) 4) (= (length y z) 0) (= (length z x) 7) (= (total-cost) 0))
  (:goal (visited z))
  (:metric minimize (total-cost)))
"""


def _fd_costs(dtext: str, ptext: str) -> tuple[bool, dict[str, int]]:
    with tempfile.TemporaryDirectory() as tmp:
        d, p = Path(tmp) / "domain.pddl", Path(tmp) / "problem.pddl"
        d.write_text(dtext)
        p.write_text(ptext)
        sas = fd_oracle.translate(d, p, Path(tmp) / "fd")
    return sas.metric, {op.name: op.cost for op in sas.operators}


def _ours(task) -> dict[str, int]:
    return {" ".join((a.name, *a.args)): a.cost for a in task.actions}


@pytest.mark.oracle
@pytest.mark.parametrize("metric", [True, False])
def test_costs_equal_fast_downwards_operator_costs(metric):
    ptext = PROBLEM if metric else PROBLEM.replace("(:metric minimize (total-cost))", "")
    task = load_task(DOMAIN, ptext)
    fd_metric, fd = _fd_costs(DOMAIN, ptext)
    ours = _ours(task)
    assert task.cost_metric is metric is fd_metric
    assert set(fd) <= set(ours) and fd
    assert {n: ours[n] for n in fd} == fd
    if metric:
        assert ours["drive x y"] == 4 and ours["drive y z"] == 0 and ours["mark x"] == 3 and ours["rest x"] == 0
    else:
        assert set(ours.values()) == {1}


def test_costs_change_nothing_else():
    """Features, reachable states and the encoding are those of the same task without costs."""
    plain_d = (DOMAIN.replace(" (increase (total-cost) (length ?a ?b))", "").replace(" (increase (total-cost) 3)", "")
               .replace("  (:functions (total-cost) - number (length ?a ?b - place) - number)\n", "")
               .replace(" :action-costs", ""))
    plain_p = PROBLEM.replace(" (= (length x y) 4) (= (length y z) 0) (= (length z x) 7) (= (total-cost) 0)", "")
    plain_p = plain_p.replace("  (:metric minimize (total-cost)))", ")")
    costly, plain = load_task(DOMAIN, PROBLEM), load_task(plain_d, plain_p)
    assert costly.features == plain.features
    assert [(a.name, a.args, a.add, a.delete) for a in costly.actions] == [(a.name, a.args, a.add, a.delete)
                                                                             for a in plain.actions]
    assert (StateSpace.build(costly).bit_matrix() == StateSpace.build(plain).bit_matrix()).all()
    assert compile_task(costly).to_wcnf_text() == compile_task(plain).to_wcnf_text()


def _edit(tmp_path, dold="", dnew="", pold="", pnew=""):
    d, p = DOMAIN, PROBLEM
    if dold:
        assert dold in d
        d = d.replace(dold, dnew, 1)
    if pold:
        assert pold in p
        p = p.replace(pold, pnew, 1)
    (tmp_path / "domain.pddl").write_text(d)
    (tmp_path / "problem.pddl").write_text(p)
    return tmp_path / "domain.pddl", tmp_path / "problem.pddl"


_MARK = "(increase (total-cost) 3)"


@pytest.mark.parametrize(
    "edit,message",
    [
        (dict(dold=_MARK, dnew="(decrease (total-cost) 3)"),
         r"domain\.pddl:13:31: action 'mark': numeric effect \(decrease \(total-cost\) 3\) is not supported: only action costs"),
        (dict(dold=_MARK, dnew="(assign (total-cost) 3)"),
         r"domain\.pddl:13:31: action 'mark': numeric effect \(assign \(total-cost\) 3\) is not supported"),
        (dict(dold=_MARK, dnew="(increase (length ?a ?a) 3)"),
         r"domain\.pddl:13:31: action 'mark': numeric effect \(increase \(length \?a \?a\) 3\) is not supported"),
        (dict(dold=_MARK, dnew="(increase (total-cost) (+ 1 2))"),
         r"domain\.pddl:13:31: action 'mark': arithmetic in \(increase \(total-cost\) \(\+ 1 2\)\) is not supported"),
        (dict(dold=_MARK, dnew="(increase (total-cost) (weight ?a))"),
         r"domain\.pddl:13:54: action 'mark': cost \(weight \?a\) uses undeclared function 'weight'$"),
        (dict(dold=_MARK, dnew="(increase (total-cost) (length ?a))"),
         r"domain\.pddl:13:54: action 'mark': function 'length' takes 2 arguments, got 1$"),
        (dict(dold=_MARK, dnew="(increase (total-cost) (length ?a ?q))"),
         r"domain\.pddl:13:66: action 'mark': cost uses \?q, which is not a parameter$"),
        (dict(dold=_MARK, dnew="(when (at ?a) (increase (total-cost) 3))"),
         r"domain\.pddl:13:45: action 'mark': \(increase \(total-cost\) 3\) inside when is not supported"),
        (dict(dold=_MARK, dnew="(forall (?b - place) (increase (total-cost) (length ?a ?b)))"),
         r"domain\.pddl:13:52: action 'mark': \(increase \(total-cost\) \(length \?a \?b\)\) inside forall is not supported"),
        (dict(dold=":precondition (at ?a)\n    :effect (and (visited",
              dnew=":precondition (and (at ?a) (< (length ?a ?a) 2))\n    :effect (and (visited"),
         r"domain\.pddl:12:32: numeric condition \(< \(length \?a \?a\) 2\) is not supported: only action costs"),
        (dict(pold="(= (length x y) 4)", pnew="(= (length x y) 2.5)"),
         r"problem\.pddl:4:26: initial value of \(length x y\) is 2\.5: only non-negative integers are supported"),
        (dict(pold="(:metric minimize (total-cost))", pnew="(:metric minimize (length x y))"),
         r"problem\.pddl:6:3: metric \(:metric minimize \(length x y\)\) is not supported"),
    ],
)
def test_numeric_pddl_beyond_action_costs_is_refused_with_its_name_and_position(tmp_path, edit, message):
    with pytest.raises(PddlError, match=message) as info:
        load_task(*_edit(tmp_path, **edit))
    assert "\n" not in str(info.value)


def test_a_cost_that_init_does_not_set_is_a_grounding_error(tmp_path):
    paths = _edit(tmp_path, pold="(= (length z x) 7) ", pnew="")
    with pytest.raises(GroundingError, match=r"domain\.pddl:9:40: action drive\(z,x\) costs \(length z x\), which :init "
                                             r"does not set$"):
        load_task(*paths)
    # without the metric the cost is 1 and the missing value is never asked for (as in FD)
    ptext = PROBLEM.replace("(= (length z x) 7) ", "").replace("(:metric minimize (total-cost))", "")
    assert {a.cost for a in load_task(DOMAIN, ptext).actions} == {1}


def test_features_json_exposes_the_costs_and_timings_name_every_stage(tmp_path, capsys):
    import json

    from fss_sat.cli import main

    d, p = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    d.write_text(DOMAIN)
    p.write_text(PROBLEM)
    assert main(["features", str(d), str(p), "--json", "--timings"]) == 0
    out, err = capsys.readouterr()
    data = json.loads(out)
    task = load_task(d, p)
    assert data["features"] == list(task.features) and data["cost_metric"] is True
    assert {(a["name"], tuple(a["args"])): a["cost"] for a in data["actions"]} == {(a.name, a.args): a.cost
                                                                                  for a in task.actions}
    assert list(task.timings) == ["read", "parse", "declare", "lift", "facts", "ground", "assemble"]
    assert all(v >= 0 for v in task.timings.values())
    assert err.startswith("timings: read ") and "ground" in err and err.count("\n") == 1
