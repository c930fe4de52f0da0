"""Output: one HDF5 file per run, written by all ranks collectively (h5py ``driver="mpio"``).

Layout (the public contract, docs/output.md):

- root attributes ``config`` (resolved TOML), ``psph_version``, ``n_ranks``, ``my0``;
- ``/snapshots/NNNNNN`` groups (numbered from 000000 in the order written) (attributes ``time``, ``tb``, ``step``, ``dt``) holding the
  per-particle datasets of :data:`SNAPSHOT_FIELDS`, each rank's owned particles at offsets
  from an exclusive scan of the counts;
- ``/diagnostics/<name>``: 1-D datasets of equal length, appended as the run goes.

The file is flushed after each snapshot so a killed run keeps every completed snapshot.
"""
from __future__ import annotations

import os

import h5py
import numpy as np

from . import __version__
from .diagnostics import FIELDS as DIAG_FIELDS

#: name -> (dtype, components, units, description, attribute of Particles)
SNAPSHOT_FIELDS = {
    "id": ("int64", 0, "-", "global particle id", "id"),
    "kind": ("int8", 0, "-", "0 granular, 1 boundary", "kind"),
    "rank": ("int32", 0, "-", "rank that owned the particle when written", None),
    "x": ("float64", 2, "m", "position (x, y)", "x"),
    "v": ("float64", 2, "m/s", "velocity (u, v)", "v"),
    "rho": ("float64", 0, "kg/m^3", "summation density", "rho"),
    "p": ("float64", 0, "Pa", "pressure P of (5)", "p"),
    "s": ("float64", 3, "Pa", "stress deviator (xx, yy, xy)", "s"),
    "m": ("float64", 0, "kg/m", "mass per unit thickness", "m"),
    "vp": ("float64", 2, "m/s", "Verlet's older velocity level v^{n-1} (restart)", "vp"),
}


class OutputExists(RuntimeError):
    """The output file exists and --overwrite was not given."""


def check_writable(path: str, overwrite: bool) -> None:
    """Raise OutputExists if ``path`` exists and may not be replaced, or its folder is absent."""
    if os.path.exists(path) and not overwrite:
        raise OutputExists(f"{path}: output exists (use --overwrite or --output another path)")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise OutputExists(f"{path}: folder {folder} does not exist")


class Output:
    """The run's HDF5 file, open on every rank.

    Parameters
    ----------
    path : str
        File to create (truncated).
    dist : Distributor
        Decomposition; its communicator drives the MPI-IO driver.
    config_text : str
        Resolved TOML stored as the ``config`` attribute.
    """

    def __init__(self, path: str, dist, config_text: str, my0: float):
        self.path = path
        self.dist = dist
        self.f = h5py.File(path, "w", driver="mpio", comm=dist.comm)
        self.f.attrs["config"] = config_text
        self.f.attrs["psph_version"] = __version__
        self.f.attrs["n_ranks"] = dist.size
        self.f.attrs["my0"] = my0
        self.f.create_group("snapshots")
        g = self.f.create_group("diagnostics")
        for name, (units, doc) in DIAG_FIELDS.items():
            ds = g.create_dataset(name, shape=(0,), maxshape=(None,), chunks=(1024,),
                                  dtype="int64" if name == "step" else "float64")
            ds.attrs["units"] = units
            ds.attrs["description"] = doc
        self.f.flush()

    def write_snapshot(self, sim) -> str:
        """Write the owned particles of every rank as one snapshot group; return its name."""
        p, dist = sim.parts, self.dist
        n = p.n_owned
        off = dist.exscan(n)
        total = dist.allsum_int(n)
        name = f"{len(self.f['snapshots']):06d}"
        g = self.f.create_group(f"snapshots/{name}")
        g.attrs["time"] = sim.t
        g.attrs["tb"] = sim.tb
        g.attrs["step"] = sim.step_count
        g.attrs["dt"] = sim.dt
        for key, (dtype, ncomp, units, doc, attr) in SNAPSHOT_FIELDS.items():
            shape = (total,) if ncomp == 0 else (total, ncomp)
            ds = g.create_dataset(key, shape=shape, dtype=dtype)
            ds.attrs["units"] = units
            ds.attrs["description"] = doc
            if n:
                data = np.full(n, dist.rank, np.int32) if attr is None else getattr(p, attr)[:n]
                ds[off:off + n] = data
        self.f.flush()
        return name

    def append_diagnostics(self, recs: dict) -> None:
        """Append records (arrays of equal length, identical on every rank)."""
        k = len(recs["step"])
        if k == 0:
            return
        g = self.f["diagnostics"]
        n0 = g["step"].shape[0]
        for name in DIAG_FIELDS:
            g[name].resize((n0 + k,))
        if self.dist.rank == 0:
            for name in DIAG_FIELDS:
                g[name][n0:n0 + k] = recs[name]
        self.f.flush()

    def close(self) -> None:
        """Flush and close the file."""
        self.f.close()
