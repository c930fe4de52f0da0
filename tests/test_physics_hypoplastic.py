"""The stationary hypoplastic deviator (4)/(17) in its three forms."""
import math

import numpy as np
import pytest

from psph.physics.hypoplastic import Form, hypoplastic_deviator

# Worked by hand: P = 1000 Pa, eps = (-0.2, 0.1, 0.3) 1/s -> I1 = -0.1,
# e = (-0.15, 0.15, 0.3), e:e = 0.225; c0 = 0.1 -> 4 c0 P^2 = 4e5.
P, EPS, E, S_OLD = 1000.0, (-0.2, 0.1, 0.3), np.array([-0.15, 0.15, 0.3]), (10.0, -10.0, 5.0)


def test_explicit_and_paper_deviator_by_hand():
    # s_old:e = 10(-0.15) - 10(0.15) + 2(5)(0.3) = 0, so the denominator is -P I1 + eta = 100.0001
    lam = 4e5 / 100.0001
    s = hypoplastic_deviator(*S_OLD, *EPS, P, 0.1, 1e-4, Form.EXPLICIT, 0.0)
    np.testing.assert_allclose(s, lam * E, rtol=1e-12)
    s = hypoplastic_deviator(*S_OLD, *EPS, P, 0.1, 1e-4, Form.PAPER, 0.0)
    np.testing.assert_allclose(s, -lam * E, rtol=1e-12)   # as printed: s:e < 0


def test_implicit_deviator_solves_equation_4():
    s = np.array(hypoplastic_deviator(*S_OLD, *EPS, P, 0.1, 1e-4, Form.IMPLICIT, 0.0))
    # independent: positive root of 0.225 lam^2 + 100.0001 lam - 4e5 = 0
    lam = max(np.roots([0.225, 100.0001, -4e5]).real)
    np.testing.assert_allclose(s, lam * E, rtol=1e-12)
    assert lam == pytest.approx((math.sqrt(100.0001 ** 2 + 0.9 * 4e5) - 100.0001) / 0.45, rel=1e-12)
    assert lam == pytest.approx(1129.50, abs=0.01)
    se = s[0] * E[0] + s[1] * E[1] + 2 * s[2] * E[2]
    assert se > 0   # dissipative
    # fixed point of (4) with |P I1|: s = c0 4P^2 / (s:e + P|I1| + eta) e
    np.testing.assert_allclose(s, 4e5 / (se + 100.0001) * E, rtol=1e-12)


def test_implicit_deviator_exists_in_pure_shear():
    # I1 = 0: the printed fixed point has no real root; the implicit one gives sqrt(J2) = sqrt(2 c0) P
    s = hypoplastic_deviator(0.0, 0.0, 0.0, 0.0, 0.0, 0.5, P, 0.1, 1e-12, Form.IMPLICIT, 0.0)
    j2 = 0.5 * (s[0] ** 2 + s[1] ** 2) + s[2] ** 2
    assert math.sqrt(j2) == pytest.approx(math.sqrt(0.2) * P, rel=1e-9)


def test_viscosity_ceiling():
    s = hypoplastic_deviator(0.0, 0.0, 0.0, 0.0, 0.0, 1e-6, P, 0.1, 1e-4, Form.IMPLICIT, 50.0)
    assert s[2] == pytest.approx(50.0 * 1e-6)
