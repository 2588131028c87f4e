"""`fss-sat bench`: samplers x problems x estimator presets x seeds, the seed paper's Figure 3.

This module parses the arguments into a `BenchConfig`, runs `fss_sat.evaluation.bench.run_bench`
and prints its markdown table (`fss_sat.evaluation.report`); `--json` writes the rows,
`--plots` the precision-recall curves (Figure 3a/b) and validity bars (3c/d).
`--active` runs `fss_sat.evaluation.active` instead: prompts saved by active querying
(`--priors` x `--policies` x `--targets`) against s3e's all-atoms estimate; `--plots` writes `active_prompts.png`.
`--speed` runs `fss_sat.evaluation.speed`: exact samplers' time per frame and per batch against
greedy (issue 28's table, with its caps) and the cost curve; `--plots` writes `speed_curve.png`.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from fss_sat.errors import InputError

if TYPE_CHECKING:  # the benchmark loads when it runs, not with `fss-sat --help` or another command
    from fss_sat.evaluation.bench import BenchConfig

SAMPLERS_HELP = "threshold,greedy,maxsat,exact"  # `fss_sat.evaluation.bench.DEFAULT_SAMPLERS`, for --help
ACTIVE_HELP = "tables/p03,hanoi/p03,blocksworld/p03"  # `fss_sat.evaluation.active.DEFAULT_ACTIVE_PROBLEMS`
SPEED_HELP = "tables/p03,gripper-ipc:4,containers/p05,blocksworld:6,...:12"  # `fss_sat.evaluation.speed.DEFAULT_TASKS`

def _int_list(text: str, what: str) -> tuple[int, ...]:
    try:
        vals = tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise InputError(f"--{what} must be a comma list of integers, got '{text}'") from None
    if not vals:
        raise InputError(f"--{what} is empty")
    return vals


def _names(text: str, what: str) -> tuple[str, ...]:
    vals = tuple(dict.fromkeys(x.strip() for x in text.split(",") if x.strip()))
    if not vals:
        raise InputError(f"--{what} is empty")
    return vals


def register(sub) -> None:
    p = sub.add_parser("bench", help="compare samplers on synthetic VLM estimates (the seed paper's Figure 3)")
    p.add_argument("--domains", default=None, help="comma list of domains (default tables,realrobot, or only those --problems names)")
    p.add_argument("--problems", default=None, help="comma list: pNN, domain/pNN or domain:N[xM] (generated)")
    p.add_argument("--estimators", default=None, help="estimator presets (default vlm,vlm-instruct; --active vlm): "
                   "vlm, vlm-instruct (synthetic noise) or vision, vision-instruct (rendered images read by the zero-shot image estimator), vision-hard (the same under HARD camera effects: the seed paper's error level), vision-learned (read by a CNN trained on other renderings; needs torch)")
    p.add_argument("--samplers", default=None, help=f"registry sampler names (default {SAMPLERS_HELP})")
    p.add_argument("--seeds", default=None, help="comma list of seeds (default 0,1; --quick 0)")
    p.add_argument("--frames", type=int, default=None, help="test frames per seed (default 300, --quick 100; under --active 100, --quick 25)")
    p.add_argument("--train-frames", type=int, default=None, help="training frames per seed (default 1000)")
    p.add_argument("--fail-prob", type=float, default=0.1, help="probability an action fails in the walks")
    p.add_argument("--threshold", type=float, default=0.5)
    p.add_argument("--backend", default="cpsat", choices=("rc2", "cpsat"))
    p.add_argument("--timeout", type=float, default=10.0, help="MaxSAT seconds per frame")
    p.add_argument("--rules", default=None, help="MaxSAT constraint rules (default static,invariants,cycles)")
    p.add_argument("--json", metavar="OUT.json", help="write the rows as a JSON list ('-' for stdout)")
    p.add_argument("--plots", metavar="DIR", help="write PR curves and validity bars (PNG) here")
    p.add_argument("--quick", action="store_true", help="small run: 1 seed, 100 test frames")
    p.add_argument("--dask", metavar="tcp://host:port", help="run the chunks on this Dask scheduler")
    p.add_argument("--n-jobs", type=int, default=None, help="joblib workers (default serial)")
    p.add_argument("--domains-dir", default=None, help="folder of domains (default ./domains or the repository's)")
    p.add_argument("--plan", action="store_true", help="score plan success (plan from the estimate, run from the truth)")
    p.add_argument("--plan-timeout", type=float, default=10.0, help="planner seconds per distinct state (default 10)")
    p.add_argument("--plan-frames", type=int, default=None, help="plan the first N test frames per seed (default all)")
    p.add_argument("--active", action="store_true", help=f"active querying against all-atoms prompts (default problems {ACTIVE_HELP})")
    p.add_argument("--speed", action="store_true", help=f"exact samplers' speed against greedy, with the issue-28 caps and the cost curve (default problems {SPEED_HELP}; gripper-ipc:N is the IPC's untyped gripper); takes --problems, --frames, --train-frames, --fail-prob, --quick, --json, --plots")
    p.add_argument("--policies", default=None, help="with --active: comma list of eig, uncertainty (default both)")
    p.add_argument("--priors", default=None, help="with --active: comma list of uniform (each frame alone), previous (a video: the last frame's state and its successors) (default both)")
    p.add_argument("--targets", default=None, help="with --active: comma list of confidences in (0, 1] (default 0.8,0.9,0.95,0.99)")
    p.set_defaults(func=run)


def config_from_args(args) -> BenchConfig:
    from fss_sat.constraints.derive import parse_rules
    from fss_sat.evaluation.bench import DEFAULT_SAMPLERS, BenchConfig, default_domains_dir, resolve_problems
    from fss_sat.evaluation.estimators import PRESET_NAMES
    from fss_sat.evaluation.metrics import COMPLETE_RULES
    from fss_sat.evaluation.registry import SamplerSpec
    from fss_sat.evaluation.vision import VISION_PRESETS
    from fss_sat.samplers.base import check_threshold

    frames = args.frames if args.frames is not None else (100 if args.quick else 300)
    train = args.train_frames if args.train_frames is not None else 1000
    for what, v in (("frames", frames), ("train-frames", train)):
        if v < 1:
            raise InputError(f"--{what} must be at least 1, got {v}")
    if args.n_jobs is not None and args.n_jobs == 0:
        raise InputError("--n-jobs must not be 0")
    if not 0.0 <= args.fail_prob <= 1.0:
        raise InputError(f"--fail-prob {args.fail_prob} is outside [0, 1]")
    if args.timeout is not None and not args.timeout > 0:
        raise InputError(f"--timeout must be positive, got {args.timeout}")
    seeds = _int_list(args.seeds, "seeds") if args.seeds is not None else ((0,) if args.quick else (0, 1))
    ests = _names(args.estimators or "vlm,vlm-instruct", "estimators")
    for e in ests:
        if e not in PRESET_NAMES + VISION_PRESETS:
            raise InputError(f"unknown estimator '{e}': choose from {', '.join(PRESET_NAMES + VISION_PRESETS)}")
    rules = ",".join(parse_rules(args.rules)) if args.rules else COMPLETE_RULES
    spec = SamplerSpec(threshold=check_threshold(args.threshold), backend=args.backend, rules=rules, timeout=args.timeout)
    ddir = Path(args.domains_dir) if args.domains_dir else default_domains_dir()
    items = _names(args.problems, "problems") if args.problems else None
    if args.domains is not None:
        domains = _names(args.domains, "domains")
    else:  # qualified --problems alone pick their own domains
        domains = () if items and all("/" in i or ":" in i for i in items) else ("tables", "realrobot")
    problems = resolve_problems(domains, items, ddir)
    return BenchConfig(
        problems=problems,
        estimators=ests,
        samplers=_names(args.samplers, "samplers") if args.samplers is not None else DEFAULT_SAMPLERS,
        seeds=seeds,
        frames=frames,
        train_frames=train,
        fail_prob=args.fail_prob,
        spec=spec,
        n_jobs=args.n_jobs,
        dask=args.dask,
        plan=args.plan,
        plan_timeout=args.plan_timeout,
        plan_frames=args.plan_frames,
    )


def run(args) -> int:
    import importlib.util

    from fss_sat.cli.common import check_output_dir, check_output_path, console, progress_bar, show_progress
    from fss_sat.evaluation.bench import run_bench
    from fss_sat.evaluation.report import markdown_table, write_plots
    from fss_sat.io import write_text

    check_output_path(args.json, "--json output")
    check_output_dir(args.plots, "--plots")
    if args.plots and importlib.util.find_spec("matplotlib") is None:
        raise InputError("--plots needs matplotlib: pip install 'fss_sat[plot]'")
    if args.speed:
        return run_speed_bench(args)
    if args.active:
        return run_active(args)
    for flag in ("policies", "priors", "targets"):
        if getattr(args, flag) is not None:
            raise InputError(f"--{flag} needs --active")
    cfg = config_from_args(args)
    err = console(stderr=True)
    with progress_bar("bench", enabled=show_progress()) as bar:  # frames run; only on a terminal
        report = run_bench(cfg, progress=bar, status=bar.describe)
    table = markdown_table(report)
    if args.json == "-":
        sys.stderr.write(table)
        sys.stdout.write(json.dumps([r.to_dict() for r in report.rows], indent=2) + "\n")
    else:
        sys.stdout.write(table)
        if args.json:
            write_text(args.json, json.dumps([r.to_dict() for r in report.rows], indent=2) + "\n")
    if args.plots:
        for path in write_plots(report, args.plots):
            err.print(f"wrote {path}")
    return 0


def _targets(text: str) -> tuple[float, ...]:
    import math

    try:
        vals = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise InputError(f"--targets must be a comma list of numbers in (0, 1], got '{text}'") from None
    if not vals:
        raise InputError("--targets is empty")
    for v in vals:
        if not (math.isfinite(v) and 0.0 < v <= 1.0):
            raise InputError(f"--targets: {v:g} is not a confidence in (0, 1]")
    return tuple(dict.fromkeys(vals))


def active_config_from_args(args):
    """The `ActiveBenchConfig` of `fss-sat bench --active` (flags that only the sampler
    benchmark reads are refused, so that none is silently ignored)."""
    from fss_sat.evaluation.active import (
        DEFAULT_ACTIVE_PROBLEMS,
        DEFAULT_POLICIES,
        DEFAULT_TARGETS,
        PRIORS,
        ActiveBenchConfig,
    )
    from fss_sat.evaluation.bench import default_domains_dir, resolve_problems
    from fss_sat.evaluation.estimators import PRESET_NAMES
    from fss_sat.evaluation.vision import VISION_PRESETS
    from fss_sat.querying import POLICIES
    from fss_sat.samplers.base import check_threshold

    for flag, given in (("samplers", args.samplers is not None), ("plan", args.plan), ("plan-frames", args.plan_frames is not None),
                        ("dask", args.dask is not None), ("n-jobs", args.n_jobs is not None), ("rules", args.rules is not None)):
        if given:
            raise InputError(f"--{flag} does not apply to --active")
    frames = args.frames if args.frames is not None else (25 if args.quick else 100)
    train = args.train_frames if args.train_frames is not None else 1000
    for what, v in (("frames", frames), ("train-frames", train)):
        if v < 1:
            raise InputError(f"--{what} must be at least 1, got {v}")
    if not 0.0 <= args.fail_prob <= 1.0:
        raise InputError(f"--fail-prob {args.fail_prob} is outside [0, 1]")
    policies = _names(args.policies, "policies") if args.policies is not None else DEFAULT_POLICIES
    for pol in policies:
        if pol not in POLICIES:
            raise InputError(f"unknown policy '{pol}' in --policies: choose from {', '.join(POLICIES)}")
    priors = _names(args.priors, "priors") if args.priors is not None else PRIORS
    for prior in priors:
        if prior not in PRIORS:
            raise InputError(f"unknown prior '{prior}' in --priors: choose from {', '.join(PRIORS)}")
    ests = _names(args.estimators or "vlm", "estimators")
    for e in ests:
        if e not in PRESET_NAMES + VISION_PRESETS:
            raise InputError(f"unknown estimator '{e}': choose from {', '.join(PRESET_NAMES + VISION_PRESETS)}")
    ddir = Path(args.domains_dir) if args.domains_dir else default_domains_dir()
    items = _names(args.problems, "problems") if args.problems else None
    if args.domains is not None:
        domains = _names(args.domains, "domains")
    elif items is None:
        domains, items = (), DEFAULT_ACTIVE_PROBLEMS
    else:  # plain pNN items go to the default problems' domains
        domains = () if all("/" in i or ":" in i for i in items) else tuple(p.split("/")[0] for p in DEFAULT_ACTIVE_PROBLEMS)
    return ActiveBenchConfig(
        problems=resolve_problems(domains, items, ddir),
        estimators=ests,
        policies=policies,
        priors=priors,
        targets=_targets(args.targets) if args.targets is not None else DEFAULT_TARGETS,
        seeds=_int_list(args.seeds, "seeds") if args.seeds is not None else ((0,) if args.quick else (0, 1)),
        frames=frames,
        train_frames=train,
        fail_prob=args.fail_prob,
        threshold=check_threshold(args.threshold),
    )


def run_active(args) -> int:
    """`fss-sat bench --active`: the table on stdout (stderr under `--json -`), rows as JSON,
    `active_prompts.png` under `--plots`."""
    import time

    from fss_sat.cli.common import progress_bar, show_progress
    from fss_sat.evaluation.active import active_table, plot_active, run_active_bench

    cfg = active_config_from_args(args)
    t0 = time.perf_counter()
    with progress_bar("bench --active", enabled=show_progress()) as bar:  # active runs; only on a terminal
        rows = run_active_bench(cfg, progress=bar, status=bar.describe)
    return _emit(args, active_table(rows, time.perf_counter() - t0), rows, lambda d: plot_active(rows, d / "active_prompts.png"))


def speed_config_from_args(args):
    """The `SpeedConfig` of `fss-sat bench --speed`; flags that only the other benchmarks read
    are refused, so that none is silently ignored."""
    from dataclasses import replace

    from fss_sat.evaluation.speed import SpeedConfig, quick_config

    given = (("active", args.active), ("domains", args.domains is not None), ("estimators", args.estimators is not None),
             ("samplers", args.samplers is not None), ("seeds", args.seeds is not None), ("dask", args.dask is not None),
             ("n-jobs", args.n_jobs is not None), ("rules", args.rules is not None), ("plan", args.plan),
             ("plan-frames", args.plan_frames is not None), ("plan-timeout", args.plan_timeout != 10.0),
             ("policies", args.policies is not None), ("priors", args.priors is not None),
             ("targets", args.targets is not None), ("threshold", args.threshold != 0.5),
             ("backend", args.backend != "cpsat"), ("timeout", args.timeout != 10.0))
    for flag, on in given:
        if on:
            raise InputError(f"--{flag} does not apply to --speed")
    if not 0.0 <= args.fail_prob <= 1.0:
        raise InputError(f"--fail-prob {args.fail_prob} is outside [0, 1]")
    cfg = quick_config() if args.quick else SpeedConfig()
    over: dict = {"fail_prob": args.fail_prob}
    if args.problems is not None:
        over["tasks"] = _names(args.problems, "problems")
    for what, v in (("frames", args.frames), ("train_frames", args.train_frames)):
        if v is not None:
            if v < 1:
                raise InputError(f"--{what.replace('_', '-')} must be at least 1, got {v}")
            over[what] = v
    return replace(cfg, **over)


def run_speed_bench(args) -> int:
    """`fss-sat bench --speed`: the table on stdout (stderr under `--json -`), rows as JSON,
    `speed_curve.png` under `--plots`."""
    import time

    from fss_sat.cli.common import progress_bar, show_progress
    from fss_sat.evaluation.speed import plot_speed, run_speed, speed_table

    cfg = speed_config_from_args(args)
    t0 = time.perf_counter()
    with progress_bar("bench --speed", enabled=show_progress()) as bar:  # tasks measured; only on a terminal
        rows = run_speed(cfg, progress=bar, status=bar.describe, domains_dir=args.domains_dir)
    return _emit(args, speed_table(rows, time.perf_counter() - t0), rows, lambda d: plot_speed(rows, d / "speed_curve.png"))


def _emit(args, table: str, rows: list, plot) -> int:
    """The table on stdout (stderr under `--json -`, which puts the rows on stdout), the rows
    as JSON under `--json FILE`, and `plot(folder)` under `--plots`."""
    from fss_sat.cli.common import console
    from fss_sat.io import write_text

    text = json.dumps(rows, indent=2) + "\n"
    if args.json == "-":
        sys.stderr.write(table)
        sys.stdout.write(text)
    else:
        sys.stdout.write(table)
        if args.json:
            write_text(args.json, text)
    if args.plots:
        console(stderr=True).print(f"wrote {plot(Path(args.plots))}")
    return 0
