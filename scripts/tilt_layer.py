"""A periodic layer tilted slowly, then held: does it stay at rest below its static angle?

Usage: .venv/bin/python scripts/tilt_layer.py [--theta 23] [--step 1] [--per 1] [--hold 20]
           [--set KEY=VALUE ...]

The layer of docs/validation.md §7 (Drucker-Prager, phi = 28 deg, psi = 0, the strain-rate
correction, Cs = 20 m/s, d = 1 mm, 0.04 m long and 0.01 m deep, periodic along the floor)
first settles on a level floor for t_b = 2. The floor is then tilted by ``--step`` degrees
every ``--per`` t_b up to ``--theta``, as on a tilting table: each stage restarts from the
last snapshot of the one before with the slope turned (the state is carried bitwise; only
``scene.slope_deg`` changes). At ``--theta`` it is held for ``--hold`` t_b. Prints the
largest displacement of the top row in each tilting stage, while tilting and while held,
in units of d; then, row by row from the floor, the row's mean move along the slope while
held (d), the normal stress, the pressure and the shear stress it carries at the end against
the weight above it, -sigma_yy / (w cos theta), P / (w cos theta) and sigma_xy / (w sin theta)
(w the weight per length of the grains above the row's centre), and its median sqrt(J2)/P
against the yield surface's 3 alpha_phi. Moves are taken modulo the period (into +-L/2): a
layer that flows further than half its length shows the remainder.
"""
import argparse
import os
import tempfile

import numpy as np


from psph.config import load
from psph.decomposition import Distributor
from psph.driver import run
from psph.io import read_snapshot
from runs import last_snapshot

BASE = ["scene.periodic_x=true", 'scene.walls=["floor"]', "scene.length=0.04",
        "scene.height=0.01", "sph.d=1e-3", "sph.cs=20.0", 'material.model="drucker_prager"',
        'sph.gradient_correction="strain"', "output.snapshot_every_tb=1"]


def last_positions(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Positions sorted by id and the granular mask of the last snapshot of ``path``."""
    g, _, _ = last_snapshot(path, ("id", "kind", "x"))
    o = np.argsort(g["id"])
    return g["x"][o], g["kind"][o] == 0


def row_report(held_from: str, held_to: str, d: float, period: float, theta: float,
               g: float) -> None:
    """Print the per-row table of the module's docstring for the hold ``held_from`` ->
    ``held_to`` (run files), gravity's magnitude ``g``."""
    a, _, _ = last_snapshot(held_from, ("id", "kind", "x"))
    b, _, _ = last_snapshot(held_to, ("id", "kind", "x", "m", "p", "s"))
    oa, ob = np.argsort(a["id"]), np.argsort(b["id"])
    gran = b["kind"][ob] == 0
    x0, x1 = a["x"][oa][gran], b["x"][ob][gran]
    m, p, s = b["m"][ob][gran], b["p"][ob][gran], b["s"][ob][gran]
    # rows of the hexagonal lattice, d sqrt(3)/2 apart, counted from the floor
    row = np.rint((x0[:, 1] - x0[:, 1].min()) / (d * np.sqrt(3.0) / 2.0)).astype(int)
    dx = (x1[:, 0] - x0[:, 0] + 0.5 * period) % period - 0.5 * period
    th = np.radians(theta)
    j2 = np.sqrt(0.5 * (s[:, 0] ** 2 + s[:, 1] ** 2) + s[:, 2] ** 2)
    print("row  move (d)  -s_yy/(w cos)  P/(w cos)  s_xy/(w sin)  sqrt(J2)/P")
    for r in range(row.max() + 1):
        k = row == r
        w = g * (m[row > r].sum() + 0.5 * m[k].sum()) / period
        syy = np.median(p[k] - s[k, 1])
        sxy = np.median(s[k, 2])
        print(f"{r:3d}  {dx[k].mean() / d:8.3f}  {syy / (w * np.cos(th)):13.3f}  "
              f"{np.median(p[k]) / (w * np.cos(th)):9.3f}  "
              f"{sxy / (w * np.sin(th)) if th else 0.0:12.3f}  {np.median(j2[k] / p[k]):10.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--theta", type=float, default=23.0)
    ap.add_argument("--step", type=float, default=1.0)
    ap.add_argument("--per", type=float, default=1.0)
    ap.add_argument("--hold", type=float, default=20.0)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    a = ap.parse_args()
    stages = [(0.0, 2.0)] + [(float(th), a.per)
                           for th in np.arange(a.step, a.theta + 1e-9, a.step)]
    stages.append((a.theta, a.hold))
    tmp = tempfile.mkdtemp()
    dist = Distributor()
    tb, snap, marks = 0.0, None, []
    for k, (theta, dur) in enumerate(stages):
        tb += dur
        cfg = load(None, BASE + a.overrides + [f"scene.slope_deg={theta!r}",
                                                f"time.tb_end={tb!r}"])
        path = os.path.join(tmp, f"stage{k}.h5")
        run(cfg, dist, path, quiet=True, restart=snap)
        snap = read_snapshot(path)
        marks.append(path)
    if dist.rank:
        return
    x0, gran = last_positions(marks[0])
    top = gran & (x0[:, 1] > x0[gran, 1].max() - cfg.sph.d)

    def moved(p, q):
        dx = last_positions(q)[0] - last_positions(p)[0]
        dx[:, 0] = (dx[:, 0] + 0.5 * cfg.period) % cfg.period - 0.5 * cfg.period
        return np.hypot(dx[top, 0], dx[top, 1]).max() / cfg.sph.d

    steps = ", ".join(f"{stages[k][0]:g}: {moved(marks[k - 1], marks[k]):.3f}"
                      for k in range(1, len(marks) - 1))
    print(f"the top row's largest move in each tilting stage (deg: d): {steps}")
    print(f"tilted to {a.theta} deg by {a.step} deg every t_b {a.per}: the top row moved "
          f"{moved(marks[0], marks[-2]):.3f} d while tilting, {moved(marks[-2], marks[-1]):.3f} d "
          f"while held for t_b {a.hold}")
    row_report(marks[-2], marks[-1], cfg.sph.d, cfg.period, a.theta,
               float(np.hypot(*cfg.gravity)))


if __name__ == "__main__":
    main()
