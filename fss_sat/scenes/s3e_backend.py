"""`SceneVLM`: an s3e `VLMBackend` that answers from the image, with no model download.

s3e's `SemanticStateEstimator` asks one yes/no question per grounded atom; with identity
translation the prompt contains the atom itself (`on-table(milk-carton,wood-table)`). This
backend finds that atom in the prompt, runs the `ImageEstimator` on the query's first image
(once per image: the answer for every atom is cached by the image's bytes) and puts P(true) on
the answer space's "true"/"yes" token and 1 - P(true) on "false"/"no", so s3e reports exactly
the estimator's probability. Static atoms (which no image shows) are answered from the
problem's `:init`. Needs the optional s3e extra (`pip install 'fss_sat[s3e]'`).
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Sequence
from typing import Any

import numpy as np
from s3e import VLMBackend, VLMOutput

from fss_sat.errors import InputError
from fss_sat.scenes.estimator import P_MIN, ImageEstimator

TRUE_WORDS = ("true", "yes")
FALSE_WORDS = ("false", "no")


class SceneVLM(VLMBackend):
    """`SceneVLM(estimator)`: s3e queries answered by an `ImageEstimator` from the image."""

    def __init__(self, estimator: ImageEstimator) -> None:
        self.estimator = estimator
        task = estimator.task
        self._p_static = {str(a): 1.0 - P_MIN for a in task.static_atoms}
        names = sorted({*task.features, *self._p_static}, key=len, reverse=True)
        self._pattern = re.compile("|".join(rf"(?<![\w-]){re.escape(n)}(?![\w-])" for n in names))
        self._key: bytes | None = None
        self._probs: dict[str, float] = {}
        self.calls = 0

    def atom_of(self, prompt: str) -> str:
        m = self._pattern.search(prompt)
        if m is None:
            raise InputError(f"SceneVLM: no atom of task {self.estimator.task.name} in prompt {prompt!r}")
        return m.group(0)

    def p_true(self, images: Any, prompt: str) -> float:
        atom = self.atom_of(prompt)
        if atom in self._p_static:
            return self._p_static[atom]
        if atom not in self.estimator.task.index:  # a static atom false in :init
            return P_MIN
        image = np.asarray(images[0] if isinstance(images, (list, tuple)) else images)
        key = hashlib.sha256(f"{image.shape}".encode() + image.tobytes()).digest()
        if key != self._key:
            self._probs = self.estimator.estimate_dict(image)
            self._key = key
        return self._probs[atom]

    def query(self, images: list[Any], prompt: str, system_prompt: str | None = None, generate: bool = False,
              interest_tokens: Sequence[str] | None = None, **inference_kwargs: Any) -> VLMOutput:
        self.calls += 1
        p = self.p_true(images, prompt)
        if generate or interest_tokens is None:
            return VLMOutput(token_probs=None, text="true" if p >= 0.5 else "false")
        tokens = list(interest_tokens)
        probs = dict.fromkeys(tokens, 0.0)
        yes = next((t for t in tokens if t.strip().lower() in TRUE_WORDS), None)
        no = next((t for t in tokens if t.strip().lower() in FALSE_WORDS), None)
        if yes is None or no is None:
            raise InputError(f"SceneVLM: the answer space {tokens} has no true/yes or false/no token")
        probs[yes], probs[no] = p, 1.0 - p
        return VLMOutput(token_probs=probs, argmax_in_interest=True)
