"""The Maxwell form of (4) (D18)."""
import numpy as np
import pytest

from psph.physics.hypoplastic import Form, hypoplastic_deviator, stationary_lambda
from psph.physics.maxwell import maxwell_deviator

P = 1000.0


def test_maxwell_deviator_relaxes_to_the_stationary_value():
    # constant simple shear L_xy = 2/s: s -> lambda e, the implicit root of (4)
    g, dt, gd = 3.2e5, 1e-5, 2.0
    s = (0.0, 0.0, 0.0)
    for _ in range(20000):
        s = maxwell_deviator(*s, 0.0, gd, 0.0, 0.0, P, 0.1, 1e-4, g, dt)
    lam = stationary_lambda(0.0, 0.0, 0.5 * gd, 0.0, P, 0.1, 1e-4)
    ref = hypoplastic_deviator(0.0, 0.0, 0.0, 0.0, 0.0, 0.5 * gd, P, 0.1, 1e-4, Form.IMPLICIT, 0.0)
    np.testing.assert_allclose(ref, [0.0, 0.0, lam * 0.5 * gd], rtol=1e-12)
    # the Jaumann spin adds normal-stress differences: steady s_xx = lambda gd s_xy / (2G)
    eps = lam * gd / (2 * g)
    np.testing.assert_allclose(s, ref, rtol=0, atol=1.01 * eps * ref[2])
    assert s[0] > 0 > s[1] and abs(s[0]) == pytest.approx(eps * ref[2], rel=1e-3)


def test_maxwell_deviator_holds_static_shear():
    # no strain rate: the deviator decays only on the Maxwell time lambda/(2G), lambda =
    # 4 c0 P^2 / eta at rest, so over 1 s it is kept to 2e-4, where (4) itself gives 0
    g, dt = 3.2e5, 1e-3
    s0 = (300.0, -300.0, 100.0)
    s = s0
    for _ in range(1000):
        s = maxwell_deviator(*s, 0.0, 0.0, 0.0, 0.0, P, 0.1, 1e-4, g, dt)
    lam = 4 * 0.1 * P * P / 1e-4
    np.testing.assert_allclose(s, np.array(s0) * (lam / (lam + 2 * g * dt)) ** 1000, rtol=1e-9)
    assert s[2] > 0.9998 * s0[2]
    assert hypoplastic_deviator(*s0, 0.0, 0.0, 0.0, P, 0.1, 1e-4, Form.IMPLICIT, 0.0) == (0.0, 0.0, 0.0)


def test_maxwell_deviator_is_stable_for_any_step():
    # a step far beyond the relaxation time lands on lambda e without overshoot
    g, gd = 3.2e5, 2.0
    lam = stationary_lambda(0.0, 0.0, 0.5 * gd, 0.0, P, 0.1, 1e-4)
    for dt in (1e-3, 1.0, 1e3):
        s = maxwell_deviator(0.0, 0.0, 0.0, 0.0, gd, 0.0, 0.0, P, 0.1, 1e-4, g, dt)
        assert 0.0 < s[2] <= lam * 0.5 * gd * (1 + 1e-12)
    assert maxwell_deviator(5.0, -5.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.1, 1e-4, g, 1e-5) == \
        (0.0, 0.0, 0.0)                                  # P = 0: no strength, no deviator
