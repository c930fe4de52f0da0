"""Does the sand stop, and where is the kinetic energy left?  One run, measured.

Usage:
    .venv/bin/python scripts/stopping.py [SCENE.toml] [--set k=v ...] [--ranks 2]
        [--tb 6] [--out RUN.h5]

Runs the scene (the built-in default without one) to ``--tb`` with snapshots every 0.5 t_b,
then reports from the file:

- E_k's peak and its time; E_k / peak at t_b = 2, 3, 4, 6 and at the end; the first t_b
  after which E_k stays below 10^-2 and 10^-3 of its peak;
- at the end, the grains outside the connected deposit (1.5 d links,
  :func:`psph.diagnostics.connected_deposit`): their share of the grains and of E_k, with
  their median height above the floor and speed; the deposit's creeping tail (its grains
  faster than 5 cm/s) and the rest of the deposit, with their shares of E_k;
- the connected deposit's front and top, and the touching-grain front (``runout``).

The guard on material leaving the domain is relaxed to half the grains, so that a run whose
spray falls off the floor's end is still measured to the end (the count is reported).
"""
from __future__ import annotations

import argparse
import os
import tempfile

import h5py
import numpy as np

from psph.diagnostics import connected_deposit
from psph.io import read_diagnostics
from runs import last_snapshot, launch


def first_below(tb, ek, frac) -> float:
    """First t_b after E_k's peak from which E_k stays below ``frac`` of the peak (inf if
    it never does within the run)."""
    k = int(np.argmax(ek))
    above = np.flatnonzero(ek[k:] >= frac * ek[k])
    j = k + (above[-1] + 1 if len(above) else 0)
    return float(tb[j]) if j < len(tb) else float("inf")


def measure(path: str) -> dict:
    """The figures of the module docstring, from a run file."""
    with h5py.File(path, "r") as f:
        rec = read_diagnostics(f)
    last, cfg, _ = last_snapshot(path)
    x = last["x"][last["kind"] == 0]
    v = last["v"][last["kind"] == 0]
    d = cfg["sph"]["d"]
    tb, ek = rec["tb"], rec["Ek"]
    peak = float(ek.max())
    at = {t: float(np.interp(t, tb, ek) / peak) for t in (2, 3, 4, 6) if t <= tb[-1] + 1e-9}
    dep = connected_deposit(x, d)
    sp = np.hypot(v[:, 0], v[:, 1])
    e = sp ** 2
    etot = float(e.sum()) or 1.0
    tail = dep & (sp > 0.05)
    out = {
        "tb_end": float(tb[-1]), "Ek_peak": peak, "tb_peak": float(tb[np.argmax(ek)]),
        "Ek_rel": at, "Ek_rel_end": float(ek[-1] / peak),
        "t_1e-2": first_below(tb, ek, 1e-2), "t_1e-3": first_below(tb, ek, 1e-3),
        "spray_share": float(1 - dep.mean()), "spray_Ek_share": float(e[~dep].sum() / etot),
        "spray_median_height_d": float(np.median(x[~dep, 1]) / d) if (~dep).any() else 0.0,
        "spray_median_speed": float(np.median(sp[~dep])) if (~dep).any() else 0.0,
        "tail_share": float(tail.mean()), "tail_Ek_share": float(e[tail].sum() / etot),
        "rest_Ek_share": float(e[dep & ~tail].sum() / etot),
        "front": float(x[dep, 0].max() + d / 2), "top": float(x[dep, 1].max() + d / 2),
        "runout": float(rec["runout"][-1]), "outside": int(rec["outside"][-1]),
        "min_Ep": float(rec["Ep"].min()), "n": int(len(x)), "d": d,
    }
    return out


def report(m: dict) -> str:
    rel = "  ".join(f"t_b {t:g}: {r:.3g}" for t, r in m["Ek_rel"].items())
    return "\n".join([
        f"E_k peak {m['Ek_peak']:.4g} at t_b {m['tb_peak']:.3g}; E_k/peak {rel}; at the end "
        f"(t_b {m['tb_end']:.3g}) {m['Ek_rel_end']:.3g}",
        f"E_k stays below 1e-2 of its peak from t_b {m['t_1e-2']:.3g}, below 1e-3 from "
        f"t_b {m['t_1e-3']:.3g}",
        f"outside the connected deposit: {100 * m['spray_share']:.2f} % of the {m['n']} grains,"
        f" {100 * m['spray_Ek_share']:.0f} % of E_k (median {m['spray_median_height_d']:.2g} d "
        f"above the floor, {m['spray_median_speed']:.2g} m/s); fallen off the floor: "
        f"{m['outside']}",
        f"deposit tail (> 5 cm/s): {100 * m['tail_share']:.1f} % of the grains, "
        f"{100 * m['tail_Ek_share']:.0f} % of E_k; the rest of the deposit "
        f"{100 * m['rest_Ek_share']:.0f} %",
        f"deposit front {1e3 * m['front']:.1f} mm, top {1e3 * m['top']:.1f} mm; touching-grain "
        f"front {1e3 * m['runout']:.1f} mm; min E_p {m['min_Ep']:.4g}",
    ])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", nargs="?")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--tb", type=float, default=6.0)
    ap.add_argument("--out", help="keep the run file here (default: a scratch file)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = args.out or os.path.join(tmp, "stopping.h5")
        r = launch(path, [f"time.tb_end={args.tb}", "output.snapshot_every_tb=0.5",
                          "guards.outside=0.5", *args.overrides], args.scene, args.ranks,
                   ok=(0, 3))
        if r.returncode == 3:
            print(r.stderr.strip().splitlines()[-1])
        print(report(measure(path)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
