"""Temporal state estimation: per-frame probabilities plus the task's transition function.

The per-frame samplers treat each frame on its own. A robot's frames are linked by its actions,
and `TemporalSampler` uses that link as a hidden Markov model over the valid states:

- **observation**: frame t scores a state x by the factored log-odds every other sampler uses,
  `e_t(x) = sum_i x_i (logit(p_ti) - logit(threshold))`;
- **transition** (`TransitionModel`): the action tried before frame t succeeds with probability
  `p_success`, else the state stays; with the action unknown, any applicable action happens
  (uniformly) or nothing does (a no-op of weight `noop_weight`); with probability `p_reset`
  the world jumps to any valid state uniformly (a person moved an item), which lets the
  estimate recover from changes outside the model;
- **prior**: the first state is uniform over the valid states (a constant, left out of scores).

**MAP objective.** The MAP sequence maximises the *total log-score*
`sum_t e_t(x_t) + sum_{t>=1} log T(x_t | x_{t-1}, a_t)`. By default (`objective="explanation"`)
`T` is the probability of the *most likely single event* (success, failure, one action, no-op,
reset) that turns `x_{t-1}` into `x_t`: the MAP of states and events jointly, which is what the
planning-as-SAT encoding optimises, so exact Viterbi and fixed-lag MaxSAT agree exactly. With
`objective="states"` (exact method only) `T` sums over all events: the plain state-sequence
MAP. The two differ only where several events lead to the same state (a reset that lands where
the action would have led anyway), by at most the log of their count per step, and typically
by about `p_reset / (S p_success)` nats.

**Methods.**
- `exact`: forward filtering and forward-backward smoothing (sum-product) and Viterbi
  (max-product) over the reachable states, with sparse successor lists built once from the
  ground actions; the reset is a rank-one term (a `logaddexp` / `max` with one uniform value),
  never an `S x S` matrix.
- `maxsat`: fixed-lag MAP over a window of `window` frames as weighted MaxSAT: one copy of the
  features (and the hard constraints) per frame, linked by event variables with planning-as-SAT
  frame axioms. The window slides one frame at a time; its first state is conditioned on the
  committed estimate of the frame before it (free for the first window). With `window >= T`
  the result is the exact MAP sequence.

**Streaming** (`update(probs, action)`): returns the last state of the MAP sequence over the
frames seen so far, i.e. `argmax_x max_{x_1..x_{t-1}} P(x_1..x_{t-1}, x_t = x, psi_1..t)`
(the max-product filter). For `maxsat` that MAP is over the current window, anchored on the
committed state before it. `predict_sequence` returns, for `exact`, the full Viterbi path; for
`maxsat`, the fixed-lag estimates (frame t from the window that starts at t, so it has seen
Modules: `model` (the transition model and action tables), `chain` (the exact engine),
`window` (fixed-lag MaxSAT windows, solved through `fss_sat.solve`), `sampler`.
"""

from __future__ import annotations

from fss_sat.temporal.model import (
    BACKENDS,
    INAPPLICABLE,
    METHODS,
    OBJECTIVES,
    ActionLike,
    ActionTables,
    TransitionModel,
    action_names,
    resolve_action,
    resolve_actions,
    transition_log_prob,
)
from fss_sat.temporal.sampler import TemporalSampler
from fss_sat.temporal.window import WindowResult

__all__ = [
    "BACKENDS",
    "INAPPLICABLE",
    "METHODS",
    "OBJECTIVES",
    "ActionLike",
    "ActionTables",
    "TemporalSampler",
    "TransitionModel",
    "WindowResult",
    "action_names",
    "resolve_action",
    "resolve_actions",
    "transition_log_prob",
]
