"""The Jaumann-rate elastic trial shared by the Maxwell form and Drucker-Prager."""
import math

import numpy as np
import pytest

from psph.physics.elastic import elastic_deviator



def test_elastic_deviator_simple_shear():
    g, dt, gd = 3.2e5, 1e-5, 2.0          # L_xy = du/dy = 2/s
    s = elastic_deviator(0.0, 0.0, 0.0, 0.0, gd, 0.0, 0.0, g, dt)
    np.testing.assert_allclose(s, [0.0, 0.0, g * gd * dt], rtol=1e-12)   # s_xy = G gamma dt


def test_elastic_deviator_compression_is_deviatoric_only():
    g, dt = 3.2e5, 1e-5
    s = elastic_deviator(0.0, 0.0, 0.0, -1.0, 0.0, 0.0, -1.0, g, dt)    # isotropic: no deviator
    assert s == (0.0, 0.0, 0.0)
    s = elastic_deviator(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, g, dt)     # uniaxial in y
    np.testing.assert_allclose(s, [g * dt, -g * dt, 0.0], rtol=1e-12)


def test_jaumann_rate_rotates_with_the_material():
    # rigid rotation u = Omega (-y, x): L_xy = -Omega, L_yx = Omega, no strain
    om, a, theta, nsteps = 3.0, 100.0, 0.2, 20000
    dt = theta / om / nsteps
    s = (a, -a, 0.0)
    for _ in range(nsteps):
        s = elastic_deviator(*s, 0.0, -om, om, 0.0, 1e6, dt)
    np.testing.assert_allclose(s, [a * math.cos(2 * theta), -a * math.cos(2 * theta),
                                   a * math.sin(2 * theta)], rtol=1e-3, atol=1e-3 * a)
    # J2 is (to first order in dt) unchanged by a rotation
    assert 0.5 * (s[0] ** 2 + s[1] ** 2) + s[2] ** 2 == pytest.approx(a * a, rel=1e-3)
