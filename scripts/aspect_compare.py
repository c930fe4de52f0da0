"""Compare aspect-ratio sweeps (the JSON files of scripts/aspect_sweep.py) on one figure and
one table: the side-wall friction scan of docs/validation.md.

Usage: .venv/bin/python scripts/aspect_compare.py --out docs/figures/aspect_channel \\
           LABEL=PATH.json [LABEL=PATH.json ...]

Writes OUT.md (the fitted laws of every sweep) and OUT.png ((L - L0)/L0 and H/L0 against a,
with the bands of Lube et al. 2005).
"""
import argparse
import json

import numpy as np

from aspect_sweep import lube_bands


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True, help="output path without extension")
    ap.add_argument("sweeps", nargs="+", help="LABEL=PATH.json")
    args = ap.parse_args()
    sweeps = []
    for item in args.sweeps:
        label, _, path = item.rpartition("=")
        with open(path) as fh:
            sweeps.append((label, json.load(fh)))
    rows = ["| sweep | small a: exponent | λ1 (exponent 1) | large a: exponent | "
            "λ2 (exponent 2/3) | H/L0 exponent, large a | (L − L0)/L0 at a = 8 |",
            "|---|---|---|---|---|---|---|"]
    for label, s in sweeps:
        fs, fl = s["fit"]["small"], s["fit"]["large"]
        pts = np.array(s["points"])
        at8 = pts[pts[:, 0] == 8.0, 1]
        rows.append(f"| {label} | {fs['runout_exponent']:.2f} | "
                    f"{fs['prefactor_at_published_exponent']:.2f} | "
                    f"{fl['runout_exponent']:.2f} | {fl['prefactor_at_published_exponent']:.2f} | "
                    f"{fl['height_exponent']:.2f} | "
                    f"{at8[0] if len(at8) else float('nan'):.2f} |")
    rows.append("| Lube et al. 2005 | 1 | 1.2–1.8 | 2/3 | 1.9–2.3 | 1/3–2/5 | 7.6–9.2 |")
    text = "\n".join(rows)
    print(text)
    with open(args.out + ".md", "w") as fh:
        fh.write(text + "\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    aa = np.geomspace(0.4, 10, 100)
    lube_bands(axs[0], aa, ("grey", "grey"))
    for label, s in sweeps:
        pts = np.array(s["points"])
        axs[0].loglog(pts[:, 0], pts[:, 1], "o-", ms=4, label=label)
        axs[1].loglog(pts[:, 0], pts[:, 2], "o-", ms=4, label=label)
    axs[0].set(xlabel="a = H0/L0", ylabel="(L - L0)/L0")
    axs[1].set(xlabel="a = H0/L0", ylabel="H/L0")
    axs[0].legend(fontsize=7)
    for ax in axs:
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    fig.savefig(args.out + ".png", dpi=120, bbox_inches="tight")


if __name__ == "__main__":
    main()
