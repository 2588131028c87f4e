"""Render a state as an RGB image (numpy, uint8 `H x W x 3`), deterministic per seed.

Items are coloured shapes (boxes, discs, cones) standing on coloured regions (tables, table
sections), or blocks stacked in towers on a table (blocksworld); a steel gripper holds at most one item, its jaws covering the
item's sides. Two variants, as in the seed paper:
- `instruct=False` (the `vision` preset): a held item hangs two to four rows above a support,
  as right after a pick: the grasp is ambiguous in the image;
- `instruct=True`: a held item is lifted to a fixed place in the air.
`CameraEffects` then applies per-frame brightness, blur, sensor noise, a grey occluder and a
look-alike distractor, each drawn from the frame's generator. `save_png` writes the image.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.features import rng_of
from fss_sat.scenes.layout import BACKGROUND, GRIPPER, TABLE, SceneLayout

ITEM_W, ITEM_H = 10, 12  # tables / realrobot items
BLOCK = 12  # blocksworld block side
REGION_W, REGION_H, REGION_GAP = 44, 12, 6
SLOT = 18  # blocksworld tower slot
GRIP_TOP = 4  # gripper body's top row


@dataclass(frozen=True, slots=True)
class CameraEffects:
    """Per-frame camera effects: gain uniform in `[1 - brightness, 1 + brightness]`, a 3x3 box
    blur with probability `blur`, Gaussian sensor noise of `noise` grey levels, a grey occluding
    rectangle with probability `occluder`, and with probability `distractor` a box whose colour
    is an item's, shifted by at most 30 levels, lying on the floor."""

    brightness: float = 0.0
    blur: float = 0.0
    noise: float = 0.0
    occluder: float = 0.0
    distractor: float = 0.0

    def __post_init__(self) -> None:
        for name in ("brightness", "blur", "occluder", "distractor"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InputError(f"camera effect {name} must lie in [0, 1], got {v}")
        if not 0.0 <= self.noise <= 64.0:
            raise InputError(f"camera noise must lie in [0, 64] grey levels, got {self.noise}")


CLEAN = CameraEffects()
CAMERA = CameraEffects(brightness=0.2, blur=0.5, noise=6.0, occluder=0.3, distractor=0.3)

Box = tuple  # (y0, y1, x0, x1 (exclusive), colour) or the same plus a shape from SHAPES
SHAPES = ("box", "disc", "cone")  # items of tables-like domains cycle through them; blocks are boxes


def canvas_size(layout: SceneLayout) -> tuple[int, int]:
    """(height, width) of the layout's images."""
    if layout.stacking:
        n = len(layout.items)
        return 40 + BLOCK * (n + 1), 12 + SLOT * max(n, 2)
    return 96, 12 + len(layout.regions) * (REGION_W + REGION_GAP)


def _args(atom: str) -> list[str]:
    return atom[atom.index("(") + 1 : -1].split(",") if "(" in atom else []


def _true(task: Task, layout: SceneLayout, bits: np.ndarray, role: str) -> list[list[str]]:
    pred = layout.predicate(role)
    return [] if pred is None else [_args(f) for f, b in zip(task.features, bits) if b and f.split("(")[0] == pred]


def scene_boxes(task: Task, layout: SceneLayout, bits: np.ndarray, rng: np.random.Generator, *, instruct: bool) -> list[Box]:
    """The boxes to draw, back to front, for a valid state `bits`; `InputError` when the state
    cannot be drawn (an item in two places, a tower with a cycle, two items held)."""
    H, W = canvas_size(layout)
    held = [a[0] for a in _true(task, layout, bits, "held")]
    if len(held) > 1:
        raise InputError(f"cannot draw a state holding {len(held)} items at once ({', '.join(held)})")
    boxes: list[Box] = []
    tops: list[tuple[int, int, int]] = []  # (top row, x0, x1) of supports a held item may hover over
    if layout.stacking:
        table_top = H - 14
        boxes.append((table_top, table_top + 10, 0, W, TABLE))
        above: dict[str, str] = {}
        for a, b in _true(task, layout, bits, "stack"):
            if b in above or a in above.values():
                raise InputError(f"cannot draw two blocks on {b} or {a} on two blocks")
            above[b] = a
        bases = [a[0] for a in _true(task, layout, bits, "base")]
        slots = rng.permutation(len(layout.items))
        placed: set[str] = set()
        for t, base in enumerate(bases):
            x = 6 + int(slots[t]) * SLOT + int(rng.integers(-2, 3))
            y, block = table_top, base
            while block is not None:
                if block in placed:
                    raise InputError(f"cannot draw a tower through {block} twice (a cycle)")
                placed.add(block)
                boxes.append((y - BLOCK, y, x, x + BLOCK, layout.colour(block)))
                y -= BLOCK
                block = above.get(block)
            tops.append((y, x, x + BLOCK))
        missing = [b for b in layout.items if b not in placed and b not in held]
        if missing:
            raise InputError(f"cannot draw block {missing[0]}: it is neither on the table, on a block nor held")
        iw, ih = BLOCK, BLOCK
    else:
        y_top = 70
        where: dict[str, list[str]] = {}
        for item, region in _true(task, layout, bits, "place"):
            where.setdefault(region, []).append(item)
        seen: set[str] = set()
        for k, region in enumerate(layout.regions):
            x0 = 6 + k * (REGION_W + REGION_GAP)
            boxes.append((y_top, y_top + REGION_H, x0, x0 + REGION_W, layout.colour(region)))
            tops.append((y_top, x0, x0 + REGION_W))
        for k, region in enumerate(layout.regions):
            x0 = 6 + k * (REGION_W + REGION_GAP)
            items = where.get(region, [])
            for j, item in enumerate(items):
                if item in seen:
                    raise InputError(f"cannot draw {item} in two places")
                seen.add(item)
                cx = x0 + (j + 0.5) * REGION_W / len(items) + rng.uniform(-2, 2)
                xi = int(round(min(max(cx - ITEM_W / 2, x0), x0 + REGION_W - ITEM_W)))
                boxes.append((y_top - ITEM_H, y_top, xi, xi + ITEM_W, layout.colour(item), _shape(layout, item)))
        iw, ih = ITEM_W, ITEM_H
    if held:
        x, y = W // 2 - iw // 2, GRIP_TOP + 6  # instruct: lifted to a fixed place in the air
        if not instruct and tops:  # just above a support, as right after the pick
            top, x0, x1 = tops[int(rng.integers(0, len(tops)))]
            x = int(rng.integers(x0, max(x0 + 1, x1 - iw + 1)))
            y = top - ih - int(rng.integers(2, 5))  # 2-4 rows above: the contact margin is near 0
        boxes.append((y, y + ih, x, x + iw, layout.colour(held[0]), "box" if layout.stacking else _shape(layout, held[0])))
        boxes.extend(_gripper(y - 6, x - 3, iw + 6, ih))
    else:
        x = int(rng.integers(6, max(7, W - 22))) if not instruct else W // 2 - 8
        boxes.extend(_gripper(GRIP_TOP, x, 16, 0))
    return boxes


def _shape(layout: SceneLayout, item: str) -> str:
    return SHAPES[layout.items.index(item) % len(SHAPES)]


def _paint(img: np.ndarray, y0: int, y1: int, x0: int, x1: int, colour: tuple, shape: str = "box") -> None:
    """Fill a box, or the disc or cone (apex up, base on the bottom row) inscribed in it."""
    H, W = img.shape[:2]
    ya, yb, xa, xb = max(0, y0), min(H, y1), max(0, x0), min(W, x1)
    if ya >= yb or xa >= xb:
        return
    if shape == "box":
        img[ya:yb, xa:xb] = colour
        return
    h, w = y1 - y0, x1 - x0
    yy, xx = np.mgrid[ya - y0 : yb - y0, xa - x0 : xb - x0] + 0.5
    if shape == "disc":
        mask = ((yy - h / 2) / (h / 2)) ** 2 + ((xx - w / 2) / (w / 2)) ** 2 <= 1.0
    else:  # cone: width grows from the apex at the top to the full box at the bottom
        mask = np.abs(xx - w / 2) <= (yy / h) * (w / 2) + 0.5
    img[ya:yb, xa:xb][mask] = colour


def _gripper(y: int, x: int, width: int, grip: int) -> list[Box]:
    """Body (6 rows) and two jaws (5 columns wide) reaching `grip * 2 / 3` rows below the
    body, or 6 rows when empty; the jaws cover two outer columns on each side of a held item."""
    reach = max(6, grip * 2 // 3)
    return [
        (y, y + 6, x, x + width, GRIPPER),
        (y + 6, y + 6 + reach, x, x + 5, GRIPPER),
        (y + 6, y + 6 + reach, x + width - 5, x + width, GRIPPER),
    ]


def render_state(
    task: Task,
    layout: SceneLayout,
    bits: np.ndarray,
    *,
    effects: CameraEffects = CLEAN,
    instruct: bool = True,
    random_state: Any = None,
) -> np.ndarray:
    """One state as an `H x W x 3` uint8 image; the same seed gives the same bytes."""
    row = np.asarray(bits, dtype=bool)
    if row.shape != (task.n_features,):
        raise InputError(f"a state to render needs {task.n_features} features, got shape {row.shape}")
    rng = rng_of(random_state)
    H, W = canvas_size(layout)
    img = np.empty((H, W, 3), dtype=np.float64)
    img[:] = BACKGROUND
    boxes = scene_boxes(task, layout, row, rng, instruct=instruct)
    if rng.random() < effects.distractor and layout.items:
        base = np.asarray(layout.colour(layout.items[int(rng.integers(0, len(layout.items)))]), dtype=float)
        colour = tuple(int(v) for v in np.clip(base + rng.integers(-30, 31, 3), 0, 255))
        y = H - 10 if not layout.stacking else 20
        x = int(rng.integers(0, W - 8))
        boxes.insert(0 if layout.stacking else len(boxes), (y, y + 8, x, x + 8, colour))
    if rng.random() < effects.occluder:
        h, w = int(rng.integers(10, 24)), int(rng.integers(10, 24))
        y, x = int(rng.integers(0, H - h)), int(rng.integers(0, W - w))
        boxes.append((y, y + h, x, x + w, (128, 128, 128)))
    for box in boxes:
        _paint(img, *box)
    gain = 1.0 + rng.uniform(-effects.brightness, effects.brightness)
    img *= gain
    if rng.random() < effects.blur:
        pad = np.pad(img, ((1, 1), (1, 1), (0, 0)), mode="edge")
        img = sum(pad[dy : dy + H, dx : dx + W] for dy in range(3) for dx in range(3)) / 9.0
    if effects.noise > 0:
        img = img + rng.normal(0.0, effects.noise, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def render_states(
    task: Task,
    layout: SceneLayout,
    states: np.ndarray,
    *,
    effects: CameraEffects = CLEAN,
    instruct: bool = True,
    seed: int = 0,
) -> list[np.ndarray]:
    """Every row of `states` rendered, frame `k` from the generator seeded `[seed, k]` (so a
    frame's image does not depend on the others)."""
    S = np.asarray(states, dtype=bool)
    if S.ndim != 2:
        raise InputError(f"states to render must be 2-D (N, F), got shape {S.shape}")
    out = []
    for k, row in enumerate(S):
        try:
            out.append(render_state(task, layout, row, effects=effects, instruct=instruct, random_state=np.random.default_rng([seed, k])))
        except InputError as e:
            raise InputError(f"state row {k + 1}: {e}") from None
    return out


def save_png(image: np.ndarray, path: str | Path) -> None:
    """Write an image as PNG (Pillow; no timestamps or metadata, so the bytes are reproducible)."""
    try:
        from PIL import Image
    except ImportError:
        raise InputError("writing PNG images needs Pillow: pip install 'fss_sat[vision]'") from None

    Image.fromarray(np.asarray(image, dtype=np.uint8), mode="RGB").save(str(path), format="PNG", optimize=False)


def write_pngs(images: Sequence[np.ndarray], directory: str | Path, stem: str = "frame") -> list[Path]:
    """`stem_00001.png`, ... under `directory` (created), one per image."""
    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, img in enumerate(images):
        p = root / f"{stem}_{k + 1:05d}.png"
        save_png(img, p)
        paths.append(p)
    return paths
