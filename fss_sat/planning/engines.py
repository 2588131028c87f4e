"""The planner process's side: a `GroundProblem` solved by the engine for its kind.

Fast Downward (up-fast-downward) plans wherever it is installed: it takes every kind a ground
problem has (negative and disjunctive conditions, conditional effects, costs), and it gets the
problem as PDDL (`fast_downward`). Without it, pyperplan plans through a
unified-planning problem (`build_problem`: features as 0-ary boolean fluents `f<i>`, ground
actions as 0-ary actions `a<k>`), STRIPS only: negative conditions are compiled away by
unified-planning's `up_negative_conditions_remover`, and satisficing search drops the cost
metric (the plan's cost is still reported, by fss_sat). Anything else is `unsupported`, naming
what to install.
"""

from __future__ import annotations

import importlib.util
from typing import Any

from fss_sat.planning.ground_problem import Cube, GroundProblem

FD_MISSING = "pip install up-fast-downward (or 'fss_sat[planning]')"
Reply = tuple[str, tuple[int, ...] | None, str, str]  # status, action indices, message, engine


def build_problem(gp: GroundProblem) -> tuple[Any, list[Any]]:
    """The unified-planning problem of `gp` and its actions (in `gp.actions` order)."""
    from unified_planning.model import Fluent, InstantaneousAction, MinimizeActionCosts, Problem
    from unified_planning.shortcuts import And, BoolType, Int, Not, Or

    problem = Problem("fss-ground-task")
    fluents = [Fluent(f"f{i}", BoolType()) for i in range(gp.n_features)]
    for f in fluents:
        problem.add_fluent(f, default_initial_value=False)
    for i in gp.init:
        problem.set_initial_value(fluents[i], True)

    def cube(c: Cube) -> Any:
        pos, neg = c
        parts = [fluents[i] for i in pos] + [Not(fluents[i]) for i in neg]
        return And(*parts) if len(parts) != 1 else parts[0]

    actions = []
    for k, spec in enumerate(gp.actions):
        act = InstantaneousAction(f"a{k}")
        for i in spec.pre[0]:
            act.add_precondition(fluents[i])
        for i in spec.pre[1]:
            act.add_precondition(Not(fluents[i]))
        for e in spec.effects:
            condition = [cube(e.when)] if e.when != ((), ()) else []
            condition += [Not(cube(u)) for u in e.unless]
            if condition:
                act.add_effect(fluents[e.atom], e.value, condition=And(*condition) if len(condition) > 1 else condition[0])
            else:
                act.add_effect(fluents[e.atom], e.value)
        problem.add_action(act)
        actions.append(act)
    goal = [cube(gp.goal)] if gp.goal != ((), ()) else []
    goal += [Or(*(cube(c) for c in d)) for d in gp.goal_any]
    for g in goal:
        problem.add_goal(g)
    if gp.metric:
        problem.add_quality_metric(MinimizeActionCosts({a: Int(s.cost) for a, s in zip(actions, gp.actions)}))
    return problem, actions


def solve(gp: GroundProblem, *, optimal: bool, engine: str, timeout: float) -> Reply:
    """Plan for `gp` with `engine` ("auto", "fast-downward" or "pyperplan") in `timeout` seconds."""
    from unified_planning.engines import PlanGenerationResultStatus as S
    from unified_planning.shortcuts import OneshotPlanner

    if engine == "fast-downward" or (engine == "auto" and importlib.util.find_spec("up_fast_downward")):
        if importlib.util.find_spec("up_fast_downward") is None:
            return "unsupported", None, f"the fast-downward engine is not installed: {FD_MISSING}", engine
        from fss_sat.planning.fast_downward import solve_fd

        return solve_fd(gp, optimal=optimal, timeout=timeout)
    # pyperplan: STRIPS with positive conditions and no costs
    if gp.has_conditional_effects:
        return "unsupported", None, f"pyperplan has no conditional effects: {FD_MISSING}", "pyperplan"
    if optimal and gp.metric and len({s.cost for s in gp.actions}) > 1:
        return "unsupported", None, f"pyperplan cannot minimise action costs: {FD_MISSING}", "pyperplan"
    problem, actions = build_problem(gp)
    index = {a.name: k for k, a in enumerate(actions)}
    back = None
    if gp.metric:
        problem.clear_quality_metrics()  # pyperplan plans for length; fss_sat reports the cost
    if problem.kind.has_negative_conditions():
        from unified_planning.shortcuts import CompilationKind, Compiler

        with Compiler(name="up_negative_conditions_remover") as c:
            res = c.compile(problem, CompilationKind.NEGATIVE_CONDITIONS_REMOVING)
        problem, back = res.problem, res.map_back_action_instance
    name = "pyperplan-opt" if optimal else "pyperplan"
    with OneshotPlanner(name=name) as planner:
        result = planner.solve(problem, timeout=timeout)
    if result.status in (S.SOLVED_SATISFICING, S.SOLVED_OPTIMALLY):
        steps = [(back(a) if back else a).action.name for a in result.plan.actions]
        return "found", tuple(index[s] for s in steps), "", name
    if result.status in (S.UNSOLVABLE_PROVEN, S.UNSOLVABLE_INCOMPLETELY):  # pyperplan's searches are complete
        return "unsolvable", None, "pyperplan exhausted the reachable states", name
    return _other(result, name)


def _other(result: Any, name: str) -> Reply:
    from unified_planning.engines import PlanGenerationResultStatus as S

    if result.status == S.TIMEOUT:
        return "timeout", None, f"{name} ran out of time", name
    if result.status == S.MEMOUT:
        return "error", None, f"{name} ran out of memory", name
    if result.status == S.UNSUPPORTED_PROBLEM:
        return "unsupported", None, f"{name} does not support this problem", name
    logs = " ".join(m.message.strip() for m in result.log_messages or () if m.message.strip())
    last = logs.splitlines()[-1][:200] if logs else "no log"
    return "error", None, f"{name}: {result.status.name.lower()} ({last})", name
