"""Load a PDDL domain and problem and ground them into a `Task`.

Supported: STRIPS with `:typing` (type hierarchies and `either`), constants, negative
preconditions and equality, and ADL: `forall`, `exists`, `or`, `imply` and negated formulas
in preconditions, effect conditions and goals, `forall`/`when` effects, and stratified
`:derived` predicates (normal form: `fss_sat.domain.normalise`, `lift`; grounding:
`instantiate`, `derived`). Numeric fluents, durative actions and non-deterministic or
probabilistic effects raise `PddlError` naming the construct and FILE:LINE:COL. Action costs
(`total-cost`, static cost functions, `increase`, the metric) are read as Fast Downward reads
them (`fss_sat.domain.costs`) onto `GroundAction.cost`.

`load_task` is a thin driver in the manner of Fast Downward's `pddl_to_sas`: one call per stage
(`fss_sat.domain.stages`), each under a timer, passing one frozen `LoadContext`; the seconds per
stage are `Task.timings`.

The `pddl` package keeps declarations in frozensets, so declaration order (which fixes the
canonical feature order) and source positions (for error messages) are read from the parse
tree (see `fss_sat.domain.parse`; `:init` and goal atoms: `fss_sat.domain.facts`).
"""

from __future__ import annotations

import time
from pathlib import Path

from fss_sat.domain import stages
from fss_sat.domain.stages import LoadContext, pddl_text
from fss_sat.domain.task import Task

__all__ = ["load_task", "pddl_text"]

_STAGES = (stages.read, stages.parse, stages.declare, stages.lift, stages.facts, stages.ground)


def load_task(domain: str | Path, problem: str | Path, *, strict: bool = False, reachable_only: bool = True) -> Task:
    """Parse a domain and a problem with the `pddl` package and ground them.

    Each of `domain` and `problem` is a file path, PDDL text (a `str` starting with `(` or
    `;`, or spanning lines, as s3e and unified-planning accept) or a shipped name:
    `load_task("tables", "p01")` (see `fss_sat.shipped`).

    PDDL is case-insensitive: keywords and names are read in lower case (`(AND ...)` as in
    IPC-2000 files). Read leniently, each with one `PddlWarning` per file: a construct whose
    `:requirements` flag is missing (Fast Downward and unified-planning accept it; a problem
    also has its domain's flags), domain sections (`:requirements`, `:types`, `:constants`,
    `:predicates`, `:functions`) in any order (as Fast Downward) and problem sections in any
    order (which both refuse), names that start with a digit (as Fast Downward; every name
    fss_sat shows is the source's) and a type declared twice in `:types` (read as Fast Downward
    does, see `fss_sat.domain.parse`). `strict=True` refuses each of these instead, with the
    `pddl` package's own message where it has one (`fss_sat.domain.parse`).

    `Task.timings` holds the seconds of each stage (read, parse, declare, lift, facts, ground,
    assemble), in that order.

    Raises `InputError` for missing files, `PddlError` for malformed or unsupported PDDL and
    `GroundingError` when the problem does not fit the domain. Messages name the file (or
    `<domain string>`) with line and column.
    """
    ctx = LoadContext(domain, problem, strict=strict, reachable_only=reachable_only)
    timings: dict[str, float] = {}
    for stage in _STAGES:
        start = time.perf_counter()
        ctx = stage(ctx)
        timings[stage.__name__] = time.perf_counter() - start
    start = time.perf_counter()
    task = stages.assemble(ctx, timings)
    timings["assemble"] = time.perf_counter() - start  # the dict the task holds
    return task
