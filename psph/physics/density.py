"""How density is found: the continuity equation (1), advanced with the Verlet scheme and
kept at or above the density of zero pressure (D2, D13), or the summation (15) of the paper.
The density sums themselves are part of :func:`psph.operators.pair_pass`."""
from __future__ import annotations

import numba as nb

from ..fields import NO_FIELD
from ..keys import Key
from ..pipeline import Pass
from .component import Component

KEYS = {
    "sph.density_floor": Key(True, bool, "-",
                             "with the continuity equation, keep rho >= rho0 (a dilated, "
                             "pressure-free state is not remembered)"),
}


@nb.njit(cache=True)
def integrate(n_owned, rho, rhop, drho, ed, dilatant, floor, dt, first_order):
    """Verlet step of the continuity equation for the owned particles (boundary ones too:
    they do not move): rho^{n+1} = rho^{n-1} + 2 dt drho^n, or rho^n + dt drho^n on a
    first-order step, kept at or above ``floor`` (1 - e_d), the density at which (5) gives
    P = 0 (``floor`` = 0: no floor; e_d only where ``dilatant``)."""
    for i in range(n_owned):
        if first_order:
            rn = rho[i] + dt * drho[i]
        else:
            rn = rhop[i] + 2.0 * dt * drho[i]
        rhop[i] = rho[i]
        lo = floor * (1.0 - ed[i]) if dilatant else floor
        rho[i] = max(rn, lo)


class Continuity(Component):
    """``sph.density = "continuity"`` (the default): d rho_i/dt = sum_j m_j u_ij . grad W_ij."""

    name = "continuity density"
    KEYS = KEYS
    uses = ("sph.density_floor",)
    fields = ("rhop", "drho")
    continuity = True

    def params(self, cfg) -> float:
        return cfg.rho0 if cfg.sph.density_floor else 0.0

    def integrate(self, st) -> None:
        """Advance the owned particles' density over the step ``st.dt``."""
        p = st.parts
        dil = p.ed is not None
        integrate(p.n_owned, p.rho, p.rhop, p.drho, p.ed if dil else NO_FIELD, dil, self.prm,
                  st.dt, st.first_order)

    def passes(self, *args) -> list[Pass]:
        return [Pass("continuity density", "integrate", ("rho", "rhop", "drho", "ed", "dt"),
                     ("rho", "rhop"), self.integrate,
                     "rho by Verlet from (1), kept >= rho0 (1 - e_d) (D2, D13)", "integrate")]


class Summation(Component):
    """``sph.density = "summation"`` (the paper's (15)): rho_i = sum_j m_j W_f(r_ij), each
    step, self term included; no state to advance."""

    name = "summation density"
    continuity = False

    def integrate(self, st) -> None:
        """Nothing to advance: the pair pass sums the density anew."""
