"""`fss-sat check DOMAIN PROBLEM [--states OBSERVED.csv] [--json] [--max-states N]`."""

from __future__ import annotations

from typing import TYPE_CHECKING

from fss_sat.cli.common import add_task_args, console, print_json, progress_stages, show_progress, task_from
from fss_sat.errors import InputError

if TYPE_CHECKING:  # pragma: no cover - the solver stack loads in `run`, not at `--help`
    from fss_sat.debug import CheckReport

SHOW_GROUPS = 30  # groups of observed rows listed in the human table (JSON lists every row)


def register(sub) -> None:
    p = sub.add_parser("check", help="lint the constraints: soundness, completeness, dead and constant atoms")
    add_task_args(p)
    p.add_argument("--states", metavar="OBSERVED.csv", help="observed ground-truth states (States CSV) to check")
    p.add_argument("--rules", default=None, help="constraint rules, a comma list of static,invariants,h2,cooc,cycles (default: all but the optional h2)")
    p.add_argument("--max-states", type=int, default=200_000, help="BFS cap (default %(default)s)")
    p.add_argument(
        "--model-cap",
        type=int,
        default=100_000,
        help="models are counted exactly on the compiled decision diagram; only when it passes its node "
        "budget are they enumerated, stopping past this many (default %(default)s)",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.max_states < 1:
        raise InputError(f"--max-states must be positive, got {args.max_states}")
    if args.model_cap < 1:
        raise InputError(f"--model-cap must be positive, got {args.model_cap}")
    from fss_sat.debug import check
    from fss_sat.io import read_states

    task = task_from(args)
    observed = read_states(task, args.states) if args.states else None
    with progress_stages(enabled=show_progress()) as progress:  # bars on a terminal's stderr only
        rep = check(
            task, observed=observed, rules=args.rules, max_states=args.max_states, model_cap=args.model_cap,
            progress=progress,
        )
    if args.json:
        print_json(rep.to_json())
    else:
        render(rep)
    return 0


def _yes_no(v: bool | None) -> str:
    return "unknown" if v is None else ("yes" if v else "NO")


def render(rep: CheckReport) -> None:
    """Rich tables for humans: summary, clauses per rule, observed rows that disagree."""
    from rich.table import Table

    out = console()
    t = Table(title=f"{rep.task}: constraint check", show_header=False)
    t.add_column("")
    t.add_column("")
    reach = "more than --max-states (no BFS)" if rep.n_reachable is None else str(rep.n_reachable)
    models = f"{rep.n_models}+ (stopped at --model-cap)" if rep.model_count_capped else f"{rep.n_models} (exact)"
    if rep.n_features == 0:
        t.add_row("fluent features", "0 (every state is :init)")
    t.add_row("reachable states", reach)
    t.add_row("constraints", str(rep.n_constraints))
    t.add_row("models (projected on features)", models)
    sound = _yes_no(rep.sound)
    if rep.n_unsound_reachable:
        sound += f": {rep.n_unsound_reachable} reachable state(s) violate the constraints"
    if rep.observed_violations:
        sound += f": {len(rep.observed_violations)} of {rep.n_observed} observed row(s) disagree with the model"
    elif rep.n_observed:
        sound += f" ({rep.n_observed} observed row(s) agree)"
    t.add_row("sound", sound)
    t.add_row("complete", _yes_no(rep.complete))
    if rep.spurious_example is not None:
        t.add_row("spurious model", " ".join(rep.spurious_example.atoms) or "(no true atom)")
        t.add_row("  no reachable state has", " ".join(rep.spurious_example.core))
    src = "BFS" if rep.atoms_from == "bfs" else "forced by the constraints"
    t.add_row(f"dead atoms ({src})", f"{len(rep.dead_atoms)}: {' '.join(rep.dead_atoms)}" if rep.dead_atoms else "0")
    t.add_row(
        f"constant atoms ({src})",
        f"{len(rep.constant_atoms)}: {' '.join(rep.constant_atoms)}" if rep.constant_atoms else "0",
    )
    if rep.unsound_example is not None:
        t.add_row(f"unsound: reachable state {rep.unsound_example.row}", "; ".join(rep.unsound_example.violated))
    out.print(t)
    r = Table(title="clauses per rule")
    r.add_column("rule")
    r.add_column("clauses", justify="right")
    for rule, n in rep.rules:
        r.add_row(rule, str(n))
    if not rep.rules:
        r.add_row("(none)", "0")
    out.print(r)
    if rep.observed_violations:
        groups: dict[tuple[str, ...], list[int]] = {}
        for ov in rep.observed_violations:  # rows with the same reasons share a line
            groups.setdefault(ov.violated, []).append(ov.row)
        n = len(rep.observed_violations)
        v = Table(title=f"observed rows that disagree with the model ({n} of {rep.n_observed})")
        v.add_column("rows")
        v.add_column("violated")
        for k, (why, rows) in enumerate(groups.items()):
            if k == SHOW_GROUPS:
                v.caption = f"... and {len(groups) - SHOW_GROUPS} more groups (see --json)"
                break
            v.add_row(_ranges(rows), "\n".join(why))
        out.print(v)


def _ranges(rows: list[int]) -> str:
    """`[1, 2, 3, 7]` as `1-3, 7`."""
    parts: list[str] = []
    start = prev = rows[0]
    for r in [*rows[1:], None]:
        if r is not None and r == prev + 1:
            prev = r
            continue
        parts.append(str(start) if start == prev else f"{start}-{prev}")
        if r is not None:
            start = prev = r
    return ", ".join(parts)
