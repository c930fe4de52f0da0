"""The Maxwell form of the paper's hypoplastic law (4) (D18): the stationary deviator as the
steady state of an elastic relaxation, which holds a deposit at rest; then (7)."""
from __future__ import annotations

from typing import NamedTuple

import numba as nb

from . import elastic
from . import yield_surface as ys
from .component import StressModel
from .hypoplastic import KEYS as HYPO_KEYS
from .hypoplastic import stationary_lambda


class Params(NamedTuple):
    """Constants of the Maxwell pass."""

    c0: float
    eta: float
    g: float
    alpha: float
    kc: float
    n_i1: float


@nb.njit(cache=True, inline="always")
def maxwell_deviator(sxx, syy, sxy, lxx, lxy, lyx, lyy, p, c0, eta, g, dt):
    """Hypoplastic deviator (4) as the steady state of a Maxwell relaxation (D18).

    ds/dt = 2G e + W s - s W - (2G/lambda) s, lambda of
    :func:`psph.physics.hypoplastic.stationary_lambda`: in steady flow s = lambda e, which is
    (4); at rest lambda is large and the deviator is held as an elastic stress.  The rotation
    and 2G e are integrated as in :func:`psph.physics.elastic.elastic_deviator`, the
    relaxation implicitly (stable for any dt): s = s* lambda / (lambda + 2G dt).
    """
    tx, ty, txy = elastic.elastic_deviator(sxx, syy, sxy, lxx, lxy, lyx, lyy, g, dt)
    i1 = lxx + lyy
    lam = stationary_lambda(lxx - 0.5 * i1, lyy - 0.5 * i1, 0.5 * (lxy + lyx), i1, p, c0, eta)
    if lam <= 0.0:
        return 0.0, 0.0, 0.0
    f = lam / (lam + 2.0 * g * dt)
    return tx * f, ty * f, txy * f


@nb.njit(cache=True)
def deviator_pass(n, kind, grad, p, s, dt, prm):
    """s_i of :func:`maxwell_deviator` over ``dt``, then (7), for every granular particle."""
    for i in range(n):
        if kind[i] != 0:
            continue
        lxx, lxy, lyx, lyy = grad[i, 0], grad[i, 1], grad[i, 2], grad[i, 3]
        sxx, syy, sxy = maxwell_deviator(s[i, 0], s[i, 1], s[i, 2], lxx, lxy, lyx, lyy, p[i],
                                         prm.c0, prm.eta, prm.g, dt)
        sxx, syy, sxy = ys.relax(sxx, syy, sxy, p[i], prm.alpha, prm.kc, prm.eta, prm.n_i1)
        s[i, 0] = sxx
        s[i, 1] = syy
        s[i, 2] = sxy


class Maxwell(StressModel):
    """``material.model = "hypoplastic"`` with ``material.deviator = "maxwell"``."""

    name = "hypoplastic (maxwell)"
    update = "s by the Maxwell form of the hypoplastic law (4), (7)"
    KEYS = {**HYPO_KEYS, **ys.KEYS, **elastic.KEYS}
    uses = ("material.c0", "material.deviator") + ys.USES + elastic.USES
    holds_shear = True

    @classmethod
    def accepts(cls, cfg) -> bool:
        return cfg.material.deviator == "maxwell"

    def params(self, cfg) -> Params:
        mat = cfg.material
        alpha, kc = ys.dp_constants(mat.phi_deg, mat.cohesion)
        return Params(mat.c0, mat.eta, elastic.shear_modulus(cfg), alpha, kc,
                      ys.n_invariant(cfg))

    def wave_speed(self) -> float:
        return elastic.wave_speed(self.cfg)

    def deviator(self, st) -> None:
        p = st.parts
        deviator_pass(p.n, p.kind, p.grad, p.p, p.s, st.dt, self.prm)
