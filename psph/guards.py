"""Run-time guards: checks of each diagnostics record that stop a run going wrong, with one
line naming the guard, the step, t_b and the first offending particle (docs/robustness.md).

They read only the reduced diagnostics (no extra message per step); the offending particle
is looked up only when a guard fires.  A scene may relax a guard's threshold (the
``[guards]`` keys), not silence it.
"""
from __future__ import annotations

import math
from enum import IntEnum

import numba as nb
import numpy as np

from .diagnostics import beyond_faces
from .geometry import in_quads, solid_quads, standing
from .keys import Key


def _fraction(v):
    return None if 0 <= v < 1 else "must lie in [0, 1): a guard may be relaxed, not silenced"


KEYS = {
    "energy_rise": Key(0.1, float, "-",
                       "stop when the mechanical energy E_p + E_k/2 exceeds its initial value "
                       "by more than this fraction of the initial potential energy (a "
                       "granular flow on fixed boundaries can only lose it)",
                       lambda v: None if 0 < v <= 10 else "must lie in (0, 10]"),
    "dt_floor": Key(1e-3, float, "-",
                    "stop when the time step falls below this fraction of the step at rest, "
                    "C_u d / c",
                    lambda v: None if 0 < v < 1 else "must lie in (0, 1)"),
    "density_rise": Key(0.5, float, "-",
                        "stop when a grain's density exceeds rho0 by more than this fraction "
                        "(its pressure then exceeds this fraction of B = rho0 Cs^2)",
                        lambda v: None if 0 < v <= 10 else "must lie in (0, 10]"),
    "in_walls": Key(0.0, float, "-",
                    "stop when more than this fraction of the grains lie more than d/2 "
                    "beyond a wall face", _fraction),
    "outside": Key(0.0, float, "-",
                   "stop when more than this fraction of the grains have left the domain "
                   "(fallen more than h - skin/2 below the floor's boundary particles); "
                   "not checked in an open domain (scene.outflow)", _fraction),
}


class Suspect(IntEnum):
    """Which particle a guard names: the lowest id of those that break it, or the one that
    breaks it most."""

    FASTEST = 0        # non-finite first (lowest id), else the fastest
    IN_WALLS = 1       # the lowest id beyond a wall face
    OUTSIDE = 2        # the lowest id below the domain
    DENSEST = 3        # the largest density


#: guard name -> the particle it names, in the order the guards are checked
GUARDS = {
    "non-finite state": Suspect.FASTEST,
    "grain inside a wall": Suspect.IN_WALLS,
    "material left the domain": Suspect.OUTSIDE,
    "density blow-up": Suspect.DENSEST,
    "time-step collapse": Suspect.FASTEST,
    "energy rise": Suspect.FASTEST,
}


def initial_energy(cfg, m_granular: float, my0: float) -> float:
    """The initial mechanical energy E_p + E_k/2 in the diagnostics' units: 1 + |u0|^2 M /
    (2 g sum m y(0)) for a column of mass M released at velocity u0 (``scene.velocity_*``).
    """
    u2 = cfg.scene.velocity_x ** 2 + cfg.scene.velocity_y ** 2
    return 1.0 + 0.5 * u2 * m_granular / (my0 * cfg.scene.g)


def check(rec: dict, cfg, dt_rest: float, n_granular: int,
          e0: float = 1.0) -> tuple[str, str] | None:
    """The first guard that diagnostics record ``rec`` trips, as (name, detail), or None.

    The specific guards come first and the energy rise, which most failures end in, last.

    Parameters
    ----------
    rec : dict
        A record of :meth:`psph.diagnostics.Diagnostics.measure` (``Ep`` and ``Ek`` are
        normalised by the initial potential energy, so the initial mechanical energy is 1).
    cfg : Config
        For the thresholds of ``[guards]``.
    dt_rest : float
        The CFL step at rest, C_u d / c, s.
    n_granular : int
        The number of granular particles (for the fractions).
    e0 : float
        The initial mechanical energy (:func:`initial_energy`).
    """
    g = cfg.guards
    vals = (rec["Ep"], rec["Ek"], rec["max_speed"], rec["dt"], rec["rho_max"])
    if not all(math.isfinite(v) for v in vals):
        return "non-finite state", "NaN or Inf in the positions, velocities or densities"
    if rec["in_walls"] > g.in_walls * n_granular:
        return ("grain inside a wall", f"{rec['in_walls']} grain(s) more than d/2 beyond a "
                f"wall face or inside a named boundary > guards.in_walls = {g.in_walls:g} of "
                f"{n_granular}")
    if rec["outside"] > g.outside * n_granular and not cfg.scene.outflow:
        return ("material left the domain", f"{rec['outside']} grain(s) fell off the floor "
                f"> guards.outside = {g.outside:g} of {n_granular} (lengthen scene.floor_length, "
                f"add a wall, or open the domain: scene.outflow)")
    if rec["rho_max"] > 1.0 + g.density_rise:
        return ("density blow-up", f"rho/rho0 = {rec['rho_max']:.4g} > 1 + "
                f"guards.density_rise = {1.0 + g.density_rise:.4g} (raise sph.cs or lower "
                f"sph.cfl)")
    if rec["dt"] < g.dt_floor * dt_rest:
        return ("time-step collapse", f"dt = {rec['dt']:.3g} s < guards.dt_floor x "
                f"{dt_rest:.3g} s")
    e = rec["Ep"] + 0.5 * rec["Ek"]
    # a periodic slope feeds the flow without end (E_p counts the height above the floor
    # only): no energy bound holds there
    open_source = cfg.scene.periodic_x and cfg.scene.slope_deg != 0.0
    if e > e0 + g.energy_rise and not open_source:
        return ("energy rise", f"E_p + E_k/2 = {e:.4g} > its initial {e0:.4g} + "
                f"guards.energy_rise = {e0 + g.energy_rise:.4g} (the scheme is unstable: "
                f"lower sph.cfl)")
    return None


@nb.njit(cache=True)
def worst_local(n_owned, kind, ids, x, v, rho, faces, quads, tol, y_out, suspect):
    """(score, id, x, y) of this rank's particle that guard ``suspect`` (a :class:`Suspect`)
    names; score -inf where this rank has none."""
    best = -np.inf
    bid = -1
    bx = 0.0
    by = 0.0
    for i in range(n_owned):
        if kind[i] != 0:
            continue
        if suspect == Suspect.IN_WALLS:
            inside = beyond_faces(x[i, 0], x[i, 1], faces, tol) or in_quads(x[i, 0], x[i, 1],
                                                                            quads)
            score = 1.0 if inside else -np.inf
        elif suspect == Suspect.OUTSIDE:
            score = 1.0 if x[i, 1] < y_out else -np.inf
        elif suspect == Suspect.DENSEST:
            score = rho[i]
        else:
            sp2 = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
            finite = (np.isfinite(sp2) and np.isfinite(x[i, 0]) and np.isfinite(x[i, 1])
                      and np.isfinite(rho[i]))
            score = math.sqrt(sp2) if finite else np.inf
        if score > best or (score == best and score > -np.inf and ids[i] < bid):
            best = score
            bid = ids[i]
            bx = x[i, 0]
            by = x[i, 1]
    return best, bid, bx, by


def offender(sim, guard: str) -> tuple[int, float, float]:
    """Id and position of the particle that ``guard`` names, over all ranks (collective)."""
    p = sim.parts
    quads, tbs = solid_quads(sim.cfg.boundaries, sim.cfg.sph.d, sim.cfg.scene.wall_layers)
    mine = worst_local(p.n_owned, p.kind, p.id, p.x, p.v, p.rho,
                       sim.physics.faces.true_array, standing(quads, tbs, sim.tb),
                       0.5 * sim.cfg.sph.d, sim.y_out, GUARDS[guard])
    rows = sim.dist.allgather(mine)
    score, pid, x, y = max(rows, key=lambda r: (r[0], -r[1]))
    return int(pid), float(x), float(y)
