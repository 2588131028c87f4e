"""Ground-truth state sequences by seeded random walks over ground actions.

A robot's action sometimes fails (a grasp slips) and leaves the state unchanged; `fail_prob`
models that. Every state of a walk is reachable by construction, so walks give ground truth
on tasks far too large to enumerate. `save_trajectory` / `load_trajectory` keep a walk as a
States CSV (plus an optional actions file, one ground action a line).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.temporal import ActionTables


@dataclass(frozen=True, slots=True)
class Trajectory:
    """`states[t]` is the true state at frame t; `actions[t]` the ground action index tried just
    before frame t (None at t = 0); `failed[t]` whether that action failed (state unchanged)."""

    states: np.ndarray
    actions: tuple[int | None, ...]
    failed: np.ndarray

    def action_names(self, task: Task) -> list[str]:
        return ["-" if a is None else str(task.actions[a]) for a in self.actions]


def random_walk(
    task: Task,
    n_frames: int,
    *,
    fail_prob: float = 0.0,
    random_state: Any = None,
    start: np.ndarray | None = None,
) -> Trajectory:
    """A walk of `n_frames` states from the initial state (or `start`), seeded.

    At each step a uniformly random applicable action is tried; with `fail_prob` it fails.
    """
    if n_frames < 1:
        raise InputError(f"n_frames must be at least 1, got {n_frames}")
    if not 0.0 <= fail_prob <= 1.0:
        raise InputError(f"fail_prob {fail_prob} is outside [0, 1]")
    rng = random_state if isinstance(random_state, np.random.Generator) else np.random.default_rng(random_state)
    app = ActionTables(task)
    s = task.init_bits() if start is None else np.asarray(start, dtype=bool).copy()
    states = np.zeros((n_frames, task.n_features), dtype=bool)
    failed = np.zeros(n_frames, dtype=bool)
    actions: list[int | None] = [None]
    states[0] = s
    for t in range(1, n_frames):
        cand = app.applicable(s)
        if cand.size == 0:
            actions.append(None)
            states[t] = s
            continue
        k = int(cand[rng.integers(cand.size)])
        actions.append(k)
        if rng.random() < fail_prob:
            failed[t] = True
        else:
            s = app.apply(s, k)
        states[t] = s
    return Trajectory(states, tuple(actions), failed)


def save_trajectory(task: Task, trajectory: Trajectory, path: str | Path, *, actions_path: str | Path | None = None) -> None:
    """Write the walk's states as a States CSV and, if `actions_path`, one action a line (`-` for none).

    The actions file is the format `fss_sat.io.read_actions` reads.
    """
    from fss_sat.io import write_states

    write_states(task, trajectory.states, path)
    if actions_path is not None:
        Path(actions_path).write_text("".join(f"{name}\n" for name in trajectory.action_names(task)))


def load_trajectory(task: Task, path: str | Path, *, actions_path: str | Path | None = None) -> Trajectory:
    """Read a States CSV (and optionally an actions file) back into a `Trajectory`.

    Without actions every `actions[t]` is None. `failed[t]` is inferred: an action that is
    applicable in the previous state and would change it, yet the state is unchanged.
    """
    from fss_sat.io import read_actions, read_states

    states = read_states(task, path)
    n = states.shape[0]
    actions: list[int | None] = read_actions(task, actions_path, n) if actions_path is not None else [None] * n
    failed = np.zeros(n, dtype=bool)
    app = ActionTables(task)
    for t in range(1, n):
        k = actions[t]
        if k is None:
            continue
        prev = states[t - 1]
        if k not in set(app.applicable(prev).tolist()):
            raise InputError(f"{actions_path}: action {task.actions[k]} before frame {t} is not applicable in frame {t - 1}")
        nxt = app.apply(prev, k)
        if np.array_equal(states[t], prev) and not np.array_equal(nxt, prev):
            failed[t] = True
        elif not np.array_equal(states[t], nxt):
            raise InputError(f"{path}: frame {t} is neither the result of {task.actions[k]} nor unchanged")
    return Trajectory(states, tuple(actions), failed)
