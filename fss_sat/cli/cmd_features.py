"""`fss-sat features DOMAIN PROBLEM [--json]`: one feature a line, in canonical order.

`--json` writes the features with the ground actions and their costs (`GroundAction.cost`: 1
without a `(:metric minimize (total-cost))`, else what the file's `increase` effects add).
"""

from __future__ import annotations

import sys

from fss_sat.cli.common import add_task_args, print_json, task_from


def register(sub) -> None:
    p = sub.add_parser("features", help="print the features (fluent ground atoms) in canonical order")
    add_task_args(p)
    p.add_argument("--json", action="store_true",
                   help="write {features, cost_metric, actions: [{name, args, cost}]} as JSON to stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    task = task_from(args)
    if args.json:
        print_json({
            "domain": task.domain_name,
            "problem": task.problem_name,
            "features": list(task.features),
            "cost_metric": task.cost_metric,
            "actions": [{"name": a.name, "args": list(a.args), "cost": a.cost} for a in task.actions],
        })
        return 0
    sys.stdout.write("".join(f"{f}\n" for f in task.features))
    return 0
