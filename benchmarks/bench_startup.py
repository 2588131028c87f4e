"""Start-up time of `import fss_sat` and of short `fss-sat` commands, against `import numpy`.

Every command runs in a fresh interpreter, N times, interleaved (one run of each command per
round, in a fixed order), so the machine's background load hits all of them alike. Prints a
markdown table of the median wall time and its ratio to `python -c "import numpy"`.

Run: python benchmarks/bench_startup.py [--runs 15] [--problem tables p01]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time


def commands(domain: str, problem: str) -> list[tuple[str, list[str]]]:
    py = sys.executable
    cli = shutil.which("fss-sat")
    fss = [cli] if cli else [py, "-m", "fss_sat"]  # the entry point when installed
    return [
        ('python -c "import numpy"', [py, "-c", "import numpy"]),
        ('python -c "import fss_sat"', [py, "-c", "import fss_sat"]),
        ("fss-sat --help", [*fss, "--help"]),
        (f"fss-sat features {domain} {problem}", [*fss, "features", domain, problem]),
    ]


def time_once(argv: list[str]) -> float:
    t0 = time.perf_counter()
    res = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=os.environ.copy())
    dt = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"`{' '.join(argv)}` exited {res.returncode}: {res.stderr.decode(errors='replace').strip()}")
    return dt


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=15, help="runs of each command (default %(default)s)")
    ap.add_argument("--problem", nargs=2, default=("tables", "p01"), metavar=("DOMAIN", "PROBLEM"))
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    cmds = commands(*args.problem)
    for _, c in cmds:  # warm the file cache and byte-code once, untimed
        time_once(c)
    times: dict[str, list[float]] = {name: [] for name, _ in cmds}
    for _ in range(args.runs):
        for name, c in cmds:
            times[name].append(time_once(c))
    base = statistics.median(times[cmds[0][0]])
    print(f"Median of {args.runs} interleaved runs each, Python {sys.version.split()[0]}, {os.cpu_count()} CPUs.\n")
    print("| command | median (s) | min (s) | × `import numpy` |")
    print("|---|---:|---:|---:|")
    for name, _ in cmds:
        med = statistics.median(times[name])
        print(f"| `{name}` | {med:.3f} | {min(times[name]):.3f} | {med / base:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
