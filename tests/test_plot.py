"""python -m psph.plot writes the pictures of a run."""
import os

from test_io import serial_run  # noqa: F401  (module-scoped run fixture)

from psph import plot


def test_plot_writes_pngs(serial_run, tmp_path):  # noqa: F811
    assert plot.main([str(serial_run), "--outdir", str(tmp_path), "--snapshots", "-1"]) == 0
    names = sorted(os.listdir(tmp_path))
    assert any(n.endswith("-energy.png") for n in names)
    assert any(n.endswith("-forces.png") for n in names)
    assert sum(n.endswith("-speed.png") for n in names) == 1
    assert sum(n.endswith("-pressure.png") for n in names) == 1
    for n in names:
        assert (tmp_path / n).read_bytes()[:4] == b"\x89PNG"
    assert plot.main([str(tmp_path / "missing.h5")]) == 2
