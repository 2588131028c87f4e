"""Temporal state estimation: per-frame probabilities plus the task's transition function.

The per-frame samplers treat each frame on its own. A robot's frames are linked by its actions,
and `TemporalSampler` uses that link as a hidden Markov model over the valid states:

- **observation**: frame t scores a state x by the factored log-odds every other sampler uses,
  `e_t(x) = sum_i x_i (logit(p_ti) - logit(threshold))`;
- **transition** (`TransitionModel`): the action tried before frame t succeeds with probability
  `p_success`, else the state stays; with the action unknown, any applicable action happens
  (uniformly) or nothing does (a no-op of weight `noop_weight`); with probability `p_reset`
  the world jumps to any valid state uniformly (a person moved an item), which lets the
  estimate recover from changes outside the model;
- **prior**: the first state is uniform over the valid states (a constant, left out of scores).

**MAP objective.** The MAP sequence maximises the *total log-score*
`sum_t e_t(x_t) + sum_{t>=1} log T(x_t | x_{t-1}, a_t)`. By default (`objective="explanation"`)
`T` is the probability of the *most likely single event* (success, failure, one action, no-op,
reset) that turns `x_{t-1}` into `x_t`: the MAP of states and events jointly, which is what the
planning-as-SAT encoding optimises, so exact Viterbi and fixed-lag MaxSAT agree exactly. With
`objective="states"` (exact method only) `T` sums over all events: the plain state-sequence
MAP. The two differ only where several events lead to the same state (a reset that lands where
the action would have led anyway), by at most the log of their count per step, and typically
by about `p_reset / (S p_success)` nats.

**Methods.**
- `exact`: forward filtering and forward-backward smoothing (sum-product) and Viterbi
  (max-product) over the reachable states, with sparse successor lists built once from the
  ground actions; the reset is a rank-one term (a `logaddexp` / `max` with one uniform value),
  never an `S x S` matrix.
- `maxsat`: fixed-lag MAP over a window of `window` frames as weighted MaxSAT: one copy of the
  features (and the hard constraints) per frame, linked by event variables with planning-as-SAT
  frame axioms. The window slides one frame at a time; its first state is conditioned on the
  committed estimate of the frame before it (free for the first window). With `window >= T`
  the result is the exact MAP sequence.

**Streaming** (`update(probs, action)`): returns the last state of the MAP sequence over the
frames seen so far, i.e. `argmax_x max_{x_1..x_{t-1}} P(x_1..x_{t-1}, x_t = x, psi_1..t)`
(the max-product filter). For `maxsat` that MAP is over the current window, anchored on the
committed state before it. `predict_sequence` returns, for `exact`, the full Viterbi path; for
`maxsat`, the fixed-lag estimates (frame t from the window that starts at t, so it has seen
`window - 1` later frames) followed by the last window's path: streaming the same frames gives
the same sequence in `smoothed_`.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError, StateSpaceError
from fss_sat.features import probs_from_dict, state_to_dict
from fss_sat.samplers.base import Sampler, log_odds
from fss_sat.statespace import StateSpace
from fss_sat.trajectories import ActionTables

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


# ============================================================================ helpers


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
    return k


def action_names(task: Task) -> dict[str, int]:
    """Ground action name -> index."""
    return {str(a): k for k, a in enumerate(task.actions)}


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


# ============================================================================ exact engine


@dataclass(frozen=True, slots=True)
class _Step:
    """One transition kind (an action index or unknown) over the reachable states.

    `src, dst, logw`: non-reset events (sorted by dst, then src), for max-product; `starts`,
    `counts`, `udst`, `group`: the dst groups; `matrix`: `S x S` (dst, src) probabilities of
    the non-reset events summed, for sum-product; `log_reset`: the uniform reset term.
    """

    src: np.ndarray
    dst: np.ndarray
    logw: np.ndarray
    starts: np.ndarray
    counts: np.ndarray
    udst: np.ndarray
    group: np.ndarray
    matrix: Any
    log_reset: float


class _ExactChain:
    """Filtering and Viterbi over the reachable states of a `StateSpace`."""

    def __init__(self, space: StateSpace, model: TransitionModel, objective: str) -> None:
        self.space = space
        self.model = model
        self.objective = objective
        self.M = space.bit_matrix().astype(np.float64)
        self.S = len(space)
        self.log_S = math.log(self.S)
        indptr, target, action = space.successors()
        self.src_all = np.repeat(np.arange(self.S, dtype=np.int64), np.diff(indptr))
        self.dst_all = target
        self.act_all = action
        self.n_app = np.diff(indptr)
        self._steps: dict[int | None, _Step] = {}

    def step(self, key: int | None) -> _Step:
        st = self._steps.get(key)
        if st is None:
            st = self._build_step(key)
            self._steps[key] = st
        return st

    def _build_step(self, key: int | None) -> _Step:
        from scipy import sparse

        m, S = self.model, self.S
        diag_idx = np.arange(S, dtype=np.int64)
        if key is None:
            e_src, e_dst = self.src_all, self.dst_all
            e_w = m.log_act(self.n_app[e_src])
            d_w = m.log_noop(self.n_app)
        else:
            sel = self.act_all == key
            e_src, e_dst = self.src_all[sel], self.dst_all[sel]
            e_w = np.full(e_src.size, m.log_success)
            d_w = np.full(S, m.log_inapplicable)
            d_w[e_src] = m.log_failure
        src = np.concatenate([e_src, diag_idx])
        dst = np.concatenate([e_dst, diag_idx])
        logw = np.concatenate([e_w, d_w]).astype(np.float64)
        keep = logw > -np.inf
        src, dst, logw = src[keep], dst[keep], logw[keep]
        prob = np.exp(logw)
        matrix = sparse.csr_matrix((prob, (dst, src)), shape=(S, S))  # duplicates summed
        log_reset = m.log_reset(self.log_S)
        if self.objective == "states":  # merge events per (src, dst) pair, reset included
            pair = src * S + dst
            order = np.argsort(pair, kind="stable")
            pair, logw = pair[order], logw[order]
            first = np.flatnonzero(np.r_[True, pair[1:] != pair[:-1]])
            logw = np.logaddexp.reduceat(logw, first)
            pair = pair[first]
            if log_reset > -np.inf:
                logw = np.logaddexp(logw, log_reset)
            src, dst = pair // S, pair % S
        order = np.lexsort((src, dst))
        src, dst, logw = src[order], dst[order], logw[order]
        starts = np.flatnonzero(np.r_[True, dst[1:] != dst[:-1]]) if dst.size else np.zeros(0, dtype=np.int64)
        counts = np.diff(np.r_[starts, dst.size])
        group = np.repeat(np.arange(starts.size), counts)
        return _Step(src, dst, logw, starts, counts, dst[starts], group, matrix, log_reset)

    # ---------------------------------------------------------------- scores
    def obs(self, W: np.ndarray) -> np.ndarray:
        """`e(x) = W . x` for every reachable state, one row per frame of log-odds `W`."""
        return W @ self.M.T

    def max_step(self, delta: np.ndarray, key: int | None) -> tuple[np.ndarray, np.ndarray]:
        """One max-product step: (new scores before the observation, back-pointers)."""
        st = self.step(key)
        new = np.full(self.S, -np.inf)
        bp = np.full(self.S, -1, dtype=np.int64)
        if st.src.size:
            cand = delta[st.src] + st.logw
            gmax = np.maximum.reduceat(cand, st.starts)
            idx = np.flatnonzero(cand == np.repeat(gmax, st.counts))
            first = idx[np.unique(st.group[idx], return_index=True)[1]]
            new[st.udst] = gmax
            bp[st.udst] = st.src[first]
        if st.log_reset > -np.inf:
            j = int(np.argmax(delta))
            rv = delta[j] + st.log_reset
            mask = rv > new
            new[mask] = rv
            bp[mask] = j
        return new, bp

    def sum_step(self, log_alpha: np.ndarray, key: int | None) -> np.ndarray:
        """One normalised sum-product step (before the observation) in log space."""
        st = self.step(key)
        m = log_alpha.max()
        a = np.exp(log_alpha - m)
        s = st.matrix @ a
        if st.log_reset > -np.inf:
            s = s + math.exp(st.log_reset) * a.sum()
        with np.errstate(divide="ignore"):
            return np.log(s) + m

    def viterbi(self, E: np.ndarray, keys: Sequence[int | None]) -> tuple[np.ndarray, float]:
        """MAP state indices and their total log-score, for observation scores `E` (T x S)."""
        T = E.shape[0]
        back = np.empty((T, self.S), dtype=np.int32)  # T x S back-pointers: the memory bound
        delta = E[0].copy()
        for t in range(1, T):
            new, back[t] = self.max_step(delta, keys[t])
            delta = new + E[t]
            if not np.isfinite(delta.max()):
                raise InputError(_NO_SEQUENCE.format(t=t))
        path = np.empty(T, dtype=np.int64)
        path[-1] = int(np.argmax(delta))
        for t in range(T - 1, 0, -1):
            path[t - 1] = back[t, path[t]]
        return path, float(delta[path[-1]])

    def filter(self, E: np.ndarray, keys: Sequence[int | None]) -> np.ndarray:
        """Normalised filtering posteriors `P(x_t | psi_1..t)`, shape T x S."""
        T = E.shape[0]
        out = np.empty((T, self.S))
        la = E[0] - _logsumexp(E[0])
        out[0] = np.exp(la)
        for t in range(1, T):
            la = self.sum_step(la, keys[t]) + E[t]
            z = _logsumexp(la)
            if not np.isfinite(z):
                raise InputError(_NO_SEQUENCE.format(t=t))
            la = la - z
            out[t] = np.exp(la)
        return out


    def smooth(self, E: np.ndarray, keys: Sequence[int | None]) -> np.ndarray:
        """Forward-backward posteriors `P(x_t | psi_1..T)`, shape T x S (log-space scaled)."""
        T = E.shape[0]
        post = self.filter(E, keys)
        lb = np.zeros(self.S)  # log beta_{T-1} = 0
        for t in range(T - 2, -1, -1):
            st = self.step(keys[t + 1])
            v = E[t + 1] + lb
            m = v.max()
            a = np.exp(v - m)
            s = st.matrix.T @ a
            if st.log_reset > -np.inf:
                s = s + math.exp(st.log_reset) * a.sum()
            with np.errstate(divide="ignore"):
                lb = np.log(s) + m
            lb -= lb.max()
            with np.errstate(divide="ignore"):
                la = np.log(post[t]) + lb
            post[t] = np.exp(la - _logsumexp(la))
        return post


_NO_SEQUENCE = (
    "no valid state sequence explains the actions up to frame {t} "
    "(with inapplicable='forbid', set p_reset > 0 or check the actions)"
)


def _logsumexp(v: np.ndarray) -> float:
    m = float(v.max())
    if m == -math.inf:
        return m
    return m + math.log(float(np.exp(v - m).sum()))


# ============================================================================ MaxSAT engine


@dataclass(frozen=True, slots=True)
class WindowResult:
    """The last window solve: its states, whether it timed out, clause counts and time."""

    states: np.ndarray
    timed_out: bool
    n_vars: int
    n_hard: int
    n_soft: int
    solve_ms: float


class _WindowMaxSat:
    """Fixed-lag MAP over a window of frames as weighted MaxSAT (planning-as-SAT encoding).

    Variables: frame j's features (and the hard constraints' auxiliaries) are block j of
    `n_vars` variables; then event variables per step. Step j (frame j-1 -> j) chooses exactly
    one event: known action k: {success, failure, reset}; unknown: {one of the ground actions,
    no-op, reset} (reset only when `p_reset > 0`). An action event requires its preconditions
    at j-1 and its effects at j; explanatory frame axioms let a feature change only when a
    chosen action adds / deletes it, or on a reset. Costs (integer units, `scale` per nat) are
    the events' negative log-probabilities; the unknown-action normaliser `log(n + w0)` over the
    applicable count n is a totalizer over applicability indicators with telescoped costs.
    """

    def __init__(
        self,
        task: Task,
        model: TransitionModel,
        *,
        log_n_states: float,
        backend: str,
        rules: Any,
        scale: float,
        timeout: float | None,
        max_applicable: int | None = None,
    ) -> None:
        from fss_sat.constraints.base import ConstraintConfig
        from fss_sat.constraints.derive import compile_task

        self.task = task
        self.model = model
        self.log_n_states = log_n_states
        self.backend = backend
        self.scale = scale
        self.timeout = timeout
        enc = compile_task(task, rules=rules, config=ConstraintConfig(cycle_encoding="closure"))
        self.enc = enc
        self.nv = enc.n_vars
        self.F = task.n_features
        self.clauses = [list(c) for c in enc.clauses]
        self.acts = task.actions
        A = len(self.acts)
        self.max_applicable = A if max_applicable is None else max(0, min(A, int(max_applicable)))
        self.adders: list[list[int]] = [[] for _ in range(self.F)]
        self.deleters: list[list[int]] = [[] for _ in range(self.F)]
        for k, a in enumerate(self.acts):
            for i in a.add:
                self.adders[i].append(k)
            for i in a.delete:
                self.deleters[i].append(k)
        m = model
        self.c_not_reset = self._cost(-m.log_not_reset)
        self.c_reset = self._cost(-m.log_reset(log_n_states))
        self.c_success = self._cost(-_log(m.p_success))
        self.c_failure = self._cost(-_log(1.0 - m.p_success))
        lw = math.log(m.noop_weight)
        # telescoped count costs: sum_{m<=n} c_m = round(s log(n + w0)) - round(s log w0)
        cum = [int(round(scale * math.log(j + m.noop_weight))) for j in range(self.max_applicable + 1)]
        self.c_count = [cum[j] - cum[j - 1] for j in range(1, len(cum))]
        self.c_act_extra = int(round(scale * lw)) if lw > 0 else 0
        self.c_noop_extra = int(round(-scale * lw)) if lw < 0 else 0

    def _cost(self, nats: float) -> int | None:
        """Integer cost units; None for an impossible event (infinite cost)."""
        if nats == math.inf:
            return None
        return int(round(nats * self.scale))

    # ---------------------------------------------------------------- encoding
    def encode(
        self, W: np.ndarray, keys: Sequence[int | None], anchor: np.ndarray | None
    ) -> tuple[list[list[int]], list[tuple[list[int], int]], int, int]:
        """(hard, soft, n_vars, first window block) for integer weights `W` (L x F).

        `keys[j]` is the action before window frame j (`keys[0]` is used only with an anchor).
        """
        L = W.shape[0]
        off = 1 if anchor is not None else 0
        n_frames = L + off
        nv = self.nv
        top = n_frames * nv
        hard: list[list[int]] = []
        soft: list[tuple[list[int], int]] = []

        def X(j: int, i: int) -> int:
            return j * nv + i + 1

        def new_var() -> int:
            nonlocal top
            top += 1
            return top

        if anchor is not None:
            hard.extend([[X(0, i)] if v else [-X(0, i)] for i, v in enumerate(np.asarray(anchor, dtype=bool))])
        for j in range(off, n_frames):
            o = j * nv
            hard.extend([[l + o if l > 0 else l - o for l in c] for c in self.clauses])
            for i, w in enumerate(W[j - off].tolist()):
                if w > 0:
                    soft.append(([X(j, i)], int(w)))
                elif w < 0:
                    soft.append(([-X(j, i)], int(-w)))
        m = self.model
        for j in range(1, n_frames):
            key = keys[j - off]
            R = new_var() if m.p_reset > 0 else None
            if R is not None:
                if self.c_not_reset:
                    soft.append(([R], self.c_not_reset))
                if self.c_reset:
                    soft.append(([-R], self.c_reset))
            if key is None:
                top = self._encode_unknown(j, R, hard, soft, X, top)
            else:
                top = self._encode_known(j, key, R, hard, soft, X, top)
        return hard, soft, top, off

    def _pre_clauses(self, ev: int, a, j: int, X, hard: list[list[int]]) -> None:
        hard.extend([-ev, X(j - 1, p)] for p in a.pre_pos)
        hard.extend([-ev, -X(j - 1, q)] for q in a.pre_neg)

    def _app_var(self, a, j: int, X, hard: list[list[int]], var: int) -> None:
        """`preconditions of a at j-1 -> var` (costs push var false otherwise; the converse
        was measured to slow both solvers down slightly, so it is left out)."""
        hard.append([*(-X(j - 1, p) for p in a.pre_pos), *(X(j - 1, q) for q in a.pre_neg), var])

    def _encode_known(self, j, k, R, hard, soft, X, top) -> int:
        a = self.acts[k]
        s, f = top + 1, top + 2
        top += 2
        events = [s, f] + ([R] if R is not None else [])
        hard.append(list(events))
        hard.extend([-u, -v] for u, v in _pairs(events))
        self._pre_clauses(s, a, j, X, hard)
        hard.extend([-s, X(j, i)] for i in a.add)
        hard.extend([-s, -X(j, i)] for i in a.delete)
        add, dele = set(a.add), set(a.delete)
        extra = [R] if R is not None else []
        for i in range(self.F):
            hard.append([-X(j - 1, i), X(j, i), *extra, *([s] if i in dele else [])])
            hard.append([X(j - 1, i), -X(j, i), *extra, *([s] if i in add else [])])
        if self.c_success is None:
            hard.append([-s])
        elif self.c_success:
            soft.append(([-s], self.c_success))
        if self.model.inapplicable == "forbid":
            self._pre_clauses(f, a, j, X, hard)
            if self.c_failure is None:
                hard.append([-f])
            elif self.c_failure:
                soft.append(([-f], self.c_failure))
        elif self.c_failure is None or self.c_failure:
            g = top + 1
            top += 1
            self._app_var(a, j, X, hard, g)
            if self.c_failure is None:
                hard.append([-f, -g])
            else:
                soft.append(([-f, -g], self.c_failure))
        return top

    def _encode_unknown(self, j, R, hard, soft, X, top) -> int:
        from pysat.card import CardEnc, EncType, ITotalizer

        A = len(self.acts)
        u = list(range(top + 1, top + A + 1))
        noop = top + A + 1
        top = noop
        events = u + [noop] + ([R] if R is not None else [])
        card = CardEnc.equals(lits=events, bound=1, top_id=top, encoding=EncType.seqcounter)
        hard.extend(list(c) for c in card.clauses)
        top = max(top, card.nv)
        for k, a in enumerate(self.acts):
            self._pre_clauses(u[k], a, j, X, hard)
            hard.extend([-u[k], X(j, i)] for i in a.add)
            hard.extend([-u[k], -X(j, i)] for i in a.delete)
        extra = [R] if R is not None else []
        for i in range(self.F):
            hard.append([-X(j - 1, i), X(j, i), *extra, *(u[k] for k in self.deleters[i])])
            hard.append([X(j - 1, i), -X(j, i), *extra, *(u[k] for k in self.adders[i])])
        if self.c_act_extra:
            soft.append(([noop, *extra], self.c_act_extra))
        if self.c_noop_extra:  # every event but an action pays it: a uniform shift
            soft.append(([-noop], self.c_noop_extra))
            if R is not None:
                soft.append(([-R], self.c_noop_extra))
        if self.max_applicable and any(self.c_count):
            g = list(range(top + 1, top + A + 1))
            top += A
            for k, a in enumerate(self.acts):
                self._app_var(a, j, X, hard, g[k])
            tot = ITotalizer(lits=g, ubound=self.max_applicable, top_id=top)
            try:
                hard.extend(list(c) for c in tot.cnf.clauses)
                top = max(top, tot.top_id)
                rhs = list(tot.rhs)
            finally:
                tot.delete()
            for mth, c in enumerate(self.c_count):
                if c:
                    soft.append(([-rhs[mth], *extra], c))
        return top

    # ---------------------------------------------------------------- solving
    def solve(self, W: np.ndarray, keys: Sequence[int | None], anchor: np.ndarray | None) -> WindowResult:
        import time

        t0 = time.perf_counter()
        hard, soft, n_vars, off = self.encode(W, keys, anchor)
        if self.backend == "rc2":
            model, timed_out = _solve_rc2(hard, soft, n_vars, self.timeout)
        else:
            model, timed_out = _solve_cpsat(hard, soft, n_vars, self.timeout)
        if model is None and timed_out:  # no solution in time: any model, steered by the frames
            phases = [(j + off) * self.nv + i + 1 if w > 0 else -((j + off) * self.nv + i + 1)
                      for j in range(W.shape[0]) for i, w in enumerate(W[j].tolist())]
            model = _any_model(hard, n_vars, phases)
        if model is None:
            raise InputError(_NO_SEQUENCE.format(t=W.shape[0] - 1).replace("up to frame", "in the window ending at frame"))
        L = W.shape[0]
        states = np.zeros((L, self.F), dtype=bool)
        for j in range(L):
            base = (j + off) * self.nv
            states[j] = model[base : base + self.F]
        return WindowResult(states, timed_out, n_vars, len(hard), len(soft), (time.perf_counter() - t0) * 1e3)


def _pairs(xs: Sequence[int]):
    for a in range(len(xs)):
        for b in range(a + 1, len(xs)):
            yield xs[a], xs[b]


def _any_model(hard, n_vars: int, phases: list[int]) -> np.ndarray | None:
    """Some model of the hard clauses (SAT, phases towards the frames' evidence), or None."""
    from pysat.solvers import Solver

    with Solver(name="m22", bootstrap_with=hard) as s:
        s.set_phases(phases)
        if not s.solve():
            return None
        lits = np.asarray(s.get_model(), dtype=np.int64)
    out = np.zeros(n_vars, dtype=bool)
    pos = lits[(lits > 0) & (lits <= n_vars)]
    out[pos - 1] = True
    return out


def _solve_rc2(hard, soft, n_vars: int, timeout: float | None) -> tuple[np.ndarray | None, bool]:
    """Optimal model as a bool array over variables 1..n_vars (index v-1), or None."""
    from pysat.examples.rc2 import RC2Stratified
    from pysat.formula import WCNF

    w = WCNF()
    for c in hard:
        w.append(c)
    for c, wt in soft:
        w.append(c, weight=wt)
    w.nv = max(w.nv, n_vars)
    rc2 = RC2Stratified(w, solver="g3", adapt=True, exhaust=True, minz=True, blo="cluster")
    timer = None
    fired = threading.Event()

    def interrupt() -> None:
        fired.set()
        rc2.interrupt()

    try:
        if timeout is not None:
            timer = threading.Timer(timeout, interrupt)
            timer.start()
        model = rc2.compute(expect_interrupt=timeout is not None)
        interrupted = fired.is_set()
    finally:
        if timer is not None:
            timer.cancel()
        rc2.delete()
    if model is None or interrupted:  # an interrupted RC2 has no proven-feasible model
        return None, interrupted
    out = np.zeros(n_vars, dtype=bool)
    lits = np.asarray(model, dtype=np.int64)
    pos = lits[(lits > 0) & (lits <= n_vars)]
    out[pos - 1] = True
    return out, False


def _solve_cpsat(hard, soft, n_vars: int, timeout: float | None) -> tuple[np.ndarray | None, bool]:
    """CP-SAT on the clause proto (1 worker, seed 0). Soft clauses of length > 1 get a relaxation
    literal. Returns (model over 1..n_vars, timed_out)."""
    from ortools.sat.python import cp_model

    model = cp_model.CpModel()
    proto = model.Proto()
    n_relax = sum(1 for c, _ in soft if len(c) > 1)
    total = n_vars + n_relax
    for _ in range(total):
        proto.variables.add().domain.extend([0, 1])
    # DIMACS literal l -> CP-SAT ref: l - 1 for l > 0, and l itself (= -(|l| - 1) - 1) for l < 0
    for c in hard:
        proto.constraints.add().bool_or.literals.extend([l - 1 if l > 0 else l for l in c])
    obj_vars: list[int] = []
    obj_coef: list[int] = []
    offset = 0
    nxt = n_vars
    for c, w in soft:
        if len(c) == 1:
            l = c[0]
            if l > 0:  # cost w when x is false: w - w x
                offset += w
                obj_vars.append(l - 1)
                obj_coef.append(-w)
            else:  # cost w when x is true
                obj_vars.append(-l - 1)
                obj_coef.append(w)
        else:
            b = nxt
            nxt += 1
            proto.constraints.add().bool_or.literals.extend([*(l - 1 if l > 0 else l for l in c), b])
            obj_vars.append(b)
            obj_coef.append(w)
    proto.objective.vars.extend(obj_vars)
    proto.objective.coeffs.extend(obj_coef)
    proto.objective.offset = float(offset)
    solver = cp_model.CpSolver()
    p = solver.parameters
    p.num_workers = 1
    p.random_seed = 0
    if timeout is not None:
        p.max_time_in_seconds = float(timeout)
    status = solver.Solve(model)
    if status == cp_model.OPTIMAL:
        timed_out = False
    elif status == cp_model.FEASIBLE:
        timed_out = True
    elif status == cp_model.INFEASIBLE:
        return None, False
    else:
        return None, True
    vals = np.fromiter(solver.ResponseProto().solution, dtype=np.int64, count=total)[:n_vars]
    return vals.astype(bool), timed_out


# ============================================================================ the sampler


@dataclass(slots=True)
class _Stream:
    """Streaming state: frame count, exact max-product / filter vectors, fixed-lag buffers."""

    t: int = 0
    delta: np.ndarray | None = None
    log_alpha: np.ndarray | None = None
    weights: list[np.ndarray] = field(default_factory=list)
    keys: list[int | None] = field(default_factory=list)
    anchor: np.ndarray | None = None
    last: np.ndarray | None = None
    committed: list[np.ndarray] = field(default_factory=list)


class TemporalSampler(Sampler):
    """MAP state sequences and filtering marginals from per-frame probabilities and actions.

    Parameters (keyword-only): `model` (`TransitionModel`), `method` ("exact", "maxsat" or
    "auto": exact when BFS fits under `max_states`), `window` (frames per fixed-lag MaxSAT
    window), `backend` ("cpsat" or "rc2"), `threshold`, `objective` ("explanation" or, exact
    only, "states"; see the module docstring), `rules` (constraint rules for the per-frame hard
    clauses), `timeout` (seconds per window solve), `scale` (integer cost units per nat, at
    least 1e6 for a `1e-6` nats-per-weight bound), `max_states` (BFS cap) and `n_states` (the
    number of valid states the reset spreads over; default the reachable count, or `2**F` when
    BFS passes the cap).
    """

    def __init__(
        self,
        task: Task,
        *,
        model: TransitionModel | None = None,
        method: str = "exact",
        window: int = 8,
        backend: str = "cpsat",
        threshold: float = 0.5,
        objective: str = "explanation",
        rules: Any = None,
        timeout: float | None = 10.0,
        scale: float = 1e6,
        max_states: int = 200_000,
        n_states: int | None = None,
    ) -> None:
        super().__init__(task, threshold=threshold)
        self.model = model if model is not None else TransitionModel()
        self.method = method
        self.window = window
        self.backend = backend
        self.objective = objective
        self.rules = rules
        self.timeout = timeout
        self.scale = scale
        self.max_states = max_states
        self.n_states = n_states

    # ---------------------------------------------------------------- fitting
    def fit(self, states: np.ndarray | None = None, *, space: StateSpace | None = None) -> TemporalSampler:
        """Validate the options and build the engine (BFS for exact; the clause template for
        MaxSAT). `states` is ignored: validity is reachability. `space` reuses a `StateSpace`."""
        if not isinstance(self.model, TransitionModel):
            raise InputError(f"model must be a TransitionModel, got {type(self.model).__name__}")
        if self.method not in METHODS:
            raise InputError(f"unknown temporal method '{self.method}': choose from {', '.join(METHODS)}")
        if self.objective not in OBJECTIVES:
            raise InputError(f"unknown objective '{self.objective}': choose from {', '.join(OBJECTIVES)}")
        if self.backend not in BACKENDS:
            raise InputError(f"unknown MaxSAT backend '{self.backend}': choose from {', '.join(BACKENDS)}")
        if isinstance(self.window, bool) or not isinstance(self.window, (int, np.integer)) or self.window < 1:
            raise InputError(f"window must be a positive integer, got {self.window!r}")
        if not self.scale >= 1:
            raise InputError(f"scale must be at least 1, got {self.scale}")
        if self.n_states is not None and (not isinstance(self.n_states, (int, np.integer)) or self.n_states < 1):
            raise InputError(f"n_states must be a positive integer, got {self.n_states!r}")
        method = self.method
        sp = space
        if sp is None and method in ("exact", "auto"):
            try:
                sp = StateSpace.build(self.task, max_states=self.max_states)
            except StateSpaceError:
                if method == "exact":
                    raise
                sp = None
        if method == "auto":
            method = "exact" if sp is not None else "maxsat"
        if method == "maxsat" and self.objective != "explanation":
            raise InputError("objective='states' needs method='exact'; fixed-lag MaxSAT optimises 'explanation'")
        if self.n_states is not None:
            log_S = math.log(int(self.n_states))
        elif sp is not None:
            log_S = math.log(len(sp))
        elif method == "maxsat":
            try:
                sp = StateSpace.build(self.task, max_states=self.max_states)
                log_S = math.log(len(sp))
            except StateSpaceError:
                log_S = self.task.n_features * math.log(2.0)
        self.method_ = method
        self.log_n_states_ = log_S
        self.space_ = sp
        self._tables = ActionTables(self.task)
        self._names = action_names(self.task)
        if method == "exact":
            if self.n_states is not None and int(self.n_states) != len(sp):
                raise InputError(f"n_states={self.n_states} but the task has {len(sp)} reachable states")
            self._chain = _ExactChain(sp, self.model, self.objective)
            self._window = None
        else:
            self._chain = None
            max_app = int(np.diff(sp.successors()[0]).max()) if sp is not None else None
            self._window = _WindowMaxSat(
                self.task, self.model, log_n_states=log_S, backend=self.backend, rules=self.rules,
                scale=self.scale, timeout=self.timeout, max_applicable=max_app,
            )
        self._stream = _Stream()
        self.fitted_ = True
        return self

    # ---------------------------------------------------------------- batch
    def _weights(self, arr: np.ndarray) -> np.ndarray:
        return log_odds(arr, self.threshold)

    def predict_sequence(self, P: Any, actions: Sequence[ActionLike] | None = None) -> np.ndarray:
        """The MAP state sequence (bool T x F); `actions[t]` is the action tried before frame t."""
        arr = self._check(P)
        keys = resolve_actions(self.task, actions, arr.shape[0])
        W = self._weights(arr)
        if self.method_ == "exact":
            E = self._chain.obs(W)
            path, score = self._chain.viterbi(E, keys)
            self.map_score_ = score
            self.indices_ = path
            return self._chain.space.bit_matrix()[path].copy()
        return self._fixed_lag(W, keys)

    def _fixed_lag(self, W: np.ndarray, keys: list[int | None]) -> np.ndarray:
        T, k = W.shape[0], int(self.window)
        Wi = self._int_weights(W)
        out: list[np.ndarray] = []
        anchor = None
        timed = 0
        for start in range(max(1, T - k + 1)):
            res = self._window.solve(Wi[start : start + k], keys[start : start + k], anchor)
            timed += int(res.timed_out)
            if start + k < T:
                out.append(res.states[0])
                anchor = res.states[0]
            else:
                out.extend(res.states)
        self.window_timeouts_ = timed
        return np.array(out, dtype=bool).reshape(T, self.task.n_features)

    def _int_weights(self, W: np.ndarray) -> np.ndarray:
        return np.rint(W * self.scale).astype(np.int64)

    def predict(self, P: Any) -> np.ndarray:
        """`predict_sequence(P)` with every action unknown."""
        return self.predict_sequence(P)

    def filter_posterior(self, P: Any, actions: Sequence[ActionLike] | None = None) -> np.ndarray:
        """Exact filtering posteriors over the reachable states, `P(x_t = s | psi_1..t)`, T x S
        (states in `space_` order). Exact method only."""
        arr = self._check(P)
        if self.method_ != "exact":
            raise InputError("filtering marginals need method='exact' (the task must be enumerable)")
        keys = resolve_actions(self.task, actions, arr.shape[0])
        return self._chain.filter(self._chain.obs(self._weights(arr)), keys)

    def filter_marginals(self, P: Any, actions: Sequence[ActionLike] | None = None) -> np.ndarray:
        """Exact per-frame filtering marginals `P(x_t,i = 1 | psi_1..t)`, float T x F."""
        post = self.filter_posterior(P, actions)
        return np.clip(post @ self._chain.M, 0.0, 1.0)

    def smooth_posterior(self, P: Any, actions: Sequence[ActionLike] | None = None) -> np.ndarray:
        """Exact smoothing posteriors `P(x_t = s | psi_1..T)` (forward-backward), T x S."""
        arr = self._check(P)
        if self.method_ != "exact":
            raise InputError("smoothing marginals need method='exact' (the task must be enumerable)")
        keys = resolve_actions(self.task, actions, arr.shape[0])
        return self._chain.smooth(self._chain.obs(self._weights(arr)), keys)

    def smooth_marginals(self, P: Any, actions: Sequence[ActionLike] | None = None) -> np.ndarray:
        """Exact per-frame smoothing marginals `P(x_t,i = 1 | psi_1..T)`, float T x F."""
        return np.clip(self.smooth_posterior(P, actions) @ self._chain.M, 0.0, 1.0)

    def predict_proba(self, P: Any) -> np.ndarray:
        """`filter_marginals(P)` with every action unknown."""
        return self.filter_marginals(P)

    # ---------------------------------------------------------------- scores
    def log_score(self, P: Any, actions: Sequence[ActionLike] | None, states: np.ndarray) -> float:
        """Total log-score of a state sequence under this sampler's objective (prior omitted):
        `sum_t e_t(x_t) + sum_{t>=1} log T(x_t | x_{t-1}, a_t)`; -inf if the sequence is impossible."""
        arr = self._check(P)
        X = np.asarray(states, dtype=bool)
        if X.shape != arr.shape:
            raise InputError(f"states have shape {X.shape}, expected {arr.shape}")
        keys = resolve_actions(self.task, actions, arr.shape[0])
        W = self._weights(arr)
        total = float((W * X).sum())
        for t in range(1, X.shape[0]):
            total += transition_log_prob(
                self.model, self._tables, X[t - 1], X[t], keys[t], self.log_n_states_, self.objective
            )
        return total

    # ---------------------------------------------------------------- streaming
    def restart(self) -> TemporalSampler:
        """Forget the frames seen so far: the next `update` starts a new sequence."""
        self._ensure_fitted()
        self._stream = _Stream()
        return self

    def update(self, probs: Any, action: ActionLike = None, *, missing: str = "error") -> np.ndarray:
        """Take one frame (an F row or an s3e dict) and the action tried before it; return the
        current state estimate (bool F): the last state of the MAP sequence so far (see module
        docstring). The action of the first frame of a stream is ignored. `missing="prior"`:
        features absent from a dict are p = 0.5."""
        self._ensure_fitted()
        if isinstance(probs, Mapping):
            row = probs_from_dict(self.task, probs, missing=missing)
        else:
            row = np.asarray(probs, dtype=float)
            if row.ndim == 2 and row.shape[0] == 1:
                row = row[0]
            if row.ndim != 1:
                raise InputError(f"update takes one frame: a row of {self.task.n_features} probabilities, got shape {row.shape}")
        arr = self._check(row[None, :])
        key = resolve_action(self.task, action, f"frame {self._stream.t}: action", self._names)
        w = self._weights(arr)[0]
        st = self._stream
        if self.method_ == "exact":
            out = self._update_exact(st, w, key)
        else:
            out = self._update_maxsat(st, w, key)
        st.t += 1
        return out

    def _update_exact(self, st: _Stream, w: np.ndarray, key: int | None) -> np.ndarray:
        ch = self._chain
        e = ch.obs(w[None, :])[0]
        if st.delta is None:
            st.delta = e
            la = e
        else:
            new, _ = ch.max_step(st.delta, key)
            st.delta = new + e
            la = ch.sum_step(st.log_alpha, key) + e
            if not np.isfinite(st.delta.max()):
                raise InputError(_NO_SEQUENCE.format(t=st.t))
        st.log_alpha = la - _logsumexp(la)
        self.marginals_ = np.clip(np.exp(st.log_alpha) @ ch.M, 0.0, 1.0)
        idx = int(np.argmax(st.delta))
        self.index_ = idx
        return ch.space.bit_matrix()[idx].copy()

    def _update_maxsat(self, st: _Stream, w: np.ndarray, key: int | None) -> np.ndarray:
        k = int(self.window)
        if len(st.weights) == k:  # slide: commit the first frame of the last window's path
            st.anchor = st.last[0]
            st.committed.append(st.last[0])
            st.weights.pop(0)
            st.keys.pop(0)
        st.weights.append(self._int_weights(w[None, :])[0])
        st.keys.append(key)
        res = self._window.solve(np.array(st.weights), st.keys, st.anchor)
        self.window_result_ = res
        st.last = res.states
        return res.states[-1].copy()

    @property
    def smoothed_(self) -> np.ndarray:
        """The stream's fixed-lag sequence so far (maxsat: committed frames + last window path;
        exact: the Viterbi path is not kept while streaming, so this raises)."""
        st = self._stream
        if self.method_ != "maxsat":
            raise InputError("smoothed_ is kept for method='maxsat'; use predict_sequence for exact")
        if st.last is None:
            return np.zeros((0, self.task.n_features), dtype=bool)
        return np.array([*st.committed, *st.last], dtype=bool)

    def __call__(
        self, probs: Mapping[str, float | None], action: ActionLike = None, *, missing: str = "error"
    ) -> dict[str, bool]:
        """Streaming drop-in: `{atom: p}` (+ the action tried before this frame) -> `{atom: bool}`."""
        return state_to_dict(self.task, self.update(probs, action, missing=missing))
