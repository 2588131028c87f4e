"""`ConstrainedEstimator` on a domain with `:derived` predicates: every ground derived atom is
reported with its value in the returned state.

Oracle: the three derived predicates of tests/data/adl/derived.pddl evaluated by hand from
the state's `on` / `holding` atoms (clear: not held and nothing on it; above: the transitive
closure of `on`; free: nothing above it), over every reachable state.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from fss_sat import StateSpace, load_task
from fss_sat.adapters import ConstrainedEstimator
from fss_sat.samplers import MaxSatSampler, ThresholdSampler

ADL = Path(__file__).resolve().parent / "data" / "adl"
DOMAIN, PROBLEM = str(ADL / "derived.pddl"), str(ADL / "derived_p1.pddl")
BLOCKS = ("a", "b", "c")


def by_hand(true: set[str]) -> dict[str, bool]:
    on = {(x, y) for x, y in itertools.product(BLOCKS, BLOCKS) if f"on({x},{y})" in true}
    above = set(on)
    while True:
        more = {(x, y) for x, z in above for z2, y in above if z == z2} - above
        if not more:
            break
        above |= more
    out = {}
    for x in BLOCKS:
        out[f"clear({x})"] = f"holding({x})" not in true and not any((y, x) in on for y in BLOCKS)
        out[f"free({x})"] = not any((y, x) in above for y in BLOCKS)
        for y in BLOCKS:
            out[f"above({x},{y})"] = (x, y) in above
    return out


class Fixed:
    """An old-style estimator that answers one bit row per image (the image is the row)."""

    domain_pddl, problem_pddl = DOMAIN, PROBLEM

    def __init__(self, task, noise: dict[str, float] | None = None):
        self.task = task
        self.noise = noise or {}

    def estimate_probabilities(self, images):
        probs = {f: (0.95 if v else 0.05) for f, v in zip(self.task.features, images)}
        return {**probs, **self.noise}


@pytest.fixture(scope="module")
def derived():
    t = load_task(DOMAIN, PROBLEM)
    return t, StateSpace.build(t)


def test_every_derived_atom_is_reported_with_its_value_in_the_state(derived):
    t, sp = derived
    ce = ConstrainedEstimator(Fixed(t), ThresholdSampler(t))
    names = set(by_hand(set()))
    assert names == {n for n in ce.predicates if t.is_derived_name(n)}
    seen = set()
    for i in range(len(sp)):
        bits = sp.bits(i)
        state = ce(bits)
        assert [state[f] for f in t.features] == bits.tolist()
        want = by_hand({f for f, v in zip(t.features, bits) if v})
        assert {n: state[n] for n in names} == want, sp.atoms(i)
        seen.add(tuple(sorted(want.items())))
    assert len(seen) > 10  # the derived atoms do vary with the state


def test_derived_values_follow_the_constrained_state_not_the_estimator(derived):
    """An estimator's answers for derived atoms are ignored (like a static atom's): what is
    reported is computed from the state the sampler returns."""
    t, sp = derived
    lie = {n: 0.99 for n in by_hand(set())}  # claims every derived atom
    ce = ConstrainedEstimator(Fixed(t, lie), MaxSatSampler(t))
    for i in (0, len(sp) // 2, len(sp) - 1):
        est = ce.estimate(sp.bits(i))
        true = {f for f in t.features if est.state[f]}
        assert {n: est.state[n] for n in lie} == by_hand(true)
        assert t.goal_satisfied({f: est.state[f] for f in t.features}) == (by_hand(true)["above(a,c)"] and by_hand(true)["free(b)"])
