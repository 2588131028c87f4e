"""`ConstrainedEstimator`: the s3e drop-in whose states always obey the domain.

It wraps an s3e 0.5 estimator (`estimate(images, ...)` returning a `PredictionSet`) or an
old-style one (`ProbabilisticEstimator`), replaces thresholding by the sampler's most likely
valid state, and returns a `ConstrainedEstimate`; see the package docstring. s3e and
unified-planning are imported only inside the methods that need them.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from fss_sat.adapters.arguments import _check_confidence, _is_file, _is_sampler, _s3e_arg, with_threshold
from fss_sat.adapters.states import _derived_table, _key, _static_groundings
from fss_sat.domain import Task, load_task
from fss_sat.errors import InputError
from fss_sat.features import parse_atom, probs_from_dict, state_to_dict
from fss_sat.samplers.base import Sampler

if TYPE_CHECKING:
    from s3e import PredictionSet

PLANNING_HINT = "pip install 'fss_sat[planning]'"


class ProbabilisticEstimator(Protocol):
    """The old protocol: one probability per atom (`None`: no evidence)."""

    def estimate_probabilities(self, images: Any) -> dict[str, float | None]: ...


@dataclasses.dataclass(frozen=True)
class ConstrainedEstimate:
    """One frame's result: the valid state and what it was computed from.

    `state`: every feature, static atom and derived atom -> bool, a valid state (keys in the
    estimator's own predicate order when it has one; a derived atom's value is computed from
    the state); `probabilities`: P(true) per feature as the sampler saw
    it (canonical order; unqueried or abstaining atoms are 0.5); `predictions`: the s3e
    `PredictionSet` (calibrated when a calibrator was passed; None for old-style estimators);
    `confidence`: the threshold prior used; `asked`: the predicates the estimator was asked
    about (None for an old-style estimator, which answers every atom itself); `skipped`: the
    estimator's predicates left unasked because the domain already settles them (static atoms,
    atoms the hard constraints force, derived atoms).
    """

    state: dict[str, bool]
    probabilities: dict[str, float]
    predictions: PredictionSet | None
    confidence: float
    asked: tuple[str, ...] | None = None
    skipped: tuple[str, ...] = ()

    @property
    def prompts_saved(self) -> int:
        """Prompts not sent: the predicates in `skipped`."""
        return len(self.skipped)

    @property
    def flipped(self) -> tuple[str, ...]:
        """Features where the state differs from thresholding at `confidence` (the repairs)."""
        return tuple(f for f, p in self.probabilities.items() if (p >= self.confidence) != self.state[f])




class ConstrainedEstimator:
    """A state estimator whose states are the most likely valid ones (see the module docstring).

    `sampler`: a fitted or unfitted fss_sat sampler bound to the estimator's task; None builds
    `MaxSatSampler(load_task(estimator.domain_pddl, estimator.problem_pddl))`. Probabilities
    for atoms the estimator was not asked about are the prior (p = 0.5). Other attributes
    (`engine`, `up_problem`, `calibration_meta`, ...) are the wrapped estimator's.
    """

    def __init__(self, estimator: Any, sampler: Sampler | None = None) -> None:
        self._s3e = callable(getattr(estimator, "estimate", None))
        if not self._s3e and not callable(getattr(estimator, "estimate_probabilities", None)):
            raise InputError(
                f"{type(estimator).__name__} has no estimate_probabilities(images) method "
                "and no s3e estimate(images) method"
            )
        self.estimator = estimator
        self._pddl: tuple[str, str] | None = None
        domain, problem = getattr(estimator, "domain_pddl", None), getattr(estimator, "problem_pddl", None)
        if domain is not None and problem is not None:
            self._pddl = (os.fspath(domain), os.fspath(problem))
        if sampler is None:
            if self._pddl is None:
                raise InputError(
                    f"{type(estimator).__name__} has no domain_pddl/problem_pddl: pass a sampler, "
                    "e.g. ConstrainedEstimator(estimator, MaxSatSampler(load_task(domain, problem)))"
                )
            from fss_sat.samplers.maxsat import MaxSatSampler

            sampler = MaxSatSampler(load_task(*self._pddl))
        self._install(sampler)

    # ------------------------------------------------------------------ state
    def _install(self, sampler: Any) -> None:
        if not _is_sampler(sampler):
            raise InputError(f"sampler must be an fss_sat sampler bound to a task, got {type(sampler).__name__}")
        task = sampler.task
        statics = _static_groundings(task)
        static_true = {str(a) for a in task.static_atoms}
        known = {*task.features, *statics}
        own = list(getattr(self.estimator, "predicates", None) or ())
        unknown = [p for p in own if _key(p) not in known and not task.is_static_name(_key(p))]
        if unknown:
            more = f" and {len(unknown) - 1} more" if len(unknown) > 1 else ""
            raise InputError(f"estimator predicate '{unknown[0]}'{more} is not an atom of {task.name}")
        unasked = set(task.features) - {_key(p) for p in own} if own else set()
        if unasked:
            first = next(f for f in task.features if f in unasked)
            raise InputError(f"feature '{first}' of {task.name} is not among the estimator's predicates")
        # output keys: the estimator's own spelling and order, then the task's remaining atoms
        self._keys = {_key(p): p for p in own}
        for name in (*task.features, *statics):
            self._keys.setdefault(name, name)
        derived = _derived_table(task)
        self._static = {k: (k in static_true) for k in self._keys if k not in task.index and k not in derived}
        self._derived_dnf = {k: derived[k] for k in self._keys if k in derived}
        self.sampler = sampler
        self._derived: dict[float, Any] = {}
        self._up: Any = None
        self._plan: tuple[tuple[str, ...], tuple[str, ...]] | None = None  # (open, known) predicates
        self._circuit: Any = None

    @property
    def task(self) -> Task:
        return self.sampler.task

    @property
    def predicates(self) -> list[str]:
        """The estimator's grounded predicates (every feature and static atom if it has none)."""
        own = getattr(self.estimator, "predicates", None)
        return list(own) if own is not None else list(self._keys.values())

    @property
    def confidence(self) -> float:
        """The default `confidence`: the estimator's own, else the sampler's threshold."""
        own = getattr(self.estimator, "confidence", None)
        return own if own is not None else self.sampler.threshold

    @confidence.setter
    def confidence(self, value: float) -> None:
        value = _check_confidence(value)
        if hasattr(self.estimator, "confidence"):
            self.estimator.confidence = value
        else:
            self.sampler = with_threshold(self.sampler, value)
            self._derived = {}

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_") or "estimator" not in self.__dict__:
            raise AttributeError(name)
        return getattr(self.estimator, name)

    def sampler_for(self, confidence: float | None = None) -> Any:
        """The sampler used at `confidence`: the given one at its own threshold, else a copy."""
        t = _check_confidence(self.confidence if confidence is None else confidence)
        base = self.sampler
        if t == float(base.threshold):
            return base
        if t not in self._derived:
            inner = getattr(base, "second", base)
            if isinstance(inner, Sampler) and not hasattr(inner, "fitted_") and not inner.requires_data:
                inner.fit()  # what its first use would do; the copies share the fit
            self._derived[t] = with_threshold(base, t)
        return self._derived[t]

    def known_predicates(self) -> tuple[str, ...]:
        """The estimator's predicates the domain settles, which `estimate` does not ask by
        default: static atoms, derived atoms, and features the sampler's hard constraints force
        (`Sampler.fixed_features`: none for a sampler that does not enforce them)."""
        return self._query_plan()[1]

    def open_predicates(self) -> tuple[str, ...]:
        """The estimator's predicates `estimate` asks by default (the others are known)."""
        return self._query_plan()[0]

    def _query_plan(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        plan = self._plan
        if plan is None:
            task = self.task
            fixed = self.sampler.fixed_features() if callable(getattr(self.sampler, "fixed_features", None)) else None
            forced = set() if fixed is None else {task.features[i] for i in np.flatnonzero(fixed[0] | fixed[1])}
            open_, known = [], []
            for name in self.predicates:
                k = _key(name)
                (known if k in forced or k not in task.index else open_).append(name)
            plan = self._plan = (tuple(open_), tuple(known))
        return plan

    def _derived_values(self, bits: np.ndarray) -> dict[str, bool]:
        """Each ground derived atom's value in the state `bits` (its DNF over the features)."""
        from fss_sat.domain.dnf import holds

        row = np.asarray(bits, dtype=bool).tolist()
        return {k: holds(d, row) for k, d in self._derived_dnf.items()}

    # ------------------------------------------------------------- estimation
    def _constrain(
        self, probs: Mapping[str, float | None], predictions: Any, confidence: float | None,
        asked: Sequence[str] | None = None,
    ) -> ConstrainedEstimate:
        task = self.task
        t = _check_confidence(self.confidence if confidence is None else confidence)
        row = probs_from_dict(task, probs, missing="prior")
        bits = self.sampler_for(t).predict(row[None, :])[0]
        skipped: tuple[str, ...] = ()
        if asked is not None:
            chosen = set(asked)
            skipped = tuple(p for p in self.known_predicates() if p not in chosen)
        return ConstrainedEstimate(
            self._full_state(bits), dict(zip(task.features, row.tolist())), predictions, t,
            None if asked is None else tuple(asked), skipped,
        )

    def _full_state(self, bits: np.ndarray) -> dict[str, bool]:
        """Every output key's value: the features' `bits`, the statics, the derived atoms."""
        values = {**state_to_dict(self.task, bits), **self._static, **self._derived_values(bits)}
        return {out: values[k] for k, out in self._keys.items()}

    def _s3e_kwargs(self, method: str, predicates: Sequence[str] | None, calibrator: Any,
                    keep_raw: bool, inference_kwargs: Mapping[str, Any] | None, extra: dict[str, Any]) -> dict[str, Any]:
        kwargs = dict(extra)
        if predicates is not None:
            if isinstance(predicates, (str, bytes)) or not isinstance(predicates, Iterable):
                raise InputError(f"predicates must be a list of atoms, got {type(predicates).__name__}")
            predicates = list(predicates)
            own = getattr(self.estimator, "predicates", None)
            allowed = set(own) if own is not None else set(self._keys.values())
            for p in predicates:
                if p not in allowed:
                    raise InputError(f"unknown atom '{p}' in predicates=: not a predicate of {self.task.name}")
            kwargs["predicates"] = predicates
        if calibrator is not None:
            kwargs["calibrator"] = calibrator
        if keep_raw:
            kwargs["keep_raw"] = True
        if inference_kwargs is not None:
            kwargs["inference_kwargs"] = dict(inference_kwargs)
        if kwargs and not self._s3e:
            raise InputError(f"{method}({next(iter(kwargs))}=...) needs an s3e estimator with estimate(images, ...)")
        return kwargs

    def estimate(self, images: Any, *, predicates: Sequence[str] | None = None, calibrator: Any = None,
                 keep_raw: bool = False, inference_kwargs: Mapping[str, Any] | None = None,
                 confidence: float | None = None, **kwargs: Any) -> ConstrainedEstimate:
        """s3e's `estimate` (the keyword arguments pass through), then the constrained state.

        By default only `open_predicates()` are asked: the domain settles the rest
        (`known_predicates()`, reported in `skipped`), and the state is the one asking every
        predicate gives. Atoms left out by `predicates=` are the prior (p = 0.5); old-style
        estimators take no keyword arguments but `confidence`, and answer every atom.
        """
        kw = self._s3e_kwargs("estimate", predicates, calibrator, keep_raw, inference_kwargs, kwargs)
        if not self._s3e:
            return self._constrain(self.estimator.estimate_probabilities(images), None, confidence)
        self._check_problem()
        kw.setdefault("predicates", list(self.open_predicates()))
        predictions = self.estimator.estimate(images, **kw)
        return self._constrain(predictions.probabilities(), predictions, confidence, kw["predicates"])

    def estimate_averaged(self, scenes: Iterable[Any], *, predicates: Sequence[str] | None = None,
                          calibrator: Any = None, keep_raw: bool = False,
                          inference_kwargs: Mapping[str, Any] | None = None, confidence: float | None = None,
                          **kwargs: Any) -> ConstrainedEstimate:
        """s3e's `estimate_averaged` (masses averaged over scenes), then the constrained state.

        Asks `open_predicates()` by default, as `estimate` does. Old-style estimators: the mean
        of their probabilities (`None` or absent: 0.5).
        """
        scenes = list(scenes)
        if not scenes:
            raise InputError("estimate_averaged needs at least one scene")
        kw = self._s3e_kwargs("estimate_averaged", predicates, calibrator, keep_raw, inference_kwargs, kwargs)
        if self._s3e:
            self._check_problem()
            kw.setdefault("predicates", list(self.open_predicates()))
            if callable(getattr(self.estimator, "estimate_averaged", None)):
                predictions = self.estimator.estimate_averaged(scenes, **kw)
            else:
                sets = [self.estimator.estimate(s, **kw) for s in scenes]
                predictions = type(sets[0]).average(sets)
            return self._constrain(predictions.probabilities(), predictions, confidence, kw["predicates"])
        rows = [probs_from_dict(self.task, self.estimator.estimate_probabilities(s), missing="prior") for s in scenes]
        return self._constrain(dict(zip(self.task.features, np.mean(rows, axis=0).tolist())), None, confidence)

    def estimate_active(self, images: Any, *, target: float = 0.95, budget: int | None = None,
                        policy: str = "eig", observation: Any = None, batch: int = 1, samples: int = 128,
                        random_state: int | None = 0, confidence: float | None = None,
                        previous: Mapping[str, Any] | None = None, steps: int = 1, escape: float = 0.2,
                        calibrator: Any = None, inference_kwargs: Mapping[str, Any] | None = None) -> Any:
        """Ask the open predicates one at a time (`batch` per question), each chosen from the
        constrained posterior given the answers so far, until the answers left are unlikely to
        change the state: an `ActiveEstimate` (`fss_sat.querying` has the method).

        `target`: stop once the estimated probability that asking every open predicate would
        give the same state reaches it (1.0: ask until `budget` or all are asked); `budget`: at
        most this many predicates; `policy`: "eig" (expected information gain on the decoded
        state) or "uncertainty" (the constrained marginal closest to 1/2); `observation`: the
        VLM's `ObservationModel` (default: `ObservationModel()`; fit one to calibration data);
        `samples`: posterior draws per question; `random_state`: seeds those draws. `previous`:
        the last frame's state (e.g. its `.state`): the prior then puts `1 - escape` of its mass
        on that state and those within `steps` actions of it (`TransitionPrior`), which asks far
        less on a video. Needs an s3e estimator and a task the circuit compiles.
        """
        from fss_sat.adapters.active import estimate_active

        kw = self._s3e_kwargs("estimate_active", None, calibrator, False, inference_kwargs, {})
        return estimate_active(
            self, images, target=target, budget=budget, policy=policy, observation=observation, batch=batch,
            samples=samples, random_state=random_state, confidence=confidence, previous=previous, steps=steps,
            escape=escape, s3e_kwargs=kw,
        )

    def _check_problem(self) -> None:
        if self._pddl is not None and getattr(self.estimator, "problem_pddl", None) not in (None, self._pddl[1]):
            raise InputError("the estimator's problem changed: switch both with ce.set_problem(domain, problem)")

    def __call__(self, images: Any, confidence: float | None = None) -> dict[str, bool]:
        """The most likely valid state, `{atom: bool}` for every feature and static atom (s3e's call)."""
        return self.estimate(images, confidence=confidence).state

    def estimate_probabilities(self, images: Any) -> dict[str, float | None]:
        """The estimator's raw probabilities (s3e: `estimate(images).probabilities()`)."""
        if callable(getattr(self.estimator, "estimate_probabilities", None)):
            return self.estimator.estimate_probabilities(images)
        return dict(self.estimator.estimate(images).probabilities())

    # ---------------------------------------------------------------- interop
    def to_up_state(self, state: Mapping[str, bool]) -> Any:
        """A Unified Planning `UPState`: the estimator's `to_up_state`, else built from the task's PDDL.

        Static atoms missing from `state` get their `:init` value.
        """
        given = {_key(k) for k in state}
        state = {**state, **{self._keys[k]: v for k, v in self._static.items() if k not in given}}
        own = getattr(self.estimator, "to_up_state", None)
        if callable(own):
            return own(state)
        try:
            from unified_planning.io import PDDLReader
            from unified_planning.model import UPState
        except ImportError:
            raise InputError(f"to_up_state needs unified-planning: {PLANNING_HINT}") from None
        if self._up is None:
            domain, problem = self._pddl or (self.task.domain_path, self.task.problem_path)
            reader = PDDLReader()
            if _is_file(domain) and _is_file(problem):
                self._up = reader.parse_problem(domain, problem)
            else:
                self._up = reader.parse_problem_string(domain, problem)
        up = self._up
        fluents = {f.name.lower(): f for f in up.fluents}
        objects = {o.name.lower(): o for o in up.all_objects}
        em = up.environment.expression_manager
        values = {}
        for name, value in state.items():
            atom = parse_atom(name)
            if atom.predicate not in fluents or any(a not in objects for a in atom.args):
                raise InputError(f"unknown atom '{name}': not an atom of {self.task.name}")
            values[fluents[atom.predicate](*(objects[a] for a in atom.args))] = em.TRUE() if value else em.FALSE()
        return UPState(values, up)

    def set_problem(self, domain: str | Path, problem: str | Path, *, sampler: Sampler | None = None) -> None:
        """Switch to another problem: the estimator's `set_problem`, a new task and sampler.

        Without `sampler`, the current one is rebuilt for the new task with the same class and
        parameters and re-fitted with defaults (no data); samplers that need data must be
        passed in, fitted and bound to the new task.
        """
        task = load_task(domain, problem)
        if sampler is None:
            old = self.sampler
            params = old.get_params() if isinstance(old, Sampler) else {}
            if not isinstance(old, Sampler) or old.requires_data or any(_is_sampler(v) for v in params.values()):
                raise InputError(
                    f"{type(old).__name__} cannot be rebuilt for a new problem without its training data: "
                    "pass a fitted sampler for it via ce.set_problem(domain, problem, sampler=...)"
                )
            sampler = type(old)(task, **params)
            if hasattr(old, "fitted_"):
                sampler.fit()
        elif not _is_sampler(sampler):
            raise InputError(f"sampler must be an fss_sat sampler bound to a task, got {type(sampler).__name__}")
        elif sampler.task.features != task.features:
            raise InputError(f"sampler is bound to {sampler.task.name}, not to the new problem {task.name}")
        pddl = (_s3e_arg(domain, task.domain_path), _s3e_arg(problem, task.problem_path))
        if callable(getattr(self.estimator, "set_problem", None)):
            self.estimator.set_problem(*pddl)
        self._pddl = pddl
        self._install(sampler)

    def __repr__(self) -> str:
        return f"ConstrainedEstimator({type(self.estimator).__name__}, {type(self.sampler).__name__} on {self.task.name})"
