"""The departures of docs/model.md, one at a time, on two hard cases.

Usage: .venv/bin/python scripts/ablation.py [--steps 6000] [--out docs/ablation.md]

1. Rest: a column in a box (walls left, right and floor; d = 2 mm, Cs = 20 m/s) should stay
   at rest: max granular speed over the second half of the run, drop of the top surface (99th
   percentile of y), anything through the floor.
2. Collapse: the same column released (wall left only) to t_b = 3.5: highest granular
   particle (a stable run never rises above H0), runout (L - L0)/L0, max speed at the end.
"""
import argparse


import numpy as np

from psph import scene
from psph.config import load
from psph.decomposition import Distributor
from psph.integrator import Simulation

VARIANTS = [
    ("defaults", []),
    ("D2 summation density", ["sph.density=\"summation\""]),
    ("D4 paper gradient kernel (14)", ["sph.gradient_kernel=\"paper\""]),
    ("D4+D5 kernel (14), correction all", ["sph.gradient_kernel=\"paper\"",
                                           "sph.gradient_correction=\"all\""]),
    ("D5 correction in strain", ["sph.gradient_correction=\"strain\""]),
    ("D6 paper deviator (17)", ["material.deviator=\"paper\""]),
    ("D6 explicit deviator", ["material.deviator=\"explicit\""]),
    ("D7 no viscosity ceiling", ["material.visc_cap=0.0"]),
    ("D7 ceiling kappa = 1", ["material.visc_cap=1.0"]),
    ("D7 ceiling kappa = 2", ["material.visc_cap=2.0"]),
    ("D8 paper invariant (2-D)", ["material.yield_invariant=\"paper\""]),
    ("D12 square lattice", ["scene.lattice=\"square\""]),
    ("all paper choices", ["sph.density=\"summation\"", "sph.gradient_kernel=\"paper\"",
                           "material.deviator=\"paper\"", "material.visc_cap=0.0",
                           "material.yield_invariant=\"paper\"", "scene.lattice=\"square\"",
                           "sph.density_floor=false", "scene.wall_stress=\"pressure\""]),
]


#: the departures are the paper's scheme's and model's: pinned, as the schema's defaults are
#: now the full-stress scheme and mu(I)
PAPER = ['sph.scheme="paper"', 'material.model="hypoplastic"']


def collapse(overrides, tb_end=3.5):
    cfg = load(None, ["sph.d=2e-3", "sph.cs=20.0", *PAPER, *overrides])
    sc = scene.build(cfg)
    sim = Simulation(cfg, Distributor(), sc.ids, sc.kind, sc.values)
    p = sim.parts
    top = 0.0
    while sim.tb < tb_end and np.isfinite(sim.vmax):
        sim.step()
        if sim.step_count % 50 == 0:
            g = p.kind[: p.n_owned] == 0
            top = max(top, p.x[: p.n_owned][g, 1].max())
    g = (p.kind[: p.n_owned] == 0) & (p.nnb[: p.n_owned] > 0)
    runout = p.x[: p.n_owned][g, 0].max() + cfg.sph.d / 2
    return top / cfg.scene.height, (runout - cfg.scene.length) / cfg.scene.length, sim.vmax


def run(overrides, steps):
    cfg = load(None, ["sph.d=2e-3", "sph.cs=20.0", "scene.walls=[\"left\", \"right\", \"floor\"]",
                      *PAPER, *overrides])
    sc = scene.build(cfg)
    sim = Simulation(cfg, Distributor(), sc.ids, sc.kind, sc.values)
    p = sim.parts
    g = p.kind[: p.n_owned] == 0
    top0 = p.x[: p.n_owned][g, 1].max()
    vmax = 0.0
    for k in range(steps):
        sim.step()
        if not np.isfinite(sim.vmax):
            return float("nan"), float("nan"), True, sim.tb
        if k >= steps // 2:
            vmax = max(vmax, sim.vmax)
    g = p.kind[: p.n_owned] == 0
    y = p.x[: p.n_owned][g, 1]
    # the top surface: the 95th percentile of y among particles of the top rows
    top = np.percentile(y, 99)
    return vmax, (np.percentile(sc.values["x"][sc.kind == 0, 1], 99) - top) / cfg.scene.height, \
        bool(y.min() < 0), sim.tb


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--out")
    args = ap.parse_args()
    rows = ["| variant | rest: max speed, 2nd half (m/s) | rest: top drop (% H0) | "
            "rest: through floor | collapse: highest y / H0 | collapse: (L-L0)/L0 | "
            "collapse: max speed at t_b 3.5 (m/s) |",
            "|---|---|---|---|---|---|---|"]
    for name, ov in VARIANTS:
        vmax, drop, through, tb = run(ov, args.steps)
        top, run_out, vend = collapse(ov)
        rows.append(f"| {name} | {vmax:.3g} | {100 * drop:.2f} | {'yes' if through else 'no'} "
                    f"| {top:.3f} | {run_out:.3f} | {vend:.3g} |")
        print(rows[-1], flush=True)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write("# Departures one at a time\n\nWritten by `.venv/bin/python "
                     f"scripts/ablation.py --steps {args.steps} --out {args.out}`; see the "
                     "script's docstring for the two cases.\n\n" + "\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
