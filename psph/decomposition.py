"""Vertical-strip domain decomposition, halo exchange, migration and load balancing.

This is the only module that imports mpi4py (lazily, on first use).  Everything else takes a
:class:`Distributor` (or nothing); a one-rank run is simply the case ``size == 1``, in which
no message is ever sent.

Strips: rank r owns particles with ``edges[r-1] <= x < edges[r]`` (``edges`` holds the
``size - 1`` interior edges; the outer strips reach to -inf and +inf).  Each interior strip is
at least as wide as the halo, so a rank's ghosts come from its two neighbours only.

A periodic x (``scene.periodic_x``, :meth:`Distributor.set_period`): positions are wrapped
into [0, period) at each list rebuild, the strips are equal and fixed, the last strip's right
neighbour is the first strip, and ghosts that cross the seam are shifted by the period.  On
one rank the rank is its own neighbour on both sides: the same messages, sent to itself, make
its periodic images, so that the answer is bitwise the same on any number of ranks.
"""
from __future__ import annotations

import sys
import time
import traceback

import numba as nb
import numpy as np

from .particles import Particles

#: Work weights for load balancing: a boundary particle costs about a quarter of a granular
#: one (it takes part in density and correction only).
WORK_WEIGHT = np.array([1.0, 0.25])


def _mpi():
    from mpi4py import MPI  # noqa: PLC0415 - lazy by design
    return MPI


# ---------------------------------------------------------------------------- pure functions
def strip_owner(x: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Rank owning each abscissa ``x`` given interior strip ``edges`` (sorted, size - 1)."""
    return np.searchsorted(edges, x, side="right").astype(np.int64)


def balanced_edges(x: np.ndarray, w: np.ndarray, size: int, min_width: float) -> np.ndarray:
    """Interior edges that give each of ``size`` strips an equal share of the work ``w``.

    Parameters
    ----------
    x : ndarray
        Abscissae of all particles (or histogram bin centres).
    w : ndarray
        Work of each (weights).
    size : int
        Number of strips.
    min_width : float
        Least width of an interior strip (the halo width).

    Returns
    -------
    ndarray
        ``size - 1`` non-decreasing edges; interior strips at least ``min_width`` wide.
    """
    if size == 1:
        return np.zeros(0)
    order = np.argsort(x, kind="stable")
    xs, cw = x[order], np.cumsum(w[order])
    targets = cw[-1] * np.arange(1, size) / size
    k = np.minimum(np.searchsorted(cw, targets), len(xs) - 1)
    edges = xs[k].astype(np.float64)
    for i in range(1, len(edges)):
        edges[i] = max(edges[i], edges[i - 1] + min_width)
    return edges


def periodic_edges(period: float, size: int) -> np.ndarray:
    """Interior edges of ``size`` equal strips of a periodic x in [0, ``period``)."""
    return period * np.arange(1, size) / size


def min_period(halo_width: float, size: int) -> float:
    """The least period of a periodic x on ``size`` ranks: each strip two halo widths wide,
    so that no particle is sent to one neighbour twice (as a seam ghost and as a periodic
    image) and no list row holds a particle and its image."""
    return 2.0 * halo_width * max(size, 1)


def halo_masks(x: np.ndarray, lo: float, hi: float, width: float):
    """Masks of owned particles that are ghosts of the left and of the right neighbour."""
    return x < lo + width, x >= hi - width


@nb.njit(cache=True)
def _gather(idx, src, buf, col):
    """buf[k, col:col + w] = src[idx[k]] for a 2-D field src of w columns."""
    w = src.shape[1]
    for k in range(idx.shape[0]):
        i = idx[k]
        for c in range(w):
            buf[k, col + c] = src[i, c]


@nb.njit(cache=True)
def _scatter(start, buf, col, dst):
    """dst[start + k] = buf[k, col:col + w] for a 2-D field dst of w columns."""
    w = dst.shape[1]
    for k in range(buf.shape[0]):
        for c in range(w):
            dst[start + k, c] = buf[k, col + c]


def _as2d(a: np.ndarray) -> np.ndarray:
    return a.reshape(a.shape[0], -1)


def field_views(parts: Particles, lay) -> list:
    """(2-D view, first column) of each field of layout ``lay`` (:func:`psph.fields.layout`);
    valid until the storage next grows."""
    return [(_as2d(getattr(parts, name)), col) for name, col, _ in lay]


def pack_fields(views, idx: np.ndarray, buf: np.ndarray) -> None:
    """Pack the fields of ``views`` (:func:`field_views`) of particles ``idx`` into the rows
    of ``buf``, without allocating."""
    for arr, col in views:
        _gather(idx, arr, buf, col)


def unpack_fields(views, start: int, buf: np.ndarray) -> None:
    """Write the rows of ``buf`` packed by :func:`pack_fields` into slots from ``start`` on."""
    for arr, col in views:
        _scatter(start, buf, col, arr)


# ------------------------------------------------------------------------------ distributor
class Distributor:
    """Owns the communicator, the strip edges and the halo pattern of one run.

    Parameters
    ----------
    comm : mpi4py communicator, optional
        Defaults to ``MPI.COMM_WORLD``.
    """

    def __init__(self, comm=None):
        MPI = _mpi()
        self.MPI = MPI
        self.comm = comm if comm is not None else MPI.COMM_WORLD
        self.rank = self.comm.Get_rank()
        self.size = self.comm.Get_size()
        self.edges = np.zeros(max(self.size - 1, 0))
        self.left = self.rank - 1 if self.rank > 0 else MPI.PROC_NULL
        self.right = self.rank + 1 if self.rank < self.size - 1 else MPI.PROC_NULL
        self.imbalance = 1.0
        self._send_idx = (np.zeros(0, np.int64), np.zeros(0, np.int64))
        self._send_buf = (np.zeros((0, 0)), np.zeros((0, 0)))
        self._recv_buf = (np.zeros((0, 0)), np.zeros((0, 0)))
        self._recv_start = (0, 0)
        self._ghost_views = []
        #: the requests of a refresh started and not finished (:meth:`start_refresh`)
        self._pending = []
        self._red = np.zeros(8)
        self._red_out = np.zeros(8)
        #: period of a periodic x (scene.periodic_x), or None
        self.period = None

    def set_period(self, period: float) -> None:
        """Make x periodic on [0, ``period``): equal fixed strips, the first and last strips
        neighbours (on one rank, the rank its own neighbour on both sides)."""
        self.period = float(period)
        self.left = (self.rank - 1) % self.size
        self.right = (self.rank + 1) % self.size
        self.edges = periodic_edges(self.period, self.size)

    def wrap(self, parts: Particles) -> None:
        """Wrap the owned particles' x into [0, period) (a periodic x; at list rebuilds only,
        so that positions are continuous between them)."""
        if self.period is not None:
            no = parts.n_owned
            parts.x[:no, 0] = np.mod(parts.x[:no, 0], self.period)

    def _shift_images(self, parts: Particles) -> None:
        """Shift the ghosts just received across the periodic seam by the period: those from
        the left neighbour on the first rank by -period, those from the right on the last by
        +period."""
        if self.period is None:
            return
        for blk, side, sign in ((0, 0, -1.0), (1, self.size - 1, 1.0)):
            if self.rank == side:
                a = self._recv_start[blk]
                parts.x[a:a + len(self._recv_buf[blk]), 0] += sign * self.period

    # ---- strips
    @property
    def bounds(self) -> tuple[float, float]:
        """(lo, hi) of this rank's strip."""
        lo = self.edges[self.rank - 1] if self.rank > 0 else -np.inf
        hi = self.edges[self.rank] if self.rank < self.size - 1 else np.inf
        return lo, hi

    def local_work(self, parts: Particles) -> float:
        """Weighted count of owned particles (granular 1, boundary 0.25)."""
        return float(WORK_WEIGHT[parts.owned("kind")].sum())

    def measure_imbalance(self, parts: Particles) -> float:
        """Max over mean of the per-rank work; stored in ``self.imbalance``."""
        w = self.local_work(parts)
        if self.size == 1:
            self.imbalance = 1.0
            return 1.0
        mx = self.comm.allreduce(w, op=self.MPI.MAX)
        tot = self.comm.allreduce(w, op=self.MPI.SUM)
        self.imbalance = mx / (tot / self.size) if tot > 0 else 1.0
        return self.imbalance

    def rebalance(self, parts: Particles, min_width: float) -> None:
        """Move the strip edges so each rank holds an equal share of the work.

        Each rank sends its owned abscissae and weights to all (an Allgatherv at the rare
        rebalance); every rank then computes the same edges.
        """
        if self.size == 1 or self.period is not None:
            return
        x = np.ascontiguousarray(parts.owned("x")[:, 0])
        w = WORK_WEIGHT[parts.owned("kind")]
        counts = np.array(self.comm.allgather(len(x)), np.int64)
        allx = np.empty(counts.sum())
        allw = np.empty(counts.sum())
        displ = np.concatenate([[0], np.cumsum(counts)[:-1]])
        D = self.MPI.DOUBLE
        self.comm.Allgatherv([x, D], [allx, (counts, displ), D])
        self.comm.Allgatherv([np.ascontiguousarray(w), D], [allw, (counts, displ), D])
        self.edges = balanced_edges(allx, allw, self.size, min_width)

    # ---- migration
    def migrate(self, parts: Particles) -> None:
        """Send every owned particle to the rank whose strip holds it (any distance).

        Ghosts are dropped; afterwards ``parts`` holds owned particles only.
        """
        if self.size == 1:
            parts.n = parts.n_owned
            return
        no = parts.n_owned
        dest = strip_owner(parts.x[:no, 0], self.edges)
        order = np.argsort(dest, kind="stable")
        scount = np.bincount(dest, minlength=self.size).astype(np.int64)
        rcount = np.empty(self.size, np.int64)
        self.comm.Alltoall(scount, rcount)
        sdis = np.concatenate([[0], np.cumsum(scount)[:-1]])
        rdis = np.concatenate([[0], np.cumsum(rcount)[:-1]])
        nr = int(rcount.sum())
        MPI = self.MPI
        sid = np.ascontiguousarray(parts.id[:no][order])
        skd = np.ascontiguousarray(parts.kind[:no][order])
        sst = np.ascontiguousarray(parts.pack_state(order))
        rid = np.empty(nr, np.int64)
        rkd = np.empty(nr, np.int8)
        w = parts.state_width
        rst = np.empty((nr, w))
        self.comm.Alltoallv([sid, (scount, sdis), MPI.INT64_T], [rid, (rcount, rdis), MPI.INT64_T])
        self.comm.Alltoallv([skd, (scount, sdis), MPI.INT8_T], [rkd, (rcount, rdis), MPI.INT8_T])
        self.comm.Alltoallv([sst, (scount * w, sdis * w), MPI.DOUBLE],
                            [rst, (rcount * w, rdis * w), MPI.DOUBLE])
        parts.set_owned_packed(rid, rkd, rst)

    # ---- halo
    def build_halo(self, parts: Particles, width: float) -> None:
        """Append ghosts: owned particles of the neighbours within ``width`` of this strip.

        Records which owned particles go to which neighbour, so that
        :meth:`refresh_halo` sends only positions, velocities and deviators each step.
        """
        parts.n = parts.n_owned
        if self.size == 1 and self.period is None:
            return
        MPI = self.MPI
        lo, hi = self.bounds
        if self.period is not None:
            # the outer strips end at the period's ends, where the images begin
            lo = 0.0 if self.rank == 0 else lo
            hi = self.period if self.rank == self.size - 1 else hi
        no = parts.n_owned
        ml, mr = halo_masks(parts.x[:no, 0], lo, hi, width)
        ml &= self.left != MPI.PROC_NULL
        mr &= self.right != MPI.PROC_NULL
        sidx = (np.flatnonzero(ml).astype(np.int64), np.flatnonzero(mr).astype(np.int64))
        nsend = [len(sidx[0]), len(sidx[1])]
        nrecv = [0, 0]
        # counts: to left / from right, then to right / from left
        nrecv[1] = self.comm.sendrecv(nsend[0], dest=self.left, source=self.right)
        nrecv[0] = self.comm.sendrecv(nsend[1], dest=self.right, source=self.left)
        nrecv = [n or 0 for n in nrecv]
        total = no + nrecv[0] + nrecv[1]
        parts.reserve(total)
        # the storage does not grow again before the next build: the views stay valid
        self._ghost_views = field_views(parts, parts.ghost_layout)
        starts = (no, no + nrecv[0])
        self._exchange_ghosts(parts, sidx, nrecv, starts)
        parts.n = total
        self._send_idx = sidx
        gw = parts.ghost_width
        self._send_buf = (np.empty((nsend[0], gw)), np.empty((nsend[1], gw)))
        self._recv_buf = (np.empty((nrecv[0], gw)), np.empty((nrecv[1], gw)))
        self._recv_start = starts
        # positions (and the periodic images' shift) come with the first refresh
        self.refresh_halo(parts)
        # new ghosts start their displacement count where they are
        parts.xref[no:total] = parts.x[no:total]

    def _exchange_ghosts(self, parts: Particles, sidx, nrecv, starts) -> None:
        """Send the owned particles ``sidx`` (to the left, to the right) with their ids,
        kinds and build-time fields, and receive the neighbours' into the slots from
        ``starts`` (from the right, from the left: ``nrecv`` of each)."""
        MPI = self.MPI
        build_views = field_views(parts, parts.build_layout)
        reqs = []
        keep = []
        rfl = [None, None]
        for side, (dst, src) in enumerate(((self.left, self.right), (self.right, self.left))):
            # side 0: send to left, receive from right into slot block 1; side 1 the reverse
            blk = 1 - side
            idx = sidx[side]
            sid = np.ascontiguousarray(parts.id[idx])
            skd = np.ascontiguousarray(parts.kind[idx])
            sfl = np.empty((len(idx), parts.build_width))
            pack_fields(build_views, idx, sfl)
            rfl[blk] = np.empty((nrecv[blk], parts.build_width))
            keep += [sid, skd, sfl]
            a, b = starts[blk], starts[blk] + nrecv[blk]
            reqs += [self.comm.Isend([sid, MPI.INT64_T], dest=dst, tag=10 + side),
                     self.comm.Isend([skd, MPI.INT8_T], dest=dst, tag=20 + side),
                     self.comm.Isend([sfl, MPI.DOUBLE], dest=dst, tag=30 + side),
                     self.comm.Irecv([parts.id[a:b], MPI.INT64_T], source=src, tag=10 + side),
                     self.comm.Irecv([parts.kind[a:b], MPI.INT8_T], source=src, tag=20 + side),
                     self.comm.Irecv([rfl[blk], MPI.DOUBLE], source=src, tag=30 + side)]
        MPI.Request.Waitall(reqs)
        for blk in (0, 1):
            unpack_fields(build_views, starts[blk], rfl[blk])

    def refresh_halo(self, parts: Particles) -> None:
        """Copy the per-step ghost fields of the owners (x, v, rho and those the physics asks
        for, :data:`psph.fields.FIELDS` with ``halo = "step"``) into the ghosts: one message
        each way per side (:meth:`start_refresh`, then :meth:`finish_refresh`)."""
        self.start_refresh(parts)
        self.finish_refresh(parts)

    def start_refresh(self, parts: Particles) -> None:
        """Pack the owners' per-step ghost fields and post the refresh's messages, without
        waiting for them: the ghosts hold their old values until :meth:`finish_refresh`
        (the owners' fields are copied here, so they may change in between)."""
        if self.size == 1 and self.period is None:
            return
        self.finish_refresh(parts)
        MPI = self.MPI
        reqs = []
        for side, (dst, src) in enumerate(((self.left, self.right), (self.right, self.left))):
            pack_fields(self._ghost_views, self._send_idx[side], self._send_buf[side])
            blk = 1 - side
            reqs.append(self.comm.Isend([self._send_buf[side], MPI.DOUBLE], dest=dst,
                                        tag=40 + side))
            reqs.append(self.comm.Irecv([self._recv_buf[blk], MPI.DOUBLE], source=src,
                                        tag=40 + side))
        self._pending = reqs

    @property
    def has_halo(self) -> bool:
        """Whether this rank holds ghosts (more than one strip, or a periodic x)."""
        return not (self.size == 1 and self.period is None)

    @property
    def refresh_pending(self) -> bool:
        """Whether a refresh was started and not yet finished."""
        return bool(self._pending)

    def finish_refresh(self, parts: Particles) -> None:
        """Wait for the refresh started by :meth:`start_refresh` (if any) and unpack it into
        the ghosts."""
        if not self._pending:
            return
        self.MPI.Request.Waitall(self._pending)
        self._pending = []
        for blk in (0, 1):
            unpack_fields(self._ghost_views, self._recv_start[blk], self._recv_buf[blk])
        self._shift_images(parts)

    # ---- reductions
    def max2(self, a: float, b: float) -> tuple[float, float]:
        """Global maxima of two numbers in one message."""
        return self.max3(a, b, 0.0)[:2]

    def max3(self, a: float, b: float, c: float) -> tuple[float, float, float]:
        """Global maxima of three numbers in one message (the step's only reduction)."""
        if self.size == 1:
            return a, b, c
        self._red[0], self._red[1], self._red[2] = a, b, c
        self.comm.Allreduce([self._red[:3], self.MPI.DOUBLE], [self._red_out[:3], self.MPI.DOUBLE],
                            op=self.MPI.MAX)
        return float(self._red_out[0]), float(self._red_out[1]), float(self._red_out[2])

    def sum_array(self, a: np.ndarray) -> np.ndarray:
        """Global element-wise sum of a float64 array."""
        if self.size == 1:
            return a.copy()
        out = np.empty_like(a)
        self.comm.Allreduce([a, self.MPI.DOUBLE], [out, self.MPI.DOUBLE], op=self.MPI.SUM)
        return out

    def max_array(self, a: np.ndarray) -> np.ndarray:
        """Global element-wise maximum of a float64 array."""
        if self.size == 1:
            return a.copy()
        out = np.empty_like(a)
        self.comm.Allreduce([a, self.MPI.DOUBLE], [out, self.MPI.DOUBLE], op=self.MPI.MAX)
        return out

    def exscan(self, n: int) -> int:
        """Exclusive prefix sum of ``n`` over ranks (0 on rank 0)."""
        if self.size == 1:
            return 0
        v = self.comm.exscan(int(n))
        return 0 if v is None else int(v)

    def allsum_int(self, n: int) -> int:
        """Global sum of an integer."""
        return int(n) if self.size == 1 else int(self.comm.allreduce(int(n)))

    def allgather(self, obj) -> list:
        """A Python object from every rank, in rank order (rare, small messages only)."""
        return [obj] if self.size == 1 else self.comm.allgather(obj)

    def bcast(self, obj, root: int = 0):
        """Broadcast a Python object from ``root``."""
        return obj if self.size == 1 else self.comm.bcast(obj, root=root)

    def gather_owned(self, parts: Particles, fields=("id", "kind", "x", "v", "rho", "p", "s")):
        """Gather owned fields on every rank (tests and small diagnostics only); fields the
        run does not hold are left out."""
        out = {}
        for f in fields:
            if getattr(parts, f) is None:
                continue
            a = getattr(parts, f)[: parts.n_owned]
            out[f] = a.copy() if self.size == 1 else np.concatenate(self.comm.allgather(a))
        return out

    def solo(self) -> "Distributor":
        """A one-rank Distributor of this rank alone (COMM_SELF)."""
        return Distributor(self.MPI.COMM_SELF)

    def barrier(self) -> None:
        """Wait for every rank."""
        if self.size > 1:
            self.comm.Barrier()

    def abort(self, code: int = 1) -> None:
        """End every rank (used on an uncaught error)."""
        self.comm.Abort(code)


def install_abort_hook(dist: Distributor) -> None:
    """On an uncaught exception, print it with the rank and abort all ranks (no hang)."""
    if dist.size == 1:
        return

    def hook(etype, value, tb):
        text = "".join(traceback.format_exception(etype, value, tb))
        sys.stderr.write(f"psph: rank {dist.rank}: uncaught error, aborting all ranks\n{text}")
        sys.stderr.flush()
        time.sleep(0.5)  # let the launcher forward the message before the ranks are killed
        dist.abort(1)

    sys.excepthook = hook
