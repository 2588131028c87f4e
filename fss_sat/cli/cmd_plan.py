"""`fss-sat plan DOMAIN PROBLEM [--state "ATOM ..." | --state-file S.csv [--row N]] [--optimal] [--json]`.

Plans from the state (default: the problem's `:init`) on the ground task and checks the plan
with the task's own actions. Exit status 0 when a plan is found, 1 when none is returned
(`unsolvable`, `timeout`, `unsupported` or `error`; the status and its reason are printed),
2 for bad input.
"""

from __future__ import annotations

from fss_sat.cli.common import add_state_args, add_task_args, print_json, state_from, task_from
from fss_sat.errors import InputError


def register(sub) -> None:
    p = sub.add_parser("plan", help="a checked plan from a state (default :init) to the goal")
    add_task_args(p)
    add_state_args(p, default=" (default: the problem's :init)")
    p.add_argument("--optimal", action="store_true", help="a plan of least total cost (least length without costs)")
    p.add_argument("--engine", choices=("auto", "fast-downward", "pyperplan"), default="auto",
                   help="planner engine (default: auto, Fast Downward where installed, else pyperplan)")
    p.add_argument("--timeout", type=float, default=60.0, help="seconds for the planner (default %(default)s)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    import math

    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise InputError(f"--timeout must be a positive number of seconds, got {args.timeout}")
    from fss_sat.planning import Planner

    task = task_from(args)
    state = state_from(args, task) if (args.state is not None or args.state_file is not None) else task.init_bits()
    if isinstance(state, list):
        state = task.bits_from_atoms(state)
    with Planner(timeout=args.timeout, engine=args.engine, optimal=args.optimal, cache=0) as planner:
        out = planner.plan_state(task, state)
    if args.json:
        print_json({"task": task.name, "status": out.status, "plan": list(out.plan) if out.plan is not None else None,
                    "cost": out.cost, "engine": out.engine, "seconds": round(out.seconds, 3), "message": out.message})
    elif out.found:
        how = out.engine or "the ground task"
        print(f"{task.name}: plan found, {len(out.plan)} steps, cost {out.cost} ({how}, {out.seconds:.2f} s); checked")
        for step in out.plan:
            print(step)
    else:
        print(f"{task.name}: {out.status}: {out.message}")
    return 0 if out.found else 1
