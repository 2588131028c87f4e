"""Fixed-lag MAP over a window of frames as weighted MaxSAT (planning-as-SAT encoding),
solved by a backend of `fss_sat.solve`."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.solve import INFEASIBLE, make_backend
from fss_sat.temporal.chain import _NO_SEQUENCE
from fss_sat.temporal.model import TransitionModel, _log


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

    ADL (as `Task.apply`): each conditional effect of an event's action gets a fire variable,
    true iff the event is chosen and the effect's condition holds at j-1; it forces its adds at
    j and, unless some fired add of the same event re-adds the atom, its deletes; the frame
    axioms count fired effects as adders / deleters. Copies of one ground action (exclusive
    preconditions, `Task.canonical`): a known action's success is one event per copy (each
    needs its copy's precondition), and "applicable" (the failure's cost, or `forbid`) means
    some copy's precondition holds; with the action unknown every copy is an event of its own,
    and exclusivity makes that one event (and one applicable count) per action name.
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
        from fss_sat.encode import compile_task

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
        self.canonical = task.canonical
        self.copies: dict[int, list[int]] = {}  # first copy -> every copy of that ground action
        for k, c in enumerate(task.canonical):
            self.copies.setdefault(c, []).append(k)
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

    def _effects(self, ev: int, a, j: int, X, hard: list[list[int]], adders, deleters, top: int) -> int:
        """Effect clauses of event `ev` (action `a`, frame j-1 -> j); appends `ev` and the fire
        variables of `a`'s conditional effects to the per-feature `adders` / `deleters` of
        the step's frame axioms. Returns the new top variable."""
        add: dict[int, list[int]] = {i: [ev] for i in a.add}
        dele: dict[int, list[int]] = {i: [ev] for i in a.delete}
        for e in a.cond:
            if not e.add and not e.delete:
                continue
            if e.pos or e.neg:  # phi <-> ev and the condition at j-1
                top += 1
                phi = top
                hard.append([-phi, ev])
                hard.extend([-phi, X(j - 1, p)] for p in e.pos)
                hard.extend([-phi, -X(j - 1, q)] for q in e.neg)
                hard.append([-ev, *(-X(j - 1, p) for p in e.pos), *(X(j - 1, q) for q in e.neg), phi])
            else:
                phi = ev
            for i in e.add:
                add.setdefault(i, []).append(phi)
            for i in e.delete:
                dele.setdefault(i, []).append(phi)
        # source variables are the event's own (ev or fresh), so only duplicates within it matter
        for i, srcs in add.items():
            add[i] = srcs = list(dict.fromkeys(srcs))
            hard.extend([-x, X(j, i)] for x in srcs)
            adders[i].extend(srcs)
        for i, srcs in dele.items():
            back = add.get(i, [])
            if ev in back:  # the atom is added whenever the event happens: adds win
                continue
            srcs = list(dict.fromkeys(srcs))
            hard.extend([-x, -X(j, i), *back] for x in srcs)  # unless a fired add re-adds it
            deleters[i].extend(srcs)
        return top

    def _frame_axioms(self, j: int, X, hard: list[list[int]], extra: list[int], adders, deleters) -> None:
        """A feature changes from j-1 to j only on a reset or through a chosen adder / deleter."""
        for i in range(self.F):
            hard.append([-X(j - 1, i), X(j, i), *extra, *deleters[i]])
            hard.append([X(j - 1, i), -X(j, i), *extra, *adders[i]])

    def _encode_known(self, j, k, R, hard, soft, X, top) -> int:
        rows = self.copies[self.canonical[k]]
        succ = list(range(top + 1, top + len(rows) + 1))  # one success event per copy
        f = top + len(rows) + 1
        top = f
        events = [*succ, f] + ([R] if R is not None else [])
        hard.append(list(events))
        hard.extend([-u, -v] for u, v in _pairs(events))
        adders: list[list[int]] = [[] for _ in range(self.F)]
        deleters: list[list[int]] = [[] for _ in range(self.F)]
        for s, r in zip(succ, rows):
            a = self.acts[r]
            self._pre_clauses(s, a, j, X, hard)
            top = self._effects(s, a, j, X, hard, adders, deleters, top)
            if self.c_success is None:
                hard.append([-s])
            elif self.c_success:
                soft.append(([-s], self.c_success))
        extra = [R] if R is not None else []
        self._frame_axioms(j, X, hard, extra, adders, deleters)
        if self.model.inapplicable == "forbid":
            if len(rows) == 1:
                self._pre_clauses(f, self.acts[rows[0]], j, X, hard)
            else:  # f -> some copy's precondition
                h = list(range(top + 1, top + len(rows) + 1))
                top += len(rows)
                hard.append([-f, *h])
                for hv, r in zip(h, rows):
                    self._pre_clauses(hv, self.acts[r], j, X, hard)
            if self.c_failure is None:
                hard.append([-f])
            elif self.c_failure:
                soft.append(([-f], self.c_failure))
        elif self.c_failure is None or self.c_failure:
            g = top + 1
            top += 1
            for r in rows:  # any copy applicable -> g
                self._app_var(self.acts[r], j, X, hard, g)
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
        adders: list[list[int]] = [[] for _ in range(self.F)]
        deleters: list[list[int]] = [[] for _ in range(self.F)]
        for k, a in enumerate(self.acts):  # every copy is an event (exclusive preconditions)
            self._pre_clauses(u[k], a, j, X, hard)
            top = self._effects(u[k], a, j, X, hard, adders, deleters, top)
        extra = [R] if R is not None else []
        self._frame_axioms(j, X, hard, extra, adders, deleters)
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
        t0 = time.perf_counter()
        hard, soft, n_vars, off = self.encode(W, keys, anchor)
        solve = _solve_rc2 if self.backend == "rc2" else _solve_cpsat
        model, timed_out = solve(hard, soft, n_vars, self.timeout)
        if model is None and timed_out:  # no solution in time: any model, steered by the frames
            from fss_sat.solve import any_model

            phases = [(j + off) * self.nv + i + 1 if w > 0 else -((j + off) * self.nv + i + 1)
                      for j in range(W.shape[0]) for i, w in enumerate(W[j].tolist())]
            model = any_model(hard, n_vars, phases)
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


def _solve_with(name: str, hard, soft, n_vars: int, timeout: float | None) -> tuple[np.ndarray | None, bool]:
    """(model over variables 1..n_vars, timed_out) from a one-shot `fss_sat.solve` backend;
    (None, False) when the window has no model, (None, True) when none was found in time."""
    options = {"one_shot": True} if name == "cpsat" else {}
    res = make_backend(name, hard, n_vars, **options).solve(soft, timeout=timeout)
    if res.status == INFEASIBLE:
        return None, False
    return res.model, res.timed_out


def _solve_rc2(hard, soft, n_vars: int, timeout: float | None) -> tuple[np.ndarray | None, bool]:
    """The rc2 backend (stratified; an interrupted solve has no proven model)."""
    return _solve_with("rc2", hard, soft, n_vars, timeout)


def _solve_cpsat(hard, soft, n_vars: int, timeout: float | None) -> tuple[np.ndarray | None, bool]:
    """The cpsat backend (1 worker, seed 0; longer soft clauses get relaxation literals)."""
    return _solve_with("cpsat", hard, soft, n_vars, timeout)
