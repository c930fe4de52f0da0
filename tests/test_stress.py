"""Equation of state (5), hypoplastic deviator (4)/(17), Drucker-Prager (7)-(8)."""
import math

import numpy as np
import pytest

from psph.stress import (DEVIATOR_CODES, dp_constants, hypoplastic_deviator, plastic_return,
                         pressure, relax)

RHO0, B = 1722.5, 1722.5 * 20.0 ** 2


def test_eos_both_branches():
    assert pressure(RHO0 * 1.01, RHO0, B, 0.0) == pytest.approx(B * 0.01)
    assert pressure(RHO0, RHO0, B, 0.0) == 0.0
    assert pressure(RHO0 * 0.9, RHO0, B, 0.0) == 0.0


def test_eos_plastic_dilation_raises_pressure():
    # a plastically dilated particle (e_d > 0) is elastically compressed at rho0 already
    assert pressure(RHO0, RHO0, B, 0.02) == pytest.approx(B * 0.02)
    assert pressure(RHO0 * 0.99, RHO0, B, 0.02) == pytest.approx(B * 0.01)
    assert pressure(RHO0 * 0.97, RHO0, B, 0.02) == 0.0


def test_dp_constants_values():
    a, k = dp_constants(28.0, 0.0)
    t = math.tan(math.radians(28.0))
    assert a == pytest.approx(t / math.sqrt(9 + 12 * t * t)) and k == 0.0
    assert a == pytest.approx(0.15105, abs=1e-5)
    _, k = dp_constants(30.0, 1000.0)
    assert k == pytest.approx(3000.0 / math.sqrt(9 + 12 * math.tan(math.radians(30)) ** 2))


# Worked by hand: P = 1000 Pa, eps = (-0.2, 0.1, 0.3) 1/s -> I1 = -0.1,
# e = (-0.15, 0.15, 0.3), e:e = 0.225; c0 = 0.1 -> 4 c0 P^2 = 4e5.
P, EPS, E, S_OLD = 1000.0, (-0.2, 0.1, 0.3), np.array([-0.15, 0.15, 0.3]), (10.0, -10.0, 5.0)


def test_explicit_and_paper_deviator_by_hand():
    # s_old:e = 10(-0.15) - 10(0.15) + 2(5)(0.3) = 0, so the denominator is -P I1 + eta = 100.0001
    lam = 4e5 / 100.0001
    s = hypoplastic_deviator(*S_OLD, *EPS, P, 0.1, 1e-4, DEVIATOR_CODES["explicit"], 0.0)
    np.testing.assert_allclose(s, lam * E, rtol=1e-12)
    s = hypoplastic_deviator(*S_OLD, *EPS, P, 0.1, 1e-4, DEVIATOR_CODES["paper"], 0.0)
    np.testing.assert_allclose(s, -lam * E, rtol=1e-12)   # as printed: s:e < 0


def test_implicit_deviator_solves_equation_4():
    s = np.array(hypoplastic_deviator(*S_OLD, *EPS, P, 0.1, 1e-4, DEVIATOR_CODES["implicit"], 0.0))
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
    s = hypoplastic_deviator(0.0, 0.0, 0.0, 0.0, 0.0, 0.5, P, 0.1, 1e-12, 0, 0.0)
    j2 = 0.5 * (s[0] ** 2 + s[1] ** 2) + s[2] ** 2
    assert math.sqrt(j2) == pytest.approx(math.sqrt(0.2) * P, rel=1e-9)


def test_viscosity_ceiling():
    s = hypoplastic_deviator(0.0, 0.0, 0.0, 0.0, 0.0, 1e-6, P, 0.1, 1e-4, 0, 50.0)
    assert s[2] == pytest.approx(50.0 * 1e-6)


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


# ------------------------------------------------------------- Drucker-Prager (Bui et al. 2008)
from psph.stress import elastic_deviator  # noqa: E402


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


# ------------------------------------------------------------- Maxwell form of (4) (D18)
from psph.stress import maxwell_deviator, stationary_lambda  # noqa: E402


def test_maxwell_deviator_relaxes_to_the_stationary_value():
    # constant simple shear L_xy = 2/s: s -> lambda e, the implicit root of (4)
    g, dt, gd = 3.2e5, 1e-5, 2.0
    s = (0.0, 0.0, 0.0)
    for _ in range(20000):
        s = maxwell_deviator(*s, 0.0, gd, 0.0, 0.0, P, 0.1, 1e-4, g, dt)
    lam = stationary_lambda(0.0, 0.0, 0.5 * gd, 0.0, P, 0.1, 1e-4)
    ref = hypoplastic_deviator(0.0, 0.0, 0.0, 0.0, 0.0, 0.5 * gd, P, 0.1, 1e-4, 0, 0.0)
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
    assert hypoplastic_deviator(*s0, 0.0, 0.0, 0.0, P, 0.1, 1e-4, 0, 0.0) == (0.0, 0.0, 0.0)


def test_maxwell_deviator_is_stable_for_any_step():
    # a step far beyond the relaxation time lands on lambda e without overshoot
    g, gd = 3.2e5, 2.0
    lam = stationary_lambda(0.0, 0.0, 0.5 * gd, 0.0, P, 0.1, 1e-4)
    for dt in (1e-3, 1.0, 1e3):
        s = maxwell_deviator(0.0, 0.0, 0.0, 0.0, gd, 0.0, 0.0, P, 0.1, 1e-4, g, dt)
        assert 0.0 < s[2] <= lam * 0.5 * gd * (1 + 1e-12)
    assert maxwell_deviator(5.0, -5.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.1, 1e-4, g, 1e-5) == \
        (0.0, 0.0, 0.0)                                  # P = 0: no strength, no deviator
