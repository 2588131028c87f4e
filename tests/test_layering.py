"""The package's imports follow the layering of ../shared/DESIGN.md and form no circle.

`domain → statespace → constraints → encode → solve / compiled → samplers → temporal →
evaluation / debug → cli`, with `errors` and `features` below everything. Every `import` in
every module counts, function-level ones included (a lazy import is still a dependency);
only `if TYPE_CHECKING:` blocks are left out. The walk uses `ast`, so nothing is imported.

A module may have a rank of its own below its room's (`"solve.sat"`: the solver primitives,
which the constraint stages prove with). It is a unit of its own: it may import only what
ranks at or below it, its room's other modules rank as the room, and its room's `__init__`
must import nothing at module level that ranks above it (importing the module runs it).
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "fss_sat"

# rank of each room: a module may import only rooms of a lower or equal rank (equal = same
# room, or two rooms at the same level that must not import each other, see SIBLINGS)
RANKS: dict[str, int] = {
    "errors": 0,
    "features": 1,
    "shipped": 2,
    "domain": 3,
    "problems": 3,
    "packed": 4,  # packed state rows and action masks
    "bfs": 4,  # the BFS engines over them
    "statespace": 4,
    "io": 5,
    "constraints": 6,
    "encode": 7,
    "models": 8,
    "solve.sat": 5,  # the solver primitives (SAT sessions, MUS): errors and pysat only
    "solve": 9,
    "compiled": 9,
    "samplers": 11,
    "querying": 11,  # active querying: the compiled circuit and the samplers' log-odds
    "adapters": 12,
    "planning": 12,
    "scenes": 12,  # rendering and the image estimator: domain, features and errors only
    "temporal": 13,
    "evaluation": 15,
    "debug": 15,
    "demo": 16,
    "cli": 17,
    "__main__": 18,
    "__init__": 18,  # the public facade re-exports everything (lazily)
}
SIBLINGS = [("solve", "compiled"), ("debug", "evaluation")]


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(module: str, path: Path, *, top_level: bool = False) -> list[tuple[str, int]]:
    """(imported fss_sat module, line) for every import outside `if TYPE_CHECKING:`;
    `top_level`: only those the module runs when imported (none in a function or class body)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
            skip.update(id(n) for stmt in node.body for n in ast.walk(stmt))
        elif top_level and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
            skip.update(id(n) for n in ast.walk(node))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names if a.name.split(".")[0] == "fss_sat"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            if name.split(".")[0] == "fss_sat":  # `from pkg import submodule` names the submodule only
                subs = [f"{name}.{a.name}" for a in node.names if f"{name}.{a.name}" in MODULES]
                out += [(s, node.lineno) for s in subs]
                if len(subs) < len(node.names):
                    out.append((name, node.lineno))
    return out


MODULES = _modules()


def _room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _unit(module: str) -> str:
    """The key of RANKS that ranks `module`: its own (`solve.sat`, or a package below it), else its room."""
    parts = module.split(".")[1:]
    for k in range(len(parts), 1, -1):
        if ".".join(parts[:k]) in RANKS:
            return ".".join(parts[:k])
    return _room(module)


def _resolve(name: str) -> str | None:
    """The package module an import names (`fss_sat.domain.Task` → `fss_sat.domain`)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _graph() -> dict[str, list[tuple[str, int]]]:
    graph: dict[str, list[tuple[str, int]]] = {}
    for module, path in MODULES.items():
        edges = []
        for name, line in _imports(module, path):
            target = _resolve(name)
            if target and target != module:
                edges.append((target, line))
        graph[module] = edges
    return graph


def test_every_room_has_a_rank():
    rooms = sorted({_room(m) for m in MODULES})
    assert [r for r in rooms if r not in RANKS] == []


def test_every_own_rank_names_a_module_below_its_room():
    own = [k for k in RANKS if "." in k]
    assert own, "no module has a rank of its own"
    for key in own:
        assert f"fss_sat.{key}" in MODULES, key
        assert RANKS[key] < RANKS[key.split(".")[0]], key


def test_no_import_goes_up_the_layering():
    wrong = []
    for module, edges in _graph().items():
        src = _unit(module)
        for target, line in edges:
            dst = _unit(target)
            if src == dst or dst == "__init__" and src == "__main__":
                continue
            if dst == "__init__" or RANKS[dst] > RANKS[src] or (src, dst) in SIBLINGS or (dst, src) in SIBLINGS:
                wrong.append(f"{MODULES[module].relative_to(PACKAGE.parent)}:{line}: {module} imports {target}")
    assert wrong == []


def test_a_module_ranked_below_its_room_loads_nothing_above_it():
    """Importing `fss_sat.solve.sat` runs `fss_sat/solve/__init__.py` first: that must load
    nothing ranked above `solve.sat` (the room's names load lazily)."""
    wrong = []
    for key in (k for k in RANKS if "." in k):
        parts = key.split(".")
        for k in range(1, len(parts)):
            pkg = "fss_sat." + ".".join(parts[:k])
            for name, line in _imports(pkg, MODULES[pkg], top_level=True):
                target = _resolve(name)
                if target and target != pkg and RANKS[_unit(target)] > RANKS[key]:
                    wrong.append(f"{MODULES[pkg].relative_to(PACKAGE.parent)}:{line}: {pkg} loads {target} above {key}")
    assert wrong == []


def test_no_import_circle():
    graph = {m: sorted({t for t, _ in edges}) for m, edges in _graph().items()}
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in graph.get(node, []):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
    assert cycles == []


def test_the_walker_sees_known_edges():
    """The oracle itself: a few imports that must be found, so the tests above cannot pass empty."""
    graph = _graph()
    assert ("fss_sat.domain.load" in {t for t, _ in graph["fss_sat.domain"]})
    assert "fss_sat.domain" in {t for t, _ in graph["fss_sat.statespace"]}
    assert "fss_sat.errors" in {t for t, _ in graph["fss_sat.features"]}
    assert "fss_sat.solve.sat" in {t for t, _ in graph["fss_sat.constraints.cycles"]}
    assert _unit("fss_sat.solve.sat") == "solve.sat" and _unit("fss_sat.solve.rc2") == _unit("fss_sat.solve") == "solve"


# the parsing stage: the only modules that import Lark (everything after it reads fss_sat.domain.ast)
PARSING_STAGE = {"fss_sat.domain.parse", "fss_sat.domain.parse_errors", "fss_sat.domain.transformers"}


def test_only_the_parsing_stage_imports_lark():
    seen = set()
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            if any(n.split(".")[0] == "lark" for n in names):
                seen.add(module)
    assert seen and seen <= PARSING_STAGE, sorted(seen - PARSING_STAGE)


def test_load_task_is_a_thin_driver():
    """`load_task` stays a driver over `fss_sat.domain.stages` (issue: under 60 lines)."""
    tree = ast.parse(MODULES["fss_sat.domain.load"].read_text())
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "load_task")
    assert fn.end_lineno - fn.lineno + 1 < 60
