"""`fss_sat.planning` from `:init` on the IPC development set, against Fast Downward run on the
original files: one markdown row per problem.

Run: python benchmarks/bench_plan_ipc.py [--manifest M.tsv] [--only REGEX] [--timeout 60] [--json OUT]

Per problem of the manifest (tests/data/ipc_dev by default), in manifest order:
- fss_sat: `Planner(timeout=T).plan_state(task, task.init_bits())` (satisficing; the plan is run
  with the task's own actions before `found` is reported) and, for each found plan,
  unified-planning's sequential plan validator on the original PDDL;
- the oracle: Fast Downward's driver (the one up-fast-downward ships), lama-first on the
  original domain and problem files, with the same time limit.

Columns: status (with the message when not found), steps, cost, engine, seconds, UP validator
(valid / INVALID / `-` when it cannot read the files), FD on the original (solved, no plan,
timeout, exit N) and its cost. The summary counts the statuses, the problems FD solves that
fss_sat does not plan, and every returned plan the validator rejects (anything but 0 is a bug).
"""

from __future__ import annotations

import argparse
import importlib.resources
import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_ipc import DEFAULT_MANIFEST, log, read_manifest, short  # noqa: E402

from fss_sat.planning.fast_downward import KILLED_BY_LIMIT, OUT_OF_TIME  # noqa: E402


def fd_original(domain: Path, problem: Path, timeout: float) -> tuple[str, int | None]:
    """Fast Downward (lama-first) on the original files: (outcome, plan cost or None)."""
    driver = importlib.resources.files("up_fast_downward").joinpath("downward/fast-downward.py")
    with tempfile.TemporaryDirectory() as tmp:
        plan = Path(tmp) / "plan"
        cmd = [sys.executable, str(driver), "--plan-file", str(plan), "--overall-time-limit", f"{math.ceil(timeout)}s",
               "--alias", "lama-first", str(domain), str(problem)]
        # A session of its own, killed as a whole: killing only the driver leaves its search running.
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=tmp,
                                start_new_session=True)
        try:
            proc.communicate(timeout=timeout + 10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            return "timeout", None
        r = proc
        if r.returncode in OUT_OF_TIME + KILLED_BY_LIMIT:
            return "timeout", None
        if r.returncode in (10, 11, 12):
            return "no plan", None
        if not plan.is_file():
            return f"exit {r.returncode}", None
        m = re.search(r"cost = (\d+)", plan.read_text())
        return "solved", int(m.group(1)) if m else None


def up_validates(task, steps) -> str:
    """unified-planning's verdict on `steps` from `:init` of the original files."""
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.io import PDDLReader
    from unified_planning.plans import ActionInstance, SequentialPlan
    from unified_planning.shortcuts import PlanValidator, get_environment

    get_environment().credits_stream = None
    try:
        problem = PDDLReader().parse_problem(task.domain_path, task.problem_path)
        actions = []
        for step in steps:
            name, _, rest = step.partition("(")
            args = [a for a in rest.rstrip(")").split(",") if a]
            actions.append(ActionInstance(problem.action(name), [problem.object(a) for a in args]))
        with PlanValidator(problem_kind=problem.kind) as v:
            ok = v.validate(problem, SequentialPlan(actions)).status == ValidationResultStatus.VALID
    except Exception:  # noqa: BLE001 - UP cannot read every file fss_sat reads: no verdict
        return "-"
    return "valid" if ok else "INVALID"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manifest", type=Path, default=DEFAULT_MANIFEST)
    ap.add_argument("--only", default="", help="regex on `dir/problem`")
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    from fss_sat import load_task
    from fss_sat.planning import Planner

    rows = []
    print("| problem | status | steps | cost | engine | s | UP validator | FD on original | FD cost |")
    print("|---|---|---:|---:|---|---:|---|---|---:|")
    with Planner(timeout=args.timeout, cache=0) as planner:
        for label, domain, problem in read_manifest(args.manifest):
            if args.only and not re.search(args.only, label):
                continue
            log(f"{label}: planning")
            start = time.perf_counter()
            try:
                task = load_task(domain, problem)
                out = planner.plan_state(task, task.init_bits())
                status, msg = out.status, out.message
            except Exception as e:  # noqa: BLE001 - a row says why, the run goes on
                task, out, status, msg = None, None, "error", f"{type(e).__name__}: {e}"
            seconds = time.perf_counter() - start
            verdict = up_validates(task, out.plan) if out is not None and out.found else ""
            log(f"{label}: Fast Downward on the original files")
            fd, fd_cost = fd_original(domain, problem, args.timeout)
            row = {"problem": label, "status": status, "message": msg, "seconds": round(seconds, 2),
                   "steps": len(out.plan) if out is not None and out.found else None,
                   "cost": out.cost if out is not None else None, "engine": out.engine if out is not None else "",
                   "validator": verdict, "fd": fd, "fd_cost": fd_cost}
            rows.append(row)
            shown = status if status == "found" else f"{status}: {short(msg)}"
            print(f"| {label} | {shown} | {row['steps'] if row['steps'] is not None else '-'} "
                  f"| {row['cost'] if row['cost'] is not None else '-'} | {row['engine'] or '-'} | {seconds:.1f} "
                  f"| {verdict or '-'} | {fd} | {fd_cost if fd_cost is not None else '-'} |", flush=True)
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    missed = [r["problem"] for r in rows if r["fd"] == "solved" and r["status"] != "found"]
    invalid = [r["problem"] for r in rows if r["validator"] == "INVALID"]
    print()
    print(f"- problems: {len(rows)}; " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    print(f"- FD solves from the original files but fss_sat does not plan: {len(missed)} {missed}")
    print(f"- returned plans unified-planning's validator rejects: {len(invalid)} {invalid}")
    print(f"- plans the validator could not judge (it cannot read the files): "
          f"{sum(r['validator'] == '-' for r in rows)}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
