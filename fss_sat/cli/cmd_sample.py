"""`fss-sat sample DOMAIN PROBLEM --probs P.csv|P.jsonl [--sampler ...] [-o OUT.csv]`.

With `--temporal [--actions ACTIONS.txt] [--p-success P] [--p-reset R] [--window K]` the frames
are one sequence: `fss_sat.temporal.TemporalSampler` returns its MAP state sequence (exact
Viterbi when the task is enumerable under `TEMPORAL_MAX_STATES`, else fixed-lag MaxSAT).
"""

from __future__ import annotations

import sys
from pathlib import Path

from fss_sat.cli.common import add_task_args, check_output_path, console, progress_bar, task_from
from fss_sat.errors import InputError

#: BFS cap under which `--temporal` uses exact filtering / Viterbi instead of fixed-lag MaxSAT
TEMPORAL_MAX_STATES = 200_000


def register(sub) -> None:
    p = sub.add_parser("sample", help="turn per-frame probabilities into states")
    add_task_args(p)
    p.add_argument("--probs", required=True, metavar="P.csv|P.jsonl", help="Probabilities CSV or JSONL")
    p.add_argument(
        "--sampler",
        default="maxsat",
        help="threshold, greedy, maxsat, exact, nn, nn+greedy, nn+maxsat, nn+exact (nn-constrained+...: trained "
        "through the constraints) (default maxsat)",
    )
    p.add_argument("--backend", default="cpsat", choices=("rc2", "cpsat"), help="MaxSAT backend")
    p.add_argument("--threshold", type=float, default=0.5)
    p.add_argument("--timeout", type=float, default=10.0, help="MaxSAT seconds per frame")
    p.add_argument("--rules", default=None, help="constraint rules (default: all sound ones)")
    p.add_argument("--cooc-states", metavar="STATES.csv", help="reference states for greedy / cooc rule")
    p.add_argument("--train", metavar="STATES.csv", help="ground-truth training states (nn samplers; greedy reference)")
    p.add_argument("--train-probs", metavar="P.csv", help="the estimator's probabilities on the --train frames (nn samplers)")
    p.add_argument("--missing", default="error", choices=("error", "prior"), help="missing features: error or p = 0.5")
    p.add_argument("-o", "--output", metavar="OUT.csv", help="States CSV output (default: stdout)")
    p.add_argument(
        "--pddl-out", metavar="DIR", help="also write DIR/domain.pddl and one problem per frame with its state as :init"
    )
    t = p.add_argument_group("temporal", "treat the frames as a sequence linked by actions (--sampler is ignored)")
    t.add_argument("--temporal", action="store_true", help="MAP state sequence under the transition model")
    t.add_argument("--actions", metavar="ACTIONS.txt", help="line i: ground action tried before frame i, or - (default: all unknown)")
    t.add_argument("--p-success", type=float, default=0.9, help="probability a tried action takes effect (default 0.9)")
    t.add_argument("--p-reset", type=float, default=0.01, help="probability the world jumps to any valid state (default 0.01)")
    t.add_argument("--noop-weight", type=float, default=1.0, help="weight of 'nothing happens' when the action is unknown")
    t.add_argument("--window", type=int, default=8, help="frames per fixed-lag MaxSAT window (default 8)")
    t.add_argument(
        "--temporal-method", default="auto", choices=("auto", "exact", "maxsat"),
        help=f"auto: exact when BFS finds at most {TEMPORAL_MAX_STATES} states, else fixed-lag MaxSAT",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from fss_sat.evaluation.registry import SamplerSpec, TrainingData, make_sampler
    from fss_sat.io import read_frames, read_probabilities, read_states, write_states

    check_output_path(args.output, "states output")
    if args.pddl_out and Path(args.pddl_out).exists() and not Path(args.pddl_out).is_dir():
        raise InputError(f"{args.pddl_out}: --pddl-out must be a folder, found a file")
    task = task_from(args)
    frames = read_frames(task, args.probs, missing=args.missing)
    P = frames.P
    if args.temporal:
        return _run_temporal(args, task, P, frames.labels)
    if args.actions:
        raise InputError("--actions needs --temporal")
    train_states = read_states(task, args.train) if args.train else None
    train_probs = read_probabilities(task, args.train_probs, missing=args.missing) if args.train_probs else None
    if (train_states is None) != (train_probs is None) and args.sampler.startswith("nn"):
        raise InputError("--train and --train-probs go together")
    if train_states is not None and train_probs is not None and train_states.shape != train_probs.shape:
        raise InputError(f"--train has {len(train_states)} rows, --train-probs has {len(train_probs)}")
    ref = read_states(task, args.cooc_states) if args.cooc_states else train_states
    spec = SamplerSpec(threshold=args.threshold, backend=args.backend, rules=args.rules, timeout=args.timeout)
    data = TrainingData(states=ref if not args.sampler.startswith("nn") else train_states, probs=train_probs)
    sampler = make_sampler(args.sampler, task, spec, data)
    out = np.zeros(P.shape, dtype=bool)
    timed = np.zeros(P.shape[0], dtype=bool)
    gap = np.full(P.shape[0], 0.0 if args.sampler in EXACT_SAMPLERS else np.nan)
    chunk = 50
    with progress_bar(f"sample ({args.sampler})", total=P.shape[0], enabled=sys.stderr.isatty()) as bar:
        for lo in range(0, P.shape[0], chunk):
            out[lo : lo + chunk] = sampler.predict(P[lo : lo + chunk])
            res = solver_result(sampler)
            if res is not None:
                timed[lo : lo + chunk] = res.timed_out
                if res.gap_bound is not None:
                    gap[lo : lo + chunk] = res.gap_bound
            bar.advance(min(chunk, P.shape[0] - lo))
    write_states(task, out, args.output or "-", frames=frames.labels, status=(timed, gap))
    _write_pddl(args, task, out, frames.labels)
    if timed.any():
        console(stderr=True).print(
            f"warning: {int(timed.sum())} frame(s) hit the timeout; their states are the best found "
            "(timed_out and gap_bound columns)"
        )
    return 0


EXACT_SAMPLERS = ("exact", "nn+exact")  # optimal by construction: gap 0; solver-backed ones report their own


def solver_result(sampler):
    """The `MaxSatResult` of the last `predict` of a solver-backed sampler (MaxSAT, compiled,
    or a pipeline ending in one), else None (threshold, greedy, nn: no optimality claim)."""
    return getattr(sampler, "result_", None)


def _run_temporal(args, task, P, labels) -> int:
    from fss_sat.io import read_actions, write_states
    from fss_sat.temporal import TemporalSampler, TransitionModel

    actions = read_actions(task, args.actions, n_frames=P.shape[0]) if args.actions else None
    model = TransitionModel(p_success=args.p_success, p_reset=args.p_reset, noop_weight=args.noop_weight)
    sampler = TemporalSampler(
        task, model=model, method=args.temporal_method, window=args.window, backend=args.backend,
        threshold=args.threshold, rules=args.rules, timeout=args.timeout, max_states=TEMPORAL_MAX_STATES,
    ).fit()
    out = sampler.predict_sequence(P, actions)
    write_states(task, out, args.output or "-", frames=labels)
    _write_pddl(args, task, out, labels)
    timed_out = getattr(sampler, "window_timeouts_", 0)
    if timed_out:
        console(stderr=True).print(f"warning: {timed_out} window(s) hit the timeout; their states are the best found")
    return 0


def _write_pddl(args, task, states, labels) -> None:
    if args.pddl_out:
        from fss_sat.io import write_problem_files

        write_problem_files(task, states, args.pddl_out, frames=labels)
