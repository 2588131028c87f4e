"""Synthetic estimators: each noise part does what it says, presets are seeded and calibrated."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import space, task

from fss_sat.errors import InputError
from fss_sat.evaluation import metrics as M
from fss_sat.evaluation.estimators import (
    EstimatorContext,
    FeatureBias,
    GraspAmbiguity,
    GroupConfusion,
    LogitNoise,
    NoiseModel,
    Temperature,
    estimate,
    exactly_one_groups,
    fraction_false,
    load_probabilities,
    preset,
)
from fss_sat.evaluation.trajectories import Trajectory, load_trajectory, random_walk, save_trajectory
from fss_sat.io import write_probabilities


def _sig(z):
    return 1 / (1 + np.exp(-z))


def _walk(domain="tables", problem="p01", n=60, seed=0, fail_prob=0.2):
    t = task(domain, problem)
    return t, random_walk(t, n, fail_prob=fail_prob, random_state=seed)


def test_presets_are_seeded_and_in_range():
    t, w = _walk()
    for name in ("vlm", "vlm-instruct"):
        a = estimate(t, w, name, 3)
        assert a.shape == w.states.shape and (a > 0).all() and (a < 1).all()
        assert np.array_equal(a, estimate(t, w, name, 3))
        assert np.array_equal(a, estimate(t, w, name, np.random.default_rng(3)))
        assert not np.array_equal(a, estimate(t, w, name, 4))


def test_noiseless_model_is_the_truth_at_margin():
    t, w = _walk()
    P = NoiseModel("clean", margin=3.0).probabilities(t, w, 0)
    assert np.allclose(P, np.where(w.states, _sig(3.0), _sig(-3.0)))
    assert np.array_equal(P >= 0.5, w.states)


def test_grasp_ambiguity_after_picks_only():
    t, w = _walk(n=80)
    model = NoiseModel("g", margin=3.0, parts=(GraspAmbiguity(prob=1.0, old_logit=2.0, new_logit=0.0),))
    P = model.probabilities(t, w, 0)
    picks = [k for k, a in enumerate(w.actions) if a is not None and t.actions[a].name == "pick-up"]
    assert picks and any(w.failed[k] for k in picks) and any(not w.failed[k] for k in picks)
    for k in picks:
        act = t.actions[w.actions[k]]
        item, table = act.args
        assert P[k, t.index[f"on-table({item},{table})"]] == pytest.approx(_sig(2.0))  # still looks on its table
        assert P[k, t.index[f"robot-gripping({item})"]] == pytest.approx(0.5)  # uncertain
        assert P[k, t.index["robot-gripper-empty()"]] == pytest.approx(0.5)
    others = [k for k in range(len(w.actions)) if k not in picks]
    assert np.allclose(P[others], np.where(w.states[others], _sig(3.0), _sig(-3.0)))


def test_vlm_instruct_is_vlm_without_grasp_ambiguity():
    for dom in ("tables", "realrobot", "blocksworld"):
        vlm, ins = preset("vlm", dom), preset("vlm-instruct", dom)
        assert vlm.part(GraspAmbiguity) is not None and ins.part(GraspAmbiguity) is None
        assert vlm.without(GraspAmbiguity).parts == ins.parts
    assert preset("vlm", "tables").part(GraspAmbiguity).predicates == ("robot-gripping",)
    t, w = _walk(n=80)
    a, b = estimate(t, w, "vlm", 5), estimate(t, w, "vlm-instruct", 5)
    picks = [k for k, x in enumerate(w.actions) if x is not None and t.actions[x].name == "pick-up"]
    rest = [k for k in range(80) if k not in picks]
    assert np.array_equal(a[rest], b[rest]) and not np.array_equal(a[picks], b[picks])  # paired draws
    assert preset("vlm", "realrobot").part(GraspAmbiguity).predicates == ("robot-holding-in-air",)


def test_grasp_ambiguity_lowers_the_held_atom_after_successful_picks():
    t, w = _walk("realrobot", "p02", n=400, seed=1)
    ok = [k for k, a in enumerate(w.actions) if a is not None and t.actions[a].name == "pick-up" and not w.failed[k]]
    held = [t.index[f"robot-holding-in-air({t.actions[w.actions[k]].args[0]})"] for k in ok]
    p_vlm = estimate(t, w, "vlm", 0)[ok, held].mean()
    p_ins = estimate(t, w, "vlm-instruct", 0)[ok, held].mean()
    assert p_vlm < 0.6 < p_ins


def _ctx(states, groups, seed=0):
    t = task("tables", "p01")
    n = states.shape[0]
    return EstimatorContext(t, states, (None,) * n, np.zeros(n, dtype=bool), groups, seed)


def test_group_confusion_moves_probability_to_a_sibling_only():
    t = task("tables", "p01")
    g = np.array([0, 1, 2, 9])  # milk-carton: on wood / white / black table, or gripped
    X = np.zeros((200, t.n_features), dtype=bool)
    X[:, 0] = True
    z = np.where(X, 3.0, -3.0)
    out = GroupConfusion(rate=1.0, leak_low=0.5, leak_high=0.5).apply(z, _ctx(X, (g,)), np.random.default_rng(0))
    p, q = _sig(z), _sig(out)
    assert np.allclose(q[:, 0], p[:, 0] * 0.5)  # half of the true member's probability left it
    gained = q[:, [1, 2, 9]] - p[:, [1, 2, 9]]
    assert np.allclose(gained.sum(axis=1), p[:, 0] * 0.5)  # and went to exactly one sibling
    assert ((gained > 1e-9).sum(axis=1) == 1).all()
    assert len({int(np.argmax(r)) for r in gained}) == 3  # every sibling is chosen sometimes
    rest = [i for i in range(t.n_features) if i not in g]
    assert np.array_equal(out[:, rest], z[:, rest])
    none = GroupConfusion(rate=0.0).apply(z, _ctx(X, (g,)), np.random.default_rng(0))
    assert np.array_equal(none, z)


def test_groups_come_from_exactly_one_invariants():
    t = task("tables", "p01")
    groups = [[t.features[i] for i in g] for g in exactly_one_groups(t)]
    assert ["on-table(milk-carton,wood-table)", "on-table(milk-carton,white-table)", "on-table(milk-carton,black-table)", "robot-gripping(milk-carton)"] in groups
    assert ["robot-gripping(milk-carton)", "robot-gripping(green-bottle)", "robot-gripping(red-apple)", "robot-gripper-empty()"] in groups


def test_temperature_and_noise_parts():
    t, w = _walk()
    z = np.where(w.states, 2.0, -2.0)
    ctx = _ctx(w.states, ())
    assert np.allclose(Temperature(0.5).apply(z, ctx, np.random.default_rng(0)), z * 2)
    with pytest.raises(InputError, match="temperature"):
        Temperature(0.0)
    noisy = LogitNoise(1.0).apply(z, ctx, np.random.default_rng(0))
    assert abs((noisy - z).std() - 1.0) < 0.1


def test_feature_bias_is_a_property_of_the_estimator():
    t, w = _walk()
    model = NoiseModel("b", margin=2.0, parts=(FeatureBias(1.0),))
    a = model.probabilities(t, w, 0, estimator_seed=7)
    b = model.probabilities(t, w, 99, estimator_seed=7)  # another frame seed, same estimator
    c = model.probabilities(t, w, 0, estimator_seed=8)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    offset = np.log(a / (1 - a)) - np.where(w.states, 2.0, -2.0)
    assert np.allclose(offset, offset[0])  # one offset per feature, all frames


def test_with_part_replaces_or_inserts_before_temperature():
    m = preset("vlm-instruct", "tables")
    assert m.with_part(LogitNoise(3.0)).part(LogitNoise).sigma == 3.0
    added = m.with_part(GraspAmbiguity())
    assert isinstance(added.parts[-1], Temperature) and added.part(GraspAmbiguity) is not None


def test_bare_states_and_errors():
    t, w = _walk()
    P = estimate(t, w.states, "vlm", 0)  # no actions: no grasp ambiguity
    assert P.shape == w.states.shape
    with pytest.raises(InputError, match="unknown estimator"):
        preset("gpt", "tables")
    with pytest.raises(InputError, match="columns"):
        estimate(t, w.states[:, :3], "vlm", 0)
    assert preset("vlm", "gripper").part(GraspAmbiguity).predicates[-1] == "carry"


@pytest.mark.parametrize("domain,problem", [("tables", "p03"), ("realrobot", "p03")])
@pytest.mark.parametrize("name", ["vlm", "vlm-instruct"])
def test_preset_calibration(domain, problem, name):
    """About 75-80% false labels; raw thresholded states rarely valid; raw PR-AUC mid-range."""
    t, sp = task(domain, problem), space(domain, problem)
    keep = ~M.dead_atoms(t, sp)
    for seed in (0, 1):
        w = random_walk(t, 300, fail_prob=0.1, random_state=[seed, 1])
        P = estimate(t, w, name, [seed, 3], estimator_seed=seed)
        assert 0.7 <= fraction_false(w.states, keep) <= 0.82
        assert M.validity(P >= 0.5, sp) < 0.051
        assert M.validity_auc(lambda th, Q: Q >= th, P, sp) < 0.051
        assert 0.6 <= M.micro_pr_auc(w.states, P, keep) <= 0.85


def test_load_probabilities_round_trip(tmp_path):
    t, w = _walk()
    P = estimate(t, w, "vlm", 0)
    path = tmp_path / "p.csv"
    write_probabilities(t, P, path, digits=9)
    assert np.allclose(load_probabilities(t, path), P, atol=1e-9)
    with pytest.raises(InputError, match="not found"):
        load_probabilities(t, tmp_path / "missing.csv")


def test_trajectory_save_load_round_trip(tmp_path):
    t, w = _walk(n=40, fail_prob=0.3)
    save_trajectory(t, w, tmp_path / "s.csv", actions_path=tmp_path / "a.txt")
    back = load_trajectory(t, tmp_path / "s.csv", actions_path=tmp_path / "a.txt")
    assert np.array_equal(back.states, w.states)
    assert back.actions == w.actions
    assert np.array_equal(back.failed, w.failed)
    bare = load_trajectory(t, tmp_path / "s.csv")
    assert isinstance(bare, Trajectory) and bare.actions == (None,) * 40
    lines = (tmp_path / "a.txt").read_text().splitlines()
    lines[1] = "put-down(milk-carton,wood-table)"  # not applicable: the gripper starts empty
    (tmp_path / "bad.txt").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="before frame 1 is not applicable"):
        load_trajectory(t, tmp_path / "s.csv", actions_path=tmp_path / "bad.txt")


def test_grasp_ambiguity_uses_the_effects_that_fire():
    """ADL briefcase: `move` adds `at(p,to)` only for the portables inside (a conditional
    effect). Oracle: Task.apply on the state before the (possibly failed) move, whose changes
    are exactly its effects in this domain (added atoms were false, deleted ones true)."""
    from conftest import DATA

    from fss_sat import load_task

    t = load_task(str(DATA / "adl" / "briefcase.pddl"), str(DATA / "adl" / "briefcase_p1.pddl"))
    w = random_walk(t, 300, fail_prob=0.3, random_state=2)
    part = GraspAmbiguity(predicates=("at",), prob=1.0, old_logit=7.0, new_logit=-7.0)
    z = np.where(w.states, 3.0, -3.0)
    out = part.apply(z, EstimatorContext(t, w.states, w.actions, w.failed, (), 0), np.random.default_rng(0))
    want = z.copy()
    hit = 0
    for k in range(1, len(w.actions)):
        prev = w.states[k - 1]
        nxt = t.apply(prev, t.actions[w.actions[k]])
        added, gone = np.flatnonzero(nxt & ~prev), np.flatnonzero(prev & ~nxt)
        held = [i for i in added if t.atoms[i].predicate == "at"]
        if not held:
            continue
        hit += 1
        items = {a for i in held for a in t.atoms[i].args}
        for i in gone:
            want[k, i] = 7.0 if items & set(t.atoms[i].args) else -7.0
        want[k, added] = -7.0
    assert hit >= 10 and any(w.failed[k] for k in range(len(w.actions)) if not np.array_equal(out[k], z[k]))
    assert np.array_equal(out, want)
