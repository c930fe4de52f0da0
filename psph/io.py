"""Output: one HDF5 file per run, written by all ranks collectively (h5py ``driver="mpio"``).

Layout (the public contract, docs/output.md):

- root attributes ``config`` (resolved TOML), ``psph_version``, ``n_ranks``, ``my0``;
- ``/snapshots/NNNNNN`` groups (numbered from 000000 in the order written) (attributes ``time``, ``tb``, ``step``, ``dt``) holding the
  per-particle datasets of :data:`SNAPSHOT_FIELDS`, each rank's owned particles at offsets
  from an exclusive scan of the counts;
- ``/diagnostics/<name>``: 1-D datasets of equal length, appended as the run goes; the group
  attribute ``records`` counts the records written whole (read them with
  :func:`read_diagnostics`).

Each snapshot is written as an anonymous group, flushed, marked ``complete`` and only then
linked into ``/snapshots`` and flushed again, so a killed run keeps every completed snapshot
and leaves no half one. The file is flushed after each diagnostics append, whose records
count only once ``records`` says so: a run killed while appending can leave the datasets of
unequal length, never a half record read.
"""
from __future__ import annotations

import os

import h5py
import numpy as np

from . import __version__
from .diagnostics import FIELDS as DIAG_FIELDS
from .fields import FIELDS

#: Fields that a snapshot can hold (the registry's ``snapshot`` fields); a run writes those
#: it holds (:func:`snapshot_fields`).
SNAPSHOT_FIELDS = {k: f for k, f in FIELDS.items() if f.snapshot}


def snapshot_fields(parts) -> list[str]:
    """Names of the snapshot datasets of a run holding ``parts`` (``rank`` is derived)."""
    return [k for k in SNAPSHOT_FIELDS if k == "rank" or parts.has(k)]


#: Scalar components exposed to ParaView by the XDMF file: name -> (dataset, column or None)
XDMF_SCALARS = {
    "id": ("id", None), "kind": ("kind", None), "rank": ("rank", None),
    "rho": ("rho", None), "p": ("p", None),
    "ed": ("ed", None), "vx": ("v", 0), "vy": ("v", 1), "sxx": ("s", 0), "syy": ("s", 1), "sxy": ("s", 2),
}
_NUMBER = {"int64": ("Int", 8), "int32": ("Int", 4), "int8": ("Char", 1), "float64": ("Float", 8)}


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

    def __init__(self, path: str, dist, config_text: str, my0: float, append: bool = False,
                 diagnostics: dict | None = None):
        self.path = path
        self.dist = dist
        #: the diagnostics datasets: name -> (units, description, components)
        self.diag = diagnostics or {k: (u, doc, 0) for k, (u, doc) in DIAG_FIELDS.items()}
        if append:
            self.f = h5py.File(path, "r+", driver="mpio", comm=dist.comm)
            return
        self.f = h5py.File(path, "w", driver="mpio", comm=dist.comm)
        self.f.attrs["config"] = config_text
        self.f.attrs["psph_version"] = __version__
        self.f.attrs["n_ranks"] = dist.size
        self.f.attrs["my0"] = my0
        self.f.create_group("snapshots")
        g = self.f.create_group("diagnostics")
        for name, (units, doc, ncomp) in self.diag.items():
            tail = (ncomp,) if ncomp else ()
            ds = g.create_dataset(name, shape=(0, *tail), maxshape=(None, *tail),
                                  chunks=(1024, *tail),
                                  dtype="int64" if name == "step" else "float64")
            ds.attrs["units"] = units
            ds.attrs["description"] = doc
        g.attrs["records"] = 0
        self.f.flush()

    def write_snapshot(self, sim, attrs: dict | None = None) -> str:
        """Write the owned particles of every rank as one snapshot group; return its name.

        ``attrs`` are extra attributes of the group (``guard``: the guard that stopped the
        run at this snapshot)."""
        p, dist = sim.parts, self.dist
        n = p.n_owned
        off = dist.exscan(n)
        total = dist.allsum_int(n)
        snaps = self.f["snapshots"]
        name = f"{next_snapshot_number(snaps):06d}"
        # built as an anonymous group and linked into /snapshots only once written and
        # flushed: a run killed before the link leaves no trace, and the link never reaches
        # the disk ahead of the group it points to
        g = self.f.create_group(None)
        g.attrs["time"] = sim.t
        g.attrs["tb"] = sim.tb
        g.attrs["step"] = sim.step_count
        g.attrs["dt"] = sim.dt
        g.attrs["outflow"] = dist.allsum_int(sim.n_outflow)
        for k, v in (attrs or {}).items():
            g.attrs[k] = v
        for key in snapshot_fields(p):
            f = FIELDS[key]
            shape = (total,) if f.ncomp == 0 else (total, f.ncomp)
            ds = g.create_dataset(key, shape=shape, dtype=f.dtype)
            ds.attrs["units"] = f.unit
            ds.attrs["description"] = f.doc
            if n:
                data = np.full(n, dist.rank, np.int32) if key == "rank" else getattr(p, key)[:n]
                ds[off:off + n] = data
        self.f.flush()
        # only now is the snapshot marked whole (files of older versions, written in place,
        # can hold a group without the mark, which readers skip)
        g.attrs["complete"] = True
        self.f.flush()
        snaps[name] = g
        self.f.flush()
        if dist.rank == 0:
            write_xdmf(self.path, self.f)
        return name

    def truncate_after(self, step: int) -> list[str]:
        """Drop snapshots and diagnostics later than ``step`` (before a restart from it).

        Returns the names of snapshot groups that a kill left unable to be opened or unlinked:
        they stay in the file, skipped by every reader, and the new snapshots are numbered
        after them."""
        snaps = self.f["snapshots"]
        unreadable = []
        for name in sorted(snaps):
            g = open_snapshot(snaps, name)
            if g is None:
                unreadable.append(name)    # HDF5 can neither open nor unlink it: kept, skipped
            elif g.attrs["step"] > step or not is_complete(g):
                try:
                    del snaps[name]
                except (KeyError, ValueError, OSError):
                    # a header whose link count a kill left unwritten cannot be unlinked:
                    # unmarked, it is skipped like a half-written one
                    g.attrs["complete"] = False
                    unreadable.append(name)
        g = self.f["diagnostics"]
        keep = int(np.searchsorted(read_diagnostics(self.f)["step"], step, side="right"))
        for name in self.diag:
            g[name].resize(keep, axis=0)
        g.attrs["records"] = keep
        self.f.flush()
        return unreadable

    def append_diagnostics(self, recs: dict) -> None:
        """Append records (arrays of equal length, identical on every rank)."""
        k = len(recs["step"])
        if k == 0:
            return
        g = self.f["diagnostics"]
        n0 = int(g.attrs["records"])
        for name in self.diag:
            g[name].resize(n0 + k, axis=0)
        if self.dist.rank == 0:
            for name in self.diag:
                g[name][n0:n0 + k] = recs[name]
        self.f.flush()
        # the records count only now, as a snapshot counts only once marked complete
        g.attrs["records"] = n0 + k
        self.f.flush()

    def close(self) -> None:
        """Flush and close the file."""
        self.f.close()


def write_xdmf(h5path: str, f) -> str:
    """Write ``RUN.xdmf`` beside ``RUN.h5``: a temporal collection of Polyvertex grids, one per
    snapshot, with every scalar and each component of the vector and tensor fields.

    Written to a temporary name and renamed, so a reader never sees half a file.
    """
    base = os.path.basename(h5path)
    xpath = os.path.splitext(h5path)[0] + ".xdmf"
    grids = []
    for name in complete_snapshots(f):
        g = f["snapshots"][name]
        n = g["id"].shape[0]
        loc = f"{base}:/snapshots/{name}"
        attrs = []
        for label, (ds, col) in XDMF_SCALARS.items():
            if ds not in g:
                continue
            num, prec = _NUMBER[str(g[ds].dtype)]
            if col is None:
                item = (f'<DataItem Dimensions="{n}" NumberType="{num}" Precision="{prec}" '
                        f'Format="HDF">{loc}/{ds}</DataItem>')
            else:
                ncomp = g[ds].shape[1]
                item = (f'<DataItem ItemType="HyperSlab" Dimensions="{n} 1" Type="HyperSlab">'
                        f'<DataItem Dimensions="3 2" Format="XML">0 {col} 1 1 {n} 1</DataItem>'
                        f'<DataItem Dimensions="{n} {ncomp}" NumberType="{num}" '
                        f'Precision="{prec}" Format="HDF">{loc}/{ds}</DataItem></DataItem>')
            attrs.append(f'<Attribute Name="{label}" AttributeType="Scalar" Center="Node">'
                         f'{item}</Attribute>')
        grids.append(
            f'<Grid Name="{name}" GridType="Uniform"><Time Value="{float(g.attrs["tb"])!r}"/>'
            f'<Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>'
            f'<Geometry GeometryType="XY"><DataItem Dimensions="{n} 2" NumberType="Float" '
            f'Precision="8" Format="HDF">{loc}/x</DataItem></Geometry>'
            + "".join(attrs) + "</Grid>")
    text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0"><Domain>'
            '<Grid Name="psph" GridType="Collection" CollectionType="Temporal">\n'
            + "\n".join(grids) + "\n</Grid></Domain></Xdmf>\n")
    tmp = xpath + ".tmp"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, xpath)
    return xpath


def read_diagnostics(f) -> dict[str, np.ndarray]:
    """The diagnostics records of an open file written whole, as arrays of equal length.

    Parameters
    ----------
    f : h5py.File
        A psph output file.

    Returns
    -------
    dict
        name -> array of the first ``records`` entries (a file from before the attribute:
        the length of the shortest dataset); ``force/<wall>`` arrays are (n, 2).
    """
    g = f["diagnostics"]
    names = diagnostic_names(f)
    n = int(g.attrs["records"]) if "records" in g.attrs else min(g[k].shape[0] for k in names)
    return {k: g[k][:n] for k in names}


def diagnostic_names(f) -> list[str]:
    """Names of every dataset under ``/diagnostics`` of an open file, ``force/<wall>``
    included, in HDF5's order."""
    names = []
    f["diagnostics"].visititems(
        lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    return names


def is_complete(group) -> bool:
    """Whether a snapshot group was written to the end (attribute ``complete``)."""
    return bool(group.attrs.get("complete", False))


def open_snapshot(snaps, name: str):
    """The snapshot group ``name`` of the group ``snaps``, or None where it cannot be opened.

    A kill can leave a link whose object header never reached the disk; HDF5 then raises
    on opening it (``KeyError``, ``ValueError`` or ``OSError`` by version)."""
    try:
        return snaps[name]
    except (KeyError, ValueError, OSError):
        return None


def complete_snapshots(f) -> list[str]:
    """Sorted names of the complete snapshots of an open file (those that open and carry the
    ``complete`` mark)."""
    snaps = f["snapshots"]
    out = []
    for name in sorted(snaps):
        g = open_snapshot(snaps, name)
        if g is not None and is_complete(g):
            out.append(name)
    return out


def next_snapshot_number(snaps) -> int:
    """The number of the next snapshot: one past the highest name in use, readable or not."""
    return max((int(n) for n in snaps if n.isdigit()), default=-1) + 1


def read_snapshot(path: str, index: int | None = None):
    """Read one snapshot for a restart.

    Parameters
    ----------
    path : str
        Output file of an earlier run.
    index : int, optional
        Snapshot number (position in the sorted group names; negative counts from the end);
        default the last.

    Returns
    -------
    dict
        ``config`` (TOML text), ``my0``, ``attrs`` of the snapshot, its ``name``, and the
        particle arrays of :data:`SNAPSHOT_FIELDS`.
    """
    with h5py.File(path, "r") as f:
        names = complete_snapshots(f)
        if not names:
            raise OutputExists(f"{path}: holds no complete snapshot to restart from")
        k = len(names) - 1 if index is None else index
        try:
            name = names[k]
        except IndexError:
            raise OutputExists(f"{path}: no snapshot {k} (it holds {len(names)})") from None
        g = f["snapshots"][name]
        out = {key: g[key][:] for key in SNAPSHOT_FIELDS if key in g}
        out.update(config=f.attrs["config"], my0=float(f.attrs["my0"]), name=name,
                   attrs={a: g.attrs[a] for a in g.attrs})
    return out
