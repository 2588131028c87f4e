"""The reached-atom store of the relaxed grounder (`fss_sat.domain.ground`).

Objects are numbered in problem order and every predicate (and every schema's action atom) is a
relation: its rows in insertion order, their set, and hash indexes on argument positions and
typed views (the rows whose values fit some type masks), both built on first use and kept up to
date as rows are added. `_World` holds the objects, the type domains and their masks, and the
relations; the rules (`ground_rules`) are compiled against it and the semi-naive fixpoint
(`ground`) extends it. Kept apart from both because it knows nothing of schemas or rounds: it is
the data the joins read.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from operator import itemgetter

from fss_sat.domain.model import is_subtype
from fss_sat.features import Atom

Binding = list[int]  # slot -> object index; constants that name no object get negative ids
Row = tuple[int, ...]
Mask = bytes | None  # allowed object indices (1 = allowed); None allows every object


class _Relation:
    """Rows in insertion order, their set, and hash indexes and typed views built on first use.

    An index on positions (p,) maps a value to rows, on (p, q, ...) a tuple of values to rows.
    A view keeps the rows whose values at some positions are allowed by masks.
    """

    __slots__ = ("rows", "members", "_indexes", "_views")

    def __init__(self, rows: list[Row] | None = None) -> None:
        self.rows: list[Row] = rows if rows is not None else []
        self.members: set[Row] = set(self.rows)
        self._indexes: dict[tuple[int, ...], dict] = {}
        self._views: dict[tuple[tuple[int, bytes], ...], _Relation] = {}

    def index(self, positions: tuple[int, ...]) -> dict:
        idx = self._indexes.get(positions)
        if idx is None:
            idx = self._indexes[positions] = {}
            _index_into(idx, itemgetter(*positions), self.rows)
        return idx

    def view(self, checks: tuple[tuple[int, bytes], ...]) -> _Relation:
        """The rows `r` with `mask[r[p]]` for every (p, mask) in `checks`."""
        if not checks:
            return self
        v = self._views.get(checks)
        if v is None:
            v = self._views[checks] = _Relation(_typed(self.rows, checks))
        return v

    def extend(self, rows: list[Row]) -> None:
        self.rows.extend(rows)
        self.members.update(rows)
        for positions, idx in self._indexes.items():
            _index_into(idx, itemgetter(*positions), rows)
        for checks, v in self._views.items():
            v.extend(_typed(rows, checks))


def _typed(rows: Iterable[Row], checks: tuple[tuple[int, bytes], ...]) -> list[Row]:
    return [r for r in rows if all(m[r[p]] for p, m in checks)]


def _index_into(idx: dict, key: Callable[[Row], object], rows: Iterable[Row]) -> None:
    for r in rows:
        k = key(r)
        bucket = idx.get(k)
        if bucket is None:
            idx[k] = [r]
        else:
            bucket.append(r)



class _World:
    """Objects, type domains and relations (the semi-naive fixpoint is `ground._fixpoint`)."""

    def __init__(self, objects, object_types, types, pred_map, with_derived: bool) -> None:
        self.with_derived = with_derived
        self.names: list[str] = list(objects)
        self.obj: dict[str, int] = {o: i for i, o in enumerate(self.names)}
        self.object_types = object_types
        self.types = types
        self.pred_map = pred_map
        self.rels: list[_Relation] = []
        self.rel_masks: list[tuple[Mask, ...]] = []  # per relation: the types its rows fit
        self._unknown: dict[str, int] = {}
        self._domains: dict[tuple[str, ...], tuple[tuple[int, ...], Mask]] = {}
        # derived atoms are not type-checked by the loader: their relation guarantees no types
        self.rel_of = {
            p: self.new_relation(tuple(None if pred.derived else self.domain(t)[1] for _, t in pred.params))
            for p, pred in pred_map.items()
        }

    def new_relation(self, masks: tuple[Mask, ...]) -> int:
        self.rels.append(_Relation())
        self.rel_masks.append(masks)
        return len(self.rels) - 1

    def domain(self, union: tuple[str, ...]) -> tuple[tuple[int, ...], Mask]:
        """The objects of any type in `union`, in object order, and their mask."""
        got = self._domains.get(union)
        if got is None:
            types, of = self.types, self.object_types
            dom = tuple(i for i, o in enumerate(self.names) if any(is_subtype(types, of[o], t) for t in union))
            mask: Mask = None
            if len(dom) < len(self.names):
                m = bytearray(len(self.names))
                for i in dom:
                    m[i] = 1
                mask = bytes(m)
            got = self._domains[union] = (dom, mask)
        return got

    def const(self, name: str) -> int:
        """The object index of a constant; for a name that is no object, a negative id."""
        if name in self.obj:
            return self.obj[name]
        return self._unknown.setdefault(name, -1 - len(self._unknown))

    def seed(self, atom: Atom, *, fluent: bool) -> None:
        """Add an initial atom (skipped unless it is a type-consistent atom of its kind)."""
        p = self.pred_map.get(atom.predicate)
        if p is None or p.derived or p.fluent != fluent or len(atom.args) != p.arity:
            return
        if any(a not in self.obj for a in atom.args):
            return
        row = tuple(self.obj[a] for a in atom.args)
        rel = self.rel_of[atom.predicate]
        if row not in self.rels[rel].members and all(m is None or m[o] for o, m in zip(row, self.rel_masks[rel])):
            self.rels[rel].extend([row])
