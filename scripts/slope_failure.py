"""Does a bank steeper than the friction angle fail, and a flatter one stand?

Usage: .venv/bin/python scripts/slope_failure.py [RUN.h5] [--ranks 2]

Without RUN.h5, runs run/slope_failure.toml first (in a temporary folder).  For each body of
the scene (its grains told apart by their initial position inside its outline):

- the face angle of the free surface at the start and at the end: a straight line fitted to
  the surface (the top of the grains in bins of 2 d) between 10 % and 90 % of the bank's
  height, on the side of its toe at larger x;
- the largest displacement of a grain and the displacement of the crest (the grains within
  2 d of the top at the start), in units of d;
- the kinetic energy per grain at the end, against the start of its largest.
"""
from __future__ import annotations

import argparse
import os
import sys
import tomllib

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

from psph import geometry
import runs
from psph.config import load
from psph.io import complete_snapshots


def face_angle(x: np.ndarray, d: float, height: float, x_crest: float) -> float:
    """Angle (deg) of the surface's straight fit between 10 % and 90 % of ``height``, over
    the bins at x > x_crest (the face towards larger x)."""
    edges = np.arange(x_crest, x[:, 0].max() + 2 * d, 2 * d)
    idx = np.digitize(x[:, 0], edges) - 1
    cx, top = [], []
    for b in range(len(edges) - 1):
        ys = x[idx == b, 1]
        if len(ys):
            cx.append(0.5 * (edges[b] + edges[b + 1]))
            top.append(ys.max() + 0.5 * d)
    cx, top = np.array(cx), np.array(top)
    keep = (top > 0.1 * height) & (top < 0.9 * height)
    if keep.sum() < 3:
        return float("nan")
    slope = np.polyfit(cx[keep], top[keep], 1)[0]
    return float(np.degrees(np.arctan(-slope)))


def analyse(path: str) -> list[dict]:
    """The measures of the module docstring, one dict per body."""
    with h5py.File(path, "r") as f:
        cfg = load(None, [], data=tomllib.loads(f.attrs["config"]))
        names = complete_snapshots(f)
        g0, g1 = f["snapshots"][names[0]], f["snapshots"][names[-1]]
        o0, o1 = np.argsort(g0["id"][:]), np.argsort(g1["id"][:])
        kind = g0["kind"][:][o0]
        x0, x1 = g0["x"][:][o0][kind == 0], g1["x"][:][o1][g1["kind"][:][o1] == 0]
        v1 = g1["v"][:][o1][g1["kind"][:][o1] == 0]
        tb = float(g1.attrs["tb"])
    d = cfg.sph.d
    out = []
    for body in cfg.bodies:
        mine = geometry.inside(body.polygon, x0)
        a, b = x0[mine], x1[mine]
        height = float(a[:, 1].max() + 0.5 * d)
        top = a[:, 1] > height - 2 * d
        x_crest = float(a[top, 0].max())
        moved = np.hypot(*(b - a).T)
        out.append({
            "body": body.name, "grains": int(mine.sum()), "tb": tb,
            "angle_start_deg": face_angle(a, d, height, x_crest),
            "angle_end_deg": face_angle(b, d, height, x_crest - 0.5 * height),
            "max_moved_d": float(moved.max() / d),
            "crest_moved_d": float(moved[top].max() / d),
            "speed_end_max": float(np.hypot(*v1[mine].T).max()),
        })
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("run", nargs="?")
    ap.add_argument("--ranks", type=int, default=2)
    args = ap.parse_args()
    path = runs.shipped_run(args.run, "slope_failure", args.ranks)
    print("| body | grains | face angle at start (deg) | at the end (deg) | largest displacement (d) "
          "| crest displacement (d) | fastest grain at the end (m/s) | t_b |")
    print("|---|---|---|---|---|---|---|---|")
    for r in analyse(path):
        print(f"| {r['body']} | {r['grains']} | {r['angle_start_deg']:.1f} | {r['angle_end_deg']:.1f} "
              f"| {r['max_moved_d']:.2f} | {r['crest_moved_d']:.2f} | {r['speed_end_max']:.2g} "
              f"| {r['tb']:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
