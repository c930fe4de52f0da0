"""The elastic-perfectly-plastic Drucker-Prager model of Bui et al. (2008): a Jaumann-rate
elastic trial, then the return to the yield surface (6)-(8), with dilatancy psi (a
non-associated plastic potential whose volumetric strain e_d enters (5), D16) and an initial
K0 state (D17).  docs/model.md, "Second stress model"."""
from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb

from ..fields import NO_FIELD
from ..keys import Key, angle0
from . import elastic, eos
from . import yield_surface as ys
from .component import StressModel, fail

KEYS = {
    "material.psi_deg": Key(0.0, float, "deg",
                            "dilatancy angle psi of the plastic potential (drucker_prager; 0 "
                            "is plastic flow without volume change, psi = phi is associated "
                            "flow)", angle0),
}


class Params(NamedTuple):
    """Constants of the Drucker-Prager pass."""

    g: float
    alpha: float
    kc: float
    eta: float
    n_i1: float
    alpha_psi: float
    b: float


@nb.njit(cache=True, inline="always")
def plastic_return(sxx, syy, sxy, p, alpha, kc, eta, n_i1, alpha_psi, g, b):
    """Return of a Drucker-Prager trial stress to the yield surface, with dilatancy.

    Yield f = sqrt(J2) - (n alpha_phi P + k_c), plastic potential
    g = sqrt(J2) - n alpha_psi P (non-associated for psi < phi; Bui et al. 2008).  One
    backward-Euler step: s = s_trial (1 - G dlam / sqrt(J2_trial)), P = P_trial + B n alpha_psi
    dlam, with dlam = f_trial / (G + n^2 alpha_phi alpha_psi B) so that f = 0 afterwards
    (docs/model.md, D16).  With psi = 0 this is the radial relaxation (7), P unchanged.

    Returns
    -------
    tuple of float
        New (sxx, syy, sxy) and the increment d e_d = n alpha_psi dlam >= 0 of the plastic
        volumetric strain (the pressure rises by B d e_d).
    """
    if alpha_psi == 0.0:
        rxx, ryy, rxy = ys.relax(sxx, syy, sxy, p, alpha, kc, eta, n_i1)
        return rxx, ryy, rxy, 0.0
    q = math.sqrt(0.5 * (sxx * sxx + syy * syy) + sxy * sxy)
    f = q - (n_i1 * alpha * p + kc)
    if f <= 0.0:
        return sxx, syy, sxy, 0.0
    dlam = f / (g + n_i1 * n_i1 * alpha * alpha_psi * b)
    r = 1.0 - g * dlam / q
    return sxx * r, syy * r, sxy * r, n_i1 * alpha_psi * dlam


@nb.njit(cache=True)
def deviator_pass(n, kind, grad, p, s, ed, dt, prm):
    """Elastic trial over ``dt`` and the plastic return for every granular particle held;
    where the material dilates, e_d and P rise (``ed`` is untouched at psi = 0)."""
    for i in range(n):
        if kind[i] != 0:
            continue
        lxx, lxy, lyx, lyy = grad[i, 0], grad[i, 1], grad[i, 2], grad[i, 3]
        sxx, syy, sxy = elastic.elastic_deviator(s[i, 0], s[i, 1], s[i, 2], lxx, lxy, lyx,
                                                 lyy, prm.g, dt)
        sxx, syy, sxy, dil = plastic_return(sxx, syy, sxy, p[i], prm.alpha, prm.kc, prm.eta,
                                            prm.n_i1, prm.alpha_psi, prm.g, prm.b)
        if dil > 0.0:
            ed[i] += dil
            p[i] += prm.b * dil
        s[i, 0] = sxx
        s[i, 1] = syy
        s[i, 2] = sxy


class DruckerPrager(StressModel):
    """``material.model = "drucker_prager"``."""

    name = "drucker_prager"
    update = "s: the elastic trial and the Drucker-Prager return (D16)"
    KEYS = {**KEYS, **ys.KEYS, **elastic.KEYS}
    uses = ("material.psi_deg",) + ys.USES + elastic.USES
    holds_shear = True

    @classmethod
    def check(cls, cfg, source: str) -> None:
        mat = cfg.material
        if mat.psi_deg > mat.phi_deg:
            fail(source, "material.psi_deg", mat.psi_deg,
                 f"must not exceed material.phi_deg = {mat.phi_deg!r} (plastic work would be "
                 f"negative)")

    @property
    def dilatant(self) -> bool:
        """Whether the plastic flow changes volume (psi > 0): only then is e_d held."""
        return self.cfg.material.psi_deg > 0.0

    def needs(self) -> tuple[str, ...]:
        return self.fields + (("ed",) if self.dilatant else ())

    def params(self, cfg) -> Params:
        mat = cfg.material
        alpha, kc = ys.dp_constants(mat.phi_deg, mat.cohesion)
        return Params(elastic.shear_modulus(cfg), alpha, kc, mat.eta, ys.n_invariant(cfg),
                      ys.dp_constants(mat.psi_deg, 0.0)[0], self.b)

    def wave_speed(self) -> float:
        return elastic.wave_speed(self.cfg)

    def volumes_and_pressures(self, parts, lo: int = 0, hi: int | None = None) -> None:
        if self.dilatant:
            eos.volumes_and_pressures_dilatant(lo, parts.n if hi is None else hi, parts.m,
                                               parts.rho, parts.ed, self.rho0, self.b,
                                               parts.vol, parts.p)
        else:
            super().volumes_and_pressures(parts, lo, hi)

    @property
    def reads(self) -> tuple:
        return ("ed",) if self.dilatant else ()

    @property
    def writes(self) -> tuple:
        # dilatancy raises e_d and P (D16)
        return ("ed", "p") if self.dilatant else ()

    def deviator(self, st) -> None:
        p = st.parts
        ed = p.ed if self.dilatant else NO_FIELD
        deviator_pass(p.n, p.kind, p.grad, p.p, p.s, ed, st.dt, self.prm)
