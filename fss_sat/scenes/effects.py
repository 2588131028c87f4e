"""The scene-level camera effects of `HARD`, applied to a frame after its scene is laid out.

`render.render_state` calls these only for the effects that are on, so a frame with them off
(`CLEAN`, `CAMERA`) draws nothing more from its generator and keeps its bytes:
- `arrange`: small items (each drawn at a random scale, its bottom kept on its support, a held
  item's top kept under the robot), items slid sideways partly in front of a neighbour and
  painted after it (occlusion by other items; 60% of the item stays over its own region), and
  look-alike clutter (smaller shapes of item colours, shifted by at most 30 levels, lying on
  the floor behind the items);
- `light`: a gain ramp across the frame in a random direction, a shadow (a darker rectangle)
  and a per-channel colour cast.
Nothing here reads the state: every box is moved, added or darkened as a camera would, and the
estimator sees only the pixels.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from fss_sat.scenes.layout import GRIPPER, SceneLayout

Box = tuple  # (y0, y1, x0, x1 (exclusive), colour, shape), as in `scene`
KEEP_OFF = 0.4  # an item slid in front of a neighbour may hang this much of its width off its region
COVER = (0.7, 1.0)  # the share of the neighbour's width a slid item covers, uniform


def arrange(boxes: list[Box], layout: SceneLayout, effects: Any, rng: np.random.Generator,
            height: int, width: int, shapes: Sequence[str]) -> list[Box]:
    """`boxes` with items shrunk (`effects.shrink`), slid in front of a neighbour
    (`effects.overlap`) and up to `effects.clutter` look-alikes added. Only free items move or
    shrink: nothing on them, and each standing on a support's top row or hanging from the
    robot (so towers, nests and grasps keep their contacts)."""
    out = list(boxes)
    item_colours = {tuple(layout.colour(i)) for i in layout.items}
    robot_colours = {GRIPPER, *(tuple(layout.colour(h)) for h in layout.hands)}
    items = [k for k, b in enumerate(out) if tuple(b[4]) in item_colours and b[5] in shapes]
    if not items:
        return out

    def touches(lower: Box, upper: Box) -> bool:  # `upper`'s bottom row on `lower`'s top row
        return lower[0] == upper[1] and lower[2] < upper[3] and upper[2] < lower[3]

    def free(k: int) -> bool:
        return not any(touches(out[k], b) for j, b in enumerate(out) if j != k and tuple(b[4]) in item_colours)

    if effects.shrink > 0:
        for k in items:
            y0, y1, x0, x1, colour, shape = out[k][:6]
            hangs = any(tuple(b[4]) in robot_colours and b[1] == y0 and b[2] < x1 and x0 < b[3] for b in out)
            stands = any(touches(b, out[k]) for j, b in enumerate(out) if j != k)
            s = rng.uniform(1.0 - effects.shrink, 1.0)
            if not free(k) or not (hangs or stands):
                continue
            w, h = x1 - x0, y1 - y0
            nw, nh = max(2, int(round(w * s))), max(2, int(round(h * s)))
            nx0 = x0 + (w - nw) // 2
            ny0 = y0 if hangs else y1 - nh  # a held item's top stays under the robot, a standing one's bottom on its support
            out[k] = (ny0, ny0 + nh, nx0, nx0 + nw, colour, shape, *out[k][6:])
    if effects.overlap > 0:
        out = _overlap(out, [k for k in items if free(k)], layout, effects.overlap, rng)
    if effects.clutter > 0:
        size = (float(np.mean([out[k][3] - out[k][2] for k in items])), float(np.mean([out[k][1] - out[k][0] for k in items])))
        out = _clutter(out, min(items), size, layout, effects.clutter, rng, height, width, shapes)
    return out


def _overlap(out: list[Box], items: list[int], layout: SceneLayout, p: float, rng: np.random.Generator) -> list[Box]:
    """Each of `items` standing on a region, with probability `p`, slides towards the nearest
    other one (on any region) to cover 70-100% of its width, keeping at least 60% of its own
    width over its own region, and is painted after every item."""
    region_colours = {tuple(layout.colour(r)) for r in layout.regions}
    regions = [b for b in out if tuple(b[4]) in region_colours]

    def support(b: Box) -> Box | None:
        cx = (b[2] + b[3]) / 2
        return next((r for r in regions if r[0] == b[1] and r[2] <= cx < r[3]), None)

    standing = [k for k in items if support(out[k]) is not None]
    front: list[int] = []
    for k in standing:
        if len(standing) < 2 or rng.random() >= p:
            continue
        reg = support(out[k])
        y0, y1, x0, x1 = out[k][:4]
        cx = (x0 + x1) / 2
        j = min((m for m in standing if m != k), key=lambda m: (abs((out[m][2] + out[m][3]) / 2 - cx), m))
        oj, w, f = out[j], x1 - x0, rng.uniform(*COVER)
        cover = int(round(f * (oj[3] - oj[2])))
        nx0 = oj[2] + cover - w if (oj[2] + oj[3]) / 2 >= cx else oj[3] - cover
        lo, hi = reg[2] - KEEP_OFF * w, reg[3] - (1.0 - KEEP_OFF) * w  # 60% of it stays over its own region
        nx0 = int(math.floor(min(max(nx0, lo), hi)))
        out[k] = (y0, y1, nx0, nx0 + w, *out[k][4:])
        front.append(k)
    if not front:
        return out
    order = [k for k in range(len(out)) if k not in front]
    at = sum(1 for k in order if k <= max(items))  # after the other items, before the robot
    return [out[k] for k in order[:at]] + [out[k] for k in front] + [out[k] for k in order[at:]]


def _clutter(out: list[Box], first: int, size: tuple[float, float], layout: SceneLayout, n_max: int,
             rng: np.random.Generator, height: int, width: int, shapes: Sequence[str]) -> list[Box]:
    """0..`n_max` look-alikes (uniform), each 50-90% of the items' mean (shrunk) `size`, lying
    anywhere on the floor, inserted before box `first` (behind the items). None stands on a
    support: a lost item is then read where its look-alike lies, off every support (an invalid
    state), not on another support (a valid wrong one)."""
    n = int(rng.integers(0, n_max + 1))
    if n == 0:
        return out
    w0, h0 = size
    extra: list[Box] = []
    for _ in range(n):
        base = np.asarray(layout.colour(layout.items[int(rng.integers(0, len(layout.items)))]), dtype=float)
        colour = tuple(int(v) for v in np.clip(base + rng.integers(-30, 31, 3), 0, 255))
        shape = shapes[int(rng.integers(0, len(shapes)))]
        s = rng.uniform(0.5, 0.9)  # smaller than the item: it wins only where the item is hidden or lost
        w, h = max(3, int(round(w0 * s))), max(3, int(round(h0 * s)))
        x, y = int(rng.integers(0, max(1, width - w))), int(rng.integers(0, max(1, height - h)))
        extra.append((y, y + h, x, x + w, colour, shape))
    return out[:first] + extra + out[first:]


def light(img: np.ndarray, effects: Any, rng: np.random.Generator) -> np.ndarray:
    """`img` (float, H x W x 3) times a gain ramp (`effects.gradient`), a shadow
    (`effects.shadow`) and a per-channel cast (`effects.cast`)."""
    H, W = img.shape[:2]
    gain = np.ones((H, W))
    if effects.gradient > 0:
        a, theta = rng.uniform(0.0, effects.gradient), rng.uniform(0.0, 2.0 * math.pi)
        yy, xx = np.mgrid[0:H, 0:W]
        u = ((xx - (W - 1) / 2) * math.cos(theta) + (yy - (H - 1) / 2) * math.sin(theta)) / (math.hypot(H, W) / 2)
        gain *= 1.0 + a * u
    if effects.shadow > 0 and rng.random() < effects.shadow:
        h, w = int(rng.integers(H // 4, H // 2 + 1)), int(rng.integers(W // 4, W // 2 + 1))
        y, x = int(rng.integers(0, H - h + 1)), int(rng.integers(0, W - w + 1))
        gain[y : y + h, x : x + w] *= 1.0 - rng.uniform(0.25, 0.5)
    img = img * gain[:, :, None]
    if effects.cast > 0:
        img = img * (1.0 + rng.uniform(-effects.cast, effects.cast, 3))
    return img
