"""Plan success: plan from the estimated state, execute from the truth (the benchmark's downstream metric).

Oracles: from a true reachable state of a domain whose goal is reachable from every state,
a plan exists and succeeds; from a state that puts one item on two tables the plan (if any)
succeeds exactly when the shortest-path check by BFS says its actions apply to the truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from conftest import DOMAINS, space, task

from fss_sat.errors import InputError
from fss_sat.evaluation.bench import BenchConfig, resolve_problems, run_bench
from fss_sat.evaluation.plan_success import PlanScorer


@dataclass(frozen=True)
class Outcome:
    status: str
    plan: tuple[str, ...] | None


class ScriptedPlanner:
    """Returns the plan to the goal that a BFS finds from the state, and counts its calls."""

    def __init__(self, t):
        self.task = t
        self.calls = 0

    def plan_state(self, t, bits):
        self.calls += 1
        # BFS over the reachable graph from `bits` (it is a reachable state in these tests)
        from collections import deque

        start = tuple(bits)
        prev = {start: None}
        queue = deque([start])
        while queue:
            cur = queue.popleft()
            if t.goal_satisfied(np.array(cur)):
                steps = []
                while prev[cur] is not None:
                    cur, act = prev[cur]
                    steps.append(act)
                return Outcome("found", tuple(reversed(steps)))
            for a in t.applicable(np.array(cur)):
                nxt = tuple(t.apply(np.array(cur), a))
                if nxt not in prev:
                    prev[nxt] = (cur, str(a))
                    queue.append(nxt)
        return Outcome("unsolvable", None)


def test_scorer_plans_each_distinct_state_once_and_executes_from_the_truth():
    t = task("tables", "p01")
    M = space("tables", "p01").bit_matrix()
    planner = ScriptedPlanner(t)
    scorer = PlanScorer(t, planner)
    truth = M[[0, 1, 2, 0, 1, 2]]
    score = scorer.score(truth, truth)
    assert planner.calls == 3  # six frames, three distinct states
    assert (score.plan_found, score.plan_success, score.plan_timeouts, score.frames) == (1.0, 1.0, 0, 6)
    # the estimate of frame 0 is another reachable state: its plan is run from the truth
    est = M[[1]]
    plan = planner.plan_state(t, M[1]).plan
    expected = _runs_to_goal(t, M[0], plan)
    s = scorer.score(est, M[[0]])
    assert s.plan_found == 1.0 and s.plan_success == float(expected)
    with pytest.raises(InputError, match="matching N x F arrays"):
        scorer.score(M[:2], M[:3])


def _runs_to_goal(t, bits, plan) -> bool:
    cur = np.array(bits)
    for step in plan:
        a = t.action_by_name(step)
        if not (cur[list(a.pre_pos)].all() and not cur[list(a.pre_neg)].any()):
            return False
        cur = t.apply(cur, a)
    return t.goal_satisfied(cur)


@pytest.mark.planner
@pytest.mark.slow
def test_bench_rows_carry_plan_success_when_asked():
    cfg = BenchConfig(
        problems=resolve_problems([], ["tables/p01"], DOMAINS),
        estimators=("vlm",),
        samplers=("threshold", "maxsat"),
        seeds=(0,),
        frames=12,
        train_frames=50,
        plan=True,
        plan_timeout=20.0,
    )
    rows = {r.sampler: r for r in run_bench(cfg).rows}
    for r in rows.values():
        assert 0.0 <= r.plan_success <= r.plan_found <= 1.0 and r.plan_timeouts == 0
    # tables is reversible: every valid state can reach the goal, so a valid MaxSAT state always
    # yields a plan; it succeeds from the truth unless the estimate is wrong
    assert rows["maxsat"].validity == 1.0 and rows["maxsat"].plan_found == 1.0
    plain = run_bench(BenchConfig(**{**_fields(cfg), "plan": False}))
    assert all(r.plan_timeouts is None and np.isnan(r.plan_found) for r in plain.rows)
    assert all(r.to_dict()["plan_found"] is None for r in plain.rows)


def _fields(cfg):
    from dataclasses import fields

    return {f.name: getattr(cfg, f.name) for f in fields(cfg)}


def test_plan_options_are_checked():
    refs = resolve_problems([], ["tables/p01"], DOMAINS)
    with pytest.raises(InputError, match="plan frames must be at least 1"):
        run_bench(BenchConfig(problems=refs, plan=True, plan_frames=0))
    with pytest.raises(InputError, match="plan timeout must be positive"):
        run_bench(BenchConfig(problems=refs, plan=True, plan_timeout=0.0))
