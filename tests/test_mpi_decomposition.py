"""Strip decomposition under MPI (pytest-mpi): run with
``mpirun -n N python -m pytest --with-mpi --only-mpi tests`` for N = 2 and 4."""
import numpy as np
import pytest

from psph import scene
from psph.config import load
from psph.decomposition import Distributor, strip_owner
from psph.driver import initial_share
from psph.integrator import Simulation

from conftest import serial_dist

STEPS = 1000
FIELDS = ("x", "v", "vp", "s", "rho", "p", "m")


def collapse_cfg():
    return load(None, ["sph.d=2.5e-3", "sph.cs=20.0", "parallel.rebalance_threshold=1.002"])


def by_id(dist, parts):
    got = dist.gather_owned(parts, ("id", "kind") + FIELDS)
    order = np.argsort(got["id"])
    return {k: v[order] for k, v in got.items()}


@pytest.fixture(scope="module")
def runs():
    from mpi4py import MPI
    cfg = collapse_cfg()
    dist = Distributor(MPI.COMM_WORLD)
    ids, kind, values = initial_share(cfg, dist)
    par = Simulation(cfg, dist, ids, kind, values)
    for _ in range(STEPS):
        par.step()
    sc = scene.build(cfg)
    ser = Simulation(cfg, serial_dist(), sc.ids, sc.kind, sc.values)
    for _ in range(STEPS):
        ser.step()
    return cfg, dist, par, ser, sc


@pytest.mark.mpi(min_size=2)
def test_decomposition_independence_bitwise(runs):
    cfg, dist, par, ser, sc = runs
    a = by_id(dist, par.parts)
    b = by_id(serial_dist(), ser.parts)
    np.testing.assert_array_equal(a["id"], b["id"])
    for f in FIELDS:
        assert np.array_equal(a[f], b[f]), f"{f} differs: max |diff| {np.abs(a[f] - b[f]).max()}"
    assert par.t == ser.t and par.step_count == ser.step_count
    # the run really exercised the seams
    moved = dist.comm.allreduce(par.n_rebuilds)
    assert moved > dist.size * 2
    assert par.n_rebalances >= 2          # the initial split plus at least one rebalance
    assert dist.comm.allreduce(par.parts.n_owned) == len(sc.ids)


@pytest.mark.mpi(min_size=2)
def test_drucker_prager_with_dilatancy_is_decomposition_independent():
    # the elastic deviator and the dilatancy strain e_d are state that crosses the seams
    from mpi4py import MPI
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", "parallel.rebalance_threshold=1.002",
                      "material.model=\"drucker_prager\"", "material.phi_deg=19.8",
                      "material.psi_deg=10.0", "material.k0=0.7"])
    dist = Distributor(MPI.COMM_WORLD)
    par = Simulation(cfg, dist, *initial_share(cfg, dist))
    sc = scene.build(cfg)
    ser = Simulation(cfg, serial_dist(), sc.ids, sc.kind, sc.values)
    for _ in range(STEPS // 2):
        par.step()
        ser.step()
    fields = FIELDS + ("ed",)
    got = dist.gather_owned(par.parts, ("id",) + fields)
    ref = serial_dist().gather_owned(ser.parts, ("id",) + fields)
    a, b = np.argsort(got["id"]), np.argsort(ref["id"])
    for f in fields:
        assert np.array_equal(got[f][a], ref[f][b]), f"{f} differs"
    assert ref["ed"].max() > 0.0 and dist.comm.allreduce(par.n_rebuilds) > dist.size


def _stepped_alike(extra, probe):
    """The default collapse with ``extra`` overrides, stepped STEPS/2 on all ranks and on
    one: asserts the owned fields agree bitwise by id; returns the largest of
    ``probe(serial simulation)`` over the steps and the parallel simulation."""
    from mpi4py import MPI
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", "parallel.rebalance_threshold=1.002",
                      *extra])
    dist = Distributor(MPI.COMM_WORLD)
    par = Simulation(cfg, dist, *initial_share(cfg, dist))
    sc = scene.build(cfg)
    ser = Simulation(cfg, serial_dist(), sc.ids, sc.kind, sc.values)
    seen = 0.0
    for _ in range(STEPS // 2):
        par.step()
        ser.step()
        seen = max(seen, probe(ser))
    got = dist.gather_owned(par.parts, ("id",) + FIELDS)
    ref = serial_dist().gather_owned(ser.parts, ("id",) + FIELDS)
    a, b = np.argsort(got["id"]), np.argsort(ref["id"])
    for f in FIELDS:
        assert np.array_equal(got[f][a], ref[f][b]), f"{f} differs"
    assert dist.comm.allreduce(par.n_rebuilds) > dist.size
    return seen, par


@pytest.mark.mpi(min_size=2)
def test_friction_of_grains_with_few_neighbours_is_decomposition_independent():
    # D28 reads the neighbours' velocities, ghosts' among them, in list order
    braked, _ = _stepped_alike(['sph.scheme="paper"', "contact.friction_neighbours=3",
                                "contact.damping=0.0"],
                               lambda ser: _force(ser, "contact").count)
    assert braked > 0


def _force(sim, name):
    """The body force of ``sim`` with this name."""
    return next(f for f in sim.physics.body_forces if f.name == name)


@pytest.mark.mpi(min_size=2)
def test_the_contact_damping_is_decomposition_independent():
    # D30 reads the neighbours' velocities, ghosts' among them, in list order, and adds to
    # the damping array that D29 writes
    damped, _ = _stepped_alike(['sph.scheme="paper"', "contact.damping=0.5",
                                "sph.nonaffine_visc=0.05",
                                "contact.damping_neighbours=2"],
                               lambda ser: _force(ser, "contact").count)
    assert damped > 0


@pytest.mark.mpi(min_size=2)
def test_the_non_affine_viscosity_is_decomposition_independent():
    # D29 reads the ghosts' velocity gradients and passes each pair's damping to both sides
    damped, _ = _stepped_alike(
        ["sph.nonaffine_visc=0.1"],
        lambda ser: float(np.abs(ser.accd[:ser.parts.n_owned]).max()))
    assert damped > 0.0


@pytest.mark.mpi(min_size=2)
def test_seams_conserve_mass_count_and_ids(runs):
    cfg, dist, par, ser, sc = runs
    a = by_id(dist, par.parts)
    assert len(a["id"]) == len(sc.ids)
    np.testing.assert_array_equal(a["id"], sc.ids)          # none lost, none duplicated
    assert a["m"].sum() == pytest.approx(sc.values["m"].sum(), rel=0, abs=0)
    lo, hi = dist.bounds
    x = par.parts.owned("x")[:, 0]
    # every owned particle lies in (or within half a skin of) its strip
    assert np.all(x >= lo - par.skin) and np.all(x < hi + par.skin)


@pytest.mark.mpi(min_size=2)
def test_migration_over_several_strips():
    from mpi4py import MPI
    cfg = collapse_cfg()
    dist = Distributor(MPI.COMM_WORLD)
    ids, kind, values = initial_share(cfg, dist)
    sim = Simulation(cfg, dist, ids, kind, values)
    p = sim.parts
    # send every owned particle to a random place anywhere in the domain
    rng = np.random.default_rng(dist.rank)
    n = p.n_owned
    before = dist.comm.allreduce(n)
    p.x[:n, 0] = rng.uniform(-0.01, 0.35, n)
    dist.migrate(p)
    assert np.all(strip_owner(p.owned("x")[:, 0], dist.edges) == dist.rank)
    allids = np.concatenate(dist.comm.allgather(p.owned("id").copy()))
    assert len(allids) == before and len(np.unique(allids)) == before


@pytest.mark.mpi(min_size=2)
def test_empty_rank_is_fine():
    """All particles in one strip: the other ranks own nothing and still step."""
    from mpi4py import MPI
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", "parallel.rebalance_threshold=1e9"])
    dist = Distributor(MPI.COMM_WORLD)
    ids, kind, values = initial_share(cfg, dist)
    sim = Simulation(cfg, dist, ids, kind, values)
    dist.edges = np.full(dist.size - 1, 10.0) + np.arange(dist.size - 1)   # everything on rank 0
    sim._rebuild()
    for _ in range(20):
        sim.step()
    n = sim.parts.n_owned
    assert (n > 0) == (dist.rank == 0)
    assert np.isfinite(sim.parts.owned("x")).all()


@pytest.mark.mpi(min_size=2)
@pytest.mark.parametrize("psi, width", [(0.0, 8), (10.0, 9)])
def test_halo_messages_carry_only_the_fields_the_physics_needs(psi, width):
    # x(2) v(2) rho(1) s(3) each step; the dilatancy strain e_d only where psi > 0
    from mpi4py import MPI
    cfg = load(None, ["sph.d=2.5e-3", "sph.cs=20.0", "material.model=\"drucker_prager\"",
                      f"material.psi_deg={psi}"])
    dist = Distributor(MPI.COMM_WORLD)
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    for _ in range(5):
        sim.step()
    assert sim.parts.ghost_width == width
    assert sim.parts.has("ed") == (psi > 0)
    sent = [b.shape for b in dist._send_buf if b.shape[0]]
    assert sent and all(shape[1] == width for shape in sent)
    assert sum(b.nbytes for b in dist._send_buf) == \
        8 * width * sum(len(i) for i in dist._send_idx)


@pytest.mark.mpi(min_size=2)
def test_ghosts_left_stale_by_a_step_are_the_owners_state_after_sync():
    # a step without a rebuild leaves the ghosts' refresh to the next pair pass (which
    # overlaps it with the strip's interior rows); sync() brings them up to date at once
    from mpi4py import MPI
    cfg = collapse_cfg()
    dist = Distributor(MPI.COMM_WORLD)
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    stale = 0
    for _ in range(40):
        sim.step()
        stale += sim.st.ghosts_stale
    assert stale > 0
    sim.sync()
    assert not sim.st.ghosts_stale
    p = sim.parts
    owners = by_id(dist, p)
    owners = dist.comm.bcast(owners if dist.rank == 0 else None)
    ghosts = np.searchsorted(owners["id"], p.id[p.n_owned: p.n])
    assert p.n > p.n_owned
    for f in ("x", "v", "rho", "s"):
        assert np.array_equal(getattr(p, f)[p.n_owned: p.n], owners[f][ghosts]), f


@pytest.mark.mpi(min_size=2)
def test_a_periodic_flow_is_decomposition_independent():
    # a layer flowing down a 40 deg periodic slope: grains cross the seam between the last
    # strip and the first, and wrap, on any number of ranks
    from mpi4py import MPI
    cfg = load(None, ["scene.periodic_x=true", 'scene.walls=["floor"]', "scene.length=0.04",
                      "scene.height=0.01", "sph.d=1e-3", "sph.cs=20.0",
                      'material.model="drucker_prager"', 'sph.gradient_correction="strain"',
                      "scene.slope_deg=40"])
    dist = Distributor(MPI.COMM_WORLD)
    par = Simulation(cfg, dist, *initial_share(cfg, dist))
    solo = serial_dist()
    ser = Simulation(cfg, solo, *initial_share(cfg, solo))
    x0 = by_id(solo, ser.parts)["x"]
    for _ in range(3000):
        par.step()
        ser.step()
    a = by_id(dist, par.parts)
    b = by_id(solo, ser.parts)
    np.testing.assert_array_equal(a["id"], b["id"])
    for f in FIELDS:
        assert np.array_equal(a[f], b[f]), f"{f} differs: max |diff| {np.abs(a[f] - b[f]).max()}"
    # grains crossed the period's end and were wrapped back to its start
    assert np.any(b["x"][:, 0] < x0[:, 0] - cfg.sph.d)
    assert dist.comm.allreduce(par.n_rebuilds) > dist.size * 2


@pytest.mark.mpi(min_size=2)
def test_the_chute_scene_is_decomposition_independent():
    # run/chute_obstacle.toml: a body on a sloping polyline, an obstacle, and a gate (opened
    # here at t_b = 0.1, within the 1 000 steps, instead of the file's 0.5), and the body
    # given a friction of its own (the field mat crosses the seams), bitwise
    import dataclasses
    import os
    from mpi4py import MPI
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    cfg = load(os.path.join(root, "run", "chute_obstacle.toml"),
               ["parallel.rebalance_threshold=1.002"])
    cfg.boundaries = tuple(dataclasses.replace(b, remove_tb=0.1) if b.remove_tb else b
                           for b in cfg.boundaries)
    cfg.bodies = tuple(dataclasses.replace(b, material=(("mu_2", 0.7), ("mu_s", 0.45)))
                       for b in cfg.bodies)
    dist = Distributor(MPI.COMM_WORLD)
    par = Simulation(cfg, dist, *initial_share(cfg, dist))
    sc = scene.build(cfg)
    ser = Simulation(cfg, serial_dist(), sc.ids, sc.kind, sc.values)
    for _ in range(STEPS):
        par.step()
        ser.step()
    assert ser.tb > 0.1
    fields = FIELDS + ("mat",)
    got = dist.gather_owned(par.parts, ("id",) + fields)
    ref = serial_dist().gather_owned(ser.parts, ("id",) + fields)
    assert len(got["id"]) == len(ref["id"]) < len(sc.ids)       # the gate has gone
    assert ref["mat"].max() == 1.0
    a, b = np.argsort(got["id"]), np.argsort(ref["id"])
    np.testing.assert_array_equal(got["id"][a], ref["id"][b])
    for f in fields:
        assert np.array_equal(got[f][a], ref[f][b]), f"{f} differs"


@pytest.mark.mpi(min_size=2)
def test_the_full_stress_scheme_is_decomposition_independent():
    # D32-D34: the dissipation reads the ghosts' pressure and deviator, the walls their
    # grains' pressure, in list order
    dissipated, _ = _stepped_alike(
        ["sph.scheme=full_stress"],
        lambda ser: float(np.abs(ser.parts.dsd[:ser.parts.n_owned]).max()))
    assert dissipated > 0.0


@pytest.mark.mpi(min_size=2)
def test_the_paper_scheme_is_decomposition_independent():
    # the paper's scheme on the default collapse (the other tests here run the default
    # scheme): its lattice-calibrated mass and its contact laws, stepped alike
    laws, _ = _stepped_alike(
        ["sph.scheme=paper"],
        lambda ser: float(sum(f.name == "contact" for f in ser.physics.body_forces)))
    assert laws == 1.0


@pytest.mark.mpi(min_size=2)
def test_the_deviators_dissipation_across_the_walls_is_decomposition_independent():
    # D33 with sph.deviator_dissipation_walls: the rows beside a wall read the boundary
    # particles' deviators (D34's, of the step before), ghosts' included
    def beside_walls(ser):
        p = ser.parts
        return float(np.abs(p.dsd[:p.n_owned][p.x[:p.n_owned, 1] < 1.5 * ser.cfg.sph.d]).max())
    dissipated, _ = _stepped_alike(["sph.scheme=full_stress",
                                    "sph.deviator_dissipation_walls=true"], beside_walls)
    assert dissipated > 0.0
