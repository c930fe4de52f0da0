"""Diagnostics: the forces on the walls (action equals reaction, static balance), the wall a
boundary particle belongs to, and the layout of the diagnostics datasets."""
import h5py
import numpy as np
import pytest

from psph.config import load
from psph.diagnostics import Diagnostics, layout, wall_of
from psph.driver import initial_share, run
from psph.integrator import Simulation
from psph.io import read_diagnostics

from conftest import lone_grain, serial_dist, settled_wall_forces

BOX = ['scene.walls=["left", "right", "floor"]', 'material.model="hypoplastic"',
       'material.deviator="maxwell"']


def make(*sets):
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", *sets])
    dist = serial_dist()
    return cfg, Simulation(cfg, dist, *initial_share(cfg, dist))


def test_wall_of_follows_the_scene_geometry():
    assert wall_of(0.01, -0.001) == 0        # under the floor's face
    assert wall_of(-0.001, -0.001) == 0      # the corner belongs to the floor
    assert wall_of(-0.001, 0.02) == 1        # behind the left wall's face
    assert wall_of(0.101, 0.02) == 2         # behind the right wall's face


def test_force_datasets_follow_the_walls_of_the_scene():
    names = layout(load(None, []))
    assert "force/floor" in names and "force/left" in names and "force/right" not in names
    assert names["force/floor"][2] == 2 and names["force/floor"][0] == "N/m"
    assert "force/right" in layout(load(None, BOX))


def grain_accelerations(sim):
    """The owned particles' accelerations of the current state, as the next step makes them
    (its dt): the momentum equation's pair terms, then the body forces, plus the damping
    that the integrator applies beside them (D29, and the contact law D27/D30)."""
    p = sim.parts
    saved, saved_d = p.acc.copy(), sim.accd.copy()
    sim.momentum_pass(sim.nlist.fw, p.acc)
    sim.st.dt = sim.dt
    for force in sim.physics.body_forces:
        force.apply(sim.st)
    acc = p.acc.copy()
    if sim.has_damping:
        acc[: p.n_owned] += sim.accd[: p.n_owned]
    p.acc[:] = saved
    sim.accd[:] = saved_d
    return acc


def net_force(sim, acc):
    """sum_i m_i (a_i - g) over the owned grains, N/m."""
    p = sim.parts
    g = p.owned("kind") == 0
    m = p.owned("m")[g][:, None]
    return (m * (acc[: p.n_owned][g] - [sim.momentum.grav_x, sim.momentum.grav])).sum(axis=0)


@pytest.mark.parametrize("corr", ["none", "all"])
def test_wall_forces_are_the_reaction_of_the_grains_momentum(corr):
    # mid-collapse: sum_i m_i (a_i - g) over the grains = - (sum of the walls' forces), since
    # the grain-grain pair terms cancel (action equals reaction) and the contact law of
    # the schema default (D27, D30) is the walls'
    cfg, sim = make(f'sph.gradient_correction="{corr}"')
    for _ in range(300):
        sim.step()
    diag = Diagnostics(sim)
    rec = diag.record()
    net = net_force(sim, grain_accelerations(sim))
    walls = rec["force/floor"] + rec["force/left"]
    weight = float(sim.parts.owned("m")[sim.parts.owned("kind") == 0].sum()) * cfg.scene.g
    np.testing.assert_allclose(net, -walls, atol=1e-9 * weight)
    assert abs(walls[1]) > 0.3 * weight        # the floor carries a real load here


def test_the_floor_force_holds_the_friction_and_damping_of_a_lone_grain():
    # one grain sliding on the floor in +x, braked by D27 (mu_c = 0.4) and damped by D30,
    # hopping over the floor's particles: at every record the floor's force is the
    # reaction of all that brakes the grain, and while the floor pushes it, the friction
    # drags the floor along the grain's sliding u_t by mu_c |f| (f the push per unit mass)
    # and the dashpot along its approach u_n n at the rate zeta_c Cs / d
    mu, zeta = 0.4, 0.5
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", "scene.floor_length=0.5",
                      f"contact.friction={mu}", f"contact.damping={zeta}"])
    sim = lone_grain(cfg, (0.05, 0.6 * cfg.sph.d), (1.0, 0.0))
    diag = Diagnostics(sim)
    p = sim.parts
    pair = np.zeros((p.capacity, 2))
    g = np.array([sim.momentum.grav_x, sim.momentum.grav])
    touching = 0
    for _ in range(300):
        for _ in range(5):
            sim.step()
        floor = diag.record()["force/floor"]
        np.testing.assert_allclose(net_force(sim, grain_accelerations(sim)), -floor, rtol=0,
                                   atol=1e-12)
        i = int(np.flatnonzero(p.owned("id") == 0)[0])
        assert p.nnb[i] == 0 and p.v[i, 0] > 0.1           # alone, still sliding
        sim.momentum_pass(sim.nlist.fw, pair)
        f = pair[i] - g
        if np.hypot(*f) == 0.0:
            continue
        touching += 1
        n = f / np.hypot(*f)
        un = p.v[i] @ n
        ut = p.v[i] - un * n
        drag = floor + p.m[i] * f                      # the floor's force less the pair part
        damping = p.m[i] * min(zeta * cfg.sph.cs / cfg.sph.d, 1.0 / sim.dt) * un * n
        slide = min(mu * np.hypot(*f), np.hypot(*ut) / sim.dt)
        expect = slide * p.m[i] * ut / np.hypot(*ut) + damping
        np.testing.assert_allclose(drag, expect, rtol=1e-9, atol=1e-15)
        assert (drag - damping)[0] > 0.0               # the friction drags the floor along
    assert touching >= 10


def test_the_floor_force_holds_the_contact_damping_of_a_lone_grain():
    # one grain dropped on the floor at 1 m/s, damped by D30 as it lands: at every step the
    # floor's force is the reaction of all that the floor does to the grain, the damping
    # (applied beside the acceleration, to both Verlet levels) included
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", "contact.damping=0.5"])
    sim = lone_grain(cfg, (0.05, 1.5 * cfg.sph.d), (0.0, -1.0))
    diag = Diagnostics(sim)
    damped = 0
    for _ in range(400):
        sim.step()
        floor = diag.record()["force/floor"]
        np.testing.assert_allclose(net_force(sim, grain_accelerations(sim)), -floor, rtol=0,
                                   atol=1e-12)
        damped += sim.physics.body_forces[0].count
    assert damped >= 10


@pytest.mark.parametrize("scheme", ["paper", "full_stress"])
def test_a_column_at_rest_in_a_box_weighs_on_the_floor(scheme):
    # the walls' vertical force equals the weight per unit width sum m g within 1 % once
    # the start-up oscillation has settled, and the side walls push equal and opposite; the
    # paper's walls carry no shear (the floor alone holds the weight), the full-stress
    # scheme's carry the grains' stress ratio (D34): the side walls hold a share, pulled down
    cfg, sim = make(*BOX, f'sph.scheme="{scheme}"')
    diag = Diagnostics(sim)
    g = sim.parts.owned("kind") == 0
    weight = float(sim.parts.owned("m")[g].sum()) * cfg.scene.g
    f = settled_wall_forces(sim, diag, ("floor", "left", "right"))
    floor, left, right = f["floor"], f["left"], f["right"]
    total = floor[:, 1] + left[:, 1] + right[:, 1]
    assert abs(-total.mean() / weight - 1.0) < 0.01
    assert np.abs(-total / weight - 1.0).max() < 0.02
    if scheme == "paper":
        assert abs(-floor[:, 1].mean() / weight - 1.0) < 0.01
    else:
        assert np.all(left[:, 1] < 0) and np.all(right[:, 1] < 0)
        np.testing.assert_allclose(left[:, 1], right[:, 1], rtol=0.02)
    assert np.all(left[:, 0] < 0) and np.all(right[:, 0] > 0)     # pushed outwards
    np.testing.assert_allclose(left[:, 0], -right[:, 0], rtol=0.01)


SHORT = ["sph.d=2.5e-3", "sph.cs=20.0", "time.tb_end=0.3", "output.snapshot_every_tb=0.1"]


def forces_of_a_run(dist, path):
    run(load(None, SHORT), dist, str(path), quiet=True)
    with h5py.File(path, "r") as f:
        rec = read_diagnostics(f)
        assert f["diagnostics/force/floor"].attrs["units"] == "N/m"
    return rec


def test_wall_forces_are_written(tmp_path):
    rec = forces_of_a_run(serial_dist(), tmp_path / "f.h5")
    assert rec["force/floor"].shape == (len(rec["step"]), 2)
    assert np.all(rec["force/floor"][1:, 1] < 0)                  # the floor is pushed down
    assert np.all(rec["force/left"][1:, 0] < 0)                   # the wall is pushed left


@pytest.mark.mpi(min_size=2)
def test_wall_forces_do_not_depend_on_the_ranks(tmp_path):
    # the per-rank shares are summed in another order, so equal to rounding, not bitwise
    from mpi4py import MPI

    from psph.decomposition import Distributor
    comm = MPI.COMM_WORLD
    par = forces_of_a_run(Distributor(comm), comm.bcast(str(tmp_path / "par.h5")))
    ser = forces_of_a_run(serial_dist(), tmp_path / f"ser{comm.rank}.h5")
    for w in ("force/floor", "force/left"):
        scale = np.abs(ser[w]).max()
        np.testing.assert_allclose(par[w], ser[w], rtol=0, atol=1e-9 * scale)
