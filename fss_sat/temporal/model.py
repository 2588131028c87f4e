"""The transition model: events between two frames, their log-probabilities, action tables
and action resolution (names, indices or unknown)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError

METHODS = ("exact", "maxsat", "auto")
OBJECTIVES = ("explanation", "states")
BACKENDS = ("cpsat", "rc2")
INAPPLICABLE = ("fail", "forbid")

ActionLike = int | str | None

def _log(x: float) -> float:
    """`log(x)` with `log(0) = -inf`."""
    return math.log(x) if x > 0 else -math.inf


@dataclass(frozen=True, slots=True)
class TransitionModel:
    """How the state moves between two frames.

    - `p_success`: a tried, applicable action takes effect with this probability; otherwise it
      fails and the state stays as it is.
    - `inapplicable`: what a tried action whose preconditions do not hold does: `"fail"` (the
      state stays, with certainty: a grasp at an absent item grasps nothing) or `"forbid"`
      (impossible: knowing the action was tried says its preconditions held).
    - `noop_weight`: with the action unknown, each applicable action has weight 1 and "nothing
      happens" has weight `noop_weight` (> 0), normalised per state.
    - `p_reset`: with this probability, before anything else, the world jumps to a valid state
      drawn uniformly (the other events share `1 - p_reset`).
    """

    p_success: float = 0.9
    p_reset: float = 0.01
    noop_weight: float = 1.0
    inapplicable: str = "fail"

    def __post_init__(self) -> None:
        for name in ("p_success", "p_reset"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not 0.0 <= float(v) <= 1.0:
                raise InputError(f"{name} must be a probability in [0, 1], got {v!r}")
        if self.p_reset >= 1.0:
            raise InputError(f"p_reset must be below 1, got {self.p_reset}")
        w = self.noop_weight
        if not isinstance(w, (int, float)) or isinstance(w, bool) or not (0.0 < float(w) < math.inf):
            raise InputError(f"noop_weight must be a positive number, got {w!r}")
        if self.inapplicable not in INAPPLICABLE:
            raise InputError(f"inapplicable must be one of {', '.join(INAPPLICABLE)}, got '{self.inapplicable}'")

    # event log-probabilities; `log_n_states` is log S, the count the reset spreads over
    @property
    def log_not_reset(self) -> float:
        return math.log1p(-self.p_reset)

    def log_reset(self, log_n_states: float) -> float:
        """log P(reset to one given state) = log p_reset - log S."""
        return _log(self.p_reset) - log_n_states

    @property
    def log_success(self) -> float:
        return self.log_not_reset + _log(self.p_success)

    @property
    def log_failure(self) -> float:
        """The tried action was applicable and failed: the state stays."""
        return self.log_not_reset + _log(1.0 - self.p_success)

    @property
    def log_inapplicable(self) -> float:
        """The tried action was not applicable: the state stays (`fail`) or impossible (`forbid`)."""
        return self.log_not_reset if self.inapplicable == "fail" else -math.inf

    def log_act(self, n_applicable: np.ndarray | int) -> np.ndarray:
        """Unknown action: log P(one given applicable action) in a state with n applicable."""
        return self.log_not_reset - np.log(np.asarray(n_applicable, dtype=float) + self.noop_weight)

    def log_noop(self, n_applicable: np.ndarray | int) -> np.ndarray:
        """Unknown action: log P(nothing happens) in a state with n applicable actions."""
        return self.log_act(n_applicable) + math.log(self.noop_weight)


class ActionTables:
    """Bool `A x F` masks of every ground action's preconditions and effects, for vectorised
    applicability and successor computation (walks, temporal scoring).

    Conditional effects (`GroundEffect`) are rows of their own (`cpos`, `cneg`, `cadd`,
    `cdel`, owned by action `ceff[e]`), fired where their condition holds in the state before.
    Copies of one ground action (a disjunctive precondition, see `GroundAction`) act as one
    action under the index of the first copy (`Task.canonical`): only that row is ever
    applicable, when any copy is, so counts of applicable actions and action names stay exact.
    """

    def __init__(self, task: Task) -> None:
        A, F = len(task.actions), task.n_features
        self.pre = np.zeros((A, F), dtype=bool)
        self.neg = np.zeros((A, F), dtype=bool)
        self.add = np.zeros((A, F), dtype=bool)
        self.dele = np.zeros((A, F), dtype=bool)
        for k, a in enumerate(task.actions):
            self.pre[k, list(a.pre_pos)] = True
            self.neg[k, list(a.pre_neg)] = True
            self.add[k, list(a.add)] = True
            self.dele[k, list(a.delete)] = True
        effects = [(k, e) for k, a in enumerate(task.actions) for e in a.cond]
        E = len(effects)
        self.ceff = np.array([k for k, _ in effects], dtype=np.int64)
        self.cpos = np.zeros((E, F), dtype=bool)
        self.cneg = np.zeros((E, F), dtype=bool)
        self.cadd = np.zeros((E, F), dtype=bool)
        self.cdel = np.zeros((E, F), dtype=bool)
        for r, (_, e) in enumerate(effects):
            self.cpos[r, list(e.pos)] = True
            self.cneg[r, list(e.neg)] = True
            self.cadd[r, list(e.add)] = True
            self.cdel[r, list(e.delete)] = True
        self.canonical = np.asarray(task.canonical, dtype=np.int64)
        self._copies = bool(A) and bool(np.any(self.canonical != np.arange(A)))
        self._group: dict[int, list[int]] = {}
        for j, k in enumerate(task.canonical):
            self._group.setdefault(k, []).append(j)

    def _raw_mask(self, s: np.ndarray) -> np.ndarray:
        return ~np.any(self.pre & ~s, axis=1) & ~np.any(self.neg & s, axis=1)

    def applicable_mask(self, s: np.ndarray) -> np.ndarray:
        raw = self._raw_mask(s)
        if not self._copies:
            return raw
        out = np.zeros_like(raw)
        out[self.canonical[raw]] = True
        return out

    def applicable(self, s: np.ndarray) -> np.ndarray:
        """Indices of the actions applicable in `s`, in action order."""
        return np.flatnonzero(self.applicable_mask(s))

    def _fired(self, s: np.ndarray) -> np.ndarray:
        return ~np.any(self.cpos & ~s, axis=1) & ~np.any(self.cneg & s, axis=1)

    def apply(self, s: np.ndarray, k: int) -> np.ndarray:
        """`s` after action `k`: any copy of it stands for the copy applicable in `s`."""
        if self._copies and len(self._group.get(int(self.canonical[k]), ())) > 1:
            for j in self._group[int(self.canonical[k])]:
                if not np.any(self.pre[j] & ~s) and not np.any(self.neg[j] & s):
                    k = j
                    break
        if not self.ceff.size:
            return (s & ~self.dele[k]) | self.add[k]
        mine = (self.ceff == k) & self._fired(s)
        dele = self.dele[k] | np.any(self.cdel[mine], axis=0)
        add = self.add[k] | np.any(self.cadd[mine], axis=0)
        return (s & ~dele) | add

    def successors(self, s: np.ndarray) -> np.ndarray:
        """All `A x F` results of applying each action to `s` (applicable or not)."""
        if not self.ceff.size:
            out = (s[None, :] & ~self.dele) | self.add
        else:
            fired = self._fired(s)
            dele = self.dele.copy()
            add = self.add.copy()
            np.logical_or.at(dele, self.ceff[fired], self.cdel[fired])
            np.logical_or.at(add, self.ceff[fired], self.cadd[fired])
            out = (s[None, :] & ~dele) | add
        if self._copies:
            for j in np.flatnonzero(self._raw_mask(s) & (self.canonical != np.arange(len(self.canonical)))):
                out[self.canonical[j]] = out[j]
        return out


def resolve_action(task: Task, action: Any, where: str = "action", names: Mapping[str, int] | None = None) -> int | None:
    """A ground action index from an index, a name like `pick-up(a,t1)` (case and spaces are
    ignored, as in `io.read_actions`), or None / `-` (unknown). `names` caches the name map."""
    if action is None:
        return None
    if isinstance(action, str):
        if action.strip() == "-":
            return None
        table = names if names is not None else action_names(task)
        key = action.replace(" ", "").lower()
        if key not in table:
            raise InputError(f"{where}: unknown ground action '{action}' for {task.name}")
        return table[key]
    if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)):
        raise InputError(f"{where}: expected a ground action name, index or None, got {action!r}")
    k = int(action)
    if not 0 <= k < len(task.actions):
        raise InputError(f"{where}: action index {k} out of range [0, {len(task.actions)})")
    return task.canonical[k]  # a copy of a ground action stands for the action (`ActionTables`)


def action_names(task: Task) -> dict[str, int]:
    """Ground action name -> index (of its first copy, see `ActionTables`)."""
    out: dict[str, int] = {}
    for k, a in enumerate(task.actions):
        out.setdefault(str(a), k)
    return out


def resolve_actions(task: Task, actions: Sequence[Any] | None, n_frames: int) -> list[int | None]:
    """One action per frame (`actions[0]`, before the first frame, is ignored); None = all unknown."""
    if actions is None:
        return [None] * n_frames
    if isinstance(actions, (str, bytes)):
        raise InputError("actions must be a sequence with one entry per frame, not a string")
    acts = list(actions)
    if len(acts) != n_frames:
        raise InputError(
            f"got {len(acts)} actions for {n_frames} frames: need one per frame "
            "(entry t is the action tried just before frame t; entry 0 is usually None)"
        )
    names = action_names(task)
    return [resolve_action(task, a, f"actions[{t}]", names) for t, a in enumerate(acts)]


def transition_log_prob(
    model: TransitionModel,
    tables: ActionTables,
    prev: np.ndarray,
    nxt: np.ndarray,
    action: int | None,
    log_n_states: float,
    objective: str = "explanation",
) -> float:
    """`log T(nxt | prev, action)`: max over events (`explanation`) or their sum (`states`)."""
    prev = np.asarray(prev, dtype=bool)
    nxt = np.asarray(nxt, dtype=bool)
    if action is not None:
        action = int(tables.canonical[action])
    app = tables.applicable_mask(prev)
    same = bool(np.array_equal(prev, nxt))
    terms: list[float] = [model.log_reset(log_n_states)]
    if action is None:
        n = int(app.sum())
        hits = np.all(tables.successors(prev)[app] == nxt, axis=1)
        terms.extend([float(model.log_act(n))] * int(hits.sum()))
        if same:
            terms.append(float(model.log_noop(n)))
    else:
        if app[action]:
            if np.array_equal(tables.successors(prev)[action], nxt):
                terms.append(model.log_success)
            if same:
                terms.append(model.log_failure)
        elif same:
            terms.append(model.log_inapplicable)
    arr = np.array(terms)
    if objective == "explanation":
        return float(arr.max())
    m = arr.max()
    return float(m) if m == -math.inf else float(m + np.log(np.exp(arr - m).sum()))
