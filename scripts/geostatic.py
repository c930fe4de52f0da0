"""The geostatic test: does sand at rest carry its weight in its stress?

Usage: .venv/bin/python scripts/geostatic.py [--d 0.002] [--tb 4] [--set section.key=value ...]
       [--file RUN.h5]

A periodic layer 4 cm long and 2 cm deep settles on a flat floor (``scene.periodic_x``), then
the last snapshot's vertical stress -sigma_yy = P - s_yy of every grain deeper than 3 d is
compared with the weight above it, rho0 g depth, depth measured from the top row's centre
plus half a row (the lattice's share of the surface row).  A layer at rest carries its
weight: 1.  Also printed: the floor's mean force over the last t_b against the grains' weight
(sum m g), and their mass against rho0 L0 H0 (the mass per unit area).  Compares with the analytic
answer, no stored output.

``--settled RUN.h5`` reads a settled deposit instead (the default scene run to rest): over the
grains deeper than 3 d below the local surface (the top of the material over the bins 2 d wide
around each grain), P against the lithostatic rho0 g depth, the largest ratio and the share
above 1.5 and 2 (pressure noise).
"""
import argparse
import os
import tempfile

import h5py
import numpy as np

from runs import last_snapshot, launch

LAYER = ["scene.length=0.04", "scene.height=0.02", 'scene.walls=["floor"]',
         "scene.periodic_x=true"]


def ratios(path: str) -> tuple[np.ndarray, float, float]:
    """(-sigma_yy / (rho0 g depth) of the grains deeper than 3 d, the floor's mean vertical
    force over the last t_b against the grains' weight, their mass against rho0 L0 H0) of
    run file ``path``."""
    snap, cfg, _ = last_snapshot(path, ("kind", "x", "p", "s", "m"))
    g = cfg["scene"]["g"]
    d = cfg["sph"]["d"]
    rho0 = (1.0 - cfg["material"]["porosity"]) * cfg["material"]["rho_s"]
    k = snap["kind"] == 0
    y = snap["x"][k, 1]
    row = d * (np.sqrt(3.0) / 2.0 if cfg["scene"]["lattice"] == "hex" else 1.0)
    depth = y.max() + 0.5 * row - y
    deep = depth > 3.0 * d
    sig = (snap["p"][k] - snap["s"][k, 1])[deep]
    mass = snap["m"][k].sum()
    with h5py.File(path, "r") as f:
        tb = f["diagnostics/tb"][:]
        fy = f["diagnostics/force/floor"][:, 1]
    late = tb >= tb[-1] - 1.0
    floor = float(-fy[late].mean())
    area = cfg["scene"]["length"] * cfg["scene"]["height"]
    return sig / (rho0 * g * depth[deep]), floor / (mass * g), mass / (rho0 * area)


def _settled(path: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P, -sigma_yy, rho0 g depth) of the grains deeper than 3 d below the local surface (the
    top of the material over the bins 2 d wide around each grain, plus d/2) in the last
    snapshot of run file ``path``."""
    snap, cfg, _ = last_snapshot(path, ("kind", "x", "p", "s"))
    d = cfg["sph"]["d"]
    rho0 = (1.0 - cfg["material"]["porosity"]) * cfg["material"]["rho_s"]
    k = snap["kind"] == 0
    x, p, syy = snap["x"][k], snap["p"][k], snap["s"][k, 1]
    b = np.floor(x[:, 0] / (2.0 * d)).astype(int)
    b -= b.min()
    top = np.full(b.max() + 3, -np.inf)
    np.maximum.at(top, b + 1, x[:, 1])
    surf = np.maximum(np.maximum(top[b], top[b + 1]), top[b + 2]) + 0.5 * d
    depth = surf - x[:, 1]
    deep = depth > 3.0 * d
    return p[deep], (p - syy)[deep], rho0 * cfg["scene"]["g"] * depth[deep]


def settled_pressure(path: str) -> tuple[int, float, float, float]:
    """(grains deeper than 3 d, largest P / (rho0 g depth), share above 1.5, share above 2)
    of the last snapshot of run file ``path``, depth below the local surface."""
    p, _, lith = _settled(path)
    r = p / lith
    return len(r), float(r.max()), float((r > 1.5).mean()), float((r > 2.0).mean())


def settled_vertical_stress(path: str) -> float:
    """Median of -sigma_yy / (rho0 g depth) over the grains deeper than 3 d below the local
    surface in the last snapshot of run file ``path``: 1 in sand at rest under a surface of
    gentle slope (the weight of the column above each grain)."""
    _, sig, lith = _settled(path)
    return float(np.median(sig / lith))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--d", type=float, default=0.002)
    ap.add_argument("--tb", type=float, default=4.0)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--file", help="measure this run file instead of running")
    ap.add_argument("--settled", help="a settled deposit's run file: its pressure noise")
    args = ap.parse_args()
    if args.settled:
        n, rmax, over15, over2 = settled_pressure(args.settled)
        print(f"P/(rho0 g depth) over {n} grains deeper than 3 d: largest {rmax:.3f}, "
              f"{100 * over15:.2f} % above 1.5, {100 * over2:.2f} % above 2")
        return
    path = args.file
    if path is None:
        path = os.path.join(tempfile.mkdtemp(), "layer.h5")
        launch(path, LAYER + [f"sph.d={args.d}", f"time.tb_end={args.tb}"] + args.overrides)
    r, floor, mass = ratios(path)
    q1, med, q3 = np.percentile(r, [25, 50, 75])
    print(f"-sigma_yy/(rho0 g depth) over {len(r)} grains deeper than 3 d: median {med:.4f}, "
          f"IQR {q1:.4f}-{q3:.4f} ({q3 - q1:.4f}); floor force / weight {floor:.4f}; "
          f"mass / (rho0 L0 H0) {mass:.4f}")


if __name__ == "__main__":
    main()
