"""The paper's combined kernel as a component: (13) for interpolation and density, and for
gradients either the derivative of (13) (the default, D4) or the paper's (14), with the
normalised or the printed constants (D3).  The kernel functions are :mod:`psph.kernels`."""
from __future__ import annotations

from typing import NamedTuple

from ..kernels import GradientKernel, kernel_constants
from ..keys import Key
from .component import Component

KEYS = {
    "sph.kernel": Key("normalised", str, "-",
                      "kernel constants: 'normalised' (1/h^2, 10/(pi h^2)) or 'paper' "
                      "(10/(3 pi h^2), 22/(pi h^2))", None, ("normalised", "paper")),
    "sph.gradient_kernel": Key("interpolation", str, "-",
                               "kernel of all gradients: the paper's (14), or the derivative "
                               "of the interpolation kernel (13)", None,
                               ("paper", "interpolation")),
}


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

    def params(self, cfg) -> Params:
        h = cfg.h
        cf, cg = kernel_constants(h, cfg.sph.kernel)
        form = GradientKernel[cfg.sph.gradient_kernel.upper()]
        if form == GradientKernel.INTERPOLATION:
            cg = cf
        return Params(h, cf, cg, int(form))
