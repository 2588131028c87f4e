"""Hand a state to a planner: pyperplan through unified-planning, with a real timeout.

Pyperplan has no timeout of its own, so `Planner` runs it in a persistent worker process (a
fresh interpreter started by `subprocess`, as multiprocessing's "spawn" does, so the caller's
threads and `__main__` are not copied or re-run) that imports unified-planning once. A request that runs past its timeout kills the worker; the next call
starts a new one. `execute` simulates a plan with the task's own ground actions.

Pyperplan accepts neither equality nor negative preconditions: the worker replaces `(= a b)`
by a static `fss-same-*` atom and `(not (= a b))` by a static `fss-distinct-*` atom (true in
`:init` for the right object pairs), then removes any other negative condition with
unified-planning's `up_negative_conditions_remover`.
"""

from __future__ import annotations

import atexit
import importlib.util
import math
import os
import subprocess
import sys
import threading
import time
import weakref
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fss_sat.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from fss_sat.domain import Task

    State = Mapping[str, Any] | Sequence[bool] | np.ndarray

MISSING = "planning needs unified-planning and up-pyperplan: pip install 'fss_sat[planning]'"
STATUSES = ("found", "no_plan", "timeout", "error")
SEARCHES = ("gbf", "wastar", "astar", "ehs", "bfs", "ids")
HEURISTICS = ("hff", "hadd", "hmax", "hsa", "lmcut", "landmark", "blind")
STARTUP_TIMEOUT = 120.0  # seconds for a fresh worker to import unified-planning


@dataclass(frozen=True, slots=True)
class PlanOutcome:
    """One planner call: `status` in STATUSES, the plan as `name(a,b)` steps when found."""

    status: str
    plan: tuple[str, ...] | None
    seconds: float
    message: str = ""

    @property
    def found(self) -> bool:
        return self.status == "found"


def _check_timeout(timeout: object) -> float:
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not math.isfinite(timeout) or timeout <= 0:
        raise InputError(f"timeout must be a positive number of seconds, got {timeout!r}")
    return float(timeout)


class _Worker:
    """One planner process; talks `multiprocessing.connection` over its stdin and stdout."""

    def __init__(self) -> None:
        from multiprocessing.connection import Connection

        paths = [os.path.abspath(p or os.curdir) for p in sys.path]  # import what the caller imports
        code = f"import sys; sys.path[:] = {paths!r}; from fss_sat.planning import _serve; _serve()"
        env = {**os.environ, "PYTHONHASHSEED": "0"}  # pyperplan iterates over sets: same input, same plan
        self.proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
        pipes = (self.proc.stdin, self.proc.stdout)
        self.out = Connection(os.dup(pipes[0].fileno()), readable=False)  # type: ignore[union-attr]
        self.inp = Connection(os.dup(pipes[1].fileno()), writable=False)  # type: ignore[union-attr]
        for pipe in pipes:
            pipe.close()  # type: ignore[union-attr]
        self.ready = False
        self._finalizer = weakref.finalize(self, _stop, self.proc, self.out, self.inp)

    def wait_ready(self) -> str:
        """'' once the worker has imported unified-planning, else why not."""
        if not self.ready:
            if not self.inp.poll(STARTUP_TIMEOUT):
                return f"planner worker did not start within {STARTUP_TIMEOUT:g} s"
            try:
                kind, text = self.inp.recv()
            except (EOFError, OSError):
                return f"planner worker exited while starting (code {self.proc.wait()})"
            if kind != "ready":
                return text
            self.ready = True
        return ""

    def close(self, graceful: bool = True) -> None:
        if graceful:
            try:
                self.out.send(None)
                self.proc.wait(timeout=2.0)
            except (OSError, ValueError, subprocess.TimeoutExpired):
                pass
        self._finalizer()


def _stop(proc: subprocess.Popen, *conns: Any) -> None:
    """Kill and reap the worker (runs at close, garbage collection or interpreter exit)."""
    if proc.poll() is None:
        proc.kill()
    proc.wait()
    for c in conns:
        c.close()


class Planner:
    """Pyperplan via unified-planning in a worker process, with a per-call timeout.

    `search` is one of SEARCHES and `heuristic` one of HEURISTICS (pyperplan's names; gbf with
    hff is fast and robust on the shipped domains). The last `cache` found / no-plan outcomes
    are kept by input text, so a repeated state is answered at once. Thread-safe; calls run
    one at a time.
    """

    def __init__(self, *, timeout: float = 30.0, search: str = "gbf", heuristic: str = "hff", cache: int = 256) -> None:
        self.timeout = _check_timeout(timeout)
        if search not in SEARCHES:
            raise InputError(f"unknown search '{search}': expected one of {', '.join(SEARCHES)}")
        if heuristic not in HEURISTICS:
            raise InputError(f"unknown heuristic '{heuristic}': expected one of {', '.join(HEURISTICS)}")
        if isinstance(cache, bool) or not isinstance(cache, int) or cache < 0:
            raise InputError(f"cache must be a non-negative integer, got {cache!r}")
        if any(importlib.util.find_spec(m) is None for m in ("unified_planning", "up_pyperplan")):
            raise InputError(MISSING)
        self.search, self.heuristic, self.cache_size = search, heuristic, cache
        self._cache: OrderedDict[tuple[str, str], PlanOutcome] = OrderedDict()
        self._worker: _Worker | None = None
        self._lock = threading.Lock()

    def plan_text(self, domain_text: str, problem_text: str, *, timeout: float | None = None) -> PlanOutcome:
        """Plan for PDDL domain and problem texts; `timeout` overrides the planner's for this call."""
        if not isinstance(domain_text, str) or not isinstance(problem_text, str):
            raise InputError("plan_text needs the PDDL domain and problem as strings")
        limit = self.timeout if timeout is None else _check_timeout(timeout)
        key = (domain_text, problem_text)
        with self._lock:
            if key in self._cache:
                self._cache.move_to_end(key)
                return self._cache[key]
            outcome = self._request(domain_text, problem_text, limit)
            if self.cache_size and outcome.status in ("found", "no_plan"):
                self._cache[key] = outcome
                while len(self._cache) > self.cache_size:
                    self._cache.popitem(last=False)
            return outcome

    def plan_state(self, task: Task, state: State, *, timeout: float | None = None) -> PlanOutcome:
        """Plan from `state` (a full dict over the features or a bool row) to the task's goal."""
        if not task.domain_text:
            raise InputError(f"{task.name}: the task keeps no PDDL domain text to plan with")
        return self.plan_text(task.domain_text, task.with_init(state), timeout=timeout)

    def _request(self, domain_text: str, problem_text: str, limit: float) -> PlanOutcome:
        if self._worker is not None and self._worker.proc.poll() is not None:
            self._discard()  # died between calls (killed from outside): start afresh
        if self._worker is None:
            self._worker = _Worker()
        worker = self._worker
        try:
            why = worker.wait_ready()
            if why:
                self._discard()
                if why == MISSING:
                    raise InputError(MISSING)
                return PlanOutcome("error", None, 0.0, why)
            start = time.perf_counter()
            try:
                worker.out.send((domain_text, problem_text, self.search, self.heuristic))
                answered = worker.inp.poll(limit)
            except OSError:
                answered = True  # the worker is gone: recv says so below
            if not answered:
                self._discard()
                return PlanOutcome("timeout", None, time.perf_counter() - start, f"no plan within {limit:g} s")
            try:
                status, steps, message = worker.inp.recv()
            except (EOFError, OSError):
                self._discard()
                return PlanOutcome("error", None, time.perf_counter() - start, "planner worker exited unexpectedly")
            seconds = time.perf_counter() - start
            return PlanOutcome(status, None if steps is None else tuple(steps), seconds, message)
        except BaseException:  # interrupted mid-request: the worker's state is unknown
            self._discard()
            raise

    def _discard(self) -> None:
        if self._worker is not None:
            self._worker.close(graceful=False)
            self._worker = None

    def close(self) -> None:
        """Stop the worker process (a later call starts a new one)."""
        with self._lock:
            if self._worker is not None:
                self._worker.close()
                self._worker = None

    def __enter__(self) -> Planner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


_SHARED: Planner | None = None
_SHARED_LOCK = threading.Lock()


def shared_planner() -> Planner:
    """The module's planner (gbf + hff), created on first use and closed at exit."""
    global _SHARED
    with _SHARED_LOCK:
        if _SHARED is None:
            _SHARED = Planner()
            atexit.register(_SHARED.close)
        return _SHARED


def plan(task: Task, state: State, *, timeout: float = 30.0) -> list[str] | None:
    """A plan from `state` to the task's goal with the shared planner; None if none was found."""
    outcome = shared_planner().plan_state(task, state, timeout=timeout)
    return list(outcome.plan) if outcome.found and outcome.plan is not None else None


def execute(task: Task, true_state: State, plan: Sequence[str] | None) -> bool:
    """Whether `plan` reaches the goal when run from `true_state` with the task's ground actions.

    Each step runs the copy of its ground action whose precondition holds (`Task.applicable_copy`)
    with `Task.apply` (conditional effects fire on the state before the step). A step that is
    no ground action of the task, or none of whose copies is applicable, gives False, and so
    does `plan=None`. A malformed state or a step that is not a string raises `InputError`.
    """
    bits = task.state_bits(true_state).copy()
    if plan is None:
        return False
    if isinstance(plan, str) or not isinstance(plan, Sequence):
        raise InputError(f"plan must be a sequence of steps like 'pick-up(a,b)', got {type(plan).__name__}")
    steps = []
    for i, step in enumerate(plan):
        if not isinstance(step, str):
            raise InputError(f"plan step {i}: expected a string like 'pick-up(a,b)', got {type(step).__name__}")
        steps.append(step.replace(" ", "").lower())
    for key in steps:
        try:
            action = task.applicable_copy(bits, key)  # the copy whose precondition holds, if any
        except InputError:  # no ground action of the task
            return False
        if action is None:
            return False
        bits = task.apply(bits, action)  # conditional effects read the state before the step
    return task.goal_satisfied(bits)


def plan_success(
    task: Task, estimated_state: State, true_state: State, planner: Planner | None = None, *, timeout: float | None = None
) -> tuple[PlanOutcome, bool]:
    """Plan from the estimated state, run the plan from the true one: (outcome, goal reached)."""
    truth = task.state_bits(true_state)  # refuse a malformed truth before planning
    outcome = (planner or shared_planner()).plan_state(task, estimated_state, timeout=timeout)
    return outcome, outcome.found and execute(task, truth, outcome.plan)


# ---- the worker process ------------------------------------------------------------------


def _serve() -> None:
    """Worker main loop: (domain, problem, search, heuristic) in, (status, steps, message) out."""
    import signal
    from multiprocessing.connection import Connection

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the caller handles Ctrl-C and kills us
    inp, out = Connection(os.dup(0), writable=False), Connection(os.dup(1), readable=False)
    devnull = os.open(os.devnull, os.O_RDWR)
    os.dup2(devnull, 0)
    os.dup2(devnull, 1)  # stray prints must not corrupt the channel
    try:
        import warnings

        warnings.simplefilter("ignore")
        import up_pyperplan  # noqa: F401
        from unified_planning.io import PDDLReader
        from unified_planning.shortcuts import get_environment
    except ImportError:
        out.send(("missing", MISSING))
        return
    get_environment().credits_stream = None
    reader = PDDLReader()
    out.send(("ready", ""))
    while True:
        try:
            request = inp.recv()
        except (EOFError, OSError):
            return
        if request is None:
            return
        try:
            reply = _solve(reader, *request)
        except Exception as e:  # noqa: BLE001 - every failure becomes an "error" outcome
            reply = ("error", None, f"{type(e).__name__}: {str(e).strip().splitlines()[0] if str(e).strip() else ''}")
        out.send(reply)


def _solve(reader: Any, domain_text: str, problem_text: str, search: str, heuristic: str) -> tuple:
    from unified_planning.engines import PlanGenerationResultStatus as S
    from unified_planning.shortcuts import Compiler, CompilationKind, OneshotPlanner

    problem = reader.parse_problem_string(domain_text, problem_text)
    _remove_equality(problem)
    back = None
    if problem.kind.has_negative_conditions():
        with Compiler(name="up_negative_conditions_remover") as c:
            res = c.compile(problem, CompilationKind.NEGATIVE_CONDITIONS_REMOVING)
        problem, back = res.problem, res.map_back_action_instance
    with OneshotPlanner(name="pyperplan", params={"search": search, "heuristic": heuristic}) as engine:
        result = engine.solve(problem)
    if result.status in (S.SOLVED_SATISFICING, S.SOLVED_OPTIMALLY):
        steps = []
        for a in result.plan.actions:
            a = back(a) if back else a
            steps.append(f"{a.action.name}({','.join(p.object().name for p in a.actual_parameters)})".lower())
        return "found", steps, ""
    if result.status in (S.UNSOLVABLE_PROVEN, S.UNSOLVABLE_INCOMPLETELY):  # up-pyperplan always says the latter
        why = "enforced hill-climbing gave up (incomplete)" if search == "ehs" else "search space exhausted"
        return "no_plan", None, f"no plan: {why}"
    return "error", None, f"pyperplan ({search}, {heuristic}): {result.status.name.lower()}"


def _remove_equality(problem: Any) -> None:
    """Replace `=` between objects in preconditions and goals by static same/distinct atoms."""
    if not problem.kind.has_equalities():
        return
    from unified_planning.model import Fluent

    em = problem.environment.expression_manager
    made: dict[tuple[bool, Any, Any], Any] = {}

    def static(same: bool, a: Any, b: Any) -> Any:
        key = (same, a.type, b.type)
        if key not in made:
            base = f"fss-{'same' if same else 'distinct'}-{a.type.name}-{b.type.name}"
            name, n = base, 1
            while problem.has_name(name):
                name, n = f"{base}-{n}", n + 1
            f = made[key] = Fluent(name, x=a.type, y=b.type, environment=problem.environment)
            problem.add_fluent(f, default_initial_value=False)
            for o1 in problem.objects(a.type):
                for o2 in problem.objects(b.type):
                    if (o1 == o2) == same:
                        problem.set_initial_value(f(o1, o2), True)
        return made[key](a, b)

    def rewrite(node: Any) -> Any:
        if node.is_not() and node.arg(0).is_equals() and node.arg(0).arg(0).type.is_user_type():
            return static(False, *node.arg(0).args)
        if node.is_equals() and node.arg(0).type.is_user_type():
            return static(True, *node.args)
        if node.is_and():
            return em.And(*map(rewrite, node.args))
        if node.is_or():
            return em.Or(*map(rewrite, node.args))
        if node.is_not():
            return em.Not(rewrite(node.arg(0)))
        return node

    for action in problem.actions:
        pre = list(action.preconditions)
        action.clear_preconditions()
        for p in pre:
            action.add_precondition(rewrite(p))
    goals = list(problem.goals)
    problem.clear_goals()
    for g in goals:
        problem.add_goal(rewrite(g))
