"""Active querying: ask a VLM atoms one at a time until the answers left cannot matter.

The decoded state is the all-atoms constrained state: the MAP valid state given every open
atom's answer (`threshold`-shifted log-odds, as the samplers score). Before each question the
loop predicts that state. From the constrained posterior given the answers so far (a uniform
prior over the valid states times the `ObservationModel` likelihood of each answer) it draws
`samples` states exactly through the compiled circuit. For each draw it simulates the answers
of the atoms not yet asked, and decodes all answers, real and simulated, with the circuit's
MAP. The most frequent decoded state is the guess. `confidence` is its frequency, shrunk as
(agree + 1) / (samples + 2), so a run of unanimous draws never claims certainty. The loop
stops when the confidence reaches `target`, when `budget` questions have been asked, or when
every open atom has been asked (then the state is exactly the all-atoms one).

Which atom next (`policy`):
- `eig`: the expected information gain on the decoded state. It is the mutual information,
  over the same draws, between an atom's simulated answer (true or false at 0.5) and the
  decoded state. Ties go to the more uncertain marginal, then to the earlier feature.
- `uncertainty`: the atom whose exact constrained marginal is closest to 1/2.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from fss_sat.compiled import CompiledCircuit
from fss_sat.errors import InputError
from fss_sat.querying.observation import ObservationModel
from fss_sat.querying.prior import TransitionPrior
from fss_sat.samplers.base import log_odds

POLICIES = ("eig", "uncertainty")


@dataclass(frozen=True)
class ActiveRun:
    """One frame's active querying, over feature indices.

    `bits`: the decoded valid state (bool F); `queried`: the features asked, in order;
    `answers`: each one's P(true) as answered (None: no answer); `confidence`: the estimated
    probability that the all-atoms state equals `bits`; `stopped`: "target", "budget" or
    "all asked"."""

    bits: np.ndarray
    queried: tuple[int, ...]
    answers: tuple[float | None, ...]
    confidence: float
    stopped: str


def check_active_args(target: float, budget: int | None, policy: str, batch: int, samples: int) -> None:
    """One-line `InputError`s for the knobs of `active_query`."""
    if isinstance(target, bool) or not isinstance(target, (int, float)) or not (0.0 < float(target) <= 1.0):
        raise InputError(f"target must be a probability in (0, 1], got {target!r}")
    if budget is not None and (isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 0):
        raise InputError(f"budget must be None or a count >= 0, got {budget!r}")
    if policy not in POLICIES:
        raise InputError(f"unknown policy {policy!r}: choose from {', '.join(POLICIES)}")
    for name, v in (("batch", batch), ("samples", samples)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise InputError(f"{name} must be a count >= 1, got {v!r}")


def active_query(
    circuit: CompiledCircuit,
    ask: Callable[[Sequence[int]], Sequence[float | None]],
    open_features: Sequence[int],
    *,
    threshold: float = 0.5,
    target: float = 0.95,
    budget: int | None = None,
    policy: str = "eig",
    observation: ObservationModel | None = None,
    batch: int = 1,
    samples: int = 128,
    random_state: int | None = 0,
    decode: Callable[[np.ndarray], np.ndarray] | None = None,
    prior: TransitionPrior | None = None,
) -> ActiveRun:
    """Ask `ask(features) -> answers` about `open_features` (see the module docstring).

    `ask` gets a list of feature indices and returns one P(true) per index (None: no answer;
    the caller validates the answers). `decode(P)` turns the full row of probabilities into
    the final state once every open atom is asked (default: the circuit's MAP); pass the
    sampler the all-atoms estimate uses, so that both agree exactly. `prior`: a
    `TransitionPrior` (the previous frame's state and its successors) instead of the uniform
    prior over valid states; its candidates the circuit rejects are dropped. Deterministic for
    a given `random_state`."""
    check_active_args(target, budget, policy, batch, samples)
    obs = observation if observation is not None else ObservationModel()
    F = circuit.n_features
    if prior is not None and not isinstance(prior, TransitionPrior):
        raise InputError(f"prior must be a TransitionPrior or None, got {type(prior).__name__}")
    cands, log_z0 = None, 0.0
    if prior is not None:
        c = np.asarray(prior.candidates, dtype=bool)
        if c.shape[1] != F:
            raise InputError(f"prior candidates have {c.shape[1]} features, the circuit {F}")
        c = c[(circuit.map(np.where(c, 1.0, -1.0)) == c).all(axis=1)]  # the valid ones
        if len(c):
            cands = c
            log_z0 = float(circuit.log_partition(np.zeros((1, F)))[0])
    rng = np.random.default_rng(random_state)
    P = np.full(F, 0.5)
    llr = np.zeros(F)
    remaining = list(dict.fromkeys(int(j) for j in open_features))
    queried: list[int] = []
    answers: list[float | None] = []
    limit = len(remaining) if budget is None else min(int(budget), len(remaining))
    while True:
        if not remaining:
            row = P[None, :]
            bits = decode(row)[0] if decode is not None else circuit.map(log_odds(row, threshold))[0]
            return ActiveRun(np.asarray(bits, dtype=bool), tuple(queried), tuple(answers), 1.0, "all asked")
        rem = np.asarray(remaining, dtype=np.int64)
        drawn, marg_all = _posterior(circuit, llr, samples, rng, prior, cands, log_z0)
        Ps = np.repeat(P[None, :], samples, axis=0)
        Ps[:, rem] = obs.sample(drawn[:, rem], rng)
        finals = circuit.map(log_odds(Ps, threshold))
        uniq, inverse, counts = np.unique(finals, axis=0, return_inverse=True, return_counts=True)
        inverse = inverse.ravel()
        best = int(np.argmax(counts))  # the first of the most frequent, in np.unique's sorted order
        confidence = (int(counts[best]) + 1) / (samples + 2)
        if confidence >= target:
            return ActiveRun(uniq[best].copy(), tuple(queried), tuple(answers), confidence, "target")
        if len(queried) >= limit:
            return ActiveRun(uniq[best].copy(), tuple(queried), tuple(answers), confidence, "budget")
        marg = marg_all()[rem]
        spread = np.minimum(marg, 1.0 - marg)
        if policy == "eig":
            gain = _information_gain(Ps[:, rem] >= 0.5, inverse, len(uniq))
            order = np.lexsort((np.arange(rem.size), -spread, -np.round(gain, 12)))
        else:
            order = np.lexsort((np.arange(rem.size), -np.round(spread, 12)))
        chosen = [int(rem[k]) for k in order[: min(batch, limit - len(queried))]]
        got = list(ask(chosen))
        if len(got) != len(chosen):
            raise InputError(f"the estimator answered {len(got)} of {len(chosen)} atoms asked")
        for j, p in zip(chosen, got):
            queried.append(j)
            answers.append(None if p is None else float(p))
            remaining.remove(j)
            if p is not None:
                P[j] = float(p)
                llr[j] = float(obs.log_likelihood_ratio(np.array([float(p)]))[0])


def _posterior(circuit: CompiledCircuit, llr: np.ndarray, samples: int, rng: np.random.Generator,
               prior: TransitionPrior | None, cands: np.ndarray | None, log_z0: float):
    """Exact posterior draws (samples x F) and a thunk for the exact marginals: the circuit's
    under the uniform prior, the `TransitionPrior` mixture's otherwise."""
    W = llr[None, :]
    if cands is None or prior is None:
        return circuit.sample(W, samples, rng)[0], lambda: circuit.marginals(W)[0]
    pu, wc = prior.posterior(llr, float(circuit.log_partition(W)[0]), log_z0)
    n_u = int(rng.binomial(samples, pu))
    parts = [circuit.sample(W, n_u, rng)[0]] if n_u else []
    if samples - n_u:
        parts.append(cands[rng.choice(len(cands), samples - n_u, p=wc)])
    return np.concatenate(parts), lambda: pu * circuit.marginals(W)[0] + (1.0 - pu) * (wc @ cands)


def _information_gain(answer_true: np.ndarray, decoded: np.ndarray, n_decoded: int) -> np.ndarray:
    """Plug-in mutual information (nats) between each column's binary answer and the decoded
    state's identity, over the draws (rows)."""
    n = answer_true.shape[0]
    onehot = np.zeros((n, n_decoded))
    onehot[np.arange(n), decoded] = 1.0
    yes = answer_true.astype(np.float64)
    joint = np.stack([(1.0 - yes).T @ onehot, yes.T @ onehot])  # 2 x J x D counts
    return _entropy(onehot.sum(axis=0)) - (joint.sum(axis=2) * _entropy(joint)).sum(axis=0) / n


def _entropy(counts: np.ndarray) -> np.ndarray:
    total = counts.sum(axis=-1, keepdims=True)
    q = np.divide(counts, total, out=np.zeros_like(counts), where=total > 0)
    return -(q * np.log(np.where(q > 0, q, 1.0))).sum(axis=-1)


__all__ = ["POLICIES", "ActiveRun", "active_query", "check_active_args"]
