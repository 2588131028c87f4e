"""The domains that ship with fss_sat, found by name wherever the package is installed.

The repository's top-level `domains/` and `encodings/` folders are installed as the package
data `fss_sat.domains` and `fss_sat.encodings` (see `pyproject.toml`), so
`load_task("tables", "p01")` works from a checkout, an editable install or a wheel.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from fss_sat.errors import InputError


@dataclass(frozen=True, slots=True)
class ShippedDomain:
    """One shipped domain: its name, its problem names (`p01`, ...) and its folder."""

    name: str
    problems: tuple[str, ...]
    path: Path

    @property
    def domain_file(self) -> Path:
        return self.path / "domain.pddl"

    def problem_file(self, problem: str) -> Path:
        return self.path / f"{problem}.pddl"


def _data_root(name: str) -> Path:
    """The installed data package `fss_sat.<name>`, or the checkout's top-level `<name>/`.

    The second case is a source tree used without any install (`python -m pytest` from a
    checkout puts the source `fss_sat/` first on the path, where the mapping does not exist).
    """
    from importlib.resources import files  # only when a shipped name is looked up

    try:
        return Path(str(files(f"fss_sat.{name}")))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[1] / name


def domains_root() -> Path:
    """Folder holding the shipped `<name>/domain.pddl` and `<name>/pNN.pddl` files."""
    return _data_root("domains")


def encodings_root() -> Path:
    """Folder holding the shipped `<name>/pNN.wcnf` golden encodings."""
    return _data_root("encodings")


def list_domains() -> tuple[ShippedDomain, ...]:
    """Every shipped domain with its problems, sorted by name."""
    root = domains_root()
    out = []
    for d in sorted(p for p in root.iterdir() if (p / "domain.pddl").is_file()):
        problems = tuple(sorted(f.stem for f in d.glob("p*.pddl")))
        out.append(ShippedDomain(d.name, problems, d))
    return tuple(out)


def shipped_domain(name: str) -> ShippedDomain:
    """The shipped domain called `name`; `InputError` listing the known names otherwise."""
    doms = list_domains()
    for d in doms:
        if d.name == name.lower():
            return d
    shown = name if len(name) <= 60 else name[:57] + "..."
    raise InputError(f"unknown domain '{shown}': not a file and not a shipped domain ({', '.join(d.name for d in doms)})")


def is_file(path: str | Path) -> bool:
    """`Path.is_file` that answers False for strings no file system accepts (too long, NUL)."""
    try:
        return Path(path).is_file()
    except (OSError, ValueError):
        return False


def looks_like_name(arg: str | Path) -> bool:
    """True for a bare name such as `tables` or `p01`: no folder part and no `.pddl` suffix."""
    s = str(arg)
    return bool(s) and "/" not in s and "\\" not in s and not s.lower().endswith(".pddl") and "(" not in s


def resolve_task_paths(domain: str | Path, problem: str | Path) -> tuple[str, str]:
    """Paths for a domain/problem pair given as files or as shipped names (`tables`, `p01`).

    Existing files win; a bare name that is not a file is looked up among the shipped
    domains. Anything else is returned unchanged, so a missing file keeps its own error.
    """
    d, p = str(domain), str(problem)
    if is_file(d) or not looks_like_name(d):
        return d, p
    dom = shipped_domain(d)
    if is_file(p) or not looks_like_name(p):
        return str(dom.domain_file), p
    if p.lower() not in dom.problems:
        raise InputError(f"unknown problem '{p}' for shipped domain '{dom.name}' ({', '.join(dom.problems)})")
    return str(dom.domain_file), str(dom.problem_file(p.lower()))
