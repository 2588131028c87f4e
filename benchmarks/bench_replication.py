"""Replicate the seed paper's Figure 3 with synthetic VLM estimates, next to its reported numbers.

Tables (simulated) and realrobot domains, `vlm` and `vlm-instruct` presets, samplers threshold
(the raw "VLM" row), greedy (the paper's "cooc" FSS), maxsat and exact. Prints the full
metrics table, then the relative changes against the raw estimator in the paper's form
(micro-AUC: greedy -2.87% / -1.82% sim, -2.9% / -2.96% real; validity: raw below 5.1%,
cooc "by hundreds of percent"), with the per-seed spread of greedy's AUC change, and says
which effects the synthetic setup reproduces.

With `--plan`, it also scores plan success (`fss_sat.evaluation.plan_success`): per frame, a
pyperplan plan from the estimated state, executed from the true state, and prints plan success
beside validity for each sampler.

`--estimators vision,vision-instruct` runs the same tables on rendered images read by the
zero-shot image estimator (`fss_sat.evaluation.vision`); `vision-hard` renders with the hard
camera effects (the paper's error level) and `vision-learned` reads them with a small CNN
trained on renderings of other states. The paper's numbers are matched to them as
`vision-instruct` ~ `vlm-instruct` and every other vision preset ~ `vlm`. The error level of
each estimator (atoms wrong at 0.5, raw validity) is printed before the effects.

Run: python benchmarks/bench_replication.py [--seeds 0,1,2] [--frames 300] [--quick] [--plan] [--estimators vlm,vlm-instruct]
"""

from __future__ import annotations

import argparse

import numpy as np

from fss_sat.evaluation.bench import BenchConfig, default_domains_dir, resolve_problems, run_bench
from fss_sat.evaluation.report import markdown_table

#: the seed paper's reported relative change of micro-average AUC for "cooc" vs the raw VLM (%)
PAPER_AUC_CHANGE = {
    ("tables", "vlm"): -2.87,
    ("tables", "vlm-instruct"): -1.82,
    ("realrobot", "vlm"): -2.9,
    ("realrobot", "vlm-instruct"): -2.96,
}
#: the paper's reported relative change of micro-AUC for its neural net gamma ("nn") vs the raw VLM (%)
PAPER_NN_CHANGE = {
    ("tables", "vlm"): 13.53,
    ("tables", "vlm-instruct"): 12.84,
    ("realrobot", "vlm"): 15.56,
    ("realrobot", "vlm-instruct"): 13.33,
}
NN_SAMPLERS = ("nn", "nn+greedy", "nn+maxsat", "nn+exact", "nn-constrained", "nn-constrained+maxsat")
PLAN_SAMPLERS = ("threshold", "greedy", "maxsat", "exact", "nn", "nn+maxsat")
SIM = {"tables": "simulated (tables)", "realrobot": "real robot (realrobot)"}


def paper_key(domain: str, estimator: str) -> tuple[str, str]:
    """The paper's setting a preset stands for: `vision-instruct` for `vlm-instruct`, and every
    other vision preset (`vision`, `vision-hard`, `vision-learned`) for `vlm`."""
    if estimator.startswith("vision"):
        return domain, "vlm-instruct" if estimator == "vision-instruct" else "vlm"
    return domain, estimator


def settings(rows: dict) -> list[tuple[str, str]]:
    """(domain, estimator) pairs of the run, in the paper's order."""
    out = []
    for d, e in PAPER_AUC_CHANGE:
        for (d2, e2, smp) in rows:
            if smp == "threshold" and paper_key(d2, e2) == (d, e) and (d2, e2) not in out:
                out.append((d2, e2))
    return out


def rel(new: float, old: float) -> float:
    return float("inf") if old == 0 else 100.0 * (new - old) / old


def pct(x: float) -> str:
    return "+inf" if x == float("inf") else f"{x:+.2f}%"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--frames", type=int, default=300, help="test frames per seed")
    ap.add_argument("--train-frames", type=int, default=1000)
    ap.add_argument("--problems", default="tables/p03,realrobot/p03")
    ap.add_argument("--quick", action="store_true", help="1 seed, 100 frames")
    ap.add_argument("--estimators", default="vlm,vlm-instruct", help="estimator presets (vision,vision-instruct: rendered images)")
    ap.add_argument("--no-nn", action="store_true", help="leave out the neural rows (no torch training)")
    ap.add_argument("--plan", action="store_true", help="also score plan success (needs fss_sat[planning])")
    ap.add_argument("--plan-frames", type=int, default=None, help="plan the first N test frames per seed")
    ap.add_argument("--plan-timeout", type=float, default=10.0)
    args = ap.parse_args()
    seeds = (0,) if args.quick else tuple(int(s) for s in args.seeds.split(","))
    frames = 100 if args.quick else args.frames
    problems = resolve_problems([], args.problems.split(","), default_domains_dir())
    samplers = ("threshold", "greedy", "maxsat", "exact") + (() if args.no_nn else NN_SAMPLERS)
    ests = tuple(args.estimators.split(","))
    cfg = BenchConfig(
        problems=problems, estimators=ests, samplers=samplers, seeds=seeds, frames=frames, train_frames=args.train_frames,
        plan=args.plan, plan_frames=args.plan_frames, plan_timeout=args.plan_timeout,
    )
    report = run_bench(cfg)
    print(f"## Metrics (pooled over seeds {','.join(map(str, seeds))}, {frames} test frames each)\n")
    print(markdown_table(report))
    if args.plan:
        print_plan_table(report.rows, samplers)

    rows = {(r.domain, r.estimator, r.sampler): r for r in report.rows}
    # per-seed spread of greedy's AUC change (threshold and greedy are cheap to rerun)
    spread: dict[tuple[str, str], list[float]] = {}
    for s in seeds:
        one = run_bench(BenchConfig(problems=problems, estimators=ests, samplers=("threshold", "greedy"), seeds=(s,), frames=frames, train_frames=args.train_frames))
        by = {(r.domain, r.estimator, r.sampler): r for r in one.rows}
        for (d, e, smp), r in by.items():
            if smp == "greedy":
                spread.setdefault((d, e), []).append(rel(r.micro_pr_auc, by[d, e, "threshold"].micro_pr_auc))

    print("## Error level of each estimator (the paper: about 15-16% of atoms wrong, raw validity below 5.1%)\n")
    print("| environment | estimator | atoms wrong (raw, at 0.5) | raw validity | raw validity AUC |")
    print("|---|---|---:|---:|---:|")
    for d, e in settings(rows):
        t = rows[d, e, "threshold"]
        print(f"| {SIM[d]} | {e} | {1.0 - t.hamming_acc:.1%} | {t.validity:.3f} | {t.validity_auc:.3f} |")
    print()
    print("## Relative change against the raw estimator (threshold sampler)\n")
    print("| environment | estimator | paper: cooc micro-AUC | ours: greedy micro-AUC (pooled) | per-seed mean ± sd | "
          "raw validity AUC | greedy validity AUC | ours: greedy validity AUC change | ours: greedy validity@0.5 change | "
          "ours: maxsat micro-AUC | ours: maxsat validity AUC change |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    checks = {"auc_small_drop": [], "validity_hundreds": [], "raw_below_5_1": [], "maxsat_auc_up": []}
    diffs: list[float] = []
    for d, e in settings(rows):
        paper = PAPER_AUC_CHANGE[paper_key(d, e)]
        t, g, m = rows[d, e, "threshold"], rows[d, e, "greedy"], rows[d, e, "maxsat"]
        auc = rel(g.micro_pr_auc, t.micro_pr_auc)
        sd = np.array(spread.get((d, e), [auc]))
        v_auc = rel(g.validity_auc, t.validity_auc)
        v_at = rel(g.validity, t.validity)
        checks["auc_small_drop"].append(-10.0 < auc < 0.0)
        diffs.append(abs(auc - paper))
        checks["validity_hundreds"].append(v_auc >= 100.0)
        checks["raw_below_5_1"].append(t.validity_auc < 0.051)
        checks["maxsat_auc_up"].append(m.micro_pr_auc > t.micro_pr_auc)
        print(
            f"| {SIM[d]} | {e} | {paper:+.2f}% | {pct(auc)} | {sd.mean():+.2f}% ± {sd.std():.2f} | {t.validity_auc:.3f} | "
            f"{g.validity_auc:.3f} | {pct(v_auc)} | {pct(v_at)} | {pct(rel(m.micro_pr_auc, t.micro_pr_auc))} | "
            f"{pct(rel(m.validity_auc, t.validity_auc))} |"
        )
    if not args.no_nn:
        print("\n### The neural rows against the paper's (micro-AUC change vs the raw estimator; validity AUC)\n")
        print("| environment | estimator | paper: nn | " + " | ".join(f"ours: {n}" for n in NN_SAMPLERS) + " |")
        print("|---|---|---:|" + "---:|" * len(NN_SAMPLERS))
        for d, e in settings(rows):
            paper = PAPER_NN_CHANGE[paper_key(d, e)]
            t = rows[d, e, "threshold"]
            cells = [f"{pct(rel(rows[d, e, n].micro_pr_auc, t.micro_pr_auc))} / {rows[d, e, n].validity_auc:.2f}" for n in NN_SAMPLERS]
            print(f"| {SIM[d]} | {e} | {paper:+.2f}% | " + " | ".join(cells) + " |")
    print("\n### Greedy's micro-AUC change vs the training walk that gives its co-occurrences\n")
    sizes = (100, 300, 1000) if args.quick else (100, 200, 300, 500, 1000, 3000)
    print("| environment | estimator | " + " | ".join(f"{n} frames" for n in sizes) + " |")
    print("|---|---|" + "---:|" * len(sizes))
    by_size = {}
    for n in sizes:
        one = run_bench(BenchConfig(problems=problems, estimators=ests, samplers=("threshold", "greedy"), seeds=seeds, frames=frames, train_frames=n))
        by_size[n] = {(r.domain, r.estimator, r.sampler): r for r in one.rows}
    for d, e in settings(rows):
        cells = [pct(rel(by_size[n][d, e, "greedy"].micro_pr_auc, by_size[n][d, e, "threshold"].micro_pr_auc)) for n in sizes]
        print(f"| {SIM[d]} | {e} | " + " | ".join(cells) + " |")
    print("\nPaper, validity: raw VLM and VLM + instruct validity AUC below 5.1%; cooc and nn raise it by hundreds of percent.\n")
    print("## Which effects the synthetic setup reproduces\n")
    say = {
        "auc_small_drop": "greedy co-occurrence FSS lowers micro-AUC slightly (a drop of under 10%)",
        "validity_hundreds": "greedy raises validity AUC by hundreds of percent (at least +100%)",
        "raw_below_5_1": "raw thresholded states are rarely valid (validity AUC below 5.1%)",
        "maxsat_auc_up": "(beyond the paper) exact constrained marginals (maxsat/exact) raise micro-AUC above the raw estimator",
    }
    for k, v in checks.items():
        verdict = "reproduced" if v and all(v) else ("partly" if any(v) else "not reproduced")
        print(f"- {say[k]}: {verdict} ({sum(v)}/{len(v)} settings)")
    if diffs:
        worst = max(diffs)
        verdict = "matched" if worst <= 1.5 else "not matched"
        print(f"- the size of greedy's AUC change against the paper's: {verdict} (largest gap {worst:.2f} points);"
              " it depends on how many canceled atoms are true, i.e. on the estimator's error structure"
              " and on how well the training states cover the co-occurrences")


def print_plan_table(rows, samplers) -> None:
    """Plan success beside validity: one line per (environment, estimator, sampler)."""
    print("## Plan success against validity\n")
    print("| environment | estimator | sampler | validity | plan_found | plan_success | plan_timeouts |")
    print("|---|---|---|---:|---:|---:|---:|")
    for r in rows:
        if r.sampler in samplers and r.sampler in PLAN_SAMPLERS:
            print(
                f"| {SIM.get(r.domain, r.domain)} | {r.estimator} | {r.sampler} | {r.validity:.3f} | "
                f"{r.plan_found:.3f} | {r.plan_success:.3f} | {r.plan_timeouts} |"
            )
    print()


if __name__ == "__main__":
    main()
