"""A state prior from the previous frame: the robot did at most `steps` actions since then.

Between two frames of a video a robot does one action or none, so the current state is almost
always the previous one or one of its successors. `TransitionPrior` puts
`1 - escape` of the prior mass uniformly on those candidate states (the previous state and
every state within `steps` applications of the task's ground actions) and `escape` uniformly
on all valid states, so a wrong previous estimate or a missed frame mostly costs questions:
with the default `escape = 0.2` and a previous state drawn at random, 93-97% of frames still
give the all-atoms state at `target = 0.95` (`benchmarks/bench_prior_escape.py`). The decoded state is always
valid; only the stopping rule's confidence assumes the prior.

The posterior given answers with log-likelihood ratios `llr` is the same mixture reweighted.
Each candidate c is weighted by exp(c . llr), and the uniform part is the circuit's posterior,
whose evidence is Z(llr) / Z(0) (the circuit's `log_partition`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError


@dataclass(frozen=True, eq=False)
class TransitionPrior:
    """`candidates` (bool C x F, distinct valid states) carry `1 - escape` of the prior mass."""

    candidates: np.ndarray
    escape: float = 0.2

    def __post_init__(self) -> None:
        c = np.asarray(self.candidates)
        if c.ndim != 2 or c.shape[0] < 1 or c.dtype != bool:
            raise InputError(f"TransitionPrior: candidates must be a non-empty bool matrix, got shape {c.shape}")
        e = self.escape
        if isinstance(e, bool) or not isinstance(e, (int, float)) or not (0.0 < float(e) < 1.0):
            raise InputError(f"TransitionPrior: escape must be a probability in (0, 1), got {e!r}")

    @classmethod
    def after(cls, task: Task, previous: np.ndarray, *, steps: int = 1, escape: float = 0.2) -> TransitionPrior:
        """The previous state (a bit row) and every state within `steps` actions of it, in BFS
        order (then by the state's bits), as candidates."""
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
            raise InputError(f"steps must be a count >= 0, got {steps!r}")
        start = np.asarray(previous, dtype=bool)
        if start.shape != (task.n_features,):
            raise InputError(f"previous state has shape {start.shape}, expected ({task.n_features},) for {task.name}")
        seen = {start.tobytes()}
        out = [start]
        layer = [start]
        for _ in range(int(steps)):
            nxt = {}
            for s in layer:
                for a in task.applicable(s):
                    t = task.apply(s, a)
                    key = t.tobytes()
                    if key not in seen:
                        nxt[key] = t
            seen.update(nxt)
            layer = [nxt[k] for k in sorted(nxt)]
            out += layer
        return cls(np.array(out, dtype=bool), escape)

    def posterior(self, llr: np.ndarray, log_z: float, log_z0: float) -> tuple[float, np.ndarray]:
        """(P(the uniform part | answers), each candidate's weight within the candidate part)."""
        scores = self.candidates.astype(np.float64) @ llr
        top = float(scores.max())
        w = np.exp(scores - top)
        log_q = np.log1p(-self.escape) - np.log(len(w)) + top + float(np.log(w.sum()))
        log_u = np.log(self.escape) + log_z - log_z0
        m = max(log_q, log_u)
        pu = float(np.exp(log_u - m) / (np.exp(log_u - m) + np.exp(log_q - m)))
        return pu, w / w.sum()
