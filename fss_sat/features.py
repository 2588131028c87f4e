"""Atom names and conversion between s3e-style dicts and feature arrays.

A feature name is `pred(arg1,arg2)`: lowercase, no spaces, `handempty()` for arity zero.
Spaces after commas (Fast Downward's `Atom on(a, b)` style) are accepted and removed.
"""

from __future__ import annotations

import math
import numbers
import re
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fss_sat.errors import InputError

if TYPE_CHECKING:  # pragma: no cover - numpy loads with the first array work, not with atom names
    import numpy as np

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


#: the hint of a partial-dict error in the Python API (the CLI's readers name `--missing prior`)
DICT_MISSING_HINT = " (pass missing='prior' to treat them as p = 0.5)"


def probs_from_dict(
    task: Task, probs: Mapping[str, float | None], *, missing: str = "error", hint: str = DICT_MISSING_HINT
) -> np.ndarray:
    """Turn an s3e-style `{atom: p}` dict into a float row in canonical feature order.

    Static atoms are accepted and ignored; `None` (an abstaining estimator) means p = 0.5.
    Values must be real numbers in [0, 1] (not booleans or strings).
    With `missing="prior"` a feature absent from the dict is p = 0.5, otherwise an error.
    """
    import numpy as np

    if not isinstance(probs, Mapping):
        raise InputError(f"probabilities must be a dict {{atom: p}}, got {type(probs).__name__}")
    check_missing(missing)
    row = np.full(task.n_features, np.nan)
    for name, value in probs.items():
        key = str(name).replace(" ", "").lower()
        if key in task.index:
            i = task.index[key]
        elif task.is_static_name(key):
            continue
        else:
            raise InputError(f"unknown atom '{name}': not a feature of {task.name}")
        where = f"atom '{name}'"
        if value is not None and not isinstance(value, (bool, np.bool_)) and not is_real(value):
            raise InputError(f"{where}: value {_short(value)} is not a number")
        row[i] = 0.5 if value is None else check_probability(value, where=where)
    return fill_missing(task, row, missing=missing, where="input dict", hint=hint)


def is_bool(value: object) -> bool:
    """A Python or numpy boolean (without importing numpy: a numpy value implies it is loaded)."""
    if isinstance(value, bool):
        return True
    np = sys.modules.get("numpy")
    return np is not None and isinstance(value, np.bool_)


def is_real(value: object) -> bool:
    """A real number that is not a boolean (numpy scalars included)."""
    return isinstance(value, numbers.Real) and not is_bool(value)


def _short(value: object, width: int = 24) -> str:
    text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


def check_missing(missing: object) -> str:
    """`missing` is 'error' or 'prior'."""
    if missing not in ("error", "prior"):
        raise InputError(f"missing must be 'error' or 'prior', got {_short(missing)}")
    return str(missing)


def check_probability(value: object, *, where: str) -> float:
    """A float in [0, 1] (numbers or numeric text) or `InputError` naming `where`; booleans are refused."""
    if is_bool(value):
        raise InputError(f"{where}: value {value} is a boolean, not a probability")
    try:
        p = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{where}: value {_short(value)} is not a number") from None
    except OverflowError:  # an int too large for a float
        raise InputError(f"{where}: probability {_short(value)} is outside [0, 1]") from None
    if math.isnan(p):
        raise InputError(f"{where}: value is NaN")
    if not 0.0 <= p <= 1.0:
        raise InputError(f"{where}: probability {p} is outside [0, 1]")
    return p


def fill_missing(task: Task, row: np.ndarray, *, missing: str, where: str, hint: str = "") -> np.ndarray:
    """Set NaN entries to 0.5 with `missing="prior"`, else raise naming the first three and a count."""
    import numpy as np

    gaps = np.flatnonzero(np.isnan(row))
    if gaps.size:
        if missing != "prior":
            raise InputError(f"{where}: missing feature {name_some(task, gaps)}{hint}")
        row[gaps] = 0.5
    return row


def name_some(task: Task, indices: Sequence[int] | np.ndarray, k: int = 3) -> str:
    """`a, b, c and 5 more`: the first `k` feature names and a count of the rest."""
    idx = list(indices)
    more = f" and {len(idx) - k} more" if len(idx) > k else ""
    return ", ".join(task.features[i] for i in idx[:k]) + more


def state_to_dict(task: Task, bits: Sequence[bool] | np.ndarray) -> dict[str, bool]:
    """A bit row as `{feature: bool}` in canonical order."""
    import numpy as np

    row = np.asarray(bits, dtype=bool)
    if row.shape != (task.n_features,):
        raise InputError(f"state has shape {row.shape}, expected ({task.n_features},)")
    return {name: bool(v) for name, v in zip(task.features, row)}


def check_prob_matrix(task: Task, P: object) -> np.ndarray:
    """Validate a numeric `N x F` (or `F`) probability array; returns a 2-D float64 copy."""
    import numpy as np

    F = task.n_features
    if P is None or isinstance(P, (str, bytes, Mapping)):
        tip = " (call the sampler on a dict for one frame)" if isinstance(P, Mapping) else ""
        raise InputError(f"probabilities must be an array of shape (N, {F}), got {type(P).__name__}{tip}")
    try:
        raw = np.asarray(P)
    except ValueError:  # numpy refuses ragged nested sequences
        raise InputError(f"probabilities must be a rectangular array (N, {F}): rows have different lengths") from None
    if raw.dtype == object and all(is_real(v) for v in raw.flat):
        raw = raw.astype(np.float64)
    if raw.dtype.kind not in "iuf":
        raise InputError(f"probabilities must be numbers, got an array of dtype {raw.dtype} for {task.name}")
    arr = np.array(raw, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != F:
        raise InputError(f"probabilities have shape {raw.shape}, expected (N, {F}) for {task.name}")
    bad = np.argwhere(~np.isfinite(arr) | (arr < 0) | (arr > 1))
    if bad.size:
        r, c = bad[0]
        v = arr[r, c]
        what = "NaN" if np.isnan(v) else f"{v} outside [0, 1]"
        raise InputError(f"probabilities row {r}, feature {task.features[c]}: {what}")
    return arr


def rng_of(random_state: Any) -> np.random.Generator:
    """A numpy Generator from None, a seed or a Generator; `InputError` otherwise."""
    import numpy as np

    if isinstance(random_state, np.random.Generator):
        return random_state
    try:
        return np.random.default_rng(random_state)
    except (TypeError, ValueError):
        raise InputError(
            f"random_state must be None, a non-negative integer or a numpy Generator, got {random_state!r}"
        ) from None
