"""Entry point of ``python -m fss_sat.problems --out DIR`` (see ``fss_sat.problems.command``)."""

from fss_sat.problems.command import main

if __name__ == "__main__":
    raise SystemExit(main())
