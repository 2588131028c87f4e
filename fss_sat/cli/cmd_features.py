"""`fss-sat features DOMAIN PROBLEM`: one feature a line, in canonical order."""

from __future__ import annotations

import sys

from fss_sat.cli.common import add_task_args, task_from


def register(sub) -> None:
    p = sub.add_parser("features", help="print the features (fluent ground atoms) in canonical order")
    add_task_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    task = task_from(args)
    sys.stdout.write("".join(f"{f}\n" for f in task.features))
    return 0
