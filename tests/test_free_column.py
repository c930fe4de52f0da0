"""A free-standing column (run/free_column.toml, no side walls) spreads both ways alike, stays
on the floor, and comes to rest: the scenes issue's checks, at d = 2 mm.

"Alike" is read from the centre of mass of all the grains, averaged over three runs with Cs
nudged by 2e-5 (conftest.ensemble_cs), not from one run's two fronts: the collapse picks a
side by chance.  Under such nudges one run's centre of mass lands 0.0009 to 0.0105 L0 from the
middle (five runs with the Coulomb friction of lone grains, D27; 0.003 L0 or less in six runs
without it), and its two fronts 0.004 to 0.11 L0 apart (docs/scenes.md)."""
import os
import sys

import h5py
import numpy as np
import pytest

from psph.diagnostics import connected_deposit
from psph.io import complete_snapshots, read_diagnostics

from conftest import ensemble_cs, run_all
from test_cli import ROOT


@pytest.mark.full
def test_a_free_column_spreads_symmetrically_and_comes_to_rest(tmp_path):
    d, L0, mid = 2e-3, 0.1, 0.05
    paths = [tmp_path / f"free{k}.h5" for k in range(3)]
    cmds = [[sys.executable, "-m", "psph", os.path.join(ROOT, "run", "free_column.toml"),
             "--quiet", "--set", "sph.d=2e-3", "--set", f"sph.cs={cs!r}", "--output", str(p)]
            for cs, p in zip(ensemble_cs(60.0), paths)]
    shifts = []
    for r, path in zip(run_all(cmds, cwd=ROOT), paths):
        assert r.returncode == 0, r.stderr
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
        # it spread both ways: each half is a column of a = H0/(L0/2) = 1 against the plane
        # of symmetry, whose plane-strain runout is 1.3 a to 2.5 a (Szewc 2016 to Staron &
        # Hinch 2005, ../shared/seed/collapse-scaling.md), so each front ends at least
        # (1 + 1.3) L0/2 = 1.15 L0 from the middle
        assert left > 1.15 * L0 and right > 1.15 * L0, (left / L0, right / L0)
        # E_p never below its final, resting value; the sand at rest at the end
        assert rec["Ep"].min() >= rec["Ep"][-1] - 1e-9
        assert rec["Ek"][-1] < 1e-2 * rec["Ek"].max()
        shifts.append(x[:, 0].mean() - mid)
    # as much sand went each way: the centre of mass stays in the middle
    assert abs(np.mean(shifts)) < 0.01 * L0, np.array(shifts) / L0
