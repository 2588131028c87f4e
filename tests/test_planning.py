"""fss_sat.planning: plans on the ground task (Fast Downward through up-fast-downward), from
estimated states, run on the truth.

Real unified-planning and engines, no mocks. Plans are checked twice: by `execute` (the
task's own ground actions) and by unified-planning's sequential plan validator on the
original PDDL (equality included), so the two judge each other.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, slow_unless, space, task

from fss_sat.errors import InputError
from fss_sat.planning import Planner, execute, plan, plan_success

INIT_CASES = [
    ("blocksworld", "p04"), ("tables", "p01"), ("gripper", "p02"),
    ("hanoi", "p03"), ("hanoi", "p04"), ("containers", "p04"), ("realrobot", "p02"),
]  # fmt: skip


pytestmark = pytest.mark.planner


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


@pytest.mark.parametrize("d,p", slow_unless(INIT_CASES, [("blocksworld", "p04"), ("tables", "p01")]))
def test_plan_from_init_reaches_goal(planner, d, p):
    t = task(d, p)
    out = planner.plan_state(t, t.init_bits())
    assert out.status == "found", out.message
    assert out.plan and all(" " not in s and s == s.lower() and s.endswith(")") for s in out.plan)
    assert {str(a) for a in t.actions} >= set(out.plan)
    assert execute(t, t.init_bits(), out.plan)
    assert validator_says(t, t.init_bits(), out.plan)


@pytest.mark.parametrize("d,p", slow_unless([("tables", "p02"), ("hanoi", "p03"), ("containers", "p04"), ("gripper", "p02")],
                                             [("tables", "p02")]))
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
    assert out.status in ("found", "unsolvable")
    if out.found:
        assert ok == execute(t, truth, out.plan) == validator_says(t, truth, out.plan)
        assert execute(t, est, out.plan) == validator_says(t, est, out.plan)
    good, ok_good = plan_success(t, truth, truth, planner)
    assert good.found and ok_good


def test_goal_already_holds_gives_empty_plan(planner):
    t = task("tables", "p01")
    m = space("tables", "p01").bit_matrix()
    goal_state = next(s for s in m if t.goal_satisfied(s))
    out = planner.plan_state(t, goal_state)
    assert (out.status, out.plan, out.cost, out.engine) == ("found", (), 0, "")
    assert execute(t, goal_state, ()) and not execute(t, t.init_bits(), ())


@pytest.mark.slow
def test_execute_rejects_bad_steps_and_input():
    t = task("tables", "p01")
    init = t.init_bits()
    good = ["pick-up(milk-carton,wood-table)", "put-down(milk-carton,white-table)"]
    assert not execute(t, init, good)  # valid steps, goal not reached
    assert not execute(t, init, ["fly(milk-carton)"])  # no such ground action
    assert not execute(t, init, ["pick-up(milk-carton,black-table)"])  # precondition fails
    assert not execute(t, init, [*good, "put-down(milk-carton,white-table)"])
    assert not execute(t, init, None)
    steps = list(plan(t, init).plan)
    assert execute(t, init, steps)
    assert execute(t, dict(zip(t.features, init)), [s.upper().replace(",", ", ") for s in steps]) is True
    with pytest.raises(InputError, match="shape"):
        execute(t, init[:-1], good)
    with pytest.raises(InputError, match="step 1"):
        execute(t, init, ["pick-up(milk-carton,wood-table)", 3])
    with pytest.raises(InputError, match="sequence"):
        execute(t, init, "pick-up(milk-carton,wood-table)")
    with pytest.raises(InputError, match="no value"):
        execute(t, {"robot-gripper-empty()": True}, good)


@pytest.mark.slow
def test_timeout_kills_worker_and_next_call_works():
    hard = task("blocksworld", "p08")  # about 0.3 s: Fast Downward's start-up alone passes 0.05 s
    easy = task("tables", "p01")
    with Planner(timeout=0.05, cache=0) as p:
        out = p.plan_state(hard, hard.init_bits())
        assert out.status == "timeout" and out.plan is None and out.seconds >= 0.05 and out.message
        again = p.plan_state(easy, easy.init_bits(), timeout=30)
        assert again.found and execute(easy, easy.init_bits(), again.plan)
        dead = p._worker.proc
        dead.kill()  # a worker killed from outside between calls is replaced
        dead.wait()
        assert p.plan_state(easy, easy.init_bits(), timeout=30).plan == again.plan
        proc = p._worker.proc
        assert proc is not dead
    assert proc.poll() is not None  # close() reaped the worker


def test_unreachable_goal_is_unsolvable_without_an_engine(planner, tmp_path):
    t = task("hanoi", "p03")  # on(d3,d1): the largest disc on the smallest is a dead atom
    text = t.problem_text
    start = text.index("(:goal")
    (tmp_path / "domain.pddl").write_text(t.domain_text)
    (tmp_path / "p.pddl").write_text(text[:start] + "(:goal (on d3 d1)))\n")
    from fss_sat import load_task

    dead = load_task(tmp_path / "domain.pddl", tmp_path / "p.pddl")
    out = plan(dead, dead.init_bits(), timeout=20)
    assert (out.status, out.plan, out.engine) == ("unsolvable", None, "") and "on(d3,d1)" in out.message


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


@pytest.mark.slow
def test_negative_preconditions_and_goals(planner, tmp_path):
    from fss_sat import load_task

    (tmp_path / "d.pddl").write_text(LIGHTS)
    (tmp_path / "p.pddl").write_text(LIGHTS_P)
    t = load_task(tmp_path / "d.pddl", tmp_path / "p.pddl")
    for s in (t.init_bits(), t.bits_from_atoms(["lit(l1)", "lit(l2)"]), t.bits_from_atoms(["lit(l3)"])):
        out = planner.plan_state(t, s)
        assert out.found and execute(t, s, out.plan) and validator_says(t, s, out.plan)
    stuck = t.bits_from_atoms(["lit(l2)", "lit(l3)"])  # l2 goes dark only by a swap into a dark l3
    out = planner.plan_state(t, stuck)  # relaxed-reachable, so an engine has to prove it
    assert out.status == "unsolvable" and out.engine.startswith("fast-downward") and out.message


@pytest.mark.slow
def test_deterministic_and_cached(planner):
    t = task("gripper", "p03")
    s = states_of("gripper", "p03", 1, seed=3)[0]
    first = planner.plan_state(t, s)  # no cache: the worker plans again
    assert first.found and planner.plan_state(t, s).plan == first.plan
    with Planner(cache=4) as other:  # another worker process, same plan
        one = other.plan_state(t, s)
        assert one.plan == first.plan and other.plan_state(t, s) is one


def test_bad_arguments(planner):
    for kwargs in ({"timeout": 0}, {"timeout": float("nan")}, {"engine": "lama"}, {"optimal": "yes"}, {"cache": -1}):
        with pytest.raises(InputError):
            Planner(**kwargs)
    t = task("tables", "p01")
    with pytest.raises(InputError, match="shape"):
        planner.plan_state(t, t.init_bits()[:-1])
    with pytest.raises(InputError, match="optimal"):
        planner.plan_state(t, t.init_bits(), optimal=1)
    assert planner.plan_state(t, t.init_bits()).found  # the worker survived


@pytest.mark.slow
def test_import_is_cheap_and_exit_is_clean():
    code = (
        "import sys, fss_sat.planning as fp\n"
        "assert 'unified_planning' not in sys.modules\n"
        "from fss_sat import load_task\n"
        "t = load_task('tables', 'p01')\n"
        "print(len(fp.plan(t, t.init_bits()).plan))\n"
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
    """Plans from BFS: the shortest plan to the goal executes, its strict prefixes do not, and
    random BFS paths end where `execute` says."""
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


# ---------------------------------------------------------------- oracles: BFS, uniform-cost search, UP's validator


def _search(t, start):
    """Uniform-cost search over the task's own ground actions: {state: least cost} of every
    state reachable from `start` (the oracle for found/unsolvable and for optimal costs)."""
    import heapq

    s0 = tuple(bool(x) for x in start)
    best = {s0: 0}
    heap = [(0, s0)]
    while heap:
        c, s = heapq.heappop(heap)
        if c > best[s]:
            continue
        for a in t.applicable(np.array(s)):
            n = tuple(bool(x) for x in t.apply(np.array(s), a))
            if c + a.cost < best.get(n, float("inf")):
                best[n] = c + a.cost
                heapq.heappush(heap, (c + a.cost, n))
    return best


def _with_goal(t, tmp, rng):
    """The task again, with a random goal of one to three feature literals written into its problem."""
    from fss_sat import load_task

    lits = []
    for f in rng.sample(t.features, min(len(t.features), rng.randint(1, 3))):
        name, _, rest = f.partition("(")
        atom = f"({' '.join([name, *[a for a in rest.rstrip(')').split(',') if a]])})"
        lits.append(atom if rng.random() < 0.7 else f"(not {atom})")
    text = (tmp / "problem.pddl").read_text().replace("(:goal (and))", f"(:goal (and {' '.join(lits)}))")
    (tmp / "goal.pddl").write_text(text)
    return load_task(tmp / "domain.pddl", tmp / "goal.pddl")


@pytest.mark.slow
def _random_goal_tasks(seed: int, tmp, adl: bool, n: int):
    """`n` random tasks with random goals (seeded): (task, the least costs of its goal states
    from :init by uniform-cost search, empty when no goal state is reachable)."""
    import random

    from test_invariants import _random_task

    rng = random.Random(seed)
    checked = 0
    while checked < n:
        base = _random_task(rng, tmp, adl=adl)
        if base is None or not base.features:
            continue
        t = _with_goal(base, tmp, rng)
        checked += 1
        reach = _search(t, t.init_bits())
        yield t, [c for s, c in reach.items() if t.goal_satisfied(np.array(s))]


@pytest.mark.oracle
@pytest.mark.parametrize("adl", [False, True], ids=["strips", "adl"])
def test_random_tasks_plan_exactly_when_a_goal_is_reachable(planner, tmp_path, adl):
    found = 0
    for t, goal_costs in _random_goal_tasks(4242 + adl, tmp_path, adl, 40):
        out = planner.plan_state(t, t.init_bits(), optimal=True)
        assert out.message or out.found
        if not goal_costs:
            assert out.status == "unsolvable", (out, (tmp_path / "domain.pddl").read_text())
            continue
        assert out.status == "found", (out, (tmp_path / "domain.pddl").read_text(), (tmp_path / "goal.pddl").read_text())
        found += 1
        assert execute(t, t.init_bits(), out.plan) and validator_says(t, t.init_bits(), out.plan)
        assert out.cost == len(out.plan) == min(goal_costs)  # unit costs: optimal is shortest
        fast = planner.plan_state(t, t.init_bits())
        assert fast.found and execute(t, t.init_bits(), fast.plan) and validator_says(t, t.init_bits(), fast.plan)
    assert found >= 10


ROADS = """(define (domain roads)
  (:requirements :strips :typing :action-costs)
  (:types place)
  (:predicates (at ?p - place) (road ?a - place ?b - place))
  (:functions (total-cost) - number (length ?a - place ?b - place) - number)
  (:action drive :parameters (?a - place ?b - place)
    :precondition (and (at ?a) (road ?a ?b))
    :effect (and (not (at ?a)) (at ?b) (increase (total-cost) (length ?a ?b)))))
"""


@pytest.mark.slow
@pytest.mark.oracle
def test_optimal_plans_cost_what_uniform_cost_search_finds(planner, tmp_path):
    import random

    from fss_sat import load_task

    rng = random.Random(99)
    (tmp_path / "d.pddl").write_text(ROADS)
    for trial in range(8):
        n = rng.randint(4, 7)
        places = [f"c{i}" for i in range(n)]
        roads = {(a, b): rng.randint(0, 9) for a in places for b in places if a != b and rng.random() < 0.45}
        init = ["(at c0)"] + [f"(road {a} {b}) (= (length {a} {b}) {c})" for (a, b), c in roads.items()]
        goal = f"c{n - 1}"
        (tmp_path / "p.pddl").write_text(
            f"(define (problem r{trial}) (:domain roads) (:objects {' '.join(places)} - place)"
            f" (:init {' '.join(init)} (= (total-cost) 0)) (:goal (at {goal})) (:metric minimize (total-cost)))"
        )
        t = load_task(tmp_path / "d.pddl", tmp_path / "p.pddl")
        reach = _search(t, t.init_bits())
        costs = [c for s, c in reach.items() if t.goal_satisfied(np.array(s))]
        out = planner.plan_state(t, t.init_bits(), optimal=True)
        if not costs:
            assert out.status == "unsolvable"
            continue
        assert out.found and out.cost == min(costs), (out, roads)
        assert execute(t, t.init_bits(), out.plan) and validator_says(t, t.init_bits(), out.plan)
        sat = planner.plan_state(t, t.init_bits())
        assert sat.found and sat.cost >= out.cost and execute(t, t.init_bits(), sat.plan)


FLIP = """(define (domain flip)
  (:requirements :strips :negative-preconditions :conditional-effects)
  (:predicates (on) (done) (blocked) (ready))
  (:action flip :parameters () :precondition (ready) :effect (and (not (on)) (on) (done)))
  (:action stuck :parameters () :precondition (and (blocked) (not (blocked))) :effect (done))
  (:action toggle :parameters () :precondition (not (done))
    :effect (and (when (on) (not (on))) (when (not (on)) (on)) (when (ready) (not (ready)))))
  (:action arm :parameters () :precondition (not (ready)) :effect (ready)))
"""


@pytest.mark.slow
def test_an_action_that_adds_and_deletes_an_atom_and_one_that_never_applies(planner, tmp_path):
    """The add wins (as in fss_sat, Fast Downward and UP's validator); an action whose
    precondition contradicts itself is dropped rather than passed to the engine."""
    from fss_sat import load_task

    (tmp_path / "d.pddl").write_text(FLIP)
    (tmp_path / "p.pddl").write_text("(define (problem f) (:domain flip) (:init) (:goal (and (on) (done))))")
    t = load_task(tmp_path / "d.pddl", tmp_path / "p.pddl")
    for opt in (False, True):
        out = planner.plan_state(t, t.init_bits(), optimal=opt)
        assert out.found, out.message
        assert execute(t, t.init_bits(), out.plan) and validator_says(t, t.init_bits(), out.plan)
        assert out.plan[-1] == "flip()"


def test_a_plan_that_fails_the_check_is_an_error_naming_the_step(monkeypatch):
    from fss_sat.planning import planner as planner_module

    t = task("tables", "p01")
    gp = planner_module.ground_problem(t, t.init_bits())
    first = next(k for k, a in enumerate(gp.actions) if str(t.actions[a.index]).startswith("put-down"))
    out = planner_module.Planner._checked(t, t.init_bits(), gp, "found", (first,), "", "test-engine", 0.1)
    assert (out.status, out.plan, out.engine) == ("error", None, "test-engine")
    assert "step 1" in out.message and "precondition" in out.message


def test_files_unified_planning_cannot_read_are_planned_from_the_ground_task(planner, tmp_path):
    """philosophers (IPC 2004, axioms and ADL) and STRIPS written without a space before a
    variable, `(at-plane?a)`: unified-planning's reader refuses both, fss_sat reads them, and
    the ground task is what is planned."""
    from conftest import ROOT as root

    from fss_sat import load_task

    data = root / "tests" / "data" / "ipc_dev" / "philosophers"
    phil = load_task(data / "domain.pddl", data / "p01-phil2.pddl")
    out = planner.plan_state(phil, phil.init_bits())
    assert out.found, out.message
    assert execute(phil, phil.init_bits(), out.plan) and out.cost == len(out.plan)
    (tmp_path / "d.pddl").write_text("""(define (domain fly) (:requirements :strips)
      (:predicates (plane ?a) (at-plane ?a ?c) (city ?c))
      (:action fly :parameters (?a ?from ?to)
        :precondition (and (plane?a) (city?to) (at-plane?a ?from))
        :effect (and (not (at-plane?a ?from)) (at-plane?a ?to))))""")
    (tmp_path / "p.pddl").write_text("""(define (problem f) (:domain fly) (:objects p x y z)
      (:init (plane p) (city x) (city y) (city z) (at-plane p x)) (:goal (at-plane p z)))""")
    t = load_task(tmp_path / "d.pddl", tmp_path / "p.pddl")
    out = planner.plan_state(t, t.init_bits())
    assert (out.status, out.plan) == ("found", ("fly(p,x,z)",))


def test_a_goal_that_is_statically_false_is_unsolvable_without_an_engine(planner, tmp_path):
    t = task("hanoi", "p03")
    text = t.problem_text
    (tmp_path / "domain.pddl").write_text(t.domain_text)
    (tmp_path / "p.pddl").write_text(text[: text.index("(:goal")] + "(:goal (and (smaller d1 d3) (on d1 d2))))\n")
    from fss_sat import load_task

    dead = load_task(tmp_path / "domain.pddl", tmp_path / "p.pddl")
    out = planner.plan_state(dead, dead.init_bits())
    assert (out.status, out.plan, out.engine) == ("unsolvable", None, "")
    assert "false in every state" in out.message


@pytest.mark.slow
def test_pyperplan_fallback_plans_strips_and_says_what_it_cannot(tmp_path):
    from fss_sat import load_task

    (tmp_path / "d.pddl").write_text(LIGHTS)
    (tmp_path / "p.pddl").write_text(LIGHTS_P)
    lights = load_task(tmp_path / "d.pddl", tmp_path / "p.pddl")  # negative conditions: compiled away
    (tmp_path / "f.pddl").write_text(FLIP)
    (tmp_path / "fp.pddl").write_text("(define (problem f) (:domain flip) (:init) (:goal (and (on) (done))))")
    flip = load_task(tmp_path / "f.pddl", tmp_path / "fp.pddl")  # conditional effects
    with Planner(engine="pyperplan", cache=0) as p:
        out = p.plan_state(lights, lights.init_bits())
        assert out.found and out.engine == "pyperplan" and execute(lights, lights.init_bits(), out.plan)
        assert validator_says(lights, lights.init_bits(), out.plan)
        no = p.plan_state(flip, flip.init_bits())
        assert no.status == "unsupported" and "conditional effects" in no.message and "up-fast-downward" in no.message


@pytest.mark.slow
@pytest.mark.ipc
def test_a_goal_whose_normal_form_is_too_large_is_planned_as_a_conjunction(planner):
    """optical-telegraphs p01: four derived `blocked` atoms of 48 cases each (48^4 in normal
    form) stay apart in `Goal.more`; Fast Downward gets each as a derived atom and plans."""
    from conftest import ROOT as root

    from fss_sat import load_task

    data = root / "tests" / "data" / "ipc_dev" / "optical-telegraphs"
    t = load_task(data / "domain.pddl", data / "p01-opt2.pddl")
    assert not t.goal.unsupported and [len(d) for d in t.goal.disjunctions] == [48, 48, 48, 48]
    out = planner.plan_state(t, t.init_bits())
    assert out.found, out.message
    assert execute(t, t.init_bits(), out.plan) and out.cost == 28  # Fast Downward on the original: 28


PIGEONS = """(define (domain pigeons)
  (:requirements :strips :typing :negative-preconditions)
  (:types pigeon hole)
  (:predicates (free ?h - hole) (placed ?p - pigeon))
  (:action put :parameters (?p - pigeon ?h - hole)
    :precondition (and (free ?h) (not (placed ?p)))
    :effect (and (placed ?p) (not (free ?h)))))
"""


def _pigeon_task(tmp_path, n: int):
    """n+1 pigeons, n holes: unsolvable, yet relaxed-solvable, and the search space is every
    partial placement (too many to exhaust in a test's time)."""
    from fss_sat import load_task

    pigeons = " ".join(f"p{i}" for i in range(n + 1))
    holes = " ".join(f"h{i}" for i in range(n))
    goal = " ".join(f"(placed p{i})" for i in range(n + 1))
    init = " ".join(f"(free h{i})" for i in range(n))
    (tmp_path / "domain.pddl").write_text(PIGEONS)
    (tmp_path / "p.pddl").write_text(f"(define (problem ph) (:domain pigeons) (:objects {pigeons} - pigeon {holes} - hole)"
                                     f" (:init {init}) (:goal (and {goal})))\n")
    return load_task(tmp_path / "domain.pddl", tmp_path / "p.pddl")


def _group_members(pgid: int) -> list[int]:
    """Live processes in process group (or session) `pgid`, read from /proc."""
    from pathlib import Path

    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z" and (int(fields[2]) == pgid or int(fields[3]) == pgid):
            found.append(int(stat.parent.name))
    return found


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_no_engine_process_outlives_a_timeout(tmp_path):
    """Both timeout paths leave no search running: the engine's own limit, and the caller
    killing a worker whose engine is mid-search (which once left Fast Downward running)."""
    import time

    from fss_sat.planning.ground_problem import ground_problem

    t = _pigeon_task(tmp_path, 12)
    with Planner(timeout=2.0, cache=0) as p:
        out = p.plan_state(t, t.init_bits())
        assert out.status == "timeout" and out.message
        worker = p._worker
        assert worker is not None and _group_members(worker.proc.pid) == [worker.proc.pid]  # the search ended
        worker.out.send((ground_problem(t, t.init_bits()), False, "auto", 600.0))
        deadline = time.monotonic() + 30
        while len(_group_members(worker.proc.pid)) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)  # the worker, the driver and its search
        assert len(_group_members(worker.proc.pid)) >= 3
        pgid = worker.proc.pid
        p._discard()  # what a caller-side timeout or Ctrl-C does
        deadline = time.monotonic() + 5
        while _group_members(pgid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _group_members(pgid) == []


@pytest.mark.slow
def test_an_action_with_hundreds_of_conditional_effects_is_planned(tmp_path):
    """Regression (IPC rubiks-cube): Fast Downward's invariant synthesis on a ground action with
    thousands of conditional effects ran past the time limit; past
    MAX_CONDITIONAL_EFFECTS_FOR_INVARIANTS the translator gets no candidates."""
    from fss_sat import load_task
    from fss_sat.planning.fast_downward import MAX_CONDITIONAL_EFFECTS_FOR_INVARIANTS
    from fss_sat.planning.ground_problem import ground_problem

    n = 16
    cycle = "".join(f"(when ({a} ?x ?y) (and ({b} ?x ?y) (not ({a} ?x ?y))))" for a, b in ("pq", "qr", "rp"))
    (tmp_path / "domain.pddl").write_text(
        "(define (domain shift) (:requirements :strips :conditional-effects :universal-preconditions)\n"
        " (:predicates (p ?x ?y) (q ?x ?y) (r ?x ?y) (ready))\n"
        f" (:action rot :parameters () :precondition (ready) :effect (forall (?x ?y) (and {cycle}))))\n")
    init = " ".join(f"({'pqr'[(i + j) % 3]} o{i} o{j})" for i in range(n) for j in range(n))
    objects = " ".join(f"o{i}" for i in range(n))
    (tmp_path / "p.pddl").write_text(f"(define (problem s) (:domain shift) (:objects {objects}) (:init (ready) {init})"
                                     " (:goal (and (r o0 o0) (p o0 o1))))\n")
    t = load_task(tmp_path / "domain.pddl", tmp_path / "p.pddl")
    (rot,) = ground_problem(t, t.init_bits()).actions
    assert sum(1 for e in rot.effects if e.when != ((), ())) > MAX_CONDITIONAL_EFFECTS_FOR_INVARIANTS
    with Planner(timeout=60, cache=0) as p:
        out = p.plan_state(t, t.init_bits())
    assert out.status == "found" and out.plan == ("rot()", "rot()") and execute(t, t.init_bits(), out.plan)


@pytest.mark.slow
@pytest.mark.oracle
@pytest.mark.parametrize("adl", [False, True], ids=["strips", "adl"])
def test_the_sas_path_plans_exactly_when_a_goal_is_reachable(tmp_path, adl):
    """`to_sas` (used past SAS_ABOVE_ACTIONS ground actions) forced on random tasks: Fast
    Downward's search finds a plan exactly when uniform-cost search reaches the goal, optimal
    plans cost the least, and every plan executes. Mutex groups come from the invariants."""
    from fss_sat.planning.execute import check_plan
    from fss_sat.planning.fast_downward import solve_fd
    from fss_sat.planning.ground_problem import GroundProblem, ground_problem

    found = grouped = 0
    for t, goal_costs in _random_goal_tasks(777 + adl, tmp_path, adl, 40):
        gp = ground_problem(t, t.init_bits())
        if not isinstance(gp, GroundProblem):
            assert (gp.status == "found") == (0 in goal_costs) and (gp.status == "unsolvable") == (not goal_costs)
            continue
        grouped += bool(gp.mutex_groups)
        for optimal in (True, False):
            status, steps, message, _ = solve_fd(gp, optimal=optimal, timeout=30, via="sas")
            if not goal_costs:
                assert status == "unsolvable", message
                continue
            assert status == "found", message
            plan = tuple(str(t.actions[gp.actions[k].index]) for k in steps)
            verdict = check_plan(t, t.init_bits(), plan)
            assert verdict.ok, verdict.reason
            if optimal:
                assert verdict.cost == min(goal_costs)
        found += bool(goal_costs)
    assert found >= 8 and grouped >= 3


def test_the_sas_path_keeps_costs_and_goal_disjunctions(tmp_path):
    """Action costs (optimal = Dijkstra on the road map) and a goal with disjunctions (derived
    variables) through `to_sas`."""
    from fss_sat import load_task
    from fss_sat.planning.execute import check_plan
    from fss_sat.planning.fast_downward import solve_fd
    from fss_sat.planning.ground_problem import ground_problem

    (tmp_path / "domain.pddl").write_text(ROADS)
    (tmp_path / "p.pddl").write_text(
        "(define (problem r) (:domain roads) (:objects a b c d - place)"
        " (:init (at a) (road a b) (road b d) (road a c) (road c d) (road a d)"
        " (= (length a b) 1) (= (length b d) 1) (= (length a c) 2) (= (length c d) 2) (= (length a d) 5) (= (total-cost) 0))"
        " (:goal (and (or (at d) (at c)) (or (at d) (at b)))) (:metric minimize (total-cost)))\n")
    t = load_task(tmp_path / "domain.pddl", tmp_path / "p.pddl")
    gp = ground_problem(t, t.init_bits())
    assert gp.goal_any and gp.metric
    status, steps, message, _ = solve_fd(gp, optimal=True, timeout=30, via="sas")
    plan = tuple(str(t.actions[gp.actions[k].index]) for k in steps)
    assert status == "found" and plan == ("drive(a,b)", "drive(b,d)") and check_plan(t, t.init_bits(), plan).cost == 2
