"""`fss-sat render DOMAIN PROBLEM --states S.csv -o DIR [--layout SPEC.json] [--effects clean|camera|hard] [--vlm] [--seed N]`."""

from __future__ import annotations

from fss_sat.cli.common import add_task_args, check_output_dir, task_from
from fss_sat.errors import InputError


def register(sub) -> None:
    p = sub.add_parser("render", help="render states as PNG images (the shipped domains; any domain with --layout)")
    add_task_args(p)
    p.add_argument("--states", required=True, metavar="S.csv", help="a States CSV: one image per row")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder for frame_00001.png, ...")
    p.add_argument("--layout", metavar="SPEC.json", default=None,
                   help="a layout spec: JSON mapping visual roles to predicates (default: the domain's built-in layout)")
    p.add_argument("--effects", default="clean", choices=("clean", "camera", "hard"),
                   help="camera effects (default clean); hard adds small, overlapping items, clutter and uneven light")
    p.add_argument("--vlm", action="store_true", help="the vision variant: a held item hangs just above its support")
    p.add_argument("--seed", type=int, default=0, help="frame k is drawn from the generator seeded [seed, k]")
    p.set_defaults(func=run)


def run(args) -> int:
    from fss_sat.io import read_states
    from fss_sat.scenes import CAMERA, CLEAN, HARD, layout_for, render_states, write_pngs

    if args.seed is not None and args.seed < 0:
        raise InputError(f"--seed must be a non-negative integer, got {args.seed}")
    check_output_dir(args.output, "images")
    task = task_from(args)
    layout = layout_for(task, args.layout)
    states = read_states(task, args.states)
    effects = {"clean": CLEAN, "camera": CAMERA, "hard": HARD}[args.effects]
    images = render_states(task, layout, states, effects=effects, instruct=not args.vlm, seed=args.seed)
    paths = write_pngs(images, args.output)
    print(f"wrote {len(paths)} images to {args.output}")
    return 0
