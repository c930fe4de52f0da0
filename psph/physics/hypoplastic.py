"""The paper's stationary hypoplastic stress model (4), in the forms that solve it directly:
the implicit root of (4) (the default), the explicit (17) with s:e >= 0, and (17) as printed;
each followed by the Drucker-Prager relaxation (7).  Its Maxwell form is
:mod:`psph.physics.maxwell`.  docs/model.md, (4), (17), D6, D7."""
from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numba as nb

from ..keys import Key, nonneg, positive
from . import yield_surface as ys
from .component import StressModel

#: Keys of the hypoplastic model (both forms read c0 and deviator).
KEYS = {
    "material.c0": Key(0.1, float, "-", "hypoplastic constant c0 of (4)", positive),
    "material.deviator": Key("implicit", str, "-",
                             "deviator (4): 'implicit' (s = lambda e solving (4), s:e >= 0), "
                             "'explicit' ((17) with s:e >= 0), 'paper' ((17) as printed, "
                             "s = -lambda e), or 'maxwell' (the implicit (4) as the steady "
                             "state of ds/dt = 2G e - 2G s/lambda, Jaumann rate: holds static "
                             "shear, no visc_cap; G from youngs_modulus and poisson)", None,
                             ("implicit", "explicit", "paper", "maxwell")),
    "material.visc_cap": Key(0.5, float, "-",
                             "ceiling kappa on the deviator's lambda = |s|/|e|, "
                             "lambda <= kappa rho0 h Cs, for a stable explicit step (0: none, "
                             "as in the paper; the stationary forms only)", nonneg),
}


class Form(IntEnum):
    """How the stationary deviator solves (4) (``material.deviator``)."""

    IMPLICIT = 0
    EXPLICIT = 1
    PAPER = 2


class Params(NamedTuple):
    """Constants of the stationary hypoplastic pass."""

    c0: float
    eta: float
    form: int
    lam_max: float
    alpha: float
    kc: float
    n_i1: float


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
def hypoplastic_deviator(sxx, syy, sxy, exx, eyy, exy, p, c0, eta, form, lam_max):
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
    form : Form
        IMPLICIT: s = lambda e with lambda > 0 solving (4) with s:e = lambda e:e and
        |P I1| in the denominator, lambda (lambda e:e + P|I1| + eta) = 4 c0 P^2, whose
        positive root always exists (s:e >= 0, dissipative);
        EXPLICIT: s = c0 4P^2 / (|s_old:e - P I1| + eta) e, (17) with the same sign;
        PAPER: s = -c0 4P^2 / (s_old:e - P I1 + eta) e as printed in (17).
    lam_max : float
        Ceiling on lambda = |s|/|e| (Pa s) that keeps the explicit step stable (departure
        D7 in docs/model.md); 0 means none.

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
    if form == Form.IMPLICIT:
        lam = stationary_lambda(dxx, dyy, exy, i1, p, c0, eta)
    elif form == Form.EXPLICIT:
        lam = num / (abs(se - p * i1) + eta)
    else:
        den = se - p * i1 + eta
        lam = -num / den if den != 0.0 else 0.0
    if lam_max > 0.0:
        lam = min(lam, lam_max) if lam > 0.0 else max(lam, -lam_max)
    return lam * dxx, lam * dyy, lam * exy


@nb.njit(cache=True)
def deviator_pass(n, kind, grad, p, s, prm):
    """(17): s_i from (4) with P_i and the strain rate of :func:`velocity_gradient`, then the
    relaxation (7), for every granular particle held; ``s`` holds the previous step's."""
    for i in range(n):
        if kind[i] != 0:
            continue
        lxx, lxy, lyx, lyy = grad[i, 0], grad[i, 1], grad[i, 2], grad[i, 3]
        sxx, syy, sxy = hypoplastic_deviator(s[i, 0], s[i, 1], s[i, 2], lxx, lyy,
                                             0.5 * (lxy + lyx), p[i], prm.c0, prm.eta,
                                             prm.form, prm.lam_max)
        sxx, syy, sxy = ys.relax(sxx, syy, sxy, p[i], prm.alpha, prm.kc, prm.eta, prm.n_i1)
        s[i, 0] = sxx
        s[i, 1] = syy
        s[i, 2] = sxy


class Stationary(StressModel):
    """The stationary hypoplastic model (4) as the paper solves it: ``material.model =
    "hypoplastic"`` with ``material.deviator`` = implicit, explicit or paper."""

    name = "hypoplastic (stationary)"
    update = "s by the stationary hypoplastic law (4), the Drucker-Prager relaxation (7)"
    KEYS = {**KEYS, **ys.KEYS}
    uses = ("material.c0", "material.deviator", "material.visc_cap") + ys.USES

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.material.deviator != "maxwell"

    def params(self, cfg) -> Params:
        mat = cfg.material
        alpha, kc = ys.dp_constants(mat.phi_deg, mat.cohesion)
        # lambda_max = kappa rho0 h Cs: about a third of the explicit viscous limit
        # lambda dt / (2 rho h^2) <= 1/8 at dt = C_u d / Cs (docs/model.md, D7)
        lam_max = mat.visc_cap * cfg.rho0 * cfg.h * cfg.sph.cs
        return Params(mat.c0, mat.eta, int(Form[mat.deviator.upper()]), lam_max, alpha, kc,
                      ys.n_invariant(cfg))

    def deviator(self, st) -> None:
        p = st.parts
        deviator_pass(p.n, p.kind, p.grad, p.p, p.s, self.prm)
