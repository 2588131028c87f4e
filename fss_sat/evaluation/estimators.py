"""Synthetic VLM-like factored state estimators (psi in the seed paper), for benchmarks.

A `NoiseModel` turns ground-truth states into per-feature probabilities. It starts from a
confident, correct answer (log-odds `+margin` for true atoms, `-margin` for false ones) and
applies its parts in order, each a frozen dataclass that imitates one way a real VLM fails:

- `GraspAmbiguity`: right after a pick the item still looks as if it stood on its table;
- `GroupConfusion`: probability leaks to a look-alike sibling inside an exactly-one group;
- `FeatureBias`: some atoms are systematically misjudged, the same way in every frame;
- `LogitNoise`: independent per-atom, per-frame noise on the log-odds;
- `Temperature`: over- or under-confidence.

Everything is seeded: frame noise comes from `random_state` (a numpy Generator or a seed), one
stream per kind of part (so `vlm` and `vlm-instruct` share their logit noise draws, a paired
comparison), the persistent per-feature bias from `estimator_seed`, so train and test frames
see the same "VLM".
Presets `vlm` and `vlm-instruct` (the seed paper's two estimators) exist for the tables and
realrobot domains; other domains get a generic version of the same two. `load_probabilities`
reads real VLM outputs instead.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.evaluation.trajectories import Trajectory

#: probabilities returned by the estimators stay inside [P_MIN, 1 - P_MIN]
P_MIN = 1e-6


@dataclass(frozen=True, slots=True)
class EstimatorContext:
    """What a noise part may look at: the truth, the actions that led to it, the task's groups."""

    task: Task
    states: np.ndarray  # bool N x F, ground truth
    actions: tuple[int | None, ...]  # ground action tried before each frame (None: unknown / first)
    failed: np.ndarray  # bool N
    groups: tuple[np.ndarray, ...]  # exactly-one groups as feature-index arrays
    estimator_seed: int = 0


class NoisePart(Protocol):
    def apply(self, z: np.ndarray, ctx: EstimatorContext, rng: np.random.Generator) -> np.ndarray: ...


def _sigmoid(z: np.ndarray) -> np.ndarray:
    from scipy.special import expit  # scipy loads on first use (fast start: tests/test_startup.py)

    return expit(z)


def _logit(p: np.ndarray) -> np.ndarray:
    q = np.clip(p, P_MIN, 1 - P_MIN)
    return np.log(q) - np.log1p(-q)


@dataclass(frozen=True, slots=True)
class LogitNoise:
    """Gaussian noise of scale `sigma` on every log-odds, independent per atom and frame.

    Imitates: a VLM's yes/no answer for one atom varies with viewpoint, lighting, occlusion and
    prompt wording from frame to frame.
    """

    sigma: float = 1.0

    def apply(self, z: np.ndarray, ctx: EstimatorContext, rng: np.random.Generator) -> np.ndarray:
        return z + rng.normal(0.0, self.sigma, z.shape)


@dataclass(frozen=True, slots=True)
class FeatureBias:
    """A per-feature log-odds offset drawn once per estimator (`estimator_seed`), shared by all frames.

    Imitates: atoms that are systematically hard for the model (a small item, a table whose
    colour washes out under the lights) are misjudged the same way in every frame.
    """

    sigma: float = 0.5

    def apply(self, z: np.ndarray, ctx: EstimatorContext, rng: np.random.Generator) -> np.ndarray:
        bias = np.random.default_rng([ctx.estimator_seed, 0x5EED]).normal(0.0, self.sigma, z.shape[1])
        return z + bias[None, :]


@dataclass(frozen=True, slots=True)
class Temperature:
    """Divide every log-odds by `t`: `t < 1` over-confident, `t > 1` under-confident.

    Imitates: VLM token probabilities are uncalibrated; instruction-tuned models answer "yes"
    or "no" with near certainty even when wrong, others hedge near 0.5.
    """

    t: float = 1.0

    def __post_init__(self) -> None:
        if not self.t > 0:
            raise InputError(f"temperature must be positive, got {self.t}")

    def apply(self, z: np.ndarray, ctx: EstimatorContext, rng: np.random.Generator) -> np.ndarray:
        return z / self.t


@dataclass(frozen=True, slots=True)
class GroupConfusion:
    """Inside an exactly-one group, move part of the true member's probability to a sibling.

    Per frame and group, with probability `rate`, one sibling (uniformly chosen) receives a
    fraction `leak` (uniform in `[leak_low, leak_high]`) of the true member's probability.
    Groups come from `invariant_constraints(task)` (kind `exactly_one`).
    Imitates: look-alike alternatives of one exclusive choice, e.g. the VLM sees the milk carton
    but reads `on-table(milk-carton,white-table)` where it is `on-table(milk-carton,wood-table)`,
    or mixes up which of two items the gripper holds.
    """

    rate: float = 0.2
    leak_low: float = 0.3
    leak_high: float = 0.8

    def apply(self, z: np.ndarray, ctx: EstimatorContext, rng: np.random.Generator) -> np.ndarray:
        out = z.copy()
        N = z.shape[0]
        for g in ctx.groups:
            hit = rng.random(N) < self.rate
            pick = rng.integers(0, max(1, g.size - 1), N)
            leak = rng.uniform(self.leak_low, self.leak_high, N)
            truth = ctx.states[:, g]
            for r in np.flatnonzero(hit & (truth.sum(axis=1) == 1)):
                k = int(np.flatnonzero(truth[r])[0])
                sib = [j for j in range(g.size) if j != k][int(pick[r])]
                p = _sigmoid(out[r, g])
                moved = leak[r] * p[k]
                p[k] -= moved
                p[sib] = min(1.0, p[sib] + moved)
                out[r, g] = _logit(p)
        return out


@dataclass(frozen=True, slots=True)
class GraspAmbiguity:
    """Right after a pick the image still shows the item on its table.

    A pick is a frame whose action added an atom of `predicates` (whether or not it failed).
    With probability `prob`, the action's deleted atoms that mention the picked item (the old
    `on-table(x,t)`) get log-odds `old_logit` (they look true still), and its other deleted
    and added atoms (`robot-gripper-empty()`, `robot-gripping(x)`) get `new_logit` (uncertain).
    Imitates: the gripper has closed around the item but not lifted it, so one image cannot
    tell whether the grasp succeeded: the seed paper's reason for "VLM + instruct", whose pick
    lifts the item into the air.
    """

    predicates: tuple[str, ...] = ("robot-gripping", "robot-holding-in-air", "holding")
    prob: float = 1.0
    old_logit: float = 2.0
    new_logit: float = 0.0

    def apply(self, z: np.ndarray, ctx: EstimatorContext, rng: np.random.Generator) -> np.ndarray:
        out = z.copy()
        task = ctx.task
        draws = rng.random(z.shape[0])
        for t, k in enumerate(ctx.actions):
            if k is None:
                continue
            add, delete = _tried_effects(task, ctx.states[t - 1] if t else ctx.states[t], k)
            held = [i for i in add if task.atoms[i].predicate in self.predicates]
            if not held or draws[t] >= self.prob:
                continue
            items = {a for i in held for a in task.atoms[i].args}
            for i in delete:
                if items & set(task.atoms[i].args):
                    out[t, i] = self.old_logit
                else:
                    out[t, i] = self.new_logit
            out[t, list(add)] = self.new_logit
        return out


def _tried_effects(task: Task, before: np.ndarray, k: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """`(add, delete)` of ground action `k` tried in `before` (whether or not it failed): the
    copy applicable there (`Task.applicable_copy`; the first copy if none is) and the
    conditional effects that fire in `before` (`Task.effects`, as `Task.apply`)."""
    act = task.actions[k]
    act = task.applicable_copy(before, str(act)) or act
    return task.effects(before, act)


@dataclass(frozen=True, slots=True)
class NoiseModel:
    """A composable synthetic estimator: base log-odds `+-margin` from the truth, then `parts` in order."""

    name: str
    margin: float = 3.0
    parts: tuple[Any, ...] = field(default_factory=tuple)

    def probabilities(
        self,
        task: Task,
        truth: Trajectory | np.ndarray,
        random_state: Any = None,
        *,
        estimator_seed: int = 0,
    ) -> np.ndarray:
        """Probabilities `N x F` for the frames of `truth` (a `Trajectory` or bool states)."""
        ctx = context(task, truth, estimator_seed=estimator_seed)
        rng = random_state if isinstance(random_state, np.random.Generator) else np.random.default_rng(random_state)
        base = int(rng.integers(0, 2**63))
        z = np.where(ctx.states, self.margin, -self.margin).astype(np.float64)
        for part in self.parts:
            # one stream per kind of part: adding or removing a part leaves the others' draws alone
            z = part.apply(z, ctx, np.random.default_rng([base, zlib.crc32(type(part).__name__.encode())]))
        return np.clip(_sigmoid(z), P_MIN, 1 - P_MIN)

    def part(self, kind: type) -> Any | None:
        """The first part of type `kind`, or None."""
        return next((p for p in self.parts if isinstance(p, kind)), None)

    def with_part(self, part: Any) -> NoiseModel:
        """A copy with `part` replacing the part of the same type (or appended before any Temperature)."""
        parts = list(self.parts)
        for i, p in enumerate(parts):
            if type(p) is type(part):
                parts[i] = part
                return replace(self, parts=tuple(parts))
        at = next((i for i, p in enumerate(parts) if isinstance(p, Temperature)), len(parts))
        parts.insert(at, part)
        return replace(self, parts=tuple(parts))

    def without(self, kind: type) -> NoiseModel:
        return replace(self, parts=tuple(p for p in self.parts if not isinstance(p, kind)))


def exactly_one_groups(task: Task) -> tuple[np.ndarray, ...]:
    """Feature-index arrays of the task's `exactly_one` invariant groups, in constraint order."""
    from fss_sat.constraints.invariants import invariant_constraints

    return tuple(
        np.array([task.index[a] for a in c.atoms], dtype=np.int64)
        for c in invariant_constraints(task)
        if c.kind == "exactly_one"
    )


def context(task: Task, truth: Trajectory | np.ndarray, *, estimator_seed: int = 0) -> EstimatorContext:
    if isinstance(truth, Trajectory):
        states, actions, failed = truth.states, truth.actions, truth.failed
    else:
        states = np.asarray(truth, dtype=bool)
        if states.ndim != 2:
            raise InputError(f"ground-truth states must be 2-D (N, F), got shape {states.shape}")
        actions, failed = (None,) * states.shape[0], np.zeros(states.shape[0], dtype=bool)
    if states.shape[1] != task.n_features:
        raise InputError(f"ground-truth states have {states.shape[1]} columns, expected {task.n_features}")
    return EstimatorContext(task, states, tuple(actions), failed, exactly_one_groups(task), estimator_seed)


# ------------------------------------------------------------------ presets

PRESET_NAMES: tuple[str, ...] = ("vlm", "vlm-instruct")

_GRASP = {
    "tables": ("robot-gripping",),
    "realrobot": ("robot-holding-in-air",),
    "generic": ("robot-gripping", "robot-holding-in-air", "holding", "carry"),
}

#: (margin, logit-noise sigma, feature-bias sigma, confusion rate, temperature) per domain,
#: calibrated so that raw thresholded states are rarely valid (< 5%) and the raw micro PR-AUC
#: sits near 0.7 (see the benchmarks' calibration table).
_KNOBS = {
    "tables": (2.0, 1.6, 0.6, 0.25, 0.8),
    "realrobot": (2.0, 1.5, 0.6, 0.25, 0.8),
    "generic": (2.0, 1.6, 0.6, 0.25, 0.8),
}


def _build(domain: str, name: str) -> NoiseModel:
    margin, sigma, bias, rate, temp = _KNOBS[domain]
    parts: list[Any] = []
    if name == "vlm":
        parts.append(GraspAmbiguity(predicates=_GRASP[domain], prob=0.9, old_logit=margin, new_logit=0.0))
    parts += [GroupConfusion(rate=rate), FeatureBias(sigma=bias), LogitNoise(sigma=sigma), Temperature(t=temp)]
    return NoiseModel(name=name, margin=margin, parts=tuple(parts))


def preset(name: str, domain: str | Task = "generic") -> NoiseModel:
    """The `vlm` or `vlm-instruct` noise model for a domain (by name or task); others get `generic`.

    `vlm-instruct` is `vlm` without the grasp ambiguity: its pick lifts the item into the air.
    """
    if name not in PRESET_NAMES:
        raise InputError(f"unknown estimator '{name}': choose from {', '.join(PRESET_NAMES)}")
    dom = domain.domain_name if isinstance(domain, Task) else str(domain)
    return _build(dom if dom in _KNOBS else "generic", name)


def estimate(
    task: Task,
    truth: Trajectory | np.ndarray,
    estimator: str | NoiseModel = "vlm",
    random_state: Any = None,
    *,
    estimator_seed: int = 0,
) -> np.ndarray:
    """Synthetic probabilities for `truth` from a preset name or a `NoiseModel`."""
    model = preset(estimator, task) if isinstance(estimator, str) else estimator
    return model.probabilities(task, truth, random_state, estimator_seed=estimator_seed)


def load_probabilities(task: Task, path: str | Path, *, missing: str = "error") -> np.ndarray:
    """Real estimator outputs: a Probabilities CSV or JSONL (see `fss_sat.io.read_probabilities`)."""
    from fss_sat.io import read_probabilities

    return read_probabilities(task, path, missing=missing)


def fraction_false(states: np.ndarray, keep: Sequence[bool] | np.ndarray | None = None) -> float:
    """The fraction of false labels (features x frames), over the `keep` columns."""
    Y = np.asarray(states, dtype=bool)
    if keep is not None:
        Y = Y[:, np.asarray(keep, dtype=bool)]
    return float(1.0 - Y.mean()) if Y.size else 0.0
