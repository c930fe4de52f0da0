"""Drucker-Prager constants (8) and relaxation (7)."""
import math

import numpy as np
import pytest

from psph.physics.yield_surface import dp_constants, relax



def test_dp_constants_values():
    a, k = dp_constants(28.0, 0.0)
    t = math.tan(math.radians(28.0))
    assert a == pytest.approx(t / math.sqrt(9 + 12 * t * t)) and k == 0.0
    assert a == pytest.approx(0.15105, abs=1e-5)
    _, k = dp_constants(30.0, 1000.0)
    assert k == pytest.approx(3000.0 / math.sqrt(9 + 12 * math.tan(math.radians(30)) ** 2))


P = 1000.0


@pytest.mark.parametrize("n_i1", [2.0, 3.0])
def test_relaxation(n_i1):
    alpha, kc = dp_constants(28.0, 0.0)
    lim = n_i1 * alpha * P
    s = relax(-600.0, 600.0, 1200.0, P, alpha, kc, 1e-4, n_i1)
    j2 = 0.5 * (s[0] ** 2 + s[1] ** 2) + s[2] ** 2
    assert math.sqrt(j2) <= lim and math.sqrt(j2) == pytest.approx(lim, rel=1e-9)
    np.testing.assert_allclose(np.array(s) / s[2], [-0.5, 0.5, 1.0])   # direction kept
    inside = (10.0, -10.0, 5.0)
    assert relax(*inside, P, alpha, kc, 1e-4, n_i1) == inside        # nothing done inside
    assert relax(1.0, -1.0, 0.5, 0.0, alpha, 0.0, 1e-4, n_i1) == (0.0, 0.0, 0.0)  # P = 0, c = 0
