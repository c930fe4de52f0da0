"""The Drucker-Prager return with dilatancy (Bui et al. 2008, D16), and the friction the
model holds in steady simple shear."""
import math

import numpy as np
import pytest

from psph.config import load
from psph.physics.drucker_prager import DruckerPrager, deviator_pass, plastic_return
from psph.physics.yield_surface import dp_constants, relax

RHO0, B = 1722.5, 1722.5 * 20.0 ** 2
P = 1000.0


@pytest.mark.parametrize("psi", [5.0, 19.8])
def test_plastic_return_with_dilatancy_lands_on_the_surface(psi):
    alpha, kc = dp_constants(19.8, 0.0)
    apsi = dp_constants(psi, 0.0)[0]
    g, n = 3.2e5, 3.0
    trial = (-600.0, 600.0, 1200.0)
    q_tr = math.sqrt(0.5 * (trial[0] ** 2 + trial[1] ** 2) + trial[2] ** 2)
    sxx, syy, sxy, ded = plastic_return(*trial, P, alpha, kc, 1e-4, n, apsi, g, B)
    assert ded > 0.0                                    # dilatancy expands: e_d grows
    p_new = P + B * ded                                 # and so the pressure rises
    q = math.sqrt(0.5 * (sxx ** 2 + syy ** 2) + sxy ** 2)
    assert q == pytest.approx(n * alpha * p_new + kc, rel=1e-12)     # on the yield surface
    np.testing.assert_allclose(np.array((sxx, syy, sxy)) / sxy, [-0.5, 0.5, 1.0])
    dlam = (q_tr - q) / g                               # deviatoric plastic multiplier
    assert ded == pytest.approx(n * apsi * dlam, rel=1e-10)         # flow rule of g
    inside = (10.0, -10.0, 5.0)
    assert plastic_return(*inside, P, alpha, kc, 1e-4, n, apsi, g, B) == (*inside, 0.0)


def test_plastic_return_without_dilatancy_is_the_radial_relaxation():
    alpha, kc = dp_constants(19.8, 0.0)
    trial = (-600.0, 600.0, 1200.0)
    out = plastic_return(*trial, P, alpha, kc, 1e-4, 3.0, 0.0, 3.2e5, B)
    assert out == (*relax(*trial, P, alpha, kc, 1e-4, 3.0), 0.0)


def test_dilatancy_rate_matches_mohr_coulomb():
    # plane strain: volumetric over maximum engineering shear plastic rate = 3 alpha_psi,
    # which (8) makes close to sin(psi), the Mohr-Coulomb dilation ratio
    for psi in (5.0, 10.0, 20.0):
        a = dp_constants(psi, 0.0)[0]
        assert 3.0 * a == pytest.approx(math.sin(math.radians(psi)), rel=0.03)


def test_steady_simple_shear_holds_three_alpha_of_the_pressure():
    # the friction a sliding block's base mobilises (docs/validation.md section 7): sheared
    # at du/dy = 2/s under a fixed P, the elastic trial and the return (psi = 0) settle on
    # s_xx = s_yy = 0 (to O(s/G)) and s_xy = 3 alpha_phi P, so the ratio of shear to normal
    # stress on the planes of flow is 3 alpha_phi = 0.453 at phi = 28 deg, not sin(phi) =
    # 0.469 (that would need 3 alpha = sin phi) and not tan(phi)
    cfg = load(None, ['material.model="drucker_prager"', "material.phi_deg=28"])
    prm = DruckerPrager(cfg).prm
    pressure = 1000.0
    grad = np.array([[0.0, 2.0, 0.0, 0.0]])
    p = np.array([pressure])
    s = np.zeros((1, 3))
    for _ in range(20000):
        deviator_pass(1, np.zeros(1, np.int8), grad, p, s, np.zeros(1), 1e-5, prm)
    assert 3 * prm.alpha == pytest.approx(0.4531, abs=1e-4)
    assert s[0, 2] / (pressure - s[0, 1]) == pytest.approx(3 * prm.alpha, rel=1e-3)
    assert abs(s[0, 0]) < 2e-3 * pressure and s[0, 0] == pytest.approx(-s[0, 1])
