"""How density is found: the continuity equation (1), advanced with the Verlet scheme and
kept at or above the density of zero pressure (D2, D13), or the summation (15) of the paper.
The density sums themselves are part of :func:`psph.operators.pair_pass`."""
from __future__ import annotations

import numba as nb

from ..fields import NO_FIELD
from ..keys import Key
from ..pipeline import Pass
from .component import Component, fail

KEYS = {
    "sph.density_floor": Key(True, bool, "-",
                             "with the continuity equation, keep rho >= rho0 (a dilated, "
                             "pressure-free state is not remembered)"),
    "sph.pressure_dissipation": Key(False, bool, "-",
                                    "with the continuity equation, an acoustic dissipation of "
                                    "the granular pairs' pressure differences beyond the "
                                    "hydrostatic one (D33): damps the rows' alternating "
                                    "pressure that no force sees"),
    "sph.deviator_dissipation": Key(0.0, float, "-",
                                    "with pressure_dissipation, the same dissipation of the "
                                    "deviator's differences at this fraction zeta of its rate "
                                    "(D33; 0: off)",
                                    lambda v: None if 0 <= v <= 1 else "must lie in [0, 1]"),
    "sph.deviator_dissipation_walls": Key(False, bool, "-",
                                          "the deviator's dissipation (D33) across the walls "
                                          "too: the boundary particles' deviator (D34's) "
                                          "enters its sum, so that the rows beside a wall "
                                          "are dissipated (their alternating rows damped)"),
}


@nb.njit(cache=True)
def integrate(n_owned, rho, rhop, drho, ed, dilatant, floor, dt, first_order, drhod, diss):
    """Verlet step of the continuity equation for the owned particles (boundary ones too:
    they do not move): rho^{n+1} = rho^{n-1} + 2 dt drho^n, or rho^n + dt drho^n on a
    first-order step, kept at or above ``floor`` (1 - e_d), the density at which (5) gives
    P = 0 (``floor`` = 0: no floor; e_d only where ``dilatant``).  With ``diss``, the
    dissipation's rate ``drhod`` (D33) is a forward-Euler step on both levels (a diffusion
    under the leapfrog's central step would grow)."""
    for i in range(n_owned):
        dd = drhod[i] if diss else 0.0
        if first_order:
            rn = rho[i] + dt * (drho[i] + dd)
        else:
            rn = rhop[i] + 2.0 * dt * drho[i] + dt * dd
        rhop[i] = rho[i] + dt * dd
        lo = floor * (1.0 - ed[i]) if dilatant else floor
        rho[i] = max(rn, lo)


class Continuity(Component):
    """``sph.density = "continuity"`` (the default): d rho_i/dt = sum_j m_j u_ij . grad W_ij."""

    name = "continuity density"
    KEYS = KEYS
    uses = ("sph.density_floor", "sph.pressure_dissipation", "sph.deviator_dissipation",
            "sph.deviator_dissipation_walls")
    fields = ("rhop", "drho")
    continuity = True

    def params(self, cfg) -> float:
        return cfg.rho0 if cfg.sph.density_floor else 0.0

    @property
    def dissipation(self) -> bool:
        """Whether the Riemann solver's pressure dissipation (D33) is on
        (``sph.pressure_dissipation``, the full-stress scheme's default)."""
        return self.cfg.sph.pressure_dissipation

    @property
    def deviator_dissipation(self) -> float:
        """The fraction zeta of D33's rate that acts on the deviator (0: none)."""
        return self.cfg.sph.deviator_dissipation if self.dissipation else 0.0

    @property
    def deviator_dissipation_walls(self) -> bool:
        """Whether the deviator's dissipation (D33) sums across the walls too
        (``sph.deviator_dissipation_walls``; only with the deviator's dissipation on)."""
        return self.deviator_dissipation > 0.0 and self.cfg.sph.deviator_dissipation_walls

    @classmethod
    def check(cls, cfg, source: str) -> None:
        if cfg.sph.deviator_dissipation_walls and cfg.scene.wall_stress == "pressure":
            fail(source, "sph.deviator_dissipation_walls", True,
                 "needs walls that carry a deviator (scene.wall_stress = 'extrapolated' or "
                 "'mirror'): with 'pressure' the walls' zero deviator would relax the rows "
                 "beside them")

    def needs(self) -> tuple[str, ...]:
        return self.fields + (("drhod",) if self.dissipation else ()) \
            + (("dsd",) if self.deviator_dissipation > 0.0 else ())

    def integrate(self, st) -> None:
        """Advance the owned particles' density over the step ``st.dt``."""
        p = st.parts
        dil = p.ed is not None
        diss = self.dissipation
        integrate(p.n_owned, p.rho, p.rhop, p.drho, p.ed if dil else NO_FIELD, dil, self.prm,
                  st.dt, st.first_order, p.drhod if diss else NO_FIELD, diss)

    def passes(self, *args) -> list[Pass]:
        reads = ("rho", "rhop", "drho", "ed", "dt") + (("drhod",) if self.dissipation else ())
        return [Pass("continuity density", "integrate", reads, ("rho", "rhop"), self.integrate,
                     "rho by Verlet from (1), kept >= rho0 (1 - e_d) (D2, D13)"
                     + ("; the dissipation (D33) by forward Euler" if self.dissipation else ""),
                     "integrate")]


class Summation(Component):
    """``sph.density = "summation"`` (the paper's (15)): rho_i = sum_j m_j W_f(r_ij), each
    step, self term included; no state to advance."""

    name = "summation density"
    continuity = False

    def integrate(self, st) -> None:
        """Nothing to advance: the pair pass sums the density anew."""
