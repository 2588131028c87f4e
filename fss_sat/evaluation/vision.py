"""The `vision` and `vision-instruct` estimator presets: frames rendered as images, then read
back by the zero-shot `ImageEstimator`, for `fss-sat bench`.

A `VisionEstimator` has the `NoiseModel` interface the bench runner uses (`name`,
`probabilities(task, truth, random_state, estimator_seed=...)`), but its errors come from the
pixels: the gripper's jaws covering an item, an occluder, a look-alike distractor, colour
shifts from brightness, blur and sensor noise (`fss_sat.scenes.CAMERA`), and for `vision` the
grasp ambiguity of an item held just above its support; `vision-hard` renders `vision`'s frames
with `fss_sat.scenes.HARD` (small, overlapping items, clutter, uneven light). Frame `k` of a
call is rendered from the generator seeded `[call seed, k]`, the call seed drawn from `random_state`. The
`vision-learned` preset (`fss_sat.evaluation.learned_vision`) reads the frames with a CNN
trained on renderings of other frames instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.evaluation.trajectories import Trajectory
from fss_sat.scenes.render import CAMERA, HARD, CameraEffects

VISION_PRESETS: tuple[str, ...] = ("vision", "vision-instruct", "vision-hard", "vision-learned")  # vision-learned: learned_vision


@dataclass(frozen=True, slots=True)
class VisionEstimator:
    """Render, then estimate. `instruct`: held items are lifted into the air (no grasp ambiguity)."""

    name: str
    instruct: bool
    effects: CameraEffects = field(default=CAMERA)

    def probabilities(self, task: Task, truth: Trajectory | np.ndarray, random_state: Any = None, *, estimator_seed: int = 0) -> np.ndarray:
        from fss_sat.scenes import ImageEstimator, layout_for, render_states

        states = truth.states if isinstance(truth, Trajectory) else np.asarray(truth, dtype=bool)
        if states.ndim != 2 or states.shape[1] != task.n_features:
            raise InputError(f"ground-truth states must have shape (N, {task.n_features}), got {states.shape}")
        rng = random_state if isinstance(random_state, np.random.Generator) else np.random.default_rng(random_state)
        layout = layout_for(task)
        images = render_states(task, layout, states, effects=self.effects, instruct=self.instruct, seed=int(rng.integers(0, 2**63)))
        return ImageEstimator(task, layout).estimate_probabilities(images)


def vision_preset(name: str) -> VisionEstimator:
    if name not in VISION_PRESETS:
        raise InputError(f"unknown vision estimator '{name}': choose from {', '.join(VISION_PRESETS)}")
    if name == "vision-learned":  # a CNN trained on renderings of other frames, scored under HARD effects
        from fss_sat.evaluation.learned_vision import LearnedVisionEstimator

        return LearnedVisionEstimator(name, instruct=False, effects=HARD)
    if name == "vision-hard":  # `vision`'s grasp under HARD effects: the seed paper's error level on tables
        return VisionEstimator(name, instruct=False, effects=HARD)
    return VisionEstimator(name, instruct=name == "vision-instruct")
