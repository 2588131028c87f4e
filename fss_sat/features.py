"""Atom names and conversion between s3e-style dicts and feature arrays.

A feature name is `pred(arg1,arg2)`: lowercase, no spaces, `handempty()` for arity zero.
Spaces after commas (Fast Downward's `Atom on(a, b)` style) are accepted and removed.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fss_sat.errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    from fss_sat.domain import Task

_ATOM_RE = re.compile(r"^([a-z][a-z0-9_\-]*)\(([a-z0-9_\-,]*)\)$")


@dataclass(frozen=True, slots=True, order=True)
class Atom:
    """A ground atom: predicate name and object arguments."""

    predicate: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.predicate}({','.join(self.args)})"


def parse_atom(text: str) -> Atom:
    """Parse `on(a,b)` into an `Atom`; raise `InputError` naming the text if malformed."""
    key = text.strip().lower().replace(" ", "")
    m = _ATOM_RE.match(key)
    if not m:
        raise InputError(f"malformed atom '{text}': expected pred(arg1,...,argN), e.g. on(a,b) or handempty()")
    args = tuple(a for a in m.group(2).split(",")) if m.group(2) else ()
    if any(a == "" for a in args):
        raise InputError(f"malformed atom '{text}': empty argument")
    return Atom(m.group(1), args)


def probs_from_dict(task: Task, probs: Mapping[str, float | None], *, missing: str = "error") -> np.ndarray:
    """Turn an s3e-style `{atom: p}` dict into a float row in canonical feature order.

    Static atoms are accepted and ignored; `None` (an abstaining estimator) means p = 0.5.
    With `missing="prior"` a feature absent from the dict is p = 0.5, otherwise an error.
    """
    row = np.full(task.n_features, np.nan)
    for name, value in probs.items():
        key = str(name).replace(" ", "").lower()
        if key in task.index:
            i = task.index[key]
        elif task.is_static_name(key):
            continue
        else:
            raise InputError(f"unknown atom '{name}': not a feature of {task.name}")
        row[i] = 0.5 if value is None else check_probability(value, where=f"atom '{name}'")
    return fill_missing(task, row, missing=missing, where="input dict")


def check_probability(value: object, *, where: str) -> float:
    """A float in [0, 1] or `InputError` naming `where`."""
    if isinstance(value, bool):
        return float(value)
    try:
        p = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{where}: value '{value}' is not a number") from None
    if math.isnan(p):
        raise InputError(f"{where}: value is NaN")
    if not 0.0 <= p <= 1.0:
        raise InputError(f"{where}: probability {p} is outside [0, 1]")
    return p


def fill_missing(task: Task, row: np.ndarray, *, missing: str, where: str) -> np.ndarray:
    gaps = np.flatnonzero(np.isnan(row))
    if gaps.size:
        if missing != "prior":
            shown = ", ".join(task.features[i] for i in gaps[:3])
            more = f" and {gaps.size - 3} more" if gaps.size > 3 else ""
            raise InputError(f"{where}: missing feature {shown}{more} (use --missing prior to treat as p = 0.5)")
        row[gaps] = 0.5
    return row


def state_to_dict(task: Task, bits: Sequence[bool] | np.ndarray) -> dict[str, bool]:
    """A bit row as `{feature: bool}` in canonical order."""
    row = np.asarray(bits, dtype=bool)
    if row.shape != (task.n_features,):
        raise InputError(f"state has shape {row.shape}, expected ({task.n_features},)")
    return {name: bool(v) for name, v in zip(task.features, row)}


def check_prob_matrix(task: Task, P: object) -> np.ndarray:
    """Validate an `N x F` (or `F`) probability array; returns a 2-D float64 copy."""
    arr = np.asarray(P, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != task.n_features:
        raise InputError(f"probabilities have shape {np.shape(P)}, expected (N, {task.n_features}) for {task.name}")
    bad = np.argwhere(~np.isfinite(arr) | (arr < 0) | (arr > 1))
    if bad.size:
        r, c = bad[0]
        v = arr[r, c]
        what = "NaN" if np.isnan(v) else f"{v} outside [0, 1]"
        raise InputError(f"probabilities row {r}, feature {task.features[c]}: {what}")
    return arr
