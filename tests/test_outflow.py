"""An open domain (scene.outflow): grains that fall off the floor are removed at the next
list rebuild, counted, left out of the energies, and the run stays bitwise the same on any
number of ranks and across a restart."""
import shutil

import h5py
import numpy as np
import pytest

from psph.config import load
from psph.diagnostics import outside_level
from psph.integrator import outflow
from psph.particles import Particles

from test_cli import MPIRUN, psph
from test_io import assert_same_run, snapshots

# a floor no longer than the column: grains run off its end at x = L0 and fall
OPEN = ["--quiet", "--set", "sph.d=2.5e-3", "--set", "sph.cs=20.0", "--set",
        "scene.floor_length=0.1", "--set", "scene.outflow=true", "--set", "time.tb_end=1.5",
        "--set", "output.snapshot_every_tb=0.25"]
needs_mpi = pytest.mark.skipif(MPIRUN is None, reason="no mpirun")


def test_outflow_removes_only_the_grains_below_the_level():
    p = Particles(("s",), 8)
    ids = np.arange(5)
    kind = np.array([0, 0, 1, 0, 0], np.int8)
    x = np.array([[0.0, 0.01], [0.0, -0.02], [0.0, -0.02], [0.1, -0.009], [0.2, 0.0]])
    p.set_owned(ids, kind, {"x": x})
    assert outflow(p, -0.01) == 1                       # the boundary particle stays
    np.testing.assert_array_equal(p.owned("id"), [0, 2, 3, 4])
    np.testing.assert_array_equal(p.owned("x"), x[[0, 2, 3, 4]])
    assert outflow(p, -0.01) == 0 and p.n_owned == 4


@pytest.fixture(scope="module")
def open_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("open") / "open.h5"
    r = psph(*OPEN, "--output", str(path))
    assert r.returncode == 0, r.stderr
    return path


def test_grains_that_leave_are_counted_and_never_fall_far(open_run):
    cfg = load(None, [a for a in OPEN if "=" in a])
    with h5py.File(open_run, "r") as f:
        out = f["diagnostics/outflow"][: f["diagnostics"].attrs["records"]]
        names = sorted(f["snapshots"])
        n0 = int(np.count_nonzero(f["snapshots"][names[0]]["kind"][:] == 0))
        for name in names:
            g = f["snapshots"][name]
            x = g["x"][:][g["kind"][:] == 0]
            # no grain is more than h below the bottom of the floor's boundary particles
            assert x[:, 1].min() > -(cfg.scene.wall_layers * cfg.sph.d + cfg.h)
            # every grain is either still there or counted
            assert len(x) + int(g.attrs["outflow"]) == n0
        last = f["snapshots"][names[-1]]
        assert last.attrs["outflow"] == out[-1] > 20
    assert np.all(np.diff(out) >= 0)
    assert outside_level(cfg) > -(cfg.scene.wall_layers * cfg.sph.d + cfg.h)


def test_the_summary_prints_the_outflow(tmp_path):
    r = psph(*[a for a in OPEN if a != "--quiet"], "--set", "time.tb_end=1.0",
             "--output", str(tmp_path / "o.h5"))
    assert r.returncode == 0, r.stderr
    assert "grains removed" in r.stdout


@pytest.mark.full
@needs_mpi
def test_an_open_domain_is_bitwise_the_same_on_two_ranks(open_run, tmp_path):
    two = tmp_path / "two.h5"
    r = psph(*OPEN, "--output", str(two), mpi=2)
    assert r.returncode == 0, r.stderr
    assert_same_run(open_run, two, diagnostics=False)
    _, da = snapshots(open_run)
    _, db = snapshots(two)
    np.testing.assert_array_equal(da["outflow"], db["outflow"])


def test_a_restart_after_removals_is_bitwise(open_run, tmp_path):
    copy = tmp_path / "restarted.h5"
    shutil.copy(open_run, copy)
    with h5py.File(copy, "r") as f:
        k = next(i for i, n in enumerate(sorted(f["snapshots"]))
                 if f["snapshots"][n].attrs["outflow"] > 0)
    r = psph("--quiet", "--restart", str(copy), "--snapshot", str(k))
    assert r.returncode == 0, r.stderr
    assert_same_run(open_run, copy)
    _, da = snapshots(open_run)
    _, db = snapshots(copy)
    np.testing.assert_array_equal(da["outflow"], db["outflow"])
