"""`ConstrainedEstimator` as a drop-in for the real s3e 0.5.0 `SemanticStateEstimator`.

The VLM is `tests/offline_vlm.OfflineVLM`: answers from a known true state plus seeded noise.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

# s3e[pddl] 0.5.0 is a test dependency (the dev extra): these imports fail loudly without it
from conftest import problem_paths, space, task
from offline_vlm import OfflineVLM, scene
from s3e import CalibrationExample, CalibrationSet, PlattCalibrator, SemanticStateEstimator
from s3e.pddl import ground_predicates, parse_domain_problem

from fss_sat import InputError
from fss_sat.adapters import ConstrainedEstimate, ConstrainedEstimator
from fss_sat.features import state_to_dict
from fss_sat.samplers import (
    CompiledSampler,
    ExactSampler,
    GreedyCoocSampler,
    MaxSatSampler,
    Sampler,
    ThresholdSampler,
)

# s3e and the offline VLM's images (Pillow) at import: every test here needs both
pytestmark = [pytest.mark.s3e, pytest.mark.vision]

PROBLEMS = [("tables", "p01"), ("blocksworld", "p03"), ("hanoi", "p03")]


def truth(domain: str, problem: str, k: int = 0) -> dict[str, bool]:
    """Reachable state `k` of the problem over every atom s3e grounds (statics from `:init`)."""
    t = task(domain, problem)
    statics = {str(a) for a in t.static_atoms}
    keys = ground_predicates(parse_domain_problem(*problem_paths(domain, problem)))
    M = space(domain, problem).bit_matrix()
    return {k_: k_ in statics for k_ in keys} | state_to_dict(t, M[k % len(M)])


def s3e_for(domain: str, problem: str, k: int = 0, **vlm_kw):
    vlm = OfflineVLM(truth(domain, problem, k), **vlm_kw)
    return SemanticStateEstimator.from_pddl(*problem_paths(domain, problem), vlm=vlm), vlm


def valid(domain: str, problem: str, state: dict[str, bool]) -> bool:
    t = task(domain, problem)
    return bool(space(domain, problem).contains(np.array([state[f] for f in t.features])))


class OldStyle:
    """The old protocol only: `estimate_probabilities(images) -> dict`."""

    def __init__(self, estimator):
        self.inner = estimator

    def estimate_probabilities(self, images):
        return self.inner.estimate(images).probabilities()


# ------------------------------------------------------------------------- offline VLM
def test_offline_vlm_is_deterministic_per_seed_scene_and_prompt():
    a = OfflineVLM(truth("tables", "p01"), seed=1)
    b = OfflineVLM(truth("tables", "p01"), seed=1)
    c = OfflineVLM(truth("tables", "p01"), seed=2)
    prompt = "on-table(milk-carton,wood-table)"
    assert a.p_true(scene(0), prompt) == b.p_true(scene(0), prompt)
    assert a.p_true(scene(0), prompt) != c.p_true(scene(0), prompt)
    assert a.p_true(scene(0), prompt) != a.p_true(scene(1), prompt)
    assert a.atom_of(f"Is {prompt} true?") == prompt
    est = SemanticStateEstimator.from_pddl(*problem_paths("tables", "p01"), vlm=a)
    assert est.estimate(scene(3)).probabilities() == est.estimate(scene(3)).probabilities()


# ------------------------------------------------------------------------- the drop-in
@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_from_pddl_gives_valid_states_over_every_s3e_atom(domain, problem):
    est, vlm = s3e_for(domain, problem, k=2, noise=1.5)
    ce = ConstrainedEstimator(est)
    t = task(domain, problem)
    assert isinstance(ce.sampler, MaxSatSampler) and ce.task.features == t.features
    assert ce.predicates == est.predicates
    for i in range(4):
        state = ce(scene(i))
        assert list(state) == est.predicates  # s3e's keys, in s3e's order
        assert valid(domain, problem, state)
        assert all(state[k] == vlm.state[k] for k in state if k not in t.index)  # statics from :init
    result = ce.estimate(scene(0))
    assert isinstance(result, ConstrainedEstimate) and result.state == ce(scene(0))
    assert list(result.probabilities) == list(t.features) and result.confidence == 0.5
    assert result.predictions.probabilities() == est.estimate(scene(0), predicates=result.asked).probabilities()
    assert result.state == ce.estimate(scene(0), predicates=est.predicates).state  # asking everything: the same state


def test_heavy_noise_breaks_thresholding_but_never_the_constrained_state():
    est, _ = s3e_for("blocksworld", "p03", k=5, noise=4.0)
    ce = ConstrainedEstimator(est)
    raw_invalid = 0
    for i in range(12):
        raw_invalid += not valid("blocksworld", "p03", est(scene(i)))
        assert valid("blocksworld", "p03", ce(scene(i)))
    assert raw_invalid > 0


def up_values(up_state, up_problem, state):
    from s3e.pddl import ground_predicate_str_to_fnode

    return {k: up_state.get_value(ground_predicate_str_to_fnode(up_problem, k)).bool_constant_value() for k in state}


@pytest.mark.planner
def test_to_up_state_holds_the_state_and_the_statics():
    est, _ = s3e_for("hanoi", "p03", k=1, noise=2.0)
    ce = ConstrainedEstimator(est)
    state = ce(scene(0))
    assert state["smaller(peg1,d1)"] and not state["smaller(d1,d3)"]
    assert up_values(ce.to_up_state(state), est.up_problem, state) == state
    features_only = {f: state[f] for f in ce.task.features}  # statics come from :init
    assert up_values(ce.to_up_state(features_only), est.up_problem, state) == state
    # without an estimator's to_up_state: built from the task's PDDL
    old = ConstrainedEstimator(OldStyle(est), MaxSatSampler(task("hanoi", "p03")))
    state = old(scene(0))
    assert state["smaller(peg1,d1)"]
    assert up_values(old.to_up_state(state), est.up_problem, state) == state


def test_to_up_state_without_unified_planning_says_what_to_install(monkeypatch):
    est, _ = s3e_for("tables", "p01")
    ce = ConstrainedEstimator(OldStyle(est), MaxSatSampler(task("tables", "p01")))
    state = ce(scene(0))
    monkeypatch.setitem(sys.modules, "unified_planning.io", None)
    with pytest.raises(InputError, match=r"pip install 'fss_sat\[planning\]'"):
        ce.to_up_state(state)


def test_platt_calibrator_passes_through():
    est, vlm = s3e_for("tables", "p01", k=0, noise=1.0, margin=0.7)
    examples = []
    for i in range(8):  # offline-collected data: a labelled scene per reachable state
        vlm.state = truth("tables", "p01", k=i)
        examples.append(CalibrationExample(images=scene(100 + i), state_dict=dict(vlm.state)))
    data = CalibrationSet.collect(est, examples)
    cal = PlattCalibrator.fit(data, scope="global")
    vlm.state = truth("tables", "p01", k=3)
    ce = ConstrainedEstimator(est)
    result = ce.estimate(scene(7), calibrator=cal)
    expected = est.estimate(scene(7), calibrator=cal).probabilities()
    assert result.predictions.probabilities() == expected
    assert result.probabilities == {f: expected[f] for f in task("tables", "p01").features}
    assert result.probabilities != ce.estimate(scene(7)).probabilities  # the calibration did something
    assert valid("tables", "p01", result.state)


def test_predicates_subset_leaves_the_rest_at_the_prior():
    est, vlm = s3e_for("blocksworld", "p03", k=4, noise=1.0)
    ce = ConstrainedEstimator(est)
    subset = [p for p in est.predicates if p.startswith("on(")]
    before = vlm.calls
    result = ce.estimate(scene(0), predicates=subset)
    assert vlm.calls - before == len(subset)
    assert list(result.predictions) == subset
    assert all(result.probabilities[f] == 0.5 for f in result.probabilities if f not in subset)
    assert all(result.probabilities[f] != 0.5 for f in subset)
    assert valid("blocksworld", "p03", result.state) and list(result.state) == est.predicates
    with pytest.raises(InputError, match=r"unknown atom 'on\(a,zz\)'"):
        ce.estimate(scene(0), predicates=["on(a,zz)"])
    with pytest.raises(InputError, match="must be a list of atoms"):
        ce.estimate(scene(0), predicates="on(a,b)")


def test_abstaining_answers_are_the_prior():
    abstain = {"clear(a)", "handempty()"}
    est, _ = s3e_for("blocksworld", "p03", k=4, abstain=abstain)
    ce = ConstrainedEstimator(est)
    with pytest.warns(UserWarning, match="no answer"):
        result = ce.estimate(scene(0))
    assert {f for f, p in result.probabilities.items() if p == 0.5} == abstain | set(result.skipped)
    assert valid("blocksworld", "p03", result.state)


def test_confidence_is_the_threshold_prior():
    est, _ = s3e_for("tables", "p02", k=3, noise=2.5)
    t = task("tables", "p02")
    mine = MaxSatSampler(t, backend="rc2")
    ce = ConstrainedEstimator(est, mine)
    for i in range(6):
        probs = est.estimate(scene(i)).probabilities()
        counts = []
        for c in (0.1, 0.5, 0.9):
            state = ce(scene(i), confidence=c)
            assert {f: state[f] for f in t.features} == MaxSatSampler(t, threshold=c)(probs)
            counts.append(sum(state[f] for f in t.features))
        assert counts[0] >= counts[1] >= counts[2]
    assert mine.threshold == 0.5 and len(ce._derived) == 2  # one copy per distinct confidence
    est.confidence = 0.9  # the default follows the estimator's own confidence
    assert ce.confidence == 0.9 and ce(scene(0)) == ce(scene(0), confidence=0.9)
    for bad in (0.0, 1.0, True, "0.5", float("nan")):
        with pytest.raises(InputError, match="confidence must be"):
            ce(scene(0), confidence=bad)


def frames(domain: str, problem: str, n: int, seed: int) -> np.ndarray:
    t, M = task(domain, problem), space(domain, problem).bit_matrix()
    rng = np.random.default_rng(seed)
    logits = np.where(M[rng.integers(0, len(M), n)], 1.0, -1.0) + rng.normal(0, 2.0, (n, t.n_features))
    return 1 / (1 + np.exp(-logits))


class Rows:
    def __init__(self, t, P):
        self.t, self.P = t, P

    def estimate_probabilities(self, i):
        return {f: float(p) for f, p in zip(self.t.features, self.P[i])}


KINDS = [
    lambda t: ThresholdSampler(t), lambda t: GreedyCoocSampler(t), lambda t: MaxSatSampler(t, backend="rc2"),
    lambda t: MaxSatSampler(t), lambda t: ExactSampler(t), lambda t: CompiledSampler(t),
]


@pytest.mark.parametrize("make", KINDS, ids=["threshold", "greedy", "rc2", "cpsat", "exact", "compiled"])
def test_threshold_copies_act_like_fresh_samplers(make):
    d, p = "blocksworld", "p04"  # cycles: MaxSAT's lazy bans are shared by the copies
    t = task(d, p)
    P = frames(d, p, 12, seed=5)
    base = make(t)
    ce = ConstrainedEstimator(Rows(t, P), base)
    at_half = [ce(i) for i in range(len(P))]
    for c in (0.2, 0.8):
        fresh = make(t)
        fresh.threshold = c
        want = fresh.predict(P)
        for i in range(len(P)):
            state = ce(i, confidence=c)
            assert [state[f] for f in t.features] == want[i].tolist()
    assert base.threshold == 0.5 and [ce(i) for i in range(len(P))] == at_half


def test_set_problem_switches_to_another_problem():
    est, vlm = s3e_for("tables", "p01", k=2)
    ce = ConstrainedEstimator(est, MaxSatSampler(task("tables", "p01"), backend="rc2", timeout=5.0))
    ce(scene(0), confidence=0.7)
    vlm.state = truth("tables", "p02", k=6)
    ce.set_problem(*problem_paths("tables", "p02"))
    assert ce.task.features == task("tables", "p02").features and est.predicates == list(vlm.state)
    assert isinstance(ce.sampler, MaxSatSampler) and ce.sampler.backend == "rc2" and ce.sampler.timeout == 5.0
    assert ce._derived == {}
    for i in range(3):
        assert valid("tables", "p02", ce(scene(i)))
    # a sampler of the new problem may be passed in; one of another problem is refused
    ce.set_problem(*problem_paths("tables", "p03"), sampler=ExactSampler(task("tables", "p03")))
    vlm.state = truth("tables", "p03", k=1)
    assert isinstance(ce.sampler, ExactSampler) and valid("tables", "p03", ce(scene(0)))
    est.set_problem(*problem_paths("tables", "p02"))  # behind the wrapper's back
    with pytest.raises(InputError, match=r"problem changed: switch both with ce.set_problem"):
        ce(scene(0))
    with pytest.raises(InputError, match=f"sampler is bound to {task('tables', 'p01').name}, not to"):
        ce.set_problem(*problem_paths("tables", "p02"), sampler=MaxSatSampler(task("tables", "p01")))


class NeedsData(Sampler):
    requires_data = True


def test_set_problem_refuses_to_rebuild_a_sampler_that_needs_data():
    est, _ = s3e_for("tables", "p01")
    ce = ConstrainedEstimator(est, NeedsData(task("tables", "p01")))
    with pytest.raises(InputError, match=r"set_problem\(domain, problem, sampler=\.\.\.\)"):
        ce.set_problem(*problem_paths("tables", "p02"))
    assert est.problem_pddl == problem_paths("tables", "p01")[1]  # nothing changed


def test_pddl_as_strings():
    dpath, ppath = problem_paths("hanoi", "p03")
    dtext, ptext = Path(dpath).read_text(), Path(ppath).read_text()
    vlm = OfflineVLM(truth("hanoi", "p03", k=4), noise=2.0)
    est = SemanticStateEstimator.from_pddl(dtext, ptext, vlm=vlm)
    ce = ConstrainedEstimator(est)
    state = ce(scene(0))
    assert valid("hanoi", "p03", state) and state["smaller(peg1,d1)"]
    assert up_values(ce.to_up_state(state), est.up_problem, state) == state
    old = ConstrainedEstimator(OldStyle(est), ce.sampler)
    old._pddl = (dtext, ptext)  # the text fallback of to_up_state
    assert up_values(old.to_up_state(state), est.up_problem, state) == state
    p04 = Path(problem_paths("hanoi", "p04")[1]).read_text()
    vlm.state = truth("hanoi", "p04", k=2)
    ce.set_problem(dtext, p04)
    assert est.problem_pddl == p04 and valid("hanoi", "p04", ce(scene(1)))


def test_estimate_averaged_and_estimate_probabilities():
    est, _ = s3e_for("blocksworld", "p03", k=7, noise=2.0)
    ce = ConstrainedEstimator(est)
    scenes = [scene(i) for i in range(3)]
    result = ce.estimate_averaged(scenes)
    assert result.predictions.probabilities() == est.estimate_averaged(scenes, predicates=result.asked).probabilities()
    assert valid("blocksworld", "p03", result.state)
    assert ce.estimate_probabilities(scenes[0]) == est.estimate(scenes[0]).probabilities()
    with pytest.raises(InputError, match="at least one scene"):
        ce.estimate_averaged([])
    old = ConstrainedEstimator(OldStyle(est), ce.sampler)
    mean = {k: np.mean([est.estimate(s).probabilities()[k] for s in scenes]) for k in est.predicates}
    assert old.estimate_averaged(scenes).probabilities == pytest.approx({f: mean[f] for f in ce.task.features})
    with pytest.raises(InputError, match="needs an s3e estimator"):
        old.estimate(scenes[0], predicates=["handempty()"])


def test_clear_errors_for_what_cannot_be_wrapped():
    with pytest.raises(InputError, match="has no estimate_probabilities"):
        ConstrainedEstimator(object())
    est, _ = s3e_for("tables", "p01")
    with pytest.raises(InputError, match="pass a sampler"):
        ConstrainedEstimator(OldStyle(est))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bare = SemanticStateEstimator(["robot-gripper-empty()"], vlm=est.engine.backend)
    with pytest.raises(InputError, match="pass a sampler"):
        ConstrainedEstimator(bare)
    with pytest.raises(InputError, match=f"is not an atom of {task('tables', 'p01').name}"):
        ConstrainedEstimator(s3e_for("tables", "p02")[0], MaxSatSampler(task("tables", "p01")))
    with pytest.raises(InputError, match=f"of {task('tables', 'p02').name} is not among the estimator's"):
        ConstrainedEstimator(est, MaxSatSampler(task("tables", "p02")))
    with pytest.raises(InputError, match="fss_sat sampler"):
        ConstrainedEstimator(est, sampler="maxsat")
    assert ConstrainedEstimator(est).engine is est.engine  # other attributes are the estimator's


# ------------------------------------------------------------------------- estimate in, plan out
@pytest.mark.slow
@pytest.mark.planner
@pytest.mark.parametrize("domain,problem", [("tables", "p02"), ("hanoi", "p03")])
def test_s3e_state_in_plan_out_valid_from_the_true_state(domain, problem):
    from test_planning import validator_says

    from fss_sat.planning import Planner, execute

    t = task(domain, problem)
    M = space(domain, problem).bit_matrix()
    with Planner(timeout=60.0) as planner:
        for k in (1, 5):
            est, vlm = s3e_for(domain, problem, k=k, noise=0.5)
            true_bits = M[k % len(M)]
            state = ConstrainedEstimator(est)(scene(k))
            assert est.to_up_state(state) is not None
            bits = np.array([state[f] for f in t.features])
            np.testing.assert_array_equal(bits, true_bits)  # low noise: the valid state is the truth
            out = planner.plan_state(t, state)
            assert out.status == "found", out.message
            assert execute(t, true_bits, out.plan)
            assert validator_says(t, true_bits, out.plan)  # unified-planning agrees, on the original PDDL
