"""Kernels (13) and (14): normalisation and first moments, normalised and paper constants."""
import math

import numpy as np
import pytest

from psph.kernels import dw_f, dw_g, kernel_constants, w_f, w_g

H = 1.3


def radial_integral(fn, n=200001):
    r = np.linspace(0.0, H, n)
    vals = np.array([fn(float(x)) for x in r])
    return np.trapezoid(vals, r) if hasattr(np, "trapezoid") else np.trapz(vals, r)


@pytest.mark.parametrize("variant, int_f, int_g", [
    ("normalised", 1.0, 1.0),
    ("paper", 10.0 / (3.0 * math.pi), 2.2),
])
def test_zeroth_moment(variant, int_f, int_g):
    cf, cg = kernel_constants(H, variant)
    got_f = radial_integral(lambda r: 2 * math.pi * r * w_f(r, H, cf))
    got_g = radial_integral(lambda r: 2 * math.pi * r * w_g(r, H, cg))
    assert got_f == pytest.approx(int_f, rel=1e-6)
    assert got_g == pytest.approx(int_g, rel=1e-6)


@pytest.mark.parametrize("variant, m_f, m_g", [
    ("normalised", 1.0, 1.0),
    ("paper", 10.0 / (3.0 * math.pi), 2.2),
])
def test_first_moment_of_gradient(variant, m_f, m_g):
    # int x_a dW/dx_b dA = -delta_ab int W dA; in 2-D the xx entry is
    # int (x^2/r) W'(r) dA = pi int r^2 W'(r) dr
    cf, cg = kernel_constants(H, variant)
    got_f = radial_integral(lambda r: math.pi * r * r * dw_f(r, H, cf))
    got_g = radial_integral(lambda r: math.pi * r * r * dw_g(r, H, cg))
    assert got_f == pytest.approx(-m_f, rel=1e-5)
    assert got_g == pytest.approx(-m_g, rel=1e-5)


def test_support_and_derivatives():
    cf, cg = kernel_constants(H, "normalised")
    assert w_f(H, H, cf) == 0.0 and w_g(1.01 * H, H, cg) == 0.0
    eps = 1e-7
    for r in (0.2, 0.7, 1.1):
        num_f = (w_f(r + eps, H, cf) - w_f(r - eps, H, cf)) / (2 * eps)
        num_g = (w_g(r + eps, H, cg) - w_g(r - eps, H, cg)) / (2 * eps)
        assert dw_f(r, H, cf) == pytest.approx(num_f, rel=1e-6)
        assert dw_g(r, H, cg) == pytest.approx(num_g, rel=1e-6)
    # (14)'s slope does not vanish at the origin (no pairing); (13)'s does
    assert dw_g(0.0, H, cg) < 0 and dw_f(0.0, H, cf) == 0.0


def test_the_q_squared_forms_are_the_kernel_and_its_derivative_over_r():
    # the pair pass evaluates W_f and W_f'/r from q^2 alone (no square root, no division)
    from psph.kernels import fw_f_q2, w_f_q2
    h = 1.1e-3
    cf, _ = kernel_constants(h, "normalised")
    for r in np.linspace(0.01, 0.999, 40) * h:
        q2 = (r / h) ** 2
        assert w_f_q2(q2, cf) == pytest.approx(w_f(r, h, cf), rel=1e-12, abs=1e-12 * cf)
        assert fw_f_q2(q2, cf / h ** 2) == pytest.approx(dw_f(r, h, cf) / r, rel=1e-12,
                                                         abs=1e-12 * cf / h ** 2)
