"""Inelastic wall contact (D21): the damping acts on the velocity normal to a wall, only for
grains that touch it, never reverses that velocity, and takes the bounce out of a landing."""
import numpy as np

import pytest

from psph.config import load
from psph.physics.wall_damping import WallDamping, damp_normal
from psph.physics.wall_faces import faces_of

from conftest import lone_grain


def test_damping_acts_normal_to_the_walls_it_touches():
    cfg = load(None, ["scene.wall_damping=0.2"])
    faces = np.array(faces_of(cfg))
    reach, rate = WallDamping(cfg).prm
    d = cfg.sph.d
    assert reach == cfg.h - 0.5 * d and rate == 0.2 * cfg.sph.cs / d
    x = np.array([[0.05, 0.4 * d],      # on the floor
                  [0.05, 5.0 * d],      # in the air
                  [0.3 * d, 5.0 * d],   # against the left wall
                  [0.05, 0.4 * d],      # a boundary particle (kind 1)
                  [-0.5 * d, 0.4 * d]])  # below-left corner: inside both reaches
    v = np.tile([1.0, -2.0], (5, 1))
    kind = np.array([0, 0, 0, 1, 0], np.int8)
    acc = np.zeros((5, 2))
    dt = 1e-7
    damp_normal(5, kind, x, v, faces, reach, rate, dt, acc)
    k = min(rate, 0.5 / dt)
    np.testing.assert_array_equal(acc[0], [0.0, 2.0 * k])       # normal (y) only, upwards
    np.testing.assert_array_equal(acc[1], [0.0, 0.0])
    np.testing.assert_array_equal(acc[2], [-k, 0.0])             # normal (x) only
    np.testing.assert_array_equal(acc[3], [0.0, 0.0])
    np.testing.assert_array_equal(acc[4], [-k, 2.0 * k])


def test_damping_never_reverses_the_normal_velocity():
    # a huge rate is capped at 1/(2 dt): one Verlet step v^{n+1} = v^{n-1} + 2 dt a stops the
    # normal motion and goes no further
    cfg = load(None, ["scene.wall_damping=1.0"])
    faces = np.array(faces_of(cfg))
    x = np.array([[0.05, 0.1 * cfg.sph.d]])
    v = np.array([[0.0, -3.0]])
    acc = np.zeros((1, 2))
    dt = 1e-3
    damp_normal(1, np.zeros(1, np.int8), x, v, faces, 1.0, 1e12, dt, acc)
    assert v[0, 1] + 2.0 * dt * acc[0, 1] == 0.0


def drop_one_grain(damping, model):
    """(largest upward speed, final height / d) of one grain dropped at 1 m/s from 3 d onto
    the floor's boundary particles, alone."""
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", f'material.model="{model}"',
                      f"scene.wall_damping={damping}", "scene.contact_damping=0.0"])
    d = cfg.sph.d
    sim = lone_grain(cfg, (0.05, 3.0 * d), (0.0, -1.0))
    up = -np.inf
    for _ in range(3000):
        sim.step()
        i = int(np.flatnonzero(sim.parts.owned("id") == 0)[0])
        up = max(up, float(sim.parts.v[i, 1]))
    return up, float(sim.parts.x[i, 1]) / d


@pytest.mark.parametrize("model", ["hypoplastic", "drucker_prager"])
def test_damping_takes_the_bounce_out_of_a_landing(model):
    # without it a lone grain rebounds from the boundary particles' pressure almost
    # elastically (measured 0.87 m/s of 1.06 with the Maxwell form, 1.03 with
    # Drucker-Prager) and hops away; with zeta = 0.23 it rebounds at 0.2 m/s and settles
    up, height = drop_one_grain(0.0, model)
    assert up > 0.8 and height > 5.0
    up, height = drop_one_grain(0.23, model)
    assert up < 0.25 and height < 1.0
