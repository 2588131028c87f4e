"""`HARD` camera effects: the zero-shot image estimator at the seed paper's error level.

Oracles: the ground-truth states the images were rendered from (random walks of the task), the
domain's hard constraints (the complete constraint set) for validity, and `ThresholdSampler`
(`p >= 0.5`, the bench's raw row) for the thresholded states.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import assert_renders_per_seed, problem_paths, run_cli, task

from fss_sat.errors import InputError
from fss_sat.evaluation import metrics as M
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.samplers import ThresholdSampler
from fss_sat.scenes import CAMERA, CLEAN, HARD, CameraEffects, ImageEstimator, layout_for, render_state, render_states

#: atom error of the estimator under `HARD`, `vision` variant, on 2 x 200 walk frames (walks
#: [0, 1] and [1, 1], fail_prob 0.1, render seed 11): tables p01 15.8% (raw validity 0.068),
#: p02 16.6% (0.015), p03 13.4% (0.018), p04 10.6% (0.008); the paper's 15-16% and < 5.1%
HARD_BAND = (0.12, 0.18)
RAW_VALIDITY_MAX = 0.10
NEW_FIELDS = ("shrink", "overlap", "clutter", "gradient", "shadow", "cast")


def hard_frames(problem: str, effects: CameraEffects = HARD):
    t = task("tables", problem)
    S = np.concatenate([random_walk(t, 200, fail_prob=0.1, random_state=[s, 1]).states for s in (0, 1)])
    est = ImageEstimator(t)
    P = est.estimate_probabilities(render_states(t, est.layout, S, effects=effects, instruct=False, seed=11))
    T = ThresholdSampler(t).fit().predict(P)
    return t, S, T


def test_hard_reaches_the_seed_papers_error_level_on_tables():
    t, S, T = hard_frames("p01")
    err = float((T != S).mean())
    assert HARD_BAND[0] <= err <= HARD_BAND[1], err
    valid = float(M.constraint_judge(t)(T).mean())
    assert valid <= RAW_VALIDITY_MAX, valid
    # the errors are the effects': the same states, rendered clean, are read right
    est = ImageEstimator(t)
    clean = est.estimate_probabilities(render_states(t, est.layout, S, effects=CLEAN, instruct=True, seed=11))
    assert ((clean >= 0.5) == S).mean() >= 0.99


@pytest.mark.slow
@pytest.mark.parametrize("problem", ["p02", "p03", "p04"])
def test_hard_keeps_raw_validity_low_on_larger_tables(problem):
    """More tables dilute the per-atom error (most atoms are false and read false): 10-17%."""
    t, S, T = hard_frames(problem)
    assert 0.08 <= (T != S).mean() <= HARD_BAND[1]
    assert M.constraint_judge(t)(T).mean() <= RAW_VALIDITY_MAX


def test_clean_and_camera_never_enter_the_hard_effects(monkeypatch):
    """The new effects draw from the generator only when on: with them off (CLEAN, CAMERA) the
    renderer never calls them, so those frames are the bytes they were before HARD existed."""
    import fss_sat.scenes.render as R

    t = task("tables", "p01")
    S = random_walk(t, 12, random_state=4).states
    L = layout_for(t)
    before = {e: render_states(t, L, S, effects=e, instruct=False, seed=3) for e in (CLEAN, CAMERA)}

    def boom(*_a, **_k):
        raise AssertionError("a HARD effect ran")

    monkeypatch.setattr(R, "arrange", boom)
    monkeypatch.setattr(R, "light", boom)
    for e, imgs in before.items():
        again = render_states(t, L, S, effects=e, instruct=False, seed=3)
        assert all(a.tobytes() == b.tobytes() for a, b in zip(imgs, again))
    with pytest.raises(AssertionError, match="HARD effect"):
        render_states(t, L, S, effects=HARD, seed=3)


@pytest.mark.parametrize("field", NEW_FIELDS)
def test_each_new_effect_changes_the_frames(field):
    t = task("tables", "p01")
    S = random_walk(t, 10, random_state=5).states
    L = layout_for(t)
    on = dataclasses.replace(CLEAN, **{field: getattr(HARD, field)})
    a = render_states(t, L, S, effects=CLEAN, seed=2)
    b = render_states(t, L, S, effects=on, seed=2)
    assert any(x.tobytes() != y.tobytes() for x, y in zip(a, b)), field


@pytest.mark.parametrize("domain,problem", [("tables", "p03"), ("blocksworld", "p04"), ("hanoi", "p03")])
def test_small_items_keep_their_contacts(domain, problem):
    """`shrink` keeps a standing item's bottom on its support and leaves items with something on
    them alone: clean frames with only small items are still read right."""
    t = task(domain, problem)
    S = random_walk(t, 80, random_state=2).states
    est = ImageEstimator(t)
    small = CameraEffects(shrink=HARD.shrink)
    imgs = render_states(t, est.layout, S, effects=small, seed=3)
    assert any(a.tobytes() != b.tobytes() for a, b in zip(imgs, render_states(t, est.layout, S, seed=3)))
    assert ((est.estimate_probabilities(imgs) >= 0.5) == S).mean() >= 0.99


def test_hard_is_deterministic_per_seed():
    t = task("tables", "p03")
    S = random_walk(t, 20, random_state=1).states
    L = layout_for(t)
    assert_renders_per_seed(t, L, S, HARD, False, 4)


@pytest.mark.parametrize("kwargs,match", [
    ({"shrink": 0.95}, "shrink must lie in \\[0, 0.9\\]"),
    ({"shrink": -0.1}, "shrink"),
    ({"overlap": 1.5}, "overlap must lie in \\[0, 1\\]"),
    ({"shadow": float("nan")}, "shadow"),
    ({"gradient": 1.0}, "gradient must lie in \\[0, 0.9\\]"),
    ({"cast": 0.6}, "cast must lie in \\[0, 0.5\\]"),
    ({"clutter": 17}, "clutter"),
    ({"clutter": -1}, "clutter"),
    ({"clutter": 2.5}, "whole number"),
    ({"clutter": True}, "whole number"),
])
def test_new_fields_are_validated(kwargs, match):
    with pytest.raises(InputError, match=match) as e:
        CameraEffects(**kwargs)
    assert "\n" not in str(e.value)


@pytest.mark.vision
def test_render_cli_writes_hard_pngs(tmp):
    from PIL import Image

    from fss_sat.io import write_states

    t = task("tables", "p01")
    S = random_walk(t, 4, random_state=3).states
    states = tmp / "s.csv"
    write_states(t, S, states)
    outs = {}
    for name, effects in (("hard", "hard"), ("hard2", "hard"), ("camera", "camera")):
        out = tmp / name
        r = run_cli("render", *problem_paths("tables", "p01"), "--states", str(states), "-o", str(out), "--effects", effects, "--vlm")
        assert r.returncode == 0, r.stderr
        outs[name] = sorted(out.glob("*.png"))
    assert len(outs["hard"]) == 4
    assert np.asarray(Image.open(outs["hard"][0])).shape == render_state(t, layout_for(t), S[0]).shape
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(outs["hard"], outs["hard2"]))
    assert any(a.read_bytes() != b.read_bytes() for a, b in zip(outs["hard"], outs["camera"]))
    bad = run_cli("render", *problem_paths("tables", "p01"), "--states", str(states), "-o", str(tmp / "x"), "--effects", "harder")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_vision_hard_runs_through_the_bench_with_its_error_level():
    """`vision-hard` rows: raw validity in the paper's regime, maxsat valid, and every row
    carries the estimator's atom error (the threshold row's hamming error when no atom is dead)."""
    from fss_sat.evaluation.bench import BenchConfig, resolve_problems, run_bench
    from fss_sat.shipped import domains_root

    cfg = BenchConfig(problems=resolve_problems([], ["tables/p01"], domains_root()), estimators=("vision-hard", "vision"),
                      samplers=("threshold", "maxsat"), seeds=(0,), frames=150, train_frames=60)
    rows = {(r.estimator, r.sampler): r for r in run_bench(cfg).rows}
    hard = rows["vision-hard", "threshold"]
    assert hard.validity <= RAW_VALIDITY_MAX
    assert rows["vision-hard", "maxsat"].validity == 1.0
    assert HARD_BAND[0] <= hard.atom_error <= HARD_BAND[1]
    assert hard.atom_error == pytest.approx(1.0 - hard.hamming_acc)
    assert rows["vision-hard", "maxsat"].atom_error == hard.atom_error  # the estimator's, not the sampler's
    assert rows["vision", "threshold"].atom_error < hard.atom_error / 2
