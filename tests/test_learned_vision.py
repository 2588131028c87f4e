"""The learned image estimator (`fss_sat.scenes.learned`): a CNN trained on renderings reads
renderings of states it never saw, training is deterministic per seed, a saved model loads back
to the same probabilities and only for its own task, and bad images get clear errors; the
`vision-learned` bench preset runs under every sampler kind, nn included.

Oracles: the ground-truth states the images were rendered from; the baseline is the per-atom
majority of the training states (what a model that ignores the pixels would say).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import space, task

from fss_sat.errors import InputError
from fss_sat.evaluation.trajectories import random_walk
from fss_sat.scenes import CAMERA, CLEAN, LearnedImageEstimator, layout_for, render_states
from fss_sat.scenes.learned import LearnedConfig

pytestmark = [pytest.mark.torch, pytest.mark.vision]

SMALL = LearnedConfig(channels=(8, 16, 32), epochs=10)
#: atom accuracy on clean renderings of 13 held-out states of tables p01 (10 epochs, 500 walk
#: frames, CAMERA training): measured 0.94, 0.96, 0.96 for seeds 0, 1, 2 against a majority baseline of
#: 0.72; bounds with margin
MIN_ACCURACY, MIN_GAIN = 0.88, 0.12


def held_out(t, fraction=0.25, seed=0):
    """A seeded quarter of the reachable states, never trained on."""
    S = space("tables", "p01").bit_matrix()
    return S[np.random.default_rng(seed).permutation(len(S))[: int(len(S) * fraction)]]


@pytest.fixture(scope="module")
def trained():
    t = task("tables", "p01")
    held = held_out(t)
    walk = random_walk(t, 500, fail_prob=0.1, random_state=[0, 100]).states
    est = LearnedImageEstimator.fit(t, None, walk, effects=CAMERA, instruct=False, seed=0, exclude=held, config=SMALL)
    return t, est, walk, held


def test_held_out_states_are_read_well_above_the_majority_baseline(trained):
    t, est, walk, held = trained
    assert not est.seen(held).any() and est.seen(walk).any()  # state-disjoint: no held-out state was trained on
    test = np.repeat(held, 6, axis=0)
    images = render_states(t, est.layout, test, effects=CLEAN, instruct=False, seed=5)
    assert 5 != est.render_seed_
    P = est.estimate_probabilities(images)
    assert P.shape == test.shape and np.all((P > 0) & (P < 1))
    acc = ((P > 0.5) == test).mean()
    train_states = walk[~_in(walk, held)]  # what fit trained on
    majority = ((train_states.mean(axis=0) > 0.5) == test).mean()
    assert acc >= MIN_ACCURACY and acc >= majority + MIN_GAIN, (acc, majority)


def _in(rows, table):
    keys = {r.tobytes() for r in table}
    return np.array([r.tobytes() in keys for r in rows])


def test_training_is_deterministic_per_seed():
    t = task("tables", "p01")
    S = random_walk(t, 60, random_state=3).states
    tiny = LearnedConfig(channels=(4, 8, 8), hidden=16, epochs=2)
    images = render_states(t, layout_for(t), S[:20], seed=9)
    a = LearnedImageEstimator.fit(t, None, S, seed=1, config=tiny).estimate_probabilities(images)
    b = LearnedImageEstimator.fit(t, None, S, seed=1, config=tiny).estimate_probabilities(images)
    c = LearnedImageEstimator.fit(t, None, S, seed=2, config=tiny).estimate_probabilities(images)
    assert a.tobytes() == b.tobytes()
    assert not np.array_equal(a, c)


def test_save_and_load_round_trip(trained, tmp):
    t, est, walk, held = trained
    path = tmp / "cnn.pt"
    est.save(path)
    back = LearnedImageEstimator.load(path, t)
    images = render_states(t, est.layout, walk[:30], effects=CAMERA, instruct=False, seed=8)
    assert back.estimate_probabilities(images).tobytes() == est.estimate_probabilities(images).tobytes()
    assert back.layout == est.layout and back.image_shape == est.image_shape and back.config == est.config
    assert back.effects == CAMERA and back.instruct is False and back.render_seed_ == est.render_seed_
    assert np.array_equal(back.seen(held), est.seen(held)) and np.array_equal(back.seen(walk), est.seen(walk))
    with pytest.raises(InputError, match="trained on the features of tables"):
        LearnedImageEstimator.load(path, task("tables", "p02"))
    with pytest.raises(InputError, match="not found"):
        LearnedImageEstimator.load(tmp / "none.pt", t)
    junk = tmp / "junk.pt"
    junk.write_text("not a model")
    with pytest.raises(InputError, match="not a saved learned image estimator"):
        LearnedImageEstimator.load(junk, t)


def test_bad_input_gets_a_clear_error(trained):
    t, est, walk, held = trained
    H, W = est.image_shape
    good = np.zeros((H, W, 3), np.uint8)
    with pytest.raises(InputError, match="image 2: an image must be H x W x 3"):
        est.estimate_probabilities([good, np.zeros((H, W, 2), np.uint8)])
    with pytest.raises(InputError, match="uint8"):
        est.estimate_probabilities(np.zeros((H, W, 3)))
    with pytest.raises(InputError, match=f"reads {H} x {W} images"):
        est.estimate_probabilities([good, np.zeros((H, W + 4, 3), np.uint8)])
    with pytest.raises(InputError, match="images must be"):
        est.estimate_probabilities(None)
    assert est.estimate_probabilities([]).shape == (0, t.n_features)
    assert est.estimate_probabilities(good[:, :, 0]).shape == (1, t.n_features)  # grayscale H x W is read
    with pytest.raises(InputError, match="at least 10 training frames"):
        LearnedImageEstimator.fit(t, None, held, exclude=held)
    with pytest.raises(InputError, match=r"shape \(N, 13\)"):
        LearnedImageEstimator.fit(t, None, walk[:, :-1])
    with pytest.raises(InputError, match="epochs"):
        LearnedConfig(epochs=0)


def test_the_learned_preset_runs_under_every_sampler_kind():
    from fss_sat.evaluation.bench import ROW_KEYS, BenchConfig, resolve_problems, run_bench
    from fss_sat.evaluation.learned_vision import LearnedVisionEstimator
    from fss_sat.evaluation.vision import VISION_PRESETS, vision_preset
    from fss_sat.scenes.render import HARD
    from fss_sat.shipped import domains_root

    preset = vision_preset("vision-learned")
    assert "vision-learned" in VISION_PRESETS and isinstance(preset, LearnedVisionEstimator)
    assert preset.effects == HARD and preset.instruct is False
    small = LearnedVisionEstimator("vision-learned", instruct=False, effects=CAMERA, train_frames=200, epochs=3)
    cfg = BenchConfig(problems=resolve_problems([], ["tables/p01"], domains_root()), estimators=(small,),
                      samplers=("threshold", "maxsat", "nn"), seeds=(0,), frames=30, train_frames=60)
    rows = run_bench(cfg).rows
    assert [(r.estimator, r.sampler) for r in rows] == [("vision-learned", s) for s in ("threshold", "maxsat", "nn")]
    assert all(tuple(r.to_dict()) == ROW_KEYS for r in rows)
    assert next(r for r in rows if r.sampler == "maxsat").validity == 1.0
    assert next(r for r in rows if r.sampler == "threshold").hamming_acc > 0.8
    again = run_bench(cfg).rows  # the model is cached and the renderings seeded: the rows repeat
    assert [r.micro_pr_auc for r in rows] == [r.micro_pr_auc for r in again]
