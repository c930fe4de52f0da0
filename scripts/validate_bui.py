"""Validation against Bui et al. (2008): final free surface and failure line of the
aluminium-rod column collapse, for both stress models.

Usage: .venv/bin/python scripts/validate_bui.py [--d 1.25e-3] [--ranks 2] [--outdir docs/figures]
                                                [--reuse]

Runs run/bui2008.toml with each stress model (``mpirun -n RANKS`` when RANKS > 1), then
compares the last snapshot with the measured surface and failure line,
tests/data/bui2008_surface.csv and bui2008_failure.csv (copied from ../shared/seed, with their
source in their headers):

- surface: in bins of width 2d, the top of the material is max y + d/2 over granular particles
  with a granular neighbour (isolated grains do not count); the RMS height difference is taken
  at the experiment's points (the simulated height is 0 where there is no material);
- the same with the envelope rule: the highest grain top (max y + d/2) in 5 mm bins, every
  granular particle counted, thrown grains included;
- runout: the end of the measured surface, where it falls below 2 mm, against the same rule on
  the simulated surface (the end of the bins, counted from the wall, in which the material is
  at least 2 mm deep); the front of the connected material (the ``runout`` diagnostic) is
  reported beside it;
- height at the wall: the simulated surface in the first bin against the first measured point;
- failure line: the top of the material that moved less than 1 mm (per bin of x inside the
  initial column), fitted by a straight line between 10 % and 90 % of H0; its angle from the
  horizontal against the same fit of the measured line.

Writes ``bui2008.md`` (a table) and ``bui2008.png`` under --outdir.
"""
import argparse
import os
import sys

import h5py
import numpy as np

from runs import launch

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: the digitised measurements (tests/data, so that a clone holds them)
DATA = os.path.join(ROOT, "tests", "data")
#: Overrides of run/bui2008.toml (mu(I) as shipped) for each model: Bui's Drucker-Prager and the
#: paper's hypoplastic law take the rods' phi = 19.8 deg, c = 0 and psi = 0
ROD = ["material.phi_deg=19.8", "material.cohesion=0.0"]
MODELS = {
    "drucker_prager": ["material.model=\"drucker_prager\"", *ROD, "material.psi_deg=0.0"],
    "hypoplastic": ["material.model=\"hypoplastic\"", *ROD],
    "hypoplastic_maxwell": ["material.model=\"hypoplastic\"", "material.deviator=\"maxwell\"",
                            *ROD],
    # as shipped: mu_s = the simple-shear friction of the Drucker-Prager match to phi = 19.8
    # deg, 3 alpha_phi = 0.333; mu_2 - mu_s and I_0 of Lagree et al. (2011); d_g the rods'
    # mean diameter (1 and 1.5 mm rods)
    "mu_i": [],
}


def load_csv(name):
    """Rows (x, y) of a digitised curve; '#' comments and the 'x,y' header are skipped."""
    with open(os.path.join(DATA, name)) as fh:
        rows = [line.split(",") for line in fh
                if line.strip() and not line.startswith("#") and not line.startswith("x")]
    return np.array(rows, dtype=float)


def surface(x, d, xmax, width=None):
    """Top of the material in bins: (bin centres, heights)."""
    width = width or 2 * d
    edges = np.arange(0.0, xmax + width, width)
    idx = np.digitize(x[:, 0], edges) - 1
    top = np.zeros(len(edges) - 1)
    for b in range(len(top)):
        ys = x[idx == b, 1]
        if len(ys):
            top[b] = ys.max() + d / 2
    return 0.5 * (edges[1:] + edges[:-1]), top


def line_angle(px, py, h0):
    keep = (py > 0.1 * h0) & (py < 0.9 * h0)
    slope, icpt = np.polyfit(px[keep], py[keep], 1)
    return np.degrees(np.arctan(-slope)), slope, icpt


def has_neighbour(x, radius):
    """Whether each point has another within ``radius`` (grid hashing, no scipy)."""
    cell = np.floor(x / radius).astype(np.int64)
    key = cell[:, 0] * 1_000_003 + cell[:, 1]
    order = np.argsort(key)
    out = np.zeros(len(x), bool)
    buckets = {}
    for i in order:
        buckets.setdefault(key[i], []).append(i)
    for i in range(len(x)):
        cx, cy = cell[i]
        for ox in (-1, 0, 1):
            for oy in (-1, 0, 1):
                for j in buckets.get((cx + ox) * 1_000_003 + cy + oy, ()):
                    if j != i and np.hypot(*(x[i] - x[j])) < radius:
                        out[i] = True
                        break
                if out[i]:
                    break
            if out[i]:
                break
    return out


def evaluate(path, d, L0, H0, exp_s, exp_f):
    """The measures of run file ``path`` against the measured surface ``exp_s`` and failure
    line ``exp_f`` (:func:`evaluate_positions`), with its t_b, E_k and connected front."""
    x0, x1, tb = first_and_last_grains(path)
    with h5py.File(path, "r") as f:
        runout = float(f["diagnostics/runout"][-1])
        ek = float(f["diagnostics/Ek"][-1])
    return {"tb": tb, "Ek": ek, "runout_m": runout,
            **evaluate_positions(x0, x1, d, L0, H0, exp_s, exp_f)}


def first_and_last_grains(path):
    """(first, last positions of the granular particles that the last snapshot holds, in id
    order; t_b of the last) of the snapshots of run file ``path`` (grains removed by an
    outflow on the way are left out of both)."""
    with h5py.File(path, "r") as f:
        names = sorted(f["snapshots"])
        g0, g1 = f["snapshots"][names[0]], f["snapshots"][names[-1]]
        id0, id1 = g0["id"][:], g1["id"][:]
        ids = np.sort(id1[g1["kind"][:] == 0])
        o0, o1 = np.argsort(id0), np.argsort(id1)
        x0 = g0["x"][:][o0][np.searchsorted(id0[o0], ids)]
        x1 = g1["x"][:][o1][np.searchsorted(id1[o1], ids)]
        return x0, x1, float(g1.attrs["tb"])


def evaluate_positions(x0g, x1g, d, L0, H0, exp_s, exp_f):
    """RMS surface by both rules, runout where 2 mm deep, height at the wall and failure line
    of the grains' final positions ``x1g`` (n, 2), started at ``x0g`` (the same order), at
    spacing ``d``, against the measured surface ``exp_s`` and failure line ``exp_f``; any
    code's particles, so that a peer's deposit is read by the same rules."""
    xg = x1g[has_neighbour(x1g, 1.1 * d)]
    xs, top = surface(xg, d, max(xg[:, 0].max(), exp_s[:, 0].max()) + 4 * d)
    sim_at = np.interp(exp_s[:, 0], xs, top, right=0.0)
    rms = float(np.sqrt(np.mean((sim_at - exp_s[:, 1]) ** 2)))
    # the envelope rule: the highest grain top in 5 mm bins, every grain counted
    xe, tope = surface(x1g, d, max(x1g[:, 0].max(), exp_s[:, 0].max()) + 5e-3, width=5e-3)
    rms_env = float(np.sqrt(np.mean((np.interp(exp_s[:, 0], xe, tope, right=0.0)
                                     - exp_s[:, 1]) ** 2)))
    exp_end = float(exp_s[np.flatnonzero(exp_s[:, 1] >= 2e-3)[-1], 0])
    # the same rule on the simulated surface: the end of the run of bins, from the wall, in
    # which the material is at least 2 mm deep (grains thrown ahead do not extend it)
    thin = np.flatnonzero(top < 2e-3)
    sim_end = float(xs[thin[0] - 1] + d) if len(thin) and thin[0] > 0 else float(xs[-1] + d)
    # failure line: top of the grains that moved less than 1 mm, per bin inside the column
    moved = np.hypot(*(x1g - x0g).T)
    still = x1g[moved < 1e-3]
    fx, ftop = surface(still, d, L0)
    ok = ftop > 0
    ang_sim, sl, ic = line_angle(fx[ok], ftop[ok] - d / 2, H0)
    ang_exp, esl, eic = line_angle(exp_f[:, 0], exp_f[:, 1], H0)
    return {
        "rms_mm": 1e3 * rms, "rms_env_mm": 1e3 * rms_env, "runout_exp_m": exp_end,
        "runout_2mm_m": sim_end,
        "wall_height_m": float(top[0]), "wall_height_exp_m": float(exp_s[0, 1]),
        "failure_angle_deg": float(ang_sim), "failure_angle_exp_deg": float(ang_exp),
        "surface": (xs, top), "failure": (fx[ok], ftop[ok] - d / 2), "fit": (sl, ic),
        "fit_exp": (esl, eic),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--d", type=float, default=1.25e-3)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--outdir", default=os.path.join(ROOT, "docs", "figures"))
    ap.add_argument("--reuse", action="store_true", help="analyse existing run files")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--models", nargs="+", default=list(MODELS), choices=list(MODELS))
    ap.add_argument("--tag", default="", help="suffix of the table and figure names")
    args = ap.parse_args()
    os.makedirs(args.outdir, exist_ok=True)
    exp_s, exp_f = load_csv("bui2008_surface.csv"), load_csv("bui2008_failure.csv")
    L0, H0 = 0.2, 0.1
    results = {}
    for model in args.models:
        ov = MODELS[model]
        path = os.path.join(args.outdir, f"bui2008{args.tag}-{model}.h5")
        if not (args.reuse and os.path.exists(path)):
            print(f"running run/bui2008.toml, {model}, on {args.ranks} rank(s)", flush=True)
            launch(path, [f"sph.d={args.d!r}", *ov, *args.overrides],
                   os.path.join(ROOT, "run", "bui2008.toml"), args.ranks, capture=False)
        results[model] = evaluate(path, args.d, L0, H0, exp_s, exp_f)
    rows = ["| model | RMS surface (mm) | RMS, 5 mm envelope (mm) | runout, front (m) | "
            "runout, 2 mm deep (m) | height at wall (m) | failure angle (deg) | E_k at end | t_b |",
            "|---|---|---|---|---|---|---|---|---|"]
    r0 = next(iter(results.values()))
    rows.append(f"| experiment | – | – | – | {r0['runout_exp_m']:.3f} | {r0['wall_height_exp_m']:.4f} | "
                f"{r0['failure_angle_exp_deg']:.1f} | – | – |")
    for model, r in results.items():
        rows.append(f"| {model} | {r['rms_mm']:.2f} | {r['rms_env_mm']:.2f} | {r['runout_m']:.3f} | {r['runout_2mm_m']:.3f} | "
                    f"{r['wall_height_m']:.4f} | {r['failure_angle_deg']:.1f} | {r['Ek']:.2g} | "
                    f"{r['tb']:.2f} |")
    table = "\n".join(rows)
    print(table)
    with open(os.path.join(args.outdir, f"bui2008{args.tag}.md"), "w") as fh:
        fh.write(f"Bui et al. (2008) rod collapse, d = {args.d:g} m "
                 f"(`scripts/validate_bui.py --d {args.d:g}`):\n\n{table}\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.plot(exp_s[:, 0], exp_s[:, 1], "ko", ms=4, label="experiment: surface")
    ax.plot(exp_f[:, 0], exp_f[:, 1], "ks", ms=4, mfc="none", label="experiment: failure line")
    for (model, r), c in zip(results.items(), ("C0", "C3", "C2")):
        ax.plot(*r["surface"], c, label=f"{model}: surface (RMS {r['rms_mm']:.1f} mm)")
        ax.plot(*r["failure"], c + ":", label=f"{model}: failure line")
    ax.set(xlabel="x (m)", ylabel="y (m)", xlim=(0, 0.5), ylim=(0, 0.11))
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="upper right")
    fig.savefig(os.path.join(args.outdir, f"bui2008{args.tag}.png"), dpi=130, bbox_inches="tight")
    return 0


if __name__ == "__main__":
    sys.exit(main())
