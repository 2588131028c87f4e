"""One solver boundary (issue 25): only `fss_sat/solve/` drives a solver.

Every SAT, MaxSAT, MUS/MCS and CP-SAT call goes through `fss_sat.solve`; every other module
(samplers included) imports its solving from there. The scan reads each module's source with
`ast`, so nothing is imported: an import of a solver module (`pysat.solvers`,
`pysat.examples.*`, `ortools`), or a use of a solver class by name (`Solver`, `RC2`, `OptUx`,
`FM`, `LBX`, `MCSls`, `CpSolver`, `cp_model`, ...), outside `fss_sat/solve/` fails with its
file and line. Formula and encoding helpers (`pysat.formula`, `pysat.card`) are not solvers.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "fss_sat"
BOUNDARY = PACKAGE / "solve"

SOLVER_MODULES = ("pysat.solvers", "pysat.examples", "ortools")
SOLVER_NAMES = frozenset({
    # python-sat: the generic front end, its named solvers, and the MaxSAT / MUS / MCS tools
    "Solver", "SolverNames", "Minisat22", "MinisatGH", "Glucose3", "Glucose4", "Glucose42",
    "Cadical103", "Cadical153", "Cadical195", "Lingeling", "MapleChrono", "MapleCM", "Maplesat",
    "Mergesat3", "Minicard", "CryptoMinisat",
    "RC2", "RC2Stratified", "OptUx", "FM", "LBX", "MCSls", "MUSX", "OLL", "LSU",
    # OR-Tools CP-SAT
    "cp_model", "CpSolver", "CpModel",
})


def _is_solver_module(name: str) -> bool:
    return any(name == m or name.startswith(m + ".") for m in SOLVER_MODULES)


def solver_uses(source: str, filename: str = "<string>") -> list[tuple[int, str]]:
    """(line, what) for each solver import or solver name the source uses."""
    out: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source, filename=filename)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, f"import {a.name}") for a in node.names if _is_solver_module(a.name)]
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names = [f"{node.module}.{a.name}" for a in node.names]
            if _is_solver_module(node.module) or any(_is_solver_module(n) for n in names):
                out.append((node.lineno, f"from {node.module} import {', '.join(a.name for a in node.names)}"))
        elif isinstance(node, ast.Name) and node.id in SOLVER_NAMES:
            out.append((node.lineno, node.id))
        elif isinstance(node, ast.Attribute) and node.attr in SOLVER_NAMES:
            out.append((node.lineno, f".{node.attr}"))
    return sorted(set(out))


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def test_no_solver_outside_the_solve_room():
    wrong = []
    for path in _modules():
        if path.is_relative_to(BOUNDARY):
            continue
        for line, what in solver_uses(path.read_text(), str(path)):
            wrong.append(f"{path.relative_to(PACKAGE.parent)}:{line}: {what}")
    assert wrong == [], "solver use outside fss_sat/solve/:\n" + "\n".join(wrong)


def test_samplers_take_their_solving_from_the_solve_room():
    """Samplers import no solver of their own: what they solve with comes from `fss_sat.solve`."""
    samplers = [p for p in _modules() if p.is_relative_to(PACKAGE / "samplers")]
    assert samplers
    wrong = [f"{p.relative_to(PACKAGE.parent)}:{line}: {what}" for p in samplers
             for line, what in solver_uses(p.read_text(), str(p))]
    assert wrong == []


def test_the_scan_sees_solvers():
    """The oracle itself: it flags the forms a solver use takes, and the solve room is seen using them."""
    src = (
        "from pysat.solvers import Solver\n"
        "import pysat.examples.optux\n"
        "from pysat import solvers\n"
        "from ortools.sat.python import cp_model\n"
        "def f(w):\n"
        "    with Solver(name='m22') as s:\n"
        "        return pysat.examples.optux.OptUx(w), cp_model.CpSolver()\n"
        "from pysat.formula import WCNF\n"
        "from pysat.card import CardEnc\n"
    )
    lines = {line for line, _ in solver_uses(src)}
    assert lines == {1, 2, 3, 4, 6, 7}
    inside = {p.name for p in _modules() if p.is_relative_to(BOUNDARY) and solver_uses(p.read_text(), str(p))}
    assert {"sat.py", "rc2.py", "cpsat.py"} <= inside


# ------------------------------------------------ the boundary's SAT primitives, against brute force

CLAUSES = [(1, 2), (-1, 3), (-2, -3), (3, 4, -5)]


def _brute(clauses, n):
    import itertools

    rows = [bits for bits in itertools.product((False, True), repeat=n)
            if all(any(bits[abs(l) - 1] == (l > 0) for l in c) for c in clauses)]
    return rows


def test_sessions_and_models_agree_with_brute_force():
    from fss_sat.solve import SatSession, backbone, iter_models, satisfiable

    models = _brute(CLAUSES, 5)
    assert satisfiable(CLAUSES) and not satisfiable(CLAUSES, [-1, -2])
    projected = {tuple(bool(x) for x in r) for r in iter_models(CLAUSES, 3)}
    assert projected == {m[:3] for m in models}
    assert len(list(iter_models(CLAUSES, 3, cap=1))) == 1
    dead, const = backbone(CLAUSES + [(1,)], 5)
    sure = [m for m in models if m[0]]
    assert [not any(m[i] for m in sure) for i in range(5)] == dead.tolist()
    assert [all(m[i] for m in sure) for i in range(5)] == const.tolist()
    assert backbone([(1,), (-1,)], 1) is None
    with SatSession(CLAUSES, n_vars=5) as s:
        assert not s.solve_with([[-3]], [1])  # 1 -> 3
        assert s.solve([1])  # the temporary clause is gone
        assert s.top > 5 and s.new_var() == s.top
        row = s.model_row(5)
        assert row is not None and tuple(row.tolist()) in models


def test_smallest_mus_of_clause_groups():
    from fss_sat.solve import guard_groups, smallest_mus

    # group 0: 1 -> 2; group 1: 2 -> 3; group 2: not 3 or 4 (irrelevant); state: 1, not 3, 4
    groups = [[(-1, 2)], [(-2, 3)], [(-3, 4)]]
    guarded, selectors = guard_groups(groups, top=4)
    assert selectors == [[5], [6], [7]] and guarded[0] == [-1, 2, -5]
    state = [[1], [-3], [4]]
    assert smallest_mus(guarded, [*selectors, *state]) == (0, 1, 3, 4)
    assert smallest_mus(guarded, [*selectors, [1], [3]]) == ()
