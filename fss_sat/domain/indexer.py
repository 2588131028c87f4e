"""Ground simple schemas by arithmetic on feature indices, vectorised over their bindings.

Features are laid out per fluent predicate in declaration order, each predicate's block the
cross product of its parameter domains in object order (`load.load_task`). So the index of
`p(o1,...,ok)` is `offset(p) + sum_i pos_i(o_i) * stride_i(p)`, where `pos_i(o)` is the position
of `o` among the objects of parameter i's type; an object not of that type makes the atom not
type-consistent (never true). `FeatureIndexer` computes these indices for a whole column of
bindings at once with numpy, where the generic path (`instantiate.Grounder`) builds and hashes
one `Atom` per literal per binding, which dominated grounding time (a 20x20 grid: 50k ground
actions, 330k atoms).

Only *simple* schemas take this path: a unique name, no hidden parameters, no conditional
effects and no derived literals in the precondition. Their ground actions are exactly what the
generic path builds (a test compares both on every task under tests/data).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from fss_sat.domain.model import ActionSchema, GroundAction, LiftedAtom, LiftedLiteral, PredicateSchema
from fss_sat.errors import GroundingError
from fss_sat.features import Atom


class FeatureIndexer:
    """Feature indices of lifted atoms under many bindings (see the module docstring)."""

    def __init__(
        self,
        predicates: Sequence[PredicateSchema],
        objects: Sequence[str],
        objects_of: Callable[[tuple[str, ...]], Sequence[str]],
    ) -> None:
        self.objects = tuple(objects)
        self.obj_id = {o: i for i, o in enumerate(self.objects)}
        self._layout: dict[str, tuple[int, list[int], list[np.ndarray]]] = {}
        offset = 0
        for p in predicates:
            if not p.fluent:
                continue
            domains = [objects_of(t) for _, t in p.params]
            sizes = [len(d) for d in domains]
            strides = [int(np.prod(sizes[i + 1 :], dtype=np.int64)) for i in range(len(sizes))]
            tables = []
            for d in domains:
                tab = np.full(len(self.objects), -1, dtype=np.int64)
                tab[[self.obj_id[o] for o in d]] = np.arange(len(d), dtype=np.int64)
                tables.append(tab)
            self._layout[p.name] = (offset, strides, tables)
            offset += int(np.prod(sizes, dtype=np.int64))
        self.n_features = offset

    def indices(self, atom: LiftedAtom, var_pos: Mapping[str, int], ids: np.ndarray) -> np.ndarray:
        """Feature index of `atom` under each row of `ids` (bindings as object ids, one column
        per parameter); -1 where the ground atom is not type-consistent."""
        offset, strides, tables = self._layout[atom.predicate]
        out = np.full(len(ids), offset, dtype=np.int64)
        bad = np.zeros(len(ids), dtype=bool)
        for arg, stride, tab in zip(atom.args, strides, tables):
            if arg in var_pos:
                pos = tab[ids[:, var_pos[arg]]]
            else:
                pos = np.full(len(ids), tab[self.obj_id[arg]], dtype=np.int64)
            bad |= pos < 0
            out += pos * stride
        out[bad] = -1
        return out


def is_simple(s: ActionSchema, same_name: int, derived: frozenset[str]) -> bool:
    """Whether `s` can be ground by `ground_simple` (`same_name`: schemas sharing its name)."""
    return (
        same_name == 1
        and not s.n_hidden
        and not s.cond_effects
        and not any(lit.atom.predicate in derived for lit in s.precondition)
    )


def ground_simple(
    s: ActionSchema,
    bindings: Sequence[Sequence[str]],
    fluent_pre: Sequence[LiftedLiteral],
    indexer: FeatureIndexer,
    where: str,
) -> list[GroundAction]:
    """The ground actions of simple schema `s` over `bindings` (which pass its static checks),
    in binding order: a binding whose precondition cannot hold (a positive literal not
    type-consistent, an atom both required and forbidden) gives none."""
    if not bindings:
        return []
    var_pos = {v: i for i, (v, _) in enumerate(s.params)}
    obj_id = indexer.obj_id
    if s.params:
        ids = np.array([[obj_id[o] for o in b] for b in bindings], dtype=np.int64)
    else:
        ids = np.zeros((len(bindings), 0), dtype=np.int64)

    def matrix(atoms: Sequence[LiftedAtom]) -> np.ndarray:
        cols = [indexer.indices(a, var_pos, ids) for a in atoms]
        return np.stack(cols, axis=1) if cols else np.zeros((len(ids), 0), dtype=np.int64)

    pos = matrix([lit.atom for lit in fluent_pre if lit.positive])
    neg = matrix([lit.atom for lit in fluent_pre if not lit.positive])
    add = matrix(s.add)
    dele = matrix(s.delete)
    keep = ~np.any(pos < 0, axis=1)
    if pos.shape[1] and neg.shape[1]:  # an atom both required and forbidden: never applicable
        keep &= ~np.any(pos[:, :, None] == neg[:, None, :], axis=(1, 2))
    rows = np.flatnonzero(keep)
    pos, neg, add, dele = pos[rows], neg[rows], add[rows], dele[rows]
    bad = np.flatnonzero(np.any(add < 0, axis=1))
    if bad.size:
        k = int(bad[0])
        atom = next(a for a, x in zip(s.add, add[k].tolist()) if x < 0)
        b = bindings[int(rows[k])]
        g = Atom(atom.predicate, tuple(b[var_pos[x]] if x in var_pos else x for x in atom.args))
        raise GroundingError(f"{where}: action '{s.name}' adds {g}, which is not type-consistent")
    if add.shape[1] and dele.shape[1]:  # add wins over delete
        dele = np.where(np.any(dele[:, :, None] == add[:, None, :], axis=2), -1, dele)
    name = s.name
    return [
        GroundAction(name, tuple(bindings[r]), p, n, a, d)
        for r, p, n, a, d in zip(rows.tolist(), _sorted_sets(pos), _sorted_sets(neg), _sorted_sets(add), _sorted_sets(dele))
    ]


def _sorted_sets(m: np.ndarray) -> list[tuple[int, ...]]:
    """Each row of `m` as a sorted tuple without duplicates and without the -1 entries."""
    if not m.shape[1]:
        return [()] * m.shape[0]
    m = np.sort(m, axis=1)
    irregular = np.any(m < 0, axis=1)
    if m.shape[1] > 1:
        irregular |= np.any(m[:, 1:] == m[:, :-1], axis=1)
    out = [tuple(r) for r in m.tolist()]
    for k in np.flatnonzero(irregular).tolist():
        out[k] = tuple(sorted({x for x in out[k] if x >= 0}))
    return out
