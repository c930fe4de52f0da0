"""The force of a granular flow on a barrier against the momentum flux of the incoming flow.

Usage: .venv/bin/python scripts/barrier_force.py [RUN.h5] [--barrier NAME] [--window 0.02]

Without RUN.h5, runs run/barrier_impact.toml on 2 ranks first (to barrier_impact.h5 in a
temporary folder).  From the file:

- the force history on the barrier, /diagnostics/force/<NAME> (x, the component along the
  flow): its peak and the peak's t_b, the same of the force averaged over 0.1 t_b (SPH's
  pressure noise), and its mean over the last 0.1 t_b (the deposit's static push);
- the incoming flow, from the snapshots: in a window of the given length ending one window
  before the barrier's upstream face, the flow depth h (the top of the grains, max y + d/2)
  and the depth-averaged velocity u (mean u_x of the grains there), at the last snapshot
  before the front reaches the barrier's face; the momentum-flux estimate rho0 h u^2 and the
  hydrostatic thrust rho0 g h^2 / 2 of that flow (per unit width);
- the ratio of the peak force to rho0 h u^2.
"""
from __future__ import annotations

import argparse
import os
import sys
import tomllib

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

import runs
from psph.config import load
from psph.io import complete_snapshots, read_diagnostics


def analyse(path: str, name: str, window: float) -> dict:
    """The measures of the module docstring, from a run file."""
    with h5py.File(path, "r") as f:
        cfg = load(None, [], data=tomllib.loads(f.attrs["config"]))
        diag = read_diagnostics(f)
        snaps = [(float(f["snapshots"][n].attrs["tb"]), f["snapshots"][n]["x"][:],
                  f["snapshots"][n]["v"][:], f["snapshots"][n]["kind"][:])
                 for n in complete_snapshots(f)]
    b = next(b for b in cfg.boundaries if b.name == name)
    face = min(p[0] for p in b.points)
    d = cfg.sph.d
    tb, fx = diag["tb"], diag[f"force/{name}"][:, 0]
    k = int(np.argmax(fx))
    # the pressure noise of SPH: the force averaged over 0.1 t_b as well
    n_avg = max(1, int(round(0.1 / np.median(np.diff(tb)))))
    smooth = np.convolve(fx, np.ones(n_avg) / n_avg, mode="same")
    ks = int(np.argmax(smooth))
    lo, hi = face - 2 * window, face - window
    arrival = None
    for t, x, v, kind in snaps:
        g = kind == 0
        if (x[g, 0] > face - d).any():
            break
        sel = g & (x[:, 0] > lo) & (x[:, 0] < hi)
        if sel.sum() >= 3:
            arrival = (t, float(x[sel, 1].max() + 0.5 * d), float(v[sel, 0].mean()))
    out = {"peak_N_per_m": float(fx[k]), "peak_tb": float(tb[k]),
           "peak_smooth_N_per_m": float(smooth[ks]), "peak_smooth_tb": float(tb[ks]),
           "end_N_per_m": float(np.mean(fx[-n_avg:])),
           "rho0": cfg.rho0, "g": cfg.scene.g}
    if arrival:
        t, h, u = arrival
        out.update(arrival_tb=t, h_m=h, u_m_per_s=u, flux_N_per_m=cfg.rho0 * h * u * u,
                   hydrostatic_N_per_m=0.5 * cfg.rho0 * cfg.scene.g * h * h)
        out["peak_over_flux"] = out["peak_N_per_m"] / out["flux_N_per_m"]
        out["smooth_over_flux"] = out["peak_smooth_N_per_m"] / out["flux_N_per_m"]
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("run", nargs="?")
    ap.add_argument("--barrier", default="barrier")
    ap.add_argument("--window", type=float, default=0.02, help="m")
    ap.add_argument("--ranks", type=int, default=2)
    args = ap.parse_args()
    path = runs.shipped_run(args.run, "barrier_impact", args.ranks)
    r = analyse(path, args.barrier, args.window)
    print(f"peak force on {args.barrier!r}: {r['peak_N_per_m']:.2f} N/m at t_b {r['peak_tb']:.2f} "
          f"(averaged over 0.1 t_b: {r['peak_smooth_N_per_m']:.2f} N/m at t_b "
          f"{r['peak_smooth_tb']:.2f}); at the end {r['end_N_per_m']:.2f} N/m")
    if "flux_N_per_m" in r:
        print(f"incoming flow at t_b {r['arrival_tb']:.2f}: h = {1e3 * r['h_m']:.1f} mm, "
              f"u = {r['u_m_per_s']:.3f} m/s; rho0 h u^2 = {r['flux_N_per_m']:.2f} N/m, "
              f"rho0 g h^2/2 = {r['hydrostatic_N_per_m']:.2f} N/m; peak / (rho0 h u^2) = "
              f"{r['peak_over_flux']:.2f} ({r['smooth_over_flux']:.2f} averaged)")
    else:
        print("the flow never filled the window before the barrier")
    return 0


if __name__ == "__main__":
    sys.exit(main())
