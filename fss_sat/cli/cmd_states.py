"""`fss-sat states DOMAIN PROBLEM [--count] [--max-states N] [-o STATES.csv]`."""

from __future__ import annotations

import sys

from fss_sat.cli.common import add_task_args, check_output_path, progress_bar, task_from

#: rows unpacked and written at a time, so `-o` never holds the whole bit matrix
CHUNK = 65_536


def register(sub) -> None:
    p = sub.add_parser("states", help="enumerate the reachable states by BFS")
    add_task_args(p)
    p.add_argument("--count", action="store_true", help="print only the number of reachable states")
    p.add_argument(  # default resolved in `run`, so `--help` loads no numpy
        "--max-states", type=int, default=None, help="BFS cap (default: StateSpaceConfig.max_states, 2000000)"
    )
    p.add_argument("-o", "--output", metavar="STATES.csv", help="write the states as a States CSV")
    p.set_defaults(func=run)


def run(args) -> int:
    from fss_sat.errors import InputError
    from fss_sat.io import states_csv_chunks, write_text
    from fss_sat.statespace import StateSpace, StateSpaceConfig, unpack_rows

    check_output_path(args.output, "states output")
    cap = args.max_states if args.max_states is not None else StateSpaceConfig().max_states
    task = task_from(args)
    try:
        with progress_bar("BFS", enabled=sys.stderr.isatty()) as bar:
            space = StateSpace.build(task, max_states=cap, progress=bar)
        if args.count:
            sys.stdout.write(f"{len(space)}\n")
        if args.output or not args.count:
            F = task.n_features
            chunks = (unpack_rows(space.words[lo : lo + CHUNK], F) for lo in range(0, len(space), CHUNK))
            write_text(args.output or "-", states_csv_chunks(task, chunks))
    except MemoryError:
        raise InputError(f"{task.name}: out of memory for the reachable states; lower --max-states or use --count") from None
    return 0
