"""Particle storage: structure-of-arrays with spare capacity, owned particles first, ghosts after.

State fields (migrate with a particle): ``id`` (global, int64), ``kind`` (0 granular,
1 boundary), ``m`` (mass per unit thickness, kg/m), ``x``, ``v``, ``vp`` (Verlet's older
velocity level), ``s`` (deviator xx, yy, xy), ``xref`` (position at the last list build),
``rho`` and ``rhop`` (density and its older Verlet level; state only with the continuity
equation, recomputed each step with summation density), ``ed`` (plastic volumetric strain of
the Drucker-Prager model's dilatancy, 0 without it).
Work fields (recomputed every step): ``p``, ``minv``, ``acc``, ``drho``, ``vol`` (m/rho),
``nnb``.
Indices ``[0, n_owned)`` are owned by this rank, ``[n_owned, n)`` are ghost copies.
"""
from __future__ import annotations

import numpy as np

#: Float state columns packed for migration, in this order:
#: x(2) v(2) vp(2) s(3) xref(2) m(1) rho(1) rhop(1) ed(1).
STATE_WIDTH = 15
#: Float columns a ghost needs each step: x(2) v(2) s(3) rho(1) ed(1).
GHOST_WIDTH = 9


class Particles:
    """Particles held by one rank.

    Parameters
    ----------
    capacity : int
        Initial number of slots; grows by 1.5x when exceeded.
    """

    _float2 = ("x", "v", "vp", "xref", "acc")

    def __init__(self, capacity: int = 16):
        self.n_owned = 0
        self.n = 0
        self._alloc(max(int(capacity), 16))

    def _alloc(self, cap: int) -> None:
        old = self.__dict__.copy()
        self.capacity = cap
        self.id = np.zeros(cap, np.int64)
        self.kind = np.zeros(cap, np.int8)
        self.m = np.zeros(cap)
        for name in self._float2:
            setattr(self, name, np.zeros((cap, 2)))
        self.s = np.zeros((cap, 3))
        self.minv = np.zeros((cap, 3))
        self.minv[:, 0:2] = 1.0  # identity until the correction pass (if any) fills it
        self.rho = np.zeros(cap)
        self.rhop = np.zeros(cap)
        self.ed = np.zeros(cap)
        self.drho = np.zeros(cap)
        self.vol = np.zeros(cap)
        self.p = np.zeros(cap)
        self.nnb = np.zeros(cap, np.int64)
        if "id" in old:
            k = old["n"]
            for name in ("id", "kind", "m", "s", "minv", "rho", "rhop", "ed", "drho", "p",
                         "nnb") + self._float2:
                getattr(self, name)[:k] = old[name][:k]

    def reserve(self, n: int) -> None:
        """Make room for at least ``n`` particles, keeping the first ``self.n``."""
        if n > self.capacity:
            self._alloc(int(n * 1.5) + 16)

    def set_owned(self, ids, kind, state) -> None:
        """Replace all particles by owned ones from ``ids``, ``kind`` and packed ``state``."""
        k = len(ids)
        self.reserve(k)
        self.n_owned = self.n = k
        self.id[:k] = ids
        self.kind[:k] = kind
        unpack_state(state, self, 0)

    def pack_state(self, idx: np.ndarray) -> np.ndarray:
        """Return the float state of particles ``idx`` as an (len(idx), STATE_WIDTH) array."""
        out = np.empty((len(idx), STATE_WIDTH))
        out[:, 0:2] = self.x[idx]
        out[:, 2:4] = self.v[idx]
        out[:, 4:6] = self.vp[idx]
        out[:, 6:9] = self.s[idx]
        out[:, 9:11] = self.xref[idx]
        out[:, 11] = self.m[idx]
        out[:, 12] = self.rho[idx]
        out[:, 13] = self.rhop[idx]
        out[:, 14] = self.ed[idx]
        return out

    def owned(self, name: str) -> np.ndarray:
        """View of field ``name`` over the owned particles."""
        return getattr(self, name)[: self.n_owned]


def unpack_state(state: np.ndarray, parts: Particles, start: int) -> None:
    """Write packed ``state`` rows into ``parts`` from slot ``start`` on."""
    k = state.shape[0]
    sl = slice(start, start + k)
    parts.x[sl] = state[:, 0:2]
    parts.v[sl] = state[:, 2:4]
    parts.vp[sl] = state[:, 4:6]
    parts.s[sl] = state[:, 6:9]
    parts.xref[sl] = state[:, 9:11]
    parts.m[sl] = state[:, 11]
    parts.rho[sl] = state[:, 12]
    parts.rhop[sl] = state[:, 13]
    parts.ed[sl] = state[:, 14]
