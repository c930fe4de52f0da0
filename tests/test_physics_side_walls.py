"""Side-wall friction of a quasi-2-D channel (D20)."""
import numpy as np
import pytest

from psph.physics.side_walls import side_wall_friction


def test_side_wall_friction_opposes_motion_and_never_reverses_it():
    # D20: a_f = -min(2 tan(delta_w) P / (rho W), |u| / (2 dt)) u / |u|
    kind = np.array([0, 0, 0, 1], np.int8)
    v = np.array([[3.0, 4.0], [1e-4, 0.0], [0.0, 0.0], [1.0, 0.0]])
    rho = np.full(4, 1700.0)
    p = np.full(4, 500.0)
    acc = np.zeros((4, 2))
    coef, dt = 2.0 * np.tan(np.radians(20.0)) / 0.05, 1e-4
    side_wall_friction(4, kind, v, rho, p, coef, dt, acc)
    a0 = coef * 500.0 / 1700.0
    np.testing.assert_allclose(acc[0], [-0.6 * a0, -0.8 * a0], rtol=1e-12)
    # a slow grain is stopped, not thrown back: v^{n-1} + 2 dt a >= 0 along its motion
    assert acc[1, 0] == pytest.approx(-1e-4 / (2 * dt))
    assert 1e-4 + 2 * dt * acc[1, 0] == pytest.approx(0.0, abs=1e-15)
    assert np.all(acc[2:] == 0.0)                  # at rest, or a boundary particle
