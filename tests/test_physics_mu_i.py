"""The mu(I) rheology (material.model = "mu_i", D23): the friction law and its limits, the shear
rate of simple shear, the cap at mu(I) P, and steady simple shear reaching the analytic
stress mu(I) P with the stress along the strain rate."""
import math

import numpy as np
import pytest

from psph.config import load
from psph.keys import ConfigError
from psph.physics import elastic, model_class
from psph.physics.mu_i import cap, friction, shear_rate

MU_S, MU_2, I0, DG, RHO_S = 0.38, 0.64, 0.279, 0.5e-3, 2650.0


def test_friction_rises_from_mu_s_to_mu_2():
    assert friction(0.0, MU_S, MU_2, I0) == MU_S
    assert friction(I0, MU_S, MU_2, I0) == pytest.approx(0.5 * (MU_S + MU_2))
    assert friction(1e9, MU_S, MU_2, I0) == pytest.approx(MU_2, rel=1e-8)
    i = np.linspace(0.0, 2.0, 50)
    assert np.all(np.diff([friction(v, MU_S, MU_2, I0) for v in i]) > 0)


def test_shear_rate_is_du_dy_in_simple_shear_and_ignores_rotation_and_volume():
    assert shear_rate(0.0, 3.0, 0.0, 0.0) == pytest.approx(3.0)      # u = 3 y
    assert shear_rate(0.0, 1.0, -1.0, 0.0) == 0.0                    # rigid rotation
    assert shear_rate(2.0, 0.0, 0.0, 2.0) == 0.0                     # isotropic expansion
    # pure shear exx = -eyy = 1 is simple shear at rate 2 turned by 45 deg
    assert shear_rate(1.0, 0.0, 0.0, -1.0) == pytest.approx(2.0)


def test_the_cap_is_mu_of_i_times_p_and_tension_carries_no_shear():
    p, gdot = 200.0, 50.0
    i_num = gdot * DG / math.sqrt(p / RHO_S)
    lim = friction(i_num, MU_S, MU_2, I0) * p
    sxx, syy, sxy = cap(30.0, -30.0, 400.0, p, gdot, MU_S, MU_2, I0, DG, RHO_S)
    assert math.sqrt(0.5 * (sxx ** 2 + syy ** 2) + sxy ** 2) == pytest.approx(lim)
    assert sxy / sxx == pytest.approx(400.0 / 30.0)                  # radial return
    # inside the cap the stress is elastic, untouched
    assert cap(1.0, -1.0, 5.0, p, gdot, MU_S, MU_2, I0, DG, RHO_S) == (1.0, -1.0, 5.0)
    assert cap(1.0, -1.0, 5.0, -10.0, gdot, MU_S, MU_2, I0, DG, RHO_S) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("gdot", [1.0, 30.0, 300.0])
def test_steady_simple_shear_reaches_the_mu_of_i_stress(gdot):
    # u = gdot y at pressure P: the elastic trial (Jaumann rate) and the cap, step after step,
    # end at sqrt(J2) = mu(I) P with the stress along the strain rate (s_xy > 0, s_xx ~ 0)
    cfg = load(None, ['material.model="mu_i"'])
    g = elastic.shear_modulus(cfg)
    p, dt = 300.0, 1e-6
    s = (0.0, 0.0, 0.0)
    for _ in range(20000):
        s = elastic.elastic_deviator(*s, 0.0, gdot, 0.0, 0.0, g, dt)
        s = cap(*s, p, gdot, MU_S, MU_2, I0, DG, RHO_S)
    i_num = gdot * DG / math.sqrt(p / RHO_S)
    mu = MU_S + (MU_2 - MU_S) * i_num / (I0 + i_num)
    q = math.sqrt(0.5 * (s[0] ** 2 + s[1] ** 2) + s[2] ** 2)
    assert q == pytest.approx(mu * p, rel=1e-12)
    assert s[2] / q > 0.999


def test_mu_i_is_a_stress_model_that_holds_shear_and_checks_its_keys():
    cfg = load(None, ['material.model="mu_i"'])
    assert model_class(cfg).name == "mu_i" and model_class(cfg).holds_shear
    with pytest.raises(ConfigError, match="material.mu_2"):
        load(None, ['material.model="mu_i"', "material.mu_2=0.3"])
