"""PDDL domain and problem generators for the benchmark domains shipped in ``domains/``.

Every function is pure and deterministic: it returns PDDL text as a ``str``.
Only STRIPS with ``:typing``, ``:negative-preconditions`` and ``:equality`` is used.
``write_all`` writes every shipped file under a given root directory, and
``python -m fss_sat.problems --out DIR`` does so from the shell (only under DIR).

One module per domain (``blocksworld``, ``tables``, ``realrobot``, ``gripper``,
``hanoi``, ``containers``), shared formatting in ``common``, the shipped file set
in ``shipped`` and the command in ``command``; every name is re-exported here.
"""

from __future__ import annotations

from fss_sat.problems.blocksworld import blocksworld_domain, blocksworld_problem
from fss_sat.problems.command import main
from fss_sat.problems.containers import containers_domain, containers_problem
from fss_sat.problems.gripper import gripper_domain, gripper_problem
from fss_sat.problems.hanoi import hanoi_domain, hanoi_problem
from fss_sat.problems.realrobot import (
    REALROBOT_COLORS,
    REALROBOT_ITEMS,
    realrobot_domain,
    realrobot_problem,
)
from fss_sat.problems.shipped import generated_task, shipped_files, write_all
from fss_sat.problems.tables import TABLES_ITEMS, TABLES_TABLES, tables_domain, tables_problem

__all__ = [
    "blocksworld_domain",
    "blocksworld_problem",
    "tables_domain",
    "tables_problem",
    "realrobot_domain",
    "realrobot_problem",
    "gripper_domain",
    "gripper_problem",
    "hanoi_domain",
    "hanoi_problem",
    "containers_domain",
    "containers_problem",
    "TABLES_ITEMS",
    "TABLES_TABLES",
    "REALROBOT_ITEMS",
    "REALROBOT_COLORS",
    "shipped_files",
    "write_all",
]
