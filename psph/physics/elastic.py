"""Elasticity shared by the stress models that hold a static shear stress (the Maxwell form
of (4) and Drucker-Prager): the keys of the elastic constants and of the initial geostatic
state, the shear modulus, the elastic wave speed, and the Jaumann-rate elastic trial."""
from __future__ import annotations

import numba as nb

from ..keys import Key, positive

#: Keys of the elastic models.
KEYS = {
    "material.youngs_modulus": Key(0.84e6, float, "Pa",
                                   "Young's modulus E (drucker_prager, and the hypoplastic "
                                   "deviator 'maxwell')", positive),
    "material.poisson": Key(0.3, float, "-", "Poisson's ratio (as youngs_modulus)",
                            lambda v: None if 0 <= v < 0.5 else "must lie in [0, 0.5)"),
    "material.k0": Key(1.0, float, "-",
                       "earth-pressure coefficient of the initial geostatic stress, "
                       "sigma_xx = k0 sigma_yy (models that hold a static shear stress: "
                       "drucker_prager, hypoplastic 'maxwell'; 1 is isotropic, 1 - sin(phi) "
                       "is Jaky's K0 of a deposit at rest)",
                       lambda v: None if 0 < v <= 1 else "must lie in (0, 1]"),
}
USES = tuple(KEYS)


def shear_modulus(cfg) -> float:
    """G = E / (2 (1 + nu)), Pa."""
    mat = cfg.material
    return mat.youngs_modulus / (2.0 * (1.0 + mat.poisson))


def wave_speed(cfg) -> float:
    """Fastest elastic wave: sqrt(Cs^2 + 4G/(3 rho0)) (the pressure wave of the bulk modulus
    rho0 Cs^2 with the shear modulus G)."""
    return (cfg.sph.cs ** 2 + 4.0 * shear_modulus(cfg) / (3.0 * cfg.rho0)) ** 0.5


@nb.njit(cache=True, inline="always")
def elastic_deviator(sxx, syy, sxy, lxx, lxy, lyx, lyy, g, dt):
    """Elastic trial deviator over one step (Bui et al. 2008).

    ds/dt = 2G e + W s - s W (Jaumann rate), e the in-plane deviatoric strain rate,
    W = (L - L^T)/2 the spin, L^{ab} = du^a/dx^b; forward Euler over dt.
    """
    i1 = lxx + lyy
    exx = lxx - 0.5 * i1
    eyy = lyy - 0.5 * i1
    exy = 0.5 * (lxy + lyx)
    w = 0.5 * (lxy - lyx)
    rxx = 2.0 * w * sxy
    rxy = w * (syy - sxx)
    return (sxx + dt * (2.0 * g * exx + rxx), syy + dt * (2.0 * g * eyy - rxx),
            sxy + dt * (2.0 * g * exy + rxy))
