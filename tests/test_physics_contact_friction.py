"""Coulomb friction of lone grains against the walls (D27): it acts only on grains with no
granular neighbour, along the wall that pushes them, in proportion to that push, never
reverses the sliding, and adds the Coulomb deceleration mu_c g to a grain sliding on the
floor.  With scene.contact_friction_neighbours (D28) it also acts on grains with a few
neighbours, against their sliding relative to the neighbours' mean velocity."""
import numpy as np
import pytest

from psph.config import load
from psph.keys import ConfigError
from psph.physics.contact_friction import grain_friction

from conftest import lone_grain

G = -9.81
#: an empty neighbour list for grains that have none (D27 alone)
NO_LIST = (np.zeros(8, np.int64), np.zeros(0, np.int64), np.zeros(0))


def lone_grain_friction(n_owned, kind, nnb, v, grav_x, grav_y, mu, dt, acc):
    """D27 alone: grain_friction with at most 0 neighbours."""
    return grain_friction(n_owned, kind, nnb, v, grav_x, grav_y, mu, dt, acc, 0, *NO_LIST)


def test_friction_acts_along_the_wall_in_proportion_to_its_push():
    # rows: on the floor (push up, sliding in +x), against the left wall (push in +x,
    # sliding down), with a granular neighbour, in free fall, a boundary particle
    kind = np.array([0, 0, 0, 0, 1], np.int8)
    nnb = np.array([0, 0, 2, 0, 0])
    v = np.array([[0.5, 0.0], [0.0, -0.4], [0.5, 0.0], [0.5, -1.0], [0.5, 0.0]])
    push = [(0.0, 30.0), (20.0, 0.0), (0.0, 30.0), (0.0, 0.0), (0.0, 30.0)]
    acc = np.array([[px, G + py] for px, py in push])
    before = acc.copy()
    n = lone_grain_friction(5, kind, nnb, v, 0.0, G, 0.4, 1e-6, acc)
    assert n == 2
    np.testing.assert_allclose(acc[0] - before[0], [-0.4 * 30.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(acc[1] - before[1], [0.0, 0.4 * 20.0], atol=1e-12)
    np.testing.assert_array_equal(acc[2:], before[2:])


def test_friction_never_reverses_the_sliding():
    # a huge coefficient is capped at |u_t| / (2 dt): one Verlet step
    # v^{n+1} = v^{n-1} + 2 dt a stops the sliding and goes no further
    v = np.array([[0.3, 0.0]])
    acc = np.array([[0.0, G + 50.0]])
    dt = 1e-4
    lone_grain_friction(1, np.zeros(1, np.int8), np.zeros(1, np.int64), v, 0.0, G, 1e9, dt,
                        acc)
    assert v[0, 0] + 2.0 * dt * acc[0, 0] == 0.0


def test_grains_with_few_neighbours_slide_against_their_neighbours_mean():
    # D28, at most 2 neighbours.  Row 0: a grain with two granular neighbours (rows 1, 2)
    # and a wall particle (row 3) inside h, pushed up (+y); the list of row 0 also holds an
    # entry beyond h (fw = 0, row 4), which does not count.  The neighbours' mean velocity
    # is (0.3 + 0.6 + 0 + ...)/3 = 0.3 in x; row 0 moves at 0.8, so it slides at 0.5
    # relative to them, and the friction opposes that, mu |f| along x.
    kind = np.array([0, 0, 0, 1, 0, 0], np.int8)
    nnb = np.array([2, 2, 2, 0, 0, 3])
    v = np.array([[0.8, 0.1], [0.3, 0.0], [0.6, 0.0], [0.0, 0.0], [5.0, 0.0], [0.8, 0.1]])
    offsets = np.array([0, 4, 4, 4, 4, 4, 4])
    nbr = np.array([1, 2, 3, 4])
    fw = np.array([-1.0, -2.0, -0.5, 0.0])
    acc = np.array([[0.0, G + 30.0], [0.0, G], [0.0, G], [0.0, 0.0], [0.0, G],
                    [0.0, G + 30.0]])
    before = acc.copy()
    n = grain_friction(6, kind, nnb, v, 0.0, G, 0.4, 1e-6, acc, 2, offsets, nbr, fw)
    assert n == 1
    np.testing.assert_allclose(acc[0] - before[0], [-0.4 * 30.0, 0.0], atol=1e-12)
    # rows 1, 2 (no push beyond gravity: f = 0), the wall, the free grain and row 5 (three
    # neighbours, more than 2) are untouched
    np.testing.assert_array_equal(acc[1:], before[1:])
    # moving with its neighbours' mean, a grain is not braked
    v2 = v.copy()
    v2[0] = [0.3, 0.4]
    acc2 = before.copy()
    grain_friction(6, kind, nnb, v2, 0.0, G, 0.4, 1e-6, acc2, 2, offsets, nbr, fw)
    np.testing.assert_array_equal(acc2, before)
    # with at most 1 neighbour (D27 and D28 at 1) row 0 is left alone
    acc3 = before.copy()
    assert grain_friction(6, kind, nnb, v, 0.0, G, 0.4, 1e-6, acc3, 1, offsets, nbr, fw) == 0


def test_the_neighbour_count_is_checked():
    with pytest.raises(ConfigError, match="scene.contact_friction_neighbours"):
        load(None, ["scene.contact_friction_neighbours=7"])


def slide_one_grain(mu, u0=1.0):
    """Distance (m) that one grain, set on the floor's boundary particles with a horizontal
    speed u0, slides before it stops (or in 0.8 s), alone; the wall damping (D21) keeps it
    in contact with the floor."""
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", "scene.floor_length=0.5",
                      "scene.wall_damping=0.23", f"scene.contact_friction={mu}",
                      "scene.contact_damping=0.0"])
    sim = lone_grain(cfg, (0.05, 0.6 * cfg.sph.d), (u0, 0.0))
    while sim.t < 0.8:
        sim.step()
        i = int(np.flatnonzero(sim.parts.owned("id") == 0)[0])
        if sim.t > 0.05 and abs(sim.parts.v[i, 0]) < 1e-4:
            break
    return float(sim.parts.x[i, 0]) - 0.05


def test_a_lone_grain_on_the_floor_is_braked_by_mu_c_g():
    # the floor of boundary particles brakes a lone grain by itself (its corrugation, with
    # the damping of the bounces it causes): 1 m/s stops in 0.126 m without the friction.
    # The friction adds a deceleration mu_c g on average (the mean push is the grain's
    # weight), read from the slides: u0^2/2 (1/L(mu) - 1/L(0)).  Measured 0.84 mu g for
    # mu = 0.2 and 0.4 (the push tilts as the grain rides over the particles, so part of
    # the friction acts upwards)
    u0 = 1.0
    free = slide_one_grain(0.0, u0)
    for mu in (0.2, 0.4):
        added = 0.5 * u0 * u0 * (1.0 / slide_one_grain(mu, u0) - 1.0 / free)
        assert 0.7 * mu * abs(G) < added < 1.1 * mu * abs(G), mu
