"""One error hierarchy for everything fss_sat raises on bad input or failed solves."""

from __future__ import annotations


class FssSatError(Exception):
    """Base class of every error fss_sat raises deliberately."""


class PddlError(FssSatError):
    """The PDDL text is malformed or uses a feature fss_sat does not support."""


class GroundingError(FssSatError):
    """The problem does not fit its domain: undeclared names, type or arity mismatches."""


class InputError(FssSatError, ValueError):
    """Bad user data: probabilities, state files, atom names, shapes, options.

    Also a `ValueError`, as scikit-learn expects of an estimator's bad parameter or input
    (its checks and `GridSearchCV(error_score=...)` catch `ValueError`)."""


class StateSpaceError(FssSatError):
    """Enumerating the reachable states exceeded a configured limit."""


class SolverError(FssSatError):
    """A solver or compiler failed or ran past its budget."""


class PddlWarning(UserWarning):
    """PDDL that loads but loses something on the way, such as a negative `:init` literal."""
