"""``python -m psph.export RUN.h5 --csv DIR``: a run's diagnostics, forces and deposit as CSV.

Writes into DIR:

- ``diagnostics.csv``: one row a record, a column each scalar series (``step``, ``time``,
  ``tb``, ``Ek``, ``Ep``, ...);
- ``forces.csv``: ``tb`` and the force per unit width on each wall or named boundary,
  ``<name>_fx``, ``<name>_fy`` (N/m) (absent where the scene has none);
- ``deposit.csv``: each body's deposit at the end (the file's ``/deposit`` group: rule,
  back and front x, top y, grains);
- ``profile.csv``: the surface of the last snapshot's connected deposit, the top y + d/2 of
  its grains in bins of one d along x (``x_m``, ``height_m``).
"""
from __future__ import annotations

import argparse
import csv
import os
import sys
import tomllib

import h5py
import numpy as np

from .diagnostics import FIELDS as DIAG_FIELDS
from .io import complete_snapshots, read_diagnostics


def _write(path: str, header: list[str], rows) -> str:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    return path


def surface_profile(x: np.ndarray, d: float) -> tuple[np.ndarray, np.ndarray]:
    """The top y + d/2 of grains at ``x`` (N, 2) in bins of width d along x: bin centres and
    heights, m (bins without grains are left out)."""
    if len(x) == 0:
        return np.zeros(0), np.zeros(0)
    k = np.floor(x[:, 0] / d).astype(np.int64)
    bins = np.unique(k)
    top = np.full(len(bins), -np.inf)
    np.maximum.at(top, np.searchsorted(bins, k), x[:, 1] + 0.5 * d)
    return (bins + 0.5) * d, top


def export_csv(run: str, outdir: str) -> list[str]:
    """Write the CSV files of ``run`` into ``outdir``; return their paths."""
    from .diagnostics import deposit_mask, deposit_rule
    os.makedirs(outdir, exist_ok=True)
    written = []
    with h5py.File(run, "r") as f:
        diag = read_diagnostics(f)
        # the registry's order (step, time, tb, Ek, Ep, ...), then any others the file holds
        scalars = [k for k in DIAG_FIELDS if k in diag and diag[k].ndim == 1]
        scalars += [k for k, v in diag.items() if v.ndim == 1 and k not in scalars]
        written.append(_write(os.path.join(outdir, "diagnostics.csv"), scalars,
                              zip(*(diag[k].tolist() for k in scalars))))
        forces = [k for k in diag if k.startswith("force/")]
        if forces:
            head = ["tb"] + [f"{k.split('/', 1)[1]}_f{c}" for k in forces for c in "xy"]
            cols = [diag["tb"]] + [diag[k][:, c] for k in forces for c in (0, 1)]
            written.append(_write(os.path.join(outdir, "forces.csv"), head,
                                  zip(*(c.tolist() for c in cols))))
        if "deposit" in f:
            keys = ("name", "rule", "back", "front", "top", "grains", "total")
            rows = [[f["deposit"][b].attrs[k] for k in keys] for b in sorted(f["deposit"])]
            rows = [[v.decode() if isinstance(v, bytes) else v for v in r] for r in rows]
            written.append(_write(os.path.join(outdir, "deposit.csv"),
                                  [k if k in ("name", "rule", "grains", "total") else f"{k}_m"
                                   for k in keys], rows))
        names = complete_snapshots(f)
        if names:
            cfg = tomllib.loads(f.attrs["config"])
            d = float(cfg["sph"]["d"])
            sc = cfg["scene"]
            g = f["snapshots"][names[-1]]
            x = g["x"][:][g["kind"][:] == 0]
            rule, origin = deposit_rule(sc["walls"], sc.get("column", True),
                                        float(sc["length"]), sc.get("periodic_x", False))
            keep = deposit_mask(x, d, rule, origin)
            xs, top = surface_profile(x[keep], d)
            written.append(_write(os.path.join(outdir, "profile.csv"), ["x_m", "height_m"],
                                  zip(xs.tolist(), top.tolist())))
    return written


def main(argv=None) -> int:
    """Entry point; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m psph.export",
                                 description=__doc__.split("\n")[0].split(": ", 1)[1])
    ap.add_argument("run", help="output file of a psph run")
    ap.add_argument("--csv", metavar="DIR", required=True, help="folder for the CSV files")
    args = ap.parse_args(argv)
    if not os.path.isfile(args.run):
        print(f"psph.export: error: {args.run}: no such file", file=sys.stderr)
        return 2
    try:
        written = export_csv(args.run, args.csv)
    except OSError as exc:
        print(f"psph.export: error: {args.run}: {exc}", file=sys.stderr)
        return 2
    for w in written:
        print(w)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
