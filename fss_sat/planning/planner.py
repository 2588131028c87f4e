"""`Planner`: plans from a state to the task's goal on fss_sat's ground task, every plan checked.

The state and the task become a `GroundProblem` (what `load_task` read, normalised and
grounded; never the PDDL text), which a worker process hands to the engine for its kind
(`engines`). The steps that come back are run with the task's own ground actions
(`check_plan`) before the outcome says `found`: a plan that fails the check is reported as
an `error` naming the step, never returned as found.
"""

from __future__ import annotations

import atexit
import importlib.util
import math
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fss_sat.errors import InputError
from fss_sat.planning.execute import check_plan
from fss_sat.planning.ground_problem import GroundProblem, Settled, ground_problem
from fss_sat.planning.worker import MISSING, Worker

if TYPE_CHECKING:  # pragma: no cover
    from fss_sat.domain import Task

STATUSES = ("found", "unsolvable", "timeout", "unsupported", "error")
ENGINES = ("auto", "fast-downward", "pyperplan")


@dataclass(frozen=True, slots=True)
class PlanOutcome:
    """One planner call.

    `status`: `found` (`plan` executes from the state and reaches the goal), `unsolvable`
    (proved: no plan exists), `timeout`, `unsupported` (the message says which construct or
    engine is missing) or `error`; `message` is never empty unless found. `plan` holds
    `name(a,b)` steps when found, `cost` their total cost (`GroundAction.cost`: the plan's
    length without action costs), `engine` the engine that answered ("" when the ground task
    itself did) and `seconds` the wall time of the call.
    """

    status: str
    plan: tuple[str, ...] | None
    seconds: float
    message: str = ""
    cost: int | None = None
    engine: str = ""

    @property
    def found(self) -> bool:
        """True when `status` is "found" (then `plan` is a checked plan, possibly empty)."""
        return self.status == "found"


def _check_timeout(timeout: object) -> float:
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not math.isfinite(timeout) or timeout <= 0:
        raise InputError(f"timeout must be a positive number of seconds, got {timeout!r}")
    return float(timeout)


class Planner:
    """Plans on the ground task in a worker process, with a per-call timeout.

    `timeout`: seconds per call (a positive number; `plan_state` may override it).
    `engine`: "auto" (Fast Downward through up-fast-downward where installed, else pyperplan),
    "fast-downward" or "pyperplan". `optimal=True` asks for a plan of least total cost (of
    least length without action costs). `cache`: how many outcomes to keep (0: none; see
    `plan_state`). Bad settings, or unified-planning / every engine missing for "auto", raise
    `InputError` here, before any worker starts.

    The worker process starts on the first call that needs an engine and is reused by later
    calls; one that timed out, or died, is killed with its children and a new one starts on
    the next call. Thread-safe: calls run one at a time. Use as a context manager, or call
    `close()`, to stop the worker; the planner stays usable after `close()`.
    """

    def __init__(self, *, timeout: float = 30.0, engine: str = "auto", optimal: bool = False, cache: int = 256) -> None:
        self.timeout = _check_timeout(timeout)
        if engine not in ENGINES:
            raise InputError(f"unknown engine '{engine}': expected one of {', '.join(ENGINES)}")
        if not isinstance(optimal, bool):
            raise InputError(f"optimal must be True or False, got {optimal!r}")
        if isinstance(cache, bool) or not isinstance(cache, int) or cache < 0:
            raise InputError(f"cache must be a non-negative integer, got {cache!r}")
        if importlib.util.find_spec("unified_planning") is None:
            raise InputError(MISSING)
        if engine == "auto" and not any(importlib.util.find_spec(m) for m in ("up_fast_downward", "up_pyperplan")):
            raise InputError(MISSING)
        self.engine, self.optimal, self.cache_size = engine, optimal, cache
        self._cache: OrderedDict[tuple[GroundProblem, bool], PlanOutcome] = OrderedDict()
        self._worker: Worker | None = None
        self._lock = threading.Lock()

    def plan_state(self, task: Task, state: Any, *, timeout: float | None = None, optimal: bool | None = None) -> PlanOutcome:
        """Plan from `state` (a full dict over the features or a bool row) to the task's goal.

        `timeout` and `optimal` override the planner's for this call. Bad input (a malformed
        state, a task without a goal) raises `InputError`; everything else is a `PlanOutcome`.

        Answered without the worker: a goal with an unsupported construct (`unsupported`), a
        goal that no state can satisfy or that the delete relaxation never reaches
        (`unsolvable`), and a goal that already holds (`found`, the empty plan). Otherwise the
        engine plans and every plan it returns is run with the task's own actions first: a
        plan that fails is an `error` naming the step, never `found`.

        Cache: the last `cache` outcomes whose status is `found` or `unsolvable` are kept,
        keyed by the ground problem (the state's true features, the ground actions that can
        fire from it, the goal, the costs) and by `optimal`. A repeated key is answered from the
        cache at once, whatever `timeout` is, and moves to the front; the oldest is dropped
        past `cache`. `timeout`, `unsupported` and `error` outcomes are never cached, so a
        retry with a longer `timeout` plans again. A cached outcome is returned as it was
        first made, `seconds` included.
        """
        start = time.perf_counter()
        limit = self.timeout if timeout is None else _check_timeout(timeout)
        opt = self.optimal if optimal is None else optimal
        if not isinstance(opt, bool):
            raise InputError(f"optimal must be True or False, got {opt!r}")
        bits = task.state_bits(state)
        if task.goal is None:
            raise InputError(f"{task.problem_path}: the task has no goal")
        if task.goal.unsupported:
            return PlanOutcome("unsupported", None, time.perf_counter() - start, f"{task.problem_path}: {task.goal.unsupported}")
        gp = ground_problem(task, bits)
        if isinstance(gp, Settled):
            plan = () if gp.status == "found" else None
            return PlanOutcome(gp.status, plan, time.perf_counter() - start, gp.message, 0 if plan == () else None)
        key = (gp, opt)
        with self._lock:
            if key in self._cache:
                self._cache.move_to_end(key)
                return self._cache[key]
            status, steps, message, engine = self._request(gp, opt, limit)
            outcome = self._checked(task, bits, gp, status, steps, message, engine, time.perf_counter() - start)
            if self.cache_size and outcome.status in ("found", "unsolvable"):
                self._cache[key] = outcome
                while len(self._cache) > self.cache_size:
                    self._cache.popitem(last=False)
            return outcome

    @staticmethod
    def _checked(task: Task, bits: Any, gp: GroundProblem, status: str, steps: Any, message: str, engine: str,
                 seconds: float) -> PlanOutcome:
        """The engine's reply as an outcome; a found plan only if it executes on the task."""
        if status != "found":
            return PlanOutcome(status, None, seconds, message or f"{engine}: {status}", None, engine)
        plan = tuple(str(task.actions[gp.actions[k].index]) for k in steps)
        verdict = check_plan(task, bits, plan)
        if not verdict.ok:
            where = "at the end" if verdict.step is None else f"at step {verdict.step + 1} ('{plan[verdict.step]}')"
            return PlanOutcome("error", None, seconds, f"{engine} returned a plan that fails {where}: {verdict.reason}",
                               None, engine)
        return PlanOutcome("found", plan, seconds, "", verdict.cost, engine)

    def _request(self, gp: GroundProblem, optimal: bool, limit: float) -> tuple[str, Any, str, str]:
        """One round trip to the worker: `(status, steps, message, engine)`. Starts the worker if
        there is none (or it died); discards it on a timeout, a crash or an interruption."""
        if self._worker is not None and self._worker.proc.poll() is not None:
            self._discard()  # died between calls (killed from outside): start afresh
        if self._worker is None:
            self._worker = Worker()
        worker = self._worker
        try:
            why = worker.wait_ready()
            if why:
                self._discard()
                if why == MISSING:
                    raise InputError(MISSING)
                return "error", None, why, self.engine
            try:
                worker.out.send((gp, optimal, self.engine, limit))
                answered = worker.inp.poll(limit + 1.0)  # the engine's own timeout first, then ours
            except OSError:
                answered = True  # the worker is gone: recv says so below
            if not answered:
                self._discard()
                return "timeout", None, f"no plan within {limit:g} s", self.engine
            try:
                return worker.inp.recv()
            except (EOFError, OSError):
                self._discard()
                return "error", None, "planner worker exited unexpectedly", self.engine
        except BaseException:  # interrupted mid-request: the worker's state is unknown
            self._discard()
            raise

    def _discard(self) -> None:
        """Kill the worker and everything it started, without waiting for it to finish."""
        if self._worker is not None:
            self._worker.close(graceful=False)
            self._worker = None

    def close(self) -> None:
        """Stop the worker process: ask it to exit, wait up to 2 s, then kill it with everything
        it started. Idempotent; the cache is kept, and a later `plan_state` starts a new worker
        when it needs one."""
        with self._lock:
            if self._worker is not None:
                self._worker.close()
                self._worker = None

    def __enter__(self) -> Planner:
        """`with Planner(...) as planner:` gives the planner itself; no worker starts yet."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Leaving the block calls `close()`, also on an exception (which is not suppressed)."""
        self.close()


_SHARED: Planner | None = None
_SHARED_LOCK = threading.Lock()


def shared_planner() -> Planner:
    """The module's planner (engine "auto", satisficing), created on first use and closed at exit."""
    global _SHARED
    with _SHARED_LOCK:
        if _SHARED is None:
            _SHARED = Planner()
            atexit.register(_SHARED.close)
        return _SHARED


def plan(task: Task, state: Any, *, timeout: float = 30.0, optimal: bool = False) -> PlanOutcome:
    """Plan from `state` to the task's goal with the shared planner (`Planner.plan_state`)."""
    return shared_planner().plan_state(task, state, timeout=timeout, optimal=optimal)
