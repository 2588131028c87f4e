"""Plan success, the downstream measure that validity stands in for.

Per frame: plan from the estimated state to the problem's goal (`fss_sat.planning`), then run
that plan from the frame's *true* state with the task's own ground actions. `plan_found` is
the share of frames with a plan; `plan_success` the share whose plan reaches the goal from the
truth. A planner call past its time limit counts as no plan and is counted in `plan_timeouts`.
A valid but wrong state can still plan to the goal, or fail; an invalid state can even plan.

Plans are cached by estimated state: random-walk frames repeat states, and samplers often
agree, so one task's frames need far fewer planner calls than frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fss_sat.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from fss_sat.domain import Task


@dataclass(frozen=True, slots=True)
class PlanScore:
    """Plan success over a set of frames."""

    plan_found: float  # share of frames with a plan from the estimated state
    plan_success: float  # share whose plan reaches the goal from the true state
    plan_timeouts: int  # frames whose planner call hit the time limit (counted as failures)
    frames: int


class PlanScorer:
    """Scores estimated states of one task against their true states; one planner call per distinct state."""

    def __init__(self, task: Task, planner: Any) -> None:
        self.task = task
        self.planner = planner
        self._cache: dict[bytes, Any] = {}
        self.calls = 0

    def outcome(self, bits: np.ndarray):
        """The planner's `PlanOutcome` from an estimated state (cached)."""
        import numpy as np

        row = np.asarray(bits, dtype=bool)
        key = np.packbits(row).tobytes()
        if key not in self._cache:
            self.calls += 1
            self._cache[key] = self.planner.plan_state(self.task, row)
        return self._cache[key]

    def score(self, estimated: np.ndarray, truth: np.ndarray) -> PlanScore:
        """`PlanScore` of `N x F` estimated states against `N x F` true states."""
        import numpy as np

        from fss_sat.planning import execute

        X, Y = np.asarray(estimated, dtype=bool), np.asarray(truth, dtype=bool)
        if X.shape != Y.shape or X.ndim != 2:
            raise InputError(f"plan success needs matching N x F arrays, got {X.shape} and {Y.shape}")
        found = success = timeouts = 0
        for x, y in zip(X, Y):
            out = self.outcome(x)
            timeouts += out.status == "timeout"
            if out.status == "found":
                found += 1
                success += bool(execute(self.task, y, list(out.plan)))
        n = max(len(X), 1)
        return PlanScore(found / n, success / n, int(timeouts), len(X))

    def row_cells(self, pairs: Sequence[tuple[np.ndarray, np.ndarray]]) -> dict[str, Any]:
        """The benchmark row's plan columns for (estimated, true) blocks pooled over seeds."""
        import numpy as np

        score = self.score(np.concatenate([x for x, _ in pairs]), np.concatenate([y for _, y in pairs]))
        return {"plan_found": score.plan_found, "plan_success": score.plan_success, "plan_timeouts": score.plan_timeouts}


def make_planner(timeout: float):
    """A `fss_sat.planning.Planner` (which raises `InputError` when the planning extra is missing)."""
    if not timeout > 0:
        raise InputError(f"plan timeout must be positive, got {timeout}")
    from fss_sat.planning import Planner

    return Planner(timeout=timeout)
