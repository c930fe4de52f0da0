"""Aspect-ratio sweep: runout and final height of columns a = H0/L0 from 0.5 to 8, against the
published scaling laws (Lube et al. 2005; Balmforth & Kerswell 2005).

Usage: .venv/bin/python scripts/aspect_sweep.py [--a 0.5 1 1.5 2 3 4 6 8] [--L0 0.04] [--per-side 16]
                                                [--set KEY=VALUE ...] [--outdir docs/figures]

Each column is L0 long and a L0 high against a wall at x = 0, resolved by --per-side
particles across its shorter side, Cs = k max(30, 15 sqrt(g H0)) m/s (k = --cs-scale, 1 by
default), run to t_b = --tb, on a floor L0 (3 + 3a) long (longer than the scene default, so
that no deposit reaches the floor's end).
The runout L is the front of the connected deposit (:func:`runs.deposit_extent`: the
granular particles linked to the wall's by chains of neighbours closer than 1.5 d; grains
thrown ahead, alone or in small groups, do not count), H the top of the
same deposit. The two regimes are fitted by power
laws over a <= 1.8 and a >= 2.8, either side of the break Lube et al. (2005) report
(a = 1.8-2.8); points inside the break are plotted but not fitted.  Each regime gets a free
power-law fit (exponent and prefactor) and, for comparison with the published prefactors, which
belong to the published exponents, the prefactor with the exponent held at 1 (small a) or 2/3
(large a).
"""
import argparse
import json
import math
import os

import numpy as np

from runs import parse_sweep_args, results, run_all


def lube_bands(ax, aa, colours):
    """Shade Lube et al. (2005)'s laws on ``ax``: lambda1 a (1.2-1.8) up to a = 2.8 and
    lambda2 a^(2/3) (1.9-2.3) from a = 1.8, over the aspect ratios ``aa``."""
    ax.fill_between(aa, 1.2 * aa, 1.8 * aa, where=aa <= 2.8, alpha=0.2, color=colours[0],
                    label=r"Lube 2005: $\lambda_1 a$, $\lambda_1$ 1.2–1.8")
    ax.fill_between(aa, 1.9 * aa ** (2 / 3), 2.3 * aa ** (2 / 3), where=aa >= 1.8, alpha=0.2,
                    color=colours[1], label=r"$\lambda_2 a^{2/3}$, $\lambda_2$ 1.9–2.3")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--a", type=float, nargs="+", default=[0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0])
    ap.add_argument("--L0", type=float, default=0.04)
    ap.add_argument("--per-side", type=int, default=16)
    ap.add_argument("--tb", type=float, default=6.0)
    ap.add_argument("--cs-scale", type=float, default=1.0,
                    help="multiply the sound speed (a stiffer Cs creeps less, D7)")
    args = parse_sweep_args(ap)
    jobs = []
    for a in args.a:
        H0 = a * args.L0
        d = min(args.L0, H0) / args.per_side
        cs = args.cs_scale * max(30.0, 15.0 * math.sqrt(9.81 * H0))
        jobs.append(dict(path=os.path.join(args.outdir, f"aspect{args.tag}-{a:g}.h5"),
                         reuse=args.reuse,
                         overrides=[f"scene.length={args.L0!r}", f"scene.height={H0!r}",
                                    f"scene.floor_length={args.L0 * (3.0 + 3.0 * a)!r}",
                                    f"sph.d={d!r}", f"sph.cs={cs!r}", f"time.tb_end={args.tb!r}",
                                    "output.snapshot_every_tb=1.0", *args.overrides]))
    paths = run_all(jobs, args.jobs)
    rows, pts = [], []
    for a, path in zip(args.a, paths):
        r = results(path)
        run_out = (r["front"] - args.L0) / args.L0
        h = r["top"] / args.L0
        pts.append((a, run_out, h))
        rows.append(f"| {a:g} | {run_out:.3f} | {h:.3f} | {r['Ek']:.2g} | {r['n']} | "
                    f"{r['wall_s']:.0f} |")
    pts = np.array(pts)
    fit = fits(pts)
    table = ["| a | (L - L0)/L0 | H/L0 | E_k at end | particles | wall (s) |",
             "|---|---|---|---|---|---|", *rows, "",
             "| regime | runout exponent | runout prefactor | prefactor at the published "
             "exponent | height exponent | height prefactor |", "|---|---|---|---|---|---|"]
    for name, f in fit.items():
        table.append(f"| {name} a | {f['runout_exponent']:.2f} | {f['runout_prefactor']:.2f} | "
                     f"{f['prefactor_at_published_exponent']:.2f} | "
                     f"{f['height_exponent']:.2f} | {f['height_prefactor']:.2f} |")
    table.append("| Lube et al. 2005 | 1 (small a), 2/3 (large a) | – | 1.2–1.8, 1.9–2.3 | "
                 "1 (small a), 1/3–2/5 (large a) | – |")
    text = "\n".join(table)
    print(text)
    with open(os.path.join(args.outdir, f"aspect{args.tag}.md"), "w") as fh:
        fh.write(f"`scripts/aspect_sweep.py` (L0 = {args.L0} m, {args.per_side} particles across "
                 f"the shorter side, t_b = {args.tb}, extra settings {args.overrides}):\n\n"
                 f"{text}\n")
    with open(os.path.join(args.outdir, f"aspect{args.tag}.json"), "w") as fh:
        json.dump({"points": pts.tolist(), "fit": fit}, fh, indent=1)
    figure(pts, os.path.join(args.outdir, f"aspect{args.tag}.png"))


def fits(pts) -> dict:
    """Power-law fits of the runout and the height, (L - L0)/L0 and H/L0 against a, over the
    small (a <= 1.8) and the large (a >= 2.8) columns."""
    small, large = pts[pts[:, 0] <= 1.8], pts[pts[:, 0] >= 2.8]
    fit = {}
    for name, sub in (("small", small), ("large", large)):
        if len(sub) >= 2:
            kr, cr = np.polyfit(np.log(sub[:, 0]), np.log(sub[:, 1]), 1)
            kh, ch = np.polyfit(np.log(sub[:, 0]), np.log(sub[:, 2]), 1)
            # the published prefactors belong to the published exponents: lambda1 of a^1,
            # lambda2 of a^(2/3), fitted in log space with the exponent held
            k_pub = 1.0 if name == "small" else 2.0 / 3.0
            lam = math.exp(np.mean(np.log(sub[:, 1]) - k_pub * np.log(sub[:, 0])))
            fit[name] = {"runout_exponent": kr, "runout_prefactor": math.exp(cr),
                         "published_exponent": k_pub, "prefactor_at_published_exponent": lam,
                         "height_exponent": kh, "height_prefactor": math.exp(ch)}
    return fit


def figure(pts, path) -> None:
    """The runout and the height against a, log-log, with the published bands."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    aa = np.geomspace(0.4, 10, 100)
    ax = axs[0]
    ax.loglog(pts[:, 0], pts[:, 1], "o", label="psph")
    lube_bands(ax, aa, ("C1", "C2"))
    ax.set(xlabel="a = H0/L0", ylabel="(L - L0)/L0")
    ax.legend(fontsize=8)
    ax = axs[1]
    ax.loglog(pts[:, 0], pts[:, 2], "o", label="psph")
    ax.loglog(aa[aa <= 1.2], aa[aa <= 1.2], "C1-", label="H/L0 = a")
    ax.loglog(aa[aa >= 1.2], 1.2 ** (1 - 0.4) * aa[aa >= 1.2] ** 0.4, "C2--",
              label=r"$\propto a^{0.4}$ (slope only)")
    ax.set(xlabel="a = H0/L0", ylabel="H/L0")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=120, bbox_inches="tight")


if __name__ == "__main__":
    main()
