"""A tilted floor (scene.slope_deg): gravity turned in the scene's frame, the height against
gravity in E_p, a Drucker-Prager block sliding down a slope steeper than phi against the analytic
acceleration with the model's simple-shear friction, and layers at rest on gentle slopes."""
import math

import h5py
import numpy as np
import pytest

from psph import operators as ops
from psph.config import load
from psph.diagnostics import Diagnostics
from psph.driver import initial_share, run
from psph.integrator import Simulation
from psph.io import complete_snapshots
from psph.neighbours import lists
from psph.particles import arrays

from conftest import serial_dist

import bagnold
import block_slide


@pytest.mark.parametrize("theta", [0.0, 30.0, -20.0])
def test_gravity_is_turned_by_the_slope(theta):
    cfg = load(None, [f"scene.slope_deg={theta}"])
    gx, gy = cfg.gravity
    assert math.hypot(gx, gy) == pytest.approx(cfg.scene.g)
    # downhill is +x for a positive slope
    assert gx == pytest.approx(cfg.scene.g * math.sin(math.radians(theta)))
    assert gy < 0
    # a grain with no neighbour accelerates with gravity alone
    x = np.array([[0.0, 0.0]])
    acc = np.zeros((1, 2))
    mp = ops.Momentum(0.01, False, 0.0, 20.0, 0.001, gy, gx)
    ops.acceleration(1, arrays(x=x, v=np.zeros((1, 2)), m=np.ones(1), rho=np.ones(1),
                            vol=np.ones(1), p=np.zeros(1), s=np.zeros((1, 3)),
                            kind=np.zeros(1, np.int8), minv=np.ones((1, 3))),
                     lists(np.zeros(2, np.int64), np.zeros(0, np.int64), np.zeros(0)), mp, acc)
    np.testing.assert_allclose(acc[0], [gx, gy])


def test_potential_energy_on_a_slope_is_the_height_against_gravity():
    cfg = load(None, ["sph.d=2.5e-3", "scene.slope_deg=20", 'scene.walls=["floor"]'])
    dist = serial_dist()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    diag = Diagnostics(sim)
    rec = diag.record()
    assert rec["Ep"] == pytest.approx(1.0) and diag.my0 > 0
    # moving every grain 1 cm downhill lowers it by 1 cm x sin(theta)
    g = sim.parts.owned("kind") == 0
    m = sim.parts.owned("m")[g].sum()
    sim.parts.x[: sim.parts.n_owned][g, 0] += 0.01
    rec = diag.measure()
    assert rec["Ep"] == pytest.approx(1.0 - m * 0.01 * math.sin(math.radians(20)) / diag.my0)


@pytest.mark.full
def test_a_block_slides_down_a_steep_slope_slower_than_the_model_allows():
    # Drucker-Prager, phi = 28 deg, psi = 0, on a slope of phi + 5 = 33 deg, 20 d deep, in
    # the paper's scheme (the full-stress scheme's block, 1.07 at 20 d: §9).  A
    # rigid-plastic block would accelerate at g (sin theta - cos theta mu_b) with mu_b =
    # 3 alpha_phi = 0.453, the model's ratio of shear to normal stress in simple shear
    # (test_physics_drucker_prager.py), 1.61 m/s^2, against 0.97 with tan(phi) (a Coulomb
    # slip plane).  The floor's particles add a friction of their own, so the block is
    # slower: 0.89 of the model's value at this depth, 0.92 at 40 d (docs/validation.md
    # section 7; the fidelity issue's 5 % is not met).  One run scatters by +-1.5 % under a
    # nudge of Cs (the flow amplifies rounding): the mean of two runs must lie between 0.85
    # and 1 of the model's value and more than 30 % from tan(phi), and over the middle
    # third of the run the floor's mu_eff = F_x / |F_y| must lie between mu_b and 1.1 mu_b
    # (measured 0.465-0.474 at 10, 20 and 40 d).  Without the Coulomb friction of lone
    # grains (D27): the check is of the stress model.
    from mpi4py import MPI
    theta, phi = 33.0, block_slide.PHI
    runs = [block_slide.one_block(theta, 5e-4, k, ['sph.scheme="paper"'], comm=MPI.COMM_SELF)
            for k in (-1, 1)]
    ratio = float(np.mean([r["ratio"] for r in runs]))
    mu_b = block_slide.simple_shear_friction(block_slide.block_config(theta, 5e-4, 20.0))
    assert mu_b == pytest.approx(0.4531, abs=1e-4)
    model = block_slide.sliding_acceleration(theta, mu_b)
    coulomb = block_slide.sliding_acceleration(theta, math.tan(math.radians(phi)))
    assert 0.85 < ratio < 1.0, runs
    assert abs(ratio * model / coulomb - 1.0) > 0.3
    mu_mid = float(np.mean([r["mu"][1] for r in runs]))
    assert mu_b < mu_mid < 1.1 * mu_b, runs


@pytest.mark.full
def test_the_infinite_block_without_wall_viscosity_slides_at_the_models_acceleration():
    # The full-stress scheme's Drucker-Prager layer on 33 deg, 10 d deep and periodic along
    # the slope (block_slide.py --periodic): its base shears in simple shear and cannot
    # spread, so once it yields the continuum accelerates at g (sin theta - cos theta mu_b),
    # mu_b = 3 alpha_phi = 0.453.  With Monaghan's viscosity between grains only (D35) the
    # floor carries the model's friction: measured 0.994 of that acceleration, the floor's
    # mu_eff 0.443-0.451 over the run's thirds; with the viscosity across the floor the
    # drag grows with the speed (0.932, mu_eff 0.450 -> 0.469), which this test would fail.
    from mpi4py import MPI
    keys = ['sph.scheme="full_stress"', "sph.wall_viscosity=false"]
    r = block_slide.one_block(33.0, 1e-3, 0, keys, comm=MPI.COMM_SELF, periodic=True)
    mu_b = block_slide.simple_shear_friction(block_slide.block_config(33.0, 1e-3, 20.0, keys))
    assert mu_b == pytest.approx(0.4531, abs=1e-4)
    assert abs(r["ratio"] - 1.0) < 0.03, r
    assert all(abs(mu - mu_b) < 0.02 for mu in r["mu"]), r


def _layer_top_shift(tmp_path, theta, model="drucker_prager"):
    cfg = load(None, ["scene.periodic_x=true", 'scene.walls=["floor"]', "scene.length=0.04",
                      "scene.height=0.01", "sph.d=1e-3", "sph.cs=20.0",
                      f'material.model="{model}"', 'sph.gradient_correction="strain"',
                      f"scene.slope_deg={theta}", "time.tb_end=20",
                      "output.snapshot_every_tb=5"])
    path = tmp_path / f"layer{theta}.h5"
    run(cfg, serial_dist(), str(path), quiet=True)
    with h5py.File(path, "r") as f:
        names = complete_snapshots(f)
        first, last = f["snapshots"][names[0]], f["snapshots"][names[-1]]
        o0, o1 = np.argsort(first["id"][:]), np.argsort(last["id"][:])
        x0, x1 = first["x"][:][o0], last["x"][:][o1]
        gran = first["kind"][:][o0] == 0
        assert last.attrs["tb"] == pytest.approx(20.0, abs=0.01)
    top = gran & (x0[:, 1] > x0[gran, 1].max() - cfg.sph.d)
    dx = x1 - x0
    dx[:, 0] = (dx[:, 0] + 0.5 * cfg.period) % cfg.period - 0.5 * cfg.period
    return np.hypot(dx[top, 0], dx[top, 1]).max() / cfg.sph.d


@pytest.mark.full
def test_a_periodic_layer_on_a_gentle_slope_stays_at_rest(tmp_path):
    # An infinite Drucker-Prager layer (phi = 28 deg) that starts in equilibrium with
    # sigma_xx = sigma_yy holds while tan(theta) < 3 alpha_phi (theta < 24.4 deg, D8); at
    # 20 deg its top moves 0.014 d in t_b = 20 (docs/validation.md §7; at 23 deg = phi - 5,
    # 1.9 d: the start's pressure oscillation takes it past the limit).
    assert _layer_top_shift(tmp_path, 20.0) < 0.5


@pytest.mark.full
def test_a_mu_i_layer_five_degrees_below_its_static_angle_stays_at_rest(tmp_path):
    # mu(I) caps sqrt(J2) at mu(I) P, which in simple shear with sigma_xx = sigma_yy is
    # tau / P: its static angle is atan(mu_s) = 20.8 deg for mu_s = 0.38.  At 15.8 deg the
    # layer's top moves 0.012 d in t_b = 20 (docs/validation.md §7).
    theta = math.degrees(math.atan(0.38)) - 5.0
    assert _layer_top_shift(tmp_path, theta, "mu_i") < 0.5


@pytest.mark.full
def test_a_full_stress_mu_i_layer_reaches_bagnolds_steady_flow():
    # The periodic mu(I) layer, 2 cm asked for (23 rows of d sqrt(3)/2: 19.92 mm deep), at
    # d = 1 mm on 25 deg (4 deg steeper than atan mu_s), with the full-stress scheme
    # (D32-D34) from rest: in the continuum it shears at I(theta) at every depth, with
    # Bagnold's profile and a depth-averaged speed of 0.750 m/s for its depth.  Measured
    # (docs/validation.md section 9): 0.949 of it at t_b 200, 0.951 at 250, steady at
    # 0.952-0.953 from t_b 255 to 300, the profile's RMS 4.5 % of the surface speed, the
    # layer dense throughout (its top within 0.1 mm of its start).  The paper's scheme never
    # gets there (section 7).  The target, at t_b 300: mean speed and profile within 5 %,
    # steady (the mean speed changing by under 0.5 % over the last t_b 25), top within 1 %.
    u_top, rows = bagnold.layer_flow(25.0, 300.0, ['sph.scheme="full_stress"'])
    tb, ratio, rms, top = rows[-1]
    assert tb == pytest.approx(300.0, abs=0.01)
    assert u_top == pytest.approx(1.249, rel=1e-3)
    assert abs(top / rows[0][3] - 1.0) < 0.01, (rows[0], rows[-1])
    assert abs(ratio / rows[-6][1] - 1.0) < 0.005, (rows[-6], rows[-1])
    assert rms < 0.05, rows[-1]
    assert abs(ratio - 1.0) < 0.05, rows[-1]
