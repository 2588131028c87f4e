"""`fss-sat states DOMAIN PROBLEM [--count] [--max-states N] [-o STATES.csv]`."""

from __future__ import annotations

import sys

from fss_sat.cli.common import add_task_args, progress_bar, task_from
from fss_sat.io import write_states
from fss_sat.statespace import StateSpace, StateSpaceConfig


def register(sub) -> None:
    p = sub.add_parser("states", help="enumerate the reachable states by BFS")
    add_task_args(p)
    p.add_argument("--count", action="store_true", help="print only the number of reachable states")
    p.add_argument("--max-states", type=int, default=StateSpaceConfig().max_states, help="BFS cap (default %(default)s)")
    p.add_argument("-o", "--output", metavar="STATES.csv", help="write the states as a States CSV")
    p.set_defaults(func=run)


def run(args) -> int:
    task = task_from(args)
    with progress_bar("BFS", enabled=sys.stderr.isatty()) as bar:
        space = StateSpace.build(task, max_states=args.max_states, progress=bar.update)
    if args.count:
        sys.stdout.write(f"{len(space)}\n")
    if args.output:
        write_states(task, space.bit_matrix(), args.output)
    elif not args.count:
        sys.stdout.write(write_states(task, space.bit_matrix()))
    return 0
