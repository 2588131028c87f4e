"""Domain-constraint debugging: explain one state, check a whole constraint set.

- `explain(task, state)`: is the state valid (reachable by BFS when the space is enumerable,
  otherwise by the constraints), which constraints it violates with their provenance, a
  minimum set of feature flips that repairs it (a minimum correction set: MaxSAT, the rc2 backend, with the
  current values as weight-1 soft units over the hard clauses of `encode`), and a smallest
  unsatisfiable subset (`fss_sat.solve.smallest_mus`) of the constraint clause groups plus the state's literals.
- `check(task)`: soundness (every reachable and every observed state satisfies the
  constraints), completeness (the exact number of feature-projected models, counted on the
  compiled decision diagram, against the reachable states, with one spurious model and a
  minimal literal core that no reachable state contains), dead and constant atoms, and
  clauses per rule.

Everything is deterministic: constraints in derivation order, atoms in canonical feature order.
"""

from fss_sat.debug.checking import check, literal_core
from fss_sat.debug.common import state_bits, violated_rows, violation, violations
from fss_sat.debug.explaining import explain, min_correction, minimal_core
from fss_sat.debug.reports import (
    ARROW,
    CheckReport,
    CoreItem,
    Explanation,
    RowViolation,
    SpuriousModel,
    StageProgress,
    Violation,
)

__all__ = [
    "ARROW",
    "CheckReport",
    "CoreItem",
    "Explanation",
    "RowViolation",
    "SpuriousModel",
    "StageProgress",
    "Violation",
    "check",
    "explain",
    "literal_core",
    "min_correction",
    "minimal_core",
    "state_bits",
    "violated_rows",
    "violation",
    "violations",
]
