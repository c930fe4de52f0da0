"""Runout and height of a collapse against resolution, read by three front rules, with the
observed order (docs/validation.md §6).

Usage:
    .venv/bin/python scripts/convergence.py [SCENE.toml] --d 5e-3 2.5e-3 1.25e-3 0.625e-3
        [--set k=v ...] [--tb 6] [--ranks 1] [--draws 1] [--keep DIR]
    .venv/bin/python scripts/convergence.py --files A.h5 B.h5 ...     (runs already made)

Each resolution is run (the built-in default scene without a SCENE) to ``--tb``; from its last
snapshot:

- ``connected``: the front of the connected deposit (grains within 1.5 d of each other,
  :func:`psph.diagnostics.connected_deposit`), the rule of ``scripts/stopping.py``;
- ``depth >= delta``: the far edge (x + d/2) of the farthest connected grain whose top
  (y + d/2) stands at least ``delta`` above the floor, for delta = 2 % and 5 % of H0.  A
  threshold in metres does not move as the grains shrink, where the grain rule reaches a
  grain further, into a thinner tail, at each refinement; where d/2 >= delta every grain
  counts and the rule is the connected one;
- the height at the wall, H/H0: the top of the material over the first 2.5 % of L0;
- the surface profile: the top of the connected material in bins 5 % of L0 wide, and the RMS
  of its difference from the next coarser run (as a share of H0).

Then, for the three finest runs, the observed order p = log2(|R2 - R1| / |R3 - R2|) of each
measure (d halving each time) and the change between the two finest as a share of the finest.

The front of a thin tail scatters from run to run by more than it changes between the finest
resolutions (docs/validation.md §6). ``--draws N`` runs each resolution N times with the sound
speed nudged by k 1e-5 (k = 0, 1, -1, 2, ...; far below anything physical, it only changes
the rounding), and the orders and changes are then those of the draws' means, printed with
the standard error of each mean.  Files of several draws at one d (``--files``) are grouped
the same way.
"""
from __future__ import annotations

import argparse
import math
import os
import tempfile

import numpy as np

from psph.diagnostics import connected_deposit
from runs import last_snapshot, launch

DEPTHS = (0.02, 0.05, 0.1)
#: width of the bins of the surface profile compared between resolutions, in L0
BIN = 0.05


def measure(path: str) -> dict:
    """The front by each rule ((L - L0)/L0) and H/H0 of a run file's last snapshot."""
    last, cfg, _ = last_snapshot(path)
    x = last["x"][last["kind"] == 0]
    d = cfg["sph"]["d"]
    L0 = cfg.get("scene", {}).get("length", 0.1)
    H0 = cfg.get("scene", {}).get("height", 0.05)
    keep = connected_deposit(x, d)
    xs = x[keep]
    out = {"d": d, "L0/d": L0 / d, "connected": (xs[:, 0].max() + 0.5 * d - L0) / L0}
    top = xs[:, 1] + 0.5 * d
    for frac in DEPTHS:
        deep = top >= frac * H0
        out[f"depth >= {frac:.0%} H0"] = (xs[deep, 0].max() + 0.5 * d - L0) / L0
    # the top of the material over the first 2.5 % of L0 from the wall
    out["H/H0"] = top[xs[:, 0] - 0.5 * d < 0.025 * L0].max() / H0
    nb = int(4.0 / BIN)
    prof = np.zeros(nb)
    k = np.minimum((xs[:, 0] / (BIN * L0)).astype(int), nb - 1)
    np.maximum.at(prof, k, top)
    out["profile"] = prof / H0
    return out


def orders(rows: list[dict], key: str) -> tuple[float, float]:
    """(observed order, last change / last value) of ``key`` over the three finest rows."""
    r1, r2, r3 = (row[key] for row in rows[-3:])
    a, b = abs(r2 - r1), abs(r3 - r2)
    p = math.log2(a / b) if a > 0 and b > 0 else float("nan")
    return p, b / abs(r3)


def nudges(n: int) -> list[int]:
    """The draws' k: 0, 1, -1, 2, -2, ... (n of them)."""
    return [(k + 1) // 2 * (1 if k % 2 else -1) for k in range(n)]


def base_cs(scene, sets) -> float:
    """The sound speed the runs would have: the scene's (or the default scene's) with the
    overrides."""
    from psph.cli import DEFAULT_SCENE
    from psph.config import load
    return load(scene, sets, data=None if scene else DEFAULT_SCENE).sph.cs


def mean_rows(rows: list[dict], keys: list[str]) -> list[dict]:
    """One row per resolution (coarsest first): each key's mean over the draws at that d,
    with ``key + " se"`` its standard error (nan for one draw), and ``draws``."""
    out = []
    for d in sorted({r["d"] for r in rows}, reverse=True):
        same = [r for r in rows if r["d"] == d]
        m = {"d": d, "L0/d": same[0]["L0/d"], "draws": len(same),
             "profile": np.mean([r["profile"] for r in same], axis=0)}
        for k in keys:
            v = np.array([r[k] for r in same])
            m[k] = float(v.mean())
            m[k + " se"] = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan
        out.append(m)
    return out


def run(scene, d, sets, tb, ranks, path) -> None:
    launch(path, [*sets, f"sph.d={d}", f"time.tb_end={tb}", "output.snapshot_every_tb=1.0"],
           scene, ranks)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", nargs="?")
    ap.add_argument("--d", type=float, nargs="+", default=[])
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--tb", type=float, default=6.0)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--keep", help="folder for the run files (default: a scratch folder)")
    ap.add_argument("--files", nargs="+", default=[])
    ap.add_argument("--draws", type=int, default=1,
                    help="runs per resolution, Cs nudged by k 1e-5 (k = 0, 1, -1, ...)")
    a = ap.parse_args()
    if a.draws < 1:
        ap.error("--draws must be at least 1")
    files = list(a.files)
    if a.d:
        folder = a.keep or tempfile.mkdtemp()
        os.makedirs(folder, exist_ok=True)
        cs = base_cs(a.scene, a.overrides)
        for d in sorted(a.d, reverse=True):
            for k in nudges(a.draws):
                tag = f"_k{k}" if a.draws > 1 else ""
                path = os.path.join(folder, f"run_d{d:g}{tag}.h5")
                extra = [f"sph.cs={cs * (1.0 + k * 1e-5)!r}"] if k else []
                run(a.scene, d, a.overrides + extra, a.tb, a.ranks, path)
                files.append(path)
    rows = sorted((measure(p) for p in files), key=lambda r: -r["d"])
    keys = ["connected"] + [f"depth >= {f:.0%} H0" for f in DEPTHS] + ["H/H0"]
    means = mean_rows(rows, keys)
    ds = [m["d"] for m in means]
    multi = len(means) < len(rows)
    if multi:
        print("Each run:")
    print("| L0/d | " + " | ".join(keys) + " | profile RMS vs the coarser run / H0 |")
    print("|---" * (len(keys) + 2) + "|")
    for r in rows:
        # against the next coarser d (the mean of its draws)
        j = ds.index(r["d"])
        rms = np.sqrt(np.mean((r["profile"] - means[j - 1]["profile"]) ** 2)) if j else np.nan
        print(f"| {r['L0/d']:.0f} | " + " | ".join(f"{r[k]:.3f}" for k in keys)
              + f" | {rms:.4f} |")
    if multi:
        print("\nThe mean over the draws at each d (± its standard error):")
        print("| L0/d | draws | " + " | ".join(keys) + " | profile RMS vs the coarser d / H0 |")
        print("|---" * (len(keys) + 3) + "|")
        for i, m in enumerate(means):
            rms = (np.sqrt(np.mean((m["profile"] - means[i - 1]["profile"]) ** 2)) if i
                   else np.nan)
            print(f"| {m['L0/d']:.0f} | {m['draws']} | "
                  + " | ".join(f"{m[k]:.3f} ± {m[k + ' se']:.3f}" for k in keys)
                  + f" | {rms:.4f} |")
        rows = means
    if len(rows) >= 3:
        res = [orders(rows, k) for k in keys]
        print("| observed order | " + ("| " if multi else "")
              + " | ".join(f"{p:.2f}" for p, _ in res) + " | |")
        print("| last change / value | " + ("| " if multi else "")
              + " | ".join(f"{c:.1%}" for _, c in res) + " | |")


if __name__ == "__main__":
    main()
