"""Checks and conversions of what callers pass to `ConstrainedEstimator`.

Confidences (strictly between 0 and 1), samplers (bound to a task), copies of a sampler at
another threshold (`with_threshold`), and `load_task` arguments turned into what s3e's PDDL
parser takes. Kept apart so the wrapper class reads as estimation only.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
from pathlib import Path
from typing import Any

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.features import is_real
from fss_sat.shipped import is_file


def _check_confidence(value: Any) -> float:
    if not is_real(value) or not 0.0 < float(value) < 1.0 or math.isnan(float(value)):
        raise InputError(f"confidence must be a number strictly between 0 and 1, got {value!r}")
    return float(value)


def _is_sampler(obj: Any) -> bool:
    return callable(getattr(obj, "predict", None)) and isinstance(getattr(obj, "task", None), Task)


def with_threshold(sampler: Any, threshold: float) -> Any:
    """A copy of `sampler` with another threshold; `sampler` itself is left as it is.

    A shallow copy is safe for every shipped kind: a fitted sampler only reads its fitted
    parts at predict time (threshold: none; greedy: the mutex matrix; exact: the state
    matrix; compiled: the circuit, whose scratch buffers do not depend on the threshold, and
    its fallback, re-synced to the caller's threshold before each use; MaxSAT: the solver,
    which takes the weights per call, and the pool of lazy cycle bans, sound for any
    threshold, which copies share and extend in place). A `Pipeline` gets a copy of its
    second stage. Fit `sampler` first, or each copy fits itself on first use.
    """
    out = copy.copy(sampler)
    if dataclasses.is_dataclass(sampler) and hasattr(sampler, "second"):  # Pipeline(first, second)
        out.second = with_threshold(sampler.second, threshold)
    else:
        out.threshold = threshold
    return out



def _is_file(text: str) -> bool:
    return "(" not in text and is_file(text)


def _s3e_arg(arg: str | Path, resolved: str) -> str:
    """What s3e's parser takes for a `load_task` argument: PDDL text, or a `.pddl` path
    (`resolved`, the task's file, for a shipped name; other file names are read as text)."""
    text = os.fspath(arg)
    if not _is_file(text) and "(" in text:
        return text
    path = text if _is_file(text) else resolved
    return path if path.lower().endswith(".pddl") else Path(path).read_text()
