"""Run a plan with the task's own ground actions: the check every returned plan passes."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fss_sat.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from fss_sat.domain import Task


@dataclass(frozen=True, slots=True)
class PlanCheck:
    """The verdict on a plan: `ok`, else the 0-based `step` that failed (None: the goal does
    not hold at the end) and `reason`; `cost` is the plan's total cost when it executes."""

    ok: bool
    step: int | None = None
    reason: str = ""
    cost: int = 0


def check_plan(task: Task, true_state: Any, plan: Sequence[str]) -> PlanCheck:
    """Run `plan` from `true_state`: each step runs the copy of its ground action whose
    precondition holds (`Task.applicable_copy`) with `Task.apply` (conditional effects fire on
    the state before the step), then the goal is checked. A malformed state or plan raises
    `InputError`."""
    bits = task.state_bits(true_state).copy()
    if isinstance(plan, str) or not isinstance(plan, Sequence):
        raise InputError(f"plan must be a sequence of steps like 'pick-up(a,b)', got {type(plan).__name__}")
    steps = []
    for i, step in enumerate(plan):
        if not isinstance(step, str):
            raise InputError(f"plan step {i}: expected a string like 'pick-up(a,b)', got {type(step).__name__}")
        steps.append(step.replace(" ", "").lower())
    cost = 0
    for i, key in enumerate(steps):
        try:
            action = task.applicable_copy(bits, key)
        except InputError:
            return PlanCheck(False, i, f"'{key}' is no ground action of {task.name}")
        if action is None:
            return PlanCheck(False, i, f"the precondition of '{key}' does not hold")
        bits = task.apply(bits, action)
        cost += action.cost
    if not task.goal_satisfied(bits):
        return PlanCheck(False, None, "the goal does not hold after the last step")
    return PlanCheck(True, cost=cost)


def execute(task: Task, true_state: Any, plan: Sequence[str] | None) -> bool:
    """Whether `plan` reaches the goal when run from `true_state` (`check_plan`); False for None."""
    if plan is None:
        task.state_bits(true_state)  # a malformed state is still an error
        return False
    return check_plan(task, true_state, plan).ok
