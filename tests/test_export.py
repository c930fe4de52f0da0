"""python -m psph.export RUN.h5 --csv DIR: the diagnostics, forces, deposit and profile."""
import csv

import h5py
import numpy as np

from test_io import serial_run  # noqa: F401  (module-scoped run fixture)

from psph import export
from psph.io import read_diagnostics


def read(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=object)


def test_export_writes_the_diagnostics_forces_deposit_and_profile(serial_run, tmp_path):  # noqa: F811
    assert export.main([str(serial_run), "--csv", str(tmp_path)]) == 0
    with h5py.File(serial_run, "r") as f:
        diag = read_diagnostics(f)
        dep = dict(f["deposit"][sorted(f["deposit"])[0]].attrs)
    head, rows = read(tmp_path / "diagnostics.csv")
    assert {"step", "tb", "Ek", "Ep", "runout"} <= set(head) and len(rows) == len(diag["tb"])
    assert np.array_equal(rows[:, head.index("Ek")].astype(float), diag["Ek"])
    head, rows = read(tmp_path / "forces.csv")
    assert head == ["tb", "floor_fx", "floor_fy", "left_fx", "left_fy"]
    assert np.array_equal(rows[:, 2].astype(float), diag["force/floor"][:, 1])
    head, rows = read(tmp_path / "deposit.csv")
    assert head[:2] == ["name", "rule"] and rows[0][0] == "column"
    assert float(rows[0][head.index("front_m")]) == dep["front"]
    head, rows = read(tmp_path / "profile.csv")
    prof = rows.astype(float)
    assert head == ["x_m", "height_m"] and len(prof) > 10
    # the surface reaches the deposit's front and top, and no higher
    assert prof[:, 0].max() <= dep["front"] and np.isclose(prof[:, 1].max(), dep["top"])


def test_export_refuses_a_missing_file(tmp_path):
    assert export.main([str(tmp_path / "none.h5"), "--csv", str(tmp_path)]) == 2


def test_surface_profile_is_the_top_of_each_bin():
    x = np.array([[0.1e-3, 0.0], [0.2e-3, 3e-3], [1.5e-3, 1e-3]])
    xs, top = export.surface_profile(x, 1e-3)
    assert np.allclose(xs, [0.5e-3, 1.5e-3]) and np.allclose(top, [3.5e-3, 1.5e-3])
