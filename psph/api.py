"""The in-process Python API: ``result = psph.run(scene, set={...}, output=None)``.

One call builds the configuration, runs the scene on the ranks of a communicator (one
process, or every rank under ``mpirun``) and returns a :class:`Result` holding the
diagnostics as numpy arrays, the snapshots (read from the file when asked for), each body's
deposit and the force on each wall.  docs/api.md has a worked example that the tests run.
"""
from __future__ import annotations

import os
import tempfile
import tomllib
import warnings

import h5py
import numpy as np

from .config import Config, ConfigError, _toml_value, load
from .io import complete_snapshots, read_diagnostics

__all__ = ["run", "Result", "Snapshots", "View"]


class View:
    """What an observer sees every ``every`` steps: the time, the step and this rank's
    particles.

    Attributes
    ----------
    step : int
        Steps taken.
    t, tb : float
        Time in seconds and in t_b = t / sqrt(H0/g).
    """

    def __init__(self, sim):
        self._sim = sim
        self.step = sim.step_count
        self.t = sim.t
        self.tb = sim.tb

    def owned(self, field: str) -> np.ndarray:
        """A copy of this rank's owned rows of a particle field (``x``, ``v``, ``p``, ``s``,
        ``rho``, ``kind``, ``id``, ...)."""
        p = self._sim.parts
        return getattr(p, field)[:p.n_owned].copy()

    def kinetic_energy(self) -> float:
        """Sum m |v|^2 / 2 over this rank's granular particles, J/m (no reduction)."""
        p = self._sim.parts
        n = p.n_owned
        g = p.kind[:n] == 0
        return float(0.5 * np.sum(p.m[:n][g] * np.sum(p.v[:n][g] ** 2, axis=1)))


class Snapshots:
    """The complete snapshots of a run's file, read one at a time when indexed.

    ``len(snaps)``, ``snaps[k]`` (a dict of arrays: ``x``, ``v``, ``p``, ``kind``, ...,
    plus ``time``, ``tb``, ``step``; negative k counts from the end), ``snaps.times_tb``.
    """

    def __init__(self, path: str | None):
        self.path = path
        if path is None:
            self.names = []
            self.times_tb = np.zeros(0)
            return
        with h5py.File(path, "r") as f:
            self.names = complete_snapshots(f)
            self.times_tb = np.array([f["snapshots"][n].attrs["tb"] for n in self.names])

    def __len__(self) -> int:
        return len(self.names)

    def __getitem__(self, k: int) -> dict:
        name = self.names[k]
        with h5py.File(self.path, "r") as f:
            g = f["snapshots"][name]
            out = {key: g[key][:] for key in g}
            out.update({a: g.attrs[a] for a in ("time", "tb", "step")}, name=name)
        return out


class Result:
    """What :func:`run` returns.

    Attributes
    ----------
    config : Config
        The resolved configuration.
    path : str or None
        The output file (a temporary one, removed with the Result, where ``output`` was None).
    diagnostics : dict of ndarray
        Every diagnostics series (``tb``, ``Ek``, ``Ep``, ``runout``, ..., ``force/<wall>``
        as (n, 2)), one entry a record.
    forces : dict of ndarray
        ``diagnostics["force/<name>"]`` by wall or boundary name, N/m, (n, 2).
    deposit : list of dict
        Each body's deposit at the end (:func:`psph.diagnostics.deposit_report`).
    snapshots : Snapshots
        The snapshots, read when indexed.
    status : str
        ``"done"`` (ran to its end), ``"stopped"`` (a signal or the wall-time limit) or
        ``"guard"`` (a run-time guard stopped it; ``summary["guard"]`` names it).
    summary : dict
        The driver's summary (steps, wall time, final record, time per phase, ...).
    rank : int
        This process's rank (under mpirun every rank holds the same Result; print on 0).
    """

    def __init__(self, cfg: Config, path, summary: dict, tmpdir=None, rank: int = 0):
        self.config = cfg
        self.rank = rank
        self.path = path
        self._tmpdir = tmpdir          # kept alive as long as the Result
        self.summary = {k: v for k, v in summary.items() if k not in ("sim", "diag")}
        if path is not None:
            with h5py.File(path, "r") as f:
                self.diagnostics = read_diagnostics(f)
        else:
            self.diagnostics = {k: np.asarray(v) for k, v in summary["diag"].records.items()}
        self.forces = {k.split("/", 1)[1]: v for k, v in self.diagnostics.items()
                       if k.startswith("force/")}
        self.deposit = summary["deposits"]
        self.snapshots = Snapshots(path)
        self.status = ("guard" if summary["guard"] else
                       "stopped" if summary["stopped_by"] else "done")

    @property
    def tb(self) -> np.ndarray:
        """``diagnostics["tb"]``."""
        return self.diagnostics["tb"]

    @property
    def ek(self) -> np.ndarray:
        """``diagnostics["Ek"]``."""
        return self.diagnostics["Ek"]

    @property
    def ep(self) -> np.ndarray:
        """``diagnostics["Ep"]``."""
        return self.diagnostics["Ep"]

    def __repr__(self) -> str:
        f = self.summary["final"]
        return (f"<psph.Result {self.status} at t_b {f['tb']:.3f}: {self.summary['steps']} "
                f"steps, E_k/peak {self.summary['ek_over_peak']:.2g}, {len(self.snapshots)} "
                f"snapshots in {self.path}>")


def _layers(scene, overrides):
    """(path, data, override strings) for :func:`psph.config.load`."""
    from .cli import default_scene
    if isinstance(overrides, dict):
        sets = [f"{k}={_toml_value(v)}" for k, v in overrides.items()]
    else:
        sets = list(overrides or ())
    if scene is None:
        return None, default_scene(sets), sets
    if isinstance(scene, dict):
        return None, scene, sets
    if isinstance(scene, (str, os.PathLike)):
        return os.fspath(scene), None, sets
    raise ConfigError(f"psph.run: scene = {scene!r}: expected a TOML file's path, a dict of "
                      f"sections or None (the built-in default scene)")


def run(scene=None, set=None, output=None, *, overwrite: bool = False,
        observe=None, every: int = 100, progress: bool = False, comm=None) -> Result:
    """Run a scene in this process (on every rank of ``comm`` under mpirun).

    Parameters
    ----------
    scene : str, path, dict or None
        A TOML scene file, a dict of sections (``{"sph": {"d": 4e-3}, ...}``, with
        ``"body"``/``"boundary"`` lists of tables as in a file), or None for the built-in
        default scene of ``python -m psph``.
    set : dict or list of str, optional
        Overrides, ``{"sph.d": 4e-3}`` or ``["sph.d=4e-3"]``, applied last.
    output : str, optional
        The HDF5 file to write; None writes to a temporary file that lives as long as the
        Result (copy it to keep it).
    overwrite : bool
        Replace an existing ``output``.
    observe : callable, optional
        ``observe(view)`` with a :class:`View`, every ``every`` steps on every rank.
    every : int
        Steps between observer calls.
    progress : bool
        Print the progress lines and the summary (rank 0).
    comm : mpi4py communicator, optional
        Default ``MPI.COMM_WORLD``.

    Returns
    -------
    Result

    Raises
    ------
    ConfigError
        A bad scene, key or value (one line naming it), before any work.
    """
    from .decomposition import Distributor
    from .driver import run as drive

    path, data, sets = _layers(scene, set)
    cfg = load(path, sets, data=data, data_source="psph.run")
    if every < 1:
        raise ConfigError(f"psph.run: every = {every!r}: must be >= 1")
    dist = Distributor(comm)
    if dist.rank == 0:
        for line in cfg.moved:
            # a key under its old name: read under its new one, and said once
            warnings.warn(line.removeprefix("psph: warning: "), FutureWarning, stacklevel=2)
    from .config import check_ranks
    err = check_ranks(cfg, dist.size)
    if err:
        raise ConfigError(err)
    output, tmp = _output_file(output, overwrite, dist)
    observers = ((every, lambda sim: observe(View(sim))),) if observe else ()
    summary = drive(cfg, dist, output, quiet=not progress, report=progress,
                    observers=observers)
    dist.barrier()
    if summary.get("write_error"):
        from .io import WriteFailed
        raise WriteFailed(summary["write_error"])
    return Result(cfg, output, summary, tmp, dist.rank)


def _output_file(output, overwrite: bool, dist):
    """(the run file's path, the temporary folder that holds it or None): ``output``, checked
    on rank 0 (:class:`psph.io.OutputExists` on every rank where it may not be written), or a
    file in a new temporary folder."""
    from .io import OutputExists, check_writable

    if output is None:
        tmp = tempfile.TemporaryDirectory(prefix="psph-") if dist.rank == 0 else None
        return dist.bcast(os.path.join(tmp.name, "run.h5") if tmp else None), tmp
    output = os.fspath(output)
    msg = None
    if dist.rank == 0:
        try:
            check_writable(output, overwrite)
        except OutputExists as exc:
            msg = str(exc)
    msg = dist.bcast(msg)
    if msg:
        raise OutputExists(msg)
    return output, None


def scene_dict(path: str) -> dict:
    """A scene file's sections as a dict (to change and pass to :func:`run`)."""
    with open(path, "rb") as fh:
        return tomllib.load(fh)
