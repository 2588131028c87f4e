"""Constraint sources. Each module returns `Constraint` value objects with provenance."""

from fss_sat.constraints.base import Constraint, ConstraintConfig

__all__ = ["Constraint", "ConstraintConfig"]
