"""Lifted normal forms: the indexed absorption and the product shortcut give exactly what the
all-pairs definition gives (same disjuncts, same order), on random disjunct lists."""

from __future__ import annotations

import pickle
import random

import pytest

from fss_sat.domain import load_task
from fss_sat.domain.model import LiftedAtom, LiftedLiteral
from fss_sat.domain.normalise import _absorb, _product

ATOMS = [LiftedAtom(p, (x,)) for p in ("p", "q", "r") for x in ("?a", "?b", "c")]


def reference_absorb(ds):
    """The definition: drop duplicates, and disjuncts holding all literals of a plain one (strictly
    more of them, or as many with hidden variables of their own)."""
    plain = [frozenset(l) for h, l in ds if not h]
    out, seen = [], set()
    for h, l in ds:
        key = frozenset(l)
        if (h, l) in seen or any(p < key or (h and p <= key) for p in plain):
            continue
        seen.add((h, l))
        out.append((h, l))
    return out


def random_disjuncts(rng: random.Random, atoms, n: int):
    out = []
    for _ in range(n):
        lits = tuple(LiftedLiteral(a, rng.random() < 0.7) for a in rng.sample(atoms, rng.randint(0, min(4, len(atoms)))))
        hidden = ((f"?h{rng.randint(0, 2)}", ("t",)),) if rng.random() < 0.25 else ()
        out.append((hidden, lits))
    return out


def test_absorb_is_the_all_pairs_definition():
    rng = random.Random(7)
    for _ in range(3000):
        ds = random_disjuncts(rng, ATOMS, rng.randint(0, 12))
        ds += rng.sample(ds, min(len(ds), 2))  # duplicates
        assert _absorb(ds) == reference_absorb(ds)


def test_product_is_the_absorbed_cross_product():
    rng = random.Random(11)
    for _ in range(1500):
        factors = []
        for _ in range(rng.randint(1, 3)):
            # literal-disjoint factors (the shortcut) and overlapping ones (absorbed in full)
            atoms = rng.sample(ATOMS, 3) if rng.random() < 0.5 else ATOMS
            factors.append(reference_absorb(random_disjuncts(rng, atoms, rng.randint(1, 5))))
        expected = [((), ())]
        for f in factors:
            expected = reference_absorb([(h1 + h2, l1 + l2) for h1, l1 in expected for h2, l2 in f])
        assert _product(factors, "test") == expected


DERIVED_GOAL_DOMAIN = """(define (domain lamps)
  (:requirements :strips :derived-predicates :negative-preconditions)
  (:predicates (on ?x) (lit ?x) (dark))
  (:derived (lit ?x) (on ?x))
  (:action switch :parameters (?x) :precondition (not (on ?x)) :effect (on ?x)))"""
DERIVED_GOAL_PROBLEM = """(define (problem two) (:domain lamps) (:objects a b)
  (:init) (:goal (and (lit a) (lit b))))"""


def test_a_goal_over_derived_atoms_is_grounded_on_first_use_and_survives_pickling():
    task = load_task(DERIVED_GOAL_DOMAIN, DERIVED_GOAL_PROBLEM)
    assert callable(task.goal_spec)  # not grounded by loading
    copy = pickle.loads(pickle.dumps(task))
    assert not callable(copy.goal_spec)
    assert task.goal == copy.goal
    assert not callable(task.goal_spec)  # computed once, then kept
    assert task.goal_satisfied({"on(a)": True, "on(b)": True})
    assert not task.goal_satisfied({"on(a)": True, "on(b)": False})


@pytest.mark.oracle
def test_a_goal_kept_as_a_conjunction_of_disjunctions_means_its_normal_form():
    """`Goal.from_factors` (used where the product would pass `dnf.LIMIT`) holds in exactly the
    states where the multiplied-out DNF (`Goal.from_dnf`) holds, on every state of 6 features."""
    import itertools

    from fss_sat.domain import dnf as D
    from fss_sat.domain.goal import Goal

    rng = random.Random(3)
    for _ in range(200):
        factors = [tuple(tuple(rng.sample([1, -1], 1)[0] * rng.randint(1, 6) for _ in range(rng.randint(1, 2)))
                         for _ in range(rng.randint(1, 3))) for _ in range(rng.randint(1, 3))]
        base = [rng.choice([1, -1]) * rng.randint(1, 6) for _ in range(rng.randint(0, 2))]
        factored = Goal.from_factors(base, factors)
        flat = Goal.from_dnf(D.conjoin((tuple(base),), *factors)) if D.cube(base) is not None else Goal((), (), False)
        for bits in itertools.product([False, True], repeat=6):
            assert factored.satisfied(bits) == (flat.static_ok and flat.satisfied(bits)), (base, factors, bits)
