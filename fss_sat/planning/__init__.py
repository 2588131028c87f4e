"""Hand a state to a planner and trust what comes back.

`plan(task, state)` / `Planner.plan_state` build the planning problem from fss_sat's own
ground task (`ground_problem`), solve it in a worker process with the engine for its kind
(Fast Downward through up-fast-downward, else pyperplan; `engines`), check the plan with the
task's ground actions (`check_plan`) and answer a `PlanOutcome` with a status that says what
happened. `execute` runs a plan from a state; `plan_success` plans from an estimated state
and runs the plan from the true one.
"""

from __future__ import annotations

from typing import Any

from fss_sat.planning.execute import PlanCheck, check_plan, execute
from fss_sat.planning.planner import ENGINES, STATUSES, Planner, PlanOutcome, plan, shared_planner
from fss_sat.planning.worker import MISSING

__all__ = [
    "ENGINES", "MISSING", "STATUSES", "PlanCheck", "PlanOutcome", "Planner",
    "check_plan", "execute", "plan", "plan_success", "shared_planner",
]  # fmt: skip


def plan_success(task: Any, estimated_state: Any, true_state: Any, planner: Planner | None = None, *,
                 timeout: float | None = None) -> tuple[PlanOutcome, bool]:
    """Plan from the estimated state, run the plan from the true one: (outcome, goal reached)."""
    truth = task.state_bits(true_state)  # refuse a malformed truth before planning
    outcome = (planner or shared_planner()).plan_state(task, estimated_state, timeout=timeout)
    return outcome, outcome.found and execute(task, truth, outcome.plan)
