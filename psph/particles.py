"""Particle storage: structure-of-arrays with spare capacity, owned particles first, ghosts after.

Which fields a run holds, and how they are packed for migration and for the ghosts, comes
from the field registry :mod:`psph.fields`: the core fields plus those the chosen physics
components need.  A field not held is ``None`` here.  Indices ``[0, n_owned)`` are owned by
this rank, ``[n_owned, n)`` are ghost copies.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .fields import FIELDS, layout, ordered


class Arrays(NamedTuple):
    """The particle arrays of one rank as one record, the argument through which the numba
    passes read and write them (a field the run does not hold is an array of no rows)."""

    kind: np.ndarray
    x: np.ndarray
    v: np.ndarray
    vp: np.ndarray
    xref: np.ndarray
    m: np.ndarray
    rho: np.ndarray
    rhop: np.ndarray
    drho: np.ndarray
    drhod: np.ndarray
    dsd: np.ndarray
    p: np.ndarray
    s: np.ndarray
    vol: np.ndarray
    minv: np.ndarray
    grad: np.ndarray
    acc: np.ndarray
    nnb: np.ndarray
    ed: np.ndarray


def _empty(name: str) -> np.ndarray:
    f = FIELDS[name]
    return np.zeros((0,) if f.ncomp == 0 else (0, f.ncomp), f.dtype)


def arrays(**given) -> Arrays:
    """An :class:`Arrays` record of the arrays ``given`` by name, the others of no rows (for
    the tests and the diagnostics, which call the passes on arrays of their own)."""
    return Arrays(**{name: given[name] if given.get(name) is not None else _empty(name)
                     for name in Arrays._fields})


class Particles:
    """Particles held by one rank.

    Parameters
    ----------
    fields : iterable of str
        Fields to hold beyond :data:`psph.fields.CORE`.
    capacity : int
        Initial number of slots; grows by 1.5x when exceeded.
    """

    def __init__(self, fields=(), capacity: int = 16):
        self.fields = ordered(fields)
        for name in FIELDS:
            setattr(self, name, None)
        #: packed float columns of the migrating state, of the per-step and build-time ghosts
        self.state_layout = layout(self.fields, lambda f: f.migrate)
        self.ghost_layout = layout(self.fields, lambda f: f.halo == "step")
        self.build_layout = layout(self.fields, lambda f: f.halo == "build")
        self.state_width = sum(w for _, _, w in self.state_layout)
        self.ghost_width = sum(w for _, _, w in self.ghost_layout)
        self.build_width = sum(w for _, _, w in self.build_layout)
        self.n_owned = 0
        self.n = 0
        self.capacity = 0
        self._record = None
        self._alloc(max(int(capacity), 16))

    def record(self) -> Arrays:
        """The arrays held as one :class:`Arrays` record (made anew only when they grow)."""
        if self._record is None:
            self._record = arrays(**{name: getattr(self, name) for name in Arrays._fields})
        return self._record

    def _alloc(self, cap: int) -> None:
        keep = self.n
        for name in self.fields:
            f = FIELDS[name]
            shape = (cap,) if f.ncomp == 0 else (cap, f.ncomp)
            arr = np.empty(shape, f.dtype)
            arr[...] = np.asarray(f.fill, f.dtype) if f.ncomp else f.fill[0]
            old = getattr(self, name)
            if old is not None and keep:
                arr[:keep] = old[:keep]
            setattr(self, name, arr)
        self.capacity = cap
        self._record = None

    def reserve(self, n: int) -> None:
        """Make room for at least ``n`` particles, keeping the first ``self.n``."""
        if n > self.capacity:
            self._alloc(int(n * 1.5) + 16)

    def has(self, name: str) -> bool:
        """Whether this run holds field ``name``."""
        return name in self.fields

    def _reset_owned(self, ids, kind) -> int:
        """Hold ``len(ids)`` owned particles (no ghosts) with these ids and kinds."""
        k = len(ids)
        self.n = 0
        self.reserve(k)
        self.n_owned = self.n = k
        self.id[:k] = ids
        self.kind[:k] = kind
        return k

    def set_owned(self, ids, kind, values: dict) -> None:
        """Replace all particles by owned ones with ``ids``, ``kind`` and initial ``values``.

        ``values`` maps field names to arrays of len(ids) rows; a held field it lacks copies
        its ``init_from`` field, or keeps the registry's fill value.  Fields not held are
        ignored.
        """
        k = self._reset_owned(ids, kind)
        for name in self.fields:
            f = FIELDS[name]
            src = values.get(name)
            if src is None and f.init_from is not None:
                src = values.get(f.init_from)
            arr = getattr(self, name)
            if src is not None:
                arr[:k] = src
            elif name not in ("id", "kind"):
                arr[:k] = np.asarray(f.fill, f.dtype) if f.ncomp else f.fill[0]

    def pack_state(self, idx: np.ndarray) -> np.ndarray:
        """The migrating float state of particles ``idx``, as (len(idx), state_width)."""
        out = np.empty((len(idx), self.state_width))
        for name, c, w in self.state_layout:
            a = getattr(self, name)
            if w == 1 and a.ndim == 1:
                out[:, c] = a[idx]
            else:
                out[:, c:c + w] = a[idx]
        return out

    def unpack_state(self, state: np.ndarray, start: int) -> None:
        """Write packed ``state`` rows (as :meth:`pack_state`) into slots from ``start`` on."""
        sl = slice(start, start + state.shape[0])
        for name, c, w in self.state_layout:
            a = getattr(self, name)
            if a.ndim == 1:
                a[sl] = state[:, c]
            else:
                a[sl] = state[:, c:c + w]

    def set_owned_packed(self, ids, kind, state: np.ndarray) -> None:
        """Replace all particles by owned ones from ``ids``, ``kind`` and packed ``state``
        (work fields are left as they are: every step recomputes them)."""
        self._reset_owned(ids, kind)
        self.unpack_state(state, 0)

    def drop_owned(self, keep: np.ndarray) -> int:
        """Keep only the owned particles where ``keep`` (a mask over them) holds, in order;
        ghosts are dropped.  Returns the number removed."""
        k = int(np.count_nonzero(keep))
        removed = self.n_owned - k
        if removed:
            for name in self.fields:
                a = getattr(self, name)
                a[:k] = a[: self.n_owned][keep]
        self.n_owned = self.n = k
        return removed

    def owned(self, name: str) -> np.ndarray:
        """View of field ``name`` over the owned particles."""
        return getattr(self, name)[: self.n_owned]
