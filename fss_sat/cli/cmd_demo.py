"""`fss-sat demo [--json] [--backend rc2|cpsat]`: the main job on two embedded frames (issue 12).

The seed paper's Figure 1 scene on the shipped tables domain, then a blocksworld 3-cycle that
the greedy sampler cannot repair; see `fss_sat.demo`. Needs no file from a checkout.
"""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="run the main job on a built-in example (the seed paper's Figure 1, then a 3-cycle)",
        description="Threshold, greedy co-occurrence and exact MaxSAT states on two embedded frames.",
    )
    p.add_argument("--json", action="store_true", help="the demo's rows as JSON on stdout")
    p.add_argument(
        "--backend",
        choices=("rc2", "cpsat"),
        default="rc2",
        help="MaxSAT backend (default %(default)s: same states, starts faster than cpsat)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from fss_sat.cli.common import console, print_json
    from fss_sat.demo import render, run_demo

    demo = run_demo(backend=args.backend)
    if args.json:
        print_json(demo.to_json())
    else:
        render(demo, console())
    return 0
