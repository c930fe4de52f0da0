"""Steady mu(I) flow down an incline against Bagnold's analytic profile (docs/validation.md §7).

A periodic layer (scene.periodic_x) of the mu(I) model on a slope theta with
mu_s < tan(theta) < mu_2 flows, in the continuum, at the inertial number
I = I_0 (tan theta - mu_s) / (mu_2 - tan theta) at every depth, with
u(y) = (2/3) (I / d_g) sqrt(rho0 g cos(theta) / rho_s) (H^{3/2} - (H - y)^{3/2}) and a depth
average of 3/5 of the surface speed, H the layer's depth: its rows at the start (ny =
round(H0/row) rows of the periodic lattice, within half a row of scene.height: 19.92 mm for
2 cm at d = 1 mm).  This runs the layer and prints, at every snapshot, its mean speed and
the RMS of its row-averaged profile against Bagnold's (relative to the analytic surface
speed).  Usage:

    .venv/bin/python scripts/bagnold.py [--theta 25] [--tb 30] [--set KEY=VALUE ...]
"""
from __future__ import annotations

import argparse
import math
import sys

import numpy as np

import psph
from psph.config import load


def bagnold(y, depth, theta_deg, mu_s, mu_2, i0, grain_d, rho0, rho_s, g):
    """Bagnold's steady velocity u(y) of a mu(I) layer of ``depth`` on a slope (m/s)."""
    t = math.tan(math.radians(theta_deg))
    i_num = i0 * (t - mu_s) / (mu_2 - t)
    c = (2.0 / 3.0) * (i_num / grain_d) * math.sqrt(rho0 * g * math.cos(math.radians(theta_deg))
                                                    / rho_s)
    return c * (depth ** 1.5 - np.clip(depth - y, 0.0, None) ** 1.5)


def layer_flow(theta, tb, overrides=()):
    """Run the periodic mu(I) layer on a slope ``theta`` (deg) to t_b = ``tb`` with the
    ``section.key=value`` strings ``overrides``; on rank 0, returns the analytic surface
    speed and, for every snapshot, (t_b, mean speed / Bagnold's depth average, the profile's
    RMS against Bagnold's / the surface speed, the top in m); None on other ranks."""
    base = ["scene.periodic_x=true", 'scene.walls=["floor"]', "scene.length=0.03",
            "scene.height=0.02", "sph.d=1e-3", "sph.cs=20.0", 'material.model="mu_i"',
            'sph.gradient_correction="strain"', f"scene.slope_deg={theta}",
            f"time.tb_end={tb}", "output.snapshot_every_tb=5"]
    cfg = load(None, base + list(overrides))
    mat, sc = cfg.material, cfg.scene
    if not mat.mu_s < math.tan(math.radians(theta)) < mat.mu_2:
        sys.exit(f"bagnold: tan(theta) must lie between mu_s = {mat.mu_s} and mu_2 = {mat.mu_2}")
    result = psph.run({}, set=base + list(overrides))
    if result.rank:
        return None
    dy = cfg.sph.d * math.sqrt(3.0) / 2.0 if sc.lattice == "hex" else cfg.sph.d
    # the layer's depth is its rows at the start (within half a row of H0): Bagnold's for it
    g0 = result.snapshots[0]
    depth = len(np.unique(np.floor(g0["x"][g0["kind"] == 0][:, 1] / dy))) * dy
    args = (depth, theta, mat.mu_s, mat.mu_2, mat.i0, mat.grain_d, cfg.rho0, mat.rho_s,
            sc.g)
    u_top = float(bagnold(np.array([depth]), *args)[0])
    rows_out = []
    for g in result.snapshots:
        gran = g["kind"] == 0
        x, v = g["x"][gran], g["v"][gran]
        rows = np.floor(x[:, 1] / dy).astype(int)
        keep = [r for r in range(int(round(depth / dy))) if np.any(rows == r)]
        prof = np.array([v[rows == r, 0].mean() for r in keep])
        yr = (np.array(keep) + 0.5) * dy
        rms = np.sqrt(np.mean((prof - bagnold(yr, *args)) ** 2)) / u_top
        rows_out.append((float(g["tb"]), float(v[:, 0].mean() / (0.6 * u_top)), float(rms),
                         float(x[:, 1].max())))
    return u_top, rows_out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--theta", type=float, default=25.0)
    ap.add_argument("--tb", type=float, default=30.0)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    a = ap.parse_args()
    got = layer_flow(a.theta, a.tb, a.overrides)
    if got is None:
        return
    u_top, rows = got
    print(f"theta {a.theta} deg: analytic depth-averaged speed {0.6 * u_top:.4g} m/s, "
          f"surface {u_top:.4g} m/s")
    for tb, ratio, rms, top in rows:
        print(f"t_b {tb:6.2f}  mean u {ratio * 0.6 * u_top:8.4f} m/s ({ratio:6.3f} of "
              f"analytic)  profile RMS {rms:6.3f} of the surface speed  top {top * 1e3:6.2f} mm")


if __name__ == "__main__":
    main()
