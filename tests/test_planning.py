"""fss_sat.planning: pyperplan plans (through unified-planning) from estimated states, run on the truth.

Real unified-planning and pyperplan, no mocks. Plans are checked twice: by `execute` (the
task's own ground actions) and by unified-planning's sequential plan validator on the
original PDDL (equality included), so the two judge each other.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, space, task
from fss_sat.errors import InputError
from fss_sat.planning import Planner, PlanOutcome, execute, plan, plan_success

INIT_CASES = [
    ("blocksworld", "p04"), ("tables", "p01"), ("gripper", "p02"),
    ("hanoi", "p03"), ("hanoi", "p04"), ("containers", "p04"), ("realrobot", "p02"),
]  # fmt: skip


@pytest.fixture(scope="module")
def planner():
    with Planner(timeout=30.0, cache=0) as p:
        yield p


def validator_says(t, state, steps) -> bool:
    """Unified-planning's own verdict on `steps` from `state` (original PDDL, equality kept)."""
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.io import PDDLReader
    from unified_planning.plans import ActionInstance, SequentialPlan
    from unified_planning.shortcuts import PlanValidator

    problem = PDDLReader().parse_problem_string(t.domain_text, t.with_init(state))
    actions = []
    for step in steps:
        name, _, rest = step.partition("(")
        args = [a for a in rest.rstrip(")").split(",") if a]
        actions.append(ActionInstance(problem.action(name), [problem.object(a) for a in args]))
    with PlanValidator(name="sequential_plan_validator") as v:
        return v.validate(problem, SequentialPlan(actions)).status == ValidationResultStatus.VALID


def states_of(d, p, k, seed):
    m = space(d, p).bit_matrix()
    return m[np.random.default_rng(seed).choice(len(m), size=min(k, len(m)), replace=False)]


@pytest.mark.parametrize("d,p", INIT_CASES)
def test_plan_from_init_reaches_goal(planner, d, p):
    t = task(d, p)
    out = planner.plan_state(t, t.init_bits())
    assert out.status == "found", out.message
    assert out.plan and all(" " not in s and s == s.lower() and s.endswith(")") for s in out.plan)
    assert {str(a) for a in t.actions} >= set(out.plan)
    assert execute(t, t.init_bits(), out.plan)
    assert validator_says(t, t.init_bits(), out.plan)


@pytest.mark.parametrize("d,p", [("tables", "p02"), ("hanoi", "p03"), ("containers", "p04"), ("gripper", "p02")])
def test_plan_from_reachable_state_and_cross_check(planner, d, p):
    t = task(d, p)
    states = states_of(d, p, 3, seed=1)
    for s in states:
        out = planner.plan_state(t, s)
        assert out.status == "found", out.message
        assert execute(t, s, out.plan) and validator_says(t, s, out.plan)
    # a plan for one state run from another: execute and the validator must agree
    for a, b in [(0, 1), (1, 2), (2, 0)]:
        steps = planner.plan_state(t, states[a]).plan
        assert execute(t, states[b], steps) == validator_says(t, states[b], steps)


def test_invalid_estimated_state(planner):
    t = task("gripper", "p01")  # two balls
    est = {f: False for f in t.features}  # both balls in the left gripper, right one free
    est |= {"at-robby(rooma)": True, "carry(ball1,left)": True, "carry(ball2,left)": True, "free(right)": True}
    truth = t.bits_from_atoms(["at-robby(rooma)", "carry(ball1,left)", "at(ball2,rooma)", "free(right)"])
    out, ok = plan_success(t, est, truth, planner)
    assert out.status in ("found", "no_plan")
    if out.found:
        assert ok == execute(t, truth, out.plan) == validator_says(t, truth, out.plan)
        assert execute(t, est, out.plan) == validator_says(t, est, out.plan)
    good, ok_good = plan_success(t, truth, truth, planner)
    assert good.found and ok_good


def test_goal_already_holds_gives_empty_plan(planner):
    t = task("tables", "p01")
    m = space("tables", "p01").bit_matrix()
    goal_state = next(s for s in m if t.goal_satisfied(s))
    out = planner.plan_text(t.domain_text, t.with_init(goal_state))
    assert (out.status, out.plan) == ("found", ())
    assert execute(t, goal_state, ()) and not execute(t, t.init_bits(), ())


def test_execute_rejects_bad_steps_and_input():
    t = task("tables", "p01")
    init = t.init_bits()
    good = ["pick-up(milk-carton,wood-table)", "put-down(milk-carton,white-table)"]
    assert not execute(t, init, good)  # valid steps, goal not reached
    assert not execute(t, init, ["fly(milk-carton)"])  # no such ground action
    assert not execute(t, init, ["pick-up(milk-carton,black-table)"])  # precondition fails
    assert not execute(t, init, [*good, "put-down(milk-carton,white-table)"])
    assert not execute(t, init, None)
    steps = plan(t, init)
    assert isinstance(steps, list) and execute(t, init, steps)
    assert execute(t, dict(zip(t.features, init)), [s.upper().replace(",", ", ") for s in steps]) is True
    with pytest.raises(InputError, match="shape"):
        execute(t, init[:-1], good)
    with pytest.raises(InputError, match="step 1"):
        execute(t, init, ["pick-up(milk-carton,wood-table)", 3])
    with pytest.raises(InputError, match="sequence"):
        execute(t, init, "pick-up(milk-carton,wood-table)")
    with pytest.raises(InputError, match="no value"):
        execute(t, {"robot-gripper-empty()": True}, good)


def test_timeout_kills_worker_and_next_call_works():
    hard = task("blocksworld", "p08")  # about 0.7 s for gbf + hff
    easy = task("tables", "p01")
    with Planner(timeout=0.05, cache=0) as p:
        out = p.plan_state(hard, hard.init_bits())
        assert out.status == "timeout" and out.plan is None and out.seconds >= 0.05
        assert p._worker is None
        again = p.plan_state(easy, easy.init_bits(), timeout=30)
        assert again.found and execute(easy, easy.init_bits(), again.plan)
        dead = p._worker.proc
        dead.kill()  # a worker killed from outside between calls is replaced
        dead.wait()
        assert p.plan_state(easy, easy.init_bits(), timeout=30).plan == again.plan
        proc = p._worker.proc
        assert proc is not dead
    assert proc.poll() is not None  # close() reaped the worker


def test_unsolvable_goal_gives_none(planner, tmp_path):
    t = task("hanoi", "p03")  # on(d3,d1): the largest disc on the smallest is a dead atom
    text = t.problem_text
    start = text.index("(:goal")
    (tmp_path / "domain.pddl").write_text(t.domain_text)
    (tmp_path / "p.pddl").write_text(text[:start] + "(:goal (on d3 d1)))\n")
    from fss_sat import load_task

    dead = load_task(tmp_path / "domain.pddl", tmp_path / "p.pddl")
    assert plan(dead, dead.init_bits(), timeout=20) is None
    out = planner.plan_state(dead, dead.init_bits())
    assert out.status == "no_plan" and out.plan is None


LIGHTS = """(define (domain lights)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types light)
  (:predicates (lit ?l - light) (linked ?a - light ?b - light))
  (:action switch-on :parameters (?l - light) :precondition (not (lit ?l)) :effect (lit ?l))
  (:action swap :parameters (?a - light ?b - light)
    :precondition (and (lit ?a) (not (lit ?b)) (linked ?a ?b) (not (= ?a ?b)))
    :effect (and (not (lit ?a)) (lit ?b))))
"""
LIGHTS_P = """(define (problem two) (:domain lights) (:objects l1 l2 l3 - light)
  (:init (lit l2) (linked l2 l3) (linked l1 l1))
  (:goal (and (lit l1) (lit l3) (not (lit l2)))))
"""


def test_negative_preconditions_and_goals(planner, tmp_path):
    from fss_sat import load_task

    (tmp_path / "d.pddl").write_text(LIGHTS)
    (tmp_path / "p.pddl").write_text(LIGHTS_P)
    t = load_task(tmp_path / "d.pddl", tmp_path / "p.pddl")
    for s in (t.init_bits(), t.bits_from_atoms(["lit(l1)", "lit(l2)"]), t.bits_from_atoms(["lit(l3)"])):
        out = planner.plan_state(t, s)
        assert out.found and execute(t, s, out.plan) and validator_says(t, s, out.plan)
    stuck = t.bits_from_atoms(["lit(l2)", "lit(l3)"])  # l2 goes dark only by a swap into a dark l3
    assert planner.plan_state(t, stuck).status == "no_plan"


def test_deterministic_and_cached(planner):
    t = task("gripper", "p03")
    s = states_of("gripper", "p03", 1, seed=3)[0]
    first = planner.plan_state(t, s)  # no cache: the worker plans again
    assert first.found and planner.plan_state(t, s).plan == first.plan
    with Planner(cache=4) as other:  # another worker process, same plan
        one = other.plan_state(t, s)
        assert one.plan == first.plan and other.plan_state(t, s) is one


def test_bad_arguments_and_bad_pddl(planner):
    for kwargs in ({"timeout": 0}, {"timeout": float("nan")}, {"search": "dfs"}, {"heuristic": "h2"}, {"cache": -1}):
        with pytest.raises(InputError):
            Planner(**kwargs)
    with pytest.raises(InputError, match="strings"):
        planner.plan_text(None, "")
    t = task("tables", "p01")
    out = planner.plan_text(t.domain_text, "(define (problem x) (:domain tables) (:init (broken")
    assert isinstance(out, PlanOutcome) and out.status == "error" and out.message
    assert planner.plan_state(t, t.init_bits()).found  # the worker survived


def test_import_is_cheap_and_exit_is_clean():
    code = (
        "import sys, fss_sat.planning as fp\n"
        "assert 'unified_planning' not in sys.modules\n"
        "from fss_sat import load_task\n"
        "t = load_task('tables', 'p01')\n"
        "print(len(fp.plan(t, t.init_bits())))\n"
    )
    r = subprocess.run([sys.executable, "-W", "error", "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert (r.returncode, r.stdout.strip(), r.stderr) == (0, "6", "")


# ---------------------------------------------------------------- ADL: conditional effects and copies


def _adl(name):
    from fss_sat import StateSpace, load_task

    data = ROOT / "tests" / "data" / "adl"
    t = load_task(str(data / f"{name}.pddl"), str(data / f"{name}_p1.pddl"))
    return t, StateSpace.build(t, max_states=50_000)


def _bfs_plans(sp, start: int, rng, n: int):
    """A shortest plan from `start` to a goal state over the BFS successor lists (the oracle),
    and `n` random paths of BFS edges: (steps, end state index)."""
    t = sp.task
    indptr, target, act = sp.successors()
    parent = {start: None}
    order = [start]
    for s in order:
        for e in range(indptr[s], indptr[s + 1]):
            parent.setdefault(int(target[e]), (s, e))
            if int(target[e]) not in order:
                order.append(int(target[e]))
    goal = next(s for s in order if t.goal_satisfied(sp.bits(s)))
    steps, s = [], goal
    while parent[s] is not None:
        s, e = parent[s]
        steps.append(str(t.actions[act[e]]))
    walks = []
    for _ in range(n):
        s, path = start, []
        for _ in range(int(rng.integers(1, 8))):
            if indptr[s] == indptr[s + 1]:
                break
            e = int(rng.integers(indptr[s], indptr[s + 1]))
            path.append(str(t.actions[act[e]]))
            s = int(target[e])
        walks.append((path, s))
    return steps[::-1], walks


@pytest.mark.parametrize("name", ["briefcase", "elevator", "rooms"])
def test_execute_runs_conditional_effects_and_the_applicable_copy(name):
    """pyperplan plans no ADL task, so plans come from BFS: the shortest plan to the goal
    executes, its strict prefixes do not, and random BFS paths end where `execute` says."""
    t, sp = _adl(name)
    rng = np.random.default_rng(0)
    for start in [0, *rng.choice(len(sp), size=5, replace=False).tolist()]:
        bits = sp.bits(start)
        steps, walks = _bfs_plans(sp, start, rng, 20)
        assert execute(t, bits, steps)
        assert not any(execute(t, bits, steps[:k]) for k in range(len(steps)))  # shortest: no prefix reaches it
        for path, end in walks:
            assert execute(t, bits, path) == t.goal_satisfied(sp.bits(end))
    if name == "briefcase":  # the dictionary moves with the briefcase (a conditional effect)
        packed = t.apply(t.init_bits(), t.action_by_name("put-in(dict,home)"))
        assert not t.goal_satisfied(packed)
        assert execute(t, packed, ["move(home,office)"])
        assert not execute(t, packed, ["move(home,park)"])
        assert execute(t, packed, ["move(home,park)", "move(park,office)"])  # dict travels twice
    if name == "elevator":  # stop(f) has copies, and a plan needs a later one
        steps = _bfs_plans(sp, 0, rng, 0)[0]
        assert any(len(t.actions_by_name(s)) > 1 for s in steps)


def test_execute_is_false_when_no_copy_of_a_step_applies():
    t, sp = _adl("elevator")
    init = t.init_bits()  # the lift is at f1
    assert len(t.actions_by_name("stop(f2)")) > 1
    assert t.applicable_copy(init, "stop(f2)") is None
    assert not execute(t, init, ["stop(f2)"])
    assert not execute(t, init, ["up(f1,f2)", "stop(f3)"])  # stop(f3) needs the lift at f3
    assert not execute(t, init, ["stop(f9)"])  # no such ground action
