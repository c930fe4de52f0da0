"""Time integration: Monaghan's (2005) two-level Verlet scheme with the CFL step, and the step
that ties neighbours, the physics components, halo exchange and migration together.

One step (docs/model.md, "Time stepping"; docs/architecture.md, "One step"):

1. the scheme's declared passes in order (:mod:`psph.pipeline`, :func:`psph.schemes.build`):
   the kernel values and density (its first pass also finishes the ghosts' refresh), the
   stress model, the walls, the momentum equation and the body forces and contact law for
   the owned granular particles, then the Verlet update of the owned granular particles
   (boundary particles never move), kept inside the wall faces, and of the density where it
   is advanced;
2. one reduction: global max speed (for the next step's CFL), max displacement since the
   last list build, and any rank's request to stop (a signal or the wall-time limit);
3. if a particle may have moved half the skin: migrate, rebalance if needed, rebuild the
   halo and the neighbour lists; otherwise the ghosts are left stale: the next step's first
   pass posts their refresh (one message each way), does the rows of the strip's interior,
   those that read no ghost, while it is in flight, and finishes it before the other rows
   (:meth:`Simulation.sync` refreshes them at once for a reader between steps).
"""
from __future__ import annotations

import time

import numba as nb
import numpy as np

from . import operators as ops
from . import schemes
from .config import Config
from .decomposition import Distributor
from .diagnostics import outside_level
from .neighbours import NO_KINDS, NeighbourList
from .particles import Particles
from .pipeline import Pass, StepState
from .scene import named_id_ranges
from .physics import Physics

PHASES = ("neighbours", "density", "correction", "stress", "acceleration", "integrate",
          "halo", "migrate", "diagnostics", "output")


@nb.njit(cache=True)
def verlet(n_owned, a, accd, damp, dt, first_order, faces, y_out):
    """Advance the owned granular particles of the record ``a`` one step (docs/model.md,
    "Time stepping"); return (max |v|, max |x - xref|, wall corrections).

    x^{n+1} = x^n + dt v^n + dt^2/2 a^n, v^{n+1} = v^{n-1} + 2 dt a^n (Monaghan 2005), or
    v^n + dt a^n on a first-order step.  With ``damp``, ``accd`` (D29, the contact law) is a
    forward-Euler step on both levels, v^n included, so that the leapfrog's parasitic mode
    is left alone.  Each grain is then kept inside the wall ``faces`` (D19: floor x-range,
    left and right faces, the walls' top), mirrored back with its velocity into the wall
    removed.  A grain below ``y_out`` (an open domain's level) makes the displacement
    infinite: every rank rebuilds, and removes it, after this very step.
    """
    kind, x, v, vp, acc, xref = a.kind, a.x, a.v, a.vp, a.acc, a.xref
    vmax2 = 0.0
    dmax2 = 0.0
    hits = 0
    for i in range(n_owned):
        if kind[i] != 0:
            continue
        for c in range(2):
            ad = accd[i, c] if damp else 0.0
            xn = x[i, c] + dt * v[i, c] + 0.5 * dt * dt * (acc[i, c] + ad)
            if first_order:
                vn = v[i, c] + dt * (acc[i, c] + ad)
            else:
                vn = vp[i, c] + 2.0 * dt * acc[i, c] + dt * ad
            vp[i, c] = v[i, c] + dt * ad
            v[i, c] = vn
            x[i, c] = xn
        # the wall faces (D19, psph.physics.wall_faces): mirrored back inside, velocity
        # into the wall removed; written out here: a call per particle, even inlined,
        # costs 10x this loop (docs/architecture.md)
        if x[i, 1] < 0.0 and faces[0] <= x[i, 0] <= faces[1]:
            x[i, 1] = -x[i, 1]
            v[i, 1] = max(v[i, 1], 0.0)
            vp[i, 1] = max(vp[i, 1], 0.0)
            hits += 1
        if x[i, 1] < faces[4]:
            if x[i, 0] < faces[2]:
                x[i, 0] = 2.0 * faces[2] - x[i, 0]
                v[i, 0] = max(v[i, 0], 0.0)
                vp[i, 0] = max(vp[i, 0], 0.0)
                hits += 1
            elif x[i, 0] > faces[3]:
                x[i, 0] = 2.0 * faces[3] - x[i, 0]
                v[i, 0] = min(v[i, 0], 0.0)
                vp[i, 0] = min(vp[i, 0], 0.0)
                hits += 1
        sp2 = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
        if sp2 > vmax2:
            vmax2 = sp2
        ddx = x[i, 0] - xref[i, 0]
        ddy = x[i, 1] - xref[i, 1]
        d2 = ddx * ddx + ddy * ddy
        if d2 > dmax2:
            dmax2 = d2
        if x[i, 1] < y_out:
            dmax2 = np.inf
    return np.sqrt(vmax2), np.sqrt(dmax2), hits


def verlet_pass(walls: np.ndarray, y_leave: float, damping: bool) -> Pass:
    """The declared pass of :func:`verlet` (:mod:`psph.pipeline`): the owned grains'
    update, kept inside the wall faces ``walls``, a grain below ``y_leave`` flagged; its
    maxima and wall corrections go to the state's report (``vmax``, ``dmax``, ``hits``)."""

    def run(st) -> None:
        p = st.parts
        st.grow()
        st.report["vmax"], st.report["dmax"], st.report["hits"] = verlet(
            p.n_owned, p.record(), st.accd, damping, st.dt, st.first_order, walls, y_leave)

    return Pass("Verlet", "integrate", ("x", "v", "vp", "xref", "acc", "dt")
                + (("accd",) if damping else ()), ("x", "v", "vp"), run,
                "x, v by the two-level Verlet scheme; the wall faces (D19)", "integrate")


def momentum_record(cfg: Config) -> ops.Momentum:
    """The momentum equation's constants (:class:`psph.operators.Momentum`) of ``cfg``."""
    sph = cfg.sph
    return ops.Momentum(cfg.h, sph.gradient_correction == "all", sph.alpha_visc, sph.cs,
                        sph.eps_visc, cfg.gravity[1], cfg.gravity[0],
                        4.0 * sph.nonaffine_visc * sph.cs * cfg.h, sph.wall_viscosity)


def step_scheme(cfg: Config, physics: Physics | None = None):
    """The step of ``cfg`` as its checked pipeline of passes (:func:`psph.schemes.build`),
    with the components ``physics`` (built from ``cfg`` when not given)."""
    ph = Physics(cfg) if physics is None else physics
    y_leave = outside_level(cfg) if cfg.scene.outflow else -np.inf
    return schemes.build(cfg, ph, momentum_record(cfg),
                         lambda damping: verlet_pass(ph.faces.prm, y_leave, damping))


def outflow(parts: Particles, y_out: float) -> int:
    """Remove the owned granular particles below ``y_out`` (left an open domain, D22);
    return how many."""
    no = parts.n_owned
    gone = (parts.kind[:no] == 0) & (parts.x[:no, 1] < y_out)
    if not gone.any():
        parts.n = no
        return 0
    return parts.drop_owned(~gone)


class Timers:
    """Wall-clock seconds spent in each phase of the step."""

    def __init__(self):
        self.t = dict.fromkeys(PHASES, 0.0)
        self._last = time.perf_counter()

    def lap(self, phase: str) -> None:
        """Charge the time since the previous lap to ``phase``."""
        now = time.perf_counter()
        self.t[phase] += now - self._last
        self._last = now

    def reset_clock(self) -> None:
        """Start timing from now (time before is charged to nothing)."""
        self._last = time.perf_counter()


class Simulation:
    """A run in progress on one rank of a strip decomposition.

    Parameters
    ----------
    cfg : Config
        Resolved configuration.
    dist : Distributor
        The decomposition (size 1 for a serial run).
    ids, kind : ndarray
        This rank's share (or all) of the particles; ownership is sorted out by the first
        migration.
    values : dict
        Their initial fields (:meth:`psph.particles.Particles.set_owned`).
    t, step : float, int
        Time (s) and step count to start from.
    outflow0 : int
        Grains already removed from an open domain before a restart (counted on one rank).
    """

    def __init__(self, cfg: Config, dist: Distributor, ids, kind, values, t=0.0, step=0,
                 outflow0=0):
        self.cfg = cfg
        self.dist = dist
        self.physics = ph = Physics(cfg)
        self.parts = Particles(ph.fields(), len(ids) + 16)
        self.parts.set_owned(ids, kind, values)
        self.t = float(t)
        self.step_count = int(step)
        sph = cfg.sph
        self.h = cfg.h
        self.corr_strain = sph.gradient_correction in ("strain", "all")
        self.momentum = momentum_record(cfg)
        self.skin = sph.skin_over_d * sph.d
        # ghosts must carry correct positions out to 3h from the strip (density of the
        # neighbours' neighbours), plus the skin the lists tolerate
        self.halo_width = cfg.halo_width
        self.nlist = NeighbourList(self.h + self.skin)
        self.grains_only = schemes.boundary_rows_grains_only(cfg)
        self.c_wave = ph.wave_speed()
        self.timers = Timers()
        #: what each pass of the step receives (psph.pipeline): the particles, the lists,
        #: the halo, the step's buffers (the pair-once sums; the damping of both Verlet
        #: levels, D29/D30) and the step
        self.st = StepState(self.parts, self.nlist, dist, self.timers)
        self.n_rebuilds = 0
        #: wall-face corrections of owned particles on this rank (D19)
        self.wall_hits = 0
        self.n_rebalances = 0
        #: grains this rank removed from an open domain (scene.outflow), cumulative
        self.n_outflow = int(outflow0)
        self.y_out = outside_level(cfg)
        #: (name, first id, end id, remove_tb) of each named boundary (scene.named_id_ranges)
        self.named = named_id_ranges(cfg)
        #: the gates among them (remove_tb > 0): (t_b, first id, end id)
        self.gates = [(tb, lo, hi) for _, lo, hi, tb in self.named if tb > 0]
        #: the step as a checked pipeline of declared passes (psph.schemes)
        self.scheme = step_scheme(cfg, ph)
        #: whether any pass writes a damping (else ``accd`` is never read)
        self.has_damping = "accd" in schemes.written(self.scheme.passes)
        self.vmax = 0.0
        self.dmax = 0.0
        #: this rank's request to stop (a signal number, or any positive code; 0: none),
        #: and the largest over all ranks after the last step (psph.driver.StopRequest)
        self.stop_request = 0.0
        self.stop = 0.0
        if cfg.scene.periodic_x:
            dist.set_period(cfg.period)
        self._init_decomposition()
        self.refresh_derived()
        self.vmax = self._global_vmax()
        self.dt = self.cfl_dt(self.vmax)

    # ---------------------------------------------------------------- decomposition
    def _init_decomposition(self) -> None:
        dist = self.dist
        dist.rebalance(self.parts, self.halo_width)
        self.n_rebalances += dist.size > 1 and dist.period is None
        self._rebuild()

    def _rebuild(self) -> None:
        """Remove the grains that left an open domain, migrate, rebalance if the imbalance
        passes the threshold, rebuild halo and lists."""
        p, dist = self.parts, self.dist
        if self.cfg.scene.outflow:
            self.n_outflow += outflow(p, self.y_out)
        dist.wrap(p)
        dist.migrate(p)
        imb = dist.measure_imbalance(p)
        if imb > self.cfg.parallel.rebalance_threshold and dist.period is None:
            dist.rebalance(p, self.halo_width)
            dist.migrate(p)
            dist.measure_imbalance(p)
            self.n_rebalances += 1
        self.timers.lap("migrate")
        dist.build_halo(p, self.halo_width)
        self.st.ghosts_stale = False
        self.timers.lap("halo")
        p.xref[: p.n] = p.x[: p.n]
        self.nlist.build(p.x[: p.n], p.id[: p.n], p.n_owned,
                         p.kind[: p.n] if self.grains_only else NO_KINDS)
        self.n_rebuilds += 1
        self.timers.lap("neighbours")

    def _open_gates(self, tb0: float) -> bool:
        """Remove the boundary particles of each gate whose t_b falls in (tb0, tb] (the same
        on every rank: t is global); whether any did open."""
        opened = False
        for tbg, lo, hi in self.gates:
            if tb0 < tbg <= self.tb:
                p = self.parts
                no = p.n_owned
                ids = p.id[:no]
                p.drop_owned(~((p.kind[:no] != 0) & (ids >= lo) & (ids < hi)))
                opened = True
        return opened

    def _global_vmax(self) -> float:
        p = self.parts
        v = p.v[: p.n_owned][p.kind[: p.n_owned] == 0]
        local = float(np.sqrt((v ** 2).sum(axis=1)).max()) if len(v) else 0.0
        return self.dist.max2(local, 0.0)[0]

    def cfl_dt(self, vmax: float) -> float:
        """CFL step dt = C_u d / (c + max |u|), c the fastest wave of the physics: Cs (the
        paper's condition) or, for a model with elasticity, sqrt(Cs^2 + 4G/(3 rho0))."""
        return self.cfg.sph.cfl * self.cfg.sph.d / (self.c_wave + vmax)

    # ---------------------------------------------------------------- physics
    def refresh_derived(self) -> None:
        """Fill the derived fields (kernel values, summation density, volumes, P, neighbour
        counts) of the current state without advancing it, for output and diagnostics: the
        scheme's first pass, the kernel and density sweep."""
        self.sync()
        self.scheme.passes[0].run(self.st)
        if not self.physics.density.continuity:
            self.physics.model.volumes_and_pressures(self.parts)

    @property
    def accd(self) -> np.ndarray:
        """The damping of the step, applied to both Verlet levels (D29, D30)."""
        self.st.grow()
        return self.st.accd

    def velocity_gradient(self) -> np.ndarray:
        """The velocity gradient L of the current state, (n, 4), by the step's own strain-rate
        pass (its gradient correction and the walls' velocity, D26), into a new array: for
        the output's derived fields.  The step's ``grad`` is left as it is: it is the last
        step's, and a particle that has just changed rank holds none.  The kernel values and
        volumes are those of the last :meth:`refresh_derived`."""
        p, nl = self.parts, self.nlist
        self.sync()
        minv = p.minv[: p.n].copy()
        if self.corr_strain:
            ops.correction(p.n, p.x, p.m, p.rho, nl.offsets, nl.nbr, nl.fw, True, minv)
        grad = np.zeros((p.n, 4))
        self.physics.wall_velocity.set(self.st)
        ops.gradient_pass(p.n, p.kind, p.x, p.v, p.vol, minv, nl.offsets, nl.nbr, nl.fw, grad)
        self.physics.wall_velocity.restore(self.st)
        return grad

    def sync(self) -> None:
        """Refresh the ghosts now if :meth:`step` left it to the next step, so that they hold
        the state of this step: call it before reading anything of the ghosts (or of the
        wall forces, the derived fields) between steps."""
        if self.st.ghosts_stale:
            self.dist.refresh_halo(self.parts)
            self.st.ghosts_stale = False

    def momentum_pass(self, fw: np.ndarray, acc: np.ndarray, once: bool = True) -> None:
        """The momentum equation (18) of the owned particles into ``acc``, over the list
        entries where ``fw`` (the gradient kernel's W'/r) is non-zero: ``nlist.fw`` for the
        step, each pair visited once (:func:`psph.operators.momentum`); with ``once`` False,
        over the full rows (a wall's entries alone for the force on it, psph.diagnostics)."""
        p, st = self.parts, self.st
        lists = self.nlist.record()._replace(fw=fw)
        if not once:
            ops.acceleration(p.n_owned, p.record(), lists, self.momentum, acc)
            return
        st.grow()
        ops.momentum(p.n, p.n_owned, p.record(), lists, self.momentum, st.sums, acc, st.accd)

    def step(self) -> None:
        """Advance one time step: the scheme's passes, in order (psph.pipeline), then one
        reduction, and the lists rebuilt or the ghosts' refresh left to the next step."""
        st = self.st
        self.timers.reset_clock()
        st.dt = self.dt
        st.first_order = self.step_count % self.cfg.sph.verlet_reset == 0
        self.scheme.run(st)
        self.wall_hits += st.report["hits"]
        # one message: the CFL speed, the list's displacement and any rank's stop request
        self.vmax, self.dmax, self.stop = self.dist.max3(st.report["vmax"], st.report["dmax"],
                                                         self.stop_request)
        self.timers.lap("halo")
        tb0 = self.tb
        self.t += st.dt
        self.step_count += 1
        self.dt = self.cfl_dt(self.vmax)
        if self._open_gates(tb0) or 2.0 * self.dmax > self.skin:
            self._rebuild()
        else:
            # the ghosts' refresh is left to the next step's pair pass, which does the
            # strip's interior rows while its messages are in flight (or to :meth:`sync`)
            st.ghosts_stale = self.dist.has_halo

    @property
    def tb(self) -> float:
        """Time in units of t_b = sqrt(H0/g)."""
        return self.t / self.cfg.t_scale
