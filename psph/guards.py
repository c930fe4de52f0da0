"""Run-time guards: checks of each diagnostics record that stop a run going wrong, with one
line naming the guard, the step, t_b and the first offending particle (docs/robustness.md).

They read only the reduced diagnostics (no extra message per step); the offending particle
is looked up only when a guard fires.  A scene may relax a guard's threshold (the
``[guards]`` keys), not silence it.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from .keys import Key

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
}


def check(rec: dict, cfg, dt_rest: float) -> tuple[str, str] | None:
    """The first guard that diagnostics record ``rec`` trips, as (name, detail), or None.

    Parameters
    ----------
    rec : dict
        A record of :meth:`psph.diagnostics.Diagnostics.measure` (``Ep`` and ``Ek`` are
        normalised by the initial potential energy, so the initial mechanical energy is 1).
    cfg : Config
        For the thresholds of ``[guards]``.
    dt_rest : float
        The CFL step at rest, C_u d / c, s.
    """
    vals = (rec["Ep"], rec["Ek"], rec["max_speed"], rec["dt"])
    if not all(math.isfinite(v) for v in vals):
        return "non-finite state", "NaN or Inf in the positions or velocities"
    e = rec["Ep"] + 0.5 * rec["Ek"]
    if e > 1.0 + cfg.guards.energy_rise:
        return ("energy rise", f"E_p + E_k/2 = {e:.4g} > 1 + guards.energy_rise = "
                f"{1.0 + cfg.guards.energy_rise:.4g} (the scheme is unstable: lower sph.cfl)")
    if rec["dt"] < cfg.guards.dt_floor * dt_rest:
        return ("time-step collapse", f"dt = {rec['dt']:.3g} s < guards.dt_floor x "
                f"{dt_rest:.3g} s")
    return None


@nb.njit(cache=True)
def worst_local(n_owned, kind, ids, x, v):
    """(score, id, x, y) of this rank's most suspect granular particle: the lowest id with a
    non-finite position or velocity (score inf), else the fastest (score its speed)."""
    best = -1.0
    bid = -1
    bx = 0.0
    by = 0.0
    for i in range(n_owned):
        if kind[i] != 0:
            continue
        sp2 = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
        finite = np.isfinite(sp2) and np.isfinite(x[i, 0]) and np.isfinite(x[i, 1])
        score = math.sqrt(sp2) if finite else np.inf
        if score > best or (score == best and ids[i] < bid):
            best = score
            bid = ids[i]
            bx = x[i, 0]
            by = x[i, 1]
    return best, bid, bx, by


def offender(sim) -> tuple[int, float, float]:
    """Id and position of the most suspect granular particle over all ranks (collective)."""
    p = sim.parts
    mine = worst_local(p.n_owned, p.kind, p.id, p.x, p.v)
    rows = sim.dist.allgather(mine)
    score, pid, x, y = max(rows, key=lambda r: (r[0], -r[1]))
    return int(pid), float(x), float(y)
