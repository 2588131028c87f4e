"""PDDL that Fast Downward reads and the `pddl` package refused, against FD's own state space.

- `object` declared as a type (IPC tidybot) and used as a parameter type (IPC assembly);
- a predicate declared with a repeated parameter name, `(in ?obj ?obj)` (IPC logistics00);
- a precondition and a `:derived` body whose DNF is past `MAX_DISJUNCTS`: their universal
  conditions become derived predicates (axioms), as FD's translator compiles them. (Derived
  atoms are then compiled into ground preconditions, where the ground budget still applies.)
  A precondition past `SPLIT_DISJUNCTS` (IPC assembly) takes the same route, and its task has
  the successors of the split one, state by state.

Each loads, and its BFS-reachable states equal those of FD's SAS+ task, state by state.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import fd_oracle
import numpy as np
import pytest

from fss_sat import StateSpace, compile_task, load_task
from fss_sat.domain.normalise import MAX_DISJUNCTS

TIDY = """(define (domain tidy)
 (:requirements :typing)
 (:types robot cart object location)
 (:predicates (at ?o - object ?l - location) (holding ?r - robot ?o - object) (free ?r - robot)
              (in ?obj ?obj) (seen ?x - object))
 (:action pick :parameters (?r - robot ?o - object ?l - location)
   :precondition (and (at ?o ?l) (free ?r))
   :effect (and (holding ?r ?o) (not (at ?o ?l)) (not (free ?r)) (in ?o ?l)))
 (:action drop :parameters (?r - robot ?o - object ?l - location)
   :precondition (holding ?r ?o)
   :effect (and (at ?o ?l) (not (holding ?r ?o)) (free ?r) (seen ?o))))
"""
TIDY_P = """(define (problem t1) (:domain tidy)
 (:objects pr2 - robot o1 o2 - object l1 l2 - location)
 (:init (free pr2) (at o1 l1) (at o2 l2))
 (:goal (at o1 l2)))
"""

N_ITEMS = 11  # (forall (?x) (or (a ?x) (b ?x))) has 2^11 disjuncts, past MAX_DISJUNCTS
WIDE = """(define (domain wide)
 (:requirements :adl :derived-predicates)
 (:types item)
 (:predicates (a ?x - item) (b ?x - item) (movable ?x - item) (done) (ready))
 (:derived (ready) (forall (?x - item) (or (a ?x) (not (b ?x)))))
 (:action flip-a :parameters (?x - item) :precondition (and (movable ?x) (not (done))) :effect (and (a ?x) (not (b ?x))))
 (:action flip-b :parameters (?x - item) :precondition (and (movable ?x) (not (done))) :effect (and (b ?x) (not (a ?x))))
 (:action finish :parameters ()
   :precondition (forall (?x - item) (or (a ?x) (b ?x)))
   :effect (done))
 (:action check :parameters () :precondition (ready) :effect (not (done))))
"""


def _wide_problem(n: int) -> str:
    """Two movable items, the others fixed with `a` true: a few states, a wide formula."""
    items = " ".join(f"i{k}" for k in range(n))
    init = "(movable i0) (movable i1) " + " ".join(f"(a i{k})" for k in range(2, n))
    return f"(define (problem w) (:domain wide) (:objects {items} - item) (:init {init}) (:goal (done)))"


def _fd_states(dtext: str, ptext: str, task) -> np.ndarray:
    with tempfile.TemporaryDirectory() as tmp:
        d, p = Path(tmp) / "domain.pddl", Path(tmp) / "problem.pddl"
        d.write_text(dtext)
        p.write_text(ptext)
        sas = fd_oracle.translate(d, p, Path(tmp) / "fd")
    return fd_oracle.to_features(sas, task, fd_oracle.reachable(sas))


def _rows(bits: np.ndarray) -> set[bytes]:
    return {np.packbits(r).tobytes() for r in np.asarray(bits, dtype=bool)}


@pytest.mark.oracle
@pytest.mark.parametrize("name,dtext,ptext", [("tidy", TIDY, TIDY_P),
                                              pytest.param("wide", WIDE, _wide_problem(N_ITEMS), marks=pytest.mark.slow)])
def test_reachable_states_equal_fast_downwards(name, dtext, ptext):
    task = load_task(dtext, ptext)
    ours = StateSpace.build(task).bit_matrix()
    fd = _fd_states(dtext, ptext, task)
    assert _rows(ours) == _rows(fd)
    assert compile_task(task).n_features == task.n_features


def test_object_is_the_root_type_and_a_repeated_predicate_parameter_names_a_position():
    task = load_task(TIDY, TIDY_P)
    # ?o - object ranges over every object, as in FD (object is the root of the hierarchy)
    assert "at(pr2,l1)" in task.features and "seen(l2)" in task.features
    assert task.predicate("in").arity == 2
    assert sum(f.startswith("in(") for f in task.features) == len(task.objects) ** 2


@pytest.mark.slow
def test_past_the_dnf_budget_the_universal_conditions_become_derived_predicates():
    assert 2 ** N_ITEMS > MAX_DISJUNCTS
    task = load_task(WIDE, _wide_problem(N_ITEMS))
    made = [p.name for p in task.predicates if p.derived and "@" in p.name]
    assert made and all(p.startswith(("finish@pre.", "ready@")) for p in made)
    assert not any("@" in f for f in task.features)  # derived atoms stay out of the features


def _successors(task) -> set[tuple[bytes, str, bytes]]:
    """(state, ground action name, successor) over every reachable state."""
    space = StateSpace.build(task)
    out = set()
    for row in np.asarray(space.bit_matrix(), dtype=bool):
        for a in task.applicable(row):
            nxt = np.asarray(task.apply(row, a), dtype=bool)
            out.add((np.packbits(row).tobytes(), a.name, np.packbits(nxt).tobytes()))
    assert out
    return out


@pytest.mark.oracle
def test_a_precondition_past_the_split_budget_becomes_derived_predicates_with_the_same_task(monkeypatch):
    # (forall (?x) (or (a ?x) (b ?x))) over 6 items: 64 disjuncts, past SPLIT_DISJUNCTS, under MAX_DISJUNCTS
    import fss_sat.domain.lift as lift

    n = 6
    assert lift.SPLIT_DISJUNCTS < 2**n <= MAX_DISJUNCTS
    ptext = _wide_problem(n)
    task = load_task(WIDE, ptext)
    assert any(p.name.startswith("finish@pre.") for p in task.predicates if p.derived)
    monkeypatch.setattr(lift, "SPLIT_DISJUNCTS", MAX_DISJUNCTS)
    split = load_task(WIDE, ptext)
    assert not any(p.name.startswith("finish@pre.") for p in split.predicates if p.derived)
    assert task.features == split.features
    assert _successors(task) == _successors(split)
    assert _rows(StateSpace.build(task).bit_matrix()) == _rows(_fd_states(WIDE, ptext, task))
