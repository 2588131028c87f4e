"""`fss-sat domains`: placeholder, being written (issue 12)."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("domains", help="(being written)")
    p.set_defaults(func=lambda args: 0)
