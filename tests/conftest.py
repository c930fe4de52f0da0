"""Shared helpers for the tests: small scenes and a serial distributor."""
import numpy as np
import pytest

from psph.config import load


@pytest.fixture
def small_cfg():
    """A coarse column: fast, still many particles per side.  The paper's hypoplastic model,
    for which the tests that use it were sized (the schema's default is mu(I))."""
    def make(*overrides):
        return load(None, ["sph.d=2.5e-3", "sph.cs=20.0", 'material.model="hypoplastic"',
                           *overrides])
    return make


def serial_dist():
    """A one-rank Distributor on COMM_SELF (works inside mpirun too)."""
    from mpi4py import MPI

    from psph.decomposition import Distributor
    return Distributor(MPI.COMM_SELF)


def lattice_cloud(nx=9, ny=9, d=1.0, lattice="hex", jitter=0.0, seed=0):
    """Lattice points with optional random jitter (fraction of d)."""
    from psph.scene import lattice_points
    pts = lattice_points(nx, ny, d, lattice)
    if jitter:
        pts = pts + np.random.default_rng(seed).uniform(-jitter, jitter, pts.shape) * d
    return pts
