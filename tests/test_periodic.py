"""A periodic direction along the floor (scene.periodic_x): the layer and its floor repeat, a
one-rank run wraps onto itself through its own messages, a level layer at rest stays exactly
uniform, and the run is bitwise the same on one and two ranks (four under pytest-mpi:
tests/test_mpi_decomposition.py)."""
import numpy as np
import pytest

from psph import scene
from psph.config import check_ranks, load
from psph.decomposition import min_period, periodic_edges
from psph.diagnostics import Diagnostics
from psph.driver import initial_share
from psph.integrator import Simulation

from conftest import serial_dist
from test_cli import MPIRUN, psph
from test_io import assert_same_run

LAYER = ["scene.periodic_x=true", 'scene.walls=["floor"]', "scene.length=0.04",
         "scene.height=0.01", "sph.d=1e-3", "sph.cs=20.0", 'material.model="drucker_prager"',
         'sph.gradient_correction="strain"']
needs_mpi = pytest.mark.skipif(MPIRUN is None, reason="no mpirun")


def test_periodic_strips_are_equal_and_wide_enough():
    np.testing.assert_allclose(periodic_edges(1.0, 4), [0.25, 0.5, 0.75])
    assert periodic_edges(1.0, 1).size == 0
    assert min_period(0.01, 1) == pytest.approx(0.02)
    assert min_period(0.01, 4) == pytest.approx(0.08)


def test_the_periodic_lattice_and_floor_tile_the_period():
    cfg = load(None, LAYER)
    sc = scene.build(cfg)
    x = sc.values["x"]
    gran = sc.kind == 0
    # every hexagonal row holds nx grains (odd rows too), all inside [0, period)
    nx = round(cfg.period / cfg.sph.d)
    rows = np.unique(np.round(x[gran, 1], 9))
    assert len(x[gran]) == nx * len(rows)
    assert x[:, 0].min() >= 0.0 and x[:, 0].max() < cfg.period
    # the floor spans the period exactly, wall_layers deep
    assert np.count_nonzero(~gran) == nx * cfg.scene.wall_layers
    assert cfg.floor_length == cfg.period


@pytest.mark.parametrize("scheme", ["paper", "full_stress"])
def test_a_level_periodic_layer_at_rest_stays_uniform(scheme):
    cfg = load(None, LAYER + [f"sph.scheme={scheme}"])
    dist = serial_dist()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    x0 = sim.parts.owned("x").copy()
    ids0 = sim.parts.owned("id").copy()
    assert sim.parts.n > sim.parts.n_owned          # the rank made its own periodic images
    for _ in range(1500):
        sim.step()
    order = np.argsort(sim.parts.owned("id"))
    assert np.array_equal(sim.parts.owned("id")[order], np.sort(ids0))
    dx = sim.parts.owned("x")[order] - x0[np.argsort(ids0)]
    # no end effects: nothing moves sideways; the layer only settles in y, each row as one
    assert np.abs(dx[:, 0]).max() < 1e-10 * cfg.sph.d
    y0 = x0[np.argsort(ids0)][:, 1]
    for row in np.unique(np.round(y0 / cfg.sph.d, 6)):
        dy = dx[np.round(y0 / cfg.sph.d, 6) == row, 1]
        assert dy.max() - dy.min() < 1e-10 * cfg.sph.d
    # the paper's layer settles elastically; the full-stress scheme's also sinks into its
    # floor by 0.019 d (its walls resist penetration through the grains' continuity, D34)
    assert np.abs(dx[:, 1]).max() < (1e-2 if scheme == "paper" else 3e-2) * cfg.sph.d


def test_a_slope_feeds_a_periodic_flow_without_tripping_the_energy_guard():
    from psph import guards
    cfg = load(None, LAYER + ["scene.slope_deg=40"])
    dist = serial_dist()
    sim = Simulation(cfg, dist, *initial_share(cfg, dist))
    diag = Diagnostics(sim)
    for _ in range(7000):
        sim.step()
    rec = diag.record()
    assert rec["Ek"] > 1e-3                        # it flows downhill ...
    x = sim.parts.owned("x")[sim.parts.owned("kind") == 0]
    assert x[:, 0].min() > -cfg.sph.d and x[:, 0].max() < cfg.period + cfg.sph.d
    # ... gaining more energy than the guard allows a closed scene, and no guard trips
    assert rec["Ep"] + 0.5 * rec["Ek"] > 1.0 + cfg.guards.energy_rise
    assert guards.check(rec, cfg, sim.cfl_dt(0.0), 1000) is None


@pytest.mark.parametrize("extra, words", [
    (['scene.walls=["left", "floor"]'], "has no side walls"),
    (["scene.floor_length=0.5"], "leave it 0"),
])
def test_periodic_geometry_errors(extra, words):
    r = psph(*[a for s in LAYER + extra for a in ("--set", s)], "--quiet")
    assert r.returncode == 2 and words in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_a_period_too_short_for_the_ranks_is_refused():
    cfg = load(None, LAYER)
    assert check_ranks(cfg, 1) is None
    need = min_period(cfg.halo_width, 8)
    assert cfg.period < need
    assert "at least" in check_ranks(cfg, 8)


@needs_mpi
def test_too_many_ranks_for_the_period_ends_every_rank():
    args = [a for s in LAYER + ["scene.length=0.012"] for a in ("--set", s)]
    r = psph(*args, "--quiet", mpi=2)
    assert r.returncode == 2 and "periodic x on 2 rank(s)" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


FLOW = LAYER + ["scene.slope_deg=40", "time.tb_end=4", "output.snapshot_every_tb=1"]


@pytest.mark.full
@needs_mpi
def test_a_periodic_flow_is_bitwise_the_same_on_one_and_two_ranks(tmp_path):
    one, two = tmp_path / "one.h5", tmp_path / "two.h5"
    args = [a for s in FLOW for a in ("--set", s)] + ["--quiet"]
    r = psph(*args, "--output", str(one))
    assert r.returncode == 0, r.stderr
    r = psph(*args, "--output", str(two), mpi=2)
    assert r.returncode == 0, r.stderr
    assert_same_run(one, two)
