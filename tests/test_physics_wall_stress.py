"""Walls that carry the grains' stress (psph.physics.wall_stress, D34): a boundary particle's
pressure is its granular neighbours' extrapolated hydrostatically, its deviator theirs at the
same ratio to it, its density and volume follow from it; with no grain near it carries
nothing; it never pulls."""
import numpy as np

import pytest

from psph.config import load
from psph.physics import yield_surface
from psph.physics.wall_stress import cohesive_shift, extrapolated_stress

RHO0, B, G = 1700.0, 1700.0 * 60.0 ** 2, 9.81


def rows_of(kind, x, reach):
    """CSR lists (every pair closer than ``reach``) and Shepard weights 1 - r/reach."""
    offsets, nbr, w = [0], [], []
    for i in range(len(x)):
        for j in range(len(x)):
            r = np.hypot(*(x[i] - x[j]))
            if j != i and r < reach:
                nbr.append(j)
                w.append(1.0 - r / reach)
        offsets.append(len(nbr))
    return np.array(offsets), np.array(nbr), np.array(w)


def test_a_wall_under_a_hydrostatic_layer_carries_its_continuation_and_nothing_alone():
    # grains at y = 0.5 ... 4.5 mm over x, a floor's particles at y = -0.5, -1.5 mm, and one
    # boundary particle far off; grains' P = rho g (top - y), rho = rho0 (1 + P/B)
    gx, gy = np.meshgrid(np.arange(6) * 1e-3, (np.arange(5) + 0.5) * 1e-3)
    wx, wy = np.meshgrid(np.arange(6) * 1e-3, np.array([-0.5, -1.5]) * 1e-3)
    x = np.vstack([np.column_stack([gx.ravel(), gy.ravel()]),
                   np.column_stack([wx.ravel(), wy.ravel()]), [[0.5, 0.5]]])
    n_g = gx.size
    kind = np.ones(len(x), np.int8)
    kind[:n_g] = 0
    top = 5e-3
    p = np.where(kind == 0, RHO0 * G * (top - x[:, 1]), 123.0)
    rho = RHO0 * (1.0 + p / B)
    rho[kind == 0] = RHO0           # the hydrostatic difference taken with rho_f = rho0 here
    m = np.full(len(x), RHO0 * 1e-6)
    vol = m / rho
    offsets, nbr, w = rows_of(kind, x, 2.6e-3)
    # a layer at a fixed stress ratio: s = (-0.2, 0.2, 0.3) P (a sheared K0-like state)
    ratio = np.array([-0.2, 0.2, 0.3])
    s = np.where(kind[:, None] == 0, ratio * p[:, None], 7.0)
    p_g, rho_g, s_g = p[:n_g].copy(), rho[:n_g].copy(), s[:n_g].copy()
    extrapolated_stress(len(x), kind, x, p, s, rho, vol, m, offsets, nbr, w,
                        (0.0, -G, RHO0, B, 0.0))
    wall = slice(n_g, len(x) - 1)
    np.testing.assert_allclose(p[wall], RHO0 * G * (top - x[wall, 1]), rtol=1e-12)
    # the wall's deviator keeps the grains' ratio at its own (higher) pressure
    np.testing.assert_allclose(s[wall], ratio * p[wall][:, None], rtol=1e-12)
    # so the wall passes more shear than the deepest grains hold (it lies deeper)
    assert np.all(s[wall, 2] > 0.3 * RHO0 * G * (top - 0.5e-3))
    np.testing.assert_allclose(rho[wall], RHO0 * (1.0 + p[wall] / B), rtol=1e-15)
    np.testing.assert_allclose(vol[wall], m[wall] / rho[wall], rtol=1e-15)
    assert p[-1] == 0.0 and rho[-1] == RHO0 and np.all(s[-1] == 0.0)
    # the grains' own state is read, never written
    np.testing.assert_array_equal(p[:n_g], p_g)
    np.testing.assert_array_equal(rho[:n_g], rho_g)
    np.testing.assert_array_equal(s[:n_g], s_g)
    # upside down (a roof over the grains), the continuation is a pull: clipped to 0
    p2 = np.where(kind == 0, 10.0, 0.0)
    rho2 = np.full(len(x), RHO0)
    s2 = np.where(kind[:, None] == 0, np.full(3, 3.0), 0.0)
    extrapolated_stress(len(x), kind, x, p2, s2, rho2, vol, m, offsets, nbr, w,
                        (0.0, +1e4, RHO0, B, 0.0))
    assert np.all(p2[wall] == 0.0) and np.all(s2[wall] == 0.0)


def test_grains_without_pressure_give_the_wall_no_deviator():
    # disconnected grains (P = 0, a deviator left over) over a floor particle: the wall
    # carries neither pressure (no weight above) nor shear
    x = np.array([[0.0, 0.5e-3], [1e-3, 0.5e-3], [0.5e-3, -0.5e-3]])
    kind = np.array([0, 0, 1], np.int8)
    p = np.zeros(3)
    s = np.array([[0.0, 0.0, 5.0], [0.0, 0.0, 5.0], [0.0, 0.0, 0.0]])
    rho = np.full(3, RHO0)
    m = np.full(3, RHO0 * 1e-6)
    vol = m / rho
    offsets, nbr, w = rows_of(kind, x, 2.6e-3)
    extrapolated_stress(3, kind, x, p, s, rho, vol, m, offsets, nbr, w, (0.0, 0.0, RHO0, B, 0.0))
    assert p[2] == 0.0 and np.all(s[2] == 0.0)


def test_a_cohesive_material_gives_the_wall_its_friction_with_the_cohesive_shift():
    # grains held by cohesion near a free face: P small, a deviator the cohesion carries; the
    # wall takes s_w = ((P_w + P_c) / (P_bar + P_c)) s_bar, bounded as P_bar -> 0 (a ratio
    # s/P alone grows without bound there: the cut of scripts/hard_cases.py blew up with it)
    cfg = load(None, ['material.model="drucker_prager"', "material.phi_deg=28",
                      "material.cohesion=500"])
    alpha, kc = yield_surface.dp_constants(28.0, 500.0)
    pc = cohesive_shift(cfg)
    assert pc == pytest.approx(kc / (yield_surface.n_invariant(cfg) * alpha), rel=1e-15)
    assert pc > 0.0 and cohesive_shift(load(None, [])) == 0.0
    x = np.array([[0.0, 0.5e-3], [1e-3, 0.5e-3], [0.5e-3, -0.5e-3]])
    kind = np.array([0, 0, 1], np.int8)
    x = np.array([[0.0, 0.5e-3], [1e-3, 0.5e-3], [0.5e-3, -0.5e-3]])
    kind = np.array([0, 0, 1], np.int8)
    offsets, nbr, w = rows_of(kind, x, 2.6e-3)

    def wall_shear(pg, shift):
        p = np.array([pg, pg, 0.0])
        s = np.array([[0.0, 0.0, 100.0], [0.0, 0.0, 100.0], [0.0, 0.0, 0.0]])
        rho = np.full(3, RHO0)
        m = np.full(3, RHO0 * 1e-6)
        extrapolated_stress(3, kind, x, p, s, rho, m / rho, m, offsets, nbr, w,
                            (0.0, -G, RHO0, B, shift))
        return p[2], s[2, 2]

    for pg in (0.0, 1e-9, 50.0):
        pw, sw = wall_shear(pg, pc)
        assert pw == pytest.approx(pg + RHO0 * G * 1e-3, rel=1e-12)
        assert sw == pytest.approx(100.0 * (pw + pc) / (pg + pc), rel=1e-12) and sw < 110.0
    # the ratio to P alone grows without bound as the grains' pressure vanishes
    assert wall_shear(1e-9, 0.0)[1] > 1e12
