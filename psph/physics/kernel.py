"""The kernel as a component: the paper's combined kernel, (13) for interpolation and
density, and for gradients either the derivative of (13) (the default, D4) or the paper's
(14), with the normalised or the printed constants (D3); or the Wendland C2 kernel and its
derivative (D31).  The kernel functions are :mod:`psph.kernels`."""
from __future__ import annotations

from typing import NamedTuple

from ..kernels import GradientKernel, kernel_constants
from ..keys import Key
from .component import Component, fail

KEYS = {
    "sph.kernel": Key("normalised", str, "-",
                      "kernel: the paper's combined kernel with the constants 'normalised' "
                      "(1/h^2, 10/(pi h^2)) or 'paper' (10/(3 pi h^2), 22/(pi h^2)), or "
                      "'wendland_c2', the Wendland C2 kernel 7/(pi h^2) (1 - q)^4 (1 + 4q) "
                      "for interpolation and gradients (D31; with sph.h_over_d about 2.6, "
                      "18 neighbours on the lattice)", None,
                      ("normalised", "paper", "wendland_c2")),
    "sph.gradient_kernel": Key("interpolation", str, "-",
                               "kernel of all gradients: the paper's (14), or the derivative "
                               "of the interpolation kernel (13)", None,
                               ("paper", "interpolation")),
}


#: The shortest support (in d) that Wendland's kernel takes: inside 2 d it sees the lattice's
#: first two shells, 12 neighbours (at 2.6 d, the full-stress scheme's, the third too: 18).
WENDLAND_MIN_H = 2.0


class Params(NamedTuple):
    """Support radius h and the prefactors of the interpolation and gradient kernels."""

    h: float
    cf: float
    cg: float
    gradient: int


class CombinedKernel(Component):
    """The kernel pair (13)/(14) of support h = a_s d."""

    name = "combined kernel"
    KEYS = KEYS
    uses = tuple(KEYS)

    @classmethod
    def check(cls, cfg, source: str) -> None:
        if cfg.sph.kernel == "wendland_c2" and cfg.sph.gradient_kernel != "interpolation":
            fail(source, "sph.gradient_kernel", cfg.sph.gradient_kernel,
                 "the Wendland kernel's gradients are its own derivative: use 'interpolation'")
        if cfg.sph.kernel == "wendland_c2" and cfg.sph.h_over_d < WENDLAND_MIN_H:
            fail(source, "sph.h_over_d", cfg.sph.h_over_d,
                 f"the Wendland kernel needs a support of at least {WENDLAND_MIN_H:g} d "
                 "(twelve neighbours on the lattice; the full-stress scheme's is 2.6 d)")
        if cfg.sph.kernel == "wendland_c2" and cfg.sph.density == "summation":
            fail(source, "sph.density", cfg.sph.density,
                 "the Wendland kernel runs with the continuity equation only: use "
                 "'continuity'")

    def params(self, cfg) -> Params:
        h = cfg.h
        cf, cg = kernel_constants(h, cfg.sph.kernel)
        form = kernel_form(cfg)
        if form == GradientKernel.INTERPOLATION:
            cg = cf
        return Params(h, cf, cg, int(form))


def kernel_form(cfg) -> GradientKernel:
    """The kernel of the gradients (and, for Wendland's, of interpolation too) that ``cfg``
    chooses."""
    if cfg.sph.kernel == "wendland_c2":
        return GradientKernel.WENDLAND
    return GradientKernel[cfg.sph.gradient_kernel.upper()]
