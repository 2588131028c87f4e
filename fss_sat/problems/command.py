"""The ``python -m fss_sat.problems --out DIR`` command: write the shipped files under DIR."""

from __future__ import annotations

import pathlib
from collections.abc import Sequence

from fss_sat.problems.shipped import write_all


def main(argv: Sequence[str] | None = None) -> int:
    """`python -m fss_sat.problems --out DIR`: write every shipped PDDL file under DIR, and nowhere else.

    From a checkout, `--out domains` regenerates the checked-in files. Bad usage or an
    unwritable DIR prints one `error: ...` line and returns 2.
    """
    import argparse
    import sys

    class _Parser(argparse.ArgumentParser):
        def error(self, message: str) -> None:  # one line and status 2, like fss-sat
            sys.stderr.write(f"error: {message}\n")
            raise SystemExit(2)

    parser = _Parser(prog="python -m fss_sat.problems", description="Write the shipped PDDL files under DIR.")
    parser.add_argument("--out", metavar="DIR", help="folder to write <domain>/domain.pddl and <domain>/pNN.pddl into")
    args = parser.parse_args(argv)
    if not args.out:
        sys.stderr.write("error: --out DIR is required (e.g. --out domains in a checkout)\n")
        return 2
    out = pathlib.Path(args.out)
    if out.exists() and not out.is_dir():
        sys.stderr.write(f"error: {out}: not a directory\n")
        return 2
    try:
        written = write_all(out)
    except OSError as exc:
        sys.stderr.write(f"error: {out}: cannot write ({exc.strerror or exc})\n")
        return 2
    sys.stdout.write(f"wrote {len(written)} files under {out}\n")
    return 0
