"""Constraint-guided querying: ask a VLM only what the domain leaves open.

- `observation`: `ObservationModel`, the likelihood of a VLM's answer given the atom's truth;
- `prior`: `TransitionPrior`, the previous frame's state and its successors as the prior;
- `active`: `active_query`, the question loop over a compiled circuit, and its `ActiveRun`.

`ConstrainedEstimator.estimate_active` is the user-facing form (fss_sat.adapters).
"""

from fss_sat.querying.active import POLICIES, ActiveRun, active_query
from fss_sat.querying.observation import ObservationModel
from fss_sat.querying.prior import TransitionPrior

__all__ = ["POLICIES", "ActiveRun", "ObservationModel", "TransitionPrior", "active_query"]
