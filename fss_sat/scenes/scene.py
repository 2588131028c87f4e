"""Where everything stands: the boxes a state's image is painted from, back to front.

The canvas of a layout (`canvas_size`) has its regions side by side on the left (tables, rooms,
pegs), then, with a `base` role, a ground strip with one slot per item. On a region or the
ground stand piles: an item, what is stacked on it (`stack`, centred above), what is inside it
(`inside`: a container is an open box, its content standing on its floor). The robot (any of
`held`, `empty`, `agent`) is either the one steel gripper whose jaws cover a held item's sides
(`held (item)`), or a steel body with a coloured hand per named gripper, a held item hanging
under its hand (`held (item, gripper)`); with `agent` it is drawn over its region. A held item
is lifted to a fixed height (`instruct=True`) or hangs two to four rows above a support
(`instruct=False`, as right after a pick). The estimator reads the same geometry back
(`fss_sat.scenes.estimator`).
"""

from __future__ import annotations

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.scenes.layout import GRIPPER, TABLE, SceneLayout, atom_args

ITEM_W, ITEM_H = 10, 12  # items on regions (tables, realrobot, gripper's balls)
BLOCK = 12  # items of a layout without regions (blocks, boxes)
REGION_W, REGION_H, REGION_GAP = 44, 12, 6
SLOT = 18  # a ground slot
GRIP_TOP = 4  # the robot's top row
DISC_H, DISC_STEP = 8, 6  # sized items (hanoi's discs): 8 rows, 6 columns wider per size step
WALL, PAD, FLOOR, RIM = 3, 1, 4, 2  # a container: side walls, gap to its content, floor rows, wall rows above its content
BODY_H, HAND_W, HAND_H, HAND_GAP = 6, ITEM_W + 2, 4, 3  # the robot with named grippers (hands)

Box = tuple  # (y0, y1, x0, x1 (exclusive), colour, shape)
SHAPES = ("box", "disc", "cone")  # items of tables-like domains cycle through them; blocks are boxes
CUP = "cup"  # an open box: walls `WALL` wide, a floor `FLOOR` rows high


def item_size(layout: SceneLayout, item: str) -> tuple[int, int]:
    """(width, height) of an item with nothing inside it."""
    if layout.sizes:
        return ITEM_W + DISC_STEP * layout.size(item), DISC_H
    return (ITEM_W, ITEM_H) if layout.regions else (BLOCK, BLOCK)


def robot_width(layout: SceneLayout) -> int:
    """The robot body's width: the one gripper (16), or its hands side by side."""
    n = len(layout.hands)
    return n * HAND_W + (n + 1) * HAND_GAP if n else 16


def region_width(layout: SceneLayout) -> int:
    widest = max((item_size(layout, i)[0] for i in layout.items), default=0)
    return max(REGION_W, widest + 4, robot_width(layout) + 4 if layout.predicate("agent") else 0)


def _tower_height(layout: SceneLayout) -> int:
    """The tallest pile the items can make: all of them stacked, each nesting level adding a
    container's floor and rim."""
    if not (layout.stacking or layout.nesting):
        return 0
    h = sum(item_size(layout, i)[1] for i in layout.items)
    return h + (FLOOR + RIM) * len(layout.items) if layout.nesting else h


def _ground_width(layout: SceneLayout) -> int:
    """One slot per item, and room for items wider than a block (sized items, containers)."""
    extra = sum(max(0, item_size(layout, i)[0] - BLOCK) for i in layout.items)
    if layout.nesting:
        extra += (2 * (WALL + PAD) + PAD) * len(layout.items)
    return SLOT * max(len(layout.items), 2) + extra


def floor_row(layout: SceneLayout) -> int:
    """The top row of every support: regions and the ground strip."""
    return max(70 if layout.regions else 0, 38 + _tower_height(layout))


def _ground_x(layout: SceneLayout) -> int:
    return 6 + len(layout.regions) * (region_width(layout) + REGION_GAP)


def canvas_size(layout: SceneLayout) -> tuple[int, int]:
    """(height, width) of the layout's images."""
    H = floor_row(layout) + (26 if layout.regions else 14)
    W = _ground_x(layout) + (_ground_width(layout) if layout.ground else 0) + 6
    return H, max(W, robot_width(layout) + 12 if layout.robot else 0)


def region_x(layout: SceneLayout, k: int) -> int:
    return 6 + k * (region_width(layout) + REGION_GAP)


def _true(task: Task, layout: SceneLayout, bits: np.ndarray) -> dict[str, list[list[str]]]:
    """role -> the argument lists of its true atoms, in feature order."""
    role_of = {p: r for r, p in layout.roles}
    out: dict[str, list[list[str]]] = {r: [] for r in role_of.values()}
    for f, b in zip(task.features, bits):
        if b:
            role = role_of.get(f.split("(")[0])
            if role is not None:
                out[role].append(atom_args(f))
    return out


def shape_of(layout: SceneLayout, item: str) -> str:
    if item in layout.containers:
        return CUP
    if layout.stacking or not layout.regions:
        return "box"
    return SHAPES[layout.items.index(item) % len(SHAPES)]


class _Scene:
    """One state's scene graph: what each item stands on, is in or hangs from, and its size."""

    def __init__(self, task: Task, layout: SceneLayout, bits: np.ndarray) -> None:
        self.layout = layout
        true = _true(task, layout, bits)
        known_items, known_regions, known_hands = set(layout.items), set(layout.regions), set(layout.hands)
        self.held: list[tuple[str, str | None]] = [(a[0], a[1] if len(a) > 1 else None) for a in true.get("held", [])]
        if not layout.hands and len(self.held) > 1:
            raise InputError(f"cannot draw a state holding {len(self.held)} items at once ({', '.join(h for h, _ in self.held)})")
        self.where: dict[str, str] = {}  # item -> what it stands on, in or hangs from
        self.above: dict[str, str] = {}  # support -> the item on it
        self.contents: dict[str, list[str]] = {}
        self.roots: dict[str, list[str]] = {}  # region -> the items standing on it
        self.bases: list[str] = [a[0] for a in true.get("base", [])]
        for item, region in true.get("place", []):
            self._put(item, region)
            self.roots.setdefault(region, []).append(item)
        for a, b in true.get("stack", []):
            if b in self.above or a in self.above.values():
                raise InputError(f"cannot draw two items on {b} or {a} on two items")
            self._put(a, b)
            self.above[b] = a
            if b in known_regions:
                self.roots.setdefault(b, []).append(a)
        for a, b in true.get("inside", []):
            self._put(a, b)
            self.contents.setdefault(b, []).append(a)
        for a in self.bases:
            self._put(a, "the ground")
        hands: dict[str, str] = {}
        for item, hand in self.held:
            if hand is not None:
                if hand not in known_hands:
                    raise InputError(f"cannot draw {item} held by {hand}, which is no gripper of the layout")
                if hand in hands:
                    raise InputError(f"cannot draw gripper {hand} holding two items ({hands[hand]}, {item})")
                hands[hand] = item
            self._put(item, "the gripper" if hand is None else hand)
        self.in_hand = hands
        agents = [a[0] for a in true.get("agent", [])]
        if len(agents) > 1:
            raise InputError(f"cannot draw the robot at {len(agents)} regions at once ({', '.join(agents)})")
        if agents and agents[0] not in known_regions:
            raise InputError(f"cannot draw the robot at {agents[0]}, which is no region of the layout")
        self.agent = agents[0] if agents else None
        for item in self.where:
            if item not in known_items:
                raise InputError(f"cannot draw {item}: the layout does not know it as an item")
        self.sizes: dict[str, tuple[int, int]] = {}
        for item in layout.items:
            self._size(item, ())

    def _put(self, item: str, support: str) -> None:
        if item in self.where:
            raise InputError(f"cannot draw {item} in two places")
        self.where[item] = support

    def _size(self, item: str, path: tuple[str, ...]) -> tuple[int, int]:
        if item in self.sizes:
            return self.sizes[item]
        if item in path:
            raise InputError(f"cannot draw {item} inside itself (a cycle)")
        w, h = item_size(self.layout, item)
        inner = [self._size(c, (*path, item)) for c in self.contents.get(item, ())]
        if inner:
            w = max(w, sum(cw for cw, _ in inner) + PAD * (len(inner) - 1) + 2 * (WALL + PAD))
            h = max(h, max(ch for _, ch in inner) + FLOOR + RIM)
        self.sizes[item] = (w, h)
        return w, h


def scene_boxes(task: Task, layout: SceneLayout, bits: np.ndarray, rng: np.random.Generator, *, instruct: bool) -> list[Box]:
    """The boxes to draw, back to front, for a valid state `bits`; `InputError` when the state
    cannot be drawn (an item in two places, a tower with a cycle, two items in one gripper)."""
    H, W = canvas_size(layout)
    sc = _Scene(task, layout, bits)
    floor = floor_row(layout)
    RW = region_width(layout)
    boxes: list[Box] = []
    drawn: set[str] = set()
    tops: list[tuple[int, int, int]] = []  # (top row, x0, x1) of supports a held item may hover over

    def pile(item: str, x: int, bottom: int) -> tuple[int, int, int]:
        """Draw `item` with its bottom row above `bottom`, what is in it and on it; the pile's top."""
        if item in drawn:
            raise InputError(f"cannot draw a tower through {item} twice (a cycle)")
        drawn.add(item)
        w, h = sc.sizes[item]
        boxes.append((bottom - h, bottom, x, x + w, layout.colour(item), shape_of(layout, item)))
        cx = x + WALL + PAD
        for c in sc.contents.get(item, ()):
            pile(c, cx, bottom - FLOOR)
            cx += sc.sizes[c][0] + PAD
        top = (bottom - h, x, x + w)
        on = sc.above.get(item)
        if on is not None:
            top = pile(on, x + (w - sc.sizes[on][0]) // 2, bottom - h)
        return top

    if layout.ground:
        boxes.append((floor, floor + 10, _ground_x(layout) - 6 if layout.regions else 0, W, TABLE, "box"))
    for k, region in enumerate(layout.regions):
        x0 = region_x(layout, k)
        boxes.append((floor, floor + REGION_H, x0, x0 + RW, layout.colour(region), "box"))
        tops.append((floor, x0, x0 + RW))
    if layout.ground:
        slots = rng.permutation(len(layout.items))
        wider = [max(0, sc.sizes[b][0] - BLOCK) for b in sc.bases]
        for t, base in enumerate(sc.bases):
            shift = sum(wider[u] for u in range(len(sc.bases)) if slots[u] < slots[t])
            x = _ground_x(layout) + int(slots[t]) * SLOT + shift + int(rng.integers(-2, 3))
            tops.append(pile(base, x, floor))
    for k, region in enumerate(layout.regions):
        x0 = region_x(layout, k)
        items = sc.roots.get(region, [])
        for j, item in enumerate(items):
            w = sc.sizes[item][0]
            cx = x0 + (j + 0.5) * RW / len(items) + rng.uniform(-2, 2)
            xi = int(round(min(max(cx - w / 2, x0), x0 + RW - w)))
            top = pile(item, xi, floor)
            if layout.stacking:
                tops.append(top)
    if layout.robot:
        boxes.extend(_robot(layout, sc, rng, instruct, tops, W, floor, pile))
    lost = [i for i in layout.items if i not in drawn and (i in sc.where or layout.ground)]
    if lost:
        i = lost[0]
        if i in sc.where:
            raise InputError(f"cannot draw {i}: it is on or in {sc.where[i]}, which is never drawn (a cycle, or no region)")
        raise InputError(f"cannot draw {i}: it is neither on the ground, on a region, on or in an item nor held")
    return boxes


def _robot(layout: SceneLayout, sc: _Scene, rng: np.random.Generator, instruct: bool, tops: list[tuple[int, int, int]],
           W: int, floor: int, pile) -> list[Box]:
    """The robot's boxes, and the held items' piles (drawn through `pile`)."""
    at = None
    if sc.agent is not None:
        k = layout.regions.index(sc.agent)
        at = (floor, region_x(layout, k), region_x(layout, k) + region_width(layout))
    if not layout.hands:  # the one gripper; its jaws cover a held item's sides
        if sc.held:
            item = sc.held[0][0]
            iw, ih = sc.sizes[item]
            x, y = W // 2 - iw // 2, GRIP_TOP + 6  # instruct: lifted to a fixed place in the air
            if at is not None:
                x = (at[1] + at[2]) // 2 - iw // 2 + (0 if instruct else int(rng.integers(-2, 3)))
                if not instruct:
                    y = floor - ih - int(rng.integers(2, 5))
            elif not instruct and tops:  # just above a support, as right after the pick
                top, x0, x1 = tops[int(rng.integers(0, len(tops)))]
                x = int(rng.integers(x0, max(x0 + 1, x1 - iw + 1)))
                y = top - ih - int(rng.integers(2, 5))  # 2-4 rows above: the contact margin is near 0
            pile(item, x, y + ih)
            return _gripper(y - 6, x - 3, iw + 6, ih)
        if at is not None:
            x = (at[1] + at[2]) // 2 - 8 + (0 if instruct else int(rng.integers(-2, 3)))
        else:
            x = int(rng.integers(6, max(7, W - 22))) if not instruct else W // 2 - 8
        return _gripper(GRIP_TOP, x, 16, 0)
    bw = robot_width(layout)
    carried = [(k, sc.in_hand[h]) for k, h in enumerate(layout.hands) if h in sc.in_hand]
    drop = max((sc.sizes[i][1] for _, i in carried), default=0)
    y = GRIP_TOP
    if at is not None:
        x = (at[1] + at[2]) // 2 - bw // 2 + (0 if instruct else int(rng.integers(-2, 3)))
        if not instruct and carried:
            y = floor - int(rng.integers(2, 5)) - drop - HAND_H - BODY_H
    elif instruct:
        x = W // 2 - bw // 2
    elif carried and tops:
        top, x0, x1 = tops[int(rng.integers(0, len(tops)))]
        x = int(rng.integers(x0, max(x0 + 1, x1 - bw + 1)))
        y = top - int(rng.integers(2, 5)) - drop - HAND_H - BODY_H
    else:
        x = int(rng.integers(6, max(7, W - bw - 6)))
    x = min(max(x, 0), W - bw)
    out: list[Box] = [(y, y + BODY_H, x, x + bw, GRIPPER, "box")]
    for k, hand in enumerate(layout.hands):
        hx = x + HAND_GAP + k * (HAND_W + HAND_GAP)
        out.append((y + BODY_H, y + BODY_H + HAND_H, hx, hx + HAND_W, layout.colour(hand), "box"))
    for k, item in carried:
        hx = x + HAND_GAP + k * (HAND_W + HAND_GAP)
        w, h = sc.sizes[item]
        pile(item, hx + (HAND_W - w) // 2, y + BODY_H + HAND_H + h)
    return out


def _gripper(y: int, x: int, width: int, grip: int) -> list[Box]:
    """Body (6 rows) and two jaws (5 columns wide) reaching `grip * 2 / 3` rows below the
    body, or 6 rows when empty; the jaws cover two outer columns on each side of a held item."""
    reach = max(6, grip * 2 // 3)
    return [
        (y, y + 6, x, x + width, GRIPPER, "box"),
        (y + 6, y + 6 + reach, x, x + 5, GRIPPER, "box"),
        (y + 6, y + 6 + reach, x + width - 5, x + width, GRIPPER, "box"),
    ]
