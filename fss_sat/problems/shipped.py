"""The shipped file set: ``shipped_files``, ``write_all`` and ``generated_task``.

``shipped_files`` names every PDDL file checked in under ``domains/`` with its
generated text; ``generated_task`` writes and loads sizes beyond the shipped ones.
"""

from __future__ import annotations

import pathlib

from fss_sat.problems.blocksworld import blocksworld_domain, blocksworld_problem
from fss_sat.problems.containers import containers_domain, containers_problem
from fss_sat.problems.gripper import gripper_domain, gripper_problem
from fss_sat.problems.hanoi import hanoi_domain, hanoi_problem
from fss_sat.problems.realrobot import realrobot_domain, realrobot_problem
from fss_sat.problems.tables import tables_domain, tables_problem


def shipped_files() -> dict[str, str]:
    """Return every shipped file as ``{relative path: PDDL text}``, in a fixed order."""
    files: dict[str, str] = {}

    files["blocksworld/domain.pddl"] = blocksworld_domain()
    for n in range(2, 9):
        files[f"blocksworld/p{n:02d}.pddl"] = blocksworld_problem(n)

    files["tables/domain.pddl"] = tables_domain()
    for k, (i, t) in enumerate([(3, 3), (4, 3), (5, 4), (6, 5), (8, 6)], start=1):
        files[f"tables/p{k:02d}.pddl"] = tables_problem(i, t)

    files["realrobot/domain.pddl"] = realrobot_domain()
    for k, (i, s) in enumerate([(3, 3), (4, 4), (6, 4)], start=1):
        files[f"realrobot/p{k:02d}.pddl"] = realrobot_problem(i, s)

    files["gripper/domain.pddl"] = gripper_domain()
    for k, b in enumerate([2, 4, 6], start=1):
        files[f"gripper/p{k:02d}.pddl"] = gripper_problem(b)

    files["hanoi/domain.pddl"] = hanoi_domain()
    for n in (3, 4, 5):
        files[f"hanoi/p{n:02d}.pddl"] = hanoi_problem(n)

    files["containers/domain.pddl"] = containers_domain()
    for n in (3, 4, 5):
        files[f"containers/p{n:02d}.pddl"] = containers_problem(n)

    return files


def write_all(root: pathlib.Path) -> list[pathlib.Path]:
    """Write every shipped file under ``root`` (e.g. the repo's ``domains/``).

    Returns the written paths in order.
    """
    root = pathlib.Path(root)
    written: list[pathlib.Path] = []
    for rel, text in shipped_files().items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written


_GENERATORS = {
    "blocksworld": (blocksworld_domain, blocksworld_problem),
    "tables": (tables_domain, tables_problem),
    "realrobot": (realrobot_domain, realrobot_problem),
    "gripper": (gripper_domain, gripper_problem),
    "hanoi": (hanoi_domain, hanoi_problem),
    "containers": (containers_domain, containers_problem),
}


def generated_task(domain: str, *size: int, root: pathlib.Path | None = None):
    """Write a generated problem of `domain` at `size` to `root` (a temp dir by default) and load it.

    Benchmarks use this for sizes beyond the shipped problems (e.g. blocksworld 30, tables 20x10).
    """
    import tempfile

    from fss_sat.domain import load_task

    if domain not in _GENERATORS:
        raise ValueError(f"unknown generated domain '{domain}': choose from {', '.join(_GENERATORS)}")
    make_domain, make_problem = _GENERATORS[domain]
    base = pathlib.Path(root) if root is not None else pathlib.Path(tempfile.mkdtemp(prefix="fss_sat_"))
    base.mkdir(parents=True, exist_ok=True)
    tag = "x".join(str(s) for s in size)
    dpath, ppath = base / f"{domain}-domain.pddl", base / f"{domain}-{tag}.pddl"
    dpath.write_text(make_domain())
    ppath.write_text(make_problem(*size))
    return load_task(dpath, ppath)
