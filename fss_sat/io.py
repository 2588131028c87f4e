"""File formats: Probabilities CSV / JSONL and States CSV, with errors naming file, line and column.

- Probabilities CSV: a header of feature names, one row per frame, an optional first column
  `frame`, values in [0, 1]. Columns are matched by name; static-atom columns are ignored.
- Probabilities JSONL: one s3e-style object `{"on(a,b)": 0.91, ...}` per line (`null` = 0.5).
- States CSV: the same header with values 0 or 1.

Feature names contain commas, so header cells are quoted (`"on(a,b)"`), as the csv module does.
"""

from __future__ import annotations

import csv
import io as _io
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError


def _open_text(path: str | Path, what: str) -> str:
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: {what} file not found")
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read {what} file: {exc}") from None
    if not text.strip():
        raise InputError(f"{path}: {what} file is empty")
    return text


def _header_columns(task: Task, header: Sequence[str], path: str) -> tuple[list[int | None], bool]:
    """Map each CSV column to a feature index (None = ignored static atom / frame column)."""
    cols: list[int | None] = []
    has_frame = bool(header) and header[0].strip().lower() == "frame"
    seen: dict[int, str] = {}
    for j, raw in enumerate(header):
        name = raw.strip()
        if j == 0 and has_frame:
            cols.append(None)
            continue
        key = name.replace(" ", "").lower()
        if key in task.index:
            i = task.index[key]
            if i in seen:
                raise InputError(f"{path}:1: column {j + 1} '{name}' duplicates column '{seen[i]}'")
            seen[i] = name
            cols.append(i)
        elif task.is_static_name(key):
            cols.append(None)
        else:
            raise InputError(f"{path}:1: column {j + 1} '{name}' is not a feature of {task.name}")
    return cols, has_frame


def _missing_features(task: Task, cols: list[int | None]) -> list[int]:
    present = {c for c in cols if c is not None}
    return [i for i in range(task.n_features) if i not in present]


def _parse_csv(
    task: Task, path: str | Path, *, what: str, missing: str, parse_cell
) -> np.ndarray:
    text = _open_text(path, what)
    rows = list(csv.reader(_io.StringIO(text)))
    rows = [r for r in rows if any(c.strip() for c in r)]
    header, body = rows[0], rows[1:]
    cols, _ = _header_columns(task, header, str(path))
    gaps = _missing_features(task, cols)
    if gaps and missing != "prior":
        shown = ", ".join(task.features[i] for i in gaps[:3])
        more = f" and {len(gaps) - 3} more" if len(gaps) > 3 else ""
        hint = " (use --missing prior to treat as p = 0.5)" if what == "probabilities" else ""
        raise InputError(f"{path}:1: missing feature column {shown}{more}{hint}")
    if not body:
        raise InputError(f"{path}: {what} file has a header but no data rows")
    out = np.full((len(body), task.n_features), 0.5)
    for r, row in enumerate(body):
        line = r + 2
        if len(row) != len(header):
            raise InputError(f"{path}:{line}: row {r} has {len(row)} cells, header has {len(header)}")
        for j, (c, cell) in enumerate(zip(cols, row)):
            if c is None:
                continue
            out[r, c] = parse_cell(cell, f"{path}:{line}: row {r}, column '{header[j].strip()}'")
    return out


def _prob_cell(cell: str, where: str) -> float:
    from fss_sat.features import check_probability

    return check_probability(cell.strip(), where=where)


def _state_cell(cell: str, where: str) -> float:
    v = cell.strip()
    if v not in ("0", "1"):
        raise InputError(f"{where}: state value '{v}' is not 0 or 1")
    return float(v)


def read_probabilities(task: Task, path: str | Path, *, missing: str = "error") -> np.ndarray:
    """Read a Probabilities CSV or JSONL (by suffix `.jsonl`/`.json`) as float `N x F`."""
    if missing not in ("error", "prior"):
        raise InputError(f"--missing must be 'error' or 'prior', got '{missing}'")
    if str(path).endswith((".jsonl", ".json", ".ndjson")):
        return read_probabilities_jsonl(task, path, missing=missing)
    return _parse_csv(task, path, what="probabilities", missing=missing, parse_cell=_prob_cell)


def read_probabilities_jsonl(task: Task, path: str | Path, *, missing: str = "error") -> np.ndarray:
    from fss_sat.features import probs_from_dict

    text = _open_text(path, "probabilities")
    rows = []
    for n, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}:{n}:{exc.colno}: invalid JSON: {exc.msg}") from None
        if not isinstance(obj, dict):
            raise InputError(f"{path}:{n}: expected a JSON object of atom probabilities")
        obj.pop("frame", None)
        try:
            rows.append(probs_from_dict(task, obj, missing=missing))
        except InputError as exc:
            raise InputError(f"{path}:{n}: row {len(rows)}: {exc}") from None
    return np.vstack(rows)


def read_states(task: Task, path: str | Path) -> np.ndarray:
    """Read a States CSV as bool `N x F`; every feature column must be present."""
    return _parse_csv(task, path, what="states", missing="error", parse_cell=_state_cell).astype(bool)


def write_states(task: Task, states: np.ndarray, path: str | Path | None = None) -> str:
    """Write bool `N x F` as a States CSV (header in canonical order). Returns the text."""
    arr = np.asarray(states, dtype=bool)
    if arr.ndim != 2 or arr.shape[1] != task.n_features:
        raise InputError(f"states have shape {arr.shape}, expected (N, {task.n_features})")
    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(task.features)
    w.writerows(np.where(arr, "1", "0").tolist())
    text = buf.getvalue()
    if path is not None:
        Path(path).write_text(text)
    return text


def write_probabilities(task: Task, P: np.ndarray, path: str | Path | None = None, *, digits: int = 6) -> str:
    """Write float `N x F` as a Probabilities CSV with a `frame` column."""
    arr = np.asarray(P, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != task.n_features:
        raise InputError(f"probabilities have shape {arr.shape}, expected (N, {task.n_features})")
    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(("frame", *task.features))
    for i, row in enumerate(arr):
        w.writerow((str(i), *(f"{v:.{digits}f}" for v in row)))
    text = buf.getvalue()
    if path is not None:
        Path(path).write_text(text)
    return text


def read_actions(task: Task, path: str | Path, n_frames: int | None = None) -> list[int | None]:
    """Read an actions file: line i is the ground action tried before frame i, or `-`."""
    text = _open_text(path, "actions")
    names = {str(a): k for k, a in enumerate(task.actions)}
    out: list[int | None] = []
    for n, line in enumerate(text.splitlines(), start=1):
        s = line.strip().replace(" ", "").lower()
        if not s:
            continue
        if s == "-":
            out.append(None)
        elif s in names:
            out.append(names[s])
        else:
            raise InputError(f"{path}:{n}: unknown ground action '{line.strip()}' for {task.name}")
    if n_frames is not None and len(out) != n_frames:
        raise InputError(f"{path}: {len(out)} actions for {n_frames} frames; need one line per frame")
    return out
