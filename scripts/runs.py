"""Helpers for the validation and sweep scripts: run psph in subprocesses, read results."""
import os
import subprocess
import tempfile
import tomllib
from concurrent.futures import ThreadPoolExecutor

import h5py
import numpy as np

from psph.diagnostics import deposit_extent
from psph.io import complete_snapshots, read_diagnostics

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = os.path.join(ROOT, ".venv", "bin", "python")


def parse_sweep_args(ap):
    """Add the options every sweep script shares, parse, and create the output folder."""
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    help="extra section.key=value for every run")
    ap.add_argument("--outdir", default=os.path.join(ROOT, "docs", "figures"))
    ap.add_argument("--tag", default="", help="suffix of the output names (use --tag=_x)")
    ap.add_argument("--reuse", action="store_true", help="keep run files that exist")
    ap.add_argument("--jobs", type=int, default=2, help="runs at a time")
    args = ap.parse_args()
    os.makedirs(args.outdir, exist_ok=True)
    return args


def shipped_run(path, name, ranks):
    """``path`` if given (a run file to read), else a fresh run of ``run/NAME.toml`` on
    ``ranks`` ranks into a scratch folder; return the run file's path."""
    if path is not None:
        return path
    return run_psph(os.path.join(tempfile.mkdtemp(), f"{name}.h5"), [],
                    scene=os.path.join(ROOT, "run", f"{name}.toml"), ranks=ranks)


#: how a script starts psph: this checkout's interpreter, or ``PSPH_CMD`` (say, another
#: checkout's ``PYTHONPATH=... python -m psph``)
PSPH = os.environ.get("PSPH_CMD", f"{PY} -m psph").split()


def launch(path, overrides, scene=None, ranks=1, ok=(0,), capture=True):
    """The one launcher of the scripts: run psph on ``scene`` (the built-in default when
    None) with the ``section.key=value`` ``overrides`` into ``path``, on ``ranks`` ranks
    (mpirun); return the finished process.  An exit status outside ``ok`` raises, with the
    end of stderr."""
    cmd = [*PSPH, "--quiet", "--overwrite", "--output", path]
    if scene:
        cmd.insert(len(PSPH), scene)
    for o in overrides:
        cmd += ["--set", o]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=capture, text=True)
    if r.returncode not in ok:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}):\n"
                           f"{(r.stderr or '')[-3000:]}")
    return r


def run_psph(path, overrides, scene=None, ranks=1, reuse=False):
    """Run one scene into ``path`` unless ``reuse`` and it exists; return ``path``."""
    if not (reuse and os.path.exists(path)):
        launch(path, overrides, scene, ranks)
    return path


def last_snapshot(path, names=("id", "kind", "x", "v")):
    """The one reader of the scripts: the fields ``names`` of the last complete snapshot of
    the run file ``path``, and its configuration (a dict of sections), its attributes
    (``tb``, ``step``, ...)."""
    with h5py.File(path, "r") as f:
        g = f["snapshots"][complete_snapshots(f)[-1]]
        out = {k: g[k][:] for k in names}
        return out, tomllib.loads(f.attrs["config"]), dict(g.attrs)


def run_all(jobs, n_parallel=2):
    """Run ``jobs`` (dicts of run_psph's arguments), ``n_parallel`` at a time."""
    with ThreadPoolExecutor(n_parallel) as ex:
        return list(ex.map(lambda j: run_psph(**j), jobs))


def results(path):
    """Final diagnostics, the E_p(t_b) curve, cost and configuration of a run file."""
    with h5py.File(path, "r") as f:
        d = read_diagnostics(f)
        # the scalar series (the wall forces are (n, 2) series, read by the plot)
        out = {k: float(v[-1]) for k, v in d.items() if np.ndim(v) == 1}
        out["tb_curve"] = d["tb"]
        out["Ep_curve"] = d["Ep"]
        out["wall_s"] = float(f.attrs["wall_s"])
        out["steps"] = int(f.attrs["steps"])
        out["wall_hits"] = int(f.attrs.get("wall_hits", -1))
        g = f["snapshots"][complete_snapshots(f)[-1]]
        out["n"] = int(g["id"].shape[0])
        out["config"] = f.attrs["config"]
        if "deposit_front" in f.attrs:
            out["front"] = float(f.attrs["deposit_front"])
            out["top"] = float(f.attrs["deposit_top"])
        else:   # a file from before the run summary measured the deposit
            x = g["x"][:][g["kind"][:] == 0]
            d = float(tomllib.loads(out["config"])["sph"]["d"])
            out["front"], out["top"] = deposit_extent(x, d)
    return out


def ep_error(a, b):
    """RMS difference of two E_p(t_b) curves on the common t_b range (b's grid)."""
    hi = min(a["tb_curve"][-1], b["tb_curve"][-1])
    t = b["tb_curve"][b["tb_curve"] <= hi]
    return float(np.sqrt(np.mean((np.interp(t, a["tb_curve"], a["Ep_curve"]) -
                                  np.interp(t, b["tb_curve"], b["Ep_curve"])) ** 2)))
