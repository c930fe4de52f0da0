"""Pictures of a run: ``python -m psph.plot RUN.h5 [--snapshots K ...] [--outdir DIR]
[--mean TB] [--movie OUT.mp4]``.

Writes, for each chosen snapshot, the particles coloured by speed and by pressure
(``RUN-NNNNNN-speed.png``, ``RUN-NNNNNN-pressure.png``) and, for the run, E_p and 10 E_k
against t_b (``RUN-energy.png``, the paper's Fig. 3) and the force on each wall against t_b
(``RUN-forces.png``, from ``/diagnostics/force/<wall>``, with a running mean over ``--mean``
t_b where given).  Default snapshots: first, middle, last.  ``--movie`` writes every snapshot
as a frame coloured by speed: an MP4 through ffmpeg, or a GIF through Pillow where ffmpeg is
absent (or the name ends in ``.gif``).

The particles are drawn in the lab frame: a scene on a slope (``scene.slope_deg``) is turned
back so that gravity points down the page.  Colour scales run between the 1st and 99th
percentiles of the granular values (the 95th for the pressure, whose outliers are many), so
that a few outliers no longer set them, and the pressure's colour bar marks the lithostatic
pressure at the column's base, rho0 g H0.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import tomllib

import h5py
import numpy as np

from .io import complete_snapshots, read_diagnostics


def _mpl():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _config(f) -> dict:
    text = f.attrs.get("config", "")
    return tomllib.loads(text) if text else {}


def lab_frame(x: np.ndarray, slope_deg: float) -> np.ndarray:
    """Scene coordinates (floor along x, gravity g (sin theta, -cos theta)) turned into the lab
    frame, where gravity is (0, -g) and the floor slopes down towards +x."""
    th = np.radians(slope_deg)
    c, s = np.cos(th), np.sin(th)
    return np.column_stack([c * x[:, 0] + s * x[:, 1], -s * x[:, 0] + c * x[:, 1]])


def colour_range(values: np.ndarray, lo: float = 1.0, hi: float = 99.0) -> tuple[float, float]:
    """The (lo, hi) percentiles of the finite ``values``, widened where they coincide."""
    v = values[np.isfinite(values)]
    if len(v) == 0:
        return 0.0, 1.0
    a, b = np.percentile(v, [lo, hi])
    if b <= a:
        pad = max(abs(a) * 0.05, 1e-12)
        a, b = a - pad, b + pad
    return float(a), float(b)


def lithostatic(cfg: dict) -> float:
    """rho0 g H0 of a run's configuration, Pa."""
    mat, sc = cfg.get("material", {}), cfg.get("scene", {})
    rho0 = (1.0 - mat.get("porosity", 0.35)) * mat.get("rho_s", 2650.0)
    return rho0 * sc.get("g", 9.81) * sc.get("height", 0.05)


def _named_extent(cfg: dict) -> np.ndarray:
    """The corner points of the run's named boundaries (psph.geometry), shape (n, 2): the
    pictures reach them, whereas the shorthand floor may run far beyond the sand."""
    pts = [p for t in cfg.get("boundary", []) for p in t["points"]]
    return np.array(pts, dtype=float).reshape(-1, 2)


def _frame(f, cfg: dict):
    """A function drawing snapshot ``name`` on an axis, and the axis limits of the run."""
    slope = cfg.get("scene", {}).get("slope_deg", 0.0)
    first = f["snapshots"][complete_snapshots(f)[0]]
    x0, k0 = lab_frame(first["x"][:], slope), first["kind"][:]
    span = np.concatenate([x0[k0 == 0], lab_frame(_named_extent(cfg), slope)])
    return slope, span


def _limits(x: np.ndarray, gran: np.ndarray, span: np.ndarray):
    pts = np.concatenate([x[gran], span])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.08 * max(hi[0] - lo[0], hi[1] - lo[1], 0.01)
    ylo = min(lo[1], x[:, 1].min()) if (~gran).any() else lo[1]
    return (lo[0] - pad, hi[0] + pad), (max(ylo, lo[1] - pad) - 0.2 * pad, hi[1] + pad)


def plot_snapshot(f, name: str, stem: str, outdir: str) -> list[str]:
    """Speed and pressure pictures of snapshot ``name``; returns the files written."""
    plt = _mpl()
    cfg = _config(f)
    slope, span = _frame(f, cfg)
    g = f["snapshots"][name]
    x, v, p, kind = lab_frame(g["x"][:], slope), g["v"][:], g["p"][:], g["kind"][:]
    tb = float(g.attrs["tb"])
    gran = kind == 0
    xlim, ylim = _limits(x, gran, span)
    p_lith = lithostatic(cfg)
    files = []
    for label, values, cmap, unit in (("speed", np.hypot(v[:, 0], v[:, 1]), "viridis", "m/s"),
                                      ("pressure", p, "magma", "Pa")):
        if label == "speed":
            vmin, vmax = colour_range(values[gran])
            vmin = 0.0 if vmax > 0 else vmin
        else:
            # the pressure's outliers (kPa at a few grains of the tail) are many: the 95th
            vmin, vmax = colour_range(values[gran], 1.0, 95.0)
            vmin, vmax = min(vmin, 0.0), max(vmax, 1.1 * p_lith)
        fig, ax = plt.subplots(figsize=(10, 4), layout="constrained")
        ax.scatter(x[~gran, 0], x[~gran, 1], s=1, c="0.6", marker="s")
        sc = ax.scatter(x[gran, 0], x[gran, 1], s=2, c=values[gran], cmap=cmap,
                        vmin=vmin, vmax=vmax)
        span = "1-99 %" if label == "speed" else "1-95 %"
        mark = f" (cyan on the bar: ρ0 g H0 = {p_lith:.0f} Pa)" if label == "pressure" else ""
        bar = fig.colorbar(sc, ax=ax, label=f"{label} ({unit}), {span} of the grains",
                           extend="both")
        if label == "pressure":
            bar.ax.axhline(p_lith, color="cyan", lw=2)
        ax.set(xlim=xlim, ylim=ylim, xlabel="x (m, lab frame)" if slope else "x (m)",
               ylabel="y (m)", title=f"{stem}: t_b = {tb:.3f}, {label}{mark}")
        ax.set_aspect("equal")
        out = os.path.join(outdir, f"{stem}-{name}-{label}.png")
        fig.savefig(out, dpi=110)
        plt.close(fig)
        files.append(out)
    return files


def plot_energy(f, stem: str, outdir: str) -> str:
    """E_p and 10 E_k against t_b (the paper's Fig. 3)."""
    plt = _mpl()
    d = read_diagnostics(f)
    fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    ax.plot(d["tb"], d["Ep"], label="$E_p$")
    ax.plot(d["tb"], 10 * d["Ek"], label="$10 E_k$")
    ax.set(xlabel="$t_b$", ylabel="energy (normalised)", title=stem)
    ax.legend()
    ax.grid(alpha=0.3)
    out = os.path.join(outdir, f"{stem}-energy.png")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def running_mean(tb: np.ndarray, y: np.ndarray, window_tb: float) -> np.ndarray:
    """The mean of ``y`` over the records within ``window_tb``/2 either side of each t_b."""
    lo = np.searchsorted(tb, tb - 0.5 * window_tb, side="left")
    hi = np.searchsorted(tb, tb + 0.5 * window_tb, side="right")
    c = np.concatenate([[0.0], np.cumsum(y)])
    return (c[hi] - c[lo]) / np.maximum(hi - lo, 1)


def plot_forces(f, stem: str, outdir: str, mean_tb: float | None = None) -> str | None:
    """The x and y force per unit width on each wall against t_b, with a running mean over
    ``mean_tb`` where given; None without walls."""
    d = read_diagnostics(f)
    walls = sorted(k for k in d if k.startswith("force/"))
    if not walls:
        return None
    plt = _mpl()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharex=True, layout="constrained")
    for k in walls:
        for c, ax in enumerate(axes):
            raw = ax.plot(d["tb"], d[k][:, c], lw=0.8, alpha=0.4 if mean_tb else 1.0,
                          label=k.split("/", 1)[1])[0]
            if mean_tb:
                ax.plot(d["tb"], running_mean(d["tb"], d[k][:, c], mean_tb),
                        color=raw.get_color(), lw=1.8)
    for c, ax in enumerate(axes):
        ax.set(xlabel="$t_b$", ylabel=f"$F_{'xy'[c]}$ (N/m)",
               title=f"force on the walls, {'xy'[c]}"
               + (f" (running mean over {mean_tb:g} t_b)" if mean_tb else ""))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(stem)
    out = os.path.join(outdir, f"{stem}-forces.png")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def movie(f, out: str, fps: int = 8) -> str:
    """Every snapshot as a frame coloured by speed, one colour scale for the whole run: an
    MP4 through ffmpeg, or a GIF through Pillow where ffmpeg is absent or ``out`` ends in
    ``.gif`` (then ``out`` takes that suffix); returns the file written."""
    plt = _mpl()
    from matplotlib import animation
    names = complete_snapshots(f)
    cfg = _config(f)
    slope, span = _frame(f, cfg)
    use_ffmpeg = not out.endswith(".gif") and shutil.which("ffmpeg") is not None
    if not use_ffmpeg and not out.endswith(".gif"):
        out = os.path.splitext(out)[0] + ".gif"
    frames = []
    for name in names:
        g = f["snapshots"][name]
        kind = g["kind"][:]
        v = g["v"][:]
        frames.append((lab_frame(g["x"][:], slope), np.hypot(v[:, 0], v[:, 1]), kind == 0,
                       float(g.attrs["tb"])))
    vmax = max(colour_range(np.concatenate([s[m] for _, s, m, _ in frames]))[1], 1e-6)
    x_all = np.concatenate([x for x, *_ in frames])
    xlim, ylim = _limits(x_all, np.concatenate([m for _, _, m, _ in frames]), span)
    fig, ax = plt.subplots(figsize=(8, 3.6), layout="constrained")
    x0, s0, m0, _ = frames[0]
    ax.scatter(x0[~m0, 0], x0[~m0, 1], s=1, c="0.6", marker="s")
    sc = ax.scatter(x0[m0, 0], x0[m0, 1], s=2, c=s0[m0], cmap="viridis", vmin=0.0, vmax=vmax)
    fig.colorbar(sc, ax=ax, label="speed (m/s)")
    ax.set(xlim=xlim, ylim=ylim, xlabel="x (m)", ylabel="y (m)")
    ax.set_aspect("equal")
    title = ax.set_title("")

    def draw(k):
        x, s, m, tb = frames[k]
        sc.set_offsets(x[m])
        sc.set_array(s[m])
        title.set_text(f"t_b = {tb:.2f}")
        return sc, title

    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    writer = (animation.FFMpegWriter(fps=fps) if use_ffmpeg
              else animation.PillowWriter(fps=fps))
    anim.save(out, writer=writer, dpi=100)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    """Entry point; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m psph.plot", description=__doc__.split("\n")[0])
    ap.add_argument("run", help="output file of a psph run")
    ap.add_argument("--snapshots", type=int, nargs="+", metavar="K",
                    help="snapshot numbers (negative counts from the end)")
    ap.add_argument("--outdir", help="folder for the PNGs (default: beside the run)")
    ap.add_argument("--mean", type=float, metavar="TB",
                    help="draw the forces' running mean over this many t_b as well")
    ap.add_argument("--movie", metavar="OUT.mp4",
                    help="write every snapshot as a movie (MP4 through ffmpeg, else a GIF) "
                         "instead of the pictures")
    args = ap.parse_args(argv)
    if not os.path.exists(args.run):
        print(f"psph.plot: error: {args.run}: no such file", file=sys.stderr)
        return 2
    stem = os.path.splitext(os.path.basename(args.run))[0]
    outdir = args.outdir or os.path.dirname(os.path.abspath(args.run))
    with h5py.File(args.run, "r") as f:
        names = complete_snapshots(f)
        if not names:
            print(f"psph.plot: error: {args.run}: no snapshots", file=sys.stderr)
            return 2
        if args.movie:
            print(movie(f, args.movie))
            return 0
        os.makedirs(outdir, exist_ok=True)
        picks = args.snapshots if args.snapshots else [0, len(names) // 2, -1]
        try:
            chosen = sorted({names[k] for k in picks})
        except IndexError:
            print(f"psph.plot: error: {args.run} holds {len(names)} snapshots", file=sys.stderr)
            return 2
        written = [plot_energy(f, stem, outdir)]
        forces = plot_forces(f, stem, outdir, args.mean)
        if forces:
            written.append(forces)
        for name in chosen:
            written += plot_snapshot(f, name, stem, outdir)
    for w in written:
        print(w)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
