"""The planner process: a fresh interpreter that imports unified-planning once and plans.

Engines have no reliable timeout of their own (pyperplan none at all), so plans are made in a
persistent worker process started by `subprocess` (as multiprocessing's "spawn" does, so the
caller's threads and `__main__` are not copied or re-run), in a session of its own: a request
past its timeout kills the worker and every engine process under it, and the next request
starts a new worker. Requests and replies travel as pickles over the worker's stdin/stdout.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import weakref
from typing import Any

STARTUP_TIMEOUT = 120.0  # seconds for a fresh worker to import unified-planning
MISSING = "planning needs unified-planning and an engine: pip install 'fss_sat[planning]'"


class Worker:
    """One planner process; talks `multiprocessing.connection` over its stdin and stdout."""

    def __init__(self) -> None:
        from multiprocessing.connection import Connection

        paths = [os.path.abspath(p or os.curdir) for p in sys.path]  # import what the caller imports
        code = f"import sys; sys.path[:] = {paths!r}; from fss_sat.planning.worker import serve; serve()"
        env = {**os.environ, "PYTHONHASHSEED": "0"}  # pyperplan iterates over sets: same input, same plan
        self.proc = subprocess.Popen(
            [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, start_new_session=True
        )
        pipes = (self.proc.stdin, self.proc.stdout)
        self.out = Connection(os.dup(pipes[0].fileno()), readable=False)  # type: ignore[union-attr]
        self.inp = Connection(os.dup(pipes[1].fileno()), writable=False)  # type: ignore[union-attr]
        for pipe in pipes:
            pipe.close()  # type: ignore[union-attr]
        self.ready = False
        self._finalizer = weakref.finalize(self, stop, self.proc, self.out, self.inp)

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


def stop(proc: subprocess.Popen, *conns: Any) -> None:
    """Kill the worker's process group (engines it started included) and reap it; runs at
    close, garbage collection or interpreter exit."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            proc.kill()
    proc.wait()
    for c in conns:
        c.close()


def serve() -> None:
    """Worker main loop: (GroundProblem, optimal, engine, timeout) in, `engines.Reply` out."""
    from multiprocessing.connection import Connection

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the caller handles Ctrl-C and kills us
    inp, out = Connection(os.dup(0), writable=False), Connection(os.dup(1), readable=False)
    devnull = os.open(os.devnull, os.O_RDWR)
    os.dup2(devnull, 0)
    os.dup2(devnull, 1)  # stray prints must not corrupt the channel
    try:
        import warnings

        warnings.simplefilter("ignore")
        import unified_planning  # noqa: F401
        from unified_planning.shortcuts import get_environment

        from fss_sat.planning.engines import solve
    except ImportError:
        out.send(("missing", MISSING))
        return
    get_environment().credits_stream = None
    out.send(("ready", ""))
    while True:
        try:
            request = inp.recv()
        except (EOFError, OSError):
            return
        if request is None:
            return
        gp, optimal, engine, timeout = request
        try:
            reply = solve(gp, optimal=optimal, engine=engine, timeout=timeout)
        except Exception as e:  # noqa: BLE001 - every failure becomes an "error" reply with its message
            text = str(e).strip().splitlines()[0] if str(e).strip() else "(no message)"
            reply = ("error", None, f"{engine}: {type(e).__name__}: {text}", engine)
        out.send(reply)
