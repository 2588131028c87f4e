"""What a scene shows: the visual role of each predicate and the colour of each object.

A `SceneLayout` maps a task's predicates to roles the renderer draws and the image estimator
scores from geometry (`ROLES`, arities in `ARITIES`):
- `place (item, region)`: the item stands on a region (a table, a room);
- `held (item)` / `held (item, gripper)`: the robot holds the item, in its one gripper or in a
  named one; `empty ()` / `empty (gripper)`: nothing held (in that gripper);
- `agent (region)`: the robot is at the region (it is drawn over it, with what it holds);
- `stack (item, support)`: an item on another item or on a region (hanoi's pegs);
  `inside (item, container)`: an item in an open container (nesting boxes);
- `base (item)`: an item on the ground; `clear (x)`: nothing on or in an item or a region.
Objects get their kind from the atoms that can hold (true at `:init` or added by an action):
items, regions, and grippers (the second argument of `held`, the argument of `empty`).
Built-in layouts exist for the shipped domains (`BUILTIN`, `layout_for`); any other domain gets
one from a spec, `{"place": "at", "held": "carrying", ...}` plus optional `"colours"` and a
static `"smaller"` predicate that sizes items (`layout_from_spec`, `read_spec` for a JSON file).
Every fluent predicate needs a role: an atom the camera cannot show would have to be guessed,
and nothing is guessed.
"""

from __future__ import annotations

import colorsys
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from fss_sat.domain import Task
from fss_sat.errors import InputError

ROLES = ("place", "held", "empty", "agent", "stack", "inside", "base", "clear")
#: the arities each role accepts: `held (item)` or `held (item, gripper)`, `empty ()` or `empty (gripper)`
ARITIES: dict[str, tuple[int, ...]] = {
    "place": (2,), "held": (1, 2), "empty": (0, 1), "agent": (1,), "stack": (2,), "inside": (2,), "base": (1,), "clear": (1,),
}
SPEC_KEYS = ("colours", "smaller")  # a spec's keys that are not roles

Colour = tuple[int, int, int]

BACKGROUND: Colour = (118, 126, 112)  # the floor behind everything
GRIPPER: Colour = (62, 62, 78)  # dark steel
TABLE: Colour = (150, 104, 58)  # blocksworld's table
#: colour words in object names (`red-apple`, `wood-table`, `blue`): what a VLM prompt would say
NAMED: dict[str, Colour] = {
    "red": (205, 42, 38), "green": (40, 170, 60), "blue": (40, 70, 200), "yellow": (230, 205, 40),
    "white": (236, 236, 230), "black": (30, 30, 34), "wood": (150, 104, 58), "orange": (235, 130, 30),
    "purple": (130, 50, 160), "pink": (235, 130, 170), "brown": (120, 75, 40), "grey": (150, 150, 150),
    "milk": (225, 225, 245), "cyan": (40, 190, 200),
}


@dataclass(frozen=True, slots=True)
class SceneLayout:
    """Roles (role -> predicate name), object colours (name -> RGB), and how items look.

    `regions` are the objects items stand on (tables, sections, rooms, pegs), `items` what is
    placed, stacked, nested or held, `hands` the robot's named grippers, each in task object
    order. `containers` are the items something can be inside (drawn as open boxes), `sizes`
    an item's size step (hanoi's discs: wider the larger), 0 where not given. A realrobot
    region's colour is shaded so that an item of the same colour word (the red cube on the red
    section) stays separable.
    """

    domain: str
    roles: tuple[tuple[str, str], ...]
    colours: tuple[tuple[str, Colour], ...]
    items: tuple[str, ...]
    regions: tuple[str, ...] = ()
    hands: tuple[str, ...] = ()
    containers: tuple[str, ...] = ()
    sizes: tuple[tuple[str, int], ...] = ()

    def predicate(self, role: str) -> str | None:
        return dict(self.roles).get(role)

    def colour(self, name: str) -> Colour:
        return dict(self.colours)[name]

    def size(self, item: str) -> int:
        return dict(self.sizes).get(item, 0)

    @property
    def stacking(self) -> bool:
        """Items stand on items (`stack`)."""
        return self.predicate("stack") is not None

    @property
    def ground(self) -> bool:
        """The scene has a ground (`base`): a table strip along the bottom."""
        return self.predicate("base") is not None

    @property
    def nesting(self) -> bool:
        """Items go inside items (`inside`)."""
        return self.predicate("inside") is not None

    @property
    def robot(self) -> bool:
        """A robot is drawn: some role holds, frees or places it."""
        return any(self.predicate(r) is not None for r in ("held", "empty", "agent"))


MIN_DISTANCE = 60  # RGB distance between any two objects' colours (and the floor, gripper, table)
PALETTE_TRIES = 5_000


def _palette(k: int) -> Colour:
    """The k-th colour of a fixed, well-spread hue sequence (golden-ratio steps)."""
    h = (0.07 + 0.618034 * k) % 1.0
    s, v = ((0.75, 0.85), (0.55, 0.65), (0.95, 0.55), (0.35, 0.95), (0.9, 0.35))[k % 5]
    r, g, b = colorsys.hsv_to_rgb(h, s, v)
    return int(r * 255), int(g * 255), int(b * 255)


def _named(name: str) -> Colour | None:
    for word in name.replace("_", "-").split("-"):
        if word in NAMED:
            return NAMED[word]
    return None


def _colours(items: tuple[str, ...], regions: tuple[str, ...], given: Mapping[str, Colour], shade: float,
             hands: tuple[str, ...] = ()) -> tuple[tuple[str, Colour], ...]:
    """Named colours where the name says one (regions shaded), the palette for the rest; an
    object's colour must differ from every other one's, the floor's, the gripper's and the
    table's by at least `MIN_DISTANCE` (RGB), else it too comes from the palette (blocksworld's
    table is wood, so a `wood-table` object gets a palette colour)."""
    out: dict[str, Colour] = {}
    k = 0
    for name in (*regions, *items, *hands):
        if name in given:
            out[name] = tuple(int(v) for v in given[name])  # type: ignore[assignment]
            continue
        c = _named(name)
        if c is not None and name in regions:
            c = tuple(int(v * shade + 255 * (1 - shade) * 0.25) for v in c)  # type: ignore[assignment]
        while c is None or any(sum((a - b) ** 2 for a, b in zip(c, o)) < MIN_DISTANCE**2 for o in (*out.values(), BACKGROUND, GRIPPER, TABLE)):
            if k >= PALETTE_TRIES:
                raise InputError(
                    f"cannot pick {len(items) + len(regions) + len(hands)} colours at least {MIN_DISTANCE} apart: "
                    "give the objects' colours in the layout spec"
                )
            c = _palette(k)
            k += 1
        out[name] = c  # type: ignore[assignment]
    return tuple(out.items())


def _arity_words(ks: tuple[int, ...]) -> str:
    return " or ".join(str(k) for k in ks)


def atom_args(atom: str) -> list[str]:
    """`on(a,b)` -> `["a", "b"]`; `handempty()` -> `[]`."""
    inner = atom[atom.index("(") + 1 : -1] if "(" in atom else ""
    return inner.split(",") if inner else []


def possible_atoms(task: Task) -> list[str]:
    """The features that can hold, in feature order: true at `:init` or added by a ground
    action (a relaxed reachability bound). Untyped domains (the IPC gripper) have features such
    as `at-robby(ball1)` that no action adds; they give objects no kind."""
    on = set(task.init)
    for a in task.actions:
        on.update(a.add)
        for e in a.cond:
            on.update(e.add)
    return [f for k, f in enumerate(task.features) if k in on]


def _roles(task: Task, spec: Mapping[str, object]) -> tuple[dict[str, str], dict[str, int]]:
    """role -> predicate, checked against the task; and each named predicate's arity."""
    roles: dict[str, str] = {}
    arity = {p.name: len(p.params) for p in task.predicates}
    for role, pred in spec.items():
        if role in SPEC_KEYS:
            continue
        if role not in ROLES:
            raise InputError(f"layout spec: unknown role '{role}': choose from {', '.join(ROLES)}")
        if not isinstance(pred, str):
            raise InputError(f"layout spec: role '{role}' needs a predicate name, got {json.dumps(pred, default=str)}")
        if pred not in arity:
            raise InputError(f"layout spec: role '{role}' names predicate '{pred}', which domain {task.domain_name} lacks")
        if arity[pred] not in ARITIES[role]:
            raise InputError(f"layout spec: role '{role}' needs a predicate of {_arity_words(ARITIES[role])} arguments, "
                             f"'{pred}' has {arity[pred]}")
        other = next((r for r, p in roles.items() if p == pred), None)
        if other is not None:
            raise InputError(f"layout spec: predicate '{pred}' has two roles, '{other}' and '{role}'")
        roles[role] = pred
    if "empty" in roles and "held" in roles and arity[roles["empty"]] == 1 and arity[roles["held"]] == 1:
        raise InputError(f"layout spec: role 'empty' names a gripper ('{roles['empty']}' has 1 argument), so role 'held' "
                         f"needs a predicate of 2 arguments (item, gripper); '{roles['held']}' has 1")
    fluent = sorted({f.split("(")[0] for f in task.features})
    missing = [p for p in fluent if p not in roles.values()]
    if missing:
        raise InputError(f"layout for {task.domain_name}: predicate(s) {', '.join(missing)} have no visual role")
    return roles, arity


def _sizes(task: Task, spec: Mapping[str, object], arity: Mapping[str, int], items: tuple[str, ...]) -> tuple[tuple[str, int], ...]:
    """`"smaller": P`, a static predicate where `P(x, y)` says y is smaller than x (hanoi's
    `smaller ?p ?d`): an item's size is the number of items smaller than it."""
    pred = spec.get("smaller")
    if pred is None:
        return ()
    if not isinstance(pred, str) or pred not in arity:
        raise InputError(f"layout spec: 'smaller' names predicate {json.dumps(pred, default=str)}, which domain {task.domain_name} lacks")
    if arity[pred] != 2:
        raise InputError(f"layout spec: 'smaller' needs a predicate of 2 arguments, '{pred}' has {arity[pred]}")
    if any(f.split("(")[0] == pred for f in task.features):
        raise InputError(f"layout spec: 'smaller' needs a static predicate, '{pred}' changes")
    known = set(items)
    pairs = {(a.args[0], a.args[1]) for a in task.static_atoms if a.predicate == pred}
    return tuple((i, sum(1 for j in items if (i, j) in pairs and j in known)) for i in items)


def layout_from_spec(task: Task, spec: Mapping[str, object]) -> SceneLayout:
    """A layout from `{role: predicate, ..., "colours": {object: [r, g, b]}, "smaller": P}`;
    raises `InputError` naming an unknown role, a predicate the task lacks or of the wrong
    arity, a fluent predicate left without a role, or an object of two kinds."""
    if not isinstance(spec, Mapping):
        raise InputError(f"layout spec: must map roles to predicates, got {type(spec).__name__}")
    roles, arity = _roles(task, spec)
    role_of = {p: r for r, p in roles.items()}
    items: list[str] = []
    regions: list[str] = []
    hands: list[str] = []
    supports: list[str] = []
    containers: list[str] = []
    cleared: list[str] = []
    for f in possible_atoms(task):
        role, args = role_of.get(f.split("(")[0]), atom_args(f)
        if role == "place":
            items.append(args[0])
            regions.append(args[1])
        elif role == "held":
            items.append(args[0])
            hands.extend(args[1:])
        elif role == "empty":
            hands.extend(args)
        elif role == "agent":
            regions.extend(args)
        elif role == "stack":
            items.append(args[0])
            supports.append(args[1])
        elif role == "inside":
            items.extend(args)
            containers.append(args[1])
        elif role == "base":
            items.append(args[0])
        elif role == "clear":
            cleared.append(args[0])
    known = set(items)
    regions += [o for o in supports if o not in known]  # a support that is never an item: a peg
    regions_s = set(regions)
    items += [o for o in cleared if o not in known and o not in regions_s]
    order = {o: k for k, o in enumerate(task.objects)}

    def ordered(names: list[str]) -> tuple[str, ...]:
        return tuple(sorted(set(names), key=lambda o: (order.get(o, len(order)), o)))

    items_t, regions_t, hands_t = ordered(items), ordered(regions), ordered(hands)
    for a, b, kinds in ((items_t, regions_t, "an item and a region"), (hands_t, items_t, "a gripper and an item"),
                        (hands_t, regions_t, "a gripper and a region")):
        both = sorted(set(a) & set(b))
        if both:
            raise InputError(f"layout for {task.domain_name}: {both[0]} is both {kinds}")
    given = spec.get("colours", {}) or {}
    if not isinstance(given, Mapping):
        raise InputError("layout spec: 'colours' must map object names to [r, g, b]")
    for name, rgb in given.items():
        if name not in order:
            raise InputError(f"layout spec: 'colours' names '{name}', which is no object of {task.problem_name}")
        if not (isinstance(rgb, (list, tuple)) and len(rgb) == 3
                and all(isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 255 for v in rgb)):
            raise InputError(f"layout spec: the colour of '{name}' must be [r, g, b] with whole numbers in 0-255, "
                             f"got {json.dumps(rgb, default=str)}")
    shade = 0.7 if task.domain_name == "realrobot" else 1.0
    return SceneLayout(task.domain_name, tuple(sorted(roles.items())), _colours(items_t, regions_t, given, shade, hands_t),
                       items_t, regions_t, hands_t, ordered(containers), _sizes(task, spec, arity, items_t))


BUILTIN: dict[str, dict[str, str]] = {
    "tables": {"place": "on-table", "held": "robot-gripping", "empty": "robot-gripper-empty"},
    "realrobot": {"place": "in-table-section", "held": "robot-holding-in-air", "empty": "robot-gripper-empty"},
    "blocksworld": {"stack": "on", "base": "ontable", "clear": "clear", "held": "holding", "empty": "handempty"},
    "hanoi": {"stack": "on", "clear": "clear", "smaller": "smaller"},
    "gripper": {"agent": "at-robby", "place": "at", "held": "carry", "empty": "free"},
    "containers": {"inside": "in", "base": "loose", "clear": "empty"},
}


def read_spec(path: str | os.PathLike[str]) -> dict[str, object]:
    """A layout spec from a JSON file (an object: roles to predicates, optional `colours` and
    `smaller`); `InputError` naming the file when it is missing, unreadable or not such JSON."""
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"{path}: layout spec not found") from None
    except IsADirectoryError:
        raise InputError(f"{path}: layout spec is a directory, expected a JSON file") from None
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise InputError(f"{path}: cannot read layout spec: {why}") from None
    try:
        spec = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: invalid layout spec JSON: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    if not isinstance(spec, dict):
        raise InputError(f"{path}: a layout spec must be a JSON object mapping roles to predicates, got {type(spec).__name__}")
    return spec


def layout_for(task: Task, spec: Mapping[str, object] | str | os.PathLike[str] | None = None) -> SceneLayout:
    """The built-in layout of the task's domain, or one from `spec`: a mapping (see
    `layout_from_spec`) or the path of a JSON spec file (`read_spec`; its errors name the file)."""
    if isinstance(spec, (str, os.PathLike)):
        data = read_spec(spec)
        try:
            return layout_from_spec(task, data)
        except InputError as exc:
            raise InputError(f"{spec}: {exc}") from None
    if spec is not None:
        return layout_from_spec(task, spec)
    if task.domain_name not in BUILTIN:
        raise InputError(
            f"no built-in scene layout for domain '{task.domain_name}' (built in: {', '.join(BUILTIN)}): "
            "give a layout spec mapping roles to predicates (fss-sat render --layout SPEC.json; docs/vision.md)"
        )
    return layout_from_spec(task, BUILTIN[task.domain_name])
