"""The paper's combined kernel: (13) for interpolation (density), (14) for gradients.

Both have compact support r <= h (q = r/h <= 1).  The constants are selectable:

- ``"normalised"``: C_f = 1/h^2 and C_g = 10/(pi h^2), so each kernel integrates to 1 in 2-D;
- ``"paper"``: C_f = 10/(3 pi h^2) and C_g = 22/(pi h^2) as printed (integrals 10/(3 pi)
  ~ 1.061 and 2.2).

All functions here are pure and compiled with numba; see docs/model.md, section "Kernels".
"""
from __future__ import annotations

import math
from enum import IntEnum

import numba as nb

class GradientKernel(IntEnum):
    """Kernel of the gradients (``sph.gradient_kernel``): the paper's (14), or the derivative
    of the interpolation kernel (13)."""

    PAPER = 0
    INTERPOLATION = 1


#: a = 4 - 12/pi of (13).
A_F = 4.0 - 12.0 / math.pi


def kernel_constants(h: float, variant: str) -> tuple[float, float]:
    """Return ``(C_f, C_g)``, the prefactors of kernels (13) and (14).

    Parameters
    ----------
    h : float
        Smoothing length (support radius), m.
    variant : {"normalised", "paper"}
        Which constants to use.

    Returns
    -------
    tuple of float
        Prefactors in 1/m^2.
    """
    if variant == "normalised":
        return 1.0 / h**2, 10.0 / (math.pi * h**2)
    if variant == "paper":
        return 10.0 / (3.0 * math.pi * h**2), 22.0 / (math.pi * h**2)
    raise ValueError(f"unknown kernel variant {variant!r}")


@nb.njit(cache=True, fastmath=False, inline="always")
def w_f(r, h, cf):
    """Interpolation kernel (13): C_f (1 - q^2)^2 (1 - a q^2) for q = r/h <= 1, else 0."""
    q = r / h
    if q >= 1.0:
        return 0.0
    q2 = q * q
    t = 1.0 - q2
    return cf * t * t * (1.0 - A_F * q2)


@nb.njit(cache=True, fastmath=False, inline="always")
def dw_g(r, h, cg):
    """Radial derivative of the gradient kernel (14): d/dr [C_g (1 - q)^3] = -3 C_g (1 - q)^2 / h."""
    q = r / h
    if q >= 1.0:
        return 0.0
    t = 1.0 - q
    return -3.0 * cg * t * t / h


@nb.njit(cache=True, fastmath=False, inline="always")
def w_g(r, h, cg):
    """Gradient kernel (14) itself: C_g (1 - q)^3 for q <= 1, else 0."""
    q = r / h
    if q >= 1.0:
        return 0.0
    t = 1.0 - q
    return cg * t * t * t


@nb.njit(cache=True, fastmath=False, inline="always")
def dw_f(r, h, cf):
    """Radial derivative of the interpolation kernel (13):
    dW_f/dr = (C_f/h) [-4q(1 - q^2)(1 - a q^2) - 2 a q (1 - q^2)^2]."""
    q = r / h
    if q >= 1.0:
        return 0.0
    t = 1.0 - q * q
    return cf / h * (-4.0 * q * t * (1.0 - A_F * q * q) - 2.0 * A_F * q * t * t)


@nb.njit(cache=True, fastmath=False, inline="always")
def w_f_q2(q2, cf):
    """Interpolation kernel (13) from q^2 = r^2/h^2 < 1 alone: C_f (1 - q^2)^2 (1 - a q^2)."""
    t = 1.0 - q2
    return cf * t * t * (1.0 - A_F * q2)


@nb.njit(cache=True, fastmath=False, inline="always")
def fw_f_q2(q2, cf_h2):
    """W_f'(r)/r of (13) from q^2 = r^2/h^2 < 1 alone, with ``cf_h2`` = C_f/h^2:
    (C_f/h^2) [-4 (1 - q^2)(1 - a q^2) - 2 a (1 - q^2)^2], the derivative over r with q/r = 1/h
    taken out, so that neither a square root nor a division is needed."""
    t = 1.0 - q2
    return cf_h2 * (-4.0 * t * (1.0 - A_F * q2) - 2.0 * A_F * t * t)


@nb.njit(cache=True, fastmath=False, inline="always")
def dw(r, h, c, form):
    """Radial derivative of the gradient kernel ``form`` (:class:`GradientKernel`)."""
    if form == GradientKernel.PAPER:
        return dw_g(r, h, c)
    return dw_f(r, h, c)
