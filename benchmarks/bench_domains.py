"""Every domain of the IPC-style collection (tests/data/ipc) and the shipped domains: what it
uses, how big it grounds, how fast we ground and compile it, Fast Downward's translator on the
same files, and how close our constraints come to the reachable states. Markdown table.

Run: python benchmarks/bench_domains.py [--quick] [--generated] [--repeats 3] [--cap 200000] [--only NAME ...] [--json OUT]

`--generated` runs instead the large generated problems of `bench_grounding.py` (grid worlds,
logistics, blocksworld 30 and 100, gripper 100: 1,000 to 10,000 atoms), written to files so
that Fast Downward reads the same text; model counts are skipped there (no diagram fits).

Columns:
- PDDL: STRIPS/ADL and the constructs used (`tests/fd_oracle.py: pddl_features`); `undeclared:`
  lists requirement flags the constructs need but the domain does not declare.
- atoms: features (every type-consistent grounding of a fluent predicate).
- actions: ground actions (relaxed-reachable); reachable: BFS states (`>CAP` past the cap).
- ground s: `load_task`; compile s: `compile_task` with the default rules (co-occurrence from the
  BFS, skipped past the cap) and with `static,invariants` only; clauses: the default encoding.
- FD s: wall time of `python -m fast_downward.translate` on the same files (a subprocess,
  interpreter start-up included).
- FD pairs missed: FD's mutex pairs (every variable and mutex group of its SAS+ task) that are
  jointly satisfiable under our lifted rules alone, no cooc: `static,invariants,cycles` and
  with `h2` added.
- models s+i / +cooc / +h2: feature-projected models of `static,invariants`, of
  `static,invariants,cooc` and of `static,invariants,h2`, and their ratio to the reachable
  states (1x = complete); exact on the compiled decision diagram, `>=N` when only enumeration
  up to N was affordable.

Times are medians of `--repeats` runs (1 with `--quick`, which also takes only each domain's
first problem and caps BFS at 20,000 states). A domain that fails to load gets its error in the row.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import fd_oracle  # noqa: E402  (test-only oracle: FD's translator run as a subprocess)

IPC = ROOT / "tests" / "data" / "ipc"
SHIPPED = ROOT / "domains"

HEADER = (
    "| problem | PDDL | atoms | actions | reachable | ground s | compile s (default / s+i) | clauses | FD s "
    "| FD pairs missed (s+i+cycles / +h2) | models s+i | models +cooc | models +h2 |"
)
RULE = "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"


def generated(work: Path) -> list[tuple[str, Path, Path]]:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import bench_grounding

    out = []
    for k, (name, make) in enumerate(bench_grounding.problems(quick=False)):
        domain, problem = make()
        d = work / f"gen{k}"
        d.mkdir(parents=True, exist_ok=True)
        (d / "domain.pddl").write_text(domain)
        (d / "p01.pddl").write_text(problem)
        out.append((name.replace(" ", "-").replace(",", ""), d / "domain.pddl", d / "p01.pddl"))
    return out


def problems(quick: bool, only: list[str]) -> list[tuple[str, Path, Path]]:
    out = []
    for origin, base in (("ipc", IPC), ("shipped", SHIPPED)):
        for d in sorted(p for p in base.iterdir() if (p / "domain.pddl").is_file()):
            if only and d.name not in only:
                continue
            files = sorted(d.glob("p*.pddl"))
            for f in files[:1] if quick else files:
                label = f"{d.name}/{f.stem}" + (" (shipped)" if origin == "shipped" else "")
                out.append((label, d / "domain.pddl", f))
    return out


def timed(fn, repeats: int):
    """(result of the last run, median seconds)."""
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return result, statistics.median(times)


def short(exc: BaseException, n: int = 170) -> str:
    msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    msg = msg.replace(str(ROOT) + "/", "").replace("|", "/")
    return f"{type(exc).__name__}: {msg[:n]}"


def model_count(enc, cap: int) -> tuple[int, bool]:
    from fss_sat.compiled import compile_encoding, count_models
    from fss_sat.compiled.compile import CompileConfig
    from fss_sat.errors import SolverError
    from fss_sat.models import enumerate_count

    try:
        circuit = compile_encoding(enc, config=CompileConfig(max_nodes=2_000_000, max_seconds=10.0))
        return int(count_models(circuit)), True
    except SolverError:
        n, capped = enumerate_count(enc, cap=cap)
        return n, not capped


def fmt_count(count: int, exact: bool, reachable: int | None) -> str:
    if not exact:
        return f">={count:,}"
    if reachable:
        return f"{count:,} ({count / reachable:.3g}x)"
    return f"{count:,}"


def row(label: str, dpath: Path, ppath: Path, args, work: Path) -> dict:
    from fss_sat import StateSpace, load_task
    from fss_sat.constraints.base import ConstraintConfig
    from fss_sat.encode import compile_task
    from fss_sat.errors import StateSpaceError

    r: dict = {"problem": label}
    f = fd_oracle.pddl_features(dpath.read_text(), ppath.read_text())
    used = [u for u in f["used"] if u != "typing"]
    r["pddl"] = f["class"] + (": " + ", ".join(used) if used else "") + (
        "; undeclared: " + " ".join(f["undeclared"]) if f["undeclared"] else "")
    sas = None
    try:
        sas, r["fd_s"] = timed(lambda: fd_oracle.translate(dpath, ppath, work / label.split()[0]), args.repeats)
        r["fd_s"] = f"{r['fd_s']:.2f}"
    except Exception as exc:  # FD refused the files
        r["fd_s"] = f"FD error: {short(exc, 60)}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            task, secs = timed(lambda: load_task(dpath, ppath), args.repeats)
        except Exception as exc:
            r["error"] = short(exc)
            return r
    r["ground_s"] = f"{secs:.3f}"
    r["atoms"] = f"{task.n_features:,}"
    r["actions"] = f"{len(task.actions):,}"
    space = None
    try:
        space = StateSpace.build(task, max_states=args.cap)
        n = len(space)
        r["reachable"] = f"{n:,}"
    except StateSpaceError:
        n = None
        r["reachable"] = f">{args.cap:,}"
    except Exception as exc:
        n = None
        r["reachable"] = f"error: {short(exc, 60)}"
    cfg = ConstraintConfig(cooc_max_states=args.cap)
    try:
        enc, secs = timed(lambda: compile_task(task, config=cfg), args.repeats)
        _, secs_si = timed(lambda: compile_task(task, rules="static,invariants"), args.repeats)
        r["compile_s"] = f"{secs:.3f} / {secs_si:.3f}"
        r["clauses"] = f"{len(enc.clauses):,}"
    except Exception as exc:
        r["compile_s"] = f"error: {short(exc, 60)}"
    if sas is not None:
        try:
            from pysat.solvers import Solver

            pairs = [(a, b) for a, b in fd_oracle.mutex_pairs(fd_oracle.fd_groups(sas)) if a in task.index and b in task.index]
            missed = []
            for rules in ("static,invariants,cycles", "static,invariants,cycles,h2"):
                lifted = compile_task(task, rules=rules)
                with Solver(name="m22", bootstrap_with=[list(c) for c in lifted.clauses]) as s:
                    missed.append(sum(1 for a, b in pairs if s.solve(assumptions=[lifted.var(a), lifted.var(b)])))
            r["fd_missed"] = f"{missed[0]} / {missed[1]} of {len(pairs)}"
        except Exception as exc:
            r["fd_missed"] = f"error: {short(exc, 60)}"
    cap = max(args.model_cap, (n or 0) + 1)
    for key, rules in () if args.generated else (("models_si", "static,invariants"), ("models_sic", "static,invariants,cooc"),
                       ("models_sih", "static,invariants,h2")):
        if rules.endswith("cooc") and space is None:
            r[key] = "– (no BFS)"
            continue
        try:
            enc = compile_task(task, rules=rules, config=cfg)
            r[key] = fmt_count(*model_count(enc, cap), n)
        except Exception as exc:
            r[key] = f"error: {short(exc, 60)}"
    return r


def markdown(r: dict) -> str:
    if "error" in r:
        return (f"| {r['problem']} | {r.get('pddl', '?')} | – | – | – | load_task failed: {r['error']} | – | – "
                f"| {r.get('fd_s', '–')} | – | – | – | – |")
    cols = ("pddl", "atoms", "actions", "reachable", "ground_s", "compile_s", "clauses", "fd_s", "fd_missed",
            "models_si", "models_sic", "models_sih")
    return "| " + " | ".join([r["problem"], *(str(r.get(c, "–")) for c in cols)]) + " |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="first problem of each domain, one run, BFS cap 20,000")
    ap.add_argument("--repeats", type=int, default=None, help="runs per timing (median); default 3, 1 with --quick")
    ap.add_argument("--cap", type=int, default=None, help="BFS state cap; default 200,000, 20,000 with --quick")
    ap.add_argument("--model-cap", type=int, default=100_000, help="enumeration cap when the diagram is too big")
    ap.add_argument("--only", nargs="*", default=[], help="domain names to run (default: all)")
    ap.add_argument("--generated", action="store_true", help="the large generated problems instead")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows as JSON")
    args = ap.parse_args()
    args.repeats = args.repeats or (1 if args.quick else 3)
    args.cap = args.cap or (20_000 if args.quick else 200_000)
    rows = []
    print(HEADER)
    print(RULE)
    with tempfile.TemporaryDirectory(prefix="bench-domains-") as tmp:
        todo = generated(Path(tmp) / "generated") if args.generated else problems(args.quick, args.only)
        for label, dpath, ppath in todo:
            try:
                r = row(label, dpath, ppath, args, Path(tmp))
            except Exception as exc:  # never let one domain stop the table
                r = {"problem": label, "pddl": "?", "error": short(exc)}
            rows.append(r)
            print(markdown(r), flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
