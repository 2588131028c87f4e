"""Asking the VLM less: `ConstrainedEstimator`'s default skips known atoms, and
`estimate_active` asks one atom at a time, with the real s3e 0.5.0 estimator.

The VLM is `tests/offline_vlm.OfflineVLM` (logit +-2 plus N(0, 1) noise, seeded per scene and
prompt), extended here to record which atom each prompt asked.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import problem_paths, space, task
from offline_vlm import OfflineVLM, scene
from s3e import SemanticStateEstimator
from test_s3e import truth, valid

from fss_sat import InputError
from fss_sat.adapters import ActiveEstimate, ConstrainedEstimator
from fss_sat.querying import ObservationModel
from fss_sat.samplers import CompiledSampler, MaxSatSampler, ThresholdSampler

pytestmark = [pytest.mark.s3e, pytest.mark.vision]

# held-out style: kitchen-like (tables p03, 26 atoms), hanoi p03 (42 with statics), blocksworld p03 (19)
PROBLEMS = [("tables", "p03"), ("hanoi", "p03"), ("blocksworld", "p03")]


class RecordingVLM(OfflineVLM):
    """`OfflineVLM` that keeps the atom of every prompt, in order."""

    def __init__(self, state, **kw):
        super().__init__(state, **kw)
        self.asked: list[str] = []

    def query(self, images, prompt, *args, **kw):
        self.asked.append(self.atom_of(prompt))
        return super().query(images, prompt, *args, **kw)


def estimator(domain, problem, k=0, **kw):
    vlm = RecordingVLM(truth(domain, problem, k), **kw)
    return SemanticStateEstimator.from_pddl(*problem_paths(domain, problem), vlm=vlm), vlm


def known_atoms(domain, problem):
    """Statics, and the features false or true in every reachable state (BFS, the oracle)."""
    t, M = task(domain, problem), space(domain, problem).bit_matrix()
    forced = {f for f, dead, const in zip(t.features, ~M.any(axis=0), M.all(axis=0)) if dead or const}
    return forced | {k for k in truth(domain, problem) if k not in t.index}


# ------------------------------------------------------------------ never ask what is known
@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_the_default_estimate_never_asks_a_static_or_forced_atom(domain, problem):
    est, vlm = estimator(domain, problem, k=3)
    ce = ConstrainedEstimator(est)
    known = known_atoms(domain, problem)
    for i in range(3):
        vlm.asked.clear()
        result = ce.estimate(scene(i))
        assert vlm.asked and not known & set(vlm.asked)
        assert set(result.asked) == set(vlm.asked) and set(result.skipped) == known & set(est.predicates)
        assert result.prompts_saved == len(est.predicates) - len(vlm.asked)
        assert result.state == ce.estimate(scene(i), predicates=est.predicates).state  # same as asking all


def test_hanoi_saves_the_prompts_its_init_and_constraints_settle():
    est, vlm = estimator("hanoi", "p03")
    result = ConstrainedEstimator(est).estimate(scene(0))
    assert len(est.predicates) == 42 and len(vlm.asked) == 17 and result.prompts_saved == 25


def test_a_sampler_that_does_not_enforce_the_constraints_is_asked_every_feature():
    est, vlm = estimator("hanoi", "p03")
    ce = ConstrainedEstimator(est, ThresholdSampler(task("hanoi", "p03")))
    ce.estimate(scene(0))
    assert set(vlm.asked) == set(task("hanoi", "p03").features)  # statics still skipped, forced atoms asked


# ------------------------------------------------------------------ active querying
def fitted_observation(domain, problem, scenes=range(100, 106)):
    """The VLM's observation model from calibration scenes whose true state is known."""
    ps, ts = [], []
    for k in scenes:
        est, vlm = estimator(domain, problem, k=k)
        ce = ConstrainedEstimator(est)
        got = est.estimate(scene(k), predicates=list(ce.open_predicates())).probabilities()
        ps += [got[p] for p in ce.open_predicates()]
        ts += [vlm.state[p] for p in ce.open_predicates()]
    return ObservationModel.fit(ps, ts)


@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_active_states_are_valid_and_ask_only_open_atoms(domain, problem):
    known = known_atoms(domain, problem)
    for k in range(4):
        est, vlm = estimator(domain, problem, k=k)
        ce = ConstrainedEstimator(est)
        result = ce.estimate_active(scene(k), random_state=k)
        assert isinstance(result, ActiveEstimate) and valid(domain, problem, result.state)
        assert list(result.queried) == vlm.asked and not known & set(vlm.asked)
        assert result.prompts == len(vlm.asked) <= result.open == len(ce.open_predicates())
        assert list(result.probabilities) == list(result.queried) and result.confidence >= 0.95
        assert list(result.state) == est.predicates


@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_a_budget_of_every_open_atom_gives_exactly_the_all_atoms_state(domain, problem):
    for k in range(3):
        est, vlm = estimator(domain, problem, k=k, noise=2.0)
        ce = ConstrainedEstimator(est)
        everything = ce.estimate(scene(k), predicates=est.predicates).state
        result = ce.estimate_active(scene(k), target=1.0, budget=len(ce.open_predicates()))
        assert result.state == everything and result.stopped == "all asked"
        assert sorted(vlm.asked[-result.prompts:]) == sorted(ce.open_predicates())
        capped = ce.estimate_active(scene(k), target=1.0, budget=3)
        assert capped.prompts == 3 and capped.stopped == "budget" and valid(domain, problem, capped.state)


@pytest.mark.oracle
@pytest.mark.slow
def test_active_querying_matches_the_all_atoms_state_with_a_third_of_the_prompts():
    """The issue's measure on the offline backend: agreement with the all-atoms constrained state
    on at least 95% of frames, and prompts against s3e's all-atoms count (statics included)."""
    frames = 20
    out = {}
    for domain, problem in PROBLEMS:
        obs = fitted_observation(domain, problem)
        agree, prompts = 0, 0
        for k in range(frames):
            est, vlm = estimator(domain, problem, k=k)
            ce = ConstrainedEstimator(est)
            everything = ce.estimate(scene(k), predicates=est.predicates).state
            before = len(vlm.asked)
            result = ce.estimate_active(scene(k), observation=obs, random_state=k)
            assert len(vlm.asked) - before == result.prompts
            agree += result.state == everything
            prompts += result.prompts
        out[domain] = (agree / frames, prompts / frames / len(est.predicates))
    for domain, (agreement, _) in out.items():
        assert agreement >= 0.95, (domain, out)
    assert out["hanoi"][1] <= 1 / 3 and out["blocksworld"][1] <= 1 / 3, out
    # tables p03 (5 items, 4 tables, a gripper) has 2,304 valid states: 11.2 bits, so under a
    # uniform prior no 9 yes/no answers (a third of 26) can pin the state down; what it takes
    assert out["tables"][1] <= 0.6, out


def test_active_querying_needs_an_estimator_that_can_be_asked_single_atoms():
    est, _ = estimator("tables", "p02")

    class OldStyle:
        def estimate_probabilities(self, images):
            return est.estimate(images).probabilities()

    ce = ConstrainedEstimator(OldStyle(), MaxSatSampler(task("tables", "p02")))
    with pytest.raises(InputError, match="needs an s3e estimator with estimate"):
        ce.estimate_active(scene(0))


def test_bad_answers_and_knobs_are_refused_with_one_line():
    t = task("tables", "p02")

    class Answers:
        def __init__(self, values):
            self.values = values

        def probabilities(self):
            return self.values

    class Bad:
        predicates = list(t.features)

        def estimate(self, images, predicates=None, **kw):
            return Answers({p: 1.5 for p in predicates})

    ce = ConstrainedEstimator(Bad(), CompiledSampler(t))
    with pytest.raises(InputError, match=r"answered 1.5 for '.*': not a probability"):
        ce.estimate_active(scene(0))
    with pytest.raises(InputError, match="target must be"):
        ce.estimate_active(scene(0), target=0)
    with pytest.raises(InputError, match="observation must be an ObservationModel"):
        ce.estimate_active(scene(0), observation={"sigma": 1})


def test_a_compiled_sampler_lends_its_circuit_and_decodes():
    t = task("blocksworld", "p03")
    est, _ = estimator("blocksworld", "p03", k=2)
    cs = CompiledSampler(t).fit()
    ce = ConstrainedEstimator(est, cs)
    result = ce.estimate_active(scene(2), target=1.0)
    assert ce._circuit is cs.compiled_ and result.state == ce.estimate(scene(2), predicates=est.predicates).state
    assert np.isclose(result.confidence, 1.0)


# ------------------------------------------------------------------ a video: the previous frame as prior
def walk_truths(domain, problem, n, seed=0, stay=0.3):
    """Full s3e truth dicts (statics from :init) along a random walk from :init."""
    from fss_sat.features import state_to_dict

    t = task(domain, problem)
    base = truth(domain, problem)
    rng = np.random.default_rng(seed)
    x, out = t.init_bits(), []
    for k in range(n):
        if k and rng.random() > stay:
            acts = t.applicable(x)
            x = t.apply(x, acts[rng.integers(len(acts))])
        out.append(base | state_to_dict(t, x))
    return out


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_on_a_video_a_third_of_the_prompts_gives_the_all_atoms_state(domain, problem):
    """The issue's measure on a video (each frame one action from the last, or none), with the
    previous frame's estimate as the prior: >= 95% agreement, <= 1/3 of s3e's prompts."""
    obs = fitted_observation(domain, problem)
    est, vlm = estimator(domain, problem)
    ce = ConstrainedEstimator(est)
    prev, agree, prompts = None, 0, 0
    truths = walk_truths(domain, problem, 40)
    for k, state in enumerate(truths):
        vlm.state = state
        everything = ce.estimate(scene(k), predicates=est.predicates).state
        before = len(vlm.asked)
        result = ce.estimate_active(scene(k), observation=obs, previous=prev, random_state=k)
        assert len(vlm.asked) - before == result.prompts and valid(domain, problem, result.state)
        agree += result.state == everything
        prompts += result.prompts
        prev = result.state
    assert agree / len(truths) >= 0.95
    assert prompts / len(truths) <= len(est.predicates) / 3


def test_previous_states_are_checked():
    est, _ = estimator("tables", "p02")
    ce = ConstrainedEstimator(est)
    good = ce.estimate(scene(0)).state
    with pytest.raises(InputError, match="unknown atom 'on-table\\(zz,wood-table\\)'"):
        ce.estimate_active(scene(0), previous={**good, "on-table(zz,wood-table)": True})
    missing = dict(list(good.items())[1:])
    with pytest.raises(InputError, match="state gives no value for"):
        ce.estimate_active(scene(0), previous=missing)
    with pytest.raises(InputError, match="previous must be a state dict"):
        ce.estimate_active(scene(0), previous=[True, False])
    assert valid("tables", "p02", ce.estimate_active(scene(1), previous=good).state)
