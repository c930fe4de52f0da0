"""Constitutive models: equation of state (5), hypoplastic deviator (4)/(17), Drucker-Prager
constants (8) and stress relaxation (7).

Tension is positive, sigma = -P delta + s (3), with 2-D (plane-strain, in-plane) tensors as in
the paper: e = eps - I1/2 delta, J2 = s:s/2.  Stress components are stored as (xx, yy, xy).
All functions are pure numba functions; docs/model.md maps each to its equation.
"""
from __future__ import annotations

import math

import numba as nb

#: Deviator choices (material.deviator), as integer codes for the kernels.
DEVIATOR_CODES = {"implicit": 0, "explicit": 1, "paper": 2, "maxwell": 3}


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


@nb.njit(cache=True, inline="always")
def pressure(rho, rho0, b, ed):
    """Equation of state (5): P = B (rho/rho0 - 1 + e_d) where positive, else 0.

    ``ed`` is the plastic volumetric strain of dilatancy (Drucker-Prager with psi > 0,
    docs/model.md D16): the elastic compression is the total one, rho/rho0 - 1, plus the
    plastic expansion.  It is 0 for every other model, where this is (5) as printed.
    """
    e = rho / rho0 - 1.0 + ed
    if e > 0.0:
        return b * e
    return 0.0


@nb.njit(cache=True, inline="always")
def stationary_lambda(dxx, dyy, exy, i1, p, c0, eta):
    """lambda > 0 of the implicit root of (4): lambda (lambda e:e + P|I1| + eta) = 4 c0 P^2.

    ``dxx, dyy, exy`` is the deviatoric strain rate e, ``i1`` the trace of the strain rate.
    """
    num = c0 * 4.0 * p * p
    ee = dxx * dxx + dyy * dyy + 2.0 * exy * exy
    b = p * abs(i1) + eta
    # positive root of ee lam^2 + b lam - num = 0, in the form free of cancellation
    return 2.0 * num / (b + math.sqrt(b * b + 4.0 * ee * num))


@nb.njit(cache=True, inline="always")
def maxwell_deviator(sxx, syy, sxy, lxx, lxy, lyx, lyy, p, c0, eta, g, dt):
    """Hypoplastic deviator (4) as the steady state of a Maxwell relaxation (D18).

    ds/dt = 2G e + W s - s W - (2G/lambda) s, lambda of :func:`stationary_lambda`: in steady
    flow s = lambda e, which is (4); at rest lambda is large and the deviator is held as an
    elastic stress.  The rotation and 2G e are integrated as in :func:`elastic_deviator`,
    the relaxation implicitly (stable for any dt): s = s* lambda / (lambda + 2G dt).
    """
    tx, ty, txy = elastic_deviator(sxx, syy, sxy, lxx, lxy, lyx, lyy, g, dt)
    i1 = lxx + lyy
    lam = stationary_lambda(lxx - 0.5 * i1, lyy - 0.5 * i1, 0.5 * (lxy + lyx), i1, p, c0, eta)
    if lam <= 0.0:
        return 0.0, 0.0, 0.0
    f = lam / (lam + 2.0 * g * dt)
    return tx * f, ty * f, txy * f


@nb.njit(cache=True, inline="always")
def hypoplastic_deviator(sxx, syy, sxy, exx, eyy, exy, p, c0, eta, code, lam_max):
    """Stationary hypoplastic deviator (4), explicit in s as in (17).

    Parameters
    ----------
    sxx, syy, sxy : float
        Deviator of the previous step (enters s:e of the denominator).
    exx, eyy, exy : float
        Strain-rate tensor eps = (grad u + grad u^T)/2, 1/s.
    p : float
        Pressure P >= 0, Pa.
    c0, eta : float
        Model constant c0 and regulariser eta of (4).
    lam_max : float
        Ceiling on lambda = |s|/|e| (Pa s) that keeps the explicit step stable (departure
        D7 in docs/model.md); 0 means none.
    code : int
        0 ('implicit'): s = lambda e with lambda > 0 solving (4) with s:e = lambda e:e and
        |P I1| in the denominator, lambda (lambda e:e + P|I1| + eta) = 4 c0 P^2, whose
        positive root always exists (s:e >= 0, dissipative);
        1 ('explicit'): s = c0 4P^2 / (|s_old:e - P I1| + eta) e, (17) with the same sign;
        2 ('paper'): s = -c0 4P^2 / (s_old:e - P I1 + eta) e as printed in (17).

    Returns
    -------
    tuple of float
        New (sxx, syy, sxy), before the relaxation (7).
    """
    i1 = exx + eyy
    dxx = exx - 0.5 * i1
    dyy = eyy - 0.5 * i1
    se = sxx * dxx + syy * dyy + 2.0 * sxy * exy
    num = c0 * 4.0 * p * p
    if code == 0:
        lam = stationary_lambda(dxx, dyy, exy, i1, p, c0, eta)
    elif code == 1:
        lam = num / (abs(se - p * i1) + eta)
    else:
        den = se - p * i1 + eta
        lam = -num / den if den != 0.0 else 0.0
    if lam_max > 0.0:
        lam = min(lam, lam_max) if lam > 0.0 else max(lam, -lam_max)
    return lam * dxx, lam * dyy, lam * exy


@nb.njit(cache=True, inline="always")
def elastic_deviator(sxx, syy, sxy, lxx, lxy, lyx, lyy, g, dt):
    """Trial deviator of the elastic-perfectly-plastic model (Bui et al. 2008), one step.

    ds/dt = 2G e + W s - s W (Jaumann rate), e the in-plane deviatoric strain rate,
    W = (L - L^T)/2 the spin, L^{ab} = du^a/dx^b; forward Euler over dt.  The return to the
    yield surface is :func:`plastic_return`.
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


@nb.njit(cache=True, inline="always")
def plastic_return(sxx, syy, sxy, p, alpha, kc, eta, n_i1, alpha_psi, g, b):
    """Return of a Drucker-Prager trial stress to the yield surface, with dilatancy.

    Yield f = sqrt(J2) - (n alpha_phi P + k_c), plastic potential
    g = sqrt(J2) - n alpha_psi P (non-associated for psi < phi; Bui et al. 2008).  One
    backward-Euler step: s = s_trial (1 - G dlam / sqrt(J2_trial)), P = P_trial + B n alpha_psi
    dlam, with dlam = f_trial / (G + n^2 alpha_phi alpha_psi B) so that f = 0 afterwards
    (docs/model.md, D16).  With psi = 0 this is the radial :func:`relax` (7), P unchanged.

    Returns
    -------
    tuple of float
        New (sxx, syy, sxy) and the increment d e_d = n alpha_psi dlam >= 0 of the plastic
        volumetric strain (the pressure rises by B d e_d).
    """
    if alpha_psi == 0.0:
        rxx, ryy, rxy = relax(sxx, syy, sxy, p, alpha, kc, eta, n_i1)
        return rxx, ryy, rxy, 0.0
    q = math.sqrt(0.5 * (sxx * sxx + syy * syy) + sxy * sxy)
    f = q - (n_i1 * alpha * p + kc)
    if f <= 0.0:
        return sxx, syy, sxy, 0.0
    dlam = f / (g + n_i1 * n_i1 * alpha * alpha_psi * b)
    r = 1.0 - g * dlam / q
    return sxx * r, syy * r, sxy * r, n_i1 * alpha_psi * dlam
