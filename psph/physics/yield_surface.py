"""The Drucker-Prager yield surface shared by every stress model: the constants (8), the
relaxation (7) with the sign of I_sigma1 resolved (D8), and the keys that set them."""
from __future__ import annotations

import math

import numba as nb

from ..keys import Key, angle, nonneg, positive

#: Keys of the yield surface, read by every stress model.
KEYS = {
    "material.phi_deg": Key(28.0, float, "deg", "internal friction angle", angle),
    "material.cohesion": Key(0.0, float, "Pa", "cohesion c", nonneg),
    "material.eta": Key(1e-4, float, "Pa/s", "regulariser eta of (4) and (7)", positive),
    "material.yield_invariant": Key("plane_strain", str, "-",
                                    "I_sigma1 of (6)-(7): trace of the plane-strain stress "
                                    "(-3P, for which (8) matches Mohr-Coulomb) or the paper's "
                                    "in-plane sum (-2P)", None, ("plane_strain", "paper")),
}
USES = tuple(KEYS)


def dp_constants(phi_deg: float, cohesion: float) -> tuple[float, float]:
    """Drucker-Prager constants (8), the plane-strain match to Mohr-Coulomb.

    Parameters
    ----------
    phi_deg : float
        Friction angle, degrees.
    cohesion : float
        Cohesion c, Pa.

    Returns
    -------
    tuple of float
        ``(alpha_phi, k_c)`` with alpha_phi = tan(phi)/sqrt(9 + 12 tan^2 phi) and
        k_c = 3c/sqrt(9 + 12 tan^2 phi).
    """
    t = math.tan(math.radians(phi_deg))
    root = math.sqrt(9.0 + 12.0 * t * t)
    return t / root, 3.0 * cohesion / root


def n_invariant(cfg) -> float:
    """n of I_sigma1 = -n P: 3 for the plane-strain trace, 2 for the paper's in-plane sum."""
    return 3.0 if cfg.material.yield_invariant == "plane_strain" else 2.0


@nb.njit(cache=True, inline="always")
def relax(sxx, syy, sxy, p, alpha, kc, eta, n_i1):
    """Drucker-Prager stress relaxation (7) with the sign of I_sigma1 = -n P resolved.

    If sqrt(J2) > n alpha P + k_c, scale s by (n alpha P + k_c) / sqrt(J2 + eta); the
    pressure is left unchanged and a state inside the surface is returned as it is.
    ``n_i1`` is 2 for the paper's in-plane invariant I_sigma1 = sigma_xx + sigma_yy and 3
    for the trace of the plane-strain stress (sigma_zz = -P), the invariant for which the
    constants (8) match Mohr-Coulomb (departure D8).
    """
    j2 = 0.5 * (sxx * sxx + syy * syy) + sxy * sxy
    lim = n_i1 * alpha * p + kc
    if math.sqrt(j2) > lim:
        r = lim / math.sqrt(j2 + eta)
        return sxx * r, syy * r, sxy * r
    return sxx, syy, sxy
