"""`fss-sat sample DOMAIN PROBLEM --probs P.csv|P.jsonl [--sampler ...] [-o OUT.csv]`."""

from __future__ import annotations

import sys

import numpy as np

from fss_sat.cli.common import add_task_args, console, progress_bar, task_from
from fss_sat.io import read_probabilities, read_states, write_states
from fss_sat.registry import SamplerSpec, TrainingData, make_sampler



def register(sub) -> None:
    p = sub.add_parser("sample", help="turn per-frame probabilities into states")
    add_task_args(p)
    p.add_argument("--probs", required=True, metavar="P.csv|P.jsonl", help="Probabilities CSV or JSONL")
    p.add_argument("--sampler", default="maxsat", help="threshold, greedy, maxsat, exact, ... (default maxsat)")
    p.add_argument("--backend", default="cpsat", choices=("rc2", "cpsat"), help="MaxSAT backend")
    p.add_argument("--threshold", type=float, default=0.5)
    p.add_argument("--timeout", type=float, default=10.0, help="MaxSAT seconds per frame")
    p.add_argument("--rules", default=None, help="constraint rules (default: all sound ones)")
    p.add_argument("--cooc-states", metavar="STATES.csv", help="reference states for greedy / cooc rule")
    p.add_argument("--missing", default="error", choices=("error", "prior"), help="missing features: error or p = 0.5")
    p.add_argument("-o", "--output", metavar="OUT.csv", help="States CSV output (default: stdout)")
    p.set_defaults(func=run)


def run(args) -> int:
    task = task_from(args)
    P = read_probabilities(task, args.probs, missing=args.missing)
    ref = read_states(task, args.cooc_states) if args.cooc_states else None
    spec = SamplerSpec(threshold=args.threshold, backend=args.backend, rules=args.rules, timeout=args.timeout)
    sampler = make_sampler(args.sampler, task, spec, TrainingData(states=ref))
    out = np.zeros(P.shape, dtype=bool)
    chunk = 50
    timed_out = 0
    with progress_bar(f"sample ({args.sampler})", total=P.shape[0], enabled=sys.stderr.isatty()) as bar:
        for lo in range(0, P.shape[0], chunk):
            out[lo : lo + chunk] = sampler.predict(P[lo : lo + chunk])
            res = getattr(sampler, "result_", None)
            timed_out += res.n_timed_out if res is not None else 0
            bar.advance(min(chunk, P.shape[0] - lo))
    text = write_states(task, out, args.output)
    if not args.output:
        sys.stdout.write(text)
    if timed_out:
        console(stderr=True).print(f"warning: {timed_out} frame(s) hit the timeout; their states are the best found")
    return 0
