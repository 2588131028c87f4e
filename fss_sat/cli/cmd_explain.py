"""`fss-sat explain DOMAIN PROBLEM --state "atom atom ..." | --state-file S.csv [--row N] [--json]`."""

from __future__ import annotations

from typing import TYPE_CHECKING

from fss_sat.cli.common import add_state_args, add_task_args, console, print_json, state_from, task_from
from fss_sat.errors import InputError

if TYPE_CHECKING:  # pragma: no cover - the solver stack loads in `run`, not at `--help`
    from fss_sat.debug import Explanation


def register(sub) -> None:
    p = sub.add_parser("explain", help="why a state is invalid: violated constraints, minimum flips, core")
    add_task_args(p)
    add_state_args(p)
    p.add_argument("--rules", default=None, help="constraint rules (default: all sound ones)")
    p.add_argument(
        "--max-states", type=int, default=200_000, help="BFS cap for the reachability check (default %(default)s)"
    )
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    if (args.state is None) == (args.state_file is None):
        raise InputError("give exactly one of --state or --state-file")
    if args.max_states < 1:
        raise InputError(f"--max-states must be positive, got {args.max_states}")
    from fss_sat.debug import explain

    task = task_from(args)
    state = state_from(args, task)
    ex = explain(task, state, rules=args.rules, max_states=args.max_states)
    if args.json:
        print_json(ex.to_json())
    else:
        render(ex)
    return 0


def render(ex: Explanation) -> None:
    """Rich tables for humans: verdict, violated constraints, minimum flips, core."""
    from rich.table import Table

    out = console()
    ok = ex.valid if ex.features_valid is None else ex.features_valid
    if ex.check == "bfs":
        how = "reachable from :init (BFS)" if ok else "not reachable from :init (BFS)"
    else:
        how = ("satisfies" if ok else "violates") + " the constraints (no BFS: more than --max-states states)"
    if ex.wrong_atoms:
        how = f"features: {how}"
    head = Table(title=f"{ex.task}: state is {'VALID' if ex.valid else 'INVALID'}", show_header=False)
    head.add_column("")
    head.add_column("")
    head.add_row("true atoms", " ".join(ex.state) or "(none)")
    head.add_row("check", how)
    for why in ex.wrong_atoms:
        head.add_row("wrong atom", why)
    broken = "all satisfied" if ex.satisfies_constraints else f"{len(ex.violated)} violated"
    head.add_row("constraints", f"{ex.n_constraints}, {broken}")
    out.print(head)
    if ex.violated:
        t = Table(title="violated constraints")
        t.add_column("rule")
        t.add_column("source")
        t.add_column("atoms")
        for v in ex.violated:
            t.add_row(v.rule, v.source, " ".join(v.atoms))
        out.print(t)
    if ex.min_flips:
        before = set(ex.state)
        t = Table(title=f"minimum flips ({len(ex.min_flips)}) to satisfy the constraints")
        t.add_column("atom")
        t.add_column("now", justify="center")
        t.add_column("after", justify="center")
        for a in ex.min_flips:
            t.add_row(a, "1" if a in before else "0", "0" if a in before else "1")
        out.print(t)
        if ex.flipped_reachable is True:
            out.print("the repaired state is reachable")
        elif ex.flipped_reachable is False:
            out.print(
                "the repaired state satisfies the constraints but is NOT reachable: the constraints are incomplete here"
            )
    elif not ex.valid:
        out.print("no constraint is violated, yet the state is not reachable: the constraints are incomplete here")
    if ex.nearest_reachable_flips is not None:
        before = set(ex.state)
        t = Table(title=f"minimum flips ({len(ex.nearest_reachable_flips)}) to a reachable state (BFS)")
        t.add_column("atom")
        t.add_column("now", justify="center")
        t.add_column("after", justify="center")
        for a in ex.nearest_reachable_flips:
            t.add_row(a, "1" if a in before else "0", "0" if a in before else "1")
        out.print(t)
    if ex.mus:
        t = Table(title="smallest conflict (MUS of constraints and state literals)")
        t.add_column("kind")
        t.add_column("member")
        for m in ex.mus:
            t.add_row(m.kind, m.describe())
        out.print(t)
