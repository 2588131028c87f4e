"""A learned image estimator: a small torch CNN trained on renderings of training states.

`ImageEstimator` is zero-shot (told the colours, scoring hand-written geometry); the seed
paper's estimators are learned. `LearnedImageEstimator.fit(task, layout, states)` renders the
training states (under the given camera effects, from its own render seed), trains a CNN with
one sigmoid output per feature on them (binary cross-entropy, Adam, the best epoch on a
validation split kept), and `estimate_probabilities(images)` reads held-out images.

What is held out: `fit(..., exclude=states)` drops every training row equal to an excluded
state and checks that none is left (state-disjoint training and test); `seen(states)` says
which states were trained on; the training renderings come from the generator seeded
`render_seed_`, drawn from `[seed, RENDER_STREAM]`, so frames of any other render seed are new
pixels. Determinism: the same task, states, effects and seed give the same weights and so the
same probabilities, on one machine and torch build (CPU; the
same bytes with one thread or two here). torch is imported on first use.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.scenes.estimator import P_MIN, image_batch
from fss_sat.scenes.layout import SceneLayout, layout_for
from fss_sat.scenes.render import CAMERA, CameraEffects, render_states

FORMAT = "fss_sat.learned-image-estimator/1"
#: the stream tag of the training renderings' seed: `[seed, RENDER_STREAM]`
RENDER_STREAM = 0x1EA2


def _torch():
    try:
        import torch
    except ImportError:  # pragma: no cover - torch is an optional extra
        raise InputError("the learned image estimator needs torch: pip install 'fss_sat[torch]'") from None
    return torch


@dataclass(frozen=True, slots=True)
class LearnedConfig:
    """The CNN and its training: three 3x3 convolutions of `channels` (batch norm, ReLU; a 2x2
    max-pool after the first two) on the image at half size, a global max over positions, a
    hidden layer of `hidden` units, one logit per feature; `epochs` of Adam, keeping the epoch
    of the lowest loss on a `val_fraction` split (stopping after `patience` epochs without
    improvement)."""

    channels: tuple[int, int, int] = (16, 32, 64)
    hidden: int = 128
    epochs: int = 25
    lr: float = 3e-3
    weight_decay: float = 1e-4
    batch_size: int = 16
    val_fraction: float = 0.1
    patience: int = 5

    def __post_init__(self) -> None:
        if len(self.channels) != 3 or any(isinstance(c, bool) or not isinstance(c, int) or c < 1 for c in self.channels):
            raise InputError(f"learned estimator: channels must be three positive integers, got {self.channels!r}")
        for name in ("hidden", "epochs", "batch_size", "patience"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InputError(f"learned estimator: {name} must be a positive integer, got {v!r}")
        if not self.lr > 0 or not self.weight_decay >= 0:
            raise InputError(f"learned estimator: lr must be positive and weight_decay non-negative, got {self.lr}, {self.weight_decay}")
        if not 0.0 < self.val_fraction < 1.0:
            raise InputError(f"learned estimator: val_fraction must lie in (0, 1), got {self.val_fraction}")


def build_cnn(n_features: int, cfg: LearnedConfig):
    """The CNN: what its convolutions see (a 36-pixel window: an item with its support, or in
    the gripper's jaws) is detected anywhere by the global max, so an atom is read from local
    evidence and a combination of atoms never trained on is still read (held-out states)."""
    torch = _torch()
    nn = torch.nn
    c1, c2, c3 = cfg.channels

    class GlobalMax(nn.Module):
        def forward(self, h):
            return h.amax(dim=(2, 3))

    def conv(a: int, b: int) -> list:
        return [nn.Conv2d(a, b, 3, padding=1), nn.BatchNorm2d(b), nn.ReLU()]

    return nn.Sequential(
        nn.AvgPool2d(2), *conv(3, c1), nn.MaxPool2d(2), *conv(c1, c2), nn.MaxPool2d(2), *conv(c2, c3),
        GlobalMax(), nn.Linear(c3, cfg.hidden), nn.ReLU(), nn.Linear(cfg.hidden, n_features),
    )


def _inputs(batch: np.ndarray) -> np.ndarray:
    """`N x H x W x 3` uint8 to `N x 3 x H x W` float32, each image divided by its median grey
    level (the floor, which covers most of a scene), so a camera gain is divided out, less 1
    (the floor reads 0)."""
    x = batch.astype(np.float32) / 255.0
    grey = np.median(x.mean(axis=3).reshape(len(x), -1), axis=1) if len(x) else np.zeros(0, np.float32)
    x = x / np.maximum(grey, 0.05)[:, None, None, None] - 1.0
    return np.ascontiguousarray(x.transpose(0, 3, 1, 2))


def _lists(x: Any) -> Any:
    return [_lists(v) for v in x] if isinstance(x, tuple) else x


def _tuples(x: Any) -> Any:
    return tuple(_tuples(v) for v in x) if isinstance(x, list) else x


def _layout_blob(layout: SceneLayout) -> dict[str, Any]:
    """Every field of the layout (roles, colours, items, regions, ...), tuples as lists."""
    return {f.name: _lists(getattr(layout, f.name)) for f in fields(SceneLayout)}


def _layout_from_blob(blob: dict[str, Any], path: str | Path) -> SceneLayout:
    try:
        return SceneLayout(**{k: _tuples(v) for k, v in blob.items()})
    except TypeError:
        raise InputError(f"{path}: the saved scene layout has fields this version lacks ({', '.join(sorted(blob))})") from None


def _rows(states: np.ndarray) -> list[bytes]:
    return [r.tobytes() for r in np.packbits(states, axis=1)]


class LearnedImageEstimator:
    """A trained CNN: probabilities `N x F` (feature order) from `H x W x 3` uint8 images.

    Build one with `fit` or `load`. Attributes: `task`, `layout` (the one it was trained on),
    `config`, `image_shape` (`(H, W)`: images of another size are refused), `effects` and
    `instruct` of the training renderings, `seed`, `render_seed_`, `train_states_` (the
    distinct training states), `history_` (validation loss per epoch) and `net_`.
    """

    def __init__(self, task: Task, layout: SceneLayout, net: Any, *, config: LearnedConfig, image_shape: tuple[int, int],
                 effects: CameraEffects, instruct: bool, seed: int, render_seed: int, train_states: np.ndarray,
                 history: tuple[float, ...] = ()) -> None:
        self.task = task
        self.layout = layout
        self.net_ = net
        self.config = config
        self.image_shape = image_shape
        self.effects = effects
        self.instruct = instruct
        self.seed = seed
        self.render_seed_ = render_seed
        self.train_states_ = train_states
        self.history_ = history
        self._seen = set(_rows(train_states))

    # ------------------------------------------------------------ training
    @classmethod
    def fit(
        cls,
        task: Task,
        layout: SceneLayout | None,
        states: np.ndarray,
        *,
        effects: CameraEffects = CAMERA,
        instruct: bool = False,
        seed: int = 0,
        epochs: int | None = None,
        exclude: np.ndarray | None = None,
        config: LearnedConfig | None = None,
    ) -> LearnedImageEstimator:
        """Train on renderings of `states` (rows equal to a row of `exclude` dropped first).

        `layout` None: `layout_for(task)`. `epochs` overrides `config.epochs`. Raises
        `InputError` for states of the wrong shape, fewer than 10 training frames left, or
        bad settings.
        """
        torch = _torch()
        layout = layout if layout is not None else layout_for(task)
        cfg = config if config is not None else LearnedConfig()
        if not isinstance(cfg, LearnedConfig):
            raise InputError(f"learned estimator: config must be a LearnedConfig, got {cfg!r}")
        if epochs is not None:
            cfg = replace(cfg, epochs=epochs)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InputError(f"learned estimator: seed must be a non-negative integer, got {seed!r}")
        if not isinstance(effects, CameraEffects):
            raise InputError(f"learned estimator: effects must be CameraEffects (CLEAN, CAMERA, HARD, ...), got {effects!r}")
        S = np.asarray(states, dtype=bool)
        if S.ndim != 2 or S.shape[1] != task.n_features:
            raise InputError(f"training states must have shape (N, {task.n_features}), got {S.shape}")
        if exclude is not None:
            X = np.asarray(exclude, dtype=bool)
            if X.ndim != 2 or X.shape[1] != task.n_features:
                raise InputError(f"excluded states must have shape (N, {task.n_features}), got {X.shape}")
            banned = set(_rows(X))
            S = S[np.array([r not in banned for r in _rows(S)], dtype=bool)] if len(S) else S
            assert not banned & set(_rows(S)), "a held-out state is left in the training set"
        if len(S) < 10:
            raise InputError(f"the learned estimator needs at least 10 training frames, got {len(S)}")
        render_seed = int(np.random.default_rng([int(seed), RENDER_STREAM]).integers(0, 2**63))
        images = np.stack(render_states(task, layout, S, effects=effects, instruct=instruct, seed=render_seed))
        shape = (int(images.shape[1]), int(images.shape[2]))

        gen = torch.Generator().manual_seed(int(seed))
        torch.manual_seed(int(seed))
        X_all = torch.as_tensor(_inputs(images))
        T_all = torch.as_tensor(S, dtype=torch.float32)
        perm = torch.randperm(len(S), generator=gen).numpy()
        n_val = max(1, int(round(cfg.val_fraction * len(S))))
        val, tr = perm[:n_val], perm[n_val:]
        net = build_cnn(task.n_features, cfg)
        opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        from fss_sat.samplers.neural import train_early_stopping

        history = train_early_stopping(net, opt, torch.nn.BCEWithLogitsLoss(), X_all, T_all, tr, val, cfg, gen)
        distinct = np.unique(S, axis=0)
        return cls(task, layout, net, config=cfg, image_shape=shape, effects=effects, instruct=bool(instruct), seed=int(seed),
                   render_seed=render_seed, train_states=distinct, history=tuple(history))

    def seen(self, states: np.ndarray) -> np.ndarray:
        """Bool per row of `states`: was that state among the training states?"""
        S = np.asarray(states, dtype=bool)
        if S.ndim != 2 or S.shape[1] != self.task.n_features:
            raise InputError(f"states must have shape (N, {self.task.n_features}), got {S.shape}")
        return np.array([r in self._seen for r in _rows(S)], dtype=bool)

    # ------------------------------------------------------------ inference
    def _check(self, image: Any) -> np.ndarray:
        """The checks and messages of `ImageEstimator`, plus the trained image size."""
        arr = np.asarray(image.convert("RGB") if hasattr(image, "convert") else image)
        if arr.ndim == 2:  # grayscale H x W: the same value in every channel
            arr = np.repeat(arr[:, :, None], 3, axis=2)
        if arr.ndim != 3 or arr.shape[2] != 3:
            raise InputError(f"an image must be H x W x 3 (RGB) or H x W (gray), got shape {arr.shape}")
        if arr.shape[0] == 0 or arr.shape[1] == 0:
            raise InputError(f"the image is empty (shape {arr.shape})")
        if arr.dtype != np.uint8:
            raise InputError(f"an image must be uint8 RGB (0-255), got dtype {arr.dtype}")
        if arr.shape[:2] != self.image_shape:
            H, W = self.image_shape
            raise InputError(f"the learned estimator reads {H} x {W} images (its training size), got shape {arr.shape}")
        return arr

    def logits(self, images: Any) -> np.ndarray:
        """The CNN's log-odds `N x F` for one image or a sequence of images."""
        torch = _torch()
        batch = image_batch(images)
        arrs = []
        for r, image in enumerate(batch):
            try:
                arrs.append(self._check(image))
            except InputError as e:
                raise InputError(f"image {r + 1}: {e}") from None
        if not arrs:
            return np.zeros((0, self.task.n_features))
        out = []
        with torch.no_grad():
            for lo in range(0, len(arrs), 256):
                x = torch.as_tensor(_inputs(np.stack(arrs[lo : lo + 256])))
                out.append(self.net_(x).double().numpy())
        return np.concatenate(out)

    def estimate_probabilities(self, images: Any) -> np.ndarray:
        """Probabilities `N x F` (feature order), in `[P_MIN, 1 - P_MIN]`, as `ImageEstimator`'s."""
        from scipy.special import expit

        return np.clip(expit(self.logits(images)), P_MIN, 1.0 - P_MIN)

    def estimate_dict(self, image: Any) -> dict[str, float]:
        """One image's probabilities keyed by atom name."""
        row = self.estimate_probabilities(image)[0]
        return {f: float(p) for f, p in zip(self.task.features, row)}

    # ------------------------------------------------------------ persistence
    def save(self, path: str | Path) -> None:
        """`torch.save` of the weights, the config, the layout, the feature names and the
        training facts (effects, instruct, seeds, distinct training states)."""
        torch = _torch()
        torch.save(
            {"format": FORMAT, "state_dict": self.net_.state_dict(), "config": asdict(self.config),
             "features": list(self.task.features), "task": self.task.name, "layout": _layout_blob(self.layout),
             "image_shape": list(self.image_shape), "effects": asdict(self.effects), "instruct": self.instruct,
             "seed": self.seed, "render_seed": self.render_seed_,
             "train_states": torch.as_tensor(self.train_states_, dtype=torch.bool), "history": list(self.history_)},
            str(path),
        )

    @classmethod
    def load(cls, path: str | Path, task: Task) -> LearnedImageEstimator:
        """The estimator saved at `path`, for `task`; `InputError` when the file is missing, is
        not a saved learned estimator, or was trained on other features than the task's."""
        torch = _torch()
        p = Path(path)
        if not p.is_file():
            raise InputError(f"{path}: model file not found")
        try:
            blob = torch.load(str(p), map_location="cpu", weights_only=True)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is the same user error
            raise InputError(f"{path}: not a saved learned image estimator ({type(exc).__name__})") from None
        if not isinstance(blob, dict) or blob.get("format") != FORMAT:
            raise InputError(f"{path}: not a saved learned image estimator (no '{FORMAT}' header)")
        if tuple(blob["features"]) != task.features:
            raise InputError(f"{path}: the estimator was trained on the features of {blob['task']}, not those of {task.name}")
        c = blob["config"]
        cfg = LearnedConfig(**{**c, "channels": tuple(c["channels"])})
        shape = (int(blob["image_shape"][0]), int(blob["image_shape"][1]))
        net = build_cnn(task.n_features, cfg)
        net.load_state_dict(blob["state_dict"])
        net.eval()
        return cls(task, _layout_from_blob(blob["layout"], path), net, config=cfg, image_shape=shape,
                   effects=CameraEffects(**blob["effects"]), instruct=bool(blob["instruct"]), seed=int(blob["seed"]),
                   render_seed=int(blob["render_seed"]), train_states=blob["train_states"].numpy().astype(bool),
                   history=tuple(float(v) for v in blob["history"]))
