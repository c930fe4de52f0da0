"""Neighbour search: cell lists feeding Verlet lists with a skin, rows sorted by particle id.

A list holds, for every particle (owned and ghost), the other particles within
``rc = h + skin``.  It stays valid while no particle has moved more than ``skin/2`` since it
was built.  Each row is sorted by global particle id, so every SPH sum runs in the same order
whatever the decomposition: that is what makes 1-, 2- and 4-rank runs bitwise identical.
"""
from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np


class Lists(NamedTuple):
    """The lists as one record for the numba passes: the CSR ``offsets`` and neighbours
    ``nbr``, each entry's W_f(r) ``w`` and W'(r)/r ``fw``, and the rows' ``order`` with each
    row's first entry ``start`` (the pair-once sweep of :func:`psph.operators.momentum`:
    ascending id, from the first higher id; a sweep of whole rows: any rows, ``offsets``)."""

    offsets: np.ndarray
    nbr: np.ndarray
    w: np.ndarray
    fw: np.ndarray
    order: np.ndarray
    start: np.ndarray


NO_ENTRIES = np.zeros(0)
NO_ROWS = np.zeros(0, np.int64)
NO_KINDS = np.zeros(0, np.int8)


def lists(offsets, nbr, fw, w=None, order=None, start=None) -> Lists:
    """A :class:`Lists` record; an entry array or row order not given is of no rows, a start
    not given is ``offsets`` (whole rows)."""
    return Lists(offsets, nbr, NO_ENTRIES if w is None else w, fw,
                 NO_ROWS if order is None else order, offsets if start is None else start)


@nb.njit(cache=True)
def _cell_sort(x, n, xmin, ymin, inv_cell, ncx, ncy, cell_of, cell_start, order):
    for c in range(ncx * ncy + 1):
        cell_start[c] = 0
    for i in range(n):
        cx = int((x[i, 0] - xmin) * inv_cell)
        cy = int((x[i, 1] - ymin) * inv_cell)
        cx = min(max(cx, 0), ncx - 1)
        cy = min(max(cy, 0), ncy - 1)
        c = cy * ncx + cx
        cell_of[i] = c
        cell_start[c + 1] += 1
    for c in range(ncx * ncy):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    for i in range(n):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1


@nb.njit(cache=True)
def _count_or_fill(x, ids, kind, n, rc2, grid, cell_of, cell_start, order, offsets, nbr,
                   fill):
    """Count (``fill`` False) or fill each row's entries within rc of particle i, the cells
    ``grid`` = (ncx, ncy); with ``kind`` of length n, a boundary row (kind != 0) holds its
    granular neighbours only."""
    ncx, ncy = grid
    total = 0
    grains_only = len(kind) > 0
    for i in range(n):
        bound = grains_only and kind[i] != 0
        start = offsets[i]
        c = cell_of[i]
        cx = c % ncx
        cy = c // ncx
        cnt = 0
        for oy in range(-1, 2):
            yy = cy + oy
            if yy < 0 or yy >= ncy:
                continue
            for ox in range(-1, 2):
                xx = cx + ox
                if xx < 0 or xx >= ncx:
                    continue
                cc = yy * ncx + xx
                for k in range(cell_start[cc], cell_start[cc + 1]):
                    j = order[k]
                    if j == i or (bound and kind[j] != 0):
                        continue
                    dx = x[i, 0] - x[j, 0]
                    dy = x[i, 1] - x[j, 1]
                    if dx * dx + dy * dy < rc2:
                        if fill:
                            # insertion into the row, kept sorted by global id
                            p = start + cnt
                            while p > start and ids[nbr[p - 1]] > ids[j]:
                                nbr[p] = nbr[p - 1]
                                p -= 1
                            nbr[p] = j
                        cnt += 1
        if not fill:
            offsets[i + 1] = cnt
        total += cnt
    if not fill:
        offsets[0] = 0
        for i in range(n):
            offsets[i + 1] += offsets[i]
    return total


@nb.njit(cache=True)
def _first_up(ids, n, offsets, nbr, first_up):
    """first_up[i]: the first entry of row i whose neighbour has a higher global id than i."""
    for i in range(n):
        k = offsets[i]
        while k < offsets[i + 1] and ids[nbr[k]] < ids[i]:
            k += 1
        first_up[i] = k


@nb.njit(cache=True)
def _split_rows(n, n_owned, offsets, nbr, rows, inner):
    """Fill ``rows`` with the rows' indices: first the owned rows whose every entry is owned
    (the interior of a strip, which needs no ghost), then the others (owned rows next to a
    seam, and the ghosts' rows), each group in memory order; return the count of the first
    group.  ``inner`` is scratch of length >= n."""
    n_inner = 0
    for i in range(n):
        ok = i < n_owned
        if ok:
            for e in range(offsets[i], offsets[i + 1]):
                if nbr[e] >= n_owned:
                    ok = False
                    break
        inner[i] = ok
        n_inner += ok
    a, b = 0, n_inner
    for i in range(n):
        if inner[i]:
            rows[a] = i
            a += 1
        else:
            rows[b] = i
            b += 1
    return n_inner


class NeighbourList:
    """Verlet neighbour lists in CSR form, reusing their buffers between rebuilds.

    Parameters
    ----------
    rc : float
        List radius h + skin, m.
    """

    def __init__(self, rc: float):
        self.rc = float(rc)
        self.offsets = np.zeros(1, np.int64)
        self.nbr = np.zeros(0, np.int64)
        #: per-entry kernel values W_f(r) and W'(r)/r, filled each step by the SPH passes
        self.w = np.zeros(0)
        self.fw = np.zeros(0)
        self._cell_of = np.zeros(0, np.int64)
        self._order = np.zeros(0, np.int64)
        self._cell_start = np.zeros(1, np.int64)
        #: the particles in ascending global id, and each row's first entry of a higher id:
        #: the pair-once sweep of :func:`psph.operators.momentum`
        self.by_id = np.zeros(0, np.int64)
        self.first_up = np.zeros(0, np.int64)
        #: the rows in the order the row-wise passes may take them: the ``n_inner`` owned
        #: rows that read no ghost first (a strip's interior, computed while the ghosts'
        #: refresh is in flight), then the rest
        self.rows = np.zeros(0, np.int64)
        self.n_inner = 0
        self._inner = np.zeros(0, np.bool_)
        self._record = None

    def record(self) -> Lists:
        """The lists as one :class:`Lists` record for the step's passes (made anew at each
        build)."""
        if self._record is None:
            self._record = Lists(self.offsets, self.nbr, self.w, self.fw, self.by_id,
                                 self.first_up)
        return self._record

    def build(self, x: np.ndarray, ids: np.ndarray, n_owned: int | None = None,
              kind: np.ndarray = NO_KINDS) -> None:
        """Rebuild the lists for positions ``x`` (n, 2) with global ids ``ids`` (n,).

        Rows are sorted by ``ids``; a particle is never its own neighbour.  The first
        ``n_owned`` particles (all if None) are the owned ones, the rest ghosts: ``rows``
        and ``n_inner`` split the rows by whether they read a ghost.  With the particles'
        ``kind`` (n,), a boundary particle's row lists the granular particles alone (where
        no pass sums over a boundary row's boundary entries:
        :func:`psph.schemes.boundary_rows_grains_only`).
        """
        n = x.shape[0]
        n_owned = n if n_owned is None else int(n_owned)
        self._record = None
        if self._cell_of.shape[0] < n:
            cap = int(n * 1.25) + 16
            self._cell_of = np.empty(cap, np.int64)
            self._order = np.empty(cap, np.int64)
            self.first_up = np.empty(cap, np.int64)
            self.rows = np.empty(cap, np.int64)
            self._inner = np.empty(cap, np.bool_)
        self.by_id = np.argsort(ids, kind="stable")
        if self.offsets.shape[0] < n + 1:
            self.offsets = np.zeros(int(n * 1.25) + 17, np.int64)
        if n == 0:
            self.offsets[0] = 0
            self.n_inner = 0
            return
        xmin, ymin = x[:, 0].min(), x[:, 1].min()
        ncx = int((x[:, 0].max() - xmin) / self.rc) + 1
        ncy = int((x[:, 1].max() - ymin) / self.rc) + 1
        if self._cell_start.shape[0] < ncx * ncy + 1:
            self._cell_start = np.zeros(int(ncx * ncy * 1.25) + 2, np.int64)
        inv = 1.0 / self.rc
        _cell_sort(x, n, xmin, ymin, inv, ncx, ncy, self._cell_of, self._cell_start, self._order)
        rc2 = self.rc * self.rc
        total = _count_or_fill(x, ids, kind, n, rc2, (ncx, ncy), self._cell_of, self._cell_start,
                               self._order, self.offsets, self.nbr, False)
        if self.nbr.shape[0] < total:
            cap = int(total * 1.25) + 16
            self.nbr = np.empty(cap, np.int64)
            self.w = np.empty(cap)
            self.fw = np.empty(cap)
        _count_or_fill(x, ids, kind, n, rc2, (ncx, ncy), self._cell_of, self._cell_start,
                       self._order, self.offsets, self.nbr, True)
        _first_up(ids, n, self.offsets, self.nbr, self.first_up)
        self.n_inner = _split_rows(n, min(n_owned, n), self.offsets, self.nbr, self.rows,
                                   self._inner)

    def row(self, i: int) -> np.ndarray:
        """Neighbours of particle ``i`` (local indices), sorted by global id."""
        return self.nbr[self.offsets[i]:self.offsets[i + 1]]
