"""How a VLM's answer depends on the truth: the observation model active querying plans with.

A VLM asked about one atom reports P(true) = p. The model says the answer's logit
`z = logit(p)` is Gaussian around `mu_true` when the atom is true and around `mu_false` when it
is false, with one spread `sigma`. Two things follow from it: how much an answer says about
the atom (`log_likelihood_ratio`), and what answers the atoms not yet asked would give
(`sample`), which is how the stopping rule predicts whether asking more could still change
the decoded state.

`ObservationModel.fit(probabilities, truths)` learns the three numbers from calibration data
(answers for atoms whose truth is known). The default, `ObservationModel()`, is a VLM whose
answers sit at logit +-2 with spread 1.5: right at threshold 0.5 about 91% of the time
(Phi(2 / 1.5)), a little noisier than the offline test backend, so that an unfitted model
errs towards asking more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fss_sat.errors import InputError

_EPS = 1e-6  # answers are clipped to [eps, 1 - eps] before taking logits


def _logits(p: np.ndarray) -> np.ndarray:
    q = np.clip(np.asarray(p, dtype=np.float64), _EPS, 1.0 - _EPS)
    return np.log(q) - np.log1p(-q)


@dataclass(frozen=True, slots=True)
class ObservationModel:
    """logit(answer) ~ N(mu_true, sigma) for a true atom, N(mu_false, sigma) for a false one."""

    mu_true: float = 2.0
    mu_false: float = -2.0
    sigma: float = 1.5

    def __post_init__(self) -> None:
        for name in ("mu_true", "mu_false", "sigma"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"ObservationModel: {name} must be a finite number, got {v!r}")
        if self.sigma <= 0:
            raise InputError(f"ObservationModel: sigma must be positive, got {self.sigma!r}")
        if self.mu_true <= self.mu_false:
            raise InputError(
                f"ObservationModel: mu_true ({self.mu_true}) must exceed mu_false ({self.mu_false}): "
                "answers for true atoms must lean towards true"
            )

    @classmethod
    def fit(cls, probabilities: Any, truths: Any) -> ObservationModel:
        """The model's maximum-likelihood fit to calibration answers `probabilities` (P(true) per
        asked atom) and the atoms' known `truths` (same shape; `None`/NaN answers are skipped)."""
        p = np.asarray(probabilities, dtype=object).ravel()
        t = np.asarray(truths, dtype=object).ravel()
        if p.shape != t.shape:
            raise InputError(f"ObservationModel.fit: {p.size} answers but {t.size} truths")
        keep = np.array([x is not None and not (isinstance(x, float) and math.isnan(x)) for x in p], dtype=bool)
        try:
            pv = p[keep].astype(np.float64)
        except (TypeError, ValueError):
            raise InputError("ObservationModel.fit: answers must be probabilities (numbers or None)") from None
        if pv.size and ((pv < 0) | (pv > 1)).any():
            bad = pv[(pv < 0) | (pv > 1)][0]
            raise InputError(f"ObservationModel.fit: answer {float(bad)!r} is outside [0, 1]")
        tv = t[keep]
        if not all(isinstance(x, (bool, np.bool_)) or x in (0, 1) for x in tv):
            raise InputError("ObservationModel.fit: truths must be booleans")
        tv = tv.astype(bool)
        if tv.all() or not tv.any():
            raise InputError("ObservationModel.fit: the calibration answers need both true and false atoms")
        z = _logits(pv)
        mt, mf = float(z[tv].mean()), float(z[~tv].mean())
        resid = np.concatenate([z[tv] - mt, z[~tv] - mf])
        sigma = float(np.sqrt(np.mean(resid**2)))
        if mt <= mf:
            raise InputError(
                "ObservationModel.fit: answers for true atoms are not higher on average than for false ones; "
                "the estimator carries no usable signal"
            )
        return cls(mt, mf, max(sigma, 1e-3))

    def log_likelihood_ratio(self, p: Any) -> np.ndarray:
        """log P(answer | true) - log P(answer | false) for answers `p` (P(true))."""
        z = _logits(p)
        s2 = 2.0 * self.sigma**2
        return ((z - self.mu_false) ** 2 - (z - self.mu_true) ** 2) / s2

    def sample(self, truths: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Simulated answers P(true) for atoms of the given truth values (any shape)."""
        t = np.asarray(truths, dtype=bool)
        z = np.where(t, self.mu_true, self.mu_false) + rng.normal(0.0, self.sigma, t.shape)
        return 1.0 / (1.0 + np.exp(-z))
