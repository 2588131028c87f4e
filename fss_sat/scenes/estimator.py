"""A zero-shot image estimator: per-atom probabilities from pixels, with no labels.

Like a VLM told the object names, `ImageEstimator` is told only each object's colour (the
`SceneLayout`) and what each predicate's role means geometrically. Per image:
1. the gain is estimated from the floor (the pixels whose chromaticity is the background's),
   and divided out;
2. every object (and the robot's steel, and the ground's table) is segmented by colour
   distance to its known colour (all colours in one matrix product), keeping the largest
   4-connected component (`scipy.ndimage.label`);
3. every atom gets a soft margin from geometry, mapped through a sigmoid:
   - standing on a support (`place`, `stack`, `base`): the horizontal overlap with the
     support, and the gap between the item's bottom row and the support's top row;
   - `inside`: the item within the container's walls, its bottom on the container's floor;
   - `held (item)`: the overlap with the gripper and the gap to the gripper's body;
     `held (item, gripper)`: the overlap with that hand and the gap below it;
   - `agent`: the robot body's overlap with the region;
   - `empty`: minus the strongest `held` margin (of that gripper); `clear`: minus the
     strongest margin of an item on it, in it, or of it being held.
An atom whose objects are not of the kinds its role needs (`at-robby(ball1)` in an untyped
domain: a ball is no region of the layout) gets the lowest margin: that is the layout, not the
state. An object too small to see (hidden by the gripper, an occluder, or lost to a colour
shift) gets margins near 0: the estimator says it does not know. Every error comes from the
pixels.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.scenes.layout import BACKGROUND, GRIPPER, TABLE, SceneLayout, atom_args, layout_for
from fss_sat.scenes.scene import FLOOR, WALL

P_MIN = 1e-6
MIN_PIXELS = 6  # fewer pixels than this: the object is not seen
Z_MAX = 8.0


def image_batch(images: Any) -> list:
    """`images` as a list of images: one image (an `H x W x 3` array, a grayscale `H x W` array or
    a PIL image) becomes a batch of one; `InputError` for None, text or a non-sequence."""
    if images is None or isinstance(images, (str, bytes)):
        raise InputError(f"images must be an image (H x W x 3 uint8 array or PIL image) or a sequence of them, "
                         f"got {type(images).__name__}")
    if isinstance(images, np.ndarray) and images.ndim == 2:
        return [images]  # one grayscale image, not a batch of rows
    if _is_image(images):
        return [images]
    try:
        return list(images)
    except TypeError:
        raise InputError(f"images must be an image or a sequence of images, got {type(images).__name__}") from None


def _bbox(mask: np.ndarray) -> tuple[int, int, int, int, int] | None:
    """(y0, y1, x0, x1, pixels) of the largest 4-connected component (inclusive bounds)."""
    from scipy import ndimage

    lab, n = ndimage.label(mask)
    if n == 0:
        return None
    sizes = np.bincount(lab.ravel())[1:]
    k = int(np.argmax(sizes)) + 1
    if sizes[k - 1] < MIN_PIXELS:
        return None
    ys, xs = ndimage.find_objects(lab, max_label=k)[k - 1]
    return ys.start, ys.stop - 1, xs.start, xs.stop - 1, int(sizes[k - 1])


def _overlap(a: tuple, b: tuple) -> float:
    """Fraction of `a`'s columns that `b` spans."""
    lo, hi = max(a[2], b[2]), min(a[3], b[3])
    return max(0, hi - lo + 1) / (a[3] - a[2] + 1)


def _rest_margin(item: tuple | None, support: tuple | None) -> float:
    """How clearly `item` stands on `support`: the smaller of a column-overlap margin and a
    contact margin (0 rows between the item's bottom and the support's top: +3.2; 2 rows: 0)."""
    if item is None or support is None:
        return -0.5  # one of them unseen: no evidence
    gap = support[0] - (item[1] + 1)
    return min(10.0 * (_overlap(item, support) - 0.5), 1.6 * (2.0 - abs(gap)))


def _held_margin(item: tuple | None, gripper: tuple | None) -> float:
    """How clearly the gripper holds `item`: columns inside the gripper, and the item's top
    row against the gripper body's bottom row (6 rows below its top)."""
    if gripper is None:
        return 0.0
    if item is None:
        return 0.0  # unseen: perhaps hidden in the gripper
    gap = item[0] - (gripper[0] + 6)
    return min(10.0 * (_overlap(item, gripper) - 0.5), 1.6 * (2.0 - abs(gap)))


def _inside_margin(item: tuple | None, box: tuple | None) -> float:
    """How clearly `item` is inside the open `box`: columns within its walls, and the item's
    bottom row on the box's floor (the floor's top row is `FLOOR` rows above the box's bottom;
    one level deeper is `FLOOR` rows higher, at margin -5)."""
    if item is None or box is None:
        return -0.5
    gap = (box[1] - FLOOR + 1) - (item[1] + 1)
    inner = (box[0], box[1], box[2] + WALL, box[3] - WALL)
    return min(10.0 * (_overlap(item, inner) - 0.5), 2.0 * (1.5 - abs(gap)))


def _hand_margin(item: tuple | None, hand: tuple | None) -> float:
    """How clearly `item` hangs from `hand`: columns under the hand, top row just below it."""
    if hand is None:
        return 0.0  # the hand unseen: no evidence either way
    if item is None:
        return -0.5  # nothing hides an item under a hand: one unseen hangs from no hand
    gap = item[0] - (hand[1] + 1)
    return min(10.0 * (_overlap(item, hand) - 0.5), 1.6 * (2.0 - abs(gap)))


def _agent_margin(body: tuple | None, region: tuple | None) -> float:
    """How clearly the robot is at `region`: the share of its body's columns over the region."""
    if body is None or region is None:
        return 0.0
    return 10.0 * (_overlap(body, region) - 0.5)


WORKING_SIZE = 1024
"""Images larger than this many pixels on a side are read every k-th pixel (k the smallest
that brings the longer side to at most this): the estimate depends on relative geometry only."""


class ImageEstimator:
    """`ImageEstimator(task, layout=None, tolerance=48)`: probabilities `N x F` from images.

    `estimate_probabilities(images)` takes one image or a sequence (`H x W x 3` uint8 arrays or
    PIL images) and returns a row per image in feature order; `estimate_dict(image)` gives
    one image's probabilities keyed by atom name, as s3e-style estimators do.
    """

    def __init__(self, task: Task, layout: SceneLayout | None = None, *, tolerance: float = 48.0) -> None:
        self.task = task
        self.layout = layout if layout is not None else layout_for(task)
        if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not math.isfinite(tolerance) \
                or not tolerance > 0:
            raise InputError(f"colour tolerance must be a positive number, got {tolerance!r}")
        self.tolerance = float(tolerance)
        self._roles = {p: r for r, p in self.layout.roles}
        missing = sorted({f.split("(")[0] for f in task.features} - set(self._roles))
        if missing:
            raise InputError(f"layout for {task.domain_name}: predicate(s) {', '.join(missing)} have no visual role")
        self._atoms = [(self._roles[f.split("(")[0]], atom_args(f)) for f in task.features]
        self._kinds = [self._of_kind(role, args) for role, args in self._atoms]

    def _of_kind(self, role: str, args: list[str]) -> bool:
        """Whether an atom's objects are of the kinds its role needs (items, regions, grippers)."""
        L = self.layout
        items, regions, hands = set(L.items), set(L.regions), set(L.hands)
        need = {"place": (items, regions), "held": (items, hands), "empty": (hands,), "agent": (regions,),
                "stack": (items, items | regions), "inside": (items, items), "base": (items,), "clear": (items | regions,)}[role]
        return all(a in kind for a, kind in zip(args, need))

    # ------------------------------------------------------------------ pixels
    def _normalised(self, image: Any) -> np.ndarray:
        arr = np.asarray(image.convert("RGB") if hasattr(image, "convert") else image)
        if arr.ndim == 2:  # grayscale H x W: the same value in every channel
            arr = np.repeat(arr[:, :, None], 3, axis=2)
        if arr.ndim != 3 or arr.shape[2] != 3:
            raise InputError(f"an image must be H x W x 3 (RGB) or H x W (gray), got shape {arr.shape}")
        if arr.shape[0] == 0 or arr.shape[1] == 0:
            raise InputError(f"the image is empty (shape {arr.shape})")
        step = -(-max(arr.shape[:2]) // WORKING_SIZE)
        if step > 1:  # read at the working size: the geometry is relative, time and memory are bounded
            arr = arr[::step, ::step]
        if arr.dtype != np.uint8:  # a float image in [0, 1] would be read as black: say so
            raise InputError(f"an image must be uint8 RGB (0-255), got dtype {arr.dtype}")
        img = arr.astype(np.float64)
        bg = np.asarray(BACKGROUND, dtype=np.float64)
        s = img.sum(axis=2, keepdims=True)
        chroma = img / np.maximum(s, 1.0)
        near = np.abs(chroma - bg / bg.sum()).max(axis=2) < 0.02
        if near.sum() >= 16:
            gain = float(np.median((img[near] @ bg) / (bg @ bg)))
            if gain > 0.2:
                img = img / gain
        return img

    def _segment(self, img: np.ndarray, colours: list[tuple[int, int, int]]) -> list[tuple | None]:
        """The largest component of each colour's pixels (within `tolerance`), all colours at
        once: squared distances as `|x|^2 - 2 x.c + |c|^2`, one matrix product."""
        H, W, _ = img.shape
        X = img.reshape(-1, 3)
        C = np.asarray(colours, dtype=np.float64)
        d2 = (X * X).sum(axis=1)[:, None] - 2.0 * (X @ C.T) + (C * C).sum(axis=1)[None, :]
        masks = d2 < self.tolerance**2
        return [_bbox(masks[:, k].reshape(H, W)) for k in range(len(colours))]

    def margins(self, image: Any) -> np.ndarray:
        """The log-odds (margins) per feature for one image."""
        img = self._normalised(image)
        L = self.layout
        names = (*L.regions, *L.items, *L.hands)
        found = self._segment(img, [L.colour(n) for n in names] + [GRIPPER, TABLE])
        seen = dict(zip(names, found))
        gripper = found[len(names)]
        table = found[len(names) + 1] if L.ground else None
        if L.hands:
            grip = {(i, h): _hand_margin(seen[i], seen[h]) for i in L.items for h in L.hands}
            held = {i: max(grip[i, h] for h in L.hands) for i in L.items}
        else:
            grip = {}
            held = {i: _held_margin(seen[i], gripper) for i in L.items}
        z = np.zeros(self.task.n_features)
        for k, (role, args) in enumerate(self._atoms):
            if not self._kinds[k]:
                z[k] = -Z_MAX
            elif role in ("place", "stack"):  # geometry alone: a held item hanging just above looks as if it stood
                z[k] = _rest_margin(seen[args[0]], seen[args[1]])
            elif role == "inside":
                z[k] = _inside_margin(seen[args[0]], seen[args[1]])
            elif role == "base":
                z[k] = _rest_margin(seen[args[0]], table)
            elif role == "held":
                z[k] = grip[args[0], args[1]] if len(args) == 2 else held[args[0]]
            elif role == "empty":
                if args:
                    z[k] = -max((grip[i, args[0]] for i in L.items), default=-Z_MAX)
                else:
                    z[k] = -max(held.values(), default=-Z_MAX)
            elif role == "agent":
                z[k] = _agent_margin(gripper, seen[args[0]])
            elif role == "clear":
                x = args[0]
                evidence = [_rest_margin(seen[b], seen[x]) for b in L.items if b != x]
                if L.nesting:
                    evidence += [_inside_margin(seen[b], seen[x]) for b in L.items if b != x]
                if x in held and L.predicate("held") is not None:
                    evidence.append(held[x])
                z[k] = -max(evidence, default=-Z_MAX)
        return np.clip(z, -Z_MAX, Z_MAX)

    # ------------------------------------------------------------------ public
    def estimate_probabilities(self, images: Any) -> np.ndarray:
        """Probabilities `N x F` (feature order) for one image or a sequence of images."""
        batch = image_batch(images)
        out = np.empty((len(batch), self.task.n_features))
        for r, image in enumerate(batch):
            try:
                out[r] = self.margins(image)
            except InputError as e:
                raise InputError(f"image {r + 1}: {e}") from None
        from scipy.special import expit

        return np.clip(expit(out), P_MIN, 1.0 - P_MIN)

    def estimate_dict(self, image: Any) -> dict[str, float]:
        """One image's probabilities keyed by atom name (`"on-table(milk-carton,wood-table)"`)."""
        row = self.estimate_probabilities(image)[0]
        return {f: float(p) for f, p in zip(self.task.features, row)}


def _is_image(x: Any) -> bool:
    if isinstance(x, np.ndarray):
        return x.ndim == 3
    return hasattr(x, "mode") and hasattr(x, "size") and not isinstance(x, Sequence)
