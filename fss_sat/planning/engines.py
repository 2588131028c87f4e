"""The planner process's side: a `GroundProblem` as a unified-planning problem, solved by the
engine that unified-planning's factory picks for its kind.

Features become 0-ary boolean fluents `f<i>` and ground actions 0-ary actions `a<k>` (k indexes
`GroundProblem.actions`), so no name, type or equality of the original PDDL reaches an engine.
The factory (`OneshotPlanner(problem_kind=...)`) takes the first installed engine of its
preference list that supports the kind: Fast Downward (up-fast-downward) before pyperplan.
Where none does:
- optimal planning with conditional effects (Fast Downward's optimal engine uses LM-cut,
  which has no conditional effects) runs Fast Downward with A* and h^max (admissible);
- pyperplan, which has no negative conditions, gets them compiled away by unified-planning's
  `up_negative_conditions_remover`, and satisficing search drops the cost metric (the plan's
  cost is still reported, by fss_sat);
- otherwise the answer is `unsupported`, naming what is missing.

A search that ends without a plan but without a proof (Fast Downward's incomplete searches)
is rerun with A* and the blind heuristic, which proves unsolvability.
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
    if gp.goal_cubes:
        goal.append(Or(*(cube(c) for c in gp.goal_cubes)))
    for g in goal:
        problem.add_goal(g)
    if gp.metric:
        problem.add_quality_metric(MinimizeActionCosts({a: Int(s.cost) for a, s in zip(actions, gp.actions)}))
    return problem, actions


def solve(gp: GroundProblem, *, optimal: bool, engine: str, timeout: float) -> Reply:
    """Plan for `gp` with `engine` ("auto", "fast-downward" or "pyperplan") in `timeout` seconds."""
    from unified_planning.engines import PlanGenerationResultStatus as S
    from unified_planning.shortcuts import OneshotPlanner

    problem, actions = build_problem(gp)
    index = {a.name: k for k, a in enumerate(actions)}
    if engine == "fast-downward" or (engine == "auto" and importlib.util.find_spec("up_fast_downward")):
        if importlib.util.find_spec("up_fast_downward") is None:
            return "unsupported", None, f"the fast-downward engine is not installed: {FD_MISSING}", engine
        return _fast_downward(problem, index, optimal, gp, timeout)
    # pyperplan: STRIPS with positive conditions and no costs
    back = None
    if problem.kind.has_conditional_effects():
        return "unsupported", None, f"pyperplan has no conditional effects: {FD_MISSING}", "pyperplan"
    if optimal and gp.metric and len({s.cost for s in gp.actions}) > 1:
        return "unsupported", None, f"pyperplan cannot minimise action costs: {FD_MISSING}", "pyperplan"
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


def _fast_downward(problem: Any, index: dict[str, int], optimal: bool, gp: GroundProblem, timeout: float) -> Reply:
    from unified_planning.engines import PlanGenerationResultStatus as S
    from unified_planning.shortcuts import OneshotPlanner

    if optimal and gp.has_conditional_effects:
        name, make = "fast-downward astar(hmax())", lambda: _fd_config("astar(hmax())")
    elif optimal:
        name, make = "fast-downward-opt", lambda: OneshotPlanner(name="fast-downward-opt")
    else:
        name, make = "fast-downward", lambda: OneshotPlanner(name="fast-downward")
    with make() as planner:
        result = planner.solve(problem, timeout=timeout)
    if result.status in (S.SOLVED_SATISFICING, S.SOLVED_OPTIMALLY):
        return "found", tuple(index[a.action.name] for a in result.plan.actions), "", name
    if result.status == S.UNSOLVABLE_PROVEN:
        return "unsolvable", None, "Fast Downward proved that no plan exists", name
    if result.status == S.UNSOLVABLE_INCOMPLETELY:
        with _fd_config("astar(blind())") as planner:
            proof = planner.solve(problem, timeout=timeout)
        if proof.status in (S.SOLVED_SATISFICING, S.SOLVED_OPTIMALLY):
            return "found", tuple(index[a.action.name] for a in proof.plan.actions), "", "fast-downward astar(blind())"
        if proof.status in (S.UNSOLVABLE_PROVEN, S.UNSOLVABLE_INCOMPLETELY):  # blind A* is complete
            return "unsolvable", None, "Fast Downward's A* (blind) exhausted the reachable states", name
        result = proof
    return _other(result, name)


def _fd_config(search: str) -> Any:
    from up_fast_downward import FastDownwardPDDLPlanner

    return FastDownwardPDDLPlanner(fast_downward_search_config=search, log_level="warning")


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
