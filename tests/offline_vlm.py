"""An offline `s3e.VLMBackend` for tests: answers from a known true state plus seeded noise.

For each prompt it finds the grounded predicate the prompt contains (identity translation
sends the predicate itself), and puts `mass` on the answer space's interest tokens:
`P(true) = sigmoid(+-margin + noise)`, `noise ~ N(0, noise)`, drawn from a generator seeded
by `(seed, scene, prompt)`, so answers are deterministic per seed and per (scene, prompt).
Atoms in `abstain` get no mass on any interest token (s3e then reports P(true) = 0.5).
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from PIL import Image
from s3e import VLMBackend, VLMOutput

TRUE_WORDS = ("true", "yes")
FALSE_WORDS = ("false", "no")


def scene(i: int, size: int = 4) -> list[Image.Image]:
    """A tiny one-image scene, distinct per `i` (only its bytes matter to `OfflineVLM`)."""
    return [Image.new("RGB", (size, size), color=(i % 256, (i // 256) % 256, 7))]


def scene_key(images: Any) -> bytes:
    """Stable bytes of a scene: image pixels, else `repr`."""
    h = hashlib.sha256()
    for img in images if isinstance(images, (list, tuple)) else [images]:
        if isinstance(img, Image.Image):
            h.update(f"{img.mode}{img.size}".encode())
            h.update(img.tobytes())
        else:
            h.update(repr(img).encode())
    return h.digest()


class OfflineVLM(VLMBackend):
    """`OfflineVLM(state, noise=1.0, margin=2.0, seed=0, abstain=(), mass=0.9)`.

    `state` maps every grounded predicate the estimator may ask about (features and static
    atoms) to its truth; assign `vlm.state` to switch problems. `calls` counts prompts.
    """

    def __init__(self, state: Mapping[str, bool], *, noise: float = 1.0, margin: float = 2.0, seed: int = 0,
                 abstain: Iterable[str] = (), mass: float = 0.9) -> None:
        self.state = dict(state)
        self.noise, self.margin, self.seed, self.mass = noise, margin, seed, mass
        self.abstain = set(abstain)
        self.calls = 0

    @property
    def state(self) -> dict[str, bool]:
        return self._state

    @state.setter
    def state(self, value: Mapping[str, bool]) -> None:
        self._state = dict(value)
        # longest atoms first, each matched only where it does not continue another name
        names = sorted(self._state, key=len, reverse=True)
        self._pattern = re.compile("|".join(rf"(?<![\w-]){re.escape(n)}" for n in names))

    def atom_of(self, prompt: str) -> str:
        m = self._pattern.search(prompt)
        if m is None:
            raise KeyError(f"OfflineVLM: no known atom in prompt {prompt!r}")
        return m.group(0)

    def p_true(self, images: Any, prompt: str) -> float:
        """The P(true) this backend reports for `prompt` about the scene `images` (before `mass`)."""
        atom = self.atom_of(prompt)
        digest = hashlib.sha256(str(self.seed).encode() + scene_key(images) + prompt.encode()).digest()
        rng = np.random.default_rng(int.from_bytes(digest[:8], "little"))
        z = (self.margin if self.state[atom] else -self.margin) + rng.normal(0.0, self.noise)
        return 1.0 / (1.0 + math.exp(-z))

    def query(self, images: list[Any], prompt: str, system_prompt: str | None = None, generate: bool = False,
              interest_tokens: Sequence[str] | None = None, **inference_kwargs: Any) -> VLMOutput:
        self.calls += 1
        atom = self.atom_of(prompt)
        if generate or interest_tokens is None:
            word = "true" if self.p_true(images, prompt) >= 0.5 else "false"
            return VLMOutput(token_probs=None, text=word)
        tokens = list(interest_tokens)
        probs = dict.fromkeys(tokens, 0.0)
        if atom in self.abstain:
            return VLMOutput(token_probs=probs, argmax_in_interest=False)
        yes = next(t for t in tokens if t.strip().lower() in TRUE_WORDS)
        no = next(t for t in tokens if t.strip().lower() in FALSE_WORDS)
        p = self.p_true(images, prompt)
        probs[yes], probs[no] = self.mass * p, self.mass * (1.0 - p)
        return VLMOutput(token_probs=probs, argmax_in_interest=True)
