"""A free-standing column (run/free_column.toml, no side walls) spreads both ways alike, stays
on the floor, and comes to rest: the scenes issue's checks, at d = 2 mm.

"Alike" is read from the deposit's centre of mass, which stays within 0.003 L0 of the
middle over six runs (two commits, three nudges of Cs each), not from its two fronts: the
fronts are the farthest grains, and under a nudge of Cs by 2e-5 they land 0.004 to 0.11 L0
apart (docs/scenes.md)."""
import os

import h5py
import numpy as np

from psph.diagnostics import connected_deposit
from psph.io import complete_snapshots, read_diagnostics

from test_cli import ROOT, psph


def test_a_free_column_spreads_symmetrically_and_comes_to_rest(tmp_path):
    path = tmp_path / "free.h5"
    r = psph(os.path.join(ROOT, "run", "free_column.toml"), "--quiet", "--set", "sph.d=2e-3",
             "--output", str(path))
    assert r.returncode == 0, r.stderr
    d, L0, mid = 2e-3, 0.1, 0.05
    with h5py.File(path, "r") as f:
        rec = read_diagnostics(f)
        names = complete_snapshots(f)
        for n in names:                       # no granular particle ever below the floor
            g = f["snapshots"][n]
            assert g["x"][:][g["kind"][:] == 0][:, 1].min() > 0.0
        g = f["snapshots"][names[-1]]
        x = g["x"][:][g["kind"][:] == 0]
    keep = connected_deposit(x, d, origin=(mid, 0.0))
    left = mid - (x[keep, 0].min() - 0.5 * d)
    right = x[keep, 0].max() + 0.5 * d - mid
    assert left > 1.2 * L0 and right > 1.2 * L0          # it spread both ways
    # as much sand went each way: the centre of mass stays in the middle
    assert abs(x[:, 0].mean() - mid) < 0.01 * L0, (x[:, 0].mean() - mid) / L0
    # E_p never below its final, resting value; the sand at rest at the end
    assert rec["Ep"].min() >= rec["Ep"][-1] - 1e-9
    assert rec["Ek"][-1] < 1e-2 * rec["Ek"].max()
