"""No-slip walls (psph.physics.wall_velocity, D26): the boundary particles' velocity in the
shear terms is minus the Shepard mean of their granular neighbours', the walls stay at rest
otherwise, and a sheared layer on them slips less than on walls at rest."""
import numpy as np
import pytest

from psph.config import load
from psph.driver import initial_share
from psph.integrator import Simulation
from psph.physics.wall_velocity import at_rest, extrapolate

from conftest import ensemble_cs, serial_dist


def test_a_boundary_particle_moves_against_its_granular_neighbours():
    # rows: boundary 0 with granular neighbours 2 and 3; boundary 1 with none; granular 2
    # with boundary 0 as a neighbour (its velocity must not change)
    kind = np.array([1, 1, 0, 0], np.int8)
    v = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.5], [3.0, -0.5]])
    offsets = np.array([0, 2, 2, 3, 3])
    nbr = np.array([2, 3, 0])
    w = np.array([1.0, 3.0, 2.0])
    extrapolate(4, kind, v, offsets, nbr, w)
    np.testing.assert_allclose(v[0], [-(1.0 + 9.0) / 4.0, -(0.5 - 1.5) / 4.0])
    np.testing.assert_array_equal(v[1], [0.0, 0.0])
    np.testing.assert_array_equal(v[2:], [[1.0, 0.5], [3.0, -0.5]])
    at_rest(4, kind, v)
    np.testing.assert_array_equal(v[:2], 0.0)
    np.testing.assert_array_equal(v[2:], [[1.0, 0.5], [3.0, -0.5]])


def layer(wall_velocity, cs):
    """Mean x-speeds of the bottom and top 2 mm of a periodic mu(I) layer on 25 deg (the
    paper's scheme at h = 1.3 d), over
    t_b = 3 to 4 (every 50 steps), and the walls' largest speed at the end."""
    cfg = load(None, ['sph.scheme="paper"', "scene.periodic_x=true", 'scene.walls=["floor"]',
                      "scene.length=0.03",
                      "scene.height=0.02", "sph.d=1e-3", f"sph.cs={cs!r}",
                      'material.model="mu_i"', "scene.slope_deg=25.0", "sph.h_over_d=1.3",
                      f'scene.wall_velocity="{wall_velocity}"'])
    dist = serial_dist()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    bottom, top = [], []
    while sim.tb < 4.0:
        sim.step()
        if sim.tb >= 3.0 and sim.step_count % 50 == 0:
            p = sim.parts
            g = p.owned("kind") == 0
            x, v = p.owned("x")[g], p.owned("v")[g]
            bottom.append(v[x[:, 1] < 2e-3, 0].mean())
            top.append(v[x[:, 1] > x[:, 1].max() - 2e-3, 0].mean())
    p = sim.parts
    return np.mean(bottom), np.mean(top), np.abs(p.owned("v")[p.owned("kind") != 0]).max()


@pytest.mark.full
@pytest.mark.parametrize("wall_velocity", ["rest", "no_slip"])
def test_a_layer_on_a_slope_slips_less_on_a_no_slip_floor(wall_velocity):
    # mu(I) on 25 deg (tan 25 = 0.466 > mu_s), h = 1.3 d: on walls at rest the layer slides
    # as a plug; on a no-slip floor it shears, its bottom slower than its top.  The ratio
    # swings within one run (0.35 to 1.0 over t_b = 3 to 4) and from run to run under a
    # nudge of Cs, so it is averaged over t_b = 3-4 and over three runs
    # (docs/validation.md section 7)
    runs = [layer(wall_velocity, cs) for cs in ensemble_cs(20.0)]
    ratio = float(np.mean([b / t for b, t, _ in runs]))
    assert min(t for _, t, _ in runs) > 0.1
    if wall_velocity == "rest":
        assert ratio > 0.95, ratio
    else:
        assert ratio < 0.8, ratio
    # the walls are at rest between the steps' shear terms
    assert all(w == 0.0 for _, _, w in runs)
