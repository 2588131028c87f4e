"""fss_sat: the most likely *valid* symbolic planning state from per-atom probabilities.

Load a PDDL task, derive its constraints, and turn an estimator's per-feature probabilities
into the maximum-likelihood state that obeys the domain, exactly.
"""

from fss_sat.domain import GroundAction, Task, load_task
from fss_sat.errors import FssSatError, GroundingError, InputError, PddlError, SolverError, StateSpaceError
from fss_sat.features import Atom, parse_atom
from fss_sat.statespace import StateSpace, StateSpaceConfig

__version__ = "0.1.0"

__all__ = [
    "Atom",
    "FssSatError",
    "GroundAction",
    "GroundingError",
    "InputError",
    "PddlError",
    "SolverError",
    "StateSpace",
    "StateSpaceConfig",
    "StateSpaceError",
    "Task",
    "load_task",
    "parse_atom",
]
