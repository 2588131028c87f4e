"""The package's imports follow the layering of ../shared/DESIGN.md and form no circle.

`domain → statespace → constraints → encode → solve / compiled → samplers → temporal →
evaluation / debug → cli`, with `errors` and `features` below everything. Every `import` in
every module counts, function-level ones included (a lazy import is still a dependency);
only `if TYPE_CHECKING:` blocks are left out. The walk uses `ast`, so nothing is imported.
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
    "solve": 9,
    "compiled": 9,
    "samplers": 11,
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


def _imports(module: str, path: Path) -> list[tuple[str, int]]:
    """(imported fss_sat module, line) for every import outside `if TYPE_CHECKING:`."""
    tree = ast.parse(path.read_text(), filename=str(path))
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
            skip.update(id(n) for stmt in node.body for n in ast.walk(stmt))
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


def test_no_import_goes_up_the_layering():
    wrong = []
    for module, edges in _graph().items():
        src = _room(module)
        for target, line in edges:
            dst = _room(target)
            if src == dst or dst == "__init__" and src == "__main__":
                continue
            if dst == "__init__" or RANKS[dst] > RANKS[src] or (src, dst) in SIBLINGS or (dst, src) in SIBLINGS:
                wrong.append(f"{MODULES[module].relative_to(PACKAGE.parent)}:{line}: {module} imports {target}")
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
