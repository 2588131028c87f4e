"""What a scene shows: the visual role of each predicate and the colour of each object.

A `SceneLayout` maps a task's predicates to roles the renderer draws and the image estimator
scores from geometry:
- `place (item, region)`: the item stands on a region (a table, a table section);
- `held (item)`: the gripper holds the item; `empty ()`: the gripper holds nothing;
- `stack (block, block)`: a block on another; `base (block)`: a block on the table;
  `clear (block)`: nothing on a block.
Built-in layouts exist for the tables, realrobot and blocksworld domains (`layout_for`); any
other domain gets one from a small spec, `{"place": "at", "held": "carrying", ...}` plus
optional colours (`layout_from_spec`). Every fluent predicate needs a role: an atom the camera
cannot show would have to be guessed, and nothing is guessed.
"""

from __future__ import annotations

import colorsys
from collections.abc import Mapping
from dataclasses import dataclass

from fss_sat.domain import Task
from fss_sat.errors import InputError

ROLES = ("place", "held", "empty", "stack", "base", "clear")
ARITY = {"place": 2, "held": 1, "empty": 0, "stack": 2, "base": 1, "clear": 1}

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

    `regions` are the objects items stand on (tables, sections), `items` what is placed or
    stacked, in task object order. `section_shade` darkens region colours so that an item of
    the same colour word (realrobot's red cube on the red section) stays separable.
    """

    domain: str
    roles: tuple[tuple[str, str], ...]
    colours: tuple[tuple[str, Colour], ...]
    items: tuple[str, ...]
    regions: tuple[str, ...] = ()

    def predicate(self, role: str) -> str | None:
        return dict(self.roles).get(role)

    def colour(self, name: str) -> Colour:
        return dict(self.colours)[name]

    @property
    def stacking(self) -> bool:
        return self.predicate("stack") is not None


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


def _colours(items: tuple[str, ...], regions: tuple[str, ...], given: Mapping[str, Colour], shade: float) -> tuple[tuple[str, Colour], ...]:
    """Named colours where the name says one (regions shaded), the palette for the rest; an
    object's colour must differ from every other one's, the floor's, the gripper's and the
    table's by at least `MIN_DISTANCE` (RGB), else it too comes from the palette (blocksworld's
    table is wood, so a `wood-table` object gets a palette colour)."""
    out: dict[str, Colour] = {}
    k = 0
    for name in (*regions, *items):
        if name in given:
            out[name] = tuple(int(v) for v in given[name])  # type: ignore[assignment]
            continue
        c = _named(name)
        if c is not None and name in regions:
            c = tuple(int(v * shade + 255 * (1 - shade) * 0.25) for v in c)  # type: ignore[assignment]
        while c is None or any(sum((a - b) ** 2 for a, b in zip(c, o)) < MIN_DISTANCE**2 for o in (*out.values(), BACKGROUND, GRIPPER, TABLE)):
            if k >= PALETTE_TRIES:
                raise InputError(
                    f"cannot pick {len(items) + len(regions)} colours at least {MIN_DISTANCE} apart: "
                    "give the objects' colours in the layout spec"
                )
            c = _palette(k)
            k += 1
        out[name] = c  # type: ignore[assignment]
    return tuple(out.items())


def layout_from_spec(task: Task, spec: Mapping[str, object]) -> SceneLayout:
    """A layout from `{role: predicate, ..., "colours": {object: [r, g, b]}}`; raises
    `InputError` naming an unknown role, a predicate the task lacks or of the wrong arity, or
    a fluent predicate left without a role."""
    roles: dict[str, str] = {}
    arity = {p.name: len(p.params) for p in task.predicates}
    for role, pred in spec.items():
        if role == "colours":
            continue
        if role not in ROLES:
            raise InputError(f"layout spec: unknown role '{role}': choose from {', '.join(ROLES)}")
        if pred not in arity:
            raise InputError(f"layout spec: role '{role}' names predicate '{pred}', which domain {task.domain_name} lacks")
        if arity[pred] != ARITY[role]:
            raise InputError(f"layout spec: role '{role}' needs a predicate of {ARITY[role]} arguments, '{pred}' has {arity[pred]}")
        roles[role] = str(pred)
    fluent = sorted({f.split("(")[0] for f in task.features})
    missing = [p for p in fluent if p not in roles.values()]
    if missing:
        raise InputError(f"layout for {task.domain_name}: predicate(s) {', '.join(missing)} have no visual role")
    items: list[str] = []
    regions: list[str] = []
    for f in task.features:
        pred, args = f.split("(")[0], f[f.index("(") + 1 : -1].split(",") if "(" in f else []
        role = next(r for r, p in roles.items() if p == pred)
        if role == "place":
            items.append(args[0])
            regions.append(args[1])
        elif role in ("held", "base", "clear"):
            items.append(args[0])
        elif role == "stack":
            items.extend(args)
    order = {o: k for k, o in enumerate(task.objects)}
    items_t = tuple(sorted(set(items), key=lambda o: order.get(o, len(order))))
    regions_t = tuple(sorted(set(regions), key=lambda o: order.get(o, len(order))))
    if set(items_t) & set(regions_t):
        raise InputError(f"layout for {task.domain_name}: {sorted(set(items_t) & set(regions_t))[0]} is both an item and a region")
    given = spec.get("colours", {}) or {}
    if not isinstance(given, Mapping):
        raise InputError("layout spec: 'colours' must map object names to [r, g, b]")
    shade = 0.7 if task.domain_name == "realrobot" else 1.0
    return SceneLayout(task.domain_name, tuple(sorted(roles.items())), _colours(items_t, regions_t, given, shade), items_t, regions_t)


BUILTIN: dict[str, dict[str, str]] = {
    "tables": {"place": "on-table", "held": "robot-gripping", "empty": "robot-gripper-empty"},
    "realrobot": {"place": "in-table-section", "held": "robot-holding-in-air", "empty": "robot-gripper-empty"},
    "blocksworld": {"stack": "on", "base": "ontable", "clear": "clear", "held": "holding", "empty": "handempty"},
}


def layout_for(task: Task, spec: Mapping[str, object] | None = None) -> SceneLayout:
    """The built-in layout of the task's domain, or one from `spec` (see `layout_from_spec`)."""
    if spec is not None:
        return layout_from_spec(task, spec)
    if task.domain_name not in BUILTIN:
        raise InputError(
            f"no built-in scene layout for domain '{task.domain_name}' (built in: {', '.join(BUILTIN)}): "
            "give a layout spec mapping roles to predicates"
        )
    return layout_from_spec(task, BUILTIN[task.domain_name])
