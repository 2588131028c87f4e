"""fss_sat's command line against Fast Downward's translator on the IPC development set
(tests/data/ipc_dev), as whole processes, side by side: one markdown row per problem.

Run: python benchmarks/bench_ipc.py [--manifest M.tsv] [--only REGEX] [--repeat 3] [--timeout 600] [--json OUT]

For each problem of the manifest (columns `dir`, `problem`, `domain`; paths relative to the
manifest's folder), one problem at a time and the three commands interleaved in each repeat:
- `fss-sat features D P` (stdout to /dev/null);
- `fss-sat compile D P -o tmp.wcnf` (the default rules);
- `python -m fast_downward.translate D P --sas-file tmp.sas` (FD's default options).
`fss-sat` is the script next to `sys.executable` (else `python -m fss_sat`), and FD runs under
`sys.executable`, so all three pay the same interpreter start-up. Times are medians of
`--repeat` runs; `timeout` or `exit N` where a run did not finish or failed (the failing run's
error is kept in the JSON rows).

Columns:
- features, ground actions: `load_task` in this process, once, not timed (`refused: ...`, the
  first 60 characters of the error, when it does not load);
- features s, compile s, FD s: the median wall times; compile/FD, features/FD their ratios;
- FD pairs missed: FD's mutex pairs (every finite-domain variable and mutex group of its SAS+
  task, translated once more untimed with `--keep-unimportant-variables`, as
  tests/test_ipc_dev.py does) between two fss_sat features that the hard clauses of the
  `tmp.wcnf` just written do not forbid (a pysat solver with assumptions), `of` all such pairs.
  Anything but 0 is a bug: FD's groups hold in every reachable state.

The summary gives the problems loaded out of all, and the median and worst compile/FD and
features/FD over the problems that loaded. Rows keep the manifest's order; nothing is random.
Progress goes to stderr.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import fd_oracle  # noqa: E402  (test-only oracle: FD's translator run as a subprocess)

DEFAULT_MANIFEST = ROOT / "tests" / "data" / "ipc_dev" / "MANIFEST.tsv"
HEADER = ("| problem | features | ground actions | features s | compile s | FD s | compile/FD | features/FD "
          "| FD pairs missed |")
RULE = "|---|---:|---:|---:|---:|---:|---:|---:|---:|"


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def fss_sat_command() -> list[str]:
    script = Path(sys.executable).parent / "fss-sat"
    return [str(script)] if script.is_file() else [sys.executable, "-m", "fss_sat"]


def read_manifest(path: Path) -> list[tuple[str, Path, Path]]:
    """(label `dir/problem`, domain path, problem path) per row, in file order."""
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    base = path.parent
    return [(f"{r['dir']}/{Path(r['problem']).stem}", base / r["dir"] / r["domain"], base / r["dir"] / r["problem"])
            for r in rows]


def run_timed(cmd: list[str], timeout: float, cwd: Path) -> tuple[float | None, str]:
    """(wall seconds or None, '' or why it failed) of one process, stdout discarded."""
    start = time.perf_counter()
    try:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}  # both sides use bytecode caches
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=timeout, cwd=cwd,
                           env=env)
    except subprocess.TimeoutExpired:
        return None, "timeout"
    elapsed = time.perf_counter() - start
    if r.returncode != 0:
        tail = r.stderr.strip().splitlines()[-1:] or [""]
        return None, f"exit {r.returncode}: {tail[0][:200]}"
    return elapsed, ""


class WcnfHard:
    """The hard clauses of a WCNF file that `fss-sat compile` wrote, with its `c var N atom`
    map: the `.clauses` / `.var(atom)` that `fd_oracle.missed_pairs` reads."""

    def __init__(self, path: Path) -> None:
        self.index: dict[str, int] = {}
        self.clauses: list[list[int]] = []
        top = None
        for line in path.read_text().splitlines():
            tok = line.split()
            if not tok:
                continue
            if tok[0] == "c":
                if len(tok) >= 4 and tok[1] == "var":
                    self.index[tok[3]] = int(tok[2])
            elif tok[0] == "p":  # pre-2022 format: p wcnf VARS CLAUSES TOP
                top = int(tok[4]) if len(tok) > 4 else None
            elif tok[0] == "h":
                self.clauses.append([int(x) for x in tok[1:-1]])
            elif top is not None and int(tok[0]) >= top:
                self.clauses.append([int(x) for x in tok[1:-1]])

    def var(self, atom: str) -> int:
        return self.index[atom]


def short(exc: BaseException | str, n: int = 60) -> str:
    text = " ".join(str(exc).split()).replace("|", "/")
    return text[:n]


def ratio(a: float | None, b: float | None) -> float | None:
    return a / b if a is not None and b else None


def bench(label: str, dpath: Path, ppath: Path, args, work: Path) -> dict:
    from fss_sat import load_task

    r: dict = {"problem": label, "domain_file": str(dpath), "problem_file": str(ppath)}
    log(f"{label}: loading in-process (not timed)")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            task = load_task(dpath, ppath)
        r["loaded"] = True
        r["features"] = task.n_features
        r["ground_actions"] = len(task.actions)
    except Exception as exc:  # noqa: BLE001  (the row reports any refusal)
        task = None
        r["loaded"] = False
        r["refused"] = str(exc)
        r["refused_type"] = type(exc).__name__
    wcnf, sas = work / "tmp.wcnf", work / "tmp.sas"
    fss = fss_sat_command()
    commands = {
        "features": [*fss, "features", str(dpath), str(ppath)],
        "compile": [*fss, "compile", str(dpath), str(ppath), "-o", str(wcnf)],
        "fd": [sys.executable, "-m", "fast_downward.translate", str(dpath), str(ppath), "--sas-file", str(sas)],
    }
    times: dict[str, list[float]] = {k: [] for k in commands}
    for rep in range(args.repeat):
        for key, cmd in commands.items():
            log(f"{label}: {key} run {rep + 1}/{args.repeat}")
            secs, err = run_timed(cmd, args.timeout, work)
            if secs is None:
                r[f"{key}_error"] = err
            else:
                times[key].append(secs)
    for key in commands:
        # a command that failed once is reported failed (its other times would flatter it)
        r[f"{key}_s"] = statistics.median(times[key]) if times[key] and f"{key}_error" not in r else None
    r["compile_over_fd"] = ratio(r["compile_s"], r["fd_s"])
    r["features_over_fd"] = ratio(r["features_s"], r["fd_s"])
    if task is not None and r["compile_s"] is not None:
        log(f"{label}: FD mutex pairs (untimed translation, unimportant variables kept)")
        try:
            fd = fd_oracle.translate(dpath, ppath, work / "pairs")
            hard = WcnfHard(wcnf)
            pairs = [(a, b) for a, b in fd_oracle.mutex_pairs(fd_oracle.fd_groups(fd))
                     if a in hard.index and b in hard.index]
            missed = fd_oracle.missed_pairs(hard, pairs)
            r["fd_pairs"] = len(pairs)
            r["fd_pairs_missed"] = len(missed)
            r["fd_pairs_missed_examples"] = [list(p) for p in missed[:10]]
        except Exception as exc:  # noqa: BLE001
            r["fd_pairs_error"] = f"{type(exc).__name__}: {short(exc, 300)}"
    return r


def cell_time(r: dict, key: str) -> str:
    if r.get(f"{key}_s") is not None:
        return f"{r[f'{key}_s']:.2f}"
    err = r.get(f"{key}_error", "")
    return "timeout" if err == "timeout" else (err.split(":")[0] or "–")


def markdown(r: dict) -> str:
    if r["loaded"]:
        feats, acts = f"{r['features']:,}", f"{r['ground_actions']:,}"
    else:
        feats, acts = f"refused: {short(r['refused'])}", "–"
    cr = f"{r['compile_over_fd']:.2f}" if r["compile_over_fd"] is not None else "–"
    fr = f"{r['features_over_fd']:.2f}" if r["features_over_fd"] is not None else "–"
    if "fd_pairs" in r:
        pairs = f"{r['fd_pairs_missed']} of {r['fd_pairs']:,}"
    elif "fd_pairs_error" in r:
        pairs = f"error: {short(r['fd_pairs_error'])}"
    else:
        pairs = "–"
    cells = [r["problem"], feats, acts, cell_time(r, "features"), cell_time(r, "compile"), cell_time(r, "fd"), cr, fr, pairs]
    return "| " + " | ".join(cells) + " |"


def summary(rows: list[dict]) -> list[str]:
    loaded = [r for r in rows if r["loaded"]]
    out = [f"loaded: {len(loaded)} / {len(rows)}"]
    for key, name in (("compile_over_fd", "compile/FD"), ("features_over_fd", "features/FD")):
        vals = [r[key] for r in loaded if r[key] is not None]
        if vals:
            worst = max(loaded, key=lambda r: -1 if r[key] is None else r[key])
            out.append(f"{name}: median {statistics.median(vals):.2f}, worst {max(vals):.2f} ({worst['problem']}) "
                       f"over {len(vals)} problems")
        else:
            out.append(f"{name}: – (no loaded problem with both times)")
    missed = [r for r in loaded if r.get("fd_pairs_missed")]
    out.append(f"FD pairs missed: {sum(r['fd_pairs_missed'] for r in missed)} in {len(missed)} problems"
               + (f" ({', '.join(r['problem'] for r in missed)})" if missed else ""))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--manifest", type=Path, default=DEFAULT_MANIFEST, help="TSV with columns dir, problem, domain")
    ap.add_argument("--only", default=None, metavar="REGEX", help="problems whose `dir/problem` matches (re.search)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each command per problem (median)")
    ap.add_argument("--timeout", type=float, default=600.0, metavar="S", help="seconds per run of a command")
    ap.add_argument("--json", type=Path, default=None, metavar="OUT", help="write the rows as JSON")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")
    problems = read_manifest(args.manifest)
    if args.only:
        pattern = re.compile(args.only)
        problems = [p for p in problems if pattern.search(p[0])]
    if not problems:
        ap.error("no problem matches")
    print(HEADER)
    print(RULE, flush=True)
    rows = []
    work = Path(tempfile.mkdtemp(prefix="fss-bench-ipc-"))
    try:
        for k, (label, dpath, ppath) in enumerate(problems, 1):
            log(f"[{k}/{len(problems)}] {label}")
            r = bench(label, dpath.resolve(), ppath.resolve(), args, work)
            rows.append(r)
            print(markdown(r), flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print()
    for line in summary(rows):
        print(f"- {line}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
        log(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
