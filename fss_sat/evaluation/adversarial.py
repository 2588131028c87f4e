"""Adversarial frame families: the probability frames a real estimator also produces.

Noisy views of true states are the easy case. A camera that sees nothing gives every atom a
low probability, and then the cheapest assignment without acyclicity is a cycle; a confused
one gives 0.5 everywhere, or high everywhere. `FAMILIES` names them:

- `all-0`, `all-0.01`, `all-0.1`, `all-0.5`, `all-0.9`: every atom at that probability;
- `uniform`: every atom uniform in [0, 1];
- `noisy-1`, `noisy-2`, `noisy-4`: views of random-walk states, log-odds +-2 plus N(0, sigma);
- `other-problem`: a noisy view (sigma 1) of a random-walk state of another problem of the same
  domain, matched by atom name (atoms it does not have get p = 0.5).

Frames are seeded and deterministic (`numpy.random.default_rng(seed)`).
"""

from __future__ import annotations

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError

CONSTANT = {"all-0": 0.0, "all-0.01": 0.01, "all-0.1": 0.1, "all-0.5": 0.5, "all-0.9": 0.9}
NOISY = {"noisy-1": 1.0, "noisy-2": 2.0, "noisy-4": 4.0}
FAMILIES = (*CONSTANT, "uniform", *NOISY, "other-problem")


def noisy_view(states: np.ndarray, rng: np.random.Generator, sigma: float, margin: float = 2.0) -> np.ndarray:
    """Probabilities whose log-odds are `+-margin` around the true bits plus N(0, sigma) noise."""
    from scipy.special import expit

    z = np.where(np.asarray(states, dtype=bool), margin, -margin) + rng.normal(0.0, sigma, np.shape(states))
    return expit(z)


def family_frames(task: Task, family: str, n: int, *, seed: int = 0, other: Task | None = None) -> np.ndarray:
    """`n` frames (float `n x F`) of `family` for `task`; `other-problem` needs `other`."""
    from fss_sat.evaluation.trajectories import random_walk

    if family not in FAMILIES:
        raise InputError(f"unknown frame family '{family}': choose from {', '.join(FAMILIES)}")
    if n < 1:
        raise InputError(f"n must be at least 1, got {n}")
    rng = np.random.default_rng(seed)
    F = task.n_features
    if family in CONSTANT:
        return np.full((n, F), CONSTANT[family])
    if family == "uniform":
        return rng.random((n, F))
    if family in NOISY:
        walk = random_walk(task, n, random_state=seed)
        return noisy_view(walk.states, rng, NOISY[family])
    if other is None:
        raise InputError("the other-problem family needs another problem of the same domain (other=)")
    if other.domain_name != task.domain_name:
        raise InputError(f"other-problem: {other.name} is of domain '{other.domain_name}', not '{task.domain_name}'")
    walk = random_walk(other, n, random_state=seed)
    theirs = noisy_view(walk.states, rng, 1.0)
    out = np.full((n, F), 0.5)
    mine = [(task.index[name], j) for j, name in enumerate(other.features) if name in task.index]
    if mine:
        cols, src = map(list, zip(*mine))
        out[:, cols] = theirs[:, src]
    return out
