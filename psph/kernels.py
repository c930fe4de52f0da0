"""The paper's combined kernel: (13) for interpolation (density), (14) for gradients; and
the Wendland C2 kernel (beyond the paper, D31) for both.

All have compact support r <= h (q = r/h <= 1).  The constants are selectable:

- ``"normalised"``: C_f = 1/h^2 and C_g = 10/(pi h^2), so each kernel integrates to 1 in 2-D;
- ``"paper"``: C_f = 10/(3 pi h^2) and C_g = 22/(pi h^2) as printed (integrals 10/(3 pi)
  ~ 1.061 and 2.2);
- ``"wendland_c2"``: W = C_w (1 - q)^4 (1 + 4q), C_w = 7/(pi h^2) (Wendland 1995, the 2-D
  normalisation), for interpolation and, by its derivative, for gradients.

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
    #: the Wendland C2 kernel and its derivative, for interpolation and gradients alike (D31)
    WENDLAND = 2


#: a = 4 - 12/pi of (13).
A_F = 4.0 - 12.0 / math.pi


def kernel_constants(h: float, variant: str) -> tuple[float, float]:
    """Return ``(C_f, C_g)``, the prefactors of kernels (13) and (14).

    Parameters
    ----------
    h : float
        Smoothing length (support radius), m.
    variant : {"normalised", "paper", "wendland_c2"}
        Which constants to use (the Wendland kernel's C_w twice).

    Returns
    -------
    tuple of float
        Prefactors in 1/m^2.
    """
    if variant == "normalised":
        return 1.0 / h**2, 10.0 / (math.pi * h**2)
    if variant == "paper":
        return 10.0 / (3.0 * math.pi * h**2), 22.0 / (math.pi * h**2)
    if variant == "wendland_c2":
        return 7.0 / (math.pi * h**2), 7.0 / (math.pi * h**2)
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
def w_wendland(r, h, cw):
    """Wendland C2 kernel (D31): C_w (1 - q)^4 (1 + 4q) for q = r/h <= 1, else 0."""
    q = r / h
    if q >= 1.0:
        return 0.0
    t = 1.0 - q
    return cw * t * t * t * t * (1.0 + 4.0 * q)


@nb.njit(cache=True, fastmath=False, inline="always")
def fw_wendland(r, h, cw):
    """W'(r)/r of the Wendland C2 kernel: -20 (C_w/h^2) (1 - q)^3 for q = r/h <= 1, else 0
    (dW/dr = -20 C_w q (1 - q)^3 / h, so no division by r is left)."""
    q = r / h
    if q >= 1.0:
        return 0.0
    t = 1.0 - q
    return -20.0 * cw / (h * h) * t * t * t


@nb.njit(cache=True, fastmath=False, inline="always")
def w_of(r, h, cf, form):
    """The interpolation kernel of the kernel ``form``: Wendland's for
    :attr:`GradientKernel.WENDLAND`, else (13)."""
    if form == GradientKernel.WENDLAND:
        return w_wendland(r, h, cf)
    return w_f(r, h, cf)


@nb.njit(cache=True, fastmath=False, inline="always")
def dw(r, h, c, form):
    """Radial derivative of the gradient kernel ``form`` (:class:`GradientKernel`)."""
    if form == GradientKernel.PAPER:
        return dw_g(r, h, c)
    if form == GradientKernel.WENDLAND:
        return fw_wendland(r, h, c) * r
    return dw_f(r, h, c)
