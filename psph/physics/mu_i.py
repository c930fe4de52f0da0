"""The mu(I) rheology of Jop, Forterre & Pouliquen (2006) as an elasto-viscoplastic stress model
(beyond the paper, D23): a Jaumann-rate elastic trial, then the deviator capped at
sqrt(J2) = mu(I) P, with mu(I) = mu_s + (mu_2 - mu_s) I / (I_0 + I) and the inertial number
I = |gamma_dot| d_g / sqrt(P / rho_s).  Below mu_s P the material is elastic, so a deposit holds
(the regularisation at I -> 0; the route of Dunatunga & Kamrin 2015).  docs/model.md, "Third
stress model"."""
from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from ..fields import NO_FIELD
from ..keys import Key, positive
from . import elastic
from .component import StressModel, fail

KEYS = {
    "material.mu_s": Key(0.38, float, "-",
                         "mu(I): static friction coefficient mu_s (Jop et al. 2006's glass "
                         "beads: tan 20.9 deg)", positive),
    "material.mu_2": Key(0.64, float, "-",
                         "mu(I): friction coefficient mu_2 reached as I -> infinity (tan 32.76 "
                         "deg)", positive),
    "material.i0": Key(0.279, float, "-", "mu(I): inertial number scale I_0", positive),
    "material.grain_d": Key(0.5e-3, float, "m",
                            "mu(I): grain diameter d_g of the inertial number (the grains', not "
                            "the particles' sph.d)", positive),
}


class Params(NamedTuple):
    """Constants of the mu(I) pass; the friction constants are tables by material index
    (0: the scene's [material]; k: the k-th [[body]] with a material of its own)."""

    g: float
    mu_s: np.ndarray
    mu_2: np.ndarray
    i0: np.ndarray
    grain_d: np.ndarray
    rho_s: float


@nb.njit(cache=True, inline="always")
def friction(i_num, mu_s, mu_2, i0):
    """mu(I) = mu_s + (mu_2 - mu_s) I / (I_0 + I) (Jop et al. 2006)."""
    return mu_s + (mu_2 - mu_s) * i_num / (i0 + i_num)


@nb.njit(cache=True, inline="always")
def shear_rate(lxx, lxy, lyx, lyy):
    """|gamma_dot| = sqrt(2 e:e) of the in-plane deviatoric strain rate e; du/dy in simple
    shear."""
    i1 = lxx + lyy
    exx = lxx - 0.5 * i1
    eyy = lyy - 0.5 * i1
    exy = 0.5 * (lxy + lyx)
    return math.sqrt(2.0 * (exx * exx + eyy * eyy + 2.0 * exy * exy))


@nb.njit(cache=True, inline="always")
def cap(sxx, syy, sxy, p, gdot, mu_s, mu_2, i0, grain_d, rho_s):
    """The trial deviator capped at sqrt(J2) = mu(I) P (radially); zero where P <= 0 (no
    tension, no cohesion).  I = gdot d_g / sqrt(P / rho_s)."""
    if p <= 0.0:
        return 0.0, 0.0, 0.0
    q = math.sqrt(0.5 * (sxx * sxx + syy * syy) + sxy * sxy)
    i_num = gdot * grain_d / math.sqrt(p / rho_s)
    lim = friction(i_num, mu_s, mu_2, i0) * p
    if q > lim:
        r = lim / q
        return sxx * r, syy * r, sxy * r
    return sxx, syy, sxy


@nb.njit(cache=True)
def deviator_pass(n, kind, grad, p, s, dt, prm, mat):
    """Elastic trial over ``dt`` and the mu(I) cap for every granular particle held, with
    the friction of its material ``mat[i]`` (a zero-length ``mat``: the scene's for all)."""
    own = len(mat) > 0
    for i in range(n):
        if kind[i] != 0:
            continue
        k = int(mat[i]) if own else 0
        lxx, lxy, lyx, lyy = grad[i, 0], grad[i, 1], grad[i, 2], grad[i, 3]
        sxx, syy, sxy = elastic.elastic_deviator(s[i, 0], s[i, 1], s[i, 2], lxx, lxy, lyx,
                                                 lyy, prm.g, dt)
        gdot = shear_rate(lxx, lxy, lyx, lyy)
        sxx, syy, sxy = cap(sxx, syy, sxy, p[i], gdot, prm.mu_s[k], prm.mu_2[k], prm.i0[k],
                            prm.grain_d[k], prm.rho_s)
        s[i, 0] = sxx
        s[i, 1] = syy
        s[i, 2] = sxy


class MuI(StressModel):
    """``material.model = "mu_i"``."""

    name = "mu_i"
    update = "s: the Jaumann elastic trial capped at mu(I) P (D23)"
    KEYS = {**KEYS}
    uses = tuple(KEYS) + ("material.rho_s",) + elastic.USES
    holds_shear = True

    def __init__(self, cfg):
        super().__init__(cfg)
        self._own = any(b.material for b in cfg.bodies)
        self.reads = ("mat",) if self._own else ()

    @classmethod
    def check(cls, cfg, source: str) -> None:
        mat = cfg.material
        if mat.mu_2 <= mat.mu_s:
            fail(source, "material.mu_2", mat.mu_2,
                 f"must exceed material.mu_s = {mat.mu_s!r} (mu(I) rises with I)")

    def params(self, cfg) -> Params:
        mat = cfg.material
        rows = [{"mu_s": mat.mu_s, "mu_2": mat.mu_2, "i0": mat.i0, "grain_d": mat.grain_d}]
        rows += [{**rows[0], **dict(b.material)} for b in cfg.bodies if b.material]
        table = {k: np.array([r[k] for r in rows]) for k in rows[0]}
        return Params(elastic.shear_modulus(cfg), table["mu_s"], table["mu_2"], table["i0"],
                      table["grain_d"], mat.rho_s)

    def needs(self) -> tuple[str, ...]:
        """The deviator, and each particle's material where a body has its own."""
        return self.fields + (("mat",) if self._own else ())

    def wave_speed(self) -> float:
        return elastic.wave_speed(self.cfg)

    def deviator(self, st) -> None:
        p = st.parts
        deviator_pass(p.n, p.kind, p.grad, p.p, p.s, st.dt, self.prm,
                      p.mat if self._own else NO_FIELD)
