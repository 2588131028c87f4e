"""`fss-sat domains [--json]`: the shipped domains and their problems, usable by name."""

from __future__ import annotations

import argparse

from fss_sat.shipped import list_domains


def register(sub) -> None:
    p = sub.add_parser("domains", help="list the shipped domains and problems (usable by name: tables p01)")
    p.add_argument("--json", action="store_true", help="machine-readable list on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print every shipped domain with its problems, as a rich table or as JSON."""
    from fss_sat.cli.common import console, print_json

    doms = list_domains()
    if args.json:
        print_json([{"name": d.name, "problems": list(d.problems), "path": str(d.path)} for d in doms])
        return 0
    from rich.table import Table

    table = Table(title="shipped domains (e.g. fss-sat features tables p01)")
    table.add_column("domain")
    table.add_column("problems")
    for d in doms:
        table.add_row(d.name, " ".join(d.problems))
    console().print(table)
    return 0
