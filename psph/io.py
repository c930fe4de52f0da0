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

from . import derived
from .version import __version__
from .diagnostics import FIELDS as DIAG_FIELDS
from .fields import FIELDS
from .keys import ConfigError

#: Fields that a snapshot can hold (the registry's ``snapshot`` fields); a run writes those
#: it holds (:func:`snapshot_fields`).
SNAPSHOT_FIELDS = {k: f for k, f in FIELDS.items() if f.snapshot}


def snapshot_fields(parts) -> list[str]:
    """Names of the snapshot datasets of a run holding ``parts`` (``rank`` is derived)."""
    return [k for k in SNAPSHOT_FIELDS if k == "rank" or parts.has(k)]


#: Scalar columns of the state fields exposed to ParaView: name -> (dataset, column or None);
#: ``vx``, ``vy`` only where the snapshot has no ``velocity`` vector (psph.derived)
XDMF_SCALARS = {
    "id": ("id", None), "kind": ("kind", None), "rank": ("rank", None),
    "rho": ("rho", None), "p": ("p", None), "ed": ("ed", None), "mat": ("mat", None),
    "vx": ("v", 0), "vy": ("v", 1), "sxx": ("s", 0), "syy": ("s", 1), "sxy": ("s", 2),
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


class WriteFailed(RuntimeError):
    """The output cannot be written (the device is full, a quota is reached, the file went
    away); raised on every rank together, before anything of the snapshot is written, or
    after a write failed on this rank alone (:attr:`collective` False)."""

    def __init__(self, message: str, collective: bool = True):
        super().__init__(message)
        self.collective = collective


#: Bytes kept free beyond a snapshot's data: HDF5's object headers and attributes (about
#: 1 KiB a dataset), the diagnostics appended with it and the XDMF file beside it.
ROOM_MARGIN = 512 * 1024


def free_bytes(path: str) -> float:
    """Bytes free to an unprivileged writer on the device holding ``path`` (inf where the
    device does not say)."""
    try:
        st = os.statvfs(os.path.dirname(os.path.abspath(path)))
    except OSError:
        return float("inf")
    return float(st.f_bavail) * st.f_frsize


def os_cause(exc: OSError) -> str:
    """The cause of a failed write in a few words: HDF5's and MPI-IO's error stacks run over
    several lines; a full device is named as such."""
    text = " ".join(str(exc).split())
    if getattr(exc, "errno", None) == 28 or "No space left" in text:
        return "no space left on the device"
    if "Disk quota" in text or getattr(exc, "errno", None) == 122:
        return "disk quota exceeded"
    return text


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
        #: the derived fields written and their constants (psph.derived), on the first snapshot
        self._derived = None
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

    def save(self, sim, records: dict, attrs: dict | None = None, snapshot: bool = True):
        """Append the diagnostics ``records`` and write a snapshot (unless ``snapshot`` is
        false), after checking, on every rank together, that the device has room for both.

        Raises
        ------
        WriteFailed
            On every rank, before anything is written, where the device holding the file has
            less room than the snapshot needs; the file is left as it was.
        """
        p, dist = sim.parts, self.dist
        n = p.n_owned
        ng = int(np.count_nonzero(p.kind[:n] == 0))
        xdmf = os.path.splitext(self.path)[0] + ".xdmf"
        xdmf_bytes = os.path.getsize(xdmf) if dist.rank == 0 and os.path.exists(xdmf) else 0
        # the counts, the room seen from each rank and rank 0's XDMF file, in one message
        got = np.array(dist.allgather((ng, n - ng, free_bytes(self.path), xdmf_bytes)),
                       float).reshape(-1, 4)
        counts = got[:, :2].astype(np.int64)
        if snapshot:
            # the XDMF file is rewritten beside the old one, then renamed over it
            need = int(counts.sum()) * self.row_bytes(sim) + ROOM_MARGIN + 1.2 * got[0, 3]
            room = float(got[:, 2].min())
            if room < need:
                raise WriteFailed(f"{self.path}: no space left on the device for the next "
                                  f"snapshot (it needs about {need / 1e6:.3g} MB, "
                                  f"{room / 1e6:.3g} MB free)")
        try:
            self.append_diagnostics(records)
            return self.write_snapshot(sim, attrs, counts) if snapshot else None
        except OSError as exc:
            raise WriteFailed(f"{self.path} failed on rank {dist.rank}: {os_cause(exc)}",
                              collective=False) from None

    def finish(self, attrs: dict, deposits: list, ek_over_peak: float) -> None:
        """Write the run's closing attributes and deposits (:meth:`write_deposits`), then
        close the file."""
        try:
            for k, v in attrs.items():
                self.f.attrs[k] = v
            self.write_deposits(deposits, ek_over_peak)
            self.close()
        except OSError as exc:
            raise WriteFailed(f"{self.path} failed on rank {self.dist.rank}: {os_cause(exc)}",
                              collective=False) from None

    def derived_fields(self, sim) -> tuple:
        """The derived fields the snapshots hold and their constants (:mod:`psph.derived`),
        worked out on the first snapshot."""
        if self._derived is None:
            self._derived = (derived.chosen(sim.cfg), derived.constants(sim.cfg))
        return self._derived

    def row_bytes(self, sim) -> int:
        """Bytes of one particle's row of a snapshot: the state and the derived fields."""
        chosen = self.derived_fields(sim)[0]
        state = sum(np.dtype(FIELDS[k].dtype).itemsize * FIELDS[k].width
                    for k in snapshot_fields(sim.parts))
        return state + 8 * sum(max(derived.DERIVED[k].ncomp, 1) for k in chosen)

    def last_complete(self) -> str:
        """``snapshot NNNNNN (t_b = ...)``: the newest complete snapshot, or ``no snapshot``."""
        try:
            names = complete_snapshots(self.f)
            if names:
                tb = self.f["snapshots"][names[-1]].attrs["tb"]
                return f"snapshot {names[-1]} (t_b = {tb:.4g})"
        except (KeyError, ValueError, OSError):
            pass
        return "no snapshot"

    def write_snapshot(self, sim, attrs: dict | None = None, counts=None) -> str:
        """Write the owned particles of every rank as one snapshot group; return its name.

        The granular rows come first (every rank's, in rank order), then the boundary rows,
        so that each kind is one contiguous block (attribute ``n_granular``): the XDMF file
        shows them as two grids.  The state fields (:data:`SNAPSHOT_FIELDS`) are followed by
        the derived fields of ``output.fields`` (:mod:`psph.derived`).  ``attrs`` are extra
        attributes of the group (``guard``: the guard that stopped the run at this
        snapshot)."""
        p, dist = sim.parts, self.dist
        n = p.n_owned
        chosen, consts = self.derived_fields(sim)
        kind = p.kind[:n]
        order = np.argsort(kind, kind="stable")
        ng = int(np.count_nonzero(kind == 0))
        if counts is None:
            counts = np.array(dist.allgather((ng, n - ng)), np.int64).reshape(-1, 2)
        tot_g, total = int(counts[:, 0].sum()), int(counts.sum())
        # this rank's granular rows at off_g, its boundary rows at off_b
        off_g = int(counts[:dist.rank, 0].sum())
        off_b = tot_g + int(counts[:dist.rank, 1].sum())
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
        g.attrs["n_granular"] = tot_g
        for k, v in (attrs or {}).items():
            g.attrs[k] = v
        rows = {key: (np.full(n, dist.rank, np.int32) if key == "rank"
                      else getattr(p, key)[:n]) for key in snapshot_fields(p)}
        rows.update(derived.compute(chosen, sim, consts))
        for key, data in rows.items():
            f = FIELDS.get(key) or derived.DERIVED[key]
            dtype = f.dtype if key in FIELDS else "float64"
            shape = (total,) if f.ncomp == 0 else (total, f.ncomp)
            ds = g.create_dataset(key, shape=shape, dtype=dtype)
            ds.attrs["units"] = f.unit
            ds.attrs["description"] = f.doc
            data = data[order]
            if ng:
                ds[off_g:off_g + ng] = data[:ng]
            if n > ng:
                ds[off_b:off_b + n - ng] = data[ng:]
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

    def write_deposits(self, deposits: list, ek_over_peak: float) -> None:
        """The end's deposits (:func:`psph.diagnostics.deposit_report`, the same on every
        rank) as the group ``/deposit``: one subgroup a body, its extents as attributes;
        the first body's front and top also as the root attributes ``deposit_front`` and
        ``deposit_top``, and E_k over its peak as ``ek_over_peak``."""
        f = self.f
        if "deposit" in f:
            del f["deposit"]
        g = f.create_group("deposit")
        for k, b in enumerate(deposits):
            sub = g.create_group(f"{k:02d}_{b['name']}".replace("/", "_"))
            sub.attrs["name"] = b["name"]
            sub.attrs["rule"] = b["rule"]
            for key in ("back", "front", "top", "grains", "total"):
                sub.attrs[key] = b[key]
            if b["origin"] is not None:
                sub.attrs["origin"] = np.asarray(b["origin"], float)
        if deposits:
            f.attrs["deposit_front"] = deposits[0]["front"]
            f.attrs["deposit_top"] = deposits[0]["top"]
        f.attrs["ek_over_peak"] = ek_over_peak
        self.f.flush()

    def close(self) -> None:
        """Flush and close the file."""
        self.f.close()


def _slab(loc: str, ds, r0: int, n: int, cols=None) -> str:
    """An XDMF DataItem of rows [r0, r0 + n) of dataset ``ds`` (all its columns, or the one
    column ``cols``)."""
    num, prec = _NUMBER[str(ds.dtype)]
    whole = " ".join(map(str, ds.shape))
    if ds.ndim == 1:
        sel, dims = f"{r0} 1 {n}", f"{n}"
    elif cols is None:
        sel, dims = f"{r0} 0 1 1 {n} {ds.shape[1]}", f"{n} {ds.shape[1]}"
    else:
        sel, dims = f"{r0} {cols} 1 1 {n} 1", f"{n} 1"
    rank = ds.ndim if cols is None else 2
    return (f'<DataItem ItemType="HyperSlab" Dimensions="{dims}" Type="HyperSlab">'
            f'<DataItem Dimensions="3 {rank}" Format="XML">{sel}</DataItem>'
            f'<DataItem Dimensions="{whole}" NumberType="{num}" Precision="{prec}" '
            f'Format="HDF">{loc}/{ds.name.rsplit("/", 1)[1]}</DataItem></DataItem>')


def _grid(g, loc: str, label: str, r0: int, n: int) -> str:
    """One Polyvertex grid of rows [r0, r0 + n) of snapshot group ``g``."""
    attrs = []
    for lab, (key, col) in XDMF_SCALARS.items():
        if key in g and not (key == "v" and "velocity" in g):
            attrs.append((lab, "Scalar", _slab(loc, g[key], r0, n, col)))
    for key, fdef in derived.DERIVED.items():
        if key in g:
            attrs.append((key, fdef.xdmf, _slab(loc, g[key], r0, n)))
    for lab, value in (("time_s", g.attrs["time"]), ("tb", g.attrs["tb"])):
        attrs.append((lab, "Scalar", f'<DataItem Dimensions="1" NumberType="Float" '
                                     f'Precision="8" Format="XML">{float(value)!r}</DataItem>'))
    body = "".join(f'<Attribute Name="{lab}" AttributeType="{typ}" '
                   f'Center="{"Grid" if lab in ("time_s", "tb") else "Node"}">{item}</Attribute>'
                   for lab, typ, item in attrs)
    return (f'<Grid Name="{label}" GridType="Uniform">'
            f'<Time Value="{float(g.attrs["time"])!r}"/>'
            f'<Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>'
            f'<Geometry GeometryType="XY">{_slab(loc, g["x"], r0, n)}</Geometry>{body}</Grid>')


def write_xdmf(h5path: str, f) -> str:
    """Write ``RUN.xdmf`` beside ``RUN.h5`` for ParaView and VisIt: a temporal collection
    (times in seconds) of snapshots, each a spatial collection of two Polyvertex grids,
    ``granular`` and ``boundary`` (the snapshot's two blocks of rows), with the scalars, the
    velocity as a vector, the stress as a tensor, and t_b and the time in seconds as grid
    values.

    Written to a temporary name and renamed, so a reader never sees half a file.
    """
    base = os.path.basename(h5path)
    xpath = os.path.splitext(h5path)[0] + ".xdmf"
    steps = []
    for name in complete_snapshots(f):
        g = f["snapshots"][name]
        n = g["id"].shape[0]
        loc = f"{base}:/snapshots/{name}"
        if "n_granular" in g.attrs:
            ng = int(g.attrs["n_granular"])
            parts = [(lab, r0, k) for lab, r0, k in (("granular", 0, ng),
                                                     ("boundary", ng, n - ng)) if k > 0]
        else:       # a file from before the kinds were written as two blocks
            parts = [("particles", 0, n)]
        steps.append(f'<Grid Name="{name}" GridType="Collection" CollectionType="Spatial">'
                     f'<Time Value="{float(g.attrs["time"])!r}"/>'
                     + "".join(_grid(g, loc, lab, r0, k) for lab, r0, k in parts) + "</Grid>")
    text = ('<?xml version="1.0" ?>\n<Xdmf Version="2.0"><Domain>'
            '<Grid Name="psph" GridType="Collection" CollectionType="Temporal">\n'
            + "\n".join(steps) + "\n</Grid></Domain></Xdmf>\n")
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
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot be opened as a psph output file to restart from "
                          f"({exc})") from None
    with f:
        if "snapshots" not in f or "config" not in f.attrs:
            raise ConfigError(f"{path}: is an HDF5 file but not a psph output file (no "
                              f"/snapshots or config): nothing to restart from")
        names = complete_snapshots(f)
        if not names:
            raise ConfigError(f"{path}: holds no complete snapshot to restart from")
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
