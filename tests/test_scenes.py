"""Perception from pixels (issue 17): rendering is deterministic, the zero-shot image estimator
reads clean renderings right, camera effects put its error rate in a documented band, and the
s3e backend returns the direct call's probabilities.

Oracles: the ground-truth states the images were rendered from (random walks of the task).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import assert_renders_per_seed, problem_paths, run_cli, slow_unless, task
from PIL import Image

from fss_sat.errors import InputError
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.problems import generated_task
from fss_sat.scenes import (
    CAMERA,
    CameraEffects,
    ImageEstimator,
    layout_for,
    layout_from_spec,
    render_state,
    render_states,
)

PROBLEMS = [("tables", "p03"), ("realrobot", "p03"), ("blocksworld", "p05")]
#: atom error rate of the estimator under `CAMERA` effects, per variant, measured on 300
#: walk frames of each problem (tables 3.6 / 4.1%, realrobot 1.0 / 1.1%, blocksworld 4.5 / 5.1%,
#: vision-instruct / vision; clean renderings: 0-0.4%): the documented band, with margin
CAMERA_BAND = (0.005, 0.12)


def walk(domain, problem, n=150, seed=1):
    t = task(domain, problem)
    return t, random_walk(t, n, random_state=seed).states


@pytest.mark.parametrize("instruct", [True, False])
def test_rendering_is_byte_identical_per_seed(instruct):
    t, S = walk("tables", "p03", 20)
    L = layout_for(t)
    # frame k is drawn from the generator seeded [seed, k]: it does not depend on the other frames
    a = assert_renders_per_seed(t, L, S, CAMERA, instruct, 5)
    assert a[0].dtype == np.uint8 and a[0].ndim == 3


@pytest.mark.parametrize("domain,problem", slow_unless(PROBLEMS, [("blocksworld", "p05")]))
@pytest.mark.parametrize("instruct", [True, False])
def test_clean_renderings_are_read_right(domain, problem, instruct):
    t, S = walk(domain, problem)
    est = ImageEstimator(t)
    P = est.estimate_probabilities(render_states(t, est.layout, S, instruct=instruct, seed=2))
    assert P.shape == S.shape and np.all((P > 0) & (P < 1))
    assert ((P > 0.5) == S).mean() >= 0.99


@pytest.mark.slow
@pytest.mark.parametrize("domain,problem", PROBLEMS)
def test_camera_effects_give_errors_in_the_documented_band(domain, problem):
    t, S = walk(domain, problem, 300)
    est = ImageEstimator(t)
    for instruct in (True, False):
        P = est.estimate_probabilities(render_states(t, est.layout, S, effects=CAMERA, instruct=instruct, seed=4))
        err = ((P > 0.5) != S).mean()
        assert CAMERA_BAND[0] <= err <= CAMERA_BAND[1], (instruct, err)


@pytest.mark.slow
def test_the_grasp_is_ambiguous_only_without_instruct():
    """`vision` hangs a held item just above a support; its on-support atoms are then less sure."""
    t, S = walk("tables", "p03", 300)
    est = ImageEstimator(t)
    held = S[:, [t.index[f] for f in t.features if f.startswith("robot-gripping")]].any(axis=1)
    on = [t.index[f] for f in t.features if f.startswith("on-table")]
    conf = {}
    for instruct in (True, False):
        P = est.estimate_probabilities(render_states(t, est.layout, S[held], instruct=instruct, seed=5))
        wrong_side = np.where(S[held][:, on], 1 - P[:, on], P[:, on])
        conf[instruct] = float(wrong_side.max(axis=1).mean())
    assert conf[False] > conf[True] + 0.1


def test_bad_input_gets_a_clear_error():
    t, S = walk("tables", "p03", 3)
    L = layout_for(t)
    with pytest.raises(InputError, match="features"):
        render_state(t, L, S[0][:-1])
    bad = S[:2].copy()
    bad[1, [t.index[f] for f in t.features if f.startswith("robot-gripping")]] = True
    with pytest.raises(InputError, match="state row 2"):
        render_states(t, L, bad)
    with pytest.raises(InputError, match="brightness"):
        CameraEffects(brightness=2.0)
    est = ImageEstimator(t)
    with pytest.raises(InputError, match="image 2"):
        est.estimate_probabilities([np.zeros((10, 10, 3), np.uint8), np.zeros((10, 10, 2), np.uint8)])  # grayscale H x W is read; 2 channels are not
    with pytest.raises(InputError, match="uint8"):
        est.estimate_probabilities(np.zeros((10, 10, 3)))
    assert est.estimate_probabilities([]).shape == (0, t.n_features)


def test_layout_specs():
    t = task("tables", "p03")
    spec = {"place": "on-table", "held": "robot-gripping", "empty": "robot-gripper-empty", "colours": {"wood-table": [160, 110, 60]}}
    L = layout_from_spec(t, spec)
    assert L.colour("wood-table") == (160, 110, 60) and set(L.regions) <= set(t.objects)
    with pytest.raises(InputError, match="unknown role 'lid'"):
        layout_from_spec(t, {**spec, "lid": "on-table"})
    with pytest.raises(InputError, match="no visual role"):
        layout_from_spec(t, {"place": "on-table"})
    with pytest.raises(InputError, match="arguments"):
        layout_from_spec(t, {"place": "robot-gripping"})
    from fss_sat import load_task

    with pytest.raises(InputError, match="no built-in scene layout"):  # every shipped domain has one: a domain of this file
        layout_for(load_task(KITCHEN, KITCHEN_P))
    g = generated_task("blocksworld", 7)  # a larger generated problem renders and reads too
    S = random_walk(g, 40, random_state=0).states
    est = ImageEstimator(g)
    assert ((est.estimate_probabilities(render_states(g, est.layout, S)) > 0.5) == S).mean() >= 0.99


@pytest.mark.s3e
@pytest.mark.vision
def test_s3e_backend_returns_the_direct_probabilities():
    from s3e import SemanticStateEstimator

    from fss_sat.scenes.s3e_backend import SceneVLM

    t, S = walk("tables", "p01", 6)
    est = ImageEstimator(t)
    s3 = SemanticStateEstimator.from_pddl(*problem_paths("tables", "p01"), vlm=SceneVLM(est))
    for k, row in enumerate(S):
        img = render_state(t, est.layout, row, effects=CAMERA, random_state=k)
        got = s3.estimate([Image.fromarray(img)]).probabilities()
        want = est.estimate_dict(img)
        assert set(want) <= set(got)
        assert max(abs(got[a] - want[a]) for a in want) < 1e-12


@pytest.mark.vision
def test_render_cli_writes_pngs(tmp):
    t, S = walk("tables", "p01", 4)
    states = tmp / "s.csv"
    from fss_sat.io import write_states

    write_states(t, S, states)
    out = tmp / "png"
    r = run_cli("render", *problem_paths("tables", "p01"), "--states", str(states), "-o", str(out), "--effects", "camera")
    assert r.returncode == 0, r.stderr
    files = sorted(out.glob("*.png"))
    assert len(files) == 4
    assert np.asarray(Image.open(files[0])).shape[2] == 3
    again = tmp / "png2"
    run_cli("render", *problem_paths("tables", "p01"), "--states", str(states), "-o", str(again), "--effects", "camera")
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(files, sorted(again.glob("*.png"))))
    bad = run_cli("render", *problem_paths("gripper", "p01"), "--states", str(states), "-o", str(out))
    assert bad.returncode == 2 and bad.stderr.startswith("error:") and "Traceback" not in bad.stderr


def test_vision_presets_run_through_the_bench():
    from fss_sat.evaluation.bench import ROW_KEYS, BenchConfig, resolve_problems, run_bench
    from fss_sat.shipped import domains_root

    cfg = BenchConfig(problems=resolve_problems([], ["tables/p01"], domains_root()), estimators=("vision", "vision-instruct"),
                      samplers=("threshold", "maxsat"), seeds=(0,), frames=30, train_frames=60)
    rows = run_bench(cfg).rows
    assert {(r.estimator, r.sampler) for r in rows} == {(e, s) for e in ("vision", "vision-instruct") for s in ("threshold", "maxsat")}
    assert all(tuple(r.to_dict()) == ROW_KEYS for r in rows)
    assert all(r.validity == 1.0 for r in rows if r.sampler == "maxsat")
    again = run_bench(cfg).rows  # seeded: the renderings and so the rows repeat
    assert [r.micro_pr_auc for r in rows] == [r.micro_pr_auc for r in again]


KITCHEN = """(define (domain kitchen) (:requirements :strips :typing) (:types thing shelf)
  (:predicates (at ?t - thing ?s - shelf) (holding ?t - thing) (hand-free))
  (:action take :parameters (?t - thing ?s - shelf) :precondition (and (at ?t ?s) (hand-free))
    :effect (and (not (at ?t ?s)) (not (hand-free)) (holding ?t)))
  (:action put :parameters (?t - thing ?s - shelf) :precondition (holding ?t)
    :effect (and (at ?t ?s) (hand-free) (not (holding ?t)))))"""
KITCHEN_P = """(define (problem k) (:domain kitchen) (:objects cup pan jar bowl - thing top middle bottom - shelf)
  (:init (at cup top) (at pan middle) (at jar bottom) (at bowl bottom) (hand-free)) (:goal (and (at cup bottom))))"""


@pytest.mark.slow
def test_a_domain_nobody_here_wrote_renders_from_a_spec():
    from fss_sat import load_task

    t = load_task(KITCHEN, KITCHEN_P)
    L = layout_for(t, {"place": "at", "held": "holding", "empty": "hand-free"})
    assert L.regions == ("top", "middle", "bottom") and L.items == ("cup", "pan", "jar", "bowl")
    S = random_walk(t, 120, random_state=3).states
    est = ImageEstimator(t, L)
    for instruct in (True, False):
        P = est.estimate_probabilities(render_states(t, L, S, instruct=instruct, seed=1))
        assert ((P > 0.5) == S).mean() >= 0.99


def test_too_many_objects_for_distinct_colours_is_a_clear_error():
    """Up to 30 blocks get colours at least 60 apart; 40 do not, and say so instead of guessing."""
    big = generated_task("blocksworld", 30)
    assert len(layout_for(big).items) == 30
    with pytest.raises(InputError, match="cannot pick 40 colours"):
        layout_for(generated_task("blocksworld", 40))
