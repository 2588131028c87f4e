"""`fss-sat compile DOMAIN PROBLEM [--rules ...] [--cooc-states S.csv] -o OUT.wcnf`, or `--all`."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from fss_sat.cli.common import (
    add_strict_arg,
    check_output_dir,
    check_output_path,
    print_table,
    progress_stages,
    show_progress,
)
from fss_sat.constraints.base import ConstraintConfig
from fss_sat.errors import InputError


def register(sub) -> None:
    p = sub.add_parser("compile", help="compile a task's hard constraints to DIMACS WCNF")
    p.add_argument("domain", nargs="?", metavar="DOMAIN")
    p.add_argument("problem", nargs="?", metavar="PROBLEM")
    p.add_argument("--rules", default=None, help="comma list of static,invariants,h2,cooc,cycles (default: all but the optional h2)")
    p.add_argument("--cooc-states", metavar="STATES.csv", help="co-occurrence from these observed states")
    p.add_argument("--cycle-encoding", choices=("closure", "explicit"), default="closure")
    p.add_argument("--max-cycle-length", type=int, default=ConstraintConfig().max_cycle_length)
    p.add_argument("-o", "--output", metavar="OUT.wcnf", help="output file (default: stdout)")
    p.add_argument("--all", action="store_true", help="compile every problem under --domains-dir into --out-dir")
    p.add_argument("--domains-dir", default=None, help="folder of <name>/domain.pddl (default: the shipped domains)")
    p.add_argument("--out-dir", default="encodings", help="where --all writes <name>/pNN.wcnf (default: ./encodings)")
    add_strict_arg(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from fss_sat.constraints.derive import parse_rules
    from fss_sat.domain import load_task
    from fss_sat.encode import compile_task
    from fss_sat.io import read_states, write_text
    from fss_sat.shipped import domains_root

    cfg = ConstraintConfig(cycle_encoding=args.cycle_encoding, max_cycle_length=args.max_cycle_length)
    rules = parse_rules(args.rules)
    if args.all:
        if args.domain or args.problem:
            raise InputError("--all takes no DOMAIN PROBLEM")
        domains = Path(args.domains_dir) if args.domains_dir else domains_root()
        check_output_dir(args.out_dir, "encodings")
        return _compile_all(domains, Path(args.out_dir), rules, cfg)
    if not (args.domain and args.problem):
        raise InputError("compile needs DOMAIN PROBLEM (or --all)")
    check_output_path(args.output, "WCNF output")
    with progress_stages(enabled=show_progress()) as progress:  # bars on a terminal's stderr only
        progress("grounding", 0, 1)
        task = load_task(args.domain, args.problem, strict=args.strict)
        progress("grounding", 1, 1)
        cooc = read_states(task, args.cooc_states) if args.cooc_states else None
        t0 = time.perf_counter()
        enc = compile_task(task, rules=rules, cooc_states=cooc, config=cfg, progress=progress)
        elapsed = time.perf_counter() - t0
    text = enc.to_wcnf_text()
    write_text(args.output or "-", text)
    _summary(enc, elapsed, stderr=args.output in (None, "-"))
    return 0


def _summary(enc, elapsed: float, *, stderr: bool) -> None:
    title = f"{enc.task.name}: {enc.n_vars} variables ({enc.n_features} features), {len(enc.clauses)} clauses, {elapsed:.3f} s"
    print_table(title, ("rule", "clauses"), list(enc.rule_sizes().items()), stderr=stderr, right=(1,))


def _compile_all(domains: Path, out: Path, rules, cfg) -> int:
    from fss_sat.domain import load_task
    from fss_sat.encode import compile_task

    if not domains.is_dir():
        raise InputError(f"{domains}: domains directory not found")
    for ddir in sorted(p for p in domains.iterdir() if (p / "domain.pddl").is_file()):
        for prob in sorted(ddir.glob("p*.pddl")):
            task = load_task(ddir / "domain.pddl", prob)
            enc = compile_task(task, rules=rules, config=cfg)
            target = out / ddir.name / f"{prob.stem}.wcnf"
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(enc.to_wcnf_text())
            sys.stdout.write(f"{target}: {enc.n_vars} vars, {len(enc.clauses)} clauses\n")
    return 0
