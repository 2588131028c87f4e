"""The `vision-learned` estimator preset: frames rendered as images, read back by a CNN trained
on renderings of other frames (`fss_sat.scenes.learned.LearnedImageEstimator`), for `fss-sat bench`.

What is held out from what: the CNN trains on a walk of `train_frames` states drawn from the
generator seeded `[estimator_seed, TRAIN_STREAM]`, rendered from the render seed the estimator
draws from `[estimator_seed, RENDER_STREAM]`; the bench's walks come from `[seed, 0]` and
`[seed, 1]` and each call renders its frames from a seed drawn from its own `random_state`
(checked to differ from the training one). So every scored image is new pixels; a scored
frame's state may still have been trained on (tables p01 has 54 reachable states, and the
training walk meets them all), and `LearnedImageEstimator.seen` says which. The trained model is cached per
task, effects, variant, settings and estimator seed for the process: the bench's training and
test frames are read by the same model, and a rerun gives the same rows.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.evaluation.trajectories import Trajectory
from fss_sat.scenes.render import HARD, CameraEffects

if TYPE_CHECKING:  # pragma: no cover - torch loads when the model trains
    from fss_sat.scenes.learned import LearnedImageEstimator

#: the stream tag of the training walk's generator: `[estimator_seed, TRAIN_STREAM]`
TRAIN_STREAM = 0x1EA1

_MODELS: dict[tuple, LearnedImageEstimator] = {}


@dataclass(frozen=True, slots=True)
class LearnedVisionEstimator:
    """Render, then read with a CNN trained on `train_frames` walk frames of the task under the
    same `effects` and variant (`instruct`), for `epochs` epochs. It has the interface of
    `fss_sat.evaluation.vision.VisionEstimator` (which builds it, so it does not import it)."""

    name: str
    instruct: bool
    effects: CameraEffects = field(default=HARD)
    train_frames: int = 1000
    epochs: int = 25
    fail_prob: float = 0.1

    def model(self, task: Task, estimator_seed: int = 0) -> LearnedImageEstimator:
        """The trained CNN for `task` and this seed (trained on first use, then cached)."""
        from fss_sat.scenes.layout import layout_for
        from fss_sat.scenes.learned import LearnedImageEstimator

        key = (task.domain_name, task.problem_name, task.features, task.init, self.effects, self.instruct,
               self.train_frames, self.epochs, self.fail_prob, int(estimator_seed))
        if key not in _MODELS:
            from fss_sat.evaluation.trajectories import random_walk

            walk = random_walk(task, self.train_frames, fail_prob=self.fail_prob, random_state=[int(estimator_seed), TRAIN_STREAM])
            _MODELS[key] = LearnedImageEstimator.fit(task, layout_for(task), walk.states, effects=self.effects,
                                                     instruct=self.instruct, seed=int(estimator_seed), epochs=self.epochs)
        return _MODELS[key]

    def probabilities(self, task: Task, truth: Trajectory | np.ndarray, random_state: Any = None, *, estimator_seed: int = 0) -> np.ndarray:
        from fss_sat.scenes.render import render_states

        states = truth.states if isinstance(truth, Trajectory) else np.asarray(truth, dtype=bool)
        if states.ndim != 2 or states.shape[1] != task.n_features:
            raise InputError(f"ground-truth states must have shape (N, {task.n_features}), got {states.shape}")
        rng = random_state if isinstance(random_state, np.random.Generator) else np.random.default_rng(random_state)
        seed = int(rng.integers(0, 2**63))
        est = self.model(task, estimator_seed)
        if seed == est.render_seed_:  # the scored frames would be the training renderings' pixels
            raise InputError(f"vision-learned: render seed {seed} is the training renderings' seed; use another random_state")
        images = render_states(task, est.layout, states, effects=self.effects, instruct=self.instruct, seed=seed)
        return est.estimate_probabilities(images)
