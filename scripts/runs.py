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


def run_psph(path, overrides, scene=None, ranks=1, reuse=False):
    """Run one scene into ``path`` unless ``reuse`` and it exists; return ``path``."""
    if reuse and os.path.exists(path):
        return path
    cmd = [PY, "-m", "psph", "--quiet", "--overwrite", "--output", path]
    if scene:
        cmd.insert(3, scene)
    for o in overrides:
        cmd += ["--set", o]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{r.stderr[-3000:]}")
    return path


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
