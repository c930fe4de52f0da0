"""Inelastic contact of grains with few neighbours (D30): the velocity along the contact
push, relative to the neighbours' mean, is damped into the integrator's damping array, on
the grains it selects only, never reversed, and a lone grain dropped on the floor or on
another grain then no longer bounces."""
import numpy as np
import pytest

from psph.config import load
from psph.keys import ConfigError
from psph.physics.contact_damping import damp_contacts

from conftest import lone_grain

G = -9.81


def test_damping_acts_along_the_push_on_the_grains_it_selects():
    # rows: a lone grain on the floor (push up) moving down and along; a lone grain against
    # the left wall (push +x) moving away from it; a grain with one granular neighbour
    # (row 3, moving at (0, 0.2)) that pushes it along +y; row 3 has 2 neighbours (not
    # selected with most = 1); row 4 a lone grain in free fall (no push); row 5 a boundary
    # particle
    kind = np.array([0, 0, 0, 0, 0, 1], np.int8)
    nnb = np.array([0, 0, 1, 2, 0, 0])
    v = np.array([[0.5, -0.4], [0.3, 0.1], [0.1, 0.6], [0.0, 0.2], [0.5, -1.0], [0.0, -1.0]])
    push = [(0.0, 30.0), (20.0, 0.0), (0.0, 5.0), (0.0, 5.0), (0.0, 0.0), (0.0, 30.0)]
    acc = np.array([[px, G + py] for px, py in push])
    before = acc.copy()
    offsets = np.array([0, 0, 0, 1, 1, 1, 1])
    nbr = np.array([3])
    fw = np.array([1.0])
    accd = np.full((6, 2), 7.0)
    k, dt = 100.0, 1e-5
    n = damp_contacts(6, kind, nnb, v, 0.0, G, k, dt, acc, 1, offsets, nbr, fw, accd, False)
    assert n == 3
    np.testing.assert_array_equal(acc, before)                  # acc untouched
    np.testing.assert_allclose(accd[0], [0.0, 0.4 * k])         # normal (y) only, up
    np.testing.assert_allclose(accd[1], [-0.3 * k, 0.0])        # normal (x) only
    np.testing.assert_allclose(accd[2], [0.0, -(0.6 - 0.2) * k])  # relative to row 3
    np.testing.assert_array_equal(accd[3:], 0.0)                # rewritten, not damped
    # with keep (D29 wrote accd this step) the damping is added to what is there
    accd2 = np.full((6, 2), 7.0)
    damp_contacts(6, kind, nnb, v, 0.0, G, k, dt, acc, 1, offsets, nbr, fw, accd2, True)
    np.testing.assert_allclose(accd2, accd + 7.0)
    # with most = 0, lone grains only
    accd0 = np.zeros((6, 2))
    assert damp_contacts(6, kind, nnb, v, 0.0, G, k, dt, acc, 0, offsets, nbr, fw, accd0,
                         False) == 2
    np.testing.assert_array_equal(accd0[2], 0.0)


def test_damping_never_reverses_the_normal_velocity():
    # a huge rate is capped at 1/dt: applied as a forward-Euler step to both Verlet levels
    # (psph.integrator.verlet) it stops the normal motion and goes no further
    v = np.array([[0.2, -0.3]])
    acc = np.array([[0.0, G + 50.0]])
    accd = np.zeros((1, 2))
    dt = 1e-4
    damp_contacts(1, np.zeros(1, np.int8), np.zeros(1, np.int64), v, 0.0, G, 1e12, dt, acc, 0,
                  np.zeros(2, np.int64), np.zeros(0, np.int64), np.zeros(0), accd, False)
    assert v[0, 1] + dt * accd[0, 1] == 0.0 and accd[0, 0] == 0.0


def test_keys_are_checked():
    with pytest.raises(ConfigError, match="scene.contact_damping"):
        load(None, ["scene.contact_damping=1.5"])
    with pytest.raises(ConfigError, match="scene.contact_damping_neighbours"):
        load(None, ["scene.contact_damping_neighbours=7"])


def drop(damping, start, v0=(0.0, -1.0), steps=3000):
    """(largest upward speed, final height / d) of one grain dropped from ``start`` (in d)
    onto the floor's boundary particles, alone, as test_physics_wall_damping drops it."""
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", f"scene.contact_damping={damping}"])
    d = cfg.sph.d
    sim = lone_grain(cfg, (0.05, start * d), v0)
    up = -np.inf
    for _ in range(steps):
        sim.step()
        i = int(np.flatnonzero(sim.parts.owned("id") == 0)[0])
        up = max(up, float(sim.parts.v[i, 1]))
    return up, float(sim.parts.x[i, 1]) / d


def test_damping_takes_the_bounce_out_of_a_lone_grains_landing():
    up0, height0 = drop(0.0, 3.0)
    up, height = drop(0.5, 3.0)
    assert up0 > 0.8 and height0 > 5.0      # it bounces off the boundary particles' pressure
    assert up < 0.35 * up0 and height < 1.0  # it lands and stays (0.24 m/s measured)
