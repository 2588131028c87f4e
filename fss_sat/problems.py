"""PDDL domain and problem generators for the benchmark domains shipped in ``domains/``.

Every function is pure and deterministic: it returns PDDL text as a ``str``.
Only STRIPS with ``:typing``, ``:negative-preconditions`` and ``:equality`` is used.
``write_all`` writes every shipped file under a given root directory, and
``python -m fss_sat.problems --out DIR`` does so from the shell (only under DIR).
"""

from __future__ import annotations

import pathlib
import string
from collections.abc import Iterable, Sequence

__all__ = [
    "blocksworld_domain",
    "blocksworld_problem",
    "tables_domain",
    "tables_problem",
    "realrobot_domain",
    "realrobot_problem",
    "gripper_domain",
    "gripper_problem",
    "hanoi_domain",
    "hanoi_problem",
    "containers_domain",
    "containers_problem",
    "TABLES_ITEMS",
    "TABLES_TABLES",
    "REALROBOT_ITEMS",
    "REALROBOT_COLORS",
    "shipped_files",
    "write_all",
]

# --------------------------------------------------------------------------
# Object name pools
# --------------------------------------------------------------------------

TABLES_ITEMS: tuple[str, ...] = (
    "milk-carton", "green-bottle", "red-apple", "cereal-box", "coffee-mug",
    "banana", "tomato-can", "water-bottle", "orange-juice", "yogurt-cup",
    "bread-loaf", "soda-can", "cheese-block", "soup-bowl", "tea-box",
    "ketchup-bottle", "mustard-jar", "salt-shaker", "pepper-grinder", "olive-oil",
    "rice-bag", "sugar-jar", "honey-pot", "jam-jar",
)
"""Item names for the simulated-tables domain (in order of use)."""

TABLES_TABLES: tuple[str, ...] = (
    "wood-table", "white-table", "black-table", "glass-table", "metal-table",
    "steel-table", "red-table", "blue-table", "green-table", "marble-table",
    "oak-table", "pine-table",
)
"""Table names for the simulated-tables domain (in order of use)."""

REALROBOT_ITEMS: tuple[str, ...] = (
    "red-cube", "blue-cube", "yellow-cube", "green-cube", "banana", "toy-car",
    "white-cube", "black-cube",
)
"""Item names for the real-robot domain (in order of use)."""

REALROBOT_COLORS: tuple[str, ...] = (
    "red", "blue", "yellow", "green", "white", "black",
)
"""Table-section colour names for the real-robot domain (in order of use)."""


# --------------------------------------------------------------------------
# Formatting helpers
# --------------------------------------------------------------------------


def _take(pool: Sequence[str], n: int, what: str) -> list[str]:
    """Return the first ``n`` names of ``pool``, validating ``n``."""
    if n < 1:
        raise ValueError(f"need at least one {what}, got {n}")
    if n > len(pool):
        raise ValueError(f"at most {len(pool)} {what}s supported, got {n}")
    return list(pool[:n])


def _objects(groups: Iterable[tuple[Sequence[str], str]]) -> str:
    """Format an ``(:objects ...)`` block, one line per type."""
    lines = [f"    {' '.join(names)} - {typ}" for names, typ in groups if names]
    return "  (:objects\n" + "\n".join(lines) + ")"


def _facts(keyword: str, facts: Sequence[str]) -> str:
    """Format an ``(:init ...)`` block, one fact per line."""
    body = "\n".join(f"    {f}" for f in facts)
    return f"  ({keyword}\n{body})"


def _goal(facts: Sequence[str]) -> str:
    """Format a conjunctive ``(:goal (and ...))`` block, one fact per line."""
    body = "\n".join(f"      {f}" for f in facts)
    return f"  (:goal\n    (and\n{body}))"


def _problem(name: str, domain: str, objects: str, init: Sequence[str],
             goal: Sequence[str]) -> str:
    """Assemble a full problem file."""
    return (
        f"(define (problem {name})\n"
        f"  (:domain {domain})\n"
        f"{objects}\n"
        f"{_facts(':init', init)}\n"
        f"{_goal(goal)})\n"
    )


# --------------------------------------------------------------------------
# Blocksworld (4 operators)
# --------------------------------------------------------------------------

_BLOCKSWORLD_DOMAIN = """\
(define (domain blocksworld)
  (:requirements :strips :typing)
  (:types block)
  (:predicates
    (on ?x - block ?y - block)
    (ontable ?x - block)
    (clear ?x - block)
    (handempty)
    (holding ?x - block))

  (:action pick-up
    :parameters (?x - block)
    :precondition (and (clear ?x) (ontable ?x) (handempty))
    :effect (and (not (ontable ?x))
                 (not (clear ?x))
                 (not (handempty))
                 (holding ?x)))

  (:action put-down
    :parameters (?x - block)
    :precondition (holding ?x)
    :effect (and (not (holding ?x))
                 (clear ?x)
                 (handempty)
                 (ontable ?x)))

  (:action stack
    :parameters (?x - block ?y - block)
    :precondition (and (holding ?x) (clear ?y))
    :effect (and (not (holding ?x))
                 (not (clear ?y))
                 (clear ?x)
                 (handempty)
                 (on ?x ?y)))

  (:action unstack
    :parameters (?x - block ?y - block)
    :precondition (and (on ?x ?y) (clear ?x) (handempty))
    :effect (and (holding ?x)
                 (clear ?y)
                 (not (clear ?x))
                 (not (handempty))
                 (not (on ?x ?y)))))
"""


def blocksworld_domain() -> str:
    """Return the typed 4-operator blocksworld domain."""
    return _BLOCKSWORLD_DOMAIN


def _block_names(n: int) -> list[str]:
    """Block names: ``a b c ...`` for n <= 26, else ``b1 .. bn``."""
    if n < 1:
        raise ValueError(f"need at least one block, got {n}")
    if n <= 26:
        return list(string.ascii_lowercase[:n])
    return [f"b{k}" for k in range(1, n + 1)]


def blocksworld_problem(n: int) -> str:
    """Return a blocksworld problem with ``n`` blocks.

    All blocks start on the table, clear, hand empty; the goal is the single
    tower ``a`` on ``b`` on ``c`` ... with the last block on the table.
    """
    blocks = _block_names(n)
    init = [f"(ontable {b})" for b in blocks]
    init += [f"(clear {b})" for b in blocks]
    init.append("(handempty)")
    goal = [f"(on {x} {y})" for x, y in zip(blocks, blocks[1:])]
    goal.append(f"(ontable {blocks[-1]})")
    return _problem(f"blocksworld-{n:02d}", "blocksworld",
                    _objects([(blocks, "block")]), init, goal)


# --------------------------------------------------------------------------
# Simulated tables
# --------------------------------------------------------------------------

_TABLES_DOMAIN = """\
(define (domain tables)
  (:requirements :strips :typing)
  (:types item table)
  (:predicates
    (on-table ?i - item ?t - table)
    (robot-gripping ?i - item)
    (robot-gripper-empty))

  (:action pick-up
    :parameters (?i - item ?t - table)
    :precondition (and (on-table ?i ?t) (robot-gripper-empty))
    :effect (and (not (on-table ?i ?t))
                 (not (robot-gripper-empty))
                 (robot-gripping ?i)))

  (:action put-down
    :parameters (?i - item ?t - table)
    :precondition (robot-gripping ?i)
    :effect (and (on-table ?i ?t)
                 (robot-gripper-empty)
                 (not (robot-gripping ?i)))))
"""


def tables_domain() -> str:
    """Return the simulated-tables domain (no table capacity limits)."""
    return _TABLES_DOMAIN


def tables_problem(items: int, tables: int) -> str:
    """Return a simulated-tables problem with ``items`` items and ``tables`` tables.

    Item k (0-based) starts on table k mod T with the gripper empty; the goal
    moves every item k to table (k + 1) mod T.
    """
    its = _take(TABLES_ITEMS, items, "item")
    tbs = _take(TABLES_TABLES, tables, "table")
    init = [f"(on-table {i} {tbs[k % tables]})" for k, i in enumerate(its)]
    init.append("(robot-gripper-empty)")
    goal = [f"(on-table {i} {tbs[(k + 1) % tables]})" for k, i in enumerate(its)]
    goal.append("(robot-gripper-empty)")
    return _problem(f"tables-{items}x{tables}", "tables",
                    _objects([(its, "item"), (tbs, "table")]), init, goal)


# --------------------------------------------------------------------------
# Real robot (coloured table sections)
# --------------------------------------------------------------------------

_REALROBOT_DOMAIN = """\
(define (domain realrobot)
  (:requirements :strips :typing)
  (:types item color)
  (:predicates
    (in-table-section ?i - item ?c - color)
    (robot-holding-in-air ?i - item)
    (robot-gripper-empty))

  (:action pick-up
    :parameters (?i - item ?c - color)
    :precondition (and (in-table-section ?i ?c) (robot-gripper-empty))
    :effect (and (not (in-table-section ?i ?c))
                 (not (robot-gripper-empty))
                 (robot-holding-in-air ?i)))

  (:action put-down
    :parameters (?i - item ?c - color)
    :precondition (robot-holding-in-air ?i)
    :effect (and (in-table-section ?i ?c)
                 (robot-gripper-empty)
                 (not (robot-holding-in-air ?i)))))
"""


def realrobot_domain() -> str:
    """Return the real-robot domain (items in coloured table sections)."""
    return _REALROBOT_DOMAIN


def realrobot_problem(items: int, sections: int) -> str:
    """Return a real-robot problem with ``items`` items and ``sections`` colours.

    Item k (0-based) starts in section k mod S with the gripper empty; the goal
    moves every item k to section (k + 1) mod S.
    """
    its = _take(REALROBOT_ITEMS, items, "item")
    cols = _take(REALROBOT_COLORS, sections, "color")
    init = [f"(in-table-section {i} {cols[k % sections]})" for k, i in enumerate(its)]
    init.append("(robot-gripper-empty)")
    goal = [f"(in-table-section {i} {cols[(k + 1) % sections]})"
            for k, i in enumerate(its)]
    goal.append("(robot-gripper-empty)")
    return _problem(f"realrobot-{items}x{sections}", "realrobot",
                    _objects([(its, "item"), (cols, "color")]), init, goal)


# --------------------------------------------------------------------------
# Gripper
# --------------------------------------------------------------------------

_GRIPPER_DOMAIN = """\
(define (domain gripper)
  (:requirements :strips :typing)
  (:types room ball gripper)
  (:predicates
    (at-robby ?r - room)
    (at ?b - ball ?r - room)
    (free ?g - gripper)
    (carry ?b - ball ?g - gripper))

  (:action move
    :parameters (?from - room ?to - room)
    :precondition (at-robby ?from)
    :effect (and (at-robby ?to)
                 (not (at-robby ?from))))

  (:action pick
    :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (at ?b ?r) (at-robby ?r) (free ?g))
    :effect (and (carry ?b ?g)
                 (not (at ?b ?r))
                 (not (free ?g))))

  (:action drop
    :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (carry ?b ?g) (at-robby ?r))
    :effect (and (at ?b ?r)
                 (free ?g)
                 (not (carry ?b ?g)))))
"""


def gripper_domain() -> str:
    """Return the classic typed gripper domain."""
    return _GRIPPER_DOMAIN


def gripper_problem(balls: int) -> str:
    """Return a gripper problem: ``balls`` balls in rooma, to be moved to roomb."""
    if balls < 1:
        raise ValueError(f"need at least one ball, got {balls}")
    bs = [f"ball{k}" for k in range(1, balls + 1)]
    init = ["(at-robby rooma)", "(free left)", "(free right)"]
    init += [f"(at {b} rooma)" for b in bs]
    goal = [f"(at {b} roomb)" for b in bs]
    objs = _objects([(["rooma", "roomb"], "room"), (bs, "ball"),
                     (["left", "right"], "gripper")])
    return _problem(f"gripper-{balls:02d}", "gripper", objs, init, goal)


# --------------------------------------------------------------------------
# Towers of Hanoi
# --------------------------------------------------------------------------

_HANOI_DOMAIN = """\
(define (domain hanoi)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types disc peg - place
          place - object)
  (:predicates
    (on ?d - disc ?p - place)
    (clear ?p - place)
    (smaller ?p - place ?d - disc))

  (:action move
    :parameters (?d - disc ?from - place ?to - place)
    :precondition (and (smaller ?to ?d)
                       (on ?d ?from)
                       (clear ?d)
                       (clear ?to)
                       (not (= ?from ?to)))
    :effect (and (clear ?from)
                 (on ?d ?to)
                 (not (on ?d ?from))
                 (not (clear ?to)))))
"""

_HANOI_PEGS: tuple[str, ...] = ("peg1", "peg2", "peg3")


def hanoi_domain() -> str:
    """Return the Towers of Hanoi domain (``smaller`` is static)."""
    return _HANOI_DOMAIN


def hanoi_problem(discs: int) -> str:
    """Return a Hanoi problem: ``discs`` discs stacked on peg1, to be moved to peg3.

    ``d1`` is the smallest disc; ``(smaller x d)`` holds for every peg x and
    every disc x larger than d.
    """
    if discs < 1:
        raise ValueError(f"need at least one disc, got {discs}")
    ds = [f"d{k}" for k in range(1, discs + 1)]
    pegs = list(_HANOI_PEGS)
    init: list[str] = []
    for k, d in enumerate(ds):
        init += [f"(smaller {p} {d})" for p in pegs]
        init += [f"(smaller {big} {d})" for big in ds[k + 1:]]
    # Stack: d1 on d2 on ... on dN on peg1.
    below = ds[1:] + ["peg1"]
    init += [f"(on {d} {b})" for d, b in zip(ds, below)]
    init += ["(clear d1)", "(clear peg2)", "(clear peg3)"]
    goal_below = ds[1:] + ["peg3"]
    goal = [f"(on {d} {b})" for d, b in zip(ds, goal_below)]
    objs = _objects([(pegs, "peg"), (ds, "disc")])
    return _problem(f"hanoi-{discs:02d}", "hanoi", objs, init, goal)


# --------------------------------------------------------------------------
# Nested containers
# --------------------------------------------------------------------------

_CONTAINERS_DOMAIN = """\
(define (domain containers)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types box)
  (:predicates
    (in ?x - box ?y - box)
    (loose ?x - box)
    (empty ?x - box))

  (:action nest
    :parameters (?x - box ?y - box)
    :precondition (and (loose ?x)
                       (loose ?y)
                       (empty ?y)
                       (not (= ?x ?y)))
    :effect (and (in ?x ?y)
                 (not (loose ?x))
                 (not (empty ?y))))

  (:action unnest
    :parameters (?x - box ?y - box)
    :precondition (and (in ?x ?y) (loose ?y))
    :effect (and (not (in ?x ?y))
                 (loose ?x)
                 (empty ?y))))
"""


def containers_domain() -> str:
    """Return the nested-containers domain (``in`` stays acyclic)."""
    return _CONTAINERS_DOMAIN


def containers_problem(boxes: int) -> str:
    """Return a containers problem: ``boxes`` loose, empty boxes.

    The goal is the single chain box1 in box2 in ... in boxN.
    """
    if boxes < 1:
        raise ValueError(f"need at least one box, got {boxes}")
    bs = [f"box{k}" for k in range(1, boxes + 1)]
    init = [f"(loose {b})" for b in bs] + [f"(empty {b})" for b in bs]
    goal = [f"(in {x} {y})" for x, y in zip(bs, bs[1:])]
    goal.append(f"(loose {bs[-1]})")
    return _problem(f"containers-{boxes:02d}", "containers",
                    _objects([(bs, "box")]), init, goal)


# --------------------------------------------------------------------------
# Shipped files
# --------------------------------------------------------------------------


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


if __name__ == "__main__":
    raise SystemExit(main())
