"""The contact law of grains with few neighbours (D27, D28, D30; psph.physics.contact): the
normal dashpot and the Coulomb friction act along and across the push of a grain's list
entries, on the grains it selects only, relative to their neighbours' mean velocity, into
the integrator's damping array; neither reverses the motion it brakes; a lone grain dropped
on the floor no longer bounces, and one sliding on it is braked by mu_c g."""
import numpy as np
import pytest

from psph.config import load, unused_keys
from psph.keys import ConfigError
from psph.neighbours import lists
from psph.particles import arrays
from psph.physics.contact import contact_law, contact_pass

from conftest import lone_grain

G = -9.81
GRAV = (0.0, G)
#: an empty neighbour list for grains that have none
NO_LIST = lists(np.zeros(8, np.int64), np.zeros(0, np.int64), np.zeros(0))


def law(mu=0.0, most_f=0, rate=0.0, most_d=0):
    """The law's record (mu_c, K_f, zeta_c Cs/d, K_d)."""
    return (float(mu), int(most_f), float(rate), int(most_d))


def run_pass(kind, nnb, v, push, lw, dt, nl=NO_LIST, accd=None, keep=False):
    """contact_pass on these rows, each pushed by ``push`` (beyond gravity); returns
    (count, accd, acc before, acc after)."""
    acc = np.array([[px, G + py] for px, py in push])
    before = acc.copy()
    accd = np.zeros((len(kind), 2)) if accd is None else accd
    n = contact_pass(len(kind), arrays(kind=kind, nnb=nnb, v=v, acc=acc), nl, lw, GRAV, dt,
                     keep, accd)
    return n, accd, before, acc


def test_friction_acts_along_the_wall_in_proportion_to_its_push():
    # rows: on the floor (push up, sliding in +x), against the left wall (push in +x,
    # sliding down), with a granular neighbour, in free fall, a boundary particle
    kind = np.array([0, 0, 0, 0, 1], np.int8)
    nnb = np.array([0, 0, 2, 0, 0])
    v = np.array([[0.5, 0.0], [0.0, -0.4], [0.5, 0.0], [0.5, -1.0], [0.5, 0.0]])
    push = [(0.0, 30.0), (20.0, 0.0), (0.0, 30.0), (0.0, 0.0), (0.0, 30.0)]
    n, accd, before, acc = run_pass(kind, nnb, v, push, law(mu=0.4), 1e-6)
    assert n == 2
    np.testing.assert_allclose(accd[0], [-0.4 * 30.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(accd[1], [0.0, 0.4 * 20.0], atol=1e-12)
    np.testing.assert_array_equal(accd[2:], 0.0)
    np.testing.assert_array_equal(acc, before)      # the momentum equation's acc untouched


def test_damping_acts_along_the_push_on_the_grains_it_selects():
    # rows: a lone grain on the floor (push up) moving down and along; a lone grain against
    # the left wall (push +x) moving away from it; a grain with one granular neighbour
    # (row 3, moving at (0, 0.2)) that pushes it along +y; row 3 has 2 neighbours (not
    # selected with K_d = 1); row 4 a lone grain in free fall (no push); row 5 a boundary
    # particle
    kind = np.array([0, 0, 0, 0, 0, 1], np.int8)
    nnb = np.array([0, 0, 1, 2, 0, 0])
    v = np.array([[0.5, -0.4], [0.3, 0.1], [0.1, 0.6], [0.0, 0.2], [0.5, -1.0], [0.0, -1.0]])
    push = [(0.0, 30.0), (20.0, 0.0), (0.0, 5.0), (0.0, 5.0), (0.0, 0.0), (0.0, 30.0)]
    nl = lists(np.array([0, 0, 0, 1, 1, 1, 1]), np.array([3]), np.array([1.0]))
    k, dt = 100.0, 1e-5
    n, accd, _, _ = run_pass(kind, nnb, v, push, law(rate=k, most_d=1), dt, nl,
                             np.full((6, 2), 7.0))
    assert n == 3
    np.testing.assert_allclose(accd[0], [0.0, 0.4 * k])         # normal (y) only, up
    np.testing.assert_allclose(accd[1], [-0.3 * k, 0.0])        # normal (x) only
    np.testing.assert_allclose(accd[2], [0.0, -(0.6 - 0.2) * k])  # relative to row 3
    np.testing.assert_array_equal(accd[3:], 0.0)                # rewritten, not damped
    # with keep (D29 wrote accd this step) the law is added to what is there
    _, accd2, _, _ = run_pass(kind, nnb, v, push, law(rate=k, most_d=1), dt, nl,
                              np.full((6, 2), 7.0), keep=True)
    np.testing.assert_allclose(accd2, accd + 7.0)
    # with K_d = 0, lone grains only
    n0, accd0, _, _ = run_pass(kind, nnb, v, push, law(rate=k, most_d=0), dt, nl)
    assert n0 == 2
    np.testing.assert_array_equal(accd0[2], 0.0)


def test_the_two_parts_add_up_normal_and_across_the_push():
    # a lone grain on the floor moving down and along: the dashpot takes the normal part,
    # the friction the sliding part, one law
    v, f = (0.5, -0.4), (0.0, 30.0)
    both = contact_law(f[0], f[1], v[0], v[1], law(0.4, 0, 100.0, 0), 0, 1e-5)
    normal = contact_law(f[0], f[1], v[0], v[1], law(rate=100.0), 0, 1e-5)
    slide = contact_law(f[0], f[1], v[0], v[1], law(mu=0.4), 0, 1e-5)
    np.testing.assert_allclose(normal, [0.0, 40.0])
    np.testing.assert_allclose(slide, [-12.0, 0.0])
    np.testing.assert_allclose(both, np.add(normal, slide))


def test_grains_with_few_neighbours_slide_against_their_neighbours_mean():
    # D28, at most 2 neighbours.  Row 0: a grain with two granular neighbours (rows 1, 2)
    # and a wall particle (row 3) inside h, pushed up (+y); its list also holds an entry
    # beyond h (fw = 0, row 4), which does not count.  The neighbours' mean velocity is
    # (0.3 + 0.6 + 0)/3 = 0.3 in x; row 0 moves at 0.8, so it slides at 0.5 relative to
    # them, and the friction opposes that, mu |f| along x.
    kind = np.array([0, 0, 0, 1, 0, 0], np.int8)
    nnb = np.array([2, 2, 2, 0, 0, 3])
    v = np.array([[0.8, 0.1], [0.3, 0.0], [0.6, 0.0], [0.0, 0.0], [5.0, 0.0], [0.8, 0.1]])
    nl = lists(np.array([0, 4, 4, 4, 4, 4, 4]), np.array([1, 2, 3, 4]),
               np.array([-1.0, -2.0, -0.5, 0.0]))
    push = [(0.0, 30.0), (0.0, 0.0), (0.0, 0.0), (0.0, G), (0.0, 0.0), (0.0, 30.0)]
    n, accd, _, _ = run_pass(kind, nnb, v, push, law(mu=0.4, most_f=2), 1e-6, nl)
    assert n == 1
    np.testing.assert_allclose(accd[0], [-0.4 * 30.0, 0.0], atol=1e-12)
    # rows 1, 2 (no push beyond gravity), the wall, the free grain and row 5 (three
    # neighbours, more than 2) are untouched
    np.testing.assert_array_equal(accd[1:], 0.0)
    # moving with its neighbours' mean, a grain is not braked
    v2 = v.copy()
    v2[0] = [0.3, 0.4]
    assert run_pass(kind, nnb, v2, push, law(mu=0.4, most_f=2), 1e-6, nl)[0] == 0
    # with at most 1 neighbour row 0 is left alone
    assert run_pass(kind, nnb, v, push, law(mu=0.4, most_f=1), 1e-6, nl)[0] == 0


@pytest.mark.parametrize("part", ["damping", "friction"])
def test_the_law_never_reverses_the_motion_it_brakes(part):
    # a huge rate or coefficient is capped at 1/dt: applied as a forward-Euler step to both
    # Verlet levels (psph.integrator.verlet) it stops the motion and goes no further
    v = np.array([[0.2, -0.3]])
    dt = 1e-4
    lw = law(rate=1e12) if part == "damping" else law(mu=1e9)
    _, accd, _, _ = run_pass(np.zeros(1, np.int8), np.zeros(1, np.int64), v, [(0.0, 50.0)],
                             lw, dt)
    c = 1 if part == "damping" else 0
    assert v[0, c] + dt * accd[0, c] == 0.0 and accd[0, 1 - c] == 0.0


def test_keys_are_checked_and_the_old_names_read_with_a_warning():
    with pytest.raises(ConfigError, match="contact.damping"):
        load(None, ["contact.damping=1.5"])
    with pytest.raises(ConfigError, match="contact.friction_neighbours"):
        load(None, ["contact.friction_neighbours=7"])
    cfg = load(None, ["scene.contact_friction=0.25", "scene.contact_damping_neighbours=0"])
    assert cfg.contact.friction == 0.25 and cfg.contact.damping_neighbours == 0
    lines = unused_keys(cfg)
    assert any("scene.contact_friction is now contact.friction" in ln for ln in lines)
    assert any("scene.contact_damping_neighbours is now contact.damping_neighbours" in ln
               for ln in lines)
    # D21 is gone: off is ignored (warned), on is refused, naming what replaces it
    assert any("scene.wall_damping is no longer a key" in ln
               for ln in unused_keys(load(None, ["scene.wall_damping=0.0"])))
    with pytest.raises(ConfigError, match="scene.wall_damping = 0.2: .*contact.damping"):
        load(None, ["scene.wall_damping=0.2"])


def drop(damping, start, v0=(0.0, -1.0), steps=3000):
    """(largest upward speed, final height / d) of one grain dropped from ``start`` (in d)
    onto the floor's boundary particles, alone."""
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", 'sph.scheme="paper"',
                      f"contact.damping={damping}"])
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
    assert up < 0.35 * up0 and height < 1.0  # it lands and stays


def slide_one_grain(mu, u0=1.0):
    """Distance (m) that one grain, set on the floor's boundary particles with a horizontal
    speed u0, slides before it stops (or in 0.8 s), alone; the contact damping (D30) keeps it
    in contact with the floor."""
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", 'sph.scheme="paper"',
                      "scene.floor_length=0.5", f"contact.friction={mu}", "contact.damping=0.5"])
    sim = lone_grain(cfg, (0.05, 0.6 * cfg.sph.d), (u0, 0.0))
    while sim.t < 0.8:
        sim.step()
        i = int(np.flatnonzero(sim.parts.owned("id") == 0)[0])
        if sim.t > 0.05 and abs(sim.parts.v[i, 0]) < 1e-4:
            break
    return float(sim.parts.x[i, 0]) - 0.05


def test_a_lone_grain_on_the_floor_slides_less_with_the_friction():
    # the floor of boundary particles brakes a lone grain by itself (its corrugation, with
    # the dashpot of its bounces): 1 m/s stops in 0.108 m.  The friction shortens the
    # slide, but by less than a steady mu_c g would: as the grain rides over the floor's
    # particles the push tilts, and the dashpot along it (D30) and the friction across it
    # share the braking (measured: 0.098 m at mu_c 0.2, 0.100 m at 0.4, an added
    # deceleration of 0.22 and 0.085 mu_c g; docs/model.md, D27)
    u0 = 1.0
    free = slide_one_grain(0.0, u0)
    assert 0.09 < free < 0.13
    for mu in (0.2, 0.4):
        assert slide_one_grain(mu, u0) < 0.95 * free, mu
