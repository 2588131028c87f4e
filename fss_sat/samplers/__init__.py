"""Samplers: map per-feature probabilities to states, scores, marginals and samples."""

from fss_sat.samplers.base import NotFittedError, Sampler, log_likelihood, log_odds, logit
from fss_sat.samplers.compiled import CompiledSampler
from fss_sat.samplers.exact import ExactSampler
from fss_sat.samplers.greedy import GreedyCoocSampler
from fss_sat.samplers.maxsat import MaxSatResult, MaxSatSampler
from fss_sat.samplers.threshold import ThresholdSampler

__all__ = [
    "CompiledSampler",
    "ExactSampler",
    "GreedyCoocSampler",
    "MaxSatResult",
    "MaxSatSampler",
    "NotFittedError",
    "Sampler",
    "ThresholdSampler",
    "log_likelihood",
    "log_odds",
    "logit",
]
