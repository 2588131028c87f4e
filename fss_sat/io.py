"""File formats: Probabilities CSV / JSONL and States CSV, with errors naming file, line and column.

- Probabilities CSV: a header of feature names, one row per frame, an optional first column
  `frame`, values in [0, 1]. Columns are matched by name; static-atom columns are ignored.
  An empty cell is no evidence (p = 0.5, as JSON `null`).
- Probabilities JSONL: one s3e-style object `{"on(a,b)": 0.91, ...}` per line (`null` = 0.5);
  values are JSON numbers (not booleans or strings); a `frame` key is ignored.
- States CSV: the same header with values 0 or 1 (an empty cell is an error).

Every input row gives an output row, in order. A blank line (nothing, or only spaces) or a
row of empty cells after the header is a frame too: all no evidence for probabilities, an
error for states. Only blank lines at the very end of a file are ignored (and blank lines
before a CSV header). Line numbers in errors are the file's own, also after quoted
multi-line cells. Feature names contain commas, so header cells are quoted (`"on(a,b)"`),
as the csv module does. Every file is read as UTF-8; a leading byte-order mark, as
spreadsheets save CSV, is skipped.
"""

from __future__ import annotations

import csv
import io as _io
import json
import math
import re
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from fss_sat.domain import Task
from fss_sat.errors import InputError

if TYPE_CHECKING:  # numpy loads with the first array read or written (`write_text` needs none)
    import numpy as np

#: the hint of a missing-feature error from the files the CLI reads
CLI_MISSING_HINT = " (use --missing prior to treat as p = 0.5)"


@dataclass(frozen=True, slots=True)
class Frames:
    """Probabilities `N x F` and the input's `frame` labels (None without a `frame` column)."""

    P: np.ndarray
    labels: tuple[str, ...] | None = None


def _open_text(path: str | Path, what: str) -> str:
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: {what} file not found")
    try:
        text = p.read_text(encoding="utf-8-sig")  # spreadsheets save CSV with a byte-order mark
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read {what} file: {exc}") from None
    if not text.strip():
        raise InputError(f"{path}: {what} file is empty")
    return text


STATUS_COLUMNS = ("timed_out", "gap_bound")  # solver status `sample` appends; ignored on reading


def _header_columns(task: Task, header: Sequence[str], path: str, line: int) -> tuple[list[int | None], bool]:
    """Map each CSV column to a feature index (None = ignored static atom, frame or status column)."""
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
                raise InputError(f"{path}:{line}: column {j + 1} '{name}' duplicates column '{seen[i]}'")
            seen[i] = name
            cols.append(i)
        elif task.is_static_name(key) or key in STATUS_COLUMNS:
            cols.append(None)
        else:
            raise InputError(f"{path}:{line}: column {j + 1} '{name}' is not a feature of {task.name}")
    return cols, has_frame


def _csv_records(text: str, path: str | Path) -> list[tuple[int, list[str], bool]]:
    """`(first line number, cells, blank)` per CSV record; `blank`: its text is only spaces.

    Blank lines are records too; the trailing ones are dropped.
    """
    lines = text.split("\n")
    reader = csv.reader(_io.StringIO(text))
    out: list[tuple[int, list[str], bool]] = []
    prev = 0
    try:
        for cells in reader:
            out.append((prev + 1, cells, not "".join(lines[prev : reader.line_num]).strip()))
            prev = reader.line_num
    except csv.Error as exc:
        raise InputError(f"{path}:{reader.line_num}: invalid CSV: {exc}") from None
    while out and out[-1][2]:
        out.pop()
    return out


def _parse_csv(
    task: Task, path: str | Path, *, what: str, missing: str, parse_cell: Callable[[str, str], float]
) -> Frames:
    import numpy as np

    records = _csv_records(_open_text(path, what), path)
    start = next((k for k, (_, cells, _) in enumerate(records) if any(c.strip() for c in cells)), None)
    if start is None:
        raise InputError(f"{path}: {what} file has no header: no cell is non-empty")
    head_line, header, _ = records[start]
    body = records[start + 1 :]
    cols, has_frame = _header_columns(task, header, str(path), head_line)
    present = {c for c in cols if c is not None}
    gaps = [i for i in range(task.n_features) if i not in present]
    if gaps and missing != "prior":
        from fss_sat.features import name_some

        hint = CLI_MISSING_HINT if what == "probabilities" else ""
        raise InputError(f"{path}:{head_line}: missing feature column {name_some(task, gaps)}{hint}")
    if not body:
        raise InputError(f"{path}: {what} file has a header but no data rows")
    out = np.full((len(body), task.n_features), 0.5)
    labels: list[str] = []
    for r, (line, row, blank) in enumerate(body):
        if blank:
            row = [""] * len(header)
        elif len(row) != len(header):
            raise InputError(f"{path}:{line}: row {r} has {len(row)} cells, header has {len(header)}")
        if has_frame:
            labels.append(row[0].strip())
        for j, (c, cell) in enumerate(zip(cols, row)):
            if c is not None:
                out[r, c] = parse_cell(cell, f"{path}:{line}: row {r}, column '{header[j].strip()}'")
    return Frames(out, tuple(labels) if has_frame else None)


def _prob_cell(cell: str, where: str) -> float:
    """A probability; an empty cell is no evidence (0.5)."""
    from fss_sat.features import check_probability

    v = cell.strip()
    return 0.5 if not v else check_probability(v, where=where)


def _state_cell(cell: str, where: str) -> float:
    v = cell.strip()
    if v not in ("0", "1"):
        raise InputError(f"{where}: state value '{v}' is not 0 or 1" if v else f"{where}: empty cell, a state value is 0 or 1")
    return float(v)


def read_frames(task: Task, path: str | Path, *, missing: str = "error") -> Frames:
    """Read a Probabilities CSV or JSONL (by suffix `.jsonl`/`.json`/`.ndjson`) with its frame labels."""
    if missing not in ("error", "prior"):
        raise InputError(f"--missing must be 'error' or 'prior', got '{missing}'")
    if str(path).endswith((".jsonl", ".json", ".ndjson")):
        return Frames(read_probabilities_jsonl(task, path, missing=missing))
    return _parse_csv(task, path, what="probabilities", missing=missing, parse_cell=_prob_cell)


def read_probabilities(task: Task, path: str | Path, *, missing: str = "error") -> np.ndarray:
    """Read a Probabilities CSV or JSONL (by suffix `.jsonl`/`.json`) as float `N x F`."""
    return read_frames(task, path, missing=missing).P


def read_probabilities_jsonl(task: Task, path: str | Path, *, missing: str = "error") -> np.ndarray:
    """One frame per line; a blank line is a frame of no evidence, trailing blank lines are ignored."""
    import numpy as np

    from fss_sat.features import probs_from_dict

    lines = _open_text(path, "probabilities").split("\n")
    while lines and not lines[-1].strip():
        lines.pop()
    rows = np.full((len(lines), task.n_features), 0.5)
    for r, line in enumerate(lines):
        n = r + 1
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}:{n}:{exc.colno}: invalid JSON: {exc.msg}") from None
        except RecursionError:
            raise InputError(f"{path}:{n}: invalid JSON: nested too deeply") from None
        except ValueError as exc:  # e.g. an integer past Python's 4300-digit conversion limit
            raise InputError(f"{path}:{n}: invalid JSON: {str(exc).splitlines()[0]}") from None
        if not isinstance(obj, dict):
            raise InputError(f"{path}:{n}: row {r}: expected a JSON object of atom probabilities, got {type(obj).__name__}")
        obj.pop("frame", None)
        try:
            rows[r] = probs_from_dict(task, obj, missing=missing, hint=CLI_MISSING_HINT)
        except InputError as exc:
            raise InputError(f"{path}:{n}: row {r}: {exc}") from None
    return rows


def read_states(task: Task, path: str | Path) -> np.ndarray:
    """Read a States CSV as bool `N x F`; every feature column must be present."""
    return _parse_csv(task, path, what="states", missing="error", parse_cell=_state_cell).P.astype(bool)


def _check_shape(task: Task, arr: np.ndarray, what: str) -> np.ndarray:
    if arr.ndim != 2 or arr.shape[1] != task.n_features:
        raise InputError(f"{what} have shape {arr.shape}, expected (N, {task.n_features})")
    return arr


def _csv_cell(text: str) -> str:
    return f'"{text.replace(chr(34), chr(34) * 2)}"' if any(c in text for c in ',"\r\n') else text


def _bits_text(arr: np.ndarray) -> str:
    """Bool rows as `0,1,...` lines, built as bytes (2 bytes a cell, no Python object per cell)."""
    import numpy as np

    n, F = arr.shape
    if F == 0:
        return "\n" * n
    out = np.full((n, 2 * F), ord(","), dtype=np.uint8)
    out[:, 0::2] = arr.astype(np.uint8) + ord("0")
    out[:, -1] = ord("\n")
    return out.tobytes().decode("ascii")


def states_csv_chunks(
    task: Task,
    chunks: Iterable[np.ndarray],
    frames: Sequence[str] | None = None,
    status: tuple[Sequence[bool], Sequence[float]] | None = None,
) -> Iterator[str]:
    """A States CSV in pieces: the header (with a `frame` column when `frames` is given), then
    each chunk. `status` (per row: timed out, gap bound in nats, NaN for none claimed) adds the
    `timed_out` and `gap_bound` columns last (`0`/`1`; the gap with 6 significant digits, empty
    when NaN)."""
    import numpy as np

    head = ["frame"] if frames is not None else []
    tail = list(STATUS_COLUMNS) if status is not None else []
    yield ",".join(_csv_cell(c) for c in [*head, *task.features, *tail]) + "\n"
    lo = 0
    for chunk in chunks:
        arr = _check_shape(task, np.asarray(chunk, dtype=bool), "states")
        text = _bits_text(arr)
        if frames is not None or status is not None:
            lines = text.splitlines()
            labels = frames[lo : lo + len(arr)] if frames is not None else None
            out = []
            for k, line in enumerate(lines):
                cells = [line] if task.n_features else []
                if labels is not None:
                    cells.insert(0, _csv_cell(labels[k]))
                if status is not None:
                    gap = float(status[1][lo + k])
                    cells += [str(int(bool(status[0][lo + k]))), "" if math.isnan(gap) else f"{gap:.6g}"]
                out.append(",".join(cells) + "\n")
            text = "".join(out)
        lo += len(arr)
        yield text


def write_text(path: str | Path | None, pieces: str | Iterable[str]) -> None:
    """Write text (or pieces of it) to `path`, or to stdout for None / `-`; `InputError` on OSError."""
    parts = [pieces] if isinstance(pieces, str) else pieces
    if path is None or str(path) == "-":
        for part in parts:
            sys.stdout.write(part)
        return
    try:
        with open(path, "w") as fh:
            for part in parts:
                fh.write(part)
    except OSError as exc:
        raise InputError(f"{path}: cannot write: {exc.strerror or exc}") from None


def write_states(
    task: Task,
    states: np.ndarray,
    path: str | Path | None = None,
    *,
    frames: Sequence[str] | None = None,
    status: tuple[Sequence[bool], Sequence[float]] | None = None,
) -> str:
    """Write bool `N x F` as a States CSV (header in canonical order, `frame` first when given,
    the solver `status` columns last: `states_csv_chunks`). Returns the text."""
    import numpy as np

    arr = _check_shape(task, np.asarray(states, dtype=bool), "states")
    if frames is not None and len(frames) != len(arr):
        raise InputError(f"{len(frames)} frame labels for {len(arr)} states")
    if status is not None and not (len(status[0]) == len(status[1]) == len(arr)):
        raise InputError(f"solver status for {len(status[0])} rows, {len(arr)} states")
    text = "".join(states_csv_chunks(task, [arr], frames, status))
    if path is not None:
        write_text(path, text)
    return text


def write_probabilities(task: Task, P: np.ndarray, path: str | Path | None = None, *, digits: int = 6) -> str:
    """Write float `N x F` as a Probabilities CSV with a `frame` column."""
    import numpy as np

    arr = _check_shape(task, np.asarray(P, dtype=float), "probabilities")
    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(("frame", *task.features))
    for i, row in enumerate(arr):
        w.writerow((str(i), *(f"{v:.{digits}f}" for v in row)))
    text = buf.getvalue()
    if path is not None:
        write_text(path, text)
    return text


def read_actions(task: Task, path: str | Path, n_frames: int | None = None) -> list[int | None]:
    """Read an actions file: line i is the ground action tried before frame i, or `-`.

    A name gives the index of its first copy (`Task.canonical`; copies of an action with a
    disjunctive precondition share the name), which `fss_sat.temporal` resolves to the copy
    applicable in the state it acts on; names match case- and space-insensitively.
    """
    text = _open_text(path, "actions")
    names: dict[str, int] = {}
    for k, a in enumerate(task.actions):
        names.setdefault(str(a), task.canonical[k])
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


_SAFE_LABEL = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")


def problem_file_names(n: int, frames: Sequence[str] | None = None) -> list[str]:
    """File names for `n` frames: `frame-<label>.pddl` when every label is a safe, unique file
    name part, else `frame-<row>.pddl` with the row zero-padded (at least 4 digits)."""
    if frames is not None and len(set(frames)) == len(frames) and all(_SAFE_LABEL.match(f) for f in frames):
        return [f"frame-{f}.pddl" for f in frames]
    width = max(4, len(str(max(n - 1, 0))))
    return [f"frame-{i:0{width}d}.pddl" for i in range(n)]


def write_problem_files(
    task: Task, states: np.ndarray, out_dir: str | Path, *, frames: Sequence[str] | None = None
) -> list[Path]:
    """One planner-ready problem per state (`Task.with_init`) plus `domain.pddl`, in `out_dir`.

    The folder is created if needed. Returns the problem paths, in frame order.
    """
    import numpy as np

    arr = _check_shape(task, np.asarray(states, dtype=bool), "states")
    if frames is not None and len(frames) != len(arr):
        raise InputError(f"{len(frames)} frame labels for {len(arr)} states")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out_dir}: --pddl-out must be a folder, found a file")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out_dir}: cannot create folder: {exc.strerror or exc}") from None
    write_text(out / "domain.pddl", task.domain_text)
    paths = [out / name for name in problem_file_names(len(arr), frames)]
    for path, row in zip(paths, arr):
        write_text(path, task.with_init(row))
    return paths
