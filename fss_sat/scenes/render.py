"""Render a state as an RGB image (numpy, uint8 `H x W x 3`), deterministic per seed.

Items are coloured shapes (boxes, discs, cones, open boxes) standing on coloured regions (tables,
table sections, rooms, pegs), stacked in towers or nested in one another, on a region or the
ground; a steel robot holds items in its gripper's jaws or under its named hands (where the
boxes go: `fss_sat.scenes.scene`). Two variants, as in the seed paper:
- `instruct=False` (the `vision` preset): a held item hangs two to four rows above a support,
  as right after a pick: the grasp is ambiguous in the image;
- `instruct=True`: a held item is lifted to a fixed place in the air.
`CameraEffects` then applies per-frame brightness, blur, sensor noise, a grey occluder and a
look-alike distractor, each drawn from the frame's generator (`CAMERA`); `HARD` adds small and
overlapping items, clutter and uneven light (`fss_sat.scenes.effects`). `save_png` writes the image.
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
from fss_sat.scenes.effects import arrange, light
from fss_sat.scenes.layout import BACKGROUND, SceneLayout
from fss_sat.scenes.scene import CUP, FLOOR, SHAPES, WALL, canvas_size, scene_boxes


@dataclass(frozen=True, slots=True)
class CameraEffects:
    """Per-frame camera effects: gain uniform in `[1 - brightness, 1 + brightness]`, a 3x3 box
    blur with probability `blur`, Gaussian sensor noise of `noise` grey levels, a grey occluding
    rectangle with probability `occluder`, and with probability `distractor` a box whose colour
    is an item's, shifted by at most 30 levels, lying on the floor.

    The rest is off by default (`fss_sat.scenes.effects`): items drawn at a scale uniform in
    `[1 - shrink, 1]`; each standing item, with probability `overlap`, slid partly in front of
    its nearest neighbour; up to `clutter` look-alikes of item colours; a gain ramp of up to
    `gradient` across the frame; a shadow with probability `shadow`; a per-channel colour cast
    uniform in `[1 - cast, 1 + cast]`."""

    brightness: float = 0.0
    blur: float = 0.0
    noise: float = 0.0
    occluder: float = 0.0
    distractor: float = 0.0
    shrink: float = 0.0
    overlap: float = 0.0
    clutter: int = 0
    gradient: float = 0.0
    shadow: float = 0.0
    cast: float = 0.0

    def __post_init__(self) -> None:
        for name in ("brightness", "blur", "occluder", "distractor", "overlap", "shadow"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InputError(f"camera effect {name} must lie in [0, 1], got {v}")
        if not 0.0 <= self.noise <= 64.0:
            raise InputError(f"camera noise must lie in [0, 64] grey levels, got {self.noise}")
        for name, hi in (("shrink", 0.9), ("gradient", 0.9), ("cast", 0.5)):
            v = getattr(self, name)
            if not 0.0 <= v <= hi:
                raise InputError(f"camera effect {name} must lie in [0, {hi}], got {v}")
        if isinstance(self.clutter, bool) or not isinstance(self.clutter, int) or not 0 <= self.clutter <= 16:
            raise InputError(f"camera clutter must be a whole number of look-alikes in [0, 16], got {self.clutter!r}")

    @property
    def rearranges(self) -> bool:
        """Whether the effects move, shrink or add boxes (`effects.arrange`)."""
        return self.shrink > 0 or self.overlap > 0 or self.clutter > 0

    @property
    def relights(self) -> bool:
        """Whether the effects relight the frame (`effects.light`)."""
        return self.gradient > 0 or self.shadow > 0 or self.cast > 0


CLEAN = CameraEffects()
CAMERA = CameraEffects(brightness=0.2, blur=0.5, noise=6.0, occluder=0.3, distractor=0.3)
#: CAMERA, blurred always, with small and overlapping items, clutter and uneven light: tuned so
#: that the zero-shot estimator's errors reach the seed paper's level on tables (docs/vision.md)
HARD = CameraEffects(brightness=0.2, blur=1.0, noise=6.0, occluder=0.3, distractor=0.3, shrink=0.6, overlap=1.0,
                     clutter=8, gradient=0.1, shadow=0.15, cast=0.03)

Box = tuple  # (y0, y1, x0, x1 (exclusive), colour) or the same plus a shape from SHAPES


def _paint(img: np.ndarray, y0: int, y1: int, x0: int, x1: int, colour: tuple, shape: str = "box") -> None:
    """Fill a box, or the disc, cone (apex up, base on the bottom row) or cup (open box) inscribed in it."""
    H, W = img.shape[:2]
    ya, yb, xa, xb = max(0, y0), min(H, y1), max(0, x0), min(W, x1)
    if ya >= yb or xa >= xb:
        return
    if shape == "box":
        img[ya:yb, xa:xb] = colour
        return
    if shape == CUP:  # an open box: two walls and a floor
        for b in ((y0, y1, x0, x0 + WALL), (y0, y1, x1 - WALL, x1), (y1 - FLOOR, y1, x0, x1)):
            _paint(img, *b, colour)
        return
    h, w = y1 - y0, x1 - x0
    yy, xx = np.mgrid[ya - y0 : yb - y0, xa - x0 : xb - x0] + 0.5
    if shape == "disc":
        mask = ((yy - h / 2) / (h / 2)) ** 2 + ((xx - w / 2) / (w / 2)) ** 2 <= 1.0
    else:  # cone: width grows from the apex at the top to the full box at the bottom
        mask = np.abs(xx - w / 2) <= (yy / h) * (w / 2) + 0.5
    img[ya:yb, xa:xb][mask] = colour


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
    if effects.rearranges:  # off in CLEAN and CAMERA: they draw nothing more from the generator
        boxes = arrange(boxes, layout, effects, rng, H, W, SHAPES)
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
    if effects.relights:
        img = light(img, effects, rng)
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
