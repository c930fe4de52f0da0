"""Pictures of a run: ``python -m psph.plot RUN.h5 [--snapshots K ...] [--outdir DIR]``.

Writes, for each chosen snapshot, the particles coloured by speed and by pressure
(``RUN-NNNNNN-speed.png``, ``RUN-NNNNNN-pressure.png``) and, for the run, E_p and 10 E_k
against t_b (``RUN-energy.png``, the paper's Fig. 3) and the force on each wall against t_b
(``RUN-forces.png``, from ``/diagnostics/force/<wall>``).  Default snapshots: first, middle,
last.
"""
from __future__ import annotations

import argparse
import os
import sys

import h5py
import numpy as np

from .io import read_diagnostics


def _mpl():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _named_extent(f) -> np.ndarray:
    """The corner points of the run's named boundaries (psph.geometry), shape (n, 2): the
    pictures reach them, whereas the shorthand floor may run far beyond the sand."""
    import tomllib
    text = f.attrs.get("config", "")
    tables = tomllib.loads(text).get("boundary", []) if text else []
    pts = [p for t in tables for p in t["points"]]
    return np.array(pts, dtype=float).reshape(-1, 2)


def plot_snapshot(f, name: str, stem: str, outdir: str) -> list[str]:
    """Speed and pressure pictures of snapshot ``name``; returns the files written."""
    plt = _mpl()
    g = f["snapshots"][name]
    x, v, p, kind = g["x"][:], g["v"][:], g["p"][:], g["kind"][:]
    tb = float(g.attrs["tb"])
    gran = kind == 0
    span = np.concatenate([x[gran], _named_extent(f)])
    xlim = (min(x[:, 0].min(), 0.0), max(span[:, 0].max() * 1.05, 0.05))
    ylim = (x[:, 1].min(), max(span[:, 1].max() * 1.15, 0.01))
    files = []
    for label, values, cmap, unit in (("speed", np.hypot(v[:, 0], v[:, 1]), "viridis", "m/s"),
                                      ("pressure", p, "magma", "Pa")):
        fig, ax = plt.subplots(figsize=(10, 4))
        ax.scatter(x[~gran, 0], x[~gran, 1], s=1, c="0.6", marker="s")
        sc = ax.scatter(x[gran, 0], x[gran, 1], s=2, c=values[gran], cmap=cmap)
        fig.colorbar(sc, ax=ax, label=f"{label} ({unit})")
        ax.set(xlim=xlim, ylim=ylim, xlabel="x (m)", ylabel="y (m)",
               title=f"{stem}: t_b = {tb:.3f}, {label}")
        ax.set_aspect("equal")
        out = os.path.join(outdir, f"{stem}-{name}-{label}.png")
        fig.savefig(out, dpi=110, bbox_inches="tight")
        plt.close(fig)
        files.append(out)
    return files


def plot_energy(f, stem: str, outdir: str) -> str:
    """E_p and 10 E_k against t_b (the paper's Fig. 3)."""
    plt = _mpl()
    d = read_diagnostics(f)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(d["tb"], d["Ep"], label="$E_p$")
    ax.plot(d["tb"], 10 * d["Ek"], label="$10 E_k$")
    ax.set(xlabel="$t_b$", ylabel="energy (normalised)", title=stem)
    ax.legend()
    ax.grid(alpha=0.3)
    out = os.path.join(outdir, f"{stem}-energy.png")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def plot_forces(f, stem: str, outdir: str) -> str | None:
    """The x and y force per unit width on each wall against t_b; None without walls."""
    d = read_diagnostics(f)
    walls = sorted(k for k in d if k.startswith("force/"))
    if not walls:
        return None
    plt = _mpl()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
    for k in walls:
        for c, ax in enumerate(axes):
            ax.plot(d["tb"], d[k][:, c], label=k.split("/", 1)[1])
    for c, ax in enumerate(axes):
        ax.set(xlabel="$t_b$", ylabel=f"$F_{'xy'[c]}$ (N/m)",
               title=f"{stem}: force on the walls, {'xy'[c]}")
        ax.grid(alpha=0.3)
        ax.legend()
    out = os.path.join(outdir, f"{stem}-forces.png")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def main(argv=None) -> int:
    """Entry point; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m psph.plot", description=__doc__.split("\n")[0])
    ap.add_argument("run", help="output file of a psph run")
    ap.add_argument("--snapshots", type=int, nargs="+", metavar="K",
                    help="snapshot numbers (negative counts from the end)")
    ap.add_argument("--outdir", help="folder for the PNGs (default: beside the run)")
    args = ap.parse_args(argv)
    if not os.path.exists(args.run):
        print(f"psph.plot: error: {args.run}: no such file", file=sys.stderr)
        return 2
    stem = os.path.splitext(os.path.basename(args.run))[0]
    outdir = args.outdir or os.path.dirname(os.path.abspath(args.run))
    os.makedirs(outdir, exist_ok=True)
    from .io import complete_snapshots

    with h5py.File(args.run, "r") as f:
        names = complete_snapshots(f)
        if not names:
            print(f"psph.plot: error: {args.run}: no snapshots", file=sys.stderr)
            return 2
        picks = args.snapshots if args.snapshots else [0, len(names) // 2, -1]
        try:
            chosen = sorted({names[k] for k in picks})
        except IndexError:
            print(f"psph.plot: error: {args.run} holds {len(names)} snapshots", file=sys.stderr)
            return 2
        written = [plot_energy(f, stem, outdir)]
        forces = plot_forces(f, stem, outdir)
        if forces:
            written.append(forces)
        for name in chosen:
            written += plot_snapshot(f, name, stem, outdir)
    for w in written:
        print(w)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
