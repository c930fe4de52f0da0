"""Kernels (13) and (14): normalisation and first moments, normalised and paper constants."""
import math

import numpy as np
import pytest

from psph.kernels import (GradientKernel, dw, dw_f, dw_g, fw_wendland, kernel_constants, w_f, w_g,
                          w_of, w_wendland)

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


def test_the_wendland_kernel_integrates_to_one_and_its_derivative_is_its_own():
    # D31: W = 7/(pi h^2) (1 - q)^4 (1 + 4q) integrates to 1 in 2-D; W'/r is the derivative
    # of W over r (central differences), and the gradient's first moment is -1
    cw, cg = kernel_constants(H, "wendland_c2")
    assert cg == cw
    assert radial_integral(lambda r: 2 * math.pi * r * w_wendland(r, H, cw)) == \
        pytest.approx(1.0, rel=1e-6)
    m1 = radial_integral(lambda r: math.pi * r * r * r * fw_wendland(r, H, cw))
    assert m1 == pytest.approx(-1.0, rel=1e-6)
    for r in (0.1 * H, 0.5 * H, 0.9 * H):
        e = 1e-6 * H
        fd = (w_wendland(r + e, H, cw) - w_wendland(r - e, H, cw)) / (2 * e)
        assert fw_wendland(r, H, cw) * r == pytest.approx(fd, rel=1e-6)
        assert dw(r, H, cw, GradientKernel.WENDLAND) == pytest.approx(fd, rel=1e-6)
        assert w_of(r, H, cw, GradientKernel.WENDLAND) == w_wendland(r, H, cw)
    assert w_wendland(H, H, cw) == 0.0 and fw_wendland(1.01 * H, H, cw) == 0.0


def test_at_2_6_d_the_wendland_kernel_sees_18_neighbours_and_its_lattice_sum_is_its_integral():
    # the hexagonal lattice's shells at d, sqrt(3) d and 2 d lie inside 2.6 d, the next
    # (sqrt(7) d) outside: 18 neighbours; the lattice sum of W times a site's area is 1 to
    # 1 % (1.0067), so the calibrated mass (D3) is rho0 times the site's area to 1 %, where
    # (13) at 1.1 d puts 1.21 of it
    from psph.scene import lattice_kernel_sum, lattice_points
    d = 1.0
    h = 2.6 * d
    pts = lattice_points(15, 15, d, "hex")
    mid = pts[np.argmin(np.hypot(*(pts - pts.mean(axis=0)).T))]
    r = np.hypot(*(pts - mid).T)
    assert int(np.count_nonzero((r > 0) & (r < h))) == 18
    area = math.sqrt(3.0) / 2.0 * d * d
    cw, _ = kernel_constants(h, "wendland_c2")
    assert lattice_kernel_sum(h, d, cw, "hex", GradientKernel.WENDLAND) * area == \
        pytest.approx(1.0, abs=1e-2)
    cf, _ = kernel_constants(1.1 * d, "normalised")
    assert 1.0 / (lattice_kernel_sum(1.1 * d, d, cf, "hex") * area) == pytest.approx(1.21, abs=0.005)


def test_the_wendland_kernel_takes_its_own_gradients():
    from psph.config import load
    from psph.keys import ConfigError
    with pytest.raises(ConfigError, match="sph.gradient_kernel = 'paper': the Wendland"):
        load(None, ['sph.kernel="wendland_c2"', 'sph.gradient_kernel="paper"',
                    "sph.h_over_d=2.6", "scene.wall_layers=3"])


def settled_layer_stress(sets):
    """Median and quartiles of -sigma_yy / (rho g depth) over the grains deeper than 3 d of
    a periodic 2 cm layer settled on a flat floor (d = 2 mm, t_b = 4), one rank."""
    from psph.config import load
    from psph.driver import initial_share
    from psph.integrator import Simulation

    from conftest import serial_dist
    cfg = load(None, ["scene.length=0.04", "scene.height=0.02", 'scene.walls=["floor"]',
                      "scene.periodic_x=true", "sph.d=0.002", *sets])
    dist = serial_dist()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    while sim.tb < 4.0:
        sim.step()
    sim.refresh_derived()
    p = sim.parts
    g = p.owned("kind") == 0
    y, pr, rho, syy = p.owned("x")[g, 1], p.owned("p")[g], p.owned("rho")[g], p.owned("s")[g, 1]
    depth = y.max() + 0.001 - y
    deep = depth > 0.006
    r = (pr - syy)[deep] / (rho * cfg.scene.g * depth)[deep]
    return np.percentile(r, [25, 50, 75])


@pytest.mark.full
def test_a_layer_at_rest_carries_its_weight_with_the_wendland_kernel():
    # the hook's geostatic check (docs/journal.md): the paper's kernel at 1.1 d holds 0.757
    # of the weight above (the uncorrected gradient's lattice moment, 1.29); Wendland's at
    # 2.6 d 1.026, interquartile range 0.970-1.035 (D31)
    paper = 'sph.scheme="paper"'
    q1, med, q3 = settled_layer_stress([paper, 'sph.kernel="wendland_c2"', "sph.h_over_d=2.6",
                                        "scene.wall_layers=3"])
    assert 0.97 < med < 1.05 and q3 - q1 < 0.1
    assert settled_layer_stress([paper])[1] < 0.8
