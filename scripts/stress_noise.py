"""How smooth is the deviator on the scale of the particles?

Usage: .venv/bin/python scripts/stress_noise.py RUN.h5 [--snapshots -1] [--min-pressure 50]

For each chosen snapshot (positions in the sorted list of complete snapshots; default the
last), over the bulk grains (six granular neighbours inside h, the full hexagonal shell, and
P above ``--min-pressure`` Pa, away from the free surface): the RMS of s_xy and the RMS of
s_xy,i less the mean of its six neighbours'.  A field that is smooth on the scale of d has the
second much smaller than the first (the difference is about (d^2/4) times its Laplacian); a
stress that alternates from particle to particle (the rows' mode of docs/validation.md §7)
or is noise has them alike.  A diagnostic of the state, read from the file; no run.
"""
import argparse
import tomllib

import h5py
import numpy as np


from psph.config import load
from psph.io import complete_snapshots
from psph.neighbours import NeighbourList


def noise(x: np.ndarray, sxy: np.ndarray, p: np.ndarray, h: float,
          p_min: float) -> tuple[int, float, float]:
    """(bulk grains, RMS s_xy, RMS of s_xy less its neighbours' mean) over the grains with six
    granular neighbours closer than ``h`` and P > ``p_min``."""
    nl = NeighbourList(h)
    nl.build(np.ascontiguousarray(x), np.arange(len(x)))
    own, dev = [], []
    for i in range(len(x)):
        nb = nl.row(i)
        if len(nb) == 6 and p[i] > p_min:
            own.append(sxy[i])
            dev.append(sxy[i] - sxy[nb].mean())
    own, dev = np.array(own), np.array(dev)
    if not len(own):
        return 0, float("nan"), float("nan")
    return len(own), float(np.sqrt((own ** 2).mean())), float(np.sqrt((dev ** 2).mean()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run")
    ap.add_argument("--snapshots", type=int, nargs="+", default=[-1])
    ap.add_argument("--min-pressure", type=float, default=50.0)
    a = ap.parse_args()
    with h5py.File(a.run, "r") as f:
        cfg = load(None, [], data=tomllib.loads(f.attrs["config"]))
        names = complete_snapshots(f)
        for k in a.snapshots:
            g = f["snapshots"][names[k]]
            gran = g["kind"][:] == 0
            n, rms, dev = noise(g["x"][:][gran], g["s"][:][gran][:, 2], g["p"][:][gran],
                                cfg.h, a.min_pressure)
            print(f"t_b {g.attrs['tb']:.2f}: {n} bulk grains, RMS s_xy {rms:.2f} Pa, RMS of "
                  f"s_xy less its neighbours' mean {dev:.2f} Pa (ratio {dev / rms:.2f})")


if __name__ == "__main__":
    main()
