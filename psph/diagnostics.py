"""Diagnostics of the paper and a few more, reduced over ranks.

- ``Ep`` = sum m z(t) / sum m z(0) and ``Ek`` = sum m |u|^2 / sum m g z(0) (no 1/2: the
  paper's definitions), over granular particles, z the height against gravity (y on a level
  floor; :func:`height_axis` on a slope);
- ``runout``: front position, the largest x + d/2 over granular particles that touch at least
  one other granular particle (a neighbour closer than h), so isolated particles thrown ahead
  do not decide it; ``height``: the largest y + d/2 over the same particles;
- ``max_speed`` over granular particles; ``dt``; ``imbalance`` of the decomposition;
- for the guards (:mod:`psph.guards`): ``rho_max`` (the largest rho/rho0), ``in_walls`` (grains
  whose centre lies more than d/2 beyond a wall face) and ``outside`` (grains below
  :func:`outside_level`: fallen off the floor); ``outflow``, the grains removed so far from
  an open domain.

:func:`deposit_extent`, the front and top of the connected deposit (:func:`connected_deposit`),
is the stricter rule the validation uses and the run summary prints at the end
(docs/validation.md).
"""
from __future__ import annotations

import numba as nb
import numpy as np

from . import geometry

#: Registry: name -> (units, description).  Drives the output and docs/output.md.
FIELDS = {
    "step": ("-", "time-step count"),
    "time": ("s", "physical time t"),
    "tb": ("-", "dimensionless time t / sqrt(H0/g)"),
    "Ek": ("-", "kinetic energy sum m|u|^2 / sum m g y(0) (paper's definition, no 1/2)"),
    "Ep": ("-", "potential energy sum m y(t) / sum m y(0)"),
    "runout": ("m", "front position: max x + d/2 over granular particles with a granular "
                    "neighbour inside h"),
    "height": ("m", "max y + d/2 over the same particles"),
    "max_speed": ("m/s", "largest granular speed"),
    "dt": ("s", "time step"),
    "imbalance": ("-", "max over mean of the per-rank work (1 = balanced)"),
    "rho_max": ("-", "largest granular density over rho0"),
    "in_walls": ("-", "granular particles whose centre is more than d/2 beyond a wall face"),
    "outside": ("-", "granular particles below the domain, more than h - skin/2 below the "
                     "bottom of the floor's boundary particles (fallen off the floor's end)"),
    "outflow": ("-", "granular particles removed from an open domain so far "
                     "(scene.outflow; cumulative)"),
}

#: The scene's named boundaries and their numbers in :func:`wall_of`.
WALLS = ("floor", "left", "right")


def layout(cfg) -> dict[str, tuple[str, str, int]]:
    """Every diagnostics dataset of a run: name -> (units, description, components; 0 for a
    scalar).  The scalars of :data:`FIELDS`, then ``force/<wall>`` for each wall the scene
    has."""
    out = {k: (u, doc, 0) for k, (u, doc) in FIELDS.items()}
    for w in WALLS:
        if w in cfg.scene.walls:
            out[f"force/{w}"] = ("N/m", f"force per unit width (x, y) that the granular "
                                 f"material exerts on the {w}: the momentum equation's pair "
                                 f"forces and the reaction of the lone grains' contact law "
                                 f"(D27, D30)", 2)
    for b in cfg.boundaries:
        out[f"force/{b.name}"] = ("N/m", f"force per unit width (x, y) that the granular "
                                  f"material exerts on the boundary {b.name!r} ({b.shape}): "
                                  f"the momentum equation's pair forces and the reaction of "
                                  f"the friction of lone grains (D27)", 2)
    return out


@nb.njit(cache=True)
def wall_of(x, y):
    """Which wall a boundary particle at (x, y) belongs to: 0 the floor (y < 0, its corners
    included), 1 the left wall (x < 0), 2 the right wall."""
    if y < 0.0:
        return 0
    return 1 if x < 0.0 else 2


@nb.njit(cache=True)
def wall_pairs(n_owned, kind, ids, x, offsets, nbr, fw, wall, lo, hi, out):
    """``out`` = ``fw`` on the list entries (i, j) of owned granular i and a boundary j with
    lo <= id < hi, of the shorthand ``wall`` (:func:`wall_of`; -1: any), 0 elsewhere: the
    momentum pass over it gives each grain's acceleration by that wall's particles alone
    (plus gravity).  The shorthand walls' ids end where the named boundaries' begin."""
    out[:] = 0.0
    for i in range(n_owned):
        if kind[i] != 0:
            continue
        for k in range(offsets[i], offsets[i + 1]):
            j = nbr[k]
            if kind[j] != 0 and lo <= ids[j] < hi and \
                    (wall < 0 or wall_of(x[j, 0], x[j, 1]) == wall):
                out[k] = fw[k]


@nb.njit(cache=True)
def reaction(n_owned, kind, m, acc, grav_x, grav, out, c):
    """out[c:c+2] = -sum_i m_i (a_i - g) over owned granular i: the force that the grains
    exert on the particles whose pair terms alone made ``acc`` (action equals reaction: the
    pair terms of (18) are antisymmetric)."""
    fx = 0.0
    fy = 0.0
    for i in range(n_owned):
        if kind[i] == 0:
            fx -= m[i] * (acc[i, 0] - grav_x)
            fy -= m[i] * (acc[i, 1] - grav)
    out[c] = fx
    out[c + 1] = fy


@nb.njit(cache=True)
def beyond_faces(x, y, faces, tol):
    """Whether the point (x, y) lies more than ``tol`` beyond a wall face: below the floor's
    face y = 0 over its x-range, or outside a side wall's face below the walls' top
    (``faces`` as :meth:`psph.physics.wall_faces.WallFaces.params`)."""
    if y < -tol and faces[0] <= x <= faces[1]:
        return True
    if y < faces[4] and (x < faces[2] - tol or x > faces[3] + tol):
        return True
    return False


@nb.njit(cache=True)
def local_reductions(n_owned, a, faces, quads, tol, y_out, up, sums, maxes):
    """Fill ``sums`` = (sum m z, sum m |v|^2, grains beyond a face by more than ``tol``,
    grains below ``y_out``) and ``maxes`` = (front x, top y, max speed, max rho), from the
    particles' record ``a`` (:class:`psph.particles.Arrays`: kind, m, x, v, rho, nnb).

    z = y cos(theta) - x sin(theta) - z_ref is the height against gravity (``up`` =
    (cos theta, sin theta, z_ref); on a level floor z = y)."""
    kind, m, x, v, rho, nnb = a.kind, a.m, a.x, a.v, a.rho, a.nnb
    sums[:] = 0.0
    maxes[0] = -1e300
    maxes[1] = -1e300
    maxes[2] = 0.0
    maxes[3] = 0.0
    for i in range(n_owned):
        if kind[i] != 0:
            continue
        sp2 = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
        sums[0] += m[i] * (x[i, 1] * up[0] - x[i, 0] * up[1] - up[2])
        sums[1] += m[i] * sp2
        if beyond_faces(x[i, 0], x[i, 1], faces, tol) or geometry.in_quads(x[i, 0], x[i, 1],
                                                                            quads):
            sums[2] += 1.0
        if x[i, 1] < y_out:
            sums[3] += 1.0
        if nnb[i] > 0:
            if x[i, 0] > maxes[0]:
                maxes[0] = x[i, 0]
            if x[i, 1] > maxes[1]:
                maxes[1] = x[i, 1]
        sp = np.sqrt(sp2)
        if sp > maxes[2]:
            maxes[2] = sp
        if rho[i] > maxes[3]:
            maxes[3] = rho[i]


def height_axis(cfg, faces) -> np.ndarray:
    """(cos theta, sin theta, z_ref) of the height against gravity z = y cos theta - x sin
    theta - z_ref, theta = ``scene.slope_deg``, z_ref the height of the floor's lowest end
    (0 on a level floor), so that E_p = sum m z / sum m z(0) stays positive on a slope.  A
    periodic x has no lowest end: there z = y cos theta, the height above the floor (the
    work of gravity along the slope is not counted)."""
    th = np.radians(cfg.scene.slope_deg)
    c, s = np.cos(th), np.sin(th)
    if cfg.scene.periodic_x:
        return np.array([c, 0.0, 0.0])
    ends = [-x * s for x in faces[:2] if np.isfinite(x)]
    return np.array([c, s, min(ends) if s != 0.0 and ends else 0.0])


def outside_level(cfg) -> float:
    """The level below which a grain has left the domain: y = -(wall_layers d + h) + skin/2,
    h less half the list's skin below the bottom of the floor's boundary particles (or of
    the lowest named boundary's, where one reaches lower).  A grain below it is removed at
    the next list rebuild in an open domain (``scene.outflow``), before it has moved another
    skin/2: no grain is ever more than h below the lowest boundary."""
    bottom = min(-cfg.scene.wall_layers * cfg.sph.d,
                 geometry.lowest(cfg.boundaries, cfg.sph.d, cfg.scene.wall_layers))
    return bottom - cfg.h + 0.5 * cfg.sph.skin_over_d * cfg.sph.d


class Diagnostics:
    """Collects diagnostics records of a run (identical on every rank).

    Parameters
    ----------
    sim : Simulation
        The run; ``my0`` = sum m y(0) is taken from it at construction unless given.
    my0 : float, optional
        Normaliser sum m y(0) (from a restart file).
    """

    def __init__(self, sim, my0: float | None = None):
        self.sim = sim
        named = sim.named
        end = named[0][1] if named else np.iinfo(np.int64).max
        #: (name, wall number or -1, first id, end id) of each boundary whose force is kept
        self.walls = [(w, WALLS.index(w), 0, end) for w in WALLS if w in sim.cfg.scene.walls] \
            + [(name, -1, lo, hi) for name, lo, hi, _ in named]
        self._sums = np.zeros(5 + 2 * len(self.walls))
        self._maxes = np.zeros(4)
        self._fw = np.zeros(0)
        self._acc = np.zeros((0, 2))
        self._push = np.zeros((0, 2))
        self._faces = sim.physics.faces.true_array
        self._quads = geometry.solid_quads(sim.cfg.boundaries, sim.cfg.sph.d,
                                           sim.cfg.scene.wall_layers)
        self._up = height_axis(sim.cfg, self._faces)
        self.records = {k: [] for k in layout(sim.cfg)}
        self.n_flushed = 0
        self.my0 = my0
        if my0 is None:
            self.measure()
            self.my0 = float(self._gsum[0])

    def solids(self) -> np.ndarray:
        """The named boundaries' solids (:func:`psph.geometry.solid_quads`) standing now:
        a gate's no longer once it has opened."""
        return geometry.standing(*self._quads, self.sim.tb)

    def measure(self) -> dict:
        """Reduce the current state; return one record (a dict over FIELDS)."""
        sim = self.sim
        p = sim.parts
        local_reductions(p.n_owned, p.record(), self._faces, self.solids(),
                         0.5 * sim.cfg.sph.d, sim.y_out, self._up, self._sums, self._maxes)
        self._sums[4] = sim.n_outflow
        self._wall_forces()
        self._gsum = sim.dist.sum_array(self._sums)
        gmax = sim.dist.max_array(self._maxes)
        half = 0.5 * sim.cfg.sph.d
        my0 = self.my0 if self.my0 is not None else float(self._gsum[0])
        return {
            "step": sim.step_count, "time": sim.t, "tb": sim.tb,
            "Ek": self._gsum[1] / (my0 * sim.cfg.scene.g),
            "Ep": self._gsum[0] / my0,
            "runout": gmax[0] + half, "height": gmax[1] + half,
            "max_speed": gmax[2], "dt": sim.dt, "imbalance": sim.dist.imbalance,
            "rho_max": gmax[3] / sim.cfg.rho0, "in_walls": int(self._gsum[2]),
            "outside": int(self._gsum[3]), "outflow": int(self._gsum[4]),
            **{f"force/{w}": self._gsum[5 + 2 * c: 7 + 2 * c].copy()
               for c, (w, *_) in enumerate(self.walls)},
        }

    def _wall_forces(self) -> None:
        """This rank's share of each wall's force into ``_sums[5:]``: the momentum pass run
        over each wall's list entries alone (:func:`wall_pairs`), its reaction summed, plus
        the reaction of the body forces that the walls exert (D21, D27)."""
        sim = self.sim
        p, nl = sim.parts, sim.nlist
        if not self.walls:
            return
        if len(self._fw) < len(nl.fw):
            self._fw = np.zeros(len(nl.fw))
        if len(self._acc) < p.n:
            self._acc = np.zeros((p.capacity, 2))
        forces = [f for f in sim.physics.body_forces if f.wall_reaction is not None]
        # the boundary particles' velocity of the step's momentum pass (D26)
        sim.physics.wall_velocity.set(sim)
        if forces:
            # every boundary particle's push on each grain, for the shares of D27
            if len(self._push) < p.n:
                self._push = np.zeros((p.capacity, 2))
            wall_pairs(p.n_owned, p.kind, p.id, p.x, nl.offsets, nl.nbr, nl.fw, -1, 0,
                       np.iinfo(np.int64).max, self._fw)
            sim.momentum_pass(self._fw, self._push, once=False)
        for c, (_, wall, lo, hi) in enumerate(self.walls):
            wall_pairs(p.n_owned, p.kind, p.id, p.x, nl.offsets, nl.nbr, nl.fw, wall, lo, hi,
                       self._fw)
            sim.momentum_pass(self._fw, self._acc, once=False)
            reaction(p.n_owned, p.kind, p.m, self._acc, sim.momentum.grav_x, sim.momentum.grav,
                     self._sums, 5 + 2 * c)
            for force in forces:
                force.wall_reaction(sim, self._push, self._acc, wall, self._sums, 5 + 2 * c)
        sim.physics.wall_velocity.restore(sim)

    def record(self) -> dict:
        """Bring the derived fields up to date with the state, measure, append a record."""
        self.sim.refresh_derived()
        rec = self.measure()
        for k, v in rec.items():
            self.records[k].append(v)
        return rec

    def unflushed(self) -> dict:
        """Records not yet written to the output, as arrays; marks them written."""
        k0 = self.n_flushed
        out = {k: np.asarray(v[k0:]) for k, v in self.records.items()}
        self.n_flushed = len(self.records["step"])
        return out


def connected_deposit(x, d, reach=1.5, origin=None, largest=False) -> np.ndarray:
    """Mask of the granular particles in the connected deposit: those linked to the one
    nearest the wall's foot (x = 0, y = 0; the smallest x + y) by a chain of neighbours
    closer than reach * d, or to the one nearest ``origin`` (a free column: the middle of its
    base).

    Grains thrown ahead or up, alone or in small groups not in contact with the body, are
    left out.  Run once at the end (a Python walk over the particles), not in the time step.

    Parameters
    ----------
    x : ndarray
        Granular positions, shape (N, 2), m (non-finite rows are never in the deposit).
    d : float
        Particle diameter, m.
    reach : float
        Contact distance in units of d.
    origin : tuple of float, optional
        Start the chain at the grain above the floor nearest this point, m.
    largest : bool
        Instead of one chain, the largest connected group of all the grains (a body that
        has slid far from where it was laid).

    Returns
    -------
    ndarray of bool
        Shape (N,); all False when no grain is left above the floor.
    """
    finite = np.isfinite(x).all(axis=1)
    above = np.flatnonzero(finite & (x[:, 1] >= 0.0))
    if len(above) == 0 and not (largest and finite.any()):
        return np.zeros(len(x), bool)        # every grain has left over the floor's end
    r = reach * d
    cell = np.zeros(x.shape, np.int64)
    cell[finite] = np.floor(x[finite] / r).astype(np.int64)
    buckets = {}
    for i in np.flatnonzero(finite):
        buckets.setdefault((cell[i, 0], cell[i, 1]), []).append(i)
    if largest:
        label = np.full(len(x), -1, np.int64)
        best, best_n = -1, 0
        for start in np.flatnonzero(finite):
            if label[start] < 0:
                n = _walk(x, cell, buckets, r, start, label, start)
                if n > best_n:
                    best, best_n = start, n
        return label == best
    if origin is None:
        start = int(above[np.argmin(x[above, 0] + x[above, 1])])
    else:
        start = int(above[np.argmin(np.hypot(x[above, 0] - origin[0], x[above, 1] - origin[1]))])
    label = np.full(len(x), -1, np.int64)
    _walk(x, cell, buckets, r, start, label, 0)
    return label == 0


def _walk(x, cell, buckets, r, start, label, tag) -> int:
    """Mark with ``tag`` every grain linked to ``start`` by neighbours closer than ``r``
    (``buckets``: cell -> grains, cells of side ``r``); return how many."""
    label[start] = tag
    stack = [start]
    count = 1
    while stack:
        i = stack.pop()
        cx, cy = cell[i]
        for ox in (-1, 0, 1):
            for oy in (-1, 0, 1):
                for j in buckets.get((cx + ox, cy + oy), ()):
                    if label[j] < 0 and (x[i, 0] - x[j, 0]) ** 2 + (x[i, 1] - x[j, 1]) ** 2 < r * r:
                        label[j] = tag
                        stack.append(j)
                        count += 1
    return count


def deposit_extent(x, d, reach=1.5):
    """Front and top of the connected deposit (:func:`connected_deposit`): max x + d/2 and
    max y + d/2 over its particles, m; NaN when no grain is left above the floor."""
    seen = connected_deposit(x, d, reach)
    if not seen.any():
        return float("nan"), float("nan")
    return float(x[seen, 0].max() + 0.5 * d), float(x[seen, 1].max() + 0.5 * d)


def deposit_rule(walls, column: bool, L0: float,
                 periodic: bool = False) -> tuple[str, tuple | None]:
    """How the classic column's deposit is found: ``("foot", origin)`` against a wall (the
    chain starts at the wall's foot: (0, 0) with a left wall, (L0, 0) with a right wall
    alone), ``("centre", (L0/2, 0))`` for a free column (no side wall: both fronts are
    measured from the middle of its base); bodies (``column`` false) take their largest
    connected group, ``("main mass", None)``; a layer periodic in x has no fronts:
    ``("layer", None)``, every grain, its top."""
    if periodic:
        return "layer", None
    if not column:
        return "main mass", None
    if "left" in walls:
        return "foot", (0.0, 0.0)
    if "right" in walls:
        return "foot", (L0, 0.0)
    return "centre", (0.5 * L0, 0.0)


def deposit_mask(x, d: float, rule: str, origin, reach: float = 1.5) -> np.ndarray:
    """The grains of a body's deposit by its rule (:func:`deposit_rule`): every finite one
    for a layer, else its connected deposit (:func:`connected_deposit`) from ``origin``, or
    its largest connected group where there is none."""
    if rule == "layer":
        return np.isfinite(x).all(axis=1)
    if not len(x):
        return np.zeros(0, bool)
    return connected_deposit(x, d, reach, origin=origin, largest=origin is None)


def deposit_report(bodies, column: bool, walls, L0: float, ids, x, d: float,
                   reach: float = 1.5, periodic: bool = False) -> list:
    """The deposit of each granular body, measured from the body's own geometry.

    Parameters
    ----------
    bodies : list of (name, first id, end id)
        The granular bodies (:func:`psph.scene.body_id_ranges`).
    column : bool
        Whether the first of them is the classic column (``scene.column``).
    walls : list of str
        The scene's shorthand walls (``scene.walls``).
    L0 : float
        The column's initial length, m.
    ids, x : ndarray
        Every granular particle's id and position, (N,) and (N, 2).
    d : float
        Particle diameter, m.
    reach : float
        Contact distance in units of d (:func:`connected_deposit`).
    periodic : bool
        A layer periodic in x (``scene.periodic_x``): no fronts, every grain counts.

    Returns
    -------
    list of dict
        One per body: ``name``, ``rule`` ("foot", "centre", "main mass" or "layer"),
        ``origin``,
        ``back`` and ``front`` (min x - d/2 and max x + d/2 over its connected deposit, m),
        ``top`` (max y + d/2), ``grains`` in the deposit and ``total`` grains of the body;
        NaN extents where no grain of the body is left.
    """
    out = []
    for k, (name, lo, hi) in enumerate(bodies):
        mine = (ids >= lo) & (ids < hi)
        xb = x[mine]
        rule, origin = deposit_rule(walls, column and k == 0, L0, periodic)
        seen = deposit_mask(xb, d, rule, origin, reach)
        rec = {"name": name, "rule": rule, "origin": origin, "grains": int(seen.sum()),
               "total": int(len(xb)), "back": float("nan"), "front": float("nan"),
               "top": float("nan")}
        if seen.any():
            rec.update(back=float(xb[seen, 0].min() - 0.5 * d),
                       front=float(xb[seen, 0].max() + 0.5 * d),
                       top=float(xb[seen, 1].max() + 0.5 * d))
        out.append(rec)
    return out
